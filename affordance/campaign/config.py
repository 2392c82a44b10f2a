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
designs; a ``list`` design runs one episode per listed value (``count``, if given, must
equal the number of values).  Everything is validated before any simulation: an unknown
procedure, a pose outside the object, a grip force outside the hand's range (0, 40 N]
(``LEFT_HAND.max_force_N``), more than :data:`MAX_COUNT` episodes in a design or
:data:`MAX_EPISODES` in all, a missing object file, and in the YAML a duplicated key raise
:class:`CampaignConfigError` naming the field.  Numbers are read as YAML 1.2 writes them
(``1e9`` and ``2.5E-3`` are numbers, not text).
"""

from __future__ import annotations

import dataclasses as dc
import math
import re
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
MAX_COUNT = 10_000
"""Most episodes one design may ask for (about 14 h of simulation at ~5 s per episode)."""
MAX_EPISODES = 100_000
"""Most episodes a whole campaign may ask for."""
LAYOUTS = ("grid", "random", "list")
POSE_FIELDS = ("pose_x_m", "pose_y_m", "pose_angle_rad")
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
    pose's ``2 sigma / mean`` exceeds ``target_band`` (the band more episodes can narrow:
    without the GP's systematic floor) or the training episodes reach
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


def hand_grip_range_N() -> tuple[float, float]:
    """``(0, max)``: grip forces the left hand can apply (``LEFT_HAND.max_force_N``, N)."""
    from affordance.station.hardware import LEFT_HAND  # imports pydrake: only when checking

    return 0.0, float(LEFT_HAND.max_force_N)


def _grip(source: str, field: str, values) -> None:
    """Grip forces must lie in the hand's range (0, max] N."""
    lo, hi = hand_grip_range_N()
    bad = [v for v in values if not lo < v <= hi]
    if bad:
        _fail(
            source,
            field,
            f"expected grip forces in ({lo:g}, {hi:g}] N (the left hand's range), got {bad[0]!r}",
        )


def _count(source: str, where: str, raw: dict, layout: str, kw: dict, grip) -> int:
    """The design's episode count: bounded; a list layout runs one per listed value."""
    lengths = {len(v) for v in (*kw.values(), grip) if v is not None and len(v) > 1}
    if layout == "list" and len(lengths) > 1:
        _fail(source, where, f"a list layout needs lists of equal length, got {sorted(lengths)}")
    n_list = lengths.pop() if lengths else 1
    if "count" not in raw:
        return n_list if layout == "list" else 10
    count = raw["count"]
    if isinstance(count, bool) or not isinstance(count, int) or not 1 <= count <= MAX_COUNT:
        _fail(source, f"{where}.count", f"expected an integer in [1, {MAX_COUNT}], got {count!r}")
    if layout == "list" and count != n_list:
        _fail(
            source,
            f"{where}.count",
            f"a list layout runs one episode per listed value: "
            f"{n_list} value(s), but count is {count}",
        )
    return count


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
    kw = {
        name: _values(source, f"{where}.{name}", raw.get(name), layout)
        for name in ("pose_x_m", "pose_y_m", "pose_angle_rad")
    }
    grip = _values(source, f"{where}.grip_force_N", raw.get("grip_force_N"), layout, minimum=0.0)
    if grip is not None:
        _grip(source, f"{where}.grip_force_N", grip)
    count = _count(source, where, raw, layout, kw, grip)
    avoid = raw.get("avoid_training", False)
    if not isinstance(avoid, bool):
        _fail(source, f"{where}.avoid_training", f"expected true or false, got {avoid!r}")
    return DesignConfig(
        procedure=proc, count=count, layout=layout, grip_force_N=grip, avoid_training=avoid, **kw
    )


def _int_in(source: str, field: str, value, lo: int, hi: int) -> int:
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
        out.append((proc, _int_in(source, f"{field}.{proc}", n, lo, MAX_COUNT)))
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
        batch_size=_int_in(
            source, f"{where}.batch_size", raw.get("batch_size", base.batch_size), 1, 64
        ),
        max_training_episodes=_int_in(
            source,
            f"{where}.max_training_episodes",
            raw.get("max_training_episodes", base.max_training_episodes),
            3,
            MAX_COUNT,
        ),
        target_band=target,
        test_pushes=_int_in(
            source,
            f"{where}.test_pushes",
            raw.get("test_pushes", base.test_pushes),
            0,
            MAX_COUNT,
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
    _grip(source, "grip_force_N", (grip,))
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
    total = sum(d.count for d in designs)
    if total > MAX_EPISODES:
        _fail(source, "designs", f"{total} episodes in all, more than {MAX_EPISODES}")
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


class StrictLoader(yaml.SafeLoader):
    """PyYAML's safe loader with YAML 1.2 floats (``1e9``) and duplicated keys as errors.

    PyYAML implements YAML 1.1, whose floats need a dot and a signed exponent (``1.0e+9``):
    ``1e9`` would be the *string* "1e9".  A duplicated key would silently drop the first
    value (a whole ``designs:`` block).
    """

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            seen = {}
            for key_node, _ in node.value:
                key = self.construct_object(key_node, deep=True)
                if isinstance(key, list | dict):  # unhashable: let PyYAML's own check report it
                    continue
                if key in seen:
                    mark = key_node.start_mark
                    raise yaml.constructor.ConstructorError(
                        None,
                        None,
                        f"duplicated key {key!r} (first on line {seen[key] + 1}; a "
                        "duplicate would silently replace the first)",
                        mark,
                    )
                seen[key] = key_node.start_mark.line
        return super().construct_mapping(node, deep=deep)


StrictLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:\.[0-9]+|[0-9][0-9_]*(?:\.[0-9_]*)?)[eE][-+]?[0-9]+$"),
    list("-+.0123456789"),
)


def _yaml_problem(exc: yaml.YAMLError) -> str:
    """One line: PyYAML's problem and where it is (line and column, 1-based)."""
    mark = getattr(exc, "problem_mark", None)
    problem = getattr(exc, "problem", None) or str(exc)
    where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
    return " ".join(f"{problem}{where}".split())


def load_campaign_config(path) -> CampaignConfig:
    """Read and validate a campaign YAML file (:class:`StrictLoader`)."""
    path = Path(path)
    if not path.is_file():
        raise CampaignConfigError(f"{path}: no such campaign file")
    try:
        raw = yaml.load(path.read_text(), Loader=StrictLoader)
    except yaml.YAMLError as exc:
        raise CampaignConfigError(f"{path}: not valid YAML: {_yaml_problem(exc)}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise CampaignConfigError(f"{path}: unreadable ({exc})") from None
    return campaign_from_dict(raw, source=str(path))
