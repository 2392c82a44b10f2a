"""The controllers a regulation scenario can run, by name, on one grip model.

``make_controller(spec, model, initial_force_N)`` returns a
:class:`~affordance.control.base.GripController` for
:class:`~affordance.control.drake_systems.GripControllerSystem`:

==================== ======================================================================
name                 controller
==================== ======================================================================
``gsm_pi``           PI on R_y at 40 % ([Bogaard] Sec. III-H; :class:`GsmPIController`)
``slip_avoidance``   ``alpha_s f_nLS + alpha_d |C_d omega_hat|`` ([Costanzo] Eqs. 12-14)
``slip_avoidance_ukf`` the same with the UKF observer (scalar, :mod:`affordance.control.ukf`)
``controlled_sliding`` first-order descent to ``f_t / mu`` ([Costanzo] Eq. 15)
``pid``              dead-zone PID on the target ``1.3 f_nLS`` ([USDConvNet] Sec. 3.3)
``constant``         a constant grip (the baseline "just sufficient for the initial load")
``ramp``             a linear release at a fixed rate ([Bogaard] Sec. III-G's pivoting)
==================== ======================================================================

Every model-based controller gets its bounds from the same :class:`TwoPadGripModel` (the
virtual limit surface of the two pads at the controller's friction coefficient).  The
published gains are used as :mod:`affordance.control` rescales them; only the force limits
are the left hand's (40 N) and the GSM PI's offset ``base_force_N`` is the grip at the
switch (bumpless start).
"""

from __future__ import annotations

import math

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
from affordance.control.slip import WRIST_NOISE_STD_F_T_N, ObserverFilter
from affordance.regulation.controller_specs import (
    CONTROLLER_SPECS,
    PID_TARGET_FACTOR,
    WRIST_NOISE_STD_TAU_NM,
    ControllerSpec,
    controller_spec,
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
    "controller_spec",
    "make_controller",
]

#: The station tuning of ``gsm_pi`` (``GsmPISpec.tuning = "log"``, the default): the PI on
#: ``ln F`` (:mod:`affordance.control.gsm_pi`, "Log-grip form"), Kp 6, Ki 30 /s, a 5 ms input
#: low-pass, the error clamped to 2.  Why: [Bogaard]'s gains (loop gain 0.9, integral time
#: ~5 s) were made for a cup filled by hand; the station's loads arrive in 20 ms.
#: Measurements: docs/experiments/regulation_tuning.md (``gsm_setpoint``).
GSM_LOG_GAINS = {
    "log_grip": True,
    "kp_N": 6.0,
    "ki_N_per_s": 30.0,
    "error_clamp": 2.0,
    "filter_time_constant_s": 0.005,
}


CONTROLLERS = tuple(CONTROLLER_SPECS)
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
    ``min_force_N`` ([Bogaard]: "the grip force was gradually decreased").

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


def _gsm_pi(spec, model, f0: float) -> GripController:
    gains = dict(GSM_LOG_GAINS) if spec.tuning == "log" else {}
    gains.update(spec.gains)
    f_max = spec.max_force_N
    config = GsmPIConfig(
        setpoint=spec.setpoint,
        base_force_N=min(max(f0, 1.0), f_max),
        min_force_N=1.0,
        max_force_N=f_max,
        **gains,
    )
    return GsmPIController(model.r_y, config)


def _slip_avoidance(spec, model, f0: float) -> GripController:
    t_obs = spec.observer_filter_s
    config = SlipAvoidanceConfig(
        alpha_s=spec.alpha_s,
        max_force_N=spec.max_force_N,
        observer_filter=ObserverFilter(t_obs) if t_obs > 0.0 else None,
        hold=spec.hold,
    )
    return SlipAvoidanceController(model.min_grip_force, model.max_friction_torque, config)


def _slip_avoidance_ukf(spec, model, f0: float) -> GripController:
    # Imported here, on first use: the UKF needs filterpy (and through it scipy), and loading
    # those native libraries before a run changes the station's floating-point results at
    # ~1e-11 relative (measured on the increasing load): the other controllers' scores stay
    # those of the published matrix only while they load as before.
    from affordance.control.ukf import SlipAvoidanceUKFController

    # no observer filter: the UKF's noise model takes its place
    config = SlipAvoidanceConfig(alpha_s=spec.alpha_s, max_force_N=spec.max_force_N, hold=spec.hold)
    kwargs = {} if spec.omega_walk_std is None else {"omega_walk_std": spec.omega_walk_std}
    return SlipAvoidanceUKFController(
        model.min_grip_force, model.max_friction_torque, config, **kwargs
    )


def _controlled_sliding(spec, model, f0: float) -> GripController:
    mu = model.virtual_mu / spec.margin
    return ControlledSlidingController(ControlledSlidingConfig(mu=mu, max_force_N=spec.max_force_N))


def _pid(spec, model, f0: float) -> GripController:
    f_max, ff = spec.max_force_N, spec.feedforward
    ctrl = DeadZonePIDController(DeadZonePIDConfig(max_force_N=f_max, feedforward=ff))
    ctrl.reset(f0)
    if not ff:  # [USDConvNet]'s absolute form: the integrator carries the command
        ctrl.integral_Ns = min(f0, f_max) / ctrl.config.ki_per_s
    return ctrl


def _constant(spec, model, f0: float) -> GripController:
    force = f0 if spec.force_N is None else spec.force_N
    return ConstantGripController(min(force, spec.max_force_N))


def _ramp(spec, model, f0: float) -> GripController:
    return RampDownController(spec.rate_N_per_s)


_MAKERS = {
    "gsm_pi": _gsm_pi,
    "slip_avoidance": _slip_avoidance,
    "slip_avoidance_ukf": _slip_avoidance_ukf,
    "controlled_sliding": _controlled_sliding,
    "pid": _pid,
    "constant": _constant,
    "ramp": _ramp,
}


def make_controller(
    spec: ControllerSpec, model: TwoPadGripModel, initial_force_N: float
) -> GripController:
    """The controller of ``spec`` (:mod:`affordance.regulation.controller_specs`) on
    ``model``, starting at ``initial_force_N``.

    ``pid`` needs the target system too (:class:`~affordance.regulation.systems.GripTargetSystem`
    with ``spec.target_factor``); in [USDConvNet]'s absolute form its integrator is pre-loaded
    so that the command starts at ``initial_force_N`` (bumpless transfer).
    """
    f0 = float(as_nonnegative("initial_force_N", initial_force_N))
    ctrl = _MAKERS[spec.name](spec, model, f0)
    if spec.name != "pid":  # the PID is reset before its integrator is pre-loaded
        ctrl.reset(f0)
    return ctrl
