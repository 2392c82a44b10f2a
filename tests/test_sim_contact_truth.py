"""Ground-truth contact: grip forces, normals, Newton's third law against the wrist sensor."""

from __future__ import annotations

import numpy as np
import pytest

from affordance.sim.contact_truth import PAD_TRUTH_FIELDS, contact_truth_names
from affordance.sim.pads import sphere_pad_contact_radius

pytestmark = pytest.mark.drake

SPEED = 0.02


def test_names_match_the_layout():
    names = contact_truth_names(2)
    per_pad = sum(n for _, n in PAD_TRUTH_FIELDS)
    assert len(names) == 2 * per_pad + 6
    assert len(set(names)) == len(names)
    assert names[per_pad] == "pad1_force_W_x"


@pytest.fixture(scope="module", params=["hydroelastic_with_fallback", "point"])
def sliding(request):
    from affordance.world.rig import RigConfig, run_rig

    cfg = RigConfig(
        motion="slide",
        contact_model=request.param,
        grip_force_N=5.0,
        mu_static=0.8,
        mu_kinetic=0.8,
        stick_slip=False,
        slide_speed_m_s=SPEED,
        duration_s=0.45,
    )
    return run_rig(cfg)


def test_grip_force_and_normals(sliding):
    r = sliding
    late = r.time_s > r.config.end_s - 0.1
    for i, sign in ((0, 1.0), (1, -1.0)):  # pad0 (left, -y) pushes +y; pad1 pushes -y
        assert np.all(r.truth_column(f"pad{i}_in_contact")[late] == 1.0)
        fn = r.truth_column(f"pad{i}_normal_force_N")[late]
        np.testing.assert_allclose(fn, r.config.grip_force_N, rtol=1e-4)
        n = r.truth_vector(f"pad{i}_normal_W")[late]
        np.testing.assert_allclose(n, np.tile([0, sign, 0], (late.sum(), 1)), atol=1e-3)


def test_sliding_friction_and_slip_velocity(sliding):
    r = sliding
    c = r.config
    late = r.time_s > c.end_s - 0.1
    for i in (0, 1):
        f = r.truth_vector(f"pad{i}_force_W")[late]
        n = r.truth_vector(f"pad{i}_normal_W")[late]
        f_t = f - np.sum(f * n, axis=1, keepdims=True) * n
        np.testing.assert_allclose(
            np.linalg.norm(f_t, axis=1), c.mu_kinetic * c.grip_force_N, rtol=2e-3
        )
        # the pads move +x over a (nearly) held box: the box slips at -SPEED relative to them
        v = r.truth_vector(f"pad{i}_slip_velocity_W")[late]
        np.testing.assert_allclose(v[:, 0], -SPEED, rtol=0.05)
        assert np.abs(v[:, 1]).max() < 1e-9  # tangential by construction


def test_newtons_third_law_at_the_wrist(sliding):
    """At constant velocity the tared wrist force is minus the force the pads put on the box
    (hand in equilibrium; S has the world's orientation here)."""
    r = sliding
    late = r.time_s > r.config.end_s - 0.1
    F_box = r.truth_vector("total_force_W")[late]
    np.testing.assert_allclose(r.wrench_S_true_tared[late, :3], -F_box, atol=2e-3)


def test_total_moment_from_pad_fields(sliding):
    """Second computation of the total moment about the box origin from the per-pad logs."""
    r = sliding
    p_WO = r.object_position_W()
    m = np.zeros((r.time_s.size, 3))
    for i in (0, 1):
        f = r.truth_vector(f"pad{i}_force_W")
        c = r.truth_vector(f"pad{i}_p_WC")
        m += r.truth_vector(f"pad{i}_moment_C_W") + np.cross(c - p_WO, f)
    contact = r.truth_column("pad0_in_contact") == 1.0
    np.testing.assert_allclose(m[contact], r.truth_vector("total_moment_Oo_W")[contact], atol=1e-9)


def test_exact_and_cheap_normals_agree_for_sphere_pads():
    from pydrake.systems.analysis import Simulator

    from affordance.sim.contact_truth import compute_pad_contact_truth, geometry_body_map
    from affordance.world.rig import RigConfig, build_rig

    rig = build_rig(RigConfig(motion="twist", stick_slip=False, duration_s=0.1))
    sim = Simulator(rig.diagram)
    sim.AdvanceTo(0.2)
    plant = rig.plant
    pc = plant.GetMyContextFromRoot(sim.get_context())
    args = (
        plant.get_contact_results_output_port().Eval(pc),
        plant.get_body_poses_output_port().Eval(pc),
        plant.get_body_spatial_velocities_output_port().Eval(pc),
        int(rig.object_body.index()),
        [int(b.index()) for b in rig.pad_bodies],
        geometry_body_map(plant, [rig.object_body, *rig.pad_bodies]),
    )
    exact = compute_pad_contact_truth(*args)
    cheap = compute_pad_contact_truth(*args, need_normals=False)
    for a, b in zip(exact, cheap, strict=True):
        assert a.in_contact and b.in_contact
        np.testing.assert_allclose(a.normal_W, b.normal_W, atol=1e-3)
        assert a.torsion_Nm == pytest.approx(b.torsion_Nm, rel=1e-3)
        a_theory = sphere_pad_contact_radius(10.0, 0.01, 1e6)  # sqrt(2 R delta), 6 mm
        assert a.patch_radius_m == pytest.approx(a_theory, rel=0.05)
