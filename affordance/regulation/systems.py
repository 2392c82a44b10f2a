"""Drake glue between the station and the grip controllers (no ground truth in here).

* :class:`HandWrenchSystem` -- the 650 Hz wrist reading ``wrench_S`` tared and moved to the
  hand frame H (``x_H`` the grasp axis): the controllers' ``wrench_H`` input.
* :class:`GripCommandSystem` -- a grip-force command (N) to the hand's force-mode command
  ``[0, force_N]``, holding a fixed set-up force until the controller takes over.
* :class:`GripForceEstimateSystem` -- the grip force the finger servo applies, from its own
  command and the finger state (what a real gripper reports from its motor current).
* :class:`LowPassSystem` -- the same first-order low-pass as :class:`HandWrenchSystem`'s, for
  the grip estimate: a model evaluated on a filtered wrench must see the grip through the
  same filter (time alignment; :class:`LowPassSystem` says why).
* :class:`GripTargetSystem` -- ``alpha_s f_nLS`` of the measured wrench ([Costanzo] Eq. 12),
  the grip-force target of the PID baseline.
* :class:`GripLagCompensatorSystem` -- the hand command through
  :class:`~affordance.control.actuator.GripperLagCompensator` (the gripper driver's
  inversion of its own force-loop lag), 650 Hz.

Tare.  The station's sensor reads the hand's own weight; a robot tares with the empty hand in
the grasp pose.  The objects here start in the hand, so the tare is the hand's gravity wrench
computed from the hand model's mass properties at the start pose
(:func:`hand_tare_S`, :func:`affordance.sim.ft_sensor.gravity_wrench_S`): the reading such a
tare would average, minus the sensor noise (``tests/test_regulation.py`` checks it on the
empty station).
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from affordance._validation import as_finite, as_nonnegative, as_positive
from affordance.regulation.controllers import WRIST_NOISE_STD_F_T_N
from affordance.sim.ft_sensor import gravity_wrench_S

__all__ = [
    "GripCommandSystem",
    "GripForceEstimateSystem",
    "GripLagCompensatorSystem",
    "GripTargetSystem",
    "HandWrenchSystem",
    "LowPassSystem",
    "grasp_torsion_noise_std_Nm",
    "hand_tare_S",
    "sensor_to_hand",
]


def sensor_to_hand(station, plant_context, side: str = "left") -> tuple[np.ndarray, np.ndarray]:
    """``(R_HS, p_SH)``: rotation from S to H and H's origin in S (fixed in the hand)."""
    s = station.side(side)
    frame_S = s.ft_weld.frame_on_child()
    X_SH = s.frame_H.CalcPose(plant_context, frame_S)
    return X_SH.rotation().matrix().T.copy(), X_SH.translation().copy()


def hand_tare_S(station, plant_context, side: str = "left") -> np.ndarray:
    """The wrist reading of the empty hand at rest in the current pose (its gravity wrench).

    Sums the bodies of the hand model below the sensor weld (mass and mass centre from the
    plant context) and applies :func:`~affordance.sim.ft_sensor.gravity_wrench_S`.
    """
    plant = station.plant
    s = station.side(side)
    frame_S = s.ft_weld.frame_on_child()
    parent = s.ft_weld.parent_body().index()
    mass, moment = 0.0, np.zeros(3)
    for index in plant.GetBodyIndices(s.hand):
        if index == parent:
            continue
        body = plant.get_body(index)
        m = body.get_mass(plant_context)
        p_BBcm = body.CalcCenterOfMassInBodyFrame(plant_context)
        p_SBcm = body.body_frame().CalcPose(plant_context, frame_S).multiply(p_BBcm)
        mass += m
        moment += m * p_SBcm
    R_WS = frame_S.CalcPoseInWorld(plant_context).rotation().matrix()
    g_W = plant.gravity_field().gravity_vector()
    return gravity_wrench_S(mass, moment / mass, R_WS, g_W)


class HandWrenchSystem(LeafSystem):
    """``wrench_H = [R_HS f, R_HS (t - p_SH x f)]`` with ``[f, t] = wrench_S - tare_S``.

    Input ``wrench_S`` (6), output ``wrench_H`` (6).  Non-finite readings pass through as
    they are (the controllers' fault policy handles them).

    ``filter_time_constant_s > 0`` adds the sensor driver's first-order low-pass, sampled at
    ``period_s`` (exact ZOH pole ``a = exp(-dt / tau)``; the output is the filter state, so a
    reading reaches it one period later).  Why one is needed: moving the moment from the
    sensor to the grasp centre, 0.12 m below it, adds ``0.12 m x f_y`` -- the Mini45's force
    noise and 1/16 N quantization become ~4 mN m of torque noise, 10 % of a typical
    torsional load.  A
    non-finite reading is not filtered in: the state keeps its last value and the output
    turns NaN for that sample (the controllers then hold and flag a fault).

    ``lever_filter_s > 0`` low-passes only that lever term, ``-R_HS (p_SH x f)`` (first order,
    exact ZOH pole, sampled at ``period_s``, starting at the first reading), and passes the
    force and the sensor's own moment ``R_HS t`` undelayed: the output at a sample uses that
    sample's reading and the filter's state before it, so nothing is a period late.  The
    lever term carries nearly all the torsion noise at the grasp centre (4.2 of 4.2 mN m;
    the Mini45's torque channel has 0.63) but only the part of the torsion that a
    force across the hand makes; a box hanging in the hand puts its gravity torsion on the
    sensor's own moment (:func:`grasp_torsion_noise_std_Nm` gives the std after the filter).
    A non-finite reading leaves the filter's state as it was.  With both filters the
    wrench low-pass acts on the lever-filtered wrench.
    """

    def __init__(
        self,
        R_HS,
        p_SH_m,
        tare_S,
        *,
        filter_time_constant_s: float = 0.0,
        lever_filter_s: float = 0.0,
        period_s: float = 1.0 / 650.0,
    ) -> None:
        super().__init__()
        self._R = as_finite("R_HS", R_HS)
        self._p = as_finite("p_SH_m", p_SH_m)
        self._tare = as_finite("tare_S", tare_S)
        if self._R.shape != (3, 3) or self._p.shape != (3,) or self._tare.shape != (6,):
            raise ValueError(
                f"need R_HS (3, 3), p_SH_m (3,), tare_S (6,), got {self._R.shape}, "
                f"{self._p.shape}, {self._tare.shape}"
            )
        tau = float(as_nonnegative("filter_time_constant_s", filter_time_constant_s))
        lever = float(as_nonnegative("lever_filter_s", lever_filter_s))
        dt = float(as_positive("period_s", period_s))
        self.DeclareVectorInputPort("wrench_S", 6)
        self._a = math.exp(-dt / tau) if tau > 0.0 else 0.0
        self._a_lever = math.exp(-dt / lever) if lever > 0.0 else 0.0
        self._state = None
        self._lever = None
        if lever > 0.0:  # state: the lever term's low-pass (3), primed (0/1)
            self._lever = self.DeclareDiscreteState(4)
        if tau > 0.0:  # state: filtered wrench (6), last reading bad (0/1), primed (0/1)
            self._state = self.DeclareDiscreteState(8)
        if tau > 0.0 or lever > 0.0:
            self.DeclarePeriodicDiscreteUpdateEvent(dt, 0.0, self._update)
        if tau > 0.0:
            self.DeclareVectorOutputPort(
                "wrench_H",
                6,
                self._calc_filtered,
                prerequisites_of_calc={self.discrete_state_ticket(self._state)},
            )
        else:
            self.DeclareVectorOutputPort("wrench_H", 6, self._calc)

    def _split(self, wrench_S) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(R_HS f, R_HS t, -R_HS (p_SH x f))`` of the tared reading(s)."""
        w = np.asarray(wrench_S, dtype=float) - self._tare
        f, t = w[..., :3], w[..., 3:]
        return f @ self._R.T, t @ self._R.T, -np.cross(self._p, f) @ self._R.T

    def transform(self, wrench_S) -> np.ndarray:
        """The map without the filters, on an array of readings (..., 6)."""
        f_H, t_H, lever_H = self._split(wrench_S)
        return np.concatenate([f_H, t_H + lever_H], axis=-1)

    def _lever_step(self, context) -> tuple[np.ndarray, np.ndarray | None]:
        """``(wrench_H, new lever state)`` at this sample (the state None: not advanced)."""
        f_H, t_H, lever_H = self._split(self.get_input_port(0).Eval(context))
        if not np.all(np.isfinite(lever_H)):
            return np.concatenate([f_H, t_H + lever_H]), None
        x = context.get_discrete_state(self._lever).get_value()
        a = self._a_lever
        lp = a * x[:3] + (1.0 - a) * lever_H if x[3] > 0.5 else lever_H
        return np.concatenate([f_H, t_H + lp]), lp

    def _update(self, context, discrete_state) -> None:
        if self._lever is not None:
            w, lp = self._lever_step(context)
            if lp is not None:
                discrete_state.get_mutable_vector(self._lever).SetFromVector([*lp, 1.0])
        else:
            w = self.transform(self.get_input_port(0).Eval(context))
        if self._state is None:
            return
        x = context.get_discrete_state(self._state).get_value()
        out = discrete_state.get_mutable_vector(self._state)
        if not np.all(np.isfinite(w)):
            out.SetFromVector([*x[:6], 1.0, x[7]])
            return
        y = self._a * x[:6] + (1.0 - self._a) * w if x[7] > 0.5 else w  # start at the reading
        out.SetFromVector([*y, 0.0, 1.0])

    def _calc_filtered(self, context, output: BasicVector) -> None:
        x = context.get_discrete_state(self._state).get_value()
        output.SetFromVector(x[:6] if x[6] < 0.5 else np.full(6, math.nan))

    def _calc(self, context, output: BasicVector) -> None:
        if self._lever is not None:
            output.SetFromVector(self._lever_step(context)[0])
        else:
            output.SetFromVector(self.transform(self.get_input_port(0).Eval(context)))


def grasp_torsion_noise_std_Nm(
    lever_filter_s: float = 0.0,
    *,
    lever_m: float = 0.12,
    force_std_N: float = WRIST_NOISE_STD_F_T_N,
    torque_std_Nm: float = 6.3e-4,
    period_s: float = 1.0 / 650.0,
) -> float:
    """Std of the torsion about ``x_H`` at the grasp centre from white F/T noise, N m.

    ``sqrt(torque_std^2 + (lever force_std)^2 (1 - a) / (1 + a))`` with ``a = exp(-dt /
    lever_filter_s)`` (0 without the filter): the variance of a first-order low-pass of white
    noise is ``(1 - a) / (1 + a)`` of the input's.  Defaults: the Mini45 at 650 Hz (force
    ``sqrt(0.03^2 + 0.0625^2 / 12)``, the controllers' ``WRIST_NOISE_STD_F_T_N``; torque
    ``sqrt(0.0005^2 + (1/752)^2 / 12)``) 0.12 m above the grasp centre
    (:class:`HandWrenchSystem`).

    >>> [round(grasp_torsion_noise_std_Nm(t) * 1e3, 2) for t in (0.0, 0.003)]  # mN m
    [4.25, 2.2]
    """
    tau = float(as_nonnegative("lever_filter_s", lever_filter_s))
    dt = float(as_positive("period_s", period_s))
    a = math.exp(-dt / tau) if tau > 0.0 else 0.0
    lever = float(as_nonnegative("lever_m", lever_m)) * float(
        as_nonnegative("force_std_N", force_std_N)
    )
    t = float(as_nonnegative("torque_std_Nm", torque_std_Nm))
    return math.sqrt(t * t + lever * lever * (1.0 - a) / (1.0 + a))


class GripCommandSystem(LeafSystem):
    """Input ``grip_force_N`` (1) -> output ``command`` (2) = ``[0, f]`` (force mode).

    Up to ``switch_time_s`` the output is ``[0, setup_force_N]`` whatever the input (the
    grasp is being set up); afterwards the input clipped to ``[0, max_force_N]``.  A
    non-finite input (the controllers never send one) falls back to the set-up force.
    """

    def __init__(self, setup_force_N: float, switch_time_s: float, max_force_N: float) -> None:
        super().__init__()
        self._setup = float(as_nonnegative("setup_force_N", setup_force_N))
        self._switch = float(as_nonnegative("switch_time_s", switch_time_s))
        self._max = float(as_positive("max_force_N", max_force_N))
        self.DeclareVectorInputPort("grip_force_N", 1)
        self.DeclareVectorOutputPort("command", 2, self._calc)

    def _calc(self, context, output: BasicVector) -> None:
        if context.get_time() <= self._switch + 1e-9:
            f = self._setup
        else:
            f = float(self.get_input_port(0).Eval(context)[0])
            f = self._setup if not math.isfinite(f) else min(max(f, 0.0), self._max)
        output.SetFromVector([0.0, f])


class GripForceEstimateSystem(LeafSystem):
    """The finger servo's force ``kd (v_d - v)`` (mean of both fingers, squeezing positive).

    Inputs ``command`` (2, the hand command) and ``state`` (4, the hand state); output
    ``grip_force_N`` (1).  ``v_d`` is the servo's velocity target
    (:func:`affordance.station.control.gripper_servo_law`); a finger stalled on the object
    pushes with the commanded force, a moving one with less.
    """

    def __init__(
        self,
        *,
        kd_N_s_per_m: float,
        position_gain_per_s: float,
        max_force_N: float,
        max_width_m: float,
    ) -> None:
        super().__init__()
        self._kd = float(as_positive("kd_N_s_per_m", kd_N_s_per_m))
        self._gain = float(as_positive("position_gain_per_s", position_gain_per_s))
        self._fmax = float(as_positive("max_force_N", max_force_N))
        self._qmax = float(as_positive("max_width_m", max_width_m)) / 2.0
        self.DeclareVectorInputPort("command", 2)
        self.DeclareVectorInputPort("state", 4)
        self.DeclareVectorOutputPort("grip_force_N", 1, self._calc)

    def _calc(self, context, output: BasicVector) -> None:
        width, force = self.get_input_port(0).Eval(context)
        q_a, q_b, v_a, v_b = self.get_input_port(1).Eval(context)
        q_t = min(max(width / 2.0, 0.0), self._qmax)
        v_max = min(max(force, 0.0), self._fmax) / self._kd
        v_d = min(max(self._gain * (q_t - 0.5 * (q_a + q_b)), -v_max), v_max)
        u = self._kd * (v_d - 0.5 * (v_a + v_b))
        output.SetAtIndex(0, min(max(-u, 0.0), self._fmax))


class GripTargetSystem(LeafSystem):
    """Input ``wrench_H`` (6) -> output ``grip_force_target_N`` (1) = ``alpha_s f_nLS``.

    ``min_grip_force(f_t_N, tau_n_Nm)`` is [Costanzo] Eq. 13 (e.g.
    :meth:`~affordance.regulation.grip_model.TwoPadGripModel.min_grip_force`); a
    non-finite wrench gives NaN (the PID then holds its command and flags a fault).
    """

    def __init__(self, min_grip_force, alpha_s: float = 1.1, min_force_N: float = 0.0) -> None:
        super().__init__()
        self._f = min_grip_force
        self._alpha = float(as_positive("alpha_s", alpha_s))
        self._min = float(as_nonnegative("min_force_N", min_force_N))
        self.DeclareVectorInputPort("wrench_H", 6)
        self.DeclareVectorOutputPort("grip_force_target_N", 1, self._calc)

    def _calc(self, context, output: BasicVector) -> None:
        w = self.get_input_port(0).Eval(context)
        if not np.all(np.isfinite(w)):
            output.SetAtIndex(0, math.nan)
            return
        f_t, tau = math.hypot(w[1], w[2]), float(w[3])
        output.SetAtIndex(0, max(self._alpha * self._f(f_t, tau), self._min))


class GripLagCompensatorSystem(LeafSystem):
    """Input ``command`` (2, ``[0, f_ref]``) -> output ``command`` (2, ``[0, u]``) with ``u``
    from :class:`~affordance.control.actuator.GripperLagCompensator` (``compensator``, its
    current model state the default state).

    The output is computed from the input and the model state (direct feed-through: the
    controllers' commands are discrete states already, so no delay is added); the periodic
    update advances the model with the command sent.  A width command (``command[0] != 0``,
    position mode) passes through unchanged.
    """

    def __init__(self, compensator, period_s: float = 1.0 / 650.0) -> None:
        super().__init__()
        self._comp = compensator
        self._dt = float(as_positive("period_s", period_s))
        self._state = self.DeclareDiscreteState([compensator.force_hat_N])
        self.DeclareVectorInputPort("command", 2)
        self.DeclareVectorOutputPort("command", 2, self._calc)
        self.DeclarePeriodicDiscreteUpdateEvent(self._dt, 0.0, self._update)

    def _eval(self, context) -> tuple[float, float, float]:
        width, force = self.get_input_port(0).Eval(context)
        comp = self._comp
        comp.force_hat_N = float(context.get_discrete_state(self._state).GetAtIndex(0))
        u, f_next = comp.command(float(force), self._dt)
        return float(width), u, f_next

    def _calc(self, context, output: BasicVector) -> None:
        width, u, _ = self._eval(context)
        if width != 0.0:
            output.SetFromVector(self.get_input_port(0).Eval(context))
            return
        output.SetFromVector([0.0, u])

    def _update(self, context, discrete_state) -> None:
        width, _, f_next = self._eval(context)
        if width != 0.0:
            f_next = float(self.get_input_port(0).Eval(context)[1])
        discrete_state.get_mutable_vector(self._state).SetAtIndex(0, f_next)


class LowPassSystem(LeafSystem):
    """First-order low-pass of a vector signal, sampled at ``period_s``: input ``u`` (n),
    output ``y`` (n), ``y_k = a y_{k-1} + (1 - a) u_k`` with ``a = exp(-dt / tau)``.

    The same filter, timing and priming as :class:`HandWrenchSystem`'s (the output is the
    filter state, updated at the period's instants; the first sample sets it), so a signal
    passed through both keeps its time alignment with the filtered wrench.  Why that matters:
    a margin such as R_y compares the load with the limit surface at the grip, and while the
    grip falls (a release) a load seen through a filter of time constant ``tau`` is the load
    of ``tau`` earlier -- at the limit, where the load follows the falling grip, the
    unfiltered grip against the lagged load reads ``k d(ln f_n)/dt tau`` too little margin
    (measured 0.02-0.03 of R_y at 10 ms in the pivoting runs, noiseless sensor).  A
    non-finite input keeps the state and turns the output NaN for that sample (as the wrench
    filter does).  ``tau = 0``: the output is the input sampled at the period.
    """

    def __init__(self, size: int, time_constant_s: float, period_s: float = 1.0 / 650.0):
        super().__init__()
        if int(size) != size or size < 1:
            raise ValueError(f"size must be a positive integer, got {size!r}")
        n = int(size)
        tau = float(as_nonnegative("time_constant_s", time_constant_s))
        dt = float(as_positive("period_s", period_s))
        self._n = n
        self._a = math.exp(-dt / tau) if tau > 0.0 else 0.0
        self.DeclareVectorInputPort("u", n)
        # state: filtered value (n), last input bad (0/1), primed (0/1)
        self._state = self.DeclareDiscreteState(n + 2)
        self.DeclarePeriodicDiscreteUpdateEvent(dt, 0.0, self._update)
        self.DeclareVectorOutputPort(
            "y", n, self._calc, prerequisites_of_calc={self.discrete_state_ticket(self._state)}
        )

    def _update(self, context, discrete_state) -> None:
        n = self._n
        x = context.get_discrete_state(self._state).get_value()
        u = np.asarray(self.get_input_port(0).Eval(context), dtype=float)
        out = discrete_state.get_mutable_vector(self._state)
        if not np.all(np.isfinite(u)):
            out.SetFromVector([*x[:n], 1.0, x[n + 1]])
            return
        y = self._a * x[:n] + (1.0 - self._a) * u if x[n + 1] > 0.5 else u
        out.SetFromVector([*y, 0.0, 1.0])

    def _calc(self, context, output: BasicVector) -> None:
        n = self._n
        x = context.get_discrete_state(self._state).get_value()
        output.SetFromVector(x[:n] if x[n] < 0.5 else np.full(n, math.nan))
