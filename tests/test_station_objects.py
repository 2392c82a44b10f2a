"""Ground truth of the objects: f_slip and tau_slip against the grasp position ^O x_H."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pydrake")

from scipy import integrate

from affordance.soft_contact import (
    hydroelastic_sphere_contact_radius,
    hydroelastic_sphere_depth,
    hydroelastic_sphere_pressure,
    hydroelastic_sphere_slip_torque,
)
from affordance.station.hardware import LEFT_HAND
from affordance.station.objects import (
    FrictionPatch,
    ObjectSpec,
    get_object,
    load_object_spec,
    save_object_spec,
)

pytestmark = pytest.mark.drake

PAD = LEFT_HAND.sphere_pad


def _beyond(c, f_n):
    """Share of the exact sphere patch's normal force beyond the line xi = c (adaptive
    quadrature, independent of the library's Gauss rule)."""
    d = float(hydroelastic_sphere_depth(f_n, PAD.radius_m, PAD.modulus_Pa))
    a = float(hydroelastic_sphere_contact_radius(f_n, PAD.radius_m, PAD.modulus_Pa, exact=True))

    def p(eta, xi):
        return float(
            hydroelastic_sphere_pressure(np.hypot(xi, eta), d, PAD.radius_m, PAD.modulus_Pa)
        )

    def half_chord(xi):
        return np.sqrt(max(a * a - xi * xi, 0.0))

    part = integrate.dblquad(
        p, c, a, lambda xi: -half_chord(xi), half_chord, epsabs=0, epsrel=1e-10
    )
    return part[0] / f_n


@pytest.mark.parametrize("grip_force_N", [2.0, 10.0, 25.0])
def test_uniform_box_does_not_depend_on_the_grasp_position(grip_force_N) -> None:
    spec = get_object("uniform_box")
    x = np.linspace(-0.12, 0.12, 9)
    f = spec.ground_truth_f_slip_N(x, grip_force_N)
    tau = spec.ground_truth_tau_slip_Nm(x, grip_force_N)
    assert f == pytest.approx(np.full(9, 2 * spec.mu_static * grip_force_N), rel=1e-9)
    expected_tau = 2 * hydroelastic_sphere_slip_torque(
        spec.mu_static, grip_force_N, PAD.radius_m, PAD.modulus_Pa, exact=True
    )
    assert tau == pytest.approx(np.full(9, expected_tau), rel=1e-6)
    small_depth = 2 * hydroelastic_sphere_slip_torque(
        spec.mu_static, grip_force_N, PAD.radius_m, PAD.modulus_Pa
    )
    assert np.all(tau < small_depth)  # the finite-depth sphere holds less than (8/15) mu a f_n


def test_label_box_values_at_documented_positions() -> None:
    spec = get_object("label_box")
    f_n = 10.0
    # plain cardboard away from the varnish band: 2 mu_s f_n
    for x in (-0.1, -0.03, 0.1, 0.12):
        assert spec.ground_truth_f_slip_N(x, f_n) == pytest.approx(2 * 0.8 * f_n, rel=1e-9)
        assert spec.mu_static_at(x) == 0.8
    # each strip carries the mean of the sprayed profile over it (second implementation:
    # adaptive quadrature of mu(x) = 0.8 - 0.5 exp(-(x - 0.035)^2 / (2 0.02^2)))
    band = [p for p in spec.patches if p.x_max_m - p.x_min_m < 0.01]
    assert len(band) == 13 and len(spec.patches) == 15
    for p in band:
        mean, _ = integrate.quad(
            lambda x: 0.8 - 0.5 * np.exp(-0.5 * ((x - 0.035) / 0.02) ** 2), p.x_min_m, p.x_max_m
        )
        assert p.mu_static == pytest.approx(mean / (p.x_max_m - p.x_min_m), abs=5e-4)
        assert p.mu_kinetic == pytest.approx(0.75 * p.mu_static, abs=1e-3)
    # near a strip edge: the closed-form share of the patch beyond it
    edge = band[6].x_min_m  # between the strips of mu 0.338 and 0.303
    lo, hi = band[5].mu_static, band[6].mu_static
    for c in (0.0005, 0.001, 0.0015):  # the 10 N patch (radius 5.7 mm) stays on the two strips
        share = _beyond(c, f_n)
        expected = 2 * f_n * (lo * share + hi * (1 - share))
        assert spec.ground_truth_f_slip_N(edge + c, f_n) == pytest.approx(expected, rel=1e-6)


def test_label_box_varies_nonlinearly_and_dips_on_the_label() -> None:
    spec = get_object("label_box")
    x = np.linspace(-0.045, 0.12, 91)
    f = spec.ground_truth_f_slip_N(x, 25.0)
    tau = spec.ground_truth_tau_slip_Nm(x, 25.0)
    assert f.max() == pytest.approx(40.0) and 0.3 * 50 < f.min() < 0.33 * 50
    assert x[np.argmin(f)] == pytest.approx(0.035, abs=0.003)  # the band's centre
    assert np.all(np.diff(f[(x > -0.02) & (x < 0.032)]) < 0)  # friction falls into the band
    assert np.all(np.diff(f[(x > 0.038) & (x < 0.09)]) > 0)  # and rises out of it
    line = np.polyfit(x, f, 1)
    assert np.abs(f - np.polyval(line, x)).max() > 10.0  # not affine in x
    # smooth at the pads' scale: the 25 N patch (radius 7.3 mm) averages neighbouring
    # strips, so no step between 1.8 mm grid points exceeds 6 % of the signal's range
    assert np.abs(np.diff(f)).max() < 0.06 * np.ptp(f)
    # torque follows the coefficient: on the plain faces tau / f_slip is the uniform value
    ratio = (
        hydroelastic_sphere_slip_torque(1.0, 25.0, PAD.radius_m, PAD.modulus_Pa, exact=True) / 25.0
    )
    plain = np.array([-0.04, 0.1, 0.12])
    assert spec.ground_truth_tau_slip_Nm(plain, 25.0) == pytest.approx(
        ratio * spec.ground_truth_f_slip_N(plain, 25.0), rel=1e-6
    )
    assert tau.shape == f.shape and x[np.argmin(tau)] == pytest.approx(0.035, abs=0.003)


def test_grip_force_scaling() -> None:
    spec = get_object("label_box")
    f = spec.ground_truth_f_slip_N(-0.08, np.array([1.0, 4.0]))  # one coefficient
    tau = spec.ground_truth_tau_slip_Nm(-0.08, np.array([1.0, 16.0]))
    assert f[1] / f[0] == pytest.approx(4.0)
    exact = hydroelastic_sphere_slip_torque(
        1.0, [1.0, 16.0], PAD.radius_m, PAD.modulus_Pa, exact=True
    )
    assert tau[1] / tau[0] == pytest.approx(exact[1] / exact[0], rel=1e-6)
    # [Vina] Eq. 3 with k = 5/4 in the small-depth limit; the finite depth lowers it a little
    assert 1.2 < np.log(tau[1] / tau[0]) / np.log(16.0) < 1.25


def test_inputs_are_validated() -> None:
    spec = get_object("uniform_box")
    with pytest.raises(ValueError, match="x_m must be within"):
        spec.ground_truth_f_slip_N(0.2, 10.0)
    with pytest.raises(ValueError, match="grip_force_N must be >= 0"):
        spec.ground_truth_tau_slip_Nm(0.0, -1.0)
    with pytest.raises(ValueError, match="x_m must be finite"):
        spec.mu_static_at(np.nan)
    bad = ObjectSpec(name="b", mass_kg=1.0, size_m=[0.2, 0.05, 0.1],
                     patches=[FrictionPatch("p", 0.05, 0.2, 0.5, 0.4)])  # fmt: skip
    with pytest.raises(ValueError, match=r"object 'b': patches\[0\]"):
        bad.validate()


def test_sidecar_round_trip_and_errors(tmp_path) -> None:
    spec = get_object("label_box")
    path = tmp_path / "copy.yaml"
    save_object_spec(spec, path)
    again = load_object_spec(path)
    assert again.patches == spec.patches
    assert again.mu_static_at(0.03) == spec.mu_static_at(0.03)
    (tmp_path / "bad.yaml").write_text("name: x\nmass_kg: [1\n")
    with pytest.raises(ValueError, match=r"bad\.yaml"):
        load_object_spec(tmp_path / "bad.yaml")
    (tmp_path / "neg.yaml").write_text("name: x\nmass_kg: -1.0\nsize_m: [0.1, 0.1, 0.1]\n")
    with pytest.raises(ValueError, match=r"neg\.yaml: object 'x': mass_kg must be > 0"):
        load_object_spec(tmp_path / "neg.yaml")
    with pytest.raises(ValueError, match="unknown object 'teapot'"):
        get_object("teapot")


# ---------------------------------------------------------------------------- object refs
@pytest.fixture
def my_box(tmp_path):
    from affordance.station.profiles import FrictionProfile, ProfileFeature, write_object

    p = FrictionProfile(name="my_box", mass_kg=0.2, size_m=[0.3, 0.05, 0.08], mu_static=0.7,
                        mu_kinetic=0.5, features=[ProfileFeature("strip", 0.0, 0.02,
                                                                 mu_static=0.3)])  # fmt: skip
    write_object(p, tmp_path / "models")
    return tmp_path


@pytest.mark.parametrize("form", ["models/my_box.sdf", "models/my_box.yaml"])
def test_object_ref_resolves_relative_to_a_base_folder(my_box, form, monkeypatch):
    from affordance.station.objects import resolve_object_ref

    monkeypatch.chdir(my_box.parent)
    ref = resolve_object_ref(form, base_dir=my_box)
    assert ref.name == "my_box" and ref.sidecar == my_box / "models" / "my_box.yaml"
    assert ref.spec.mu_static_at(0.01) == 0.3
    with pytest.raises(ValueError, match=str(my_box.parent / "models")):
        resolve_object_ref(form)  # relative to the working directory: tried there, named


@pytest.mark.parametrize("ref", ["box", "uniform", "label_box", "strip_box"])
def test_object_ref_names_and_aliases(ref):
    from affordance.station.objects import OBJECT_ALIASES, resolve_object_ref

    r = resolve_object_ref(ref)
    assert r.sidecar is None and r.name == OBJECT_ALIASES.get(ref, ref)


def test_every_command_builds_a_scene_for_a_user_model(my_box):
    """Procedures and regulation place your model in the uniform box's scene."""
    from affordance.procedures._common import graspable_object_ref, make_scenario
    from affordance.regulation.scenarios import grasp_scenario

    path = str(my_box / "models" / "my_box.sdf")
    assert graspable_object_ref(path) == str(my_box / "models" / "my_box.yaml")
    scenario, spec = make_scenario(graspable_object_ref(path), 0.0, 0.0, 0.0, noise=False, seed=0,
                                   fast_pad_mesh=False)  # fmt: skip
    assert spec.name == "my_box" and scenario.object.name.endswith("my_box.yaml")
    reg = grasp_scenario(path, 0.01, 10.0, noise=False, seed=0)
    assert reg.object.name == str(my_box / "models" / "my_box.yaml")


def test_object_cli_make_check_list(my_box, tmp_path):
    from typer.testing import CliRunner

    from affordance.cli import app

    runner = CliRunner()
    profile = tmp_path / "p.yaml"
    profile.write_text(
        "name: cli_box\nmass_kg: 0.15\nsize_m: [0.2, 0.05, 0.08]\nmu_static: 0.6\n"
        "mu_kinetic: 0.45\nfeatures: [{kind: strip, x_min_m: 0.0, x_max_m: 0.015, "
        "mu_static: 1.2}]\n"
    )
    res = runner.invoke(app, ["object", "make", str(profile), "--out", str(tmp_path / "m")])
    assert res.exit_code == 0, res.output
    assert "3 friction strips" in res.output and "Drake check passed" in res.output
    res = runner.invoke(app, ["object", "check", str(tmp_path / "m" / "cli_box.sdf")])
    assert res.exit_code == 0 and "cli_box: ok" in res.output
    res = runner.invoke(app, ["object", "check", str(tmp_path / "m" / "nope.sdf")])
    assert res.exit_code == 2 and "no such object model file" in res.output
    res = runner.invoke(app, ["object", "list"])
    assert res.exit_code == 0 and "strip_box:" in res.output
