"""The minimal two-pad friction rig: a force-controlled parallel gripper on a wrist F/T sensor.

A plant of its own, built body by body (not a station scenario): the test bench of the
stick/slip law and the contact truth, and the engine's ceiling in
``benchmarks/bench_episode.py --floor``.  It steps with the core's one loop
(:func:`affordance.world.advance`).

Kinematic chain (model instance ``"rig"``)::

    world -[prismatic "slide", x, PD]-> carriage -[revolute "twist", y, PD]-> flange
          -[WELD "wrist" = F/T sensor]-> hand -[prismatic "finger_l", +y, force]-> finger_l
                                              -[prismatic "finger_r", -y, force]-> finger_r

Each finger carries a compliant hydroelastic sphere pad (:class:`~affordance.sim.pads.SpherePad`)
centred on its body origin; the pads squeeze a rigid box (model instance ``"object"``) along
the grasp axis y.  The box is tied to the world by a ``LinearBushingRollPitchYaw`` -- the other,
firmly holding arm of [Vina] Figs. 7 and 9 -- which can let go at ``release_s`` (the box then
hangs in the grasp).  The twist axis y passes through the grasp centre (world origin, the
box's centre); the hand frame H = sensor frame S sits ``hand_offset_m`` above it.

Timeline: hand empty and at rest until ``close_s`` (tare window ``[tare_start_s, close_s)``);
grip force ramps to ``grip_force_N`` over ``grip_ramp_s``; optional release of the bushing at
``release_s``; from ``motion_start_s`` the carriage slides along x at ``slide_speed_m_s``
([Vina] Fig. 7) or the wrist twists about y at ``twist_rate_rad_s`` (Fig. 9), with a
velocity ramp of ``motion_ramp_s``.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Literal

import numpy as np
from pydrake.geometry import (
    AddContactMaterial,
    AddRigidHydroelasticProperties,
    Box,
    ProximityProperties,
    Sphere,
)
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.plant import (
    AddMultibodyPlant,
    CoulombFriction,
    MultibodyPlantConfig,
)
from pydrake.multibody.tree import (
    FixedOffsetFrame,
    LinearBushingRollPitchYaw,
    PdControllerGains,
    PrismaticJoint,
    RevoluteJoint,
    SpatialInertia,
    WeldJoint,
)
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from affordance._validation import as_nonnegative, as_positive
from affordance.sim.contact_truth import ContactTruthSystem
from affordance.sim.ft_sensor import (
    WRENCH_NAMES,
    FTSensorNoise,
    Tare,
    add_wrist_ft_sensor,
    gravity_wrench_S,
    shift_wrench,
)
from affordance.sim.pads import SpherePad
from affordance.sim.stick_slip import (
    SlipThresholds,
    StickSlipFriction,
    Transition,
    object_friction_for,
)
from affordance.world.loop import Step, advance

__all__ = ["Rig", "RigConfig", "RigResult", "build_rig", "run_rig"]

_BODY_MASS_KG = {"carriage": 0.5, "flange": 0.2, "hand": 0.3, "finger": 0.05}


@dataclass
class RigConfig:
    """Settings of one rig episode (SI units; see the module docstring for the timeline).

    Notes on some fields:

    * ``mu_static`` / ``mu_kinetic``: COMBINED pad/object coefficients.  The pads carry
      ``mu_static`` themselves; the box's coefficient is solved for the target
      (:func:`~affordance.sim.stick_slip.object_friction_for`).  ``stick_slip=False`` runs
      Drake's plain Coulomb friction at ``mu_kinetic`` (no static peak).
    * ``mu_of_contact_point``: optional position-dependent friction of the box, see
      :class:`~affordance.sim.stick_slip.StickSlipFriction`.
    * ``pad_rpy_rad``: orientation of the pad mesh in the finger frame; the default keeps a
      mesh vertex on the pad normal (see :class:`~affordance.sim.pads.SpherePad`).
    * ``bushing_*``: the holding arm.  Scale the stiffness with the expected slip load so the
      slip comes a few tenths of a second into the motion; the default torsional damping is
      light, so after the first torsional slip the box rebounds and stick-slip cycles follow.
    * ``ft_noise``: ``None`` is the ATI Mini45 default of
      :class:`~affordance.sim.ft_sensor.FTSensorNoise`; ``seed`` seeds it.
    * ``log_truth``: log the GROUND TRUTH contact system at 650 Hz (costs Python time).
    * ``ft_sensor``: build the wrist F/T sensor systems (Python, evaluated every step);
      False leaves a rig with no Python in Drake's step (the engine's own speed; the
      result's wrenches are then NaN).
    """

    motion: Literal["slide", "twist", "hold"] = "slide"
    grip_force_N: float = 10.0
    mu_static: float = 1.0
    mu_kinetic: float = 0.7
    stick_slip: bool = True
    thresholds: SlipThresholds = field(default_factory=SlipThresholds)
    mu_of_contact_point: Callable[[np.ndarray], tuple[float, float]] | None = None
    pad: SpherePad = field(default_factory=SpherePad)
    pad_gap_m: float = 5e-4
    pad_rpy_rad: tuple[float, float, float] = (0.0, 0.0, 0.0)
    object_half_size_m: tuple[float, float, float] = (0.06, 0.02, 0.02)
    object_mass_kg: float = 0.1
    object_resolution_hint_m: float = 0.04
    time_step_s: float = 1.0 / 650.0
    discrete_contact_approximation: str = "lagged"
    contact_model: str = "hydroelastic_with_fallback"
    gravity: bool = True
    wrist_angle_rad: float = 0.0
    hand_offset_m: float = 0.05
    finger_damping_N_s_per_m: float = 20.0
    bushing_stiffness_N_per_m: float = 2000.0
    bushing_damping_N_s_per_m: float = 40.0
    bushing_torsion_stiffness_Nm_per_rad: float = 2.0
    bushing_torsion_damping_Nm_s_per_rad: float = 2e-3
    tare_start_s: float = 0.015
    close_s: float = 0.04
    grip_ramp_s: float = 0.02
    release_s: float | None = None
    motion_start_s: float = 0.12
    motion_ramp_s: float = 0.02
    slide_speed_m_s: float = 0.02
    twist_rate_rad_s: float = 0.6
    duration_s: float = 1.0
    ft_rate_hz: float = 650.0
    ft_noise: FTSensorNoise | None = None
    seed: int = 0
    log_truth: bool = True
    ft_sensor: bool = True

    def __post_init__(self) -> None:
        if self.motion not in ("slide", "twist", "hold"):
            raise ValueError(f"motion must be 'slide', 'twist' or 'hold', got {self.motion!r}")
        for name in (
            "grip_force_N",
            "time_step_s",
            "object_mass_kg",
            "object_resolution_hint_m",
            "hand_offset_m",
            "ft_rate_hz",
            "duration_s",
        ):
            as_positive(name, getattr(self, name))
        for name in (
            "mu_static",
            "mu_kinetic",
            "pad_gap_m",
            "finger_damping_N_s_per_m",
            "bushing_stiffness_N_per_m",
            "bushing_damping_N_s_per_m",
            "bushing_torsion_stiffness_Nm_per_rad",
            "bushing_torsion_damping_Nm_s_per_rad",
            "tare_start_s",
            "grip_ramp_s",
            "motion_ramp_s",
            "slide_speed_m_s",
        ):
            as_nonnegative(name, getattr(self, name))
        as_positive("object_half_size_m", self.object_half_size_m)
        if self.mu_kinetic > self.mu_static:
            raise ValueError(
                f"mu_kinetic ({self.mu_kinetic!r}) must be <= mu_static ({self.mu_static!r})"
            )
        if not self.tare_start_s < self.close_s <= self.motion_start_s:
            raise ValueError(
                "need tare_start_s < close_s <= motion_start_s, got "
                f"{self.tare_start_s!r}, {self.close_s!r}, {self.motion_start_s!r}"
            )
        steps = 1.0 / (self.ft_rate_hz * self.time_step_s)
        if abs(steps - round(steps)) > 1e-9:
            raise ValueError(
                f"time_step_s ({self.time_step_s!r}) must divide the F/T period "
                f"1/{self.ft_rate_hz!r} s (e.g. 1/650 or 1/1300 s)"
            )

    @property
    def end_s(self) -> float:
        return self.motion_start_s + self.duration_s

    @property
    def ft_noise_or_default(self) -> FTSensorNoise:
        """The sensor noise in use (``ft_noise=None`` means the Mini45 default)."""
        return FTSensorNoise() if self.ft_noise is None else self.ft_noise

    @property
    def pad_mu(self) -> float:
        """The pads' own coefficient: the static one (the object's is solved from it)."""
        return self.mu_static if self.mu_static > 0 else 1.0


@dataclass
class Rig:
    """The built rig: diagram and handles (from :func:`build_rig`)."""

    config: RigConfig
    diagram: object
    plant: object
    scene_graph: object
    object_body: object
    pad_bodies: list
    wrist_joint: object
    bushing: object
    sensor: object  # WristFTSensor, None without (RigConfig.ft_sensor False)
    truth: object
    loggers: dict

    def make_law(self) -> StickSlipFriction:
        c = self.config
        return StickSlipFriction(
            self.plant,
            self.scene_graph,
            self.object_body,
            self.pad_bodies,
            c.mu_static,
            c.mu_kinetic,
            thresholds=c.thresholds,
            mu_of_contact_point=c.mu_of_contact_point,
        )


def _add_body(plant, name, instance, mass, size=(0.02, 0.02, 0.02)):
    return plant.AddRigidBody(name, instance, SpatialInertia.SolidBoxWithMass(mass, *size))


def _motion_trajectory(c: RigConfig) -> PiecewisePolynomial:
    """Desired [slide, twist, finger_l, finger_r] positions; smooth velocity ramp."""
    speed = {"slide": (c.slide_speed_m_s, 0.0), "twist": (0.0, c.twist_rate_rad_s)}
    vx, vt = speed.get(c.motion, (0.0, 0.0))
    t0, r, t1 = c.motion_start_s, max(c.motion_ramp_s, 1e-6), c.end_s
    breaks = [0.0, t0, t0 + r, max(t1, t0 + 2 * r)]
    s = np.array([0.0, 0.0, 0.5 * r, 0.5 * r + (breaks[3] - t0 - r)])
    ds = np.array([0.0, 0.0, 1.0, 1.0])
    q = np.vstack([vx * s, c.wrist_angle_rad + vt * s, 0 * s, 0 * s])
    v = np.vstack([vx * ds, vt * ds, 0 * ds, 0 * ds])
    return PiecewisePolynomial.CubicHermite(breaks, q, v)


def _grip_trajectory(c: RigConfig) -> PiecewisePolynomial:
    t_end = max(c.end_s, c.close_s + c.grip_ramp_s) + 1.0
    breaks = [0.0, c.close_s, c.close_s + max(c.grip_ramp_s, 1e-6), t_end]
    f = np.array([0.0, 0.0, c.grip_force_N, c.grip_force_N])
    return PiecewisePolynomial.FirstOrderHold(breaks, np.vstack([0 * f, 0 * f, f, f]))


def build_rig(config: RigConfig | None = None, meshcat=None) -> Rig:
    """Build the rig's diagram (plant, SceneGraph, trajectories, F/T sensor, truth, loggers)."""
    c = RigConfig() if config is None else config
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(
        MultibodyPlantConfig(
            time_step=c.time_step_s,
            discrete_contact_approximation=c.discrete_contact_approximation,
            contact_model=c.contact_model,
        ),
        builder,
    )
    if not c.gravity:
        plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, 0.0])
    rig = plant.AddModelInstance("rig")
    obj = plant.AddModelInstance("object")
    m = _BODY_MASS_KG
    carriage = _add_body(plant, "carriage", rig, m["carriage"])
    flange = _add_body(plant, "flange", rig, m["flange"])
    hand = _add_body(plant, "hand", rig, m["hand"], (0.04, 0.1, 0.02))
    fingers = [_add_body(plant, f"finger_{s}", rig, m["finger"]) for s in "lr"]
    half = np.asarray(c.object_half_size_m, dtype=float)
    box = plant.AddRigidBody(
        "box", obj, SpatialInertia.SolidBoxWithMass(c.object_mass_kg, *2 * half)
    )

    W = plant.world_frame()
    slide = plant.AddJoint(PrismaticJoint("slide", W, carriage.body_frame(), [1, 0, 0]))
    twist = plant.AddJoint(
        RevoluteJoint("twist", carriage.body_frame(), flange.body_frame(), [0, 1, 0])
    )
    wrist = plant.AddJoint(
        WeldJoint(
            "wrist", flange.body_frame(), hand.body_frame(), RigidTransform([0, 0, c.hand_offset_m])
        )
    )
    offset = half[1] + c.pad.radius_m + c.pad_gap_m
    for finger, sign, name in ((fingers[0], -1.0, "l"), (fingers[1], 1.0, "r")):
        seat = plant.AddFrame(
            FixedOffsetFrame(
                f"seat_{name}",
                hand.body_frame(),
                RigidTransform([0, sign * offset, -c.hand_offset_m]),
            )
        )
        plant.AddJoint(
            PrismaticJoint(
                f"finger_{name}",
                seat,
                finger.body_frame(),
                [0, -sign, 0],  # towards the box
                damping=c.finger_damping_N_s_per_m,
            )
        )
    for j, gains in ((slide, (1e5, 700.0)), (twist, (1e3, 2.5))):  # about critically damped
        act = plant.AddJointActuator(f"act_{j.name()}", j)
        act.set_controller_gains(PdControllerGains(p=gains[0], d=gains[1]))
    for s in "lr":
        plant.AddJointActuator(f"act_finger_{s}", plant.GetJointByName(f"finger_{s}"))

    # contact: rigid hydroelastic box; compliant sphere pads with the STATIC coefficient,
    # the box's coefficient solved for the wanted combined value (see stick_slip.py)
    mu_c = c.mu_static if c.stick_slip else c.mu_kinetic
    mu_box = object_friction_for(mu_c, c.pad_mu)
    box_props = ProximityProperties()
    AddContactMaterial(
        dissipation=c.pad.dissipation_s_per_m,
        friction=CoulombFriction(mu_box, mu_box),
        properties=box_props,
    )
    AddRigidHydroelasticProperties(c.object_resolution_hint_m, box_props)
    plant.RegisterCollisionGeometry(box, RigidTransform(), Box(*2 * half), "box", box_props)
    plant.RegisterVisualGeometry(box, RigidTransform(), Box(*2 * half), "box", [0.8, 0.3, 0.3, 1])
    pad_props = c.pad.proximity_properties(c.pad_mu, c.pad_mu)
    X_FP = RigidTransform(RollPitchYaw(*c.pad_rpy_rad), [0.0, 0.0, 0.0])  # mesh orientation
    for f in fingers:
        plant.RegisterCollisionGeometry(f, X_FP, Sphere(c.pad.radius_m), "pad", pad_props)
        plant.RegisterVisualGeometry(
            f, RigidTransform(), Sphere(c.pad.radius_m), "pad", [0.2, 0.2, 0.2, 1]
        )

    X_WO0 = RigidTransform(RotationMatrix.MakeYRotation(c.wrist_angle_rad), [0, 0, 0])
    anchor = plant.AddFrame(FixedOffsetFrame("holding_arm", W, X_WO0))
    k, d = c.bushing_stiffness_N_per_m, c.bushing_damping_N_s_per_m
    kr, dr = c.bushing_torsion_stiffness_Nm_per_rad, c.bushing_torsion_damping_Nm_s_per_rad
    bushing = plant.AddForceElement(
        LinearBushingRollPitchYaw(anchor, box.body_frame(), [kr] * 3, [dr] * 3, [k] * 3, [d] * 3)
    )
    twist.set_default_angle(c.wrist_angle_rad)
    plant.SetDefaultFloatingBaseBodyPose(box, X_WO0)
    plant.Finalize()

    motion = builder.AddNamedSystem("motion", TrajectorySource(_motion_trajectory(c), 1))
    builder.Connect(motion.get_output_port(), plant.get_desired_state_input_port(rig))
    grip = builder.AddNamedSystem("grip", TrajectorySource(_grip_trajectory(c)))
    builder.Connect(grip.get_output_port(), plant.get_actuation_input_port(rig))

    period = 1.0 / c.ft_rate_hz
    loggers = {"state": LogVectorOutput(plant.get_state_output_port(), builder, period)}
    sensor = None
    if c.ft_sensor:
        sensor = add_wrist_ft_sensor(
            builder, plant, wrist, rate_hz=c.ft_rate_hz, noise=c.ft_noise, seed=c.seed
        )
        for port in ("wrench_S", "wrench_S_true"):
            loggers[port] = LogVectorOutput(sensor.GetOutputPort(port), builder, period)
    truth = None
    if c.log_truth:
        truth = builder.AddNamedSystem("contact_truth", ContactTruthSystem(plant, box, fingers))
        truth.connect(builder, plant)
        loggers["truth"] = LogVectorOutput(truth.get_output_port(), builder, period)
    if meshcat is not None:
        from pydrake.geometry import MeshcatVisualizer

        MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat)
    diagram = builder.Build()
    return Rig(c, diagram, plant, scene_graph, box, fingers, wrist, bushing, sensor, truth, loggers)


@dataclass
class RigResult:
    """Time series of one rig episode, sampled at the F/T rate (650 Hz).

    ``wrench_S`` / ``wrench_S_true``: sensor reading (noisy) / noiseless, ``[f, t]`` in S;
    ``tare``: the :class:`~affordance.sim.ft_sensor.Tare` fitted on ``wrench_S`` over the tare
    window (apply ``tare.transform``); ``wrench_S_true_tared``: the noiseless reading minus its
    own mean over the same window (all NaN, the tare unfitted, without the sensor systems:
    ``RigConfig.ft_sensor`` False).  ``truth``: GROUND TRUTH (``truth_names`` columns, see
    :mod:`affordance.sim.contact_truth`), not for the learner.  ``state``: plant state.
    """

    config: RigConfig
    time_s: np.ndarray
    wrench_S: np.ndarray
    wrench_S_true: np.ndarray
    wrench_S_true_tared: np.ndarray
    tare: Tare
    truth: np.ndarray
    truth_names: list
    state: np.ndarray
    transitions: list[Transition]
    wrist_angle_rad: np.ndarray
    position_names: list[str]
    wall_time_s: float
    cpu_time_s: float = float("nan")
    assignments: int = 0

    @property
    def sim_time_s(self) -> float:
        return self.config.end_s

    @property
    def real_time_factor(self) -> float:
        return self.sim_time_s / self.wall_time_s

    def grasp_wrench(self, *, true: bool = True) -> np.ndarray:
        """Tared wrench about the grasp centre G, with the hand's weight compensated, (n, 6).

        What a robot computes from its wrist sensor with a known hand model: the tared
        reading minus the change of the hand's (hand + fingers) gravity wrench since the tare
        (the wrist rotates during a twist), moved from S to G (``hand_offset_m`` below S on
        -z_S, the twist axis through the pads).  ``true=False`` uses the noisy reading.
        """
        c = self.config
        w = self.wrench_S_true_tared if true else self.tare.transform(self.wrench_S)
        m_hand, m_finger = _BODY_MASS_KG["hand"], _BODY_MASS_KG["finger"]
        mass = m_hand + 2 * m_finger
        p_SCm = np.array([0.0, 0.0, -c.hand_offset_m * 2 * m_finger / mass])
        g = np.array([0.0, 0.0, -9.81 if c.gravity else 0.0])
        R = np.stack([RotationMatrix.MakeYRotation(a).matrix() for a in self.wrist_angle_rad])
        G = gravity_wrench_S(mass, p_SCm, R, g)
        window = (self.time_s >= c.tare_start_s) & (self.time_s < c.close_s)
        w = w - (G - G[window].mean(axis=0))
        return shift_wrench(w, [0.0, 0.0, -c.hand_offset_m])

    def object_position_W(self) -> np.ndarray:
        """Position of the object's origin in W from the logged state, (n, 3)."""
        idx = [self.position_names.index(f"object_box_{a}") for a in "xyz"]
        return self.state[:, idx]

    def truth_column(self, name: str) -> np.ndarray:
        return self.truth[:, self.truth_names.index(name)]

    def truth_vector(self, prefix: str) -> np.ndarray:
        """Three truth columns ``prefix_x, _y, _z`` as an (n, 3) array."""
        return np.stack([self.truth_column(f"{prefix}_{a}") for a in "xyz"], axis=1)

    def to_pandas(self):
        """One row per sample: ``t``, sensor (``fx``..), noiseless tared (``fx_true``..), truth."""
        import pandas as pd

        cols = {"t": self.time_s}
        tared = self.tare.transform(self.wrench_S)
        for i, n in enumerate(WRENCH_NAMES):
            cols[n] = self.wrench_S[:, i]
            cols[n + "_tared"] = tared[:, i]
            cols[n + "_true"] = self.wrench_S_true_tared[:, i]
        for i, n in enumerate(self.truth_names):
            cols["truth_" + n] = self.truth[:, i]
        df = pd.DataFrame(cols)
        df.attrs.update(
            {
                "config": asdict(self.config),
                "wall_time_s": self.wall_time_s,
                "rtf": self.real_time_factor,
            }
        )
        return df


def run_rig(config: RigConfig | None = None, meshcat=None, *, rig: Rig | None = None) -> RigResult:
    """Build (or reuse ``rig``) and simulate one episode; see :class:`RigResult`."""
    c = RigConfig() if config is None else config
    rig = build_rig(c, meshcat) if rig is None else rig
    sim = Simulator(rig.diagram)
    root = sim.get_mutable_context()
    callbacks = []
    if c.release_s is not None:
        bushing, plant = rig.bushing, rig.plant
        released = False

        def release(step: Step) -> None:  # the holding arm lets go: zero the bushing's constants
            nonlocal released
            if not released and step.root.get_time() >= c.release_s - 1e-12:
                pc = plant.GetMyMutableContextFromRoot(step.root)
                for setter in (
                    bushing.SetForceStiffnessConstants,
                    bushing.SetForceDampingConstants,
                    bushing.SetTorqueStiffnessConstants,
                    bushing.SetTorqueDampingConstants,
                ):
                    setter(pc, [0.0, 0.0, 0.0])
                released = True

        callbacks.append(release)
    law = rig.make_law() if c.stick_slip else None
    sim.Initialize()
    start, cpu_start = time.perf_counter(), time.process_time()
    # without a law or callbacks this is a single AdvanceTo: the engine's own speed
    assignments = advance(sim, law, c.end_s, callbacks, dt=c.time_step_s, reset=True).assignments
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu_start
    logs = {k: v.FindLog(root) for k, v in rig.loggers.items()}
    t = logs["state"].sample_times().copy()
    state = logs["state"].data().T.copy()
    tare = Tare(c.tare_start_s, c.close_s)
    if "wrench_S" in logs:
        w = logs["wrench_S"].data().T.copy()
        w_true = logs["wrench_S_true"].data().T.copy()
        tare.fit(t, w)
        true_tared = Tare(c.tare_start_s, c.close_s).fit_transform(t, w_true)
    else:  # no sensor systems (RigConfig.ft_sensor False): no reading, tare unfitted
        w = w_true = true_tared = np.full((t.size, 6), np.nan)
    twist = rig.plant.GetJointByName("twist")
    return RigResult(
        config=c,
        time_s=t,
        wrench_S=w,
        wrench_S_true=w_true,
        wrench_S_true_tared=true_tared,
        tare=tare,
        truth=logs["truth"].data().T.copy() if "truth" in logs else np.zeros((t.size, 0)),
        truth_names=rig.truth.names if rig.truth is not None else [],
        state=state,
        transitions=list(law.transitions) if law is not None else [],
        wrist_angle_rad=state[:, twist.position_start()].copy(),
        position_names=list(rig.plant.GetPositionNames()),
        wall_time_s=wall,
        cpu_time_s=cpu,
        assignments=assignments,
    )
