"""Build the dual-arm station ([Vina] Sec. V, Fig. 1) from a :class:`Scenario`.

``build_station(scenario)`` returns a :class:`Station`: a Drake ``Diagram`` (MultibodyPlant
+ SceneGraph + drivers + wrist F/T sensors) and handles on its parts.  Exported ports
(``station.diagram.GetInputPort(name)``):

============================== ==== ==============================================
input                          size meaning
============================== ==== ==============================================
``<arm>.desired_state``        14   ``[q_d, v_d]`` of the arm's implicit joint PD
``<hand>.command``             2    ``[width_m, max_force_N]`` of the finger servo
============================== ==== ==============================================

============================== ==== ==============================================
output                         size meaning
============================== ==== ==============================================
``<arm>.state``                14   arm ``[q, v]``
``<hand>.state``               4    ``[q_a, q_b, v_a, v_b]`` (q: half gap of the pads)
``ft_<side>.wrench_S``         6    650 Hz wrist F/T ``[f, tau]`` in S (with noise)
``ft_<side>.wrench_S_true``    6    the same without noise
``<object>.state``             13   object ``[quat, p, w, v]`` (if there is one)
``state``                      all  the plant's state
``contact_results``            --   ``ContactResults`` (ground truth)
``reaction_forces``            --   joint reactions (the F/T weld's among them)
``body_poses``                 --   poses of all bodies (visualization)
``query_object``               --   SceneGraph geometry queries
============================== ==== ==============================================

The wrench is the load the hand applies to the flange, in the sensor frame S (the palm frame
at the sensor's tool face, axes parallel to H; :mod:`affordance.sim.ft_sensor`).

``<arm>``/``<hand>`` are the model instance names of the scenario's sides (default
``iiwa_left``/``hand_left`` and ``iiwa_right``/``wsg_right``).  Gripper force mode is
``command = [0, force_N]`` (close until stalled, press with ``force_N``); position mode is
``[width_m, max_force_N]``.  Arm control: :mod:`affordance.station.control`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import ModelDirectives, Parser, ProcessModelDirectives
from pydrake.multibody.plant import AddMultibodyPlant
from pydrake.multibody.tree import PdControllerGains
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from affordance._validation import as_finite, as_nonnegative
from affordance.station.control import (
    actuators_of,
    add_gravity_compensation,
    make_gripper_driver,
    solve_ik,
)
from affordance.station.hardware import LEFT_HAND, LEFT_HAND_FAST, RIGHT_GRIPPER, GripperParams
from affordance.station.models import add_package
from affordance.station.objects import ObjectSpec, object_spec_for
from affordance.station.scenario import Scenario, ScenarioError, validate_scenario

try:  # INTEGRATION POINT: affordance.sim (wrist F/T sensor from the weld's reaction)
    from affordance.sim.ft_sensor import FTSensorNoise, add_wrist_ft_sensor
except ImportError:  # pragma: no cover - the sensor is part of the library
    FTSensorNoise = add_wrist_ft_sensor = None

__all__ = ["Station", "StationSide", "build_station"]

_GRIPPERS = {g.name: g for g in (LEFT_HAND, LEFT_HAND_FAST, RIGHT_GRIPPER)}
_CLEARANCE_M = 0.001  # initial gap between each pad and the object of a scenario grasp


@dataclass
class StationSide:
    """One arm + hand of the station (names, frames, joints, sensor)."""

    name: str
    arm: object  # ModelInstanceIndex
    hand: object  # ModelInstanceIndex
    arm_name: str
    hand_name: str
    gripper: GripperParams
    frame_H: object  # Frame: the hand frame H ([Vina] Fig. 5)
    ft_weld: object  # WeldJoint: the F/T sensor joint, child frame = S
    pad_bodies: list = field(default_factory=list)
    ft_sensor: object | None = None  # affordance.sim.ft_sensor.WristFTSensor


@dataclass
class Station:
    """The built station: diagram, plant, scene graph, sides, the object."""

    diagram: object
    plant: object
    scene_graph: object
    scenario: Scenario
    sides: dict[str, StationSide]
    models: dict[str, object]
    object_spec: ObjectSpec | None = None
    object_body: object | None = None

    # ----------------------------------------------------------------- lookup
    def side(self, name: str = "left") -> StationSide:
        if name not in self.sides:
            raise ValueError(f"unknown side {name!r}; sides: {', '.join(self.sides)}")
        return self.sides[name]

    def frame_H(self, side: str = "left"):
        """The hand frame H of ``side``."""
        return self.side(side).frame_H

    def plant_context(self, root_context):
        """The plant's context in ``root_context`` (of the station or of a diagram holding it)."""
        return self.plant.GetMyContextFromRoot(root_context)

    def station_context(self, root_context):
        """The station diagram's own (mutable) context in ``root_context``."""
        return self.diagram.GetMyMutableContextFromRoot(root_context)

    def X_WH(self, root_context, side: str = "left") -> RigidTransform:
        """Pose of H in the world."""
        return self.frame_H(side).CalcPoseInWorld(self.plant_context(root_context))

    def X_OH(self, root_context, side: str = "left") -> RigidTransform:
        """Pose of H in the object frame O; ``X_OH.translation()[0]`` is ``^O x_H``."""
        if self.object_body is None:
            raise ValueError("the station has no object")
        ctx = self.plant_context(root_context)
        return self.frame_H(side).CalcPose(ctx, self.object_body.body_frame())

    def arm_positions(self, root_context, side: str = "left") -> np.ndarray:
        return self.plant.GetPositions(self.plant_context(root_context), self.side(side).arm)

    def hand_width_m(self, root_context, side: str = "left") -> float:
        """Current gap between the pads (sum of both finger coordinates)."""
        q = self.plant.GetPositions(self.plant_context(root_context), self.side(side).hand)
        return float(q.sum())

    def geometry_friction(self) -> dict:
        """``GeometryId -> (mu_s, mu_k)`` of the object (for ``StickSlipFriction``)."""
        if self.object_spec is None:
            return {}
        inspector = self.scene_graph.model_inspector()
        table = self.object_spec.geometry_friction()
        out = {}
        for g in self.plant.GetCollisionGeometriesForBody(self.object_body):
            name = inspector.GetName(g).split("::")[-1]
            if name in table:
                out[g] = table[name]
        return out

    # ----------------------------------------------------------------- commands
    def set_arm_command(self, root_context, side: str, q, v=None) -> None:
        """Fix ``<arm>.desired_state`` to ``[q, v]`` (v = 0 by default)."""
        q = as_finite("q", q, ndim=1)
        v = np.zeros(7) if v is None else as_finite("v", v, ndim=1)
        if q.shape != (7,) or v.shape != (7,):
            raise ValueError(f"q and v must have 7 entries, got {q.shape} and {v.shape}")
        port = self.diagram.GetInputPort(f"{self.side(side).arm_name}.desired_state")
        port.FixValue(self.station_context(root_context), np.concatenate([q, v]))

    def set_gripper_command(
        self, root_context, side: str, *, width_m: float, force_N: float
    ) -> None:
        """Fix ``<hand>.command``: move to ``width_m`` pressing with at most ``force_N``."""
        as_nonnegative("width_m", width_m)
        as_nonnegative("force_N", force_N)
        port = self.diagram.GetInputPort(f"{self.side(side).hand_name}.command")
        port.FixValue(
            self.station_context(root_context), np.array([float(width_m), float(force_N)])
        )

    def grip(self, root_context, side: str, force_N: float) -> None:
        """Force mode: close until stalled and press each pad with ``force_N``."""
        self.set_gripper_command(root_context, side, width_m=0.0, force_N=force_N)

    def hold(self, root_context, sides=None) -> None:
        """Command the arms of ``sides`` (default: all) to hold their current pose and their
        hands their current width (position mode at the hand's maximum force).

        For setting up a context: a hand that already presses on an object keeps only the
        soft position hold; use :meth:`grip` to keep pressing."""
        for name in self.sides if sides is None else sides:
            s = self.side(name)
            self.set_arm_command(root_context, name, self.arm_positions(root_context, name))
            self.set_gripper_command(
                root_context,
                name,
                width_m=self.hand_width_m(root_context, name),
                force_N=s.gripper.max_force_N,
            )


def _wrap(scenario: Scenario, key: str, exc: Exception) -> ScenarioError:
    return ScenarioError(f"{scenario.source or '<scenario>'}: {key}: {exc}")


def _add_object(scenario, parser, plant):
    if not scenario.object.name:
        return None, None
    spec = object_spec_for(scenario.object.name)
    try:
        if "://" in spec.sdf:
            (instance,) = parser.AddModels(url=spec.sdf)
        else:  # your own model, outside the package
            (instance,) = parser.AddModels(file_name=spec.sdf)
    except RuntimeError as exc:
        raise _wrap(scenario, "object.name", exc) from None
    body = plant.GetBodyByName(spec.body, instance)
    plant.SetDefaultFloatingBaseBodyPose(body, scenario.object.X_WO.GetDeterministicValue())
    return spec, body


def _make_side(plant, name, side) -> StationSide:
    arm = plant.GetModelInstanceByName(side.arm)
    hand = plant.GetModelInstanceByName(side.hand)
    return StationSide(
        name=name,
        arm=arm,
        hand=hand,
        arm_name=side.arm,
        hand_name=side.hand,
        gripper=_gripper_of(plant, hand),
        frame_H=plant.GetFrameByName("H", hand),
        ft_weld=plant.GetJointByName("ft_sensor_weld", hand),
        pad_bodies=[plant.GetBodyByName(f, hand) for f in ("finger_a", "finger_b")],
    )


def _gripper_of(plant, hand) -> GripperParams:
    """The hardware parameters of a hand model: a shipped hand with the same finger stroke
    and force, else the parameters read off the model (bring-your-own hands)."""
    joint = plant.GetJointByName("finger_a_joint", hand)
    q_max = float(joint.position_upper_limits()[0])
    force = float(plant.GetJointActuatorByName("finger_a_joint", hand).effort_limit())
    for g in _GRIPPERS.values():
        if abs(g.max_q_m - q_max) < 1e-9 and abs(g.max_force_N - force) < 1e-9:
            return g
    mass = {b: plant.GetBodyByName(b, hand).default_mass() for b in ("palm", "finger_a")}
    return GripperParams(
        name=plant.GetModelInstanceName(hand),
        palm_size_m=(0.0, 0.0, 0.0),
        palm_mass_kg=mass["palm"],
        finger_size_m=(0.0, 0.0, 0.0),
        finger_mass_kg=mass["finger_a"],
        palm_to_H_m=0.0,
        max_width_m=2 * q_max,
        max_force_N=force,
        finger_damping_N_s_per_m=0.0,
        pad_mu_static=0.0,
        pad_mu_kinetic=0.0,
    )


def _set_gains(plant, s: StationSide, side) -> None:
    arm = actuators_of(plant, s.arm)
    if len(arm) != 7:
        raise ValueError(f"arm {s.arm_name!r} must have 7 actuators, has {len(arm)}")
    for i, a in enumerate(arm):
        a.set_controller_gains(PdControllerGains(p=side.arm_driver.kp[i], d=side.arm_driver.kd[i]))
    for a in actuators_of(plant, s.hand):
        a.set_controller_gains(PdControllerGains(p=0.0, d=side.gripper_driver.kd_N_s_per_m))


def _initial_grasps(scenario, plant, sides, spec, body) -> None:
    """Place each side with a grasp by IK (H at X_WO X_OH) and open its fingers around O."""
    ctx = plant.CreateDefaultContext()
    X_WO = scenario.object.X_WO.GetDeterministicValue()
    for name, side in scenario.sides.items():
        if side.grasp is None:
            continue
        s = sides[name]
        X_OH = side.grasp.X_OH.GetDeterministicValue()
        try:
            q = solve_ik(plant, ctx, s.arm, s.frame_H, X_WO @ X_OH)
        except RuntimeError as exc:
            raise _wrap(scenario, f"sides.{name}.grasp", exc) from None
        plant.SetPositions(ctx, s.arm, q)
        for a, qj in zip(actuators_of(plant, s.arm), q, strict=True):
            a.joint().set_default_positions([qj])
        width = side.grasp.width_m
        if width is None:
            width = spec.thickness_at(X_OH.translation()[0]) + 2 * _CLEARANCE_M
        q_f = np.clip(width / 2, 0.0, s.gripper.max_q_m)
        for f in ("finger_a_joint", "finger_b_joint"):
            plant.GetJointByName(f, s.hand).set_default_positions([q_f])


def build_station(scenario: Scenario, *, meshcat=None) -> Station:
    """Build the station's diagram from ``scenario`` (see the module docstring for ports).

    ``meshcat``: an optional ``pydrake.geometry.Meshcat`` to visualize in (never started
    here; :func:`affordance.station.meshcat.add_visualization`).
    """
    validate_scenario(scenario)
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(scenario.plant_config, builder)
    parser = Parser(plant)
    add_package(parser)
    try:
        infos = ProcessModelDirectives(ModelDirectives(directives=scenario.directives), parser)
    except RuntimeError as exc:
        raise _wrap(scenario, "directives", exc) from None
    spec, body = _add_object(scenario, parser, plant)
    sides = {}
    for name, side in scenario.sides.items():
        try:
            sides[name] = _make_side(plant, name, side)
        except RuntimeError as exc:
            raise _wrap(scenario, f"sides.{name}", exc) from None
        try:
            _set_gains(plant, sides[name], side)
        except ValueError as exc:
            raise _wrap(scenario, f"sides.{name}", exc) from None
    plant.Finalize()
    if spec is not None:
        _initial_grasps(scenario, plant, sides, spec, body)

    arms = [
        s.arm for name, s in sides.items() if scenario.sides[name].arm_driver.gravity_compensation
    ]
    period = min(scenario.sides[n].arm_driver.gravity_period_s for n in sides)
    gravity = add_gravity_compensation(builder, plant, arms, period_s=period) if arms else {}
    for name, s in sides.items():
        cfg = scenario.sides[name]
        builder.ExportInput(
            plant.get_desired_state_input_port(s.arm), f"{s.arm_name}.desired_state"
        )
        builder.ExportOutput(plant.get_state_output_port(s.arm), f"{s.arm_name}.state")
        if s.arm in gravity:
            tau = gravity[s.arm]
        else:
            tau = builder.AddSystem(ConstantVectorSource(np.zeros(7))).get_output_port()
        builder.Connect(tau, plant.get_actuation_input_port(s.arm))
        driver = builder.AddNamedSystem(
            f"{s.hand_name}.driver",
            make_gripper_driver(
                kd_N_s_per_m=cfg.gripper_driver.kd_N_s_per_m,
                position_gain_per_s=cfg.gripper_driver.position_gain_per_s,
                max_force_N=s.gripper.max_force_N,
                max_width_m=s.gripper.max_width_m,
            ),
        )
        builder.Connect(plant.get_state_output_port(s.hand), driver.GetInputPort("state"))
        builder.Connect(driver.get_output_port(), plant.get_desired_state_input_port(s.hand))
        zero = builder.AddSystem(ConstantVectorSource(np.zeros(2)))
        builder.Connect(zero.get_output_port(), plant.get_actuation_input_port(s.hand))
        builder.ExportInput(driver.GetInputPort("command"), f"{s.hand_name}.command")
        builder.ExportOutput(plant.get_state_output_port(s.hand), f"{s.hand_name}.state")
        if cfg.ft_sensor.enabled and add_wrist_ft_sensor is not None:
            noise = None if cfg.ft_sensor.noise else FTSensorNoise.noiseless()
            s.ft_sensor = add_wrist_ft_sensor(
                builder,
                plant,
                s.ft_weld,
                rate_hz=cfg.ft_sensor.rate_hz,
                noise=noise,
                seed=cfg.ft_sensor.seed,
                name=f"ft_{name}",
            )
            for port in ("wrench_S", "wrench_S_true"):
                builder.ExportOutput(s.ft_sensor.GetOutputPort(port), f"ft_{name}.{port}")
    if body is not None:
        builder.ExportOutput(
            plant.get_state_output_port(body.model_instance()), f"{spec.name}.state"
        )
    builder.ExportOutput(plant.get_state_output_port(), "state")
    builder.ExportOutput(plant.get_contact_results_output_port(), "contact_results")
    builder.ExportOutput(plant.get_reaction_forces_output_port(), "reaction_forces")
    builder.ExportOutput(plant.get_body_poses_output_port(), "body_poses")
    builder.ExportOutput(scene_graph.get_query_output_port(), "query_object")
    if meshcat is not None:
        from affordance.station.meshcat import add_visualization

        add_visualization(builder, scene_graph, meshcat)
    diagram = builder.Build()
    diagram.set_name("station")
    models = {info.model_name: info.model_instance for info in infos}
    if body is not None:
        models[spec.name] = body.model_instance()
    return Station(diagram, plant, scene_graph, scenario, sides, models, spec, body)
