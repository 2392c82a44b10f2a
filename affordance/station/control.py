"""Arm and gripper control of the station: drivers and Cartesian motions of a hand frame.

Drivers (inside :func:`affordance.station.build_station`'s diagram):

* arms: Drake's implicit joint PD on every actuator (``PdControllerGains``, honoured by the
  lagged / similar / SAP solvers) tracking ``<arm>.desired_state``, plus gravity
  compensation of arm and hand (not of the grasped object) as feedforward torque
  (:func:`add_gravity_compensation`);
* hands: :func:`make_gripper_driver`, a force-limited finger servo (force mode and position mode
  with a force limit) for coupled fingers (``q_a = q_b``, so a gripped object does not drift).

Cartesian motions of H ([Vina] Figs. 7-9): :func:`plan_line` (a straight line at a given
speed, orientation fixed) and :func:`plan_rotation` (a rotation about an axis through a
point at a given rate) solve :class:`~pydrake.multibody.inverse_kinematics.InverseKinematics`
with joint limits on waypoints and interpolate them with a C2 cubic spline
(:class:`JointPlan`).  Feed ``plan.desired_state(t)`` to ``<arm>.desired_state`` (a Python
loop) or ``TrajectorySource(plan.trajectory, output_derivative_order=1)`` (a diagram).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.solvers import Solve
from pydrake.symbolic import Variable
from pydrake.symbolic import max as max_
from pydrake.symbolic import min as min_
from pydrake.systems.controllers import InverseDynamics
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (
    MatrixGain,
    Multiplexer,
    SymbolicVectorSystem,
    TrajectorySource,
    ZeroOrderHold,
)
from pydrake.trajectories import PiecewisePolynomial

from affordance._validation import as_finite, as_nonnegative, as_positive

__all__ = [
    "JointPlan",
    "actuators_of",
    "add_gravity_compensation",
    "connect_plan",
    "gripper_servo_law",
    "make_gripper_driver",
    "plan_line",
    "plan_rotation",
    "solve_ik",
    "time_scaling",
]


def add_gravity_compensation(builder, plant, arm_instances, *, period_s: float) -> dict:
    """Gravity feedforward for each arm: ``{instance: output port (7)}``.

    Drake's ``InverseDynamics`` in gravity-compensation mode on the whole plant's state gives
    ``-tau_gravity(q)`` (arms and hands; a free object's weight acts on its own floating
    coordinates, so it is not compensated), sampled every ``period_s`` by a zero-order hold
    (evaluating it every 1/650 s step costs about 0.13 ms, a quarter of a step); a
    ``MatrixGain`` picks each arm's joints.  All C++ (no Python in the simulation loop).
    """
    gravity = builder.AddNamedSystem(
        "gravity_compensation",
        InverseDynamics(plant, InverseDynamics.InverseDynamicsMode.kGravityCompensation),
    )
    builder.Connect(plant.get_state_output_port(), gravity.get_input_port_estimated_state())
    hold = builder.AddNamedSystem(
        "gravity_compensation_hold",
        ZeroOrderHold(float(as_positive("period_s", period_s)), plant.num_velocities()),
    )
    builder.Connect(gravity.get_output_port_generalized_force(), hold.get_input_port())
    ports = {}
    for arm in arm_instances:
        rows = [a.joint().velocity_start() for a in actuators_of(plant, arm)]
        select = np.zeros((len(rows), plant.num_velocities()))
        select[np.arange(len(rows)), rows] = 1.0
        gain = builder.AddNamedSystem(
            f"gravity_compensation_{plant.GetModelInstanceName(arm)}", MatrixGain(select)
        )
        builder.Connect(hold.get_output_port(), gain.get_input_port())
        ports[arm] = gain.get_output_port()
    return ports


def gripper_servo_law(
    command,
    state,
    *,
    kd_N_s_per_m: float,
    position_gain_per_s: float,
    max_force_N: float,
    max_width_m: float,
) -> np.ndarray:
    """Desired finger state ``[q_t, q_t, v_d, v_d]`` of the force-limited finger servo.

    ``command = [width_m, force_N]``, ``state = [q_a, q_b, v_a, v_b]`` (q: half gap of the
    pads).  With ``f = clip(force_N, 0, max_force_N)``, ``q_t = clip(width_m / 2, 0,
    max_width_m / 2)`` and ``q = (q_a + q_b) / 2``::

        v_d = clip(position_gain (q_t - q), -f / kd, f / kd)

    The plant's implicit PD (``kp = 0``, ``kd``) applies ``u = kd (v_d - v)`` to each finger:
    a free finger moves at ``|v_d| <= f / kd``; a finger stalled on an object (``v = 0``,
    ``|position_gain (q_t - q)| >= f / kd``) pushes with exactly ``f``.  Force mode is
    ``width_m = 0``; a target inside the object gives a soft hold of stiffness
    ``kd * position_gain``.

    >>> gripper_servo_law([0.0, 10.0], [0.02, 0.02, 0.0, 0.0], kd_N_s_per_m=200.0,
    ...     position_gain_per_s=40.0, max_force_N=40.0, max_width_m=0.1).tolist()
    [0.0, 0.0, -0.05, -0.05]
    """
    width, force = as_finite("command", command, ndim=1)
    q = 0.5 * (state[0] + state[1])
    q_t = float(np.clip(width / 2, 0.0, max_width_m / 2))
    v_max = float(np.clip(force, 0.0, max_force_N)) / kd_N_s_per_m
    v_d = float(np.clip(position_gain_per_s * (q_t - q), -v_max, v_max))
    return np.array([q_t, q_t, v_d, v_d])


def make_gripper_driver(
    *, kd_N_s_per_m: float, position_gain_per_s: float, max_force_N: float, max_width_m: float
):
    """The finger servo of :func:`gripper_servo_law` as a C++ diagram (no Python per step).

    Ports: inputs ``"command"`` (2) and ``"state"`` (4), output ``"desired_state"`` (4) for
    the plant's desired-state port of the hand (whose finger actuators have ``kp = 0``,
    ``kd = kd_N_s_per_m``).
    """
    kd = float(as_positive("kd_N_s_per_m", kd_N_s_per_m))
    gain = float(as_positive("position_gain_per_s", position_gain_per_s))
    f_max = float(as_positive("max_force_N", max_force_N))
    q_max = float(as_positive("max_width_m", max_width_m)) / 2
    u = [Variable(name) for name in ("width", "force", "q_a", "q_b", "v_a", "v_b")]
    q_t = min_(max_(u[0] / 2, 0.0), q_max)
    v_max = min_(max_(u[1], 0.0), f_max) / kd
    v_d = min_(max_(gain * (q_t - (u[2] + u[3]) / 2), -v_max), v_max)
    builder = DiagramBuilder()
    mux = builder.AddNamedSystem("mux", Multiplexer([2, 4]))
    law = builder.AddNamedSystem(
        "servo_law", SymbolicVectorSystem(input=u, output=[q_t, q_t, v_d, v_d])
    )
    builder.Connect(mux.get_output_port(), law.get_input_port())
    builder.ExportInput(mux.get_input_port(0), "command")
    builder.ExportInput(mux.get_input_port(1), "state")
    builder.ExportOutput(law.get_output_port(), "desired_state")
    return builder.Build()


# ----------------------------------------------------------------------------- IK
def actuators_of(plant, instance) -> list:
    """The joint actuators of a model instance, in index order (also before ``Finalize``,
    where ``plant.GetJointActuatorIndices(instance)`` is still empty in Drake 1.51)."""
    return [
        plant.get_joint_actuator(a)
        for a in plant.GetJointActuatorIndices()
        if plant.get_joint_actuator(a).model_instance() == instance
    ]


def _arm_indices(plant, arm) -> np.ndarray:
    return np.array([a.joint().position_start() for a in actuators_of(plant, arm)])


def solve_ik(
    plant,
    plant_context,
    arm,
    frame,
    X_WF,
    *,
    q_seed=None,
    position_tol_m: float = 1e-6,
    angle_tol_rad: float = 1e-5,
) -> np.ndarray:
    """Joint positions (7) of ``arm`` that put ``frame`` at ``X_WF``, other joints as in
    ``plant_context``, within the joint limits (``InverseKinematics``, nearest to ``q_seed``).

    Raises ``RuntimeError`` if no solution within the tolerances exists.
    """
    idx = _arm_indices(plant, arm)
    q_now = plant.GetPositions(plant_context)
    seed = q_now[idx] if q_seed is None else np.asarray(q_seed, dtype=float)
    ik = InverseKinematics(plant, with_joint_limits=True)
    q = ik.q()
    prog = ik.get_mutable_prog()
    others = np.setdiff1d(np.arange(plant.num_positions()), idx)
    prog.AddBoundingBoxConstraint(q_now[others], q_now[others], q[others])
    p = X_WF.translation()
    ik.AddPositionConstraint(
        frame, [0, 0, 0], plant.world_frame(), p - position_tol_m, p + position_tol_m
    )
    ik.AddOrientationConstraint(
        frame, RotationMatrix(), plant.world_frame(), X_WF.rotation(), angle_tol_rad
    )
    prog.AddQuadraticErrorCost(np.eye(idx.size), seed, q[idx])
    guess = q_now.copy()
    guess[idx] = seed
    result = Solve(prog, guess)
    if not result.is_success():
        raise RuntimeError(
            f"no IK solution for frame {frame.name()!r} at p_WF = {np.round(p, 4).tolist()} "
            f"({result.get_solver_id().name()}: {result.get_solution_result()})"
        )
    return result.GetSolution(q)[idx]


def time_scaling(t_s, duration_s: float, ramp_s: float, ramp_down_s: float | None = None):
    """Progress ``s(t)`` in units of the cruise rate, with smooth velocity ramps.

    ``ds/dt = (1 - cos(pi t / ramp_s)) / 2`` rises from 0 to 1 over ``ramp_s``, stays 1, and
    falls back the same way over ``ramp_down_s`` (default ``ramp_s``) to 0 at
    ``duration_s``; ``s(duration_s) = duration_s - (ramp_s + ramp_down_s) / 2``.

    >>> time_scaling([0.0, 0.5, 1.0], 1.0, 0.1).round(9).tolist()
    [0.0, 0.45, 0.9]
    >>> float(time_scaling(1.0, 1.0, 0.6, 0.2).round(9))  # a slow start, a quick stop
    0.6
    """
    t = np.clip(as_finite("t_s", t_s), 0.0, float(as_positive("duration_s", duration_s)))
    T, r = float(duration_s), float(as_nonnegative("ramp_s", ramp_s))
    rd = r if ramp_down_s is None else float(as_nonnegative("ramp_down_s", ramp_down_s))
    if r + rd > T:
        raise ValueError(f"ramp_s + ramp_down_s must be <= duration_s, got {r!r} + {rd!r} > {T!r}")

    def ramp(x, w):  # integral of (1 - cos(pi x / w)) / 2 from 0 to x, x in [0, w]
        return x / 2 - w / (2 * np.pi) * np.sin(np.pi * x / w) if w > 0 else np.zeros_like(x)

    up = ramp(np.minimum(t, r), r)
    cruise = np.clip(t - r, 0.0, T - r - rd)
    down = np.maximum(t - (T - rd), 0.0)
    return up + cruise + (down - ramp(down, rd))


@dataclass
class JointPlan:
    """A joint trajectory of one arm planned through Cartesian waypoints of a frame."""

    times_s: np.ndarray
    X_WF: list
    q: np.ndarray  # (n, 7) IK solutions at times_s
    trajectory: PiecewisePolynomial

    @property
    def start_time_s(self) -> float:
        return float(self.times_s[0])

    @property
    def end_time_s(self) -> float:
        return float(self.times_s[-1])

    def desired_state(self, t_s: float) -> np.ndarray:
        """``[q(t), v(t)]`` (14); held at the end points (zero velocity) outside the plan."""
        t = float(np.clip(t_s, self.start_time_s, self.end_time_s))
        q, v = self.trajectory.value(t).ravel(), self.trajectory.EvalDerivative(t, 1).ravel()
        return np.concatenate([q, v])


def connect_plan(builder, station_system, station, side: str, plan: JointPlan):
    """Drive ``<arm>.desired_state`` of ``station_system`` (the station's diagram added to
    ``builder``) with ``plan`` through a C++ ``TrajectorySource`` (``[q, dq/dt]``)."""
    source = builder.AddNamedSystem(
        f"plan_{side}", TrajectorySource(plan.trajectory, output_derivative_order=1)
    )
    port = station_system.GetInputPort(f"{station.side(side).arm_name}.desired_state")
    builder.Connect(source.get_output_port(), port)
    return source


def _track(plant, context, arm, frame, X_WF, q, tol: float = 1e-10) -> np.ndarray | None:
    """Newton steps from ``q`` (minimal-norm joint change) onto ``X_WF``; None if it fails.

    Continuation from the previous waypoint keeps the redundant (null-space) motion smooth,
    which an optimizer's tolerance does not.
    """
    idx = _arm_indices(plant, arm)
    vdx = np.array([a.joint().velocity_start() for a in actuators_of(plant, arm)])
    lo, hi = plant.GetPositionLowerLimits()[idx], plant.GetPositionUpperLimits()[idx]
    q = np.array(q, dtype=float)
    W = plant.world_frame()
    for _ in range(30):
        plant.SetPositions(context, arm, q)
        X = frame.CalcPoseInWorld(context)
        aa = (X_WF.rotation() @ X.rotation().inverse()).ToAngleAxis()
        e = np.concatenate([aa.axis() * aa.angle(), X_WF.translation() - X.translation()])
        if np.linalg.norm(e) < tol:
            return q if np.all((q >= lo) & (q <= hi)) else None
        J = plant.CalcJacobianSpatialVelocity(
            context, JacobianWrtVariable.kV, frame, [0, 0, 0], W, W
        )
        J = J[:, vdx]
        q = q + J.T @ np.linalg.solve(J @ J.T + 1e-12 * np.eye(6), e)
    return None


def _plan(plant, plant_context, arm, frame, poses, times, q_start) -> JointPlan:
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, plant.GetPositions(plant_context))
    qs, q = [], np.asarray(q_start, dtype=float)
    for X in poses:
        q_next = _track(plant, context, arm, frame, X, q)
        if q_next is None:  # near a joint limit or a singularity: the optimizer with limits
            q_next = solve_ik(plant, context, arm, frame, X, q_seed=q)
        q = q_next
        qs.append(q)
    Q = np.array(qs)
    traj = PiecewisePolynomial.CubicWithContinuousSecondDerivatives(
        times, Q.T, np.zeros((7, 1)), np.zeros((7, 1))
    )
    v_max = np.array([a.joint().velocity_upper_limits()[0] for a in actuators_of(plant, arm)])
    dense = np.linspace(times[0], times[-1], 4 * len(times))
    speed = np.abs(np.hstack([traj.EvalDerivative(t, 1) for t in dense]))
    if np.any(speed.max(axis=1) > v_max):
        j = int(np.argmax(speed.max(axis=1) / v_max))
        raise ValueError(
            f"the motion needs {speed[j].max():.3f} rad/s on joint {j + 1}, above its "
            f"velocity limit {v_max[j]:.3f} rad/s; move slower"
        )
    return JointPlan(np.asarray(times), list(poses), Q, traj)


def plan_line(
    station,
    side: str,
    root_context,
    direction_W,
    speed_m_s: float,
    duration_s: float,
    *,
    start_time_s: float = 0.0,
    ramp_s: float = 0.1,
    ramp_down_s: float | None = None,
    waypoint_dt_s: float = 0.02,
) -> JointPlan:
    """Move H of ``side`` along ``direction_W`` at ``speed_m_s`` (orientation fixed).

    Starts from the arm's configuration in ``root_context`` at ``start_time_s`` and lasts
    ``duration_s`` with velocity ramps of ``ramp_s`` up and ``ramp_down_s`` (default
    ``ramp_s``) down (:func:`time_scaling`).
    """
    d = as_finite("direction_W", direction_W, ndim=1)
    if d.shape != (3,) or np.linalg.norm(d) == 0:
        raise ValueError(f"direction_W must be a nonzero 3-vector, got {direction_W!r}")
    d = d / np.linalg.norm(d)
    speed = float(as_finite("speed_m_s", speed_m_s))
    X0 = station.X_WH(root_context, side)
    ts = _waypoint_times(duration_s, waypoint_dt_s)
    s = time_scaling(ts, duration_s, ramp_s, ramp_down_s)
    poses = [RigidTransform(X0.rotation(), X0.translation() + speed * si * d) for si in s]
    return _plan_side(station, side, root_context, poses, ts + start_time_s)


def plan_rotation(
    station,
    side: str,
    root_context,
    axis_W,
    rate_rad_s: float,
    duration_s: float,
    *,
    point_W=None,
    start_time_s: float = 0.0,
    ramp_s: float = 0.1,
    ramp_down_s: float | None = None,
    waypoint_dt_s: float = 0.02,
) -> JointPlan:
    """Rotate H of ``side`` about the axis ``axis_W`` through ``point_W`` (default: H's origin)
    at ``rate_rad_s``: ``X_WH(t) = [R(theta(t)), p - R p] X_WH(0)``, velocity ramps as in
    :func:`plan_line`."""
    a = as_finite("axis_W", axis_W, ndim=1)
    if a.shape != (3,) or np.linalg.norm(a) == 0:
        raise ValueError(f"axis_W must be a nonzero 3-vector, got {axis_W!r}")
    a = a / np.linalg.norm(a)
    rate = float(as_finite("rate_rad_s", rate_rad_s))
    X0 = station.X_WH(root_context, side)
    p = X0.translation() if point_W is None else as_finite("point_W", point_W)
    ts = _waypoint_times(duration_s, waypoint_dt_s)
    poses = []
    for si in time_scaling(ts, duration_s, ramp_s, ramp_down_s):
        R = RotationMatrix(AngleAxis(rate * si, a))
        poses.append(RigidTransform(R, p - R.multiply(p)) @ X0)
    return _plan_side(station, side, root_context, poses, ts + start_time_s)


def _waypoint_times(duration_s: float, dt_s: float) -> np.ndarray:
    T = float(as_positive("duration_s", duration_s))
    n = max(2, int(np.ceil(T / float(as_positive("waypoint_dt_s", dt_s)))) + 1)
    return np.linspace(0.0, T, n)


def _plan_side(station, side, root_context, poses, times) -> JointPlan:
    s = station.side(side)
    ctx = station.plant.GetMyContextFromRoot(root_context)
    q0 = station.plant.GetPositions(ctx, s.arm)
    return _plan(station.plant, ctx, s.arm, s.frame_H, poses, times, q0)
