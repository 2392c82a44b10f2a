"""The simulated world's slip limits from the station's contact patch (station.truth)."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pydrake")

from affordance.campaign.design import EpisodeSpec
from affordance.procedures import run_episode
from affordance.procedures.contact_patch import (
    measure_contact_patch,
    measure_contact_patches,
    sweep_contact_patch,
)
from affordance.procedures.options import EpisodeOptions
from affordance.soft_contact import hydroelastic_sphere_slip_torque
from affordance.station.hardware import LEFT_HAND
from affordance.station.objects import get_object
from affordance.station.truth import PatchesAlong, simulated_slip_limits

pytestmark = pytest.mark.drake

GRIP_N = 25.0


@pytest.fixture(scope="module")
def box_patch():
    return measure_contact_patch("uniform_box", GRIP_N)


def test_patch_pressure_integrates_to_the_grip_force(box_patch):
    spec = get_object("uniform_box")
    f, _ = simulated_slip_limits(spec, 0.0, GRIP_N, box_patch)
    # sum p A over both pads = 2 f_n, hence f_slip = 2 mu_s f_n
    assert f == pytest.approx(2 * spec.mu_static * GRIP_N, rel=5e-3)
    # the geometric pressure matches the solver's normal force of each pad once settled
    np.testing.assert_allclose(box_patch.normal_force_N, box_patch.solver_normal_force_N, rtol=2e-3)
    df = box_patch.to_pandas()
    assert set(df["pad"]) == {0, 1} and (df["pressure_Pa"] > 0).all()


def test_patch_torque_is_below_the_continuous_formula_by_the_mesh_deficit(box_patch):
    """The level-2 tetrahedral pad puts its polygons' pressure nearer the centre than the
    continuous sphere: measured -1.4 % at 25 N against the finite-depth sphere (the
    analytic ground truth), -5.7 % against the small-depth (8/15) mu a f_n."""
    spec = get_object("uniform_box")
    _, tau = simulated_slip_limits(spec, 0.0, GRIP_N, box_patch)
    analytic = spec.ground_truth_tau_slip_Nm(0.0, GRIP_N)
    assert -0.03 < tau / analytic - 1.0 < 0.0
    pad = LEFT_HAND.sphere_pad
    small_depth = 2 * hydroelastic_sphere_slip_torque(
        spec.mu_static, GRIP_N, pad.radius_m, pad.modulus_Pa
    )
    assert -0.08 < tau / small_depth - 1.0 < -0.03
    # the patch is the sphere's: its outermost polygon centroids lie inside the radius a
    a = LEFT_HAND.sphere_pad.contact_radius_m(GRIP_N)
    assert 0.85 * a < box_patch.contact_radius_m < a


def test_patch_torque_matches_a_simulated_push(box_patch):
    spec = get_object("uniform_box")
    episode = EpisodeSpec("push", "pushing", "uniform_box", 0.0, 0.0, 0.0, GRIP_N, 1)
    record = run_episode(episode, options=EpisodeOptions(noise=False)).record
    assert record.status == "completed"
    _, tau = simulated_slip_limits(spec, 0.0, GRIP_N, box_patch)
    assert record.gt_tau_slip_Nm == pytest.approx(tau, rel=0.02)


def test_label_box_limits_follow_the_straddling_friction(box_patch):
    spec = get_object("label_box")
    patch = measure_contact_patch("label", GRIP_N)
    x = np.linspace(-0.045, 0.12, 67)
    f, tau = simulated_slip_limits(spec, x, GRIP_N, patch)
    f_an = spec.ground_truth_f_slip_N(x, GRIP_N)
    # pure regions give 2 mu_s f_n; straddling poses the pressure-weighted mean, like the
    # analytic integral (measured within 1.2 %: the polygons are not the paraboloid)
    np.testing.assert_allclose(f, f_an, rtol=0.015)
    plain = x < -0.025  # the patch (radius 7.3 mm) on the plain face before the band
    np.testing.assert_allclose(f[plain], 2 * 0.8 * GRIP_N, rtol=5e-3)
    assert np.all(np.diff(f[(x > -0.02) & (x < 0.03)]) < 0)  # fading into the varnish band
    # on one coefficient the torque is the uniform box's patch; in the band's centre, where
    # mu varies slowly and symmetrically under the patch, tau follows the force's mean mu
    _, tau_box = simulated_slip_limits(get_object("uniform_box"), 0.0, GRIP_N, box_patch)
    np.testing.assert_allclose(tau[plain], tau_box, rtol=0.01)
    f_c, tau_c = simulated_slip_limits(spec, 0.035, GRIP_N, patch)
    assert tau_c / tau_box == pytest.approx(f_c / (2 * 0.8 * GRIP_N), rel=0.03)


def test_clipping_at_friction_edges_conserves_the_linear_pressure(box_patch):
    """Polygons cut at every strip edge: one point per piece integrates the linear pressure
    exactly, so equal coefficients on all strips give 2 mu f_n at every pose."""
    import dataclasses as dc

    spec = get_object("label_box")
    same = dc.replace(spec, patches=[dc.replace(p, mu_static=0.7) for p in spec.patches])
    x = np.linspace(-0.045, 0.12, 34)
    f, tau = simulated_slip_limits(same, x, GRIP_N, box_patch)
    limit = 0.7 * box_patch.normal_force_N.sum()  # and the faces' residual push (< 1e-3 N)
    expected = np.hypot(limit + box_patch.wedge_along_N, box_patch.wedge_across_N)
    np.testing.assert_allclose(f, expected, rtol=1e-6)
    _, tau_box = simulated_slip_limits(get_object("uniform_box"), 0.0, GRIP_N, box_patch)
    # the pieces move the quadrature points of the torque: measured < 0.7 % (14 edges)
    np.testing.assert_allclose(tau, tau_box * 0.7 / 0.8, rtol=8e-3)


def test_pure_twist_turns_about_the_weighted_geometric_median(box_patch):
    """A pure twist (no net force) turns about the point where the friction forces
    cancel: on one coefficient the patch's centre (the sum about H); on the band's
    flanks, where mu_s varies across the patch, off-centre and below the sum about H."""
    from affordance.station.truth import _quadrature, _twist_limit

    spec = get_object("label_box")
    patch = measure_contact_patch("label", GRIP_N)
    x = np.linspace(-0.045, 0.12, 34)
    _, free = simulated_slip_limits(spec, x, GRIP_N, patch)
    _, about_H = simulated_slip_limits(spec, x, GRIP_N, patch, twist="H")
    assert np.all(free <= about_H * (1 + 1e-9))
    plain = x < -0.025
    np.testing.assert_allclose(free[plain], about_H[plain], rtol=1e-6)
    flank = (x > 0.0) & (x < 0.07)
    deficit = 1 - free[flank] / about_H[flank]
    assert 1e-3 < deficit.max() < 0.015  # a second-order effect of the gradient
    # at the optimum the friction forces of a twist about c cancel (Weiszfeld's condition)
    edges, mus = spec._segments(kinetic=False)
    xj = 0.015
    half = spec.length_m / 2
    r, w = _quadrature(patch, edges[1:-1] - xj, mus, np.clip(xj + patch.r_x_m, -half, half) - xj)
    tau = _twist_limit(r, w)
    grid = np.linspace(-2e-3, 2e-3, 41)
    brute = min(float(w @ np.hypot(*(r - [a, b]).T)) for a in grid for b in grid)
    assert tau <= brute + 1e-12
    assert tau == pytest.approx(brute, rel=1e-4)
    with pytest.raises(ValueError, match="twist must be"):
        simulated_slip_limits(spec, 0.0, GRIP_N, patch, twist="fixed")


@pytest.mark.parametrize(
    "kwargs, match",
    [({"grip_force_N": 10.0}, "differs from the patch"), ({"x_m": 0.2}, "within")],
)
def test_bad_input_is_named(box_patch, kwargs, match):
    spec = get_object("uniform_box")
    args = {"x_m": 0.0, "grip_force_N": GRIP_N} | kwargs
    with pytest.raises(ValueError, match=match):
        simulated_slip_limits(spec, args["x_m"], args["grip_force_N"], box_patch)


def test_unknown_pad_is_rejected():
    from affordance.sim.pads import SpherePad

    with pytest.raises(ValueError, match="pad must be"):
        measure_contact_patch("box", GRIP_N, pad=SpherePad(modulus_Pa=2e6))


@pytest.mark.parametrize(
    "episode_fn, dry",
    [
        ("affordance.campaign.synthetic:synthetic_episode", True),
        ("affordance.procedures.episode:run_episode", False),
    ],
)
def test_report_uses_the_analytic_truth_only_for_a_dry_run(episode_fn, dry):
    from affordance.pipeline import report

    manifest = {"campaign": {"config": {"episode_fn": episode_fn, "options": None}}}
    assert report.is_dry_run(manifest) is dry
    if dry:  # synthetic episodes are made from the analytic limits: no patch measured
        assert report.truth_patch(None, get_object("label_box"), manifest) is None


def test_parallel_faces_do_not_squeeze(box_patch):
    """Between parallel faces the pads' normal forces cancel in the slip plane."""
    assert abs(box_patch.wedge_along_N) < 1e-3 and abs(box_patch.wedge_across_N) < 1e-3


@pytest.mark.parametrize("x", [-0.04, 0.06])
def test_a_taper_squeezes_the_object_towards_its_thick_end(x):
    """Each face of the taper is tilted by ``t'/2`` (t' = dt/dx_O): the pads' normal forces,
    ``f_n`` each, push the object by ``2 f_n |t'| / 2 = f_n |t'|`` towards the thick end
    (-x_O, against the slide along ``y_H``), so the slide's load at slip is the friction
    limit ``sum mu p A`` less that push (0.5 N of 35 N at 25 N; the analytic limit,
    ``2 mu f_n``, has no such term)."""
    spec = get_object("taper_box")
    slope = np.diff(spec.thickness_m)[0] / np.diff(spec.thickness_x_m)[0]
    patch = measure_contact_patch("taper_box", GRIP_N, pose_x_m=x)
    assert patch.wedge_along_N == pytest.approx(GRIP_N * slope, rel=0.02)  # slope < 0
    assert abs(patch.wedge_across_N) < 0.02 * abs(patch.wedge_along_N)
    with pytest.raises(ValueError, match="varying thickness"):
        simulated_slip_limits(spec, x, GRIP_N, patch)
    f, _ = simulated_slip_limits(spec, x, GRIP_N, PatchesAlong((patch,)))
    friction = spec.mu_static * patch.normal_force_N.sum()
    assert f == pytest.approx(friction + patch.wedge_along_N, rel=1e-3)
    assert f < 2 * spec.mu_static * GRIP_N * (1 - 0.012)  # below the analytic by > 1.2 %


def test_patches_along_interpolate_between_knots():
    """Between two knots the limits are the linear blend of the knots' own limits."""
    spec = get_object("taper_box")
    along = measure_contact_patches("taper_box", GRIP_N, [-0.04, 0.0])
    at = [simulated_slip_limits(spec, k, GRIP_N, PatchesAlong((p,)))
          for k, p in zip((-0.04, 0.0), along.patches, strict=True)]  # fmt: skip
    f_mid, t_mid = simulated_slip_limits(spec, -0.01, GRIP_N, along)
    f_lo = simulated_slip_limits(spec, -0.01, GRIP_N, PatchesAlong(along.patches[:1]))[0]
    f_hi = simulated_slip_limits(spec, -0.01, GRIP_N, PatchesAlong(along.patches[1:]))[0]
    assert f_mid == pytest.approx(0.25 * f_lo + 0.75 * f_hi, rel=1e-12)
    assert min(at[0][1], at[1][1]) - 1e-6 <= t_mid <= max(at[0][1], at[1][1]) + 1e-6
    with pytest.raises(ValueError, match="increasing"):
        measure_contact_patches("taper_box", GRIP_N, [0.0, -0.04])
    summary = along.summary()
    assert summary["pose_x_m"] == [-0.04, 0.0] and len(summary["wedge_along_N"]) == 2


def test_report_truth_of_a_tapered_object_is_measured_along_the_poses():
    """A varying thickness makes the patch pose-dependent: the report's truth is a set of
    patches at most 20 mm apart over the training poses."""
    from types import SimpleNamespace

    from affordance.pipeline import report

    manifest = {"campaign": {"config": {"episode_fn": "affordance.procedures.episode:"
                                        "run_episode", "options": None}}}  # fmt: skip
    gp = SimpleNamespace(X_train_=np.array([[-0.03], [0.02]]))
    result = SimpleNamespace(f_slip_gp=gp, tau_slip_gp=gp, training_grip_force_N=GRIP_N)
    along = report.truth_patch(result, get_object("taper_box"), manifest)
    assert isinstance(along, PatchesAlong)
    np.testing.assert_allclose(along.knots_x_m, np.linspace(-0.03, 0.02, 4))


@pytest.mark.slow
def test_a_swept_patch_is_the_patch_measured_at_each_pose():
    """Sliding the settled grasp along x_O gives the polygons Drake forms at each pose: on
    the striped ramp the same limits as a grasp simulated there (a second implementation:
    the whole grasp re-simulated), where the single moved patch is off by its quadrature."""
    spec = get_object("ramp_box")
    poses = np.array([0.1335, 0.1350, 0.1370])  # a trough, a mid-point, a peak of the ripple
    swept = sweep_contact_patch("ramp_box", GRIP_N, poses)
    assert isinstance(swept, PatchesAlong)
    np.testing.assert_allclose(swept.knots_x_m, poses)
    assert len({int(p.area_m2.size) for p in swept.patches}) > 1  # the cut changes with the pose
    f_s, t_s = simulated_slip_limits(spec, poses, GRIP_N, swept)
    exact = [simulated_slip_limits(spec, x, GRIP_N, measure_contact_patch(
        "ramp_box", GRIP_N, pose_x_m=float(x))) for x in poses]  # fmt: skip
    np.testing.assert_allclose(f_s, [e[0] for e in exact], rtol=2e-4)
    np.testing.assert_allclose(t_s, [e[1] for e in exact], rtol=5e-4)
    moved = measure_contact_patch("ramp_box", GRIP_N)
    _, t_moved = simulated_slip_limits(spec, poses, GRIP_N, moved)
    assert np.max(np.abs(t_moved / np.array([e[1] for e in exact]) - 1.0)) > 2e-3


def test_a_swept_patch_on_a_plain_face_is_the_same_everywhere(box_patch):
    """No friction edge, no change: the swept limits equal the single patch's."""
    spec = get_object("uniform_box")
    poses = np.array([-0.02, 0.0, 0.03])
    swept = sweep_contact_patch("uniform_box", GRIP_N, poses)
    f_s, t_s = simulated_slip_limits(spec, poses, GRIP_N, swept)
    f_1, t_1 = simulated_slip_limits(spec, poses, GRIP_N, box_patch)
    np.testing.assert_allclose(f_s, f_1, rtol=1e-4)
    np.testing.assert_allclose(t_s, t_1, rtol=1e-4)


@pytest.mark.parametrize(
    ("obj", "poses", "match"),
    [
        ("uniform_box", [0.02, 0.01], "increasing"),
        ("uniform_box", [float("nan")], "poses_x_m"),
        ("taper_box", [0.0, 0.01], "varying thickness"),
    ],
)
def test_sweep_bad_input_is_named(obj, poses, match):
    with pytest.raises(ValueError, match=match):
        sweep_contact_patch(obj, GRIP_N, poses)
