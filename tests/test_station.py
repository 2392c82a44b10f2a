"""The dual-arm station in simulation: holding still, Cartesian lines and rotations of H,
the force-mode grip on the uniform box, the wrist sensors and the label box's patches."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pydrake")

from pydrake.math import RigidTransform
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from affordance.station import (
    SCENARIOS_URL,
    build_station,
    load_scenario,
    plan_line,
    plan_rotation,
)
from affordance.station.control import (
    connect_plan,
    gripper_servo_law,
    make_gripper_driver,
    time_scaling,
)

pytestmark = pytest.mark.drake

G = 9.81


def _station(name: str, *, noise: bool = False):
    scenario = load_scenario(SCENARIOS_URL, scenario_name=name)
    for side in scenario.sides.values():
        side.ft_sensor.noise = noise
    station = build_station(scenario)
    simulator = Simulator(station.diagram)
    context = simulator.get_mutable_context()
    station.hold(context)
    return station, simulator, context


def _pad_normal_forces(station, context, side: str = "left") -> dict[str, float]:
    """Normal force of each pad on the object along the grasp axis x_H (ContactResults)."""
    results = station.diagram.GetOutputPort("contact_results").Eval(context)
    inspector = station.scene_graph.model_inspector()
    plant = station.plant
    x_H = station.X_WH(context, side).rotation().matrix()[:, 0].copy()
    pads = {inspector.GetName(g).split("::")[-1]: g for b in station.side(side).pad_bodies
            for g in plant.GetCollisionGeometriesForBody(b)}  # fmt: skip
    obj = set(plant.GetCollisionGeometriesForBody(station.object_body))
    out = dict.fromkeys(pads, 0.0)
    for i in range(results.num_hydroelastic_contacts()):
        info = results.hydroelastic_contact_info(i)
        s = info.contact_surface()
        for name, g in pads.items():
            if {s.id_M(), s.id_N()} & {g} and ({s.id_M(), s.id_N()} & obj):
                f_on_M = info.F_Ac_W().translational()  # on the body of geometry M
                f_on_obj = f_on_M if s.id_M() in obj else -f_on_M
                out[name] += abs(float(f_on_obj @ x_H))
    return out


def test_holds_still_under_gravity() -> None:
    station, simulator, context = _station("empty")
    X0 = {side: station.X_WH(context, side) for side in station.sides}
    simulator.AdvanceTo(0.5)
    for side, X in X0.items():
        X1 = station.X_WH(context, side)
        assert np.linalg.norm(X1.translation() - X.translation()) < 1e-3, side
        angle = (X1.rotation().inverse() @ X.rotation()).ToAngleAxis().angle()
        assert angle < 1e-3, side


def test_wrist_sensor_reads_the_hand_weight() -> None:
    station, simulator, context = _station("empty")
    simulator.AdvanceTo(0.1)
    for side, s in station.sides.items():
        wrench = station.diagram.GetOutputPort(f"ft_{side}.wrench_S").Eval(context)
        X_WS = s.ft_weld.frame_on_child().CalcPoseInWorld(station.plant_context(context))
        f_W = X_WS.rotation().multiply(wrench[:3])
        expected = s.gripper.mass_below_sensor_kg() * G  # palm and fingers hang on S
        assert f_W == pytest.approx([0.0, 0.0, -expected], abs=0.01 * expected), side


def test_cartesian_line_follows_the_line() -> None:
    station, _, context = _station("empty")
    builder = DiagramBuilder()
    system = builder.AddSystem(station.diagram)
    direction, speed, T = np.array([0.0, 1.0, 0.0]), 0.02, 1.0
    plan = plan_line(station, "left", context, direction, speed, T)
    connect_plan(builder, system, station, "left", plan)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    root = simulator.get_mutable_context()
    station.hold(root, sides=["right"])  # the left arm follows the plan
    station.set_gripper_command(root, "left", width_m=0.05, force_N=10.0)
    p0 = station.X_WH(root, "left").translation()
    R0 = station.X_WH(root, "left").rotation()
    for t in np.linspace(0.1, T + 0.3, 13):
        simulator.AdvanceTo(t)
        X = station.X_WH(root, "left")
        expected = p0 + speed * time_scaling(t, T, 0.1) * direction
        assert np.linalg.norm(X.translation() - expected) < 1e-3, t
        assert (X.rotation().inverse() @ R0).ToAngleAxis().angle() < 5e-3, t
    assert X.translation() - p0 == pytest.approx(speed * (T - 0.1) * direction, abs=2e-4)
    assert plan.q.shape == (len(plan.times_s), 7)


def test_rotation_rotates_about_the_axis() -> None:
    station, simulator, context = _station("empty")
    X0 = station.X_WH(context, "left")
    axis = X0.rotation().matrix()[:, 0].copy()  # x_H, the axis of torsional slip ([Vina] Fig. 9)
    rate, T = 0.3, 1.0
    plan = plan_rotation(station, "left", context, axis, rate, T)
    h = station.plant.time_step()
    for k in range(round((T + 0.3) / h) + 1):
        x = plan.desired_state(k * h)
        station.set_arm_command(context, "left", x[:7], x[7:])
        simulator.AdvanceTo(k * h)
        if k * h > 0.2 and k * h < T - 0.2:  # cruise: the axis through H's origin stays put
            assert (
                np.linalg.norm(station.X_WH(context, "left").translation() - X0.translation())
                < 1e-3
            )
    X = station.X_WH(context, "left")
    aa = (X.rotation() @ X0.rotation().inverse()).ToAngleAxis()
    assert aa.angle() == pytest.approx(rate * (T - 0.1), abs=2e-3)
    assert abs(aa.axis() @ axis) > np.cos(5e-3)
    assert np.linalg.norm(X.translation() - X0.translation()) < 5e-4


@pytest.mark.parametrize("grip_force_N", [5.0, 15.0])
def test_force_mode_grip_on_the_uniform_box(grip_force_N) -> None:
    station, simulator, context = _station("uniform_box")
    station.grip(context, "right", 40.0)  # the holding gripper ([Vina] Fig. 7)
    station.grip(context, "left", grip_force_N)
    X_WO0 = station.object_body.EvalPoseInWorld(station.plant_context(context))
    simulator.AdvanceTo(0.4)
    forces = _pad_normal_forces(station, context)
    assert set(forces) == {"finger_a_pad", "finger_b_pad"}
    for name, f in forces.items():  # contact established, each pad presses as commanded
        assert f == pytest.approx(grip_force_N, rel=0.05), name
    X_WO = station.object_body.EvalPoseInWorld(station.plant_context(context))
    assert np.linalg.norm(X_WO.translation() - X_WO0.translation()) < 2e-3
    x_OH = station.X_OH(context, "left").translation()[0]
    assert x_OH == pytest.approx(0.05, abs=2e-3)  # the scenario's grasp position ^O x_H
    assert station.hand_width_m(context, "left") < station.object_spec.thickness_at(x_OH)


def test_label_box_pads_touch_the_strip_of_the_grasp_position() -> None:
    station, simulator, context = _station("label_box")
    station.grip(context, "right", 40.0)
    station.grip(context, "left", 10.0)
    simulator.AdvanceTo(0.2)
    inspector = station.scene_graph.model_inspector()
    results = station.diagram.GetOutputPort("contact_results").Eval(context)
    pads = {g for b in station.side("left").pad_bodies
            for g in station.plant.GetCollisionGeometriesForBody(b)}  # fmt: skip
    touched = set()
    for i in range(results.num_hydroelastic_contacts()):
        s = results.hydroelastic_contact_info(i).contact_surface()
        if s.id_M() in pads or s.id_N() in pads:
            other = s.id_N() if s.id_M() in pads else s.id_M()
            touched.add(inspector.GetName(other).split("::")[-1])
    # ^O x_H = 0.03 m: the 10 N patch (radius 5.6 mm) spans two varnish strips, not the core
    assert touched == {"strip_6", "strip_7"}
    friction = {
        inspector.GetName(g).split("::")[-1]: mu for g, mu in station.geometry_friction().items()
    }
    assert friction["strip_6"] == (0.338, 0.254) and friction["strip_7"] == (0.303, 0.227)
    assert set(friction) == {"core", *(f"strip_{i}" for i in range(15))}


def test_gripper_driver_diagram_matches_the_law(rng) -> None:
    params = dict(kd_N_s_per_m=200.0, position_gain_per_s=40.0, max_force_N=40.0, max_width_m=0.1)
    driver = make_gripper_driver(**params)
    context = driver.CreateDefaultContext()
    for _ in range(20):
        command = [rng.uniform(-0.02, 0.12), rng.uniform(-5.0, 60.0)]
        state = [*rng.uniform(0.0, 0.05, 2), *rng.uniform(-0.1, 0.1, 2)]
        driver.GetInputPort("command").FixValue(context, command)
        driver.GetInputPort("state").FixValue(context, state)
        out = driver.GetOutputPort("desired_state").Eval(context)
        assert out == pytest.approx(gripper_servo_law(command, state, **params), abs=1e-12)


def test_pouring_scene_builds_with_the_bowl() -> None:
    station, simulator, context = _station("pouring")
    assert "bowl" in station.models
    station.grip(context, "left", 20.0)
    simulator.AdvanceTo(0.1)
    X_WO = station.object_body.EvalPoseInWorld(station.plant_context(context))
    assert isinstance(X_WO, RigidTransform)
    assert X_WO.translation()[2] > 0.9  # held above the bowl


def test_meshcat_replay_exports_offline_html(tmp_path) -> None:
    from pydrake.geometry import Meshcat

    from affordance.station.meshcat import export_html

    meshcat = Meshcat()  # the test starts it; library code only takes one
    empty_size = len(meshcat.StaticHtml())
    station = build_station(load_scenario(SCENARIOS_URL, scenario_name="empty"), meshcat=meshcat)
    simulator = Simulator(station.diagram)
    station.hold(simulator.get_mutable_context())
    meshcat.StartRecording()
    simulator.AdvanceTo(0.05)
    meshcat.StopRecording()
    meshcat.PublishRecording()
    path = export_html(meshcat, tmp_path / "replay.html")
    text = path.read_text()
    assert text.lstrip().lower().startswith("<!doctype html") or "<html" in text[:1000].lower()
    assert len(text) > empty_size + 10_000  # the scene and its recording are embedded
    assert not list(tmp_path.glob(".*.tmp"))  # atomic write left no temporary file


def test_position_mode_reaches_the_width() -> None:
    station, simulator, context = _station("empty")
    station.set_gripper_command(context, "left", width_m=0.06, force_N=10.0)
    station.set_gripper_command(context, "right", width_m=0.03, force_N=40.0)
    simulator.AdvanceTo(0.5)
    assert station.hand_width_m(context, "left") == pytest.approx(0.06, abs=2e-4)
    assert station.hand_width_m(context, "right") == pytest.approx(0.03, abs=2e-4)
    q = station.plant.GetPositions(station.plant_context(context), station.side("left").hand)
    assert q[0] == pytest.approx(q[1], abs=1e-6)  # coupled fingers


def test_sliding_on_the_label_reaches_the_ground_truth_slip_force() -> None:
    """[Vina] Fig. 7 on the station: the right gripper holds, the left hand slides along
    y_H at 10 mm/s; with the stick/slip law the wrist force peaks at f_slip(^O x_H)."""
    from pydrake.systems.primitives import LogVectorOutput

    from affordance.sim.stick_slip import StickSlipFriction
    from affordance.world import advance

    station, _, probe = _station("label_box")
    y_H = station.X_WH(probe, "left").rotation().matrix()[:, 1].copy()
    plan = plan_line(station, "left", probe, y_H, 0.01, 0.8, start_time_s=0.2)
    builder = DiagramBuilder()
    system = builder.AddSystem(station.diagram)
    connect_plan(builder, system, station, "left", plan)
    log = LogVectorOutput(system.GetOutputPort("ft_left.wrench_S"), builder, 1.0 / 650.0)
    simulator = Simulator(builder.Build())
    root = simulator.get_mutable_context()
    station.hold(root, sides=["right"])
    station.grip(root, "right", 40.0)
    station.grip(root, "left", 10.0)
    spec = station.object_spec
    law = StickSlipFriction(
        station.plant,
        station.scene_graph,
        station.object_body,
        station.side("left").pad_bodies,
        spec.mu_static,
        spec.mu_kinetic,
        geometry_friction=station.geometry_friction(),
    )
    x_OH = station.X_OH(root, "left").translation()[0]
    advance(simulator, law, 1.0, reset=True)
    data = log.FindLog(root)
    t, f_y = data.sample_times(), data.data()[1]
    f_y = f_y - f_y[t < 0.19][-1]  # tare before the motion
    assert np.abs(f_y).max() == pytest.approx(spec.ground_truth_f_slip_N(x_OH, 10.0), rel=0.05)
    # sliding, the pads hold the kinetic friction where they are now: mu_k = 0.75 mu_s on
    # every strip, so 0.75 x the static patch integral there
    x_end = station.X_OH(root, "left").translation()[0]
    assert x_end > x_OH + 1e-3  # it slid along +x_O
    kinetic = 0.75 * spec.ground_truth_f_slip_N(x_end, 10.0)
    assert np.abs(f_y[-1]) == pytest.approx(kinetic, rel=0.05)
