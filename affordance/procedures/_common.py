"""What every procedure shares: the scene of one grasp, stepping with the stick/slip law,
ground truth per step, taring, moving the wrench into H, and the signal table.

The episode's world is the simulation core's grasp world (:class:`affordance.world.
GraspWorld`) built from the object's scenario with the left hand's initial grasp moved to
the episode's pose: the station places both arms by IK at their pre-grasp configurations
(pads 1 mm off the faces), so no approach needs simulating.  Per plant step (1/650 s = one
F/T sample) the core's loop (:func:`affordance.world.advance`) advances the simulator,
updates the stick/slip law, and runs the observers: the GROUND TRUTH record of the left
pads' contact (validation only), the procedure's own, and the stop rule, which ends the
episode ``post_slip_s`` after the first slip during the action.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, fields

import numpy as np
import pandas as pd
from pydrake.systems.primitives import LogVectorOutput

from affordance.grasp import transform_wrench
from affordance.sim.ft_sensor import (
    WRENCH_NAMES,
    FTSensorNoise,
    Tare,
    gravity_wrench_S,
    hand_momentum_W,
)
from affordance.station.control import actuators_of, connect_plan
from affordance.station.hardware import LEFT_HAND
from affordance.station.layout import grasp_heights, right_grasp_x
from affordance.station.objects import (
    OBJECT_ALIASES,
    list_objects,
    object_spec_for,
    resolve_object_ref,
)
from affordance.world import (
    GraspTruth,
    GraspWorld,
    SimulationFailed,
    Step,
    Trace,
    grasp_scenario,
)
from affordance.world.ft import WristFTRecord

__all__ = [
    "OBJECT_ALIASES",
    "TRUTH_COLUMNS",
    "EpisodeFailure",
    "EpisodeWorld",
    "Outcome",
    "Run",
    "graspable_object_ref",
    "grip_sequence",
    "load_bound",
    "make_scenario",
    "right_grasp_x",
    "run_motion",
]

#: Shipped objects that are scenery, not grasped by the training procedures.
_FIXTURES = ("table", "bowl")
_GRASP_DEPTH_M = 0.02  # H below the top edge in the station's top-down grasps
_MIN_OPENING_M = 0.002  # pad clearance on each side when the hand opens around the object
_MIN_WINDOW_S = 0.42  # the slip extraction needs 2 fit windows (0.2 s) after act start


class EpisodeFailure(RuntimeError):
    """An episode could not complete (grasp, IK, divergence); the message is the reason."""


def graspable_object_ref(name: str) -> str:
    """The reference (a string) of the object a user's name means, checked graspable by
    the procedures: a shipped object (``"box"`` -> ``"uniform_box"``) or, for your own
    model, the absolute path of its sidecar YAML (:func:`~affordance.station.objects.
    resolve_object_ref`).  Not :func:`affordance.campaign.object_check.resolve_object`,
    which returns the checked :class:`~affordance.station.objects.ObjectSpec`.

    >>> graspable_object_ref("box"), graspable_object_ref("label_box")
    ('uniform_box', 'label_box')
    """
    ref = resolve_object_ref(name)
    if ref.sidecar is not None:
        return str(ref.sidecar)
    if ref.name not in _graspable():
        raise ValueError(
            f"object {name!r} is scenery, not grasped by the procedures; expected one of "
            f"{sorted({*_graspable(), *OBJECT_ALIASES})} or the path of your model's "
            "sidecar .yaml / .sdf"
        )
    return ref.name


def _graspable() -> tuple[str, ...]:
    """The shipped objects the procedures grasp: every box of the catalog."""
    return tuple(n for n in list_objects() if n not in _FIXTURES)


def make_scenario(obj: str, pose_x_m: float, pose_y_m: float, angle_rad: float, *,
                  noise: bool, seed: int, fast_pad_mesh: bool,
                  arm_gain_scale: float = 1.0):  # fmt: skip
    """The object's station scenario with the left grasp at the episode's pose and the right
    hand holding the object beside it (:func:`~affordance.world.scene.grasp_scenario`).

    ``pose_y_m`` moves H along ``z_O`` from the standard depth (2 cm below the top edge);
    ``angle_rad`` turns the hand about its grasp axis ``x_H``.  The sensors' seeds are
    ``2 seed`` (left) and ``2 seed + 1`` (right).
    """
    spec = object_spec_for(obj)
    width = LEFT_HAND.max_width_m - 2 * _MIN_OPENING_M
    xs = np.linspace(-spec.length_m / 2, spec.length_m / 2, 9)
    if float(np.max(spec.thickness_at(xs))) > width:
        raise ValueError(
            f"object {spec.name!r} is too thick for the hands (grasp faces up to "
            f"{width:.3f} m apart fit), got thickness {spec.size_m[1]!r} m"
        )
    z0 = float(spec.size_m[2]) / 2 - _GRASP_DEPTH_M  # H 2 cm below the top edge
    z = z0 + pose_y_m
    lo, hi = grasp_heights(spec)
    if not lo <= z <= hi:
        raise ValueError(
            f"pose_y_m {pose_y_m!r} puts the pads off the grasp face (H at z_O = {z:.4f} m, "
            f"allowed [{lo:.4f}, {hi:.4f}] m)"
        )
    return grasp_scenario(
        obj, pose_x_m, left_z_m=z, left_angle_rad=angle_rad,
        right_x_m=right_grasp_x(spec, pose_x_m), right_z_m=z0,
        noise=noise, sensor_seeds=[(seed * 2 + i) % 2**63 for i in range(2)],
        arm_gain_scale=arm_gain_scale, fast_pad_mesh=fast_pad_mesh,
    )  # fmt: skip


#: The ground-truth signal columns (:class:`~affordance.world.GraspTruth` fields, ``gt_``).
TRUTH_COLUMNS = tuple(f"gt_{f.name}" for f in fields(GraspTruth))


class EpisodeWorld:
    """The grasp world of one episode (:class:`~affordance.world.GraspWorld`) with the
    procedure's arm plans, the 650 Hz state logger, the wrist F/T record and the
    ground-truth record.

    The scenario's wrist sensors are recorded by the step loop
    (:class:`~affordance.world.ft.WristFTRecord`, the same readings as the station's sensor
    systems would log) rather than built into the diagram: the episode only records them,
    and the record costs no Python inside Drake's step.

    Parameters
    ----------
    scenario, spec
        From :func:`make_scenario`.
    plans
        ``callable(station, probe_context) -> {side: JointPlan}``: the arm motions of the
        procedure, planned from the pre-grasp configuration (the other arms hold still).
    meshcat
        Optional ``Meshcat`` to record the episode in.
    """

    def __init__(self, scenario, spec, plans: Callable | None, *, options, meshcat=None):
        self.options = options
        self.spec = spec
        self.plans: dict = {}
        self.loggers: dict = {}
        sensors = {n: s.ft_sensor for n, s in scenario.sides.items() if s.ft_sensor.enabled}
        scenario = _without_ft_systems(scenario)
        try:
            self.world = GraspWorld(scenario, self._wire(plans), spec=spec,
                                    thresholds=options.thresholds, meshcat=meshcat)  # fmt: skip
        except ValueError as exc:  # IK of the initial grasp (ScenarioError)
            raise EpisodeFailure(f"cannot place the arms at the grasp: {exc}") from None
        w = self.world
        self.station = st = w.station
        self.diagram, self.simulator, self.root = w.diagram, w.simulator, w.root
        st.hold(self.root, sides=[s for s in st.sides if s not in self.plans])
        for s in st.sides:  # hands open where they are until the procedure closes them
            st.set_gripper_command(
                self.root, s, width_m=st.hand_width_m(self.root, s), force_N=10.0
            )
        self.plant, self.pads, self.law = st.plant, w.pads, w.law
        self.ft = WristFTRecord(st.plant, {
            side: (st.side(side).ft_weld, cfg.rate_hz,
                   FTSensorNoise() if cfg.noise else FTSensorNoise.noiseless(), cfg.seed)
            for side, cfg in sensors.items()
        })  # fmt: skip
        self.truth: Trace[GraspTruth] = Trace(GraspTruth)
        pc = st.plant_context(self.root)
        self.X_HS = st.side("left").ft_weld.frame_on_child().CalcPose(pc, st.frame_H("left"))
        self.X_HS_right = (
            st.side("right").ft_weld.frame_on_child().CalcPose(pc, st.frame_H("right"))
        )
        self.p_WO0 = st.object_body.EvalPoseInWorld(pc).translation().copy()
        # the right grasp as designed (X_OR), for the kinematic grasp pose
        self.X_OR = scenario.sides["right"].grasp.X_OH.GetDeterministicValue()
        self.wall_sim_s = 0.0
        self.cpu_sim_s = 0.0
        self.load_capped = False

    def _wire(self, plans: Callable | None) -> Callable:
        """The :class:`GraspWorld` hook: the arm plans and the 650 Hz state logger."""

        def wire(builder, system, st):
            probe = st.diagram.CreateDefaultContext()
            try:
                self.plans = plans(st, probe) if plans is not None else {}
            except (RuntimeError, ValueError) as exc:
                raise EpisodeFailure(f"cannot plan the motion: {exc}") from None
            for side, plan in self.plans.items():
                connect_plan(builder, system, st, side, plan)
            period = 1.0 / 650.0
            self.loggers = {
                "state": LogVectorOutput(system.GetOutputPort("state"), builder, period)
            }

        return wire

    # ------------------------------------------------------------------ per step
    def record_truth(self, step: Step) -> None:
        """Observer: append the ground truth of the left pads at this step (the pad truth
        the law used, :attr:`Step.pad_truth`)."""
        st, root = self.station, step.root
        load = self.world.grasp_load(step.pad_truth, root)
        f_H, m_H = load.f_H, load.m_H
        self.truth.append(
            root.get_time(),
            GraspTruth(
                math.hypot(f_H[1], f_H[2]),
                f_H[1],
                f_H[2],
                m_H[0],
                load.normal_force_N[0],
                load.normal_force_N[1],
                load.max_slip_speed_m_s,
                1.0 if self.law.state == "slip" else 0.0,
                st.X_OH(root, "left").translation()[0],
            ),
        )

    def object_moved_m(self) -> float:
        pc = self.station.plant_context(self.root)
        p = self.station.object_body.EvalPoseInWorld(pc).translation()
        return float(np.linalg.norm(p - self.p_WO0))

    def kinematic_pose_x_m(self, run: Run, t_s: float) -> float:
        """``^O x_H`` of the left hand at ``t_s`` as the robot measures it: both arms'
        joint encoders (``q_<side>_j<i>`` of ``run``), the kinematics, and the designed
        pose ``X_OR`` of the right hand that holds the object, ``[X_OR X_RH(q)]_x``.

        The grasp pose at slip onset: a load builds through ~0.3-0.7 mm of pre-slip creep
        along the object (and the arms settle ~0.1 mm after the grasp closes); on a graded
        face (the label box's varnish band, ~1 N/mm at 25 N) that is 1.5 % of ``f_slip``.
        The object is assumed fixed in the firm right grasp as designed; that grasp's own
        creep (~0.01-0.1 mm) is the error.
        """
        plant, st = self.plant, self.station
        ctx = plant.CreateDefaultContext()
        for side in ("left", "right"):
            q = [np.interp(t_s, run.t, run.signals[f"q_{side}_j{j}"]) for j in range(1, 8)]
            plant.SetPositions(ctx, st.side(side).arm, q)
        X_RH = st.frame_H("left").CalcPose(ctx, st.frame_H("right"))
        return float(self.X_OR.multiply(X_RH.translation())[0])

    def run(self, t_end: float, observers=(), *, act_start_s: float,
            window_start_s: float | None = None,
            load_ceiling_N: float | None = None) -> Run:  # fmt: skip
        """Step to ``t_end`` (or ``post_slip_s`` after the first slip after ``act_start_s``,
        but at least until the slip extraction's window from ``window_start_s`` (default
        ``act_start_s``) is long enough).  ``load_ceiling_N``: also stop, without a slip,
        once the pads' tangential load reaches it (the robot stops loading at its hardware
        limit; its F/T reads that load within its noise, checked every 0.1 s).
        ``observers`` (``observer(step)``) run after the truth is recorded."""
        h = self.plant.time_step()
        start, cpu_start = time.perf_counter(), time.process_time()
        self.law.reset(self.root)
        self.record_truth(Step(self.root, self.root.get_time(), 0, self.law))
        self.load_capped = False
        stop = _EpisodeStop(self, act_start_s, window_start_s, load_ceiling_N)
        n_end = math.floor(t_end / h + 1e-9)
        if len(self.ft) == 0:  # sample 0 is read after the initialization, as a logger does
            self.simulator.Initialize()
            self.ft.sample(self.root)
        try:
            self.world.run(n_end * h, [self.record_truth, self.ft, *observers, stop],
                           feed_truth=True)  # fmt: skip
        except SimulationFailed as exc:
            raise EpisodeFailure(str(exc)) from None
        self.wall_sim_s = time.perf_counter() - start
        self.cpu_sim_s = time.process_time() - cpu_start
        return self._collect(stop.t_slip)

    # ------------------------------------------------------------------ signals
    def _hand_gravity(self):
        """Mass and mass centre (in S) of what hangs on the left sensor: palm and fingers."""
        st = self.station
        s = st.side("left")
        pc = st.plant_context(self.root)
        S = s.ft_weld.frame_on_child()
        mass, moment = 0.0, np.zeros(3)
        for name in ("palm", "finger_a", "finger_b"):
            b = st.plant.GetBodyByName(name, s.hand)
            m = b.default_mass()
            p = b.body_frame().CalcPose(pc, S).multiply(b.default_com())
            mass += m
            moment += m * p
        return mass, moment / mass

    def _collect(self, t_slip) -> Run:
        st, o = self.station, self.options
        logs = {k: v.FindLog(self.root) for k, v in self.loggers.items()}
        t = logs["state"].sample_times().copy()
        n = t.size
        state = logs["state"].data().T[:n]
        w = {s: self.ft.wrench_S(s)[:n] for s in st.sides}
        window = (o.tare_start_s, o.tare_end_s)
        tared = {s: Tare(*window).fit_transform(t, w[s]) for s in st.sides}
        # the left wrist moves in some procedures: remove the change of the hand's own
        # weight since the tare (known hand model and kinematics, as a robot does)
        # and its inertia (reading = contact + gravity - d/dt momentum of the hand)
        R_WS, dL = self._hand_motion(t, state)
        mass, p_SCm = self._hand_gravity()
        G = gravity_wrench_S(mass, p_SCm, R_WS, st.plant.gravity_field().gravity_vector())
        in_tare = (t >= window[0]) & (t < window[1])
        left_S = tared["left"] - (G - G[in_tare].mean(axis=0)) + (dL - dL[in_tare].mean(axis=0))
        left_H = transform_wrench(left_S, self.X_HS)
        right_H = transform_wrench(tared["right"], self.X_HS_right)
        tt = np.asarray(self.truth.t)
        idx = np.searchsorted(tt, t - 1e-9)
        ok = (idx < tt.size) & (np.abs(tt[np.minimum(idx, tt.size - 1)] - t) < 1e-7)
        truth = np.full((n, len(TRUTH_COLUMNS)), np.nan)
        rows = self.truth.array()
        truth[ok] = rows[idx[ok]]
        cols = {"t": t}
        for side, arr in (("left", left_H), ("right", right_H)):
            for i, c in enumerate(WRENCH_NAMES):
                cols[f"{side}_{c}"] = arr[:, i]
        plant = st.plant
        for side in ("left", "right"):
            s = st.side(side)
            for kind, offset in (("q", 0), ("v", plant.num_positions())):
                for j, a in enumerate(_joints(plant, s.arm), start=1):
                    start = (a.position_start() if kind == "q" else a.velocity_start()) + (
                        offset if kind == "v" else 0
                    )
                    cols[f"{kind}_{side}_j{j}"] = state[:, start]
            fa = plant.GetJointByName("finger_a_joint", s.hand)
            fb = plant.GetJointByName("finger_b_joint", s.hand)
            cols[f"gripper_{side}_width_m"] = (
                state[:, fa.position_start()] + state[:, fb.position_start()]
            )
        for i, name in enumerate(TRUTH_COLUMNS):
            cols[name] = truth[:, i]
        df = pd.DataFrame(cols)
        return Run(
            signals=df,
            t=t,
            left_S=left_S,
            left_H=left_H,
            truth=truth,
            t_slip=t_slip,
            sim_time_s=float(t[-1]),
            wall_sim_s=self.wall_sim_s,
            cpu_sim_s=self.cpu_sim_s,
            transitions=list(self.law.transitions),
        )

    def _hand_motion(self, t, state) -> tuple[np.ndarray, np.ndarray]:
        """``R_WS`` per sample and the wrench ``d/dt`` (spatial momentum) of the hand's
        palm and fingers, about S in S (force first), from the joint states.

        What a robot knows: its kinematics, the hand's mass properties and the joint
        encoders; the momentum rate is a finite difference of the logged velocities.
        """
        st = self.station
        plant = st.plant
        ctx = plant.CreateDefaultContext()
        s = st.side("left")
        S = s.ft_weld.frame_on_child()
        bodies = [plant.GetBodyByName(n, s.hand) for n in ("palm", "finger_a", "finger_b")]
        inertia = [b.default_spatial_inertia() for b in bodies]
        n = state.shape[0]
        R_WS = np.empty((n, 3, 3))
        p_WS = np.empty((n, 3))
        h = np.empty((n, 6))  # momentum about the world origin, in W: [linear, angular]
        for i, x in enumerate(state):
            plant.SetPositionsAndVelocities(ctx, x)
            X = S.CalcPoseInWorld(ctx)
            R_WS[i], p_WS[i] = X.rotation().matrix(), X.translation()
            h[i] = hand_momentum_W(bodies, inertia, ctx)
        dh = np.gradient(h, t, axis=0) if n > 2 else np.zeros_like(h)
        # d/dt momentum about O = net wrench on the hand about O; about S: m_S = m_O - p_S x f
        m_S = dh[:, 3:] - np.cross(p_WS, dh[:, :3])
        f_S = np.einsum("nji,nj->ni", R_WS, dh[:, :3])
        m_S = np.einsum("nji,nj->ni", R_WS, m_S)
        return R_WS, np.concatenate([f_S, m_S], axis=1)


class _EpisodeStop:
    """Observer: when an episode's stepping ends (see :meth:`EpisodeWorld.run`), and the
    divergence check every 0.1 s (65 steps); ``t_slip`` is the first slip after the act's
    start, s (None until then)."""

    def __init__(self, world: EpisodeWorld, act_start_s: float, window_start_s, load_ceiling_N):
        self.world = world
        self.act_start_s = act_start_s
        self.w0 = act_start_s if window_start_s is None else window_start_s
        self.min_end = self.w0 + _MIN_WINDOW_S
        self.ceiling = load_ceiling_N
        self.post_slip_steps = round(world.options.post_slip_s / world.plant.time_step())
        self.t_slip: float | None = None
        self.stop_k: int | None = None

    def __call__(self, step: Step) -> bool:
        k, t, w = step.k, step.t, self.world
        if self.t_slip is None and t >= self.act_start_s:
            slips = [x for x in w.law.transitions
                     if x.state == "slip" and x.time_s >= self.act_start_s]  # fmt: skip
            if slips:
                self.t_slip = slips[0].time_s
                self.stop_k = k + self.post_slip_steps
        if k % 65 == 0:
            capped = self.ceiling is not None and self.t_slip is None and t >= self.min_end
            if capped and abs(w.truth.last().f_t_N) >= self.ceiling:
                w.load_capped = True
                return True
            moved = w.object_moved_m()
            # After the first slip the object may fall out of the hand: only a
            # non-finite state counts as divergence then.
            if not math.isfinite(moved) or (self.t_slip is None and moved > w.options.divergence_m):
                raise EpisodeFailure(
                    f"the simulation diverged: the object moved {moved:.3g} m by t = {t:.3f} s"
                )
        return (
            self.stop_k is not None
            and k >= self.stop_k
            and (t >= self.min_end or self.t_slip < self.w0)
        )


def _without_ft_systems(scenario):
    """A copy of ``scenario`` whose sides build no wrist F/T systems (the episode records
    the sensors in the step loop, :class:`~affordance.world.ft.WristFTRecord`)."""
    sides = {
        name: dataclasses.replace(
            side, ft_sensor=dataclasses.replace(side.ft_sensor, enabled=False)
        )
        for name, side in scenario.sides.items()
    }
    return dataclasses.replace(scenario, sides=sides)


def _joints(plant, arm) -> list:
    return [a.joint() for a in actuators_of(plant, arm)]


@dataclass
class Run:
    """What :meth:`EpisodeWorld.run` recorded (signals table and the arrays behind it)."""

    signals: pd.DataFrame
    t: np.ndarray
    left_S: np.ndarray  # tared, hand weight compensated, sensor frame S
    left_H: np.ndarray  # the same in H
    truth: np.ndarray  # TRUTH_COLUMNS, NaN where not sampled
    t_slip: float | None
    sim_time_s: float
    wall_sim_s: float
    transitions: list
    cpu_sim_s: float = math.nan  # CPU time of the stepping loop, s

    def truth_column(self, name: str) -> np.ndarray:
        return self.truth[:, TRUTH_COLUMNS.index(name)]

    def gt_peak(self, name: str, act_start_s: float, *, absolute: bool = True) -> float:
        """Ground-truth load at slip onset: the peak of ``name`` from the action's start to
        the first slip (one sample after the law switched), NaN if there was no slip."""
        if self.t_slip is None:
            return math.nan
        x = self.truth_column(name)
        sel = (self.t >= act_start_s) & (self.t <= self.t_slip + 1.5 / 650.0)
        v = np.abs(x[sel]) if absolute else x[sel]
        return float(np.nanmax(v)) if v.size else math.nan

    def gt_at_onset(self, name: str) -> float:
        """Ground truth ``name`` at the sample of the first slip (NaN if none)."""
        if self.t_slip is None:
            return math.nan
        i = int(np.argmin(np.abs(self.t - self.t_slip)))
        return float(self.truth_column(name)[i])


@dataclass
class Outcome:
    """A procedure's result before it becomes a record: the F/T event and the truth."""

    event: object  # affordance.signals.SlipEvent
    run: Run
    world: EpisodeWorld
    gt: dict
    censored_bound: float | None = None  # no slip up to this load (the F/T's), else None


def load_bound(run_: Run, act_start_s: float, channel: str = "f_t", window: int = 20) -> float:
    """The largest load the left wrist measured during the action: a ``window``-sample
    (31 ms at 650 Hz) moving average of ``f_t = hypot(f_y, f_z)`` or ``|t_x|`` in H (the
    average keeps the sensor's noise from raising the bound)."""
    w = run_.left_H[run_.t >= act_start_s]
    x = np.hypot(w[:, 1], w[:, 2]) if channel == "f_t" else np.abs(w[:, 3])
    if x.size < window:
        return float(np.max(x)) if x.size else math.nan
    return float(np.max(np.convolve(x, np.ones(window) / window, mode="valid")))


def grip_sequence(world: EpisodeWorld, grip_force_N: float) -> list:
    """Close the right gripper now (firm hold) and the left hand after the tare.

    Returns the step observers to pass to :meth:`EpisodeWorld.run`.
    """
    st, o = world.station, world.options
    st.grip(world.root, "right", o.right_grip_force_N)
    done = {"left": False}

    def close_left(step: Step) -> None:
        if not done["left"] and step.t >= o.tare_end_s - 1e-12:
            st.grip(step.root, "left", grip_force_N)
            done["left"] = True

    return [close_left]


def run_motion(scenario, spec, episode, options, plans, duration_s: float, extract, settings,
               meshcat=None, load_ceiling_N=None):  # fmt: skip
    """The common body of sliding, pushing and rotating: build the episode's world with the
    arm ``plans``, close both grippers, act for ``duration_s`` from ``act_start_s`` (or until
    just after the slip, or until the load reaches ``load_ceiling_N``), and extract the slip
    from the left wrist with ``extract``.

    Returns ``(world, run, event)``.
    """
    world = EpisodeWorld(scenario, spec, plans, options=options, meshcat=meshcat)
    observers = grip_sequence(world, episode.grip_force_N)
    t0 = options.act_start_s
    run_ = world.run(t0 + duration_s, observers, act_start_s=t0, load_ceiling_N=load_ceiling_N)
    event = extract(run_.t, run_.left_S, X_HS=world.X_HS, settings=settings,
                    act_start_s=t0, act_end_s=None)  # fmt: skip
    return world, run_, event
