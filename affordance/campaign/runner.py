"""Run a campaign: every episode of its design, in parallel, resumable, into a dataset.

:func:`run_campaign` (used by ``affordance campaign``):

1. **Validates everything first**: the object (a station object or your own model,
   :func:`~affordance.campaign.object_check.resolve_object`), the design against the
   object's size (:func:`~affordance.campaign.design.expand_design`), the procedure
   selection and the output folder.  Any problem raises
   :class:`~affordance.campaign.config.CampaignConfigError` before a single episode runs.
2. **Resumes**: the episodes already committed in ``out_dir`` are verified
   (:meth:`~affordance.dataset.DatasetWriter.completed_episode_ids` with ``repair=True``;
   a corrupted or partial episode is deleted and redone) and skipped.  The folder must
   hold the same campaign (same config, procedures, episode function and options).
3. **Runs** the others on an :mod:`executor <affordance.campaign.executor>`: ``local``
   (default) over ``workers`` processes (default: the config's ``workers``, or one per
   core), at most one episode per worker in flight, or ``ray``, as Ray tasks on a cluster
   (``docs/CLUSTER.md``).  Each episode is committed as it returns (atomic writes in this
   process: a ``kill -9`` loses only the episodes in flight).  Every episode has its own
   seed (:func:`~affordance.campaign.design.derive_seed`) and is independent of the
   others, so the result does not depend on the executor, the number of workers or the
   order episodes finish in.
4. **Isolates failures**: an exception in an episode, an invalid outcome, or the death of
   its worker process becomes a ``failed`` record with the reason; the campaign goes on.
   When a local worker dies, the episodes that were in flight are rerun one by one in
   fresh processes to find the culprit (Ray reruns the task, ``max_retries``).
5. **Finalizes** the dataset (``events.parquet``, ``manifest.json``) and returns a
   :class:`CampaignResult` summarizing it.
"""

from __future__ import annotations

import contextlib
import dataclasses as dc
import fcntl
import json
import time
import warnings
from pathlib import Path

from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)

from affordance.campaign.config import (
    EXECUTORS,
    PROCEDURES,
    CampaignConfig,
    CampaignConfigError,
    ExecutorConfig,
)
from affordance.campaign.design import EpisodeSpec, expand_design
from affordance.campaign.executor import (
    Executor,
    ExecutorError,
    WorkerStartError,
    n_cores,
    open_executor,
)
from affordance.campaign.object_check import object_path, object_ref, resolve_object
from affordance.campaign.ray_executor import import_ray
from affordance.dataset import DatasetWarning, DatasetWriter, EpisodeRecord, load
from affordance.dataset._io import dumps_json
from affordance.procedures import run_episode

__all__ = [
    "CampaignLockedError",
    "CampaignResult",
    "ExecutorError",
    "WorkerStartError",
    "plan_campaign",
    "run_campaign",
]

LOCK_FILE = ".campaign.lock"


class CampaignLockedError(RuntimeError):
    """Another campaign process is writing into the same output folder."""


@dc.dataclass(frozen=True)
class CampaignResult:
    """Summary of a campaign's dataset after :func:`run_campaign`.

    ``n_completed`` / ``n_failed`` count the whole dataset (episodes of earlier, resumed
    runs included); ``n_run`` the episodes run now, ``n_skipped`` those found already
    committed, ``repaired`` the corrupted or partial episodes found and redone.
    ``episode_wall_time_s`` / ``episode_cpu_time_s`` sum the episodes run now (in the
    workers); ``wall_time_s`` is the whole call.
    ``failures`` lists every failed episode ``(episode_id, reason)``, sorted by id.
    ``workers`` is how many episodes ran at once (Ray: the cluster's CPUs), ``executor``
    ``"local"`` or ``"ray"``.
    """

    dataset_path: Path
    n_total: int
    n_completed: int
    n_failed: int
    n_skipped: int
    n_run: int
    failures: tuple[tuple[str, str], ...]
    repaired: tuple[tuple[str, str], ...]
    wall_time_s: float
    workers: int
    episode_wall_time_s: float
    episode_cpu_time_s: float
    executor: str = "local"

    def to_dict(self) -> dict:
        d = dc.asdict(self)
        d["dataset_path"] = str(self.dataset_path)
        d["failures"] = [list(f) for f in self.failures]
        d["repaired"] = [list(r) for r in self.repaired]
        return d

    def summary(self) -> str:
        """A few lines for a terminal: counts, time, and each failure with its reason."""
        lines = [
            f"{self.dataset_path}: {self.n_total} episodes, {self.n_completed} completed, "
            f"{self.n_failed} failed ({self.n_run} run now, {self.n_skipped} already done"
            + (f", {len(self.repaired)} corrupted ones redone" if self.repaired else "")
            + f") in {self.wall_time_s:.1f} s with {self.workers} worker(s)"
            + (f" on {self.executor}" if self.executor != "local" else "")
        ]
        lines += [f"  failed {eid}: {reason}" for eid, reason in self.failures]
        return "\n".join(lines)


def object_info(config: CampaignConfig) -> dict:
    """Where ``config.object`` resolves (``ObjectRef.to_dict()``) and the campaign file's
    folder, for the dataset manifest (:class:`~affordance.dataset.DatasetWriter`)."""
    source = Path(config.source)
    base = source.parent.resolve() if source.is_file() else None
    return {**object_ref(config.object, base_dir=base).to_dict(),
            "campaign_dir": None if base is None else str(base)}  # fmt: skip


def plan_campaign(config: CampaignConfig, procedures=None) -> tuple[object, list[EpisodeSpec]]:
    """Validate ``config`` and list its episodes: ``(object spec, episode specs)``.

    ``procedures`` keeps only the episodes of those procedures (the design is expanded
    whole first, so test pushes still avoid the training poses and ids/seeds are the
    ones of the full campaign).  Raises :class:`CampaignConfigError`; runs no simulation.
    """
    if not isinstance(config, CampaignConfig):
        raise CampaignConfigError(f"config must be a CampaignConfig, got {type(config).__name__}")
    source = Path(config.source)
    base = source.parent if source.is_file() else None  # relative to the campaign file
    try:
        obj = resolve_object(config.object, base_dir=base)
        path = object_path(config.object, base_dir=base)
    except CampaignConfigError as exc:
        raise CampaignConfigError(f"{config.source}: {exc}") from None
    # a user model: the episodes get its absolute sidecar path
    config = dc.replace(config, object=config.object if path is None else str(path))
    specs = expand_design(config, length_m=float(obj.size_m[0]), height_m=float(obj.size_m[2]))
    if procedures is not None:
        wanted = _procedures(procedures)
        present = {s.procedure for s in specs}
        missing = [p for p in wanted if p not in present]
        if missing:
            raise CampaignConfigError(
                f"{config.source}: procedures: {missing} not in this campaign's designs "
                f"(it has {sorted(present)})"
            )
        specs = [s for s in specs if s.procedure in wanted]
    return obj, specs


def _given(specs) -> list[EpisodeSpec]:
    out = list(specs)
    bad = [s for s in out if not isinstance(s, EpisodeSpec)]
    if bad:
        raise CampaignConfigError(f"specs: expected EpisodeSpec items, got {bad[0]!r}")
    ids = [s.episode_id for s in out]
    if len(set(ids)) != len(ids):
        raise CampaignConfigError("specs: episode ids must be unique")
    return out


def _procedures(procedures) -> tuple[str, ...]:
    if isinstance(procedures, str):
        procedures = (procedures,)
    out = tuple(procedures)
    bad = [p for p in out if p not in PROCEDURES]
    if bad or not out:
        raise CampaignConfigError(
            f"procedures: unknown procedure(s) {bad or out!r}, expected some of {PROCEDURES}"
        )
    return tuple(sorted(set(out)))


def _qualname(fn) -> str:
    module, name = getattr(fn, "__module__", None), getattr(fn, "__qualname__", None)
    if not module or not name or "<" in name:
        raise CampaignConfigError(
            f"episode_fn must be a module-level function (picklable for worker processes), "
            f"got {fn!r}"
        )
    return f"{module}:{name}"


def _options_dict(options) -> dict | None:
    """The options' part of the dataset identity (fields marked ``identity: False``, such as
    a pacing, change no signal and are left out)."""
    if options is None:
        return None
    if dc.is_dataclass(options) and not isinstance(options, type):
        kept = {f.name for f in dc.fields(options) if f.metadata.get("identity", True)}
        values = {k: v for k, v in dc.asdict(options).items() if k in kept}
        return {"type": type(options).__qualname__, **values}
    raise CampaignConfigError(f"options must be a dataclass or None, got {type(options).__name__}")


def default_episode_fn():
    """The simulated procedures' episode function (:func:`affordance.procedures.run_episode`)."""
    return run_episode


def _failed(spec: EpisodeSpec, object_name: str, reason: str) -> EpisodeRecord:
    return EpisodeRecord(
        episode_id=spec.episode_id,
        object=object_name,
        procedure=spec.procedure,
        pose_x_m=spec.pose_x_m,
        grip_force_N=spec.grip_force_N,
        seed=spec.seed,
        status="failed",
        failure_reason=reason,
        pose_extra={"pose_y_m": spec.pose_y_m, "pose_angle_rad": spec.pose_angle_rad},
    )


class _Committer:
    """Checks each returned episode against its spec and commits it (in this process)."""

    def __init__(self, writer: DatasetWriter, object_name: str, bar) -> None:
        self.writer, self.object_name, self.bar = writer, object_name, bar
        self.n_run, self.n_failed, self.episode_wall, self.episode_cpu = 0, 0, 0.0, 0.0

    def __call__(self, spec: EpisodeSpec, result: tuple) -> None:
        record, signals = None, None
        if result[0] == "ok":
            _, record, signals, wall, cpu = result
            self.episode_wall += wall
            self.episode_cpu += cpu
            why = _mismatch(spec, record)
            if why:
                record, signals = _failed(spec, self.object_name, why), None
            elif record.status == "failed" and (signals is None or len(signals) < 2):
                signals = None  # failed before it recorded anything
        else:
            record = _failed(spec, self.object_name, result[1])
        try:
            self.writer.write_episode(record, signals)
        except ValueError as exc:  # invalid signals or record fields
            record = _failed(spec, self.object_name, f"invalid episode outcome: {exc}")
            self.writer.write_episode(record, None)
        self.n_run += 1
        self.n_failed += record.status == "failed"
        self.bar.advance(record.status == "failed")


def _mismatch(spec: EpisodeSpec, record) -> str | None:
    if not isinstance(record, EpisodeRecord):
        return f"episode function returned a {type(record).__name__}, not an EpisodeRecord"
    for name in ("episode_id", "procedure", "seed"):
        if getattr(record, name) != getattr(spec, name):
            return (
                f"episode function returned {name} {getattr(record, name)!r}, "
                f"expected {getattr(spec, name)!r}"
            )
    return None


class _Bar:
    """A rich progress bar with ETA (or nothing)."""

    def __init__(self, enabled: bool, total: int, skipped: int, where: str) -> None:
        self.progress = None
        self.failed = 0
        if enabled and total:
            self.progress = Progress(
                TextColumn("[bold]campaign[/] {task.description}"),
                BarColumn(),
                MofNCompleteColumn(),
                TextColumn("{task.fields[failed]} failed"),
                TimeElapsedColumn(),
                TextColumn("ETA"),
                TimeRemainingColumn(),
                transient=False,
            )
            note = f"({where}" + (f", {skipped} already done)" if skipped else ")")
            self.task = self.progress.add_task(note, total=total, failed=0)

    def __enter__(self):
        if self.progress is not None:
            self.progress.start()
        return self

    def __exit__(self, *exc) -> None:
        if self.progress is not None:
            self.progress.stop()

    def advance(self, failed: bool) -> None:
        self.failed += failed
        if self.progress is not None:
            self.progress.update(self.task, advance=1, failed=self.failed)


def _differences(old, new, where: str = "") -> list[str]:
    if isinstance(old, dict) and isinstance(new, dict):
        out = []
        for key in sorted(set(old) | set(new), key=str):
            out += _differences(old.get(key), new.get(key), f"{where}.{key}" if where else key)
        return out
    if isinstance(old, list) and isinstance(new, list) and len(old) == len(new):
        return [d for i, (a, b) in enumerate(zip(old, new, strict=True))
                for d in _differences(a, b, f"{where}[{i}]")]  # fmt: skip
    return [] if old == new else [f"{where or '<top>'}: {old!r} there, {new!r} now"]


def _check_same_campaign(out: Path, seed: int, identity: dict) -> None:
    """A resumed folder must hold this very campaign; say what differs if not."""
    camp = out / "campaign.json"
    if not camp.is_file():
        return
    try:
        old = json.loads(camp.read_bytes())["campaign"]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise CampaignConfigError(
            f"--out: {camp} is unreadable ({exc}); use another folder"
        ) from None
    new = json.loads(dumps_json({"seed": seed, "config": identity}))
    diffs = _differences({"seed": old.get("seed"), "config": old.get("config")}, new)
    if diffs:
        more = f" (and {len(diffs) - 3} more)" if len(diffs) > 3 else ""
        raise CampaignConfigError(
            f"--out: {out} holds a different campaign ({'; '.join(diffs[:3])}{more}); "
            "use another folder to run this one"
        )


@contextlib.contextmanager
def _locked(path: Path):
    path.mkdir(parents=True, exist_ok=True)
    fh = open(path / LOCK_FILE, "a+")  # noqa: SIM115 - held for the whole campaign
    try:
        try:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise CampaignLockedError(
                f"{path}: another campaign is running in this folder (lock {LOCK_FILE})"
            ) from None
        yield
    finally:
        fh.close()


def run_campaign(
    config: CampaignConfig,
    out_dir,
    *,
    workers: int | None = None,
    progress: bool = True,
    episode_fn=None,
    options=None,
    procedures=None,
    executor=None,
    address: str | None = None,
    specs=None,
) -> CampaignResult:
    """Run (or resume) every episode of ``config`` into the dataset folder ``out_dir``.

    Parameters
    ----------
    config : CampaignConfig
        The campaign (:func:`~affordance.campaign.load_campaign_config`,
        :func:`~affordance.campaign.default_campaign`).
    out_dir : str or Path
        Dataset folder; rerunning on it resumes.
    workers : int, optional
        Worker processes (default: ``config.workers``, 0 meaning one per core); for Ray,
        the episodes in flight at most (0: the cluster's CPUs, twice over).
    progress : bool
        Show a progress bar with ETA on the terminal.
    episode_fn : callable, optional
        ``episode_fn(spec, options=...) -> outcome`` with ``.record`` (an
        :class:`~affordance.dataset.EpisodeRecord`) and ``.signals`` (a 650 Hz DataFrame);
        a module-level function.  Default :func:`affordance.procedures.run_episode`;
        :func:`affordance.campaign.synthetic.synthetic_episode` is a dry run.
    options : dataclass, optional
        Passed to ``episode_fn`` (recorded in the dataset's campaign config).
    procedures : str or sequence of str, optional
        Run only these procedures' episodes (a separate dataset).
    executor : str, ExecutorConfig or Executor, optional
        Where the episodes run: ``"local"`` or ``"ray"`` (the config's ``executor:``
        settings otherwise), an :class:`~affordance.campaign.config.ExecutorConfig`, or an
        :class:`~affordance.campaign.executor.Executor` you opened (it is used and left
        open; its episode function and options are the campaign's).  Default: the
        config's (``local`` unless the YAML says otherwise).
    address : str, optional
        The Ray cluster to join (``executor="ray"`` only; overrides the config's).
    specs : list of EpisodeSpec, optional
        Run these episodes instead of the config's designs (one round of an adaptive
        campaign, :mod:`affordance.pipeline.adaptive`); the folder's identity is still
        the config's, so several calls with other specs fill one dataset.

    Raises
    ------
    CampaignConfigError
        Anything wrong with the config, object, selection or ``out_dir`` (nothing ran),
        or ``executor="ray"`` without Ray installed.
    CampaignLockedError
        Another campaign is running in ``out_dir``.
    WorkerStartError
        Worker processes cannot start, or the Ray cluster cannot be joined (nothing ran).
    ExecutorError
        Ray lost episodes it could not rerun (the others are committed: rerun to resume).
    """
    t_start = time.perf_counter()
    obj, specs = _specs(config, procedures, specs)
    choice = executor_choice(config, executor, address)
    if isinstance(choice, ExecutorConfig) and choice.kind == "ray":
        import_ray()  # not installed: say how, before touching the folder
    if isinstance(choice, Executor):
        episode_fn, options = _same_function(choice, episode_fn, options)
    episode_fn = default_episode_fn() if episode_fn is None else episode_fn
    if workers is None:
        workers = config.workers
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 0:
        raise CampaignConfigError(f"workers: expected a non-negative integer, got {workers!r}")
    identity = _identity(config, procedures, episode_fn, options)
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise CampaignConfigError(f"--out: {out} exists and is not a folder")
    with _locked(out):
        _check_same_campaign(out, config.seed, identity)
        writer = DatasetWriter(
            out, campaign_seed=config.seed, config=identity, object_info=object_info(config)
        )
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DatasetWarning)
            done = set(writer.completed_episode_ids(repair=True))
        repaired = tuple(writer.problems)
        todo = [s for s in specs if s.episode_id not in done]
        ran = _run_todo(writer, obj.name, todo, len(specs), progress,
                        (choice, episode_fn, options, workers))  # fmt: skip
        manifest = writer.finalize()
    rows = load(out, verify=False).events
    commit, n, kind = ran
    return CampaignResult(
        dataset_path=out,
        n_total=len(rows),
        n_completed=manifest["counts"]["completed"],
        n_failed=manifest["counts"]["failed"],
        n_skipped=len(specs) - len(todo),
        n_run=commit.n_run,
        failures=tuple((r.episode_id, r.failure_reason) for r in rows if r.status == "failed"),
        repaired=repaired,
        wall_time_s=time.perf_counter() - t_start,
        workers=n,
        episode_wall_time_s=commit.episode_wall,
        episode_cpu_time_s=commit.episode_cpu,
        executor=kind,
    )


def _specs(config: CampaignConfig, procedures, specs) -> tuple:
    """``(object, episodes)``: the campaign's planned episodes, or the given ``specs`` (one
    round of an adaptive campaign, which has no plan of its own)."""
    obj, planned = plan_campaign(config, procedures)
    if specs is None and config.adaptive is not None:
        raise CampaignConfigError(
            f"{config.source}: an adaptive campaign plans its episodes round by round: run "
            "it with affordance.pipeline.adaptive.run_adaptive_campaign (affordance campaign "
            "and affordance run do)"
        )
    return obj, planned if specs is None else _given(specs)


def _identity(config: CampaignConfig, procedures, episode_fn, options) -> dict:
    """What makes a dataset folder this campaign's (a resume must match it)."""
    not_identity = ("source", "workers", "executor")  # any executor gives the same dataset
    return {
        "campaign": {k: v for k, v in config.to_dict().items() if k not in not_identity},
        "procedures": None if procedures is None else list(_procedures(procedures)),
        "episode_fn": _qualname(episode_fn),
        "options": _options_dict(options),
    }


def _run_todo(writer, object_name: str, todo: list, n_specs: int, progress: bool, how):
    """Run the episodes ``todo`` on the executor ``how = (choice, episode_fn, options,
    workers)``, committing each to ``writer`` as it ends; ``(committer, slots, kind)``."""
    choice, episode_fn, options, workers = how
    with contextlib.ExitStack() as stack:
        ex = _opened(stack, choice, episode_fn, options, workers, len(todo)) if todo else None
        n, kind = (ex.slots, ex.kind) if ex is not None else (1, "local")
        where = ex.describe() if ex is not None else ""
        with _Bar(progress, len(todo), n_specs - len(todo), where) as bar:
            commit = _Committer(writer, object_name, bar)
            for spec, result in ex.map_unordered(todo) if ex is not None else ():
                commit(spec, result)
    return commit, n, kind


def executor_choice(config: CampaignConfig, executor, address):
    """The executor of a run: an opened :class:`Executor`, or an ``ExecutorConfig``."""
    if isinstance(executor, Executor):
        if address is not None:
            raise CampaignConfigError("address: give it to the executor you opened, not here")
        return executor
    base = config.executor
    if executor is None:
        cfg = base
    elif isinstance(executor, ExecutorConfig):
        cfg = executor
    elif isinstance(executor, str):
        if executor not in EXECUTORS:
            raise CampaignConfigError(
                f"--executor: unknown executor {executor!r}, expected one of {EXECUTORS}"
            )
        cfg = base if executor == base.kind else ExecutorConfig(executor, None, base.max_retries)
    else:
        raise CampaignConfigError(
            f"executor: expected 'local', 'ray', an ExecutorConfig or an Executor, got {executor!r}"
        )
    if address is not None:
        if cfg.kind != "ray":
            raise CampaignConfigError(
                f"--address: only the ray executor joins a cluster (executor is {cfg.kind!r}): "
                "add --executor ray"
            )
        cfg = dc.replace(cfg, address=address)
    return cfg


def _same_function(ex: Executor, episode_fn, options):
    """An opened executor's episode function and options (which must match any given)."""
    if episode_fn is not None and episode_fn is not ex.episode_fn:
        raise CampaignConfigError(
            f"episode_fn {episode_fn!r} differs from the executor's {ex.episode_fn!r}"
        )
    if options is not None and options != ex.options:
        raise CampaignConfigError(f"options {options!r} differ from the executor's {ex.options!r}")
    return ex.episode_fn, ex.options


def _opened(stack, choice, episode_fn, options, workers: int, n_todo: int) -> Executor:
    """Start the executor of ``choice`` for ``n_todo`` episodes (closed with ``stack``)."""
    if isinstance(choice, Executor):
        if hasattr(choice, "start"):
            choice.start()  # idempotent; the caller closes it
        return choice
    if choice.kind == "local":  # never more processes than episodes
        workers = max(1, min(workers or n_cores(), n_todo))
    return stack.enter_context(open_executor(choice, episode_fn, options, workers=workers))
