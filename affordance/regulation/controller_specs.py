"""Which grip controller a regulation scenario runs, and its settings: one config per controller.

:data:`ControllerSpec` is a tagged union of the per-controller configs below (the tag is the
class's ``KIND``, a YAML file's ``kind:`` key, :mod:`affordance._config`); each holds only its
own controller's settings, with the published value as the default.  A scenario's tuning of a
controller (the quick lift's peak hold, the pour's sliding margin) is that scenario's preset,
a complete spec (:func:`affordance.regulation.lift.lift_controller`,
:func:`affordance.regulation.pour.pour_controller`), not a hole in the spec to fill.
:func:`controller_spec` makes one by name,
:func:`affordance.regulation.controllers.make_controller` the controller.  The measurements
behind the scenarios' choices: docs/experiments/regulation_tuning.md.
"""

from __future__ import annotations

import dataclasses as dc
from typing import ClassVar, Literal, Union

from affordance._validation import as_nonnegative, as_positive
from affordance.control.slip import WRIST_NOISE_STD_TAU_NM, HoldGate, PeakHold

__all__ = [
    "CONTROLLER_SPECS",
    "WRIST_NOISE_STD_TAU_NM",
    "ConstantSpec",
    "ControlledSlidingSpec",
    "ControllerSpec",
    "GsmPISpec",
    "HoldGate",
    "PIDSpec",
    "PeakHold",
    "RampSpec",
    "SlipAvoidanceSpec",
    "SlipAvoidanceUKFSpec",
    "controller_spec",
]

MAX_FORCE_N = 40.0
"""Command limit of every controller: the left hand's maximum grip, N."""

PID_TARGET_FACTOR = 1.3
"""The PID baseline's target over the grip model's f_nLS (1.1 lets the growing load drop the
box; docs/experiments/regulation_tuning.md)."""


class _Spec:
    KIND: ClassVar[str]

    @property
    def name(self) -> str:
        """The controller's name (:data:`CONTROLLER_SPECS`' tag)."""
        return self.KIND

    def _check_common(self) -> None:
        as_positive("max_force_N", self.max_force_N)


@dc.dataclass(frozen=True)
class GsmPISpec(_Spec):
    """``gsm_pi``: PI on the grasp stability margin R_y ([Bogaard] Sec. III-H).

    ``setpoint``: R_y target in (-1, 1) (0.40, [Bogaard]'s; the grip over the minimum is about
    ``(1 - R_y)^(-1/1.24)`` for a torsion load).  ``tuning``: ``"log"`` (default, the
    log-grip PI retuned for the station, :data:`~affordance.regulation.controllers.GSM_LOG_GAINS`)
    or ``"seed000"`` ([Bogaard]'s gains in newtons).  ``gains``: overrides of the tuning's
    :class:`~affordance.control.gsm_pi.GsmPIConfig` fields.  ``grip``: the grip R_y is
    evaluated at, ``"measured"`` (default: the servo's effort, [Bogaard]'s current) or the PI's
    own last ``"command"``.
    """

    KIND: ClassVar[str] = "gsm_pi"
    setpoint: float = 0.40
    tuning: Literal["log", "seed000"] = "log"
    gains: dict[str, float] = dc.field(default_factory=dict)
    grip: Literal["measured", "command"] = "measured"
    max_force_N: float = MAX_FORCE_N

    def __post_init__(self) -> None:
        self._check_common()
        if not -1.0 < self.setpoint < 1.0:
            raise ValueError(f"gsm_pi setpoint must be in (-1, 1), got {self.setpoint!r}")
        if self.tuning not in ("seed000", "log"):
            raise ValueError(f"gsm_pi tuning must be 'seed000' or 'log', got {self.tuning!r}")
        if self.grip not in ("measured", "command"):
            raise ValueError(f"gsm_pi grip must be 'measured' or 'command', got {self.grip!r}")


@dc.dataclass(frozen=True)
class SlipAvoidanceSpec(_Spec):
    """``slip_avoidance``: ``alpha_s f_nLS + alpha_d |C_d omega_hat|`` ([Costanzo] Eqs. 12-14).

    ``alpha_s``: static safety gain (1.1, [Costanzo]).  ``observer_filter_s``: low-pass of the
    torque the LuGre observer reads, s (0: [Costanzo]; the observer differentiates its input's
    noise; > 0: the controller's :class:`~affordance.control.slip.ObserverFilter` stage).
    ``hold``: the reference's :class:`~affordance.control.slip.PeakHold` stage (None:
    [Costanzo] as published; its gate is a :class:`~affordance.control.slip.HoldGate`).
    """

    KIND: ClassVar[str] = "slip_avoidance"
    alpha_s: float = 1.1
    observer_filter_s: float = 0.0
    hold: PeakHold | None = None
    max_force_N: float = MAX_FORCE_N

    def __post_init__(self) -> None:
        self._check_common()
        as_positive("alpha_s", self.alpha_s)
        as_nonnegative("observer_filter_s", self.observer_filter_s)


@dc.dataclass(frozen=True)
class SlipAvoidanceUKFSpec(_Spec):
    """``slip_avoidance_ukf``: slipping avoidance with the UKF observer
    (:mod:`affordance.control.ukf`; the UKF's noise model takes the observer filter's place).
    ``alpha_s`` and ``hold`` as in :class:`SlipAvoidanceSpec`; ``omega_walk_std``: the UKF's
    random walk of omega, rad/s per sqrt(s) (None: the UKF's own default,
    :data:`affordance.control.ukf.UKF_OMEGA_WALK_STD`).
    """

    KIND: ClassVar[str] = "slip_avoidance_ukf"
    alpha_s: float = 1.1
    hold: PeakHold | None = None
    omega_walk_std: float | None = None
    max_force_N: float = MAX_FORCE_N

    def __post_init__(self) -> None:
        self._check_common()
        as_positive("alpha_s", self.alpha_s)
        if self.omega_walk_std is not None:
            as_positive("omega_walk_std", self.omega_walk_std)


@dc.dataclass(frozen=True)
class ControlledSlidingSpec(_Spec):
    """``controlled_sliding``: first-order descent to ``margin f_t / mu`` ([Costanzo] Eq. 15).

    ``margin``: 1 (default, [Costanzo]: the virtual surface's translational limit at the
    nominal static coefficient); more keeps a turning patch from sliding down the pads.
    """

    KIND: ClassVar[str] = "controlled_sliding"
    margin: float = 1.0
    max_force_N: float = MAX_FORCE_N

    def __post_init__(self) -> None:
        self._check_common()
        as_positive("sliding_margin", self.margin)


@dc.dataclass(frozen=True)
class PIDSpec(_Spec):
    """``pid``: dead-zone PID on the target ``target_factor f_nLS`` ([USDConvNet] Sec. 3.3).

    ``feedforward``: True (default), the target plus the PID's trim (a gripper with its own
    force loop, like the station's); False, [USDConvNet]'s absolute form.  ``target_factor``:
    :data:`PID_TARGET_FACTOR`.
    """

    KIND: ClassVar[str] = "pid"
    feedforward: bool = True
    target_factor: float = PID_TARGET_FACTOR
    max_force_N: float = MAX_FORCE_N

    def __post_init__(self) -> None:
        self._check_common()
        as_positive("pid_target_factor", self.target_factor)


@dc.dataclass(frozen=True)
class ConstantSpec(_Spec):
    """``constant``: a constant grip, N (None, the default: the baseline "just sufficient
    for the initial load", which each scenario computes from its ground truth)."""

    KIND: ClassVar[str] = "constant"
    force_N: float | None = None
    max_force_N: float = MAX_FORCE_N

    def __post_init__(self) -> None:
        self._check_common()
        if self.force_N is not None:
            as_nonnegative("constant_force_N", self.force_N)


@dc.dataclass(frozen=True)
class RampSpec(_Spec):
    """``ramp``: a linear release at ``rate_N_per_s`` (5 N/s; [Bogaard] Sec. III-G's pivoting)."""

    KIND: ClassVar[str] = "ramp"
    rate_N_per_s: float = 5.0
    max_force_N: float = MAX_FORCE_N

    def __post_init__(self) -> None:
        self._check_common()
        as_positive("ramp_rate_N_per_s", self.rate_N_per_s)


ControllerSpec = Union[  # noqa: UP007 - a runtime union the config loader reads
    GsmPISpec,
    SlipAvoidanceSpec,
    SlipAvoidanceUKFSpec,
    ControlledSlidingSpec,
    PIDSpec,
    ConstantSpec,
    RampSpec,
]
"""One controller's config; the tag is ``spec.name`` (``KIND``)."""

CONTROLLER_SPECS: dict[str, type] = {c.KIND: c for c in ControllerSpec.__args__}
"""Config class by controller name."""


def controller_spec(name: str, **settings) -> ControllerSpec:
    """The config of controller ``name`` with ``settings`` (its own fields only)."""
    if name not in CONTROLLER_SPECS:
        raise ValueError(f"controller must be one of {', '.join(CONTROLLER_SPECS)}, got {name!r}")
    cls = CONTROLLER_SPECS[name]
    fields = {f.name for f in dc.fields(cls)}
    unknown = sorted(set(settings) - fields)
    if unknown:
        raise ValueError(f"{name} has no setting {unknown[0]!r} (its settings: {sorted(fields)})")
    return cls(**settings)
