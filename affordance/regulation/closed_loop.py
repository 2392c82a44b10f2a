"""One closed grip-control loop in the station, with a ground-truth recorder for scoring.

:func:`build_closed_loop` wires, around ``build_station(scenario)``::

    ft_left.wrench_S -> HandWrenchSystem (tare, S -> H) -> wrench_H --+--> controller k (650 Hz)
    hand state + command -> GripForceEstimateSystem -> grip_force_measured_N --^     |
                                     GripCommandSystem (set-up force, then phase k) <-+
                                                        -> <hand>.command

Each phase's controller is a :class:`~affordance.control.drake_systems.GripControllerSystem`;
:meth:`ClosedLoop.switch_to` loads a fresh controller state (bumpless, from the grip it takes
over) at the phase's start.  The plant's stick/slip law
(:class:`~affordance.sim.stick_slip.StickSlipFriction`) makes slip onset physical; the
:class:`Recorder` samples, after every plant step (650 Hz), what the controller saw and the
GROUND TRUTH used only to score: the object's pose in the hand ``X_HO``, the noiseless wrench
and the friction state.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field, fields

import numpy as np
import pandas as pd
from pydrake.math import RigidTransform
from pydrake.systems.analysis import Simulator
from pydrake.systems.primitives import Adder

from affordance.control.actuator import GripperLagCompensator, GripperLagConfig, pad_force_lag_s
from affordance.control.drake_systems import GripControllerSystem
from affordance.control.pid import DeadZonePIDController
from affordance.regulation.controllers import ControllerSpec, make_controller
from affordance.regulation.grip_model import TwoPadGripModel
from affordance.regulation.inertia import HandInertiaSystem
from affordance.regulation.shaping import (
    LagCompensation,
    LeverFilter,
    LoopStage,
    check_stages,
    find_stage,
)
from affordance.regulation.systems import (
    GripCommandSystem,
    GripForceEstimateSystem,
    GripLagCompensatorSystem,
    GripTargetSystem,
    HandWrenchSystem,
    LowPassSystem,
    hand_tare_S,
    sensor_to_hand,
)
from affordance.sim.stick_slip import StickSlipFriction
from affordance.station.control import connect_plan
from affordance.world import GraspWorld, Observer, Step, Trace

__all__ = ["ClosedLoop", "LoopSample", "Phase", "Recorder", "build_closed_loop"]

SIDE = "left"


@dataclass(frozen=True)
class Phase:
    """A controller that takes over the grip at ``start_s``."""

    spec: ControllerSpec
    start_s: float


class _PhaseSwitch(GripCommandSystem):
    """:class:`GripCommandSystem` with one input per phase, selected by time."""

    def __init__(self, setup_force_N: float, starts_s: list[float], max_force_N: float) -> None:
        super().__init__(setup_force_N, starts_s[0], max_force_N)
        self._starts = list(starts_s)
        for k in range(1, len(starts_s)):
            self.DeclareVectorInputPort(f"grip_force_N_{k}", 1)

    def _calc(self, context, output) -> None:
        t = context.get_time()
        # phase k commands the steps after its start (at ``start`` the previous one still
        # acts, so the grip it takes over is the one the previous phase applied)
        k = max((i for i, s in enumerate(self._starts) if t > s + 1e-9), default=None)
        if k is None:
            output.SetFromVector([0.0, self._setup])
            return
        f = float(self.get_input_port(k).Eval(context)[0])
        f = self._setup if not np.isfinite(f) else min(max(f, 0.0), self._max)
        output.SetFromVector([0.0, f])


@dataclass
class ClosedLoop:
    """The built loop: station, simulator, the phases' systems and the stick/slip law."""

    station: object
    diagram: object
    simulator: Simulator
    model: TwoPadGripModel
    phases: list[Phase]
    controllers: list[GripControllerSystem]
    wrench: HandWrenchSystem
    wrench_true: HandWrenchSystem
    grip_estimate: GripForceEstimateSystem
    command: _PhaseSwitch
    law: StickSlipFriction
    setup_force_N: float
    grip_filter: LowPassSystem | None = None
    extra: dict = field(default_factory=dict)
    world: GraspWorld | None = None

    @property
    def root_context(self):
        return self.simulator.get_mutable_context()

    def measured_grip_N(self) -> float:
        ctx = self.grip_estimate.GetMyContextFromRoot(self.root_context)
        return float(self.grip_estimate.get_output_port().Eval(ctx)[0])

    def seen_grip_N(self) -> float:
        """The grip estimate as the controllers see it: through the wrench's low-pass when
        the loop filters the wrench (time-aligned with it), else :meth:`measured_grip_N`."""
        if self.grip_filter is None:
            return self.measured_grip_N()
        ctx = self.grip_filter.GetMyContextFromRoot(self.root_context)
        return float(self.grip_filter.get_output_port().Eval(ctx)[0])

    def commanded_grip_N(self) -> float:
        ctx = self.command.GetMyContextFromRoot(self.root_context)
        return float(self.command.get_output_port().Eval(ctx)[1])

    def switch_to(self, k: int, initial_force_N: float) -> None:
        """Load a fresh state for phase ``k``'s controller, starting at ``initial_force_N``."""
        system = self.controllers[k]
        fresh = make_controller(self.phases[k].spec, self.model, initial_force_N)
        if type(fresh) is not type(system.controller):  # pragma: no cover - programming error
            raise TypeError("phase controller changed type")
        ctx = system.GetMyMutableContextFromRoot(self.root_context)
        ctx.get_mutable_discrete_state(0).SetFromVector(np.asarray(fresh.get_state(), float))

    def advance(self, t_final: float, observers: Sequence[Observer] = ()) -> None:
        """Step to ``t_final`` (plant steps, stick/slip law, then each ``observer(step)``;
        :func:`affordance.world.advance`)."""
        self.world.run(t_final, observers)


def build_closed_loop(
    scenario,
    phases: list[Phase],
    model: TwoPadGripModel,
    *,
    setup_force_N: float,
    arm_plan=None,
    wrench_filter_s: float = 0.0,
    stages: Sequence[LoopStage] = (),
    inertia_compensation: bool = False,
    meshcat=None,
) -> ClosedLoop:
    """Build the station of ``scenario`` with ``phases`` controlling the left hand's grip.

    ``model`` is the controllers' grip model.  The left arm holds its start pose, or follows
    ``arm_plan(station, station_context) -> JointPlan`` (e.g. a
    :func:`~affordance.station.plan_line` from the start pose) when one is given; the right
    side holds still.  ``wrench_filter_s``: time constant of the low-pass on the wrench the
    controllers see (:class:`HandWrenchSystem`; 0: none); when > 0 the grip estimate reaches
    the controllers (and the recorded ``R_y_pred``) through the same low-pass
    (:class:`LowPassSystem`), so load and grip stay time-aligned.  ``stages``: the loop's
    optional stages (:mod:`affordance.regulation.shaping`: a
    :class:`~affordance.regulation.shaping.LeverFilter` on the torsion's lever term, a
    :class:`~affordance.regulation.shaping.LagCompensation` of the finger servo; none: the
    station as it is).  ``inertia_compensation``: the controllers' wrench has the hand's own
    inertia removed (:class:`~affordance.regulation.inertia.HandInertiaSystem`, from the arm's
    and hand's joint states).  ``meshcat``: an optional ``pydrake.geometry.Meshcat`` to
    visualize in (never started here).
    """
    if not phases:
        raise ValueError("phases must name at least one controller")
    starts = [p.start_s for p in phases]
    if any(b <= a for a, b in itertools.pairwise(starts)) or starts[0] < 0:
        raise ValueError(f"phase start times must be >= 0 and increasing, got {starts!r}")
    wiring = _LoopWiring(scenario, phases, model, setup_force_N, arm_plan, wrench_filter_s,
                         check_stages(stages), inertia_compensation)  # fmt: skip
    world = GraspWorld(scenario, wiring, meshcat=meshcat)
    station, root = world.station, world.root
    station.hold(root, sides=[n for n in station.sides if n != SIDE])
    if wiring.plan is None:
        station.set_arm_command(root, SIDE, station.arm_positions(root, SIDE))
    world.law.reset(root)
    return ClosedLoop(
        station=station, diagram=world.diagram, simulator=world.simulator, model=model,
        phases=list(phases), controllers=wiring.controllers, wrench=wiring.wrench,
        wrench_true=wiring.wrench_true, grip_estimate=wiring.estimate, command=wiring.command,
        law=world.law, setup_force_N=float(setup_force_N), grip_filter=wiring.grip_filter,
        extra={} if wiring.plan is None else {"arm_plan": wiring.plan}, world=world,
    )  # fmt: skip


class _LoopWiring:
    """The :class:`~affordance.world.GraspWorld` hook of :func:`build_closed_loop`: the
    wrench, grip-estimate, command and controller systems around the station."""

    def __init__(self, scenario, phases, model, setup_force_N, arm_plan, wrench_filter_s,
                 stages, inertia_compensation) -> None:  # fmt: skip
        self.scenario, self.phases, self.model = scenario, list(phases), model
        self.setup_force_N, self.arm_plan = setup_force_N, arm_plan
        self.wrench_filter_s = wrench_filter_s
        self.lever = find_stage(stages, LeverFilter)
        self.lag = find_stage(stages, LagCompensation)
        self.inertia_compensation = inertia_compensation
        self.plan = self.grip_filter = None
        self.controllers: list[GripControllerSystem] = []

    def __call__(self, builder, st, station) -> None:
        self._wrench(builder, st, station)
        to_hand = self._command(builder, st, station)
        grip_seen = self._grip_estimate(builder, st, station, to_hand)
        if self.arm_plan is not None:
            self.plan = self.arm_plan(station, station.diagram.CreateDefaultContext())
            connect_plan(builder, st, station, SIDE, self.plan)
        self._controllers(builder, grip_seen)

    def _wrench(self, builder, st, station) -> None:
        """The tared wrench in H the controllers see (filtered, optionally with the hand's
        inertia removed) and its noiseless twin (GROUND TRUTH)."""
        side = station.side(SIDE)
        probe = station.plant.CreateDefaultContext()
        R_HS, p_SH = sensor_to_hand(station, probe, SIDE)
        tare = hand_tare_S(station, probe, SIDE)
        self.wrench = wrench = builder.AddNamedSystem(
            "wrench_H",
            HandWrenchSystem(
                R_HS,
                p_SH,
                tare,
                filter_time_constant_s=self.wrench_filter_s,
                lever_filter_s=0.0 if self.lever is None else self.lever.time_constant_s,
            ),
        )
        self.wrench_true = builder.AddNamedSystem(
            "wrench_H_true", HandWrenchSystem(R_HS, p_SH, tare)
        )
        if self.inertia_compensation:
            inertia = builder.AddNamedSystem("hand_inertia", HandInertiaSystem(station, SIDE))
            builder.Connect(
                st.GetOutputPort(f"{side.arm_name}.state"), inertia.GetInputPort("arm_state")
            )
            builder.Connect(
                st.GetOutputPort(f"{side.hand_name}.state"), inertia.GetInputPort("hand_state")
            )
            add = builder.AddNamedSystem("wrench_S_compensated", Adder(2, 6))
            builder.Connect(st.GetOutputPort(f"ft_{SIDE}.wrench_S"), add.get_input_port(0))
            builder.Connect(inertia.get_output_port(), add.get_input_port(1))
            builder.Connect(add.get_output_port(), wrench.get_input_port())
        else:
            builder.Connect(st.GetOutputPort(f"ft_{SIDE}.wrench_S"), wrench.get_input_port())
        builder.Connect(
            st.GetOutputPort(f"ft_{SIDE}.wrench_S_true"), self.wrench_true.get_input_port()
        )

    def _command(self, builder, st, station):
        """The phase switch and the optional lag compensator; returns the hand's command."""
        side = station.side(SIDE)
        self.driver = cfg = self.scenario.sides[SIDE].gripper_driver
        self.estimate = builder.AddNamedSystem(
            "grip_estimate",
            GripForceEstimateSystem(
                kd_N_s_per_m=cfg.kd_N_s_per_m,
                position_gain_per_s=cfg.position_gain_per_s,
                max_force_N=side.gripper.max_force_N,
                max_width_m=side.gripper.max_width_m,
            ),
        )
        starts = [p.start_s for p in self.phases]
        max_force = side.gripper.max_force_N
        self.command = command = builder.AddNamedSystem(
            "grip_command", _PhaseSwitch(self.setup_force_N, starts, max_force)
        )
        to_hand = command.get_output_port()
        if self.lag is not None:
            # the gripper's own data: its servo gain and pads (those of the controllers' model)
            comp = GripperLagCompensator(
                pad_force_lag_s(cfg.kd_N_s_per_m, self.model.pad),
                GripperLagConfig(float(self.lag.time_constant_s), 0.0, max_force),
            )
            comp.reset(self.setup_force_N)
            lag = builder.AddNamedSystem("grip_lag_compensator", GripLagCompensatorSystem(comp))
            builder.Connect(command.get_output_port(), lag.get_input_port())
            to_hand = lag.get_output_port()
        builder.Connect(to_hand, st.GetInputPort(f"{side.hand_name}.command"))
        return to_hand

    def _grip_estimate(self, builder, st, station, to_hand):
        """The servo's grip estimate, through the wrench's low-pass when there is one."""
        estimate, side = self.estimate, station.side(SIDE)
        builder.Connect(to_hand, estimate.GetInputPort("command"))
        builder.Connect(st.GetOutputPort(f"{side.hand_name}.state"), estimate.GetInputPort("state"))
        if self.wrench_filter_s <= 0.0:
            return estimate.get_output_port()
        self.grip_filter = builder.AddNamedSystem(
            "grip_filter", LowPassSystem(1, self.wrench_filter_s)
        )
        builder.Connect(estimate.get_output_port(), self.grip_filter.get_input_port())
        return self.grip_filter.get_output_port()

    def _controllers(self, builder, grip_seen) -> None:
        """One :class:`GripControllerSystem` per phase, fed the wrench (or a PID's target)."""
        model, wrench = self.model, self.wrench
        for k, phase in enumerate(self.phases):
            ctrl = make_controller(phase.spec, model, self.setup_force_N)
            system = builder.AddNamedSystem(
                f"controller_{k}_{phase.spec.name}", GripControllerSystem(ctrl)
            )
            if isinstance(ctrl, DeadZonePIDController):
                target = builder.AddNamedSystem(
                    f"target_{k}",
                    GripTargetSystem(model.min_grip_force, phase.spec.target_factor),
                )
                builder.Connect(wrench.get_output_port(), target.get_input_port())
                builder.Connect(
                    target.get_output_port(), system.GetInputPort("grip_force_target_N")
                )
            else:
                builder.Connect(wrench.get_output_port(), system.GetInputPort("wrench_H"))
            if not (phase.spec.name == "gsm_pi" and phase.spec.grip == "command"):
                builder.Connect(grip_seen, system.GetInputPort("grip_force_measured_N"))
            # else unconnected: the controller evaluates its model at its own last command
            builder.Connect(
                system.GetOutputPort("grip_force_command_N"), self.command.get_input_port(k)
            )
            self.controllers.append(system)


@dataclass(slots=True)
class LoopSample:
    """One step of the loop as :class:`Recorder` saw it (see its docstring for each field)."""

    t: float
    f_t_N: float
    tau_n_Nm: float
    grip_measured_N: float
    grip_command_N: float
    R_y_pred: float
    fault: float
    gt_f_t_N: float
    gt_tau_n_Nm: float
    gt_min_grip_N: float
    gt_R_y: float
    gt_slip_m: float
    gt_rotation_rad: float
    gt_rotation_x_rad: float
    gt_slipping: float
    omega_hat_rad_s: float
    gt_wrist_f_t_N: float
    gt_wrist_tau_n_Nm: float
    gt_grip_N: float


class Recorder:
    """Per-step record of the loop (an observer of :meth:`ClosedLoop.advance`): one typed
    :class:`LoopSample` per step in :attr:`samples`, :meth:`to_pandas` for the columns.

    Columns: ``t``; what the controllers see -- ``f_t_N``, ``tau_n_Nm`` (tared wrench in H),
    ``grip_measured_N``, ``grip_command_N``, ``R_y_pred`` (the controllers' model at the grip
    they see, :meth:`ClosedLoop.seen_grip_N`), ``fault``; and GROUND TRUTH -- ``gt_f_t_N``,
    ``gt_tau_n_Nm`` (the grasp load: the object's wrench on the pads from the contact results,
    in H, :func:`affordance.world.grasp_load`; the noiseless WRIST wrench, which also carries
    the hand's inertia, is ``gt_wrist_f_t_N``, ``gt_wrist_tau_n_Nm``), ``gt_grip_N`` (the grip
    the pads apply: mean normal force of the two pad contacts; ``grip_measured_N`` is the
    servo's estimate, which misses the pad force while a finger moves), ``gt_min_grip_N``
    (the truth model's f_nLS of the grasp load), ``gt_R_y`` (the truth model's margin at the
    pads' grip and that load), ``gt_slip_m`` (how far the object's material point that was
    at H's origin at t_ref has moved in H: translational slip at the grasp centre),
    ``gt_rotation_rad`` (angle of ``R_HO R_HO(t_ref)^T``), ``gt_rotation_x_rad`` (its
    component about x_H: pivoting), ``gt_slipping`` (the stick/slip law's state);
    ``omega_hat_rad_s``: the slipping-avoidance observer's estimate (NaN when another
    controller acts).  Unlike the wrist wrench the grasp load holds no inertia of the hand
    (0.6 kg below the sensor: 2.5 N more "load" at the fast lift's 4 m/s^2, and its
    rotational inertia about x_H when the arm shakes).
    """

    COLUMNS = tuple(f.name for f in fields(LoopSample))

    def __init__(self, loop: ClosedLoop, truth: TwoPadGripModel) -> None:
        self.loop = loop
        self.truth = truth
        self.samples: Trace[LoopSample] = Trace(LoopSample)
        self.X_HO_ref: RigidTransform | None = None
        self._omega_index = [
            (system, system.state_names().index("observer.omega_hat"))
            for system in loop.controllers
            if "observer.omega_hat" in system.state_names()
        ]

    def set_reference(self) -> None:
        """Measure slip and rotation from the current pose of O in H."""
        self.X_HO_ref = self._X_HO()

    def last(self) -> LoopSample:
        """The newest sample."""
        return self.samples.last()

    def _X_HO(self) -> RigidTransform:
        return self.loop.station.X_OH(self.loop.root_context, SIDE).inverse()

    def __call__(self, step: Step) -> None:
        loop, root = self.loop, step.root
        w = loop.wrench.get_output_port().Eval(loop.wrench.GetMyContextFromRoot(root))
        w_true = loop.wrench_true.get_output_port().Eval(
            loop.wrench_true.GetMyContextFromRoot(root)
        )
        grip = loop.measured_grip_N()
        grip_seen = loop.seen_grip_N()
        f_t, tau = float(np.hypot(w[1], w[2])), float(w[3])
        load = loop.world.grasp_load(step.pad_truth, root)
        gf_t, gtau = float(np.hypot(load.f_H[1], load.f_H[2])), float(load.m_H[0])
        normal = load.normal_force_N
        g_grip = float(np.mean(normal)) if normal else 0.0
        slip, rot, rot_x = self._motion()
        self.samples.append(
            root.get_time(),
            LoopSample(
                t=root.get_time(),
                f_t_N=f_t,
                tau_n_Nm=tau,
                grip_measured_N=grip,
                grip_command_N=loop.commanded_grip_N(),
                R_y_pred=loop.model.r_y(max(grip_seen, 1e-3), f_t, tau),
                fault=max(
                    float(s.GetOutputPort("fault").Eval(s.GetMyContextFromRoot(root))[0])
                    for s in loop.controllers
                ),
                gt_f_t_N=gf_t,
                gt_tau_n_Nm=gtau,
                gt_min_grip_N=self.truth.min_grip_force(gf_t, gtau),
                gt_R_y=self.truth.r_y(max(g_grip, 1e-3), gf_t, gtau),
                gt_slip_m=slip,
                gt_rotation_rad=rot,
                gt_rotation_x_rad=rot_x,
                gt_slipping=1.0 if loop.law.state == "slip" else 0.0,
                omega_hat_rad_s=self._omega(root),
                gt_wrist_f_t_N=float(np.hypot(w_true[1], w_true[2])),
                gt_wrist_tau_n_Nm=float(w_true[3]),
                gt_grip_N=g_grip,
            ),
        )

    def _motion(self) -> tuple[float, float, float]:
        """GROUND TRUTH slip (m), rotation and its part about x_H (rad) of O in H since the
        reference (zeros before :meth:`set_reference`)."""
        if self.X_HO_ref is None:
            return 0.0, 0.0, 0.0
        X = self._X_HO()
        # where the object's material point that was at H's origin (the grasp centre) is
        p_O = self.X_HO_ref.inverse().translation()
        slip = float(np.linalg.norm(X.multiply(p_O)))
        # rotation of O relative to H since t_ref, expressed in H (axis components in H)
        aa = (X.rotation() @ self.X_HO_ref.rotation().inverse()).ToAngleAxis()
        return slip, float(aa.angle()), float(aa.angle() * aa.axis()[0])

    def _omega(self, root) -> float:
        """The LuGre observer's estimate of the active slip-avoidance phase (NaN if none)."""
        omega = math.nan
        for system, k in self._omega_index:
            if system is self._active(root):
                x = system.GetMyContextFromRoot(root).get_discrete_state(0).get_value()
                omega = float(x[k])
        return omega

    def _active(self, root):
        t = root.get_time()
        active = None
        for phase, system in zip(self.loop.phases, self.loop.controllers, strict=True):
            if t > phase.start_s + 1e-9:
                active = system
        return active

    def to_pandas(self) -> pd.DataFrame:
        """One row per step, the :data:`COLUMNS`."""
        return pd.DataFrame(self.samples.columns())
