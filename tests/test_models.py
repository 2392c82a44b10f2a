"""The model package affordance_models: files parse, inertias are physical, the arm and the
hands match their documented parameters, and the committed files are what the generator
writes."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pydrake")

import itertools

from pydrake.geometry import Role, SceneGraph
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import BodyIndex

from affordance.sim.pads import SpherePad
from affordance.sim.stick_slip import combined_friction
from affordance.station import modelgen
from affordance.station.hardware import ARM, LEFT_HAND, LEFT_HAND_FAST, RIGHT_GRIPPER
from affordance.station.models import (
    PACKAGE_NAME,
    add_package,
    package_map,
    package_path,
    resolve_url,
)
from affordance.station.objects import get_object, list_objects

pytestmark = pytest.mark.drake

SDF_FILES = sorted(package_path().rglob("*.sdf"))


def _parse(path_or_url: str, *, weld: str | None = None):
    plant = MultibodyPlant(1.0 / 650.0)
    scene_graph = SceneGraph()
    plant.RegisterAsSourceForSceneGraph(scene_graph)
    parser = Parser(plant)
    add_package(parser)
    if path_or_url.startswith("package://"):
        (instance,) = parser.AddModels(url=path_or_url)
    else:
        (instance,) = parser.AddModels(path_or_url)
    if weld is not None:
        plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(weld, instance))
    plant.Finalize()
    return plant, scene_graph, instance


def test_package_is_registered_under_its_own_name() -> None:
    xml = (package_path() / "package.xml").read_text()
    assert f"<name>{PACKAGE_NAME}</name>" in xml
    assert package_map().Contains(PACKAGE_NAME)
    assert resolve_url(f"package://{PACKAGE_NAME}/arm/arm7.sdf").endswith("arm7.sdf")
    with pytest.raises(ValueError, match="unknown package"):
        resolve_url("package://drake_models/iiwa_description/sdf/iiwa14.sdf")
    with pytest.raises(ValueError, match="not found"):
        resolve_url(f"package://{PACKAGE_NAME}/no/such.sdf")


def test_no_file_uses_drakes_downloaded_package() -> None:
    for path in package_path().rglob("*"):
        if path.suffix in {".sdf", ".yaml", ".urdf", ".xml"}:
            assert "package://drake_models" not in path.read_text(), path


def test_committed_files_match_the_generator() -> None:
    assert modelgen.write(package_path(), check=True) == []


@pytest.mark.parametrize("path", SDF_FILES, ids=lambda p: p.name)
def test_sdf_parses_with_physical_inertias(path) -> None:
    plant, _, _ = _parse(str(path))
    context = plant.CreateDefaultContext()
    bodies = [plant.get_body(BodyIndex(i)) for i in range(1, plant.num_bodies())]
    assert bodies  # index 0 is the world
    for body in bodies:
        M = body.CalcSpatialInertiaInBodyFrame(context)
        assert M.get_mass() > 0, body.name()
        assert M.IsPhysicallyValid(), body.name()
        I = M.Shift(M.get_com()).CalcRotationalInertia()  # about the centre of mass
        moments = np.sort(I.CalcPrincipalMomentsOfInertia())
        assert moments[0] > 0, body.name()
        assert moments[2] <= moments[0] + moments[1] + 1e-12, body.name()  # triangle inequality


# ---------------------------------------------------------------------------- the arm
@pytest.fixture(scope="module")
def arm():
    return _parse("package://affordance_models/arm/arm7.sdf", weld="link0")


def test_arm_limits_are_the_data_sheet_values(arm) -> None:
    plant, _, instance = arm
    limits = np.deg2rad([170, 120, 170, 120, 170, 120, 175])
    efforts = [320, 320, 176, 176, 110, 40, 40]
    for i in range(7):
        joint = plant.GetJointByName(f"joint{i + 1}", instance)
        assert joint.position_lower_limits()[0] == pytest.approx(-limits[i])
        assert joint.position_upper_limits()[0] == pytest.approx(limits[i])
        assert joint.velocity_upper_limits()[0] == pytest.approx(
            np.deg2rad(ARM.velocity_limits_deg_s[i])
        )
        actuator = plant.GetJointActuatorByName(f"joint{i + 1}", instance)
        assert actuator.effort_limit() == pytest.approx(efforts[i])


def test_arm_mass_is_about_30_kg(arm) -> None:
    plant, _, instance = arm
    context = plant.CreateDefaultContext()
    total = sum(plant.get_body(b).get_mass(context) for b in plant.GetBodyIndices(instance))
    assert total == pytest.approx(ARM.total_mass_kg)
    assert 27.0 < total < 32.0


def test_arm_zero_configuration_matches_the_link_lengths(arm) -> None:
    plant, _, instance = arm
    context = plant.CreateDefaultContext()
    W = plant.world_frame()
    p = {
        i: plant.GetJointByName(f"joint{i}", instance).frame_on_child().CalcPoseInWorld(context)
        for i in range(1, 8)
    }
    flange = plant.GetFrameByName("flange", instance).CalcPoseInWorld(context).translation()
    z = [p[i].translation() for i in range(1, 8)]
    for point in [*z, flange]:  # the arm stands straight up on the base's z axis
        assert point[:2] == pytest.approx([0.0, 0.0], abs=1e-12)
    assert z[1][2] == pytest.approx(0.36)  # base -> shoulder (joint 2)
    assert np.linalg.norm(z[3] - z[1]) == pytest.approx(0.42)  # shoulder -> elbow (joint 4)
    assert np.linalg.norm(z[5] - z[3]) == pytest.approx(0.40)  # elbow -> wrist (joint 6)
    assert np.linalg.norm(flange - z[5]) == pytest.approx(0.126)  # wrist -> flange
    axes = [[0, 0, 1], [0, 1, 0], [0, 0, 1], [0, -1, 0], [0, 0, 1], [0, 1, 0], [0, 0, 1]]
    for i, axis in enumerate(axes):
        joint = plant.GetJointByName(f"joint{i + 1}", instance)
        R_WP = joint.frame_on_parent().CalcPoseInWorld(context).rotation()
        assert R_WP.multiply(joint.revolute_axis()) == pytest.approx(axis, abs=1e-12)
    assert W.CalcPoseInWorld(context).IsExactlyIdentity()


def test_arm_has_no_collision_geometry(arm) -> None:
    _plant, scene_graph, _ = arm
    inspector = scene_graph.model_inspector()
    assert inspector.NumGeometriesWithRole(Role.kProximity) == 0


# ---------------------------------------------------------------------------- hands
@pytest.mark.parametrize(
    "gripper", [LEFT_HAND, LEFT_HAND_FAST, RIGHT_GRIPPER], ids=lambda g: g.name
)
def test_hand_joints_sensor_and_frames(gripper) -> None:
    plant, _, instance = _parse(
        f"package://affordance_models/hands/{gripper.name}.sdf", weld="ft_sensor_body"
    )
    assert plant.num_constraints() == 1  # the finger coupler (drake:mimic)
    weld = plant.GetJointByName("ft_sensor_weld", instance)
    assert weld.type_name() == "weld"
    assert weld.parent_body().name() == "ft_sensor_body"
    assert weld.child_body().name() == "palm"
    context = plant.CreateDefaultContext()
    S = plant.GetFrameByName("ft_sensor", instance)
    assert S.CalcPose(context, weld.frame_on_child()).IsNearlyIdentity(1e-12)
    for name in ("finger_a", "finger_b"):
        joint = plant.GetJointByName(f"{name}_joint", instance)
        assert joint.position_upper_limits()[0] == pytest.approx(gripper.max_width_m / 2)
        actuator = plant.GetJointActuatorByName(f"{name}_joint", instance)
        assert actuator.effort_limit() == pytest.approx(gripper.max_force_N)
    # H sits halfway between the pads' inner surfaces: finger origins at x_H = +-(q + offset)
    q = 0.02
    for name in ("finger_a", "finger_b"):
        plant.GetJointByName(f"{name}_joint", instance).set_translation(context, q)
    H = plant.GetFrameByName("H", instance)
    for name, sign in (("finger_a", 1.0), ("finger_b", -1.0)):
        p_HF = plant.GetFrameByName(name, instance).CalcPose(context, H).translation()
        assert p_HF == pytest.approx([sign * (q + gripper.pad_offset_m), 0.0, 0.0], abs=1e-12)
    R_SH = H.CalcPose(context, S).rotation()
    assert R_SH.IsExactlyIdentity()


def test_wsg_stroke_force_and_pusher_tips() -> None:
    assert RIGHT_GRIPPER.max_width_m == pytest.approx(0.110)
    assert RIGHT_GRIPPER.max_force_N == pytest.approx(80.0)
    plant, scene_graph, instance = _parse(
        "package://affordance_models/hands/wsg_gripper.sdf", weld="ft_sensor_body"
    )
    inspector = scene_graph.model_inspector()
    context = plant.CreateDefaultContext()
    H = plant.GetFrameByName("H", instance)
    for name in ("finger_a", "finger_b"):
        body = plant.GetBodyByName(name, instance)
        names = {
            inspector.GetName(g).split("::")[-1]: g
            for g in plant.GetCollisionGeometriesForBody(body)
        }
        assert set(names) == {f"{name}_pad_{i}" for i in range(4)} | {f"{name}_tip"}
        X_HB = body.body_frame().CalcPose(context, H)
        p_HT = X_HB.multiply(inspector.GetPoseInFrame(names[f"{name}_tip"]).translation())
        assert p_HT[2] > 0.0  # the tip reaches beyond the fingertip centre, away from the palm


@pytest.mark.parametrize(
    ("gripper", "pad"),
    [(LEFT_HAND, SpherePad()), (LEFT_HAND_FAST, SpherePad.fast())],
    ids=["default", "fast"],
)
def test_left_pads_are_the_shared_sphere_pads(gripper, pad) -> None:
    plant, scene_graph, instance = _parse(
        f"package://affordance_models/hands/{gripper.name}.sdf", weld="ft_sensor_body"
    )
    assert gripper.sphere_pad == pad  # the parameters affordance.sim validates
    inspector = scene_graph.model_inspector()
    for name in ("finger_a", "finger_b"):
        (g,) = plant.GetCollisionGeometriesForBody(plant.GetBodyByName(name, instance))
        props = inspector.GetProximityProperties(g)
        assert inspector.GetShape(g).radius() == pytest.approx(pad.radius_m)
        assert props.GetProperty("hydroelastic", "hydroelastic_modulus") == pytest.approx(
            pad.modulus_Pa
        )
        assert props.GetProperty("hydroelastic", "resolution_hint") == pytest.approx(
            pad.resolution_hint_m
        )
        friction = props.GetProperty("material", "coulomb_friction")
        assert friction.static_friction() == friction.dynamic_friction() == gripper.pad_mu_static
        # the pad touches at a mesh vertex: its geometry frame is aligned with H (x = normal)
        assert inspector.GetPoseInFrame(g).IsExactlyIdentity()


# ---------------------------------------------------------------------------- objects
@pytest.mark.parametrize("name", ["uniform_box", "cereal_box", "label_box", "table", "bowl"])
def test_object_sidecar_matches_its_sdf(name) -> None:
    assert name in list_objects()
    spec = get_object(name)
    plant, scene_graph, instance = _parse(spec.sdf)
    context = plant.CreateDefaultContext()
    body = plant.GetBodyByName(spec.body, instance)
    assert body.get_mass(context) == pytest.approx(spec.mass_kg)
    inspector = scene_graph.model_inspector()
    expected = spec.geometry_friction()
    found = set()
    for g in plant.GetCollisionGeometriesForBody(body):
        name_g = inspector.GetName(g).split("::")[-1]
        friction = inspector.GetProximityProperties(g).GetProperty("material", "coulomb_friction")
        if name_g in expected:
            found.add(name_g)
            mu_s, mu_k = expected[name_g]
            if name not in ("table", "bowl"):  # pad/object combined coefficients
                pad = spec.reference_pad_mu
                assert combined_friction(pad, friction.static_friction()) == pytest.approx(mu_s)
                assert combined_friction(pad, friction.dynamic_friction()) == pytest.approx(mu_k)
            else:
                assert (friction.static_friction(), friction.dynamic_friction()) == (mu_s, mu_k)
    assert found == set(expected)
    if name in ("uniform_box", "cereal_box"):
        (g,) = plant.GetCollisionGeometriesForBody(body)
        box = inspector.GetShape(g)
        assert [box.width(), box.depth(), box.height()] == pytest.approx(spec.size_m)
        assert inspector.GetPoseInFrame(g).IsExactlyIdentity()
    assert spec.reference_pad_mu == LEFT_HAND.pad_mu_kinetic


def test_label_strips_cover_the_grasp_faces() -> None:
    spec = get_object("label_box")
    edges = sorted((p.x_min_m, p.x_max_m) for p in spec.patches)
    assert edges[0][0] == pytest.approx(-spec.length_m / 2)
    assert edges[-1][1] == pytest.approx(spec.length_m / 2)
    for (_, hi), (lo, _) in itertools.pairwise(edges):
        assert lo == pytest.approx(hi)
