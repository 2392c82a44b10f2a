"""Campaign configuration: which procedures run at which grasp poses (seed 001 Sec. V-A/B).

A campaign is a YAML file (see ``procedures/campaign.yaml``)::

    seed: 0
    object: box                   # a station object name, or a path to your own sidecar YAML
    grip_force_N: 10.0            # default grip force of every design
    workers: 0                    # processes; 0 = one per core
    executor:                     # optional: where episodes run (default: local processes)
      kind: ray                   # local | ray (docs/CLUSTER.md)
      address: auto               # ray only: the cluster's head; omit to start Ray here
    designs:
      - procedure: sliding        # sliding | pushing | rotating | test_push
        count: 14
        layout: grid              # grid | random (seeded) | list
        pose_x_m: [-0.06, 0.06]   # range along x_O (^O x_H, seed 001 Eq. 7) or a list
      - procedure: test_push
        count: 10
        layout: random
        pose_x_m: [-0.06, 0.06]
        avoid_training: true      # keep test poses off the training grid

Further pose dimensions (``pose_y_m`` across the face, ``pose_angle_rad`` about x_H) and
``grip_force_N`` may be given per design as a range (grid / random) or a list, making N-D
designs.  Everything is validated before any simulation: an unknown procedure, a pose
outside the object, a negative grip force or a missing object file raises
:class:`CampaignConfigError` naming the field.
"""

from __future__ import annotations

import dataclasses as dc
import math
from pathlib import Path

import yaml

__all__ = [
    "EXECUTORS",
    "PROCEDURES",
    "TRAINING_PROCEDURES",
    "AdaptiveConfig",
    "CampaignConfig",
    "CampaignConfigError",
    "DesignConfig",
    "ExecutorConfig",
    "load_campaign_config",
]

PROCEDURES = ("sliding", "pushing", "rotating", "test_push")
LAYOUTS = ("grid", "random", "list")
POSE_FIELDS = ("pose_x_m", "pose_y_m", "pose_angle_rad")
#: Most episodes one design or adaptive count may ask for (a bound, not a goal).
MAX_EPISODES = 10_000
EXECUTORS = ("local", "ray")


class CampaignConfigError(ValueError):
    """A campaign configuration that cannot run; the message names the file and field."""


@dc.dataclass(frozen=True)
class DesignConfig:
    """One procedure's grasp-pose design.

    ``pose_x_m``, ``pose_y_m``, ``pose_angle_rad`` and ``grip_force_N`` are each ``None``
    (default value), a ``(low, high)`` range, or a list of values (``layout="list"``).
    """

    procedure: str
    count: int = 10
    layout: str = "grid"
    pose_x_m: tuple[float, ...] | None = None
    pose_y_m: tuple[float, ...] | None = None
    pose_angle_rad: tuple[float, ...] | None = None
    grip_force_N: tuple[float, ...] | None = None
    avoid_training: bool = False


#: Procedures whose slip values train a GP, in the order an adaptive round plans them.
TRAINING_PROCEDURES = ("sliding", "pushing", "rotating")


@dc.dataclass(frozen=True)
class AdaptiveConfig:
    """An adaptive campaign: the robot chooses its next grasp poses (``adaptive:`` in YAML).

    Round 0 runs ``initial[p]`` poses of each training procedure ``p`` on a grid over the
    pose range (``pose_x_m``, default: the poses the object and the holding hand allow,
    :func:`affordance.campaign.design.reachable_pose_range`) plus ``replicates[p]`` repeats
    of grid poses (they measure the extraction noise, :mod:`affordance.pipeline.noise`).
    Every later round fits the GPs and runs the ``batch_size`` poses where the latent band
    is widest relative to the signal (:mod:`affordance.pipeline.acquisition`), until no
    pose's ``2 sigma / mean`` exceeds ``target_band`` or the training episodes reach
    ``max_training_episodes``.  Then ``test_pushes`` test pushes, ``uncertain_share`` of
    them where the model is least sure and the rest at seeded random poses.
    """

    initial: tuple[tuple[str, int], ...] = (("sliding", 6), ("pushing", 5), ("rotating", 4))
    replicates: tuple[tuple[str, int], ...] = (("sliding", 2), ("pushing", 2), ("rotating", 1))
    pose_x_m: tuple[float, float] | None = None
    batch_size: int = 4
    max_training_episodes: int = 50
    target_band: float = 0.03
    test_pushes: int = 8
    uncertain_share: float = 0.5

    def count(self, table: str, procedure: str) -> int:
        """``initial`` / ``replicates`` count of ``procedure`` (0 when absent)."""
        return dict(getattr(self, table)).get(procedure, 0)

    def to_dict(self) -> dict:
        d = dc.asdict(self)
        d["initial"], d["replicates"] = dict(self.initial), dict(self.replicates)
        return d


@dc.dataclass(frozen=True)
class ExecutorConfig:
    """Where a campaign's episodes run (:mod:`affordance.campaign.executor`).

    ``kind``: ``"local"`` (default: worker processes on this machine) or ``"ray"`` (Ray
    tasks, ``docs/CLUSTER.md``).  ``address``: Ray only, the cluster to join (``"auto"``,
    ``"HOST:PORT"`` of the head, ``"ray://HOST:10001"``); ``None`` starts a private Ray on
    this machine (or joins ``RAY_ADDRESS`` if set).  ``max_retries``: Ray only, how often
    an episode whose worker process or node died is rerun (default 3, Ray's own default).
    Not part of the dataset's identity: the same campaign gives the same dataset on any
    executor, and a folder started on one resumes on the other.
    """

    kind: str = "local"
    address: str | None = None
    max_retries: int = 3

    def __post_init__(self) -> None:
        if self.kind not in EXECUTORS:
            raise CampaignConfigError(
                f"executor.kind: unknown executor {self.kind!r}, expected one of {EXECUTORS}"
            )
        if self.address is not None and (not isinstance(self.address, str) or not self.address):
            raise CampaignConfigError(
                f"executor.address: expected a Ray address such as 'auto' or 'HOST:6379', "
                f"got {self.address!r}"
            )
        if self.address is not None and self.kind != "ray":
            raise CampaignConfigError(
                f"executor.address: only the ray executor takes an address, got kind "
                f"{self.kind!r} with address {self.address!r}"
            )
        r = self.max_retries
        if isinstance(r, bool) or not isinstance(r, int) or r < 0:
            raise CampaignConfigError(
                f"executor.max_retries: expected a non-negative integer, got {r!r}"
            )


@dc.dataclass(frozen=True)
class CampaignConfig:
    """A whole campaign: object, seed, grip force, designs, parallelism, executor.

    ``designs``: fixed designs (seed 001's grid); ``adaptive``: an adaptive campaign
    (:class:`AdaptiveConfig`) run before the fixed designs, or None; ``executor``: where
    the episodes run (not part of the dataset's identity).
    """

    object: str = "box"
    seed: int = 0
    grip_force_N: float = 10.0
    workers: int = 0
    designs: tuple[DesignConfig, ...] = ()
    source: str = "<defaults>"
    executor: ExecutorConfig = dc.field(default_factory=ExecutorConfig)
    adaptive: AdaptiveConfig | None = None

    def to_dict(self) -> dict:
        d = dc.asdict(self)
        d["designs"] = [dc.asdict(x) for x in self.designs]
        if self.adaptive is None:
            d.pop("adaptive")  # a fixed campaign's identity is as before
        else:
            d["adaptive"] = self.adaptive.to_dict()
        return d


def _fail(source: str, field: str, message: str):
    raise CampaignConfigError(f"{source}: {field}: {message}")


def _number(source: str, field: str, value, *, minimum: float | None = None) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        _fail(source, field, f"expected a number, got {value!r}")
    x = float(value)
    if not math.isfinite(x):
        _fail(source, field, f"expected a finite number, got {value!r}")
    if minimum is not None and x < minimum:
        _fail(source, field, f"expected >= {minimum}, got {value!r}")
    return x


def _values(source: str, field: str, value, layout: str, *, minimum=None):
    if value is None:
        return None
    if isinstance(value, int | float) and not isinstance(value, bool):
        value = [value]
    if not isinstance(value, list | tuple) or not value:
        _fail(source, field, f"expected a [low, high] range or a list of values, got {value!r}")
    vals = tuple(_number(source, f"{field}[{i}]", v, minimum=minimum) for i, v in enumerate(value))
    if layout != "list" and len(vals) not in (1, 2):
        _fail(source, field, f"a {layout} design takes [low, high], got {len(vals)} values")
    if layout != "list" and len(vals) == 2 and vals[0] > vals[1]:
        _fail(source, field, f"range low must be <= high, got {list(vals)}")
    return vals


def _design(source: str, where: str, raw) -> DesignConfig:
    if not isinstance(raw, dict):
        _fail(source, where, f"expected a mapping, got {raw!r}")
    known = {f.name for f in dc.fields(DesignConfig)}
    for key in raw:
        if key not in known:
            _fail(source, f"{where}.{key}", f"unknown field (expected one of {sorted(known)})")
    proc = raw.get("procedure")
    if proc not in PROCEDURES:
        _fail(
            source,
            f"{where}.procedure",
            f"unknown procedure {proc!r}, expected one of {PROCEDURES}",
        )
    layout = raw.get("layout", "grid")
    if layout not in LAYOUTS:
        _fail(source, f"{where}.layout", f"unknown layout {layout!r}, expected one of {LAYOUTS}")
    count = raw.get("count", 10)
    if isinstance(count, bool) or not isinstance(count, int) or count < 1:
        _fail(source, f"{where}.count", f"expected a positive integer, got {count!r}")
    kw = {
        name: _values(source, f"{where}.{name}", raw.get(name), layout)
        for name in ("pose_x_m", "pose_y_m", "pose_angle_rad")
    }
    grip = _values(source, f"{where}.grip_force_N", raw.get("grip_force_N"), layout, minimum=0.0)
    if grip is not None and min(grip) <= 0:
        _fail(source, f"{where}.grip_force_N", f"expected positive grip forces, got {list(grip)}")
    avoid = raw.get("avoid_training", False)
    if not isinstance(avoid, bool):
        _fail(source, f"{where}.avoid_training", f"expected true or false, got {avoid!r}")
    return DesignConfig(
        procedure=proc, count=count, layout=layout, grip_force_N=grip, avoid_training=avoid, **kw
    )


def _count(source: str, field: str, value, lo: int, hi: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
        _fail(source, field, f"expected an integer in [{lo}, {hi}], got {value!r}")
    return int(value)


def _counts(source: str, field: str, raw, default, lo: int) -> tuple[tuple[str, int], ...]:
    if raw is None:
        return default
    if not isinstance(raw, dict):
        _fail(source, field, f"expected a mapping procedure: count, got {raw!r}")
    out = []
    for proc, n in raw.items():
        if proc not in TRAINING_PROCEDURES:
            _fail(source, f"{field}.{proc}", f"expected one of {TRAINING_PROCEDURES}")
        out.append((proc, _count(source, f"{field}.{proc}", n, lo, MAX_EPISODES)))
    return tuple(sorted(out, key=lambda pn: TRAINING_PROCEDURES.index(pn[0])))


def _adaptive(source: str, raw) -> AdaptiveConfig:
    where = "adaptive"
    if not isinstance(raw, dict):
        _fail(source, where, f"expected a mapping, got {raw!r}")
    known = {f.name for f in dc.fields(AdaptiveConfig)}
    for key in raw:
        if key not in known:
            _fail(source, f"{where}.{key}", f"unknown field (expected one of {sorted(known)})")
    base = AdaptiveConfig()
    initial = _counts(source, f"{where}.initial", raw.get("initial"), base.initial, 2)
    reps = _counts(source, f"{where}.replicates", raw.get("replicates"), base.replicates, 0)
    if {p for p, _ in initial} != set(TRAINING_PROCEDURES):
        _fail(source, f"{where}.initial", f"needs a count for each of {TRAINING_PROCEDURES}")
    pose = raw.get("pose_x_m")
    if pose is not None:
        pose = _values(source, f"{where}.pose_x_m", pose, "grid")
        if len(pose) != 2 or pose[0] >= pose[1]:
            _fail(source, f"{where}.pose_x_m", f"expected [low, high] with low < high, got {pose}")
    target = _number(source, f"{where}.target_band", raw.get("target_band", base.target_band))
    share = _number(source, f"{where}.uncertain_share",
                    raw.get("uncertain_share", base.uncertain_share))  # fmt: skip
    if not 0.0 < target < 1.0:
        _fail(source, f"{where}.target_band", f"expected a fraction in (0, 1), got {target!r}")
    if not 0.0 <= share <= 1.0:
        _fail(source, f"{where}.uncertain_share", f"expected a fraction in [0, 1], got {share!r}")
    cfg = AdaptiveConfig(
        initial=initial,
        replicates=reps,
        pose_x_m=pose,
        batch_size=_count(
            source, f"{where}.batch_size", raw.get("batch_size", base.batch_size), 1, 64
        ),
        max_training_episodes=_count(
            source,
            f"{where}.max_training_episodes",
            raw.get("max_training_episodes", base.max_training_episodes),
            3,
            MAX_EPISODES,
        ),
        target_band=target,
        test_pushes=_count(
            source,
            f"{where}.test_pushes",
            raw.get("test_pushes", base.test_pushes),
            0,
            MAX_EPISODES,
        ),
        uncertain_share=share,
    )
    n0 = sum(n for _, n in cfg.initial) + sum(n for _, n in cfg.replicates)
    if n0 > cfg.max_training_episodes:
        _fail(source, f"{where}.max_training_episodes",
              f"{cfg.max_training_episodes} is below round 0's {n0} episodes")  # fmt: skip
    return cfg


def campaign_from_dict(raw: dict, *, source: str = "<dict>") -> CampaignConfig:
    """Validate a parsed campaign mapping (the YAML's content)."""
    if not isinstance(raw, dict):
        _fail(source, "<top>", f"expected a mapping, got {type(raw).__name__}")
    known = {"object", "seed", "grip_force_N", "workers", "designs", "adaptive", "executor"}
    for key in raw:
        if key not in known:
            _fail(source, key, f"unknown field (expected one of {sorted(known)})")
    seed = raw.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        _fail(source, "seed", f"expected a non-negative integer, got {seed!r}")
    grip = _number(source, "grip_force_N", raw.get("grip_force_N", 10.0))
    if grip <= 0:
        _fail(source, "grip_force_N", f"expected a positive grip force in N, got {grip!r}")
    workers = raw.get("workers", 0)
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 0:
        _fail(source, "workers", f"expected a non-negative integer, got {workers!r}")
    obj = raw.get("object", "box")
    if not isinstance(obj, str) or not obj:
        _fail(source, "object", f"expected an object name or sidecar path, got {obj!r}")
    adaptive = None if raw.get("adaptive") is None else _adaptive(source, raw["adaptive"])
    designs_raw = raw.get("designs", [] if adaptive is not None else None)
    if not isinstance(designs_raw, list) or (not designs_raw and adaptive is None):
        _fail(source, "designs", "expected a non-empty list of procedure designs")
    designs = tuple(_design(source, f"designs[{i}]", d) for i, d in enumerate(designs_raw))
    if adaptive is not None and designs:
        _fail(source, "designs", "an adaptive campaign plans its own episodes: give either "
              "adaptive: or designs:, not both")  # fmt: skip
    return CampaignConfig(
        object=obj, seed=seed, grip_force_N=grip, workers=workers, designs=designs,
        source=source, adaptive=adaptive, executor=_executor(source, raw.get("executor")),
    )  # fmt: skip


def _executor(source: str, raw) -> ExecutorConfig:
    """The ``executor:`` section: ``local``, ``ray``, or a mapping of ExecutorConfig fields."""
    if raw is None:
        return ExecutorConfig()
    if isinstance(raw, str):
        raw = {"kind": raw}
    if not isinstance(raw, dict):
        _fail(source, "executor", f"expected 'local', 'ray' or a mapping, got {raw!r}")
    known = {f.name for f in dc.fields(ExecutorConfig)}
    for key in raw:
        if key not in known:
            _fail(source, f"executor.{key}", f"unknown field (expected one of {sorted(known)})")
    try:
        return ExecutorConfig(**raw)
    except CampaignConfigError as exc:
        raise CampaignConfigError(f"{source}: {exc}") from None


def load_campaign_config(path) -> CampaignConfig:
    """Read and validate a campaign YAML file."""
    path = Path(path)
    if not path.is_file():
        raise CampaignConfigError(f"{path}: no such campaign file")
    try:
        raw = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise CampaignConfigError(f"{path}: not valid YAML: {exc}") from exc
    return campaign_from_dict(raw, source=str(path))
