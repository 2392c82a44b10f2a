"""Campaign configuration: which procedures run at which grasp poses ([Vina] Sec. V-A/B).

A campaign is a YAML file (the default: ``affordance/campaign/default.yaml``, adaptive;
[Vina]'s fixed design: ``affordance/campaign/paper.yaml``)::

    seed: 0
    object: label_box             # a station object name, or a path to your own sidecar YAML
    grip_force_N: 10.0            # default grip force of every design
    workers: 0                    # processes; 0 = one per core
    executor:                     # optional: where episodes run (default: local processes)
      kind: ray                   # local | ray (docs/CLUSTER.md)
      address: auto               # ray only: the cluster's head; omit to start Ray here
    designs:
      - procedure: sliding        # sliding | pushing | rotating | test_push
        count: 14
        layout: grid              # grid | random (seeded) | list
        pose_x_m: [-0.06, 0.06]   # range along x_O (^O x_H, [Vina] Eq. 7) or a list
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
(``1e9`` and ``2.5E-3`` are numbers, not text).  The file is read by the project's one
typed configuration loader (:mod:`affordance._config`): the dataclasses below are the schema.
"""

from __future__ import annotations

import dataclasses as dc
from typing import Literal

from affordance._config import from_data, read_yaml
from affordance.station.hardware import LEFT_HAND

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


def _as_values(value) -> tuple[float, ...] | None:
    """A number is a one-value list."""
    return (value,) if isinstance(value, float) else value


_VALUES = {"yaml": float | tuple[float, ...] | None, "convert": _as_values}
"""A pose or grip field's file form: a number, a ``[low, high]`` range or a list."""


def hand_grip_range_N() -> tuple[float, float]:
    """``(0, max)``: grip forces the left hand can apply (``LEFT_HAND.max_force_N``, N)."""
    return 0.0, float(LEFT_HAND.max_force_N)


def _check_grip(fail, field: str, values) -> None:
    """Grip forces must lie in the hand's range (0, max] N."""
    lo, hi = hand_grip_range_N()
    bad = [v for v in values if not lo < v <= hi]
    if bad:
        fail(
            field,
            f"expected grip forces in ({lo:g}, {hi:g}] N (the left hand's range), got {bad[0]!r}",
        )


@dc.dataclass(frozen=True)
class DesignConfig:
    """One procedure's grasp-pose design.

    ``pose_x_m``, ``pose_y_m``, ``pose_angle_rad`` and ``grip_force_N`` are each ``None``
    (default value), a ``(low, high)`` range, or a list of values (``layout="list"``).
    ``count``: episodes (default 10; a list layout runs one per listed value).
    """

    procedure: Literal[PROCEDURES]
    count: int = dc.field(default=10, metadata={"range": (1, MAX_COUNT)})
    layout: Literal[LAYOUTS] = "grid"
    pose_x_m: tuple[float, ...] | None = dc.field(default=None, metadata=_VALUES)
    pose_y_m: tuple[float, ...] | None = dc.field(default=None, metadata=_VALUES)
    pose_angle_rad: tuple[float, ...] | None = dc.field(default=None, metadata=_VALUES)
    grip_force_N: tuple[float, ...] | None = dc.field(default=None, metadata=_VALUES)
    avoid_training: bool = False

    def checked(self, raw: dict, fail) -> DesignConfig:
        """Ranges and lists that fit the layout, grip forces the hand can apply, the count."""
        for name in (*POSE_FIELDS, "grip_force_N"):
            vals = getattr(self, name)
            if vals is None:
                continue
            if not vals:
                fail(name, f"expected a [low, high] range or a list of values, got {list(vals)}")
            if self.layout != "list" and len(vals) not in (1, 2):
                fail(name, f"a {self.layout} design takes [low, high], got {len(vals)} values")
            if self.layout != "list" and len(vals) == 2 and vals[0] > vals[1]:
                fail(name, f"range low must be <= high, got {list(vals)}")
        for i, v in enumerate(self.grip_force_N or ()):
            if v < 0.0:
                fail(f"grip_force_N[{i}]", f"expected >= 0.0, got {v!r}")
        if self.grip_force_N is not None:
            _check_grip(fail, "grip_force_N", self.grip_force_N)
        return dc.replace(self, count=self._count(raw, fail))

    def _count(self, raw: dict, fail) -> int:
        fields = (*POSE_FIELDS, "grip_force_N")
        lengths = {len(v) for v in map(self.__getattribute__, fields) if v and len(v) > 1}
        if self.layout == "list" and len(lengths) > 1:
            fail("", f"a list layout needs lists of equal length, got {sorted(lengths)}")
        n_list = lengths.pop() if lengths else 1
        if "count" not in raw:
            return n_list if self.layout == "list" else self.count
        if self.layout == "list" and self.count != n_list:
            fail(
                "count",
                f"a list layout runs one episode per listed value: "
                f"{n_list} value(s), but count is {self.count}",
            )
        return self.count


#: Procedures whose slip values train a GP, in the order an adaptive round plans them.
TRAINING_PROCEDURES = ("sliding", "pushing", "rotating")


def _pairs(counts: dict) -> tuple[tuple[str, int], ...]:
    """``{procedure: count}`` as pairs in :data:`TRAINING_PROCEDURES` order."""
    return tuple(sorted(counts.items(), key=lambda pn: TRAINING_PROCEDURES.index(pn[0])))


def _counts(low: int) -> dict:
    return {
        "yaml": dict[Literal[TRAINING_PROCEDURES], int],
        "convert": _pairs,
        "range": (low, MAX_COUNT),
    }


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

    initial: tuple[tuple[str, int], ...] = dc.field(
        default=(("sliding", 6), ("pushing", 5), ("rotating", 4)), metadata=_counts(2)
    )
    replicates: tuple[tuple[str, int], ...] = dc.field(
        default=(("sliding", 2), ("pushing", 2), ("rotating", 1)), metadata=_counts(0)
    )
    pose_x_m: tuple[float, float] | None = None
    batch_size: int = dc.field(default=4, metadata={"range": (1, 64)})
    max_training_episodes: int = dc.field(default=50, metadata={"range": (3, MAX_COUNT)})
    target_band: float = 0.03
    test_pushes: int = dc.field(default=8, metadata={"range": (0, MAX_COUNT)})
    uncertain_share: float = 0.5

    def checked(self, raw: dict, fail) -> AdaptiveConfig:
        """Every training procedure in round 0, fractions in range, a budget round 0 fits."""
        if {p for p, _ in self.initial} != set(TRAINING_PROCEDURES):
            fail("initial", f"needs a count for each of {TRAINING_PROCEDURES}")
        pose = self.pose_x_m
        if pose is not None and pose[0] >= pose[1]:
            fail("pose_x_m", f"expected [low, high] with low < high, got {pose}")
        if not 0.0 < self.target_band < 1.0:
            fail("target_band", f"expected a fraction in (0, 1), got {self.target_band!r}")
        if not 0.0 <= self.uncertain_share <= 1.0:
            fail("uncertain_share", f"expected a fraction in [0, 1], got {self.uncertain_share!r}")
        n0 = sum(n for _, n in self.initial) + sum(n for _, n in self.replicates)
        if n0 > self.max_training_episodes:
            fail("max_training_episodes",
                 f"{self.max_training_episodes} is below round 0's {n0} episodes")  # fmt: skip
        return self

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


def _executor(raw) -> ExecutorConfig:
    """The ``executor:`` section: ``local``, ``ray``, or a mapping of ExecutorConfig fields."""
    if raw is None:
        return ExecutorConfig()
    return ExecutorConfig(kind=raw) if isinstance(raw, str) else raw


@dc.dataclass(frozen=True)
class CampaignConfig:
    """A whole campaign: object, seed, grip force, designs, parallelism, executor.

    ``designs``: fixed designs ([Vina]'s grid); ``adaptive``: an adaptive campaign
    (:class:`AdaptiveConfig`) run before the fixed designs, or None; ``executor``: where
    the episodes run (not part of the dataset's identity).
    """

    object: str = "label_box"
    seed: int = dc.field(default=0, metadata={"range": (0, None)})
    grip_force_N: float = 10.0
    workers: int = dc.field(default=0, metadata={"range": (0, None)})
    designs: tuple[DesignConfig, ...] = ()
    source: str = dc.field(default="<defaults>", metadata={"yaml": None})
    executor: ExecutorConfig = dc.field(
        default_factory=ExecutorConfig,
        metadata={"yaml": Literal[EXECUTORS] | ExecutorConfig | None, "convert": _executor},
    )
    adaptive: AdaptiveConfig | None = None

    def checked(self, raw: dict, fail) -> CampaignConfig:
        """A grip force the hand can apply; designs or an adaptive section; bounded size."""
        if not self.object:
            fail("object", f"expected an object name or sidecar path, got {self.object!r}")
        _check_grip(fail, "grip_force_N", (self.grip_force_N,))
        if not self.designs and self.adaptive is None:
            fail("designs", "expected a non-empty list of procedure designs")
        if self.adaptive is not None and self.designs:
            fail("designs", "an adaptive campaign plans its own episodes: give either "
                 "adaptive: or designs:, not both")  # fmt: skip
        total = sum(d.count for d in self.designs)
        if total > MAX_EPISODES:
            fail("designs", f"{total} episodes in all, more than {MAX_EPISODES}")
        return self

    def to_dict(self) -> dict:
        d = dc.asdict(self)
        d["designs"] = [dc.asdict(x) for x in self.designs]
        if self.adaptive is None:
            d.pop("adaptive")  # a fixed campaign's identity is as before
        else:
            d["adaptive"] = self.adaptive.to_dict()
        return d


def campaign_from_dict(raw: dict, *, source: str = "<dict>") -> CampaignConfig:
    """Validate a parsed campaign mapping (the YAML's content)."""
    config = from_data(CampaignConfig, raw, source=source, error=CampaignConfigError)
    return dc.replace(config, source=source)


def load_campaign_config(path) -> CampaignConfig:
    """Read and validate a campaign YAML file (:func:`affordance._config.read_yaml`)."""
    raw = read_yaml(path, error=CampaignConfigError, what="campaign")
    return campaign_from_dict(raw, source=str(path))
