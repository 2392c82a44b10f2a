"""The controllers a regulation scenario can run, by name, on one grip model.

``make_controller(spec, model, initial_force_N)`` returns a
:class:`~affordance.control.base.GripController` for
:class:`~affordance.control.drake_systems.GripControllerSystem`:

==================== ======================================================================
name                 controller
==================== ======================================================================
``gsm_pi``           PI on R_y at 40 % (seed 000 Sec. III-H; :class:`GsmPIController`)
``slip_avoidance``   ``alpha_s f_nLS + alpha_d |C_d omega_hat|`` (seed 002 Eqs. 12-14)
``slip_avoidance_ukf`` the same with the UKF observer (scalar, :mod:`affordance.control.ukf`)
``controlled_sliding`` first-order descent to ``f_t / mu`` (seed 002 Eq. 15)
``pid``              dead-zone PID on the target ``1.3 f_nLS`` (seed 004 Sec. 3.3)
``constant``         a constant grip (the baseline "just sufficient for the initial load")
``ramp``             a linear release at a fixed rate (seed 000 Sec. III-G's pivoting)
==================== ======================================================================

Every model-based controller gets its bounds from the same :class:`TwoPadGripModel` (the
virtual limit surface of the two pads at the controller's friction coefficient).  The
published gains are used as :mod:`affordance.control` rescales them; only the force limits
are the left hand's (40 N) and the GSM PI's offset ``base_force_N`` is the grip at the
switch (bumpless start).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from affordance._validation import as_nonnegative, as_positive
from affordance.control import (
    ControlledSlidingConfig,
    ControlledSlidingController,
    DeadZonePIDConfig,
    DeadZonePIDController,
    GripController,
    GsmPIConfig,
    GsmPIController,
    SlipAvoidanceConfig,
    SlipAvoidanceController,
)
from affordance.regulation.grip_model import TwoPadGripModel

__all__ = [
    "CONTROLLERS",
    "GSM_LOG_GAINS",
    "PID_TARGET_FACTOR",
    "WRIST_NOISE_STD_F_T_N",
    "WRIST_NOISE_STD_TAU_NM",
    "ConstantGripController",
    "ControllerSpec",
    "RampDownController",
    "make_controller",
]

#: The station tuning of ``gsm_pi`` (``ControllerSpec.gsm_tuning = "log"``, the default): the
#: PI on ``ln F`` (:mod:`affordance.control.gsm_pi`, "Log-grip form"), where the plant gain
#: is ``dR_y / d ln F = k (1 - R_y) ~ 0.74`` at the 40 % set-point whatever the grip.
#: Seed 000's gains converted at its ~5 N operating point are Kp 1.17, Ki 0.47 /s on ln F
#: (``GsmPIConfig.log_grip_from_seed000``): a loop gain of 0.9 and an integral time constant of
#: ~5 s, made for a cup filled by hand.  The station's loads arrive in 20 ms (the lift), so:
#: Kp 6 (loop gain 4.4: 82 % of a margin drop corrected at once), Ki 30 /s (integral time
#: constant (1 + 4.4) / (30 x 0.74) = 0.24 s), the input low-pass 5 ms instead of 20 ms (phase
#: at the ~100-200 rad/s crossover, with the gripper's 4 ms and one sample of delay), the
#: error clamped to 2 (R_y is unbounded below far outside the surface).  Measured, seed 0,
#: uniform box (max slip, max rotation, mean grip / minimum): seed 000's gains drop it in the
#: lift (0.5 rad) and let it turn 0.15-1.2 rad under the growing load; with Kp 3, Ki 10, 20 ms
#: the load holds (mass: 0.009 mm, 1.39x) but the fast lift drops; with these gains lift
#: slow 0.016 mm / 0.007 rad / 1.65x, fast 0.030 mm / 0.010 rad / 1.61x, load mass 0.008 mm
#: / 1.44x, torque 0.006 mm / 1.47x.  The margin costs the grip by design: at R_y = r the grip
#: over the minimum is ``(1 - r)^(-1/k)`` for a torsion load (``k`` = 1.238, the pads' torque
#: exponent; ``1 / (1 - r)`` for a pure force), 1.50x at seed 000's 0.4, 1.20x at 0.2, 1.14x at
#: 0.15 (the loads here are torsion-dominated: the pads' model gives 1.48-1.50x, 1.18-1.20x,
#: 1.13-1.14x).  Measured (seed 0, uniform box; mean grip over the minimum, max rotation):
#: load mass / torque 1.44 / 1.47x at 0.4, 1.16 / 1.17x at 0.2, 1.11 / 1.12x at 0.15 (all
#: held, slip <= 0.021 mm, rotation <= 0.019 rad); quick lift slow / fast (R_y at the command,
#: :data:`affordance.regulation.lift.LIFT_GSM_GRIP`) 1.43 / 1.37x at 0.4 (0.010 / 0.024 rad),
#: 1.30 / 1.30x at 0.3 (0.019 / 0.043 rad), 1.27 / 1.31x at 0.2 (0.043 / 0.092 rad), 0.25
#: turns the box 0.23 rad in the fast lift.  So a lower set-point meets 1.25x under the growing
#: load but not in the lift, where the margin is what carries the lift-off; the default stays
#: seed 000's 0.4 (``ControllerSpec.gsm_setpoint``, ``affordance regulate --set-point``).
GSM_LOG_GAINS = {
    "log_grip": True,
    "kp_N": 6.0,
    "ki_N_per_s": 30.0,
    "error_clamp": 2.0,
    "filter_time_constant_s": 0.005,
}

#: The wrist sensor's noise std as the controllers see it at the grasp centre (no wrench
#: filter): force ``sqrt(0.03^2 + 0.0625^2 / 12) = 0.035 N`` (the Mini45's noise and 1/16 N
#: quantization), torsion 4.2 mN m (:data:`affordance.control.ukf.UKF_MEASUREMENT_STD_NM`:
#: that force over the 0.12 m from the sensor, with the torque channel's own).  Datasheet
#: numbers, for slipping avoidance's noise-aware hold (``ControllerSpec.hold_noise_sigmas``,
#: ``transient_sigmas``).
WRIST_NOISE_STD_F_T_N = 0.035
WRIST_NOISE_STD_TAU_NM = 4.2e-3


def _noise_settings(spec) -> dict:
    """Slipping avoidance's noise-aware hold settings of ``spec`` (the wrist's noise std with
    them); nothing when both are off."""
    n = spec.hold_noise_sigmas or 0.0
    k_t = spec.transient_sigmas or 0.0
    if n <= 0.0 and k_t <= 0.0:
        return {}
    hold = {} if spec.transient_hold_s is None else {"transient_hold_s": spec.transient_hold_s}
    return {
        "hold_noise_sigmas": n,
        "transient_sigmas": k_t,
        **hold,
        "noise_std_f_t_N": WRIST_NOISE_STD_F_T_N,
        "noise_std_tau_n_Nm": (
            WRIST_NOISE_STD_TAU_NM if spec.noise_std_tau_n_Nm is None else spec.noise_std_tau_n_Nm
        ),
    }


#: The PID baseline's target over the grip model's f_nLS (``ControllerSpec.pid_target_factor``).
#: The target is the minimum grip of the controllers' bound (the pads' model at the nominal mu,
#: or a learned model's lower bound, ``learned_model``) times this factor, the PID in its
#: feed-forward form (``pid_feedforward``): at 1.1 (slipping avoidance's alpha_s) the PID's
#: trim ``Kp (target - measured)`` undershoots the target when it takes over from a higher grip
#: and the growing load (a) drops the box; at 1.3 it holds (a) (mass 0.011 mm / 1.29x, torque
#: 0.008 mm / 1.29x) and the slow lift (0.030 mm / 1.26x); the fast lift does not drop but
#: turns 0.29 rad: without a peak hold the grip follows the load down when the grasp starts
#: to slip (measured, seed 0).
PID_TARGET_FACTOR = 1.3

CONTROLLERS = (
    "gsm_pi",
    "slip_avoidance",
    "slip_avoidance_ukf",
    "controlled_sliding",
    "pid",
    "constant",
    "ramp",
)
"""Names accepted by :func:`make_controller`."""


class ConstantGripController(GripController):
    """Commands ``force_N`` whatever it measures (NaN input: fault flag, same command).

    >>> c = ConstantGripController(4.0)
    >>> c.step_wrench([0, 1, 2, 0.01, 0, 0], 1 / 650)
    4.0
    """

    _STATE = ()

    def __init__(self, force_N: float) -> None:
        self.force_N = float(as_nonnegative("force_N", force_N))
        self.reset()

    def reset(self, initial_force_N: float | None = None) -> None:
        self._reset_common(self.force_N)

    def step_wrench(self, wrench_H, dt_s: float, grip_force_N: float | None = None) -> float:
        self._check_dt(dt_s)
        if not all(math.isfinite(float(v)) for v in wrench_H):
            return self._hold()
        self.fault = False
        return self.command_N


class RampDownController(GripController):
    """Lowers the grip linearly at ``rate_N_per_s`` from the grip it is reset with, to
    ``min_force_N`` (seed 000: "the grip force was gradually decreased").

    >>> r = RampDownController(10.0)
    >>> r.reset(5.0)
    >>> round(r.step_wrench([0.0] * 6, 0.1), 6)
    4.0
    """

    _STATE = ()

    def __init__(self, rate_N_per_s: float, min_force_N: float = 0.0) -> None:
        self.rate_N_per_s = float(as_positive("rate_N_per_s", rate_N_per_s))
        self.min_force_N = float(as_nonnegative("min_force_N", min_force_N))
        self.reset()

    def reset(self, initial_force_N: float | None = None) -> None:
        f0 = self.min_force_N if initial_force_N is None else float(initial_force_N)
        self._reset_common(max(f0, self.min_force_N))

    def step_wrench(self, wrench_H, dt_s: float, grip_force_N: float | None = None) -> float:
        dt = self._check_dt(dt_s)
        if not all(math.isfinite(float(v)) for v in wrench_H):
            return self._hold()
        self.command_N = max(self.command_N - self.rate_N_per_s * dt, self.min_force_N)
        self.fault = False
        return self.command_N


@dataclass(frozen=True)
class ControllerSpec:
    """Which controller and its few scenario-level settings.

    Attributes
    ----------
    name : str
        One of :data:`CONTROLLERS`.
    alpha_s : float
        Static safety gain of slipping avoidance (seed 002: 1.1).
    gsm_setpoint : float
        R_y set-point of the GSM PI (seed 000: 0.40).
    constant_force_N : float or None
        Grip of ``constant`` (None: the scenario's choice).
    ramp_rate_N_per_s : float
        Release rate of ``ramp``.
    max_force_N : float
        Command limit (the left hand: 40 N).
    release_time_constant_s : float or None
        Slipping avoidance's peak hold (:class:`~affordance.control.slip.SlipAvoidanceConfig`;
        0: seed 002 as published; None: the scenario's choice, 0 where it does not say).
        The quick lift (scenario b) uses 50 ms and needs it -- without it
        the fast lift pivots away (measured 0.42-0.47 rad, seeds 0-1; with the per-pad
        stick/slip law it drops, 0.38-0.43 rad) when the wrist torque
        dips as the arm ends its acceleration and the hand's own rotational inertia shows on
        the sensor; it costs ~5 % of mean grip on noise.
    sliding_margin : float or None
        Controlled sliding's target is ``sliding_margin f_t / mu`` (None: the scenario's
        choice, 1 where it does not say; 1: seed 002 Eq. 15, the
        translational limit of the virtual surface at the nominal static coefficient).
        While the patch turns its friction is KINETIC, and a load at the translational
        limit leaves the rotation's centre far off the grasp centre (the limit surface):
        the object then slides down the pads instead of turning between them.  The pouring
        scenario (d) uses 2 (measured: 1 lets the box slide 2 cm down the pads instead of
        turning, 2 and 3 turn it by 0.18 rad with 0.4 and 0.3 mm of translation).
    observer_filter_s : float or None
        Low-pass of the torque the LuGre observer reads (0: seed 002; None: the scenario's
        choice, 0 where it does not say).  The quick lift uses 10 ms: it halves the
        dynamic force the sensor noise alone makes (mean grip 1.25-1.26x -> 1.18-1.21x the
        minimum in the noisy lifts).
    static_filter_s : float or None
        Low-pass of slipping avoidance's static term before its peak hold
        (:class:`~affordance.control.slip.SlipAvoidanceConfig`; 0: seed 002; None: the
        scenario's choice, 0 where it does not say; the quick lift uses 10 ms with the gate
        ``transient_sigmas``, :data:`affordance.regulation.lift.SLIP_STATIC_FILTER_S` says
        what it measured).
    ukf_omega_walk_std : float or None
        ``slip_avoidance_ukf``: the UKF's random walk of omega, rad/s per sqrt(s) (None:
        :data:`~affordance.control.ukf.UKF_OMEGA_WALK_STD`).
    gsm_tuning : {"log", "seed000"}
        ``gsm_pi``'s gains: the log-grip PI retuned for the station (:data:`GSM_LOG_GAINS`,
        default), or seed 000's rescaled to newtons
        (:class:`~affordance.control.gsm_pi.GsmPIConfig` defaults).
    gsm_gains : dict or None
        Overrides of the chosen tuning's :class:`~affordance.control.gsm_pi.GsmPIConfig`
        fields (``kp_N``, ``ki_N_per_s``, ``filter_time_constant_s``, ``error_clamp``, ...).
    pid_feedforward : bool
        ``pid``: True (default), the target plus the PID's trim
        (:class:`~affordance.control.pid.DeadZonePIDConfig` ``feedforward``), the form for a
        gripper with its own force loop like the station's; False, seed 004's absolute form
        (its integrator carries the command: made for a position-controlled hand).
    pid_target_factor : float
        ``pid``: the target over the controllers' f_nLS (:data:`PID_TARGET_FACTOR`).
    hold_noise_sigmas : float or None
        Slipping avoidance's noise allowance on its peak hold's path, in noise std
        (:class:`~affordance.control.slip.SlipAvoidanceConfig`; the std are
        :data:`WRIST_NOISE_STD_F_T_N`, :data:`WRIST_NOISE_STD_TAU_NM`; 0: off; None: the
        scenario's choice, 0 where it does not say).
    transient_sigmas, transient_hold_s : float or None
        Slipping avoidance's gate between a hold of the unfiltered and of the low-passed
        static term (with ``static_filter_s`` > 0; :class:`~affordance.control.slip.
        SlipAvoidanceConfig`; the same noise std; None: the scenario's choice, off and
        0.1 s where it does not say).
    noise_std_tau_n_Nm : float or None
        The torsion's noise std those two settings count in (None:
        :data:`WRIST_NOISE_STD_TAU_NM`, the unfiltered reading's).  The quick lift sets that
        of its lever filter (:func:`~affordance.regulation.systems.grasp_torsion_noise_std_Nm`).
    gsm_grip : {"measured", "command"} or None
        The grip ``gsm_pi`` evaluates R_y at: the loop's grip estimate (``"measured"``, the
        finger servo's effort, seed 000's measured current) or its own last command
        (``"command"``); None: the scenario's choice, ``"measured"`` where it does not say.
        The quick lift uses ``"command"`` (:data:`affordance.regulation.lift.LIFT_GSM_GRIP`
        says what it measured).
    """

    name: str = "slip_avoidance"
    alpha_s: float = 1.1
    gsm_setpoint: float = 0.40
    constant_force_N: float | None = None
    ramp_rate_N_per_s: float = 5.0
    max_force_N: float = 40.0
    release_time_constant_s: float | None = None
    observer_filter_s: float | None = None
    static_filter_s: float | None = None
    sliding_margin: float | None = None
    ukf_omega_walk_std: float | None = None
    gsm_tuning: str = "log"
    gsm_gains: dict | None = None
    pid_feedforward: bool = True
    pid_target_factor: float = PID_TARGET_FACTOR
    gsm_grip: str | None = None
    hold_noise_sigmas: float | None = None
    transient_sigmas: float | None = None
    transient_hold_s: float | None = None
    noise_std_tau_n_Nm: float | None = None

    def __post_init__(self) -> None:
        if self.name not in CONTROLLERS:
            raise ValueError(
                f"controller must be one of {', '.join(CONTROLLERS)}, got {self.name!r}"
            )
        as_positive("alpha_s", self.alpha_s)
        as_positive("max_force_N", self.max_force_N)
        as_positive("ramp_rate_N_per_s", self.ramp_rate_N_per_s)
        if not -1.0 < self.gsm_setpoint < 1.0:
            raise ValueError(f"gsm_setpoint must be in (-1, 1), got {self.gsm_setpoint!r}")
        if self.constant_force_N is not None:
            as_nonnegative("constant_force_N", self.constant_force_N)
        if self.sliding_margin is not None:
            as_positive("sliding_margin", self.sliding_margin)
        as_positive("pid_target_factor", self.pid_target_factor)
        if self.gsm_tuning not in ("seed000", "log"):
            raise ValueError(f"gsm_tuning must be 'seed000' or 'log', got {self.gsm_tuning!r}")
        if self.ukf_omega_walk_std is not None:
            as_positive("ukf_omega_walk_std", self.ukf_omega_walk_std)
        if self.gsm_grip not in (None, "measured", "command"):
            raise ValueError(f"gsm_grip must be 'measured' or 'command', got {self.gsm_grip!r}")
        for name in (
            "release_time_constant_s",
            "observer_filter_s",
            "static_filter_s",
            "hold_noise_sigmas",
            "transient_sigmas",
            "transient_hold_s",
        ):
            if getattr(self, name) is not None:
                as_nonnegative(name, getattr(self, name))
        if self.noise_std_tau_n_Nm is not None:
            as_positive("noise_std_tau_n_Nm", self.noise_std_tau_n_Nm)

    def with_name(self, name: str) -> ControllerSpec:
        return replace(self, name=name)


def make_controller(
    spec: ControllerSpec, model: TwoPadGripModel, initial_force_N: float
) -> GripController:
    """The controller ``spec.name`` on ``model``, starting at ``initial_force_N``.

    ``pid`` needs the target system too (:class:`~affordance.regulation.systems.GripTargetSystem`
    with ``spec.pid_target_factor``); in seed 004's absolute form its integrator is pre-loaded
    so that the command starts at ``initial_force_N`` (bumpless transfer).
    """
    f0 = float(as_nonnegative("initial_force_N", initial_force_N))
    f_max = spec.max_force_N
    if spec.name == "gsm_pi":
        gains = dict(GSM_LOG_GAINS) if spec.gsm_tuning == "log" else {}
        gains.update(spec.gsm_gains or {})
        config = GsmPIConfig(
            setpoint=spec.gsm_setpoint,
            base_force_N=min(max(f0, 1.0), f_max),
            min_force_N=1.0,
            max_force_N=f_max,
            **gains,
        )
        ctrl = GsmPIController(model.r_y, config)
    elif spec.name == "slip_avoidance":
        config = SlipAvoidanceConfig(
            alpha_s=spec.alpha_s,
            max_force_N=f_max,
            release_time_constant_s=spec.release_time_constant_s or 0.0,
            observer_filter_s=spec.observer_filter_s or 0.0,
            static_filter_s=spec.static_filter_s or 0.0,
            **_noise_settings(spec),
        )
        ctrl = SlipAvoidanceController(model.min_grip_force, model.max_friction_torque, config)
    elif spec.name == "slip_avoidance_ukf":
        from affordance.control.ukf import SlipAvoidanceUKFController

        config = SlipAvoidanceConfig(
            alpha_s=spec.alpha_s,
            max_force_N=f_max,
            release_time_constant_s=spec.release_time_constant_s or 0.0,
            static_filter_s=spec.static_filter_s or 0.0,
            **_noise_settings(spec),
        )  # no observer_filter_s: the UKF's noise model takes its place
        kwargs = (
            {} if spec.ukf_omega_walk_std is None else {"omega_walk_std": spec.ukf_omega_walk_std}
        )
        ctrl = SlipAvoidanceUKFController(
            model.min_grip_force, model.max_friction_torque, config, **kwargs
        )
    elif spec.name == "controlled_sliding":
        ctrl = ControlledSlidingController(
            ControlledSlidingConfig(
                mu=model.virtual_mu / (spec.sliding_margin or 1.0), max_force_N=f_max
            )
        )
    elif spec.name == "pid":
        ff = spec.pid_feedforward
        ctrl = DeadZonePIDController(DeadZonePIDConfig(max_force_N=f_max, feedforward=ff))
        ctrl.reset(f0)
        if not ff:  # seed 004's absolute form: the integrator carries the command
            ctrl.integral_Ns = min(f0, f_max) / ctrl.config.ki_per_s
        return ctrl
    elif spec.name == "constant":
        force = f0 if spec.constant_force_N is None else spec.constant_force_N
        ctrl = ConstantGripController(min(force, f_max))
    else:  # ramp
        ctrl = RampDownController(spec.ramp_rate_N_per_s)
    ctrl.reset(f0)
    return ctrl
