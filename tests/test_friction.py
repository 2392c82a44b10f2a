"""Tests for affordance.friction: closed forms, quadrature cross-checks, power-law fits."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import integrate

from affordance import friction as fr

# --------------------------------------------------------------------------- Coulomb


@pytest.mark.parametrize(
    ("f_n", "mu", "f0", "expected"),
    [(0.0, 0.5, 0.0, 0.0), (10.0, 0.5, 0.0, 5.0), (10.0, 0.3, 0.2, 3.2), (0.0, 1.0, 0.7, 0.7)],
)
def test_coulomb_slip_force_closed_form(f_n, mu, f0, expected):
    assert fr.coulomb_slip_force(f_n, mu, f0) == pytest.approx(expected, rel=1e-12)


def test_coulomb_slip_force_is_vectorized(rng):
    f_n = rng.uniform(0.0, 20.0, size=50)
    out = fr.coulomb_slip_force(f_n, 0.4, 0.1)
    assert out.shape == (50,)
    np.testing.assert_allclose(out, 0.1 + 0.4 * f_n, rtol=1e-12)
    assert np.ndim(fr.coulomb_slip_force(1.0, 0.4)) == 0


def test_safety_margin_one_at_no_load_zero_at_slip(rng):
    f_slip = fr.coulomb_slip_force(rng.uniform(0.5, 20.0, size=20), 0.6, 0.05)
    np.testing.assert_allclose(fr.safety_margin(np.zeros(20), f_slip), 1.0)
    np.testing.assert_allclose(fr.safety_margin(f_slip, f_slip), 0.0, atol=1e-15)
    half = fr.safety_margin(0.5 * f_slip, f_slip)
    np.testing.assert_allclose(half, 0.5, rtol=1e-12)
    assert (fr.safety_margin(1.5 * f_slip, f_slip) < 0).all()


@pytest.mark.parametrize("mu_s", [0.2, 0.8])
def test_static_kinetic_and_sticking(mu_s):
    f_n = np.array([0.0, 1.0, 5.0])
    limit = fr.static_friction_limit(f_n, mu_s)
    np.testing.assert_allclose(limit, mu_s * f_n)
    np.testing.assert_allclose(fr.kinetic_friction_force(f_n, 0.5 * mu_s), 0.5 * limit)
    assert fr.is_sticking(limit, f_n, mu_s).all()  # equality still sticks ([Vina] Eq. 1)
    assert not fr.is_sticking(limit[1:] * 1.001, f_n[1:], mu_s).any()
    assert fr.is_sticking(0.0, 0.0, mu_s)


# --------------------------------------------------------------------------- torsion, Hertz


@pytest.mark.parametrize("k", [1.0, 4.0 / 3.0, 1.25])
def test_torsional_slip_torque(k):
    f = np.array([0.0, 1.0, 2.0, 10.0])
    tau = fr.torsional_slip_torque(f, beta=0.03, k=k)
    np.testing.assert_allclose(tau, 0.03 * f**k)
    # doubling the force scales the torque by 2^k
    assert tau[2] / tau[1] == pytest.approx(2.0**k)


def test_torsional_slip_torque_default_is_hertz_exponent():
    assert fr.torsional_slip_torque(8.0, beta=1.0) == pytest.approx(16.0)


def test_hertz_contact_radius_hand_computed():
    # 3 R F / (4 E*) = 3 * 0.01 * 1.6 / (4 * 1.5e6) = 8e-9  ->  a = 2e-3 m
    assert fr.hertz_contact_radius(1.6, 0.01, 1.5e6) == pytest.approx(2.0e-3, rel=1e-12)
    # a ∝ F^(1/3): 8x the force doubles the radius
    a = fr.hertz_contact_radius(np.array([1.0, 8.0]), 0.02, 1e6)
    assert a[1] / a[0] == pytest.approx(2.0, rel=1e-12)
    assert fr.hertz_contact_radius(0.0, 0.01, 1e6) == 0.0


def test_effective_modulus():
    assert fr.effective_modulus(1.0e6, 0.5) == pytest.approx(1.0e6 / 0.75)
    assert fr.effective_modulus(1.0e6, 0.0) == pytest.approx(1.0e6)
    # two identical bodies: half the single-body-on-rigid modulus
    assert fr.effective_modulus(3e6, 0.3, 3e6, 0.3) == pytest.approx(0.5 * 3e6 / (1 - 0.09))
    # symmetric in the two bodies
    assert fr.effective_modulus(2e6, 0.4, 5e7, 0.2) == pytest.approx(
        fr.effective_modulus(5e7, 0.2, 2e6, 0.4)
    )
    # a very stiff partner approaches the rigid default
    assert fr.effective_modulus(1e6, 0.45, 1e15, 0.3) == pytest.approx(
        fr.effective_modulus(1e6, 0.45), rel=1e-8
    )


def test_effective_modulus_zero_compliance_raises():
    with pytest.raises(ValueError, match="poisson_ratio_1"):
        fr.effective_modulus(1e6, -1.0)


@pytest.mark.parametrize(
    ("fn", "coefficient"),
    [
        (fr.hertz_slip_moment, 3.0 * np.pi / 16.0),
        (fr.uniform_disk_slip_moment, 2.0 / 3.0),
        (fr.paraboloid_slip_moment, 8.0 / 15.0),
    ],
)
def test_closed_form_slip_moments(fn, coefficient):
    assert fn(0.5, 10.0, 0.004) == pytest.approx(0.5 * coefficient * 10.0 * 0.004, rel=1e-12)


# --------------------------------------------------------------------------- quadrature


def _uniform(f, a):
    return lambda r: np.full_like(r, f / (np.pi * a**2))


def _hertzian(f, a):
    p0 = 3.0 * f / (2.0 * np.pi * a**2)
    return lambda r: p0 * np.sqrt(np.clip(1.0 - (r / a) ** 2, 0.0, None))


def _paraboloid(f, a):
    p0 = 2.0 * f / (np.pi * a**2)
    return lambda r: p0 * (1.0 - (r / a) ** 2)


@pytest.mark.parametrize(
    ("pressure", "closed_form"),
    [
        (_uniform, fr.uniform_disk_slip_moment),
        (_hertzian, fr.hertz_slip_moment),
        (_paraboloid, fr.paraboloid_slip_moment),
    ],
    ids=["uniform", "hertz", "paraboloid"],
)
@pytest.mark.parametrize(("f", "a", "mu"), [(1.0, 1e-3, 0.3), (25.0, 7e-3, 1.1)])
def test_patch_slip_moment_reproduces_closed_forms(pressure, closed_form, f, a, mu):
    force, moment = fr.patch_slip_moment(mu, pressure(f, a), a)
    assert force == pytest.approx(f, rel=1e-6)
    assert moment == pytest.approx(closed_form(mu, f, a), rel=1e-6)


def test_patch_slip_moment_vectorized_radii():
    a = np.array([1e-3, 2e-3, 5e-3])
    p0 = 1e5
    force, moment = fr.patch_slip_moment(0.5, lambda r: p0 * (1 - (r / a[:, None]) ** 2), a)
    assert force.shape == moment.shape == (3,)
    np.testing.assert_allclose(force, np.pi * p0 * a**2 / 2, rtol=1e-10)
    np.testing.assert_allclose(moment, fr.paraboloid_slip_moment(0.5, force, a), rtol=1e-10)


def test_patch_slip_moment_matches_adaptive_quadrature():
    # a pressure with no closed form, checked against scipy.integrate.quad
    a, mu = 4e-3, 0.7

    def p(r):
        return 2e4 * np.exp(-((r / a) ** 2)) * np.sqrt(np.clip(1 - (r / a) ** 2, 0, None))

    force, moment = fr.patch_slip_moment(mu, p, a)
    f_ref = integrate.quad(lambda r: 2 * np.pi * r * p(r), 0, a)[0]
    m_ref = mu * integrate.quad(lambda r: 2 * np.pi * r**2 * p(r), 0, a)[0]
    assert force == pytest.approx(f_ref, rel=1e-7)
    assert moment == pytest.approx(m_ref, rel=1e-7)


def test_patch_slip_moment_zero_radius_is_zero_load():
    force, moment = fr.patch_slip_moment(0.5, lambda r: np.ones_like(r), 0.0)
    assert force == 0.0
    assert moment == 0.0


# --------------------------------------------------------------------------- hydroelastic


def _drake_sphere_pressure(depth_m, radius_m, modulus_Pa):
    """Drake's compliant sphere on a rigid flat, small depth: E (delta - r^2/2R) / R."""
    return lambda r: np.clip(modulus_Pa * (depth_m - r**2 / (2 * radius_m)) / radius_m, 0, None)


@pytest.mark.parametrize(
    ("depth_m", "radius_m", "modulus_Pa"), [(1e-4, 0.01, 1e5), (5e-4, 0.02, 3e6), (2e-3, 0.05, 1e7)]
)
def test_hydroelastic_sphere_closed_form_matches_integration(depth_m, radius_m, modulus_Pa):
    a = np.sqrt(2 * radius_m * depth_m)
    mu = 0.6
    force, moment = fr.patch_slip_moment(
        mu, _drake_sphere_pressure(depth_m, radius_m, modulus_Pa), a
    )
    # F = pi E delta^2
    assert force == pytest.approx(np.pi * modulus_Pa * depth_m**2, rel=1e-10)
    assert fr.hydroelastic_sphere_contact_radius(force, radius_m, modulus_Pa) == pytest.approx(
        a, rel=1e-10
    )
    assert fr.hydroelastic_sphere_slip_torque(mu, force, radius_m, modulus_Pa) == pytest.approx(
        moment, rel=1e-10
    )
    # independent check with adaptive quadrature of the same pressure
    p = _drake_sphere_pressure(depth_m, radius_m, modulus_Pa)
    f_ref = integrate.quad(lambda r: 2 * np.pi * r * p(r), 0, a)[0]
    assert force == pytest.approx(f_ref, rel=1e-8)


def test_hydroelastic_exact_sphere_geometry_approaches_closed_form():
    # exact depth of the sphere below the plane: R - sqrt((R - delta)^2 + r^2)
    radius_m, modulus_Pa, depth_m = 0.01, 1e5, 1e-5
    a = np.sqrt(radius_m**2 - (radius_m - depth_m) ** 2)

    def p(r):
        depth = radius_m - np.sqrt((radius_m - depth_m) ** 2 + r**2)
        return np.clip(modulus_Pa * depth / radius_m, 0, None)

    force, moment = fr.patch_slip_moment(0.5, p, a)
    # exact integral: F = pi E delta^2 (1 - 2 delta / (3 R)), a 2/3 * 1e-3 correction here
    exact = np.pi * modulus_Pa * depth_m**2 * (1 - 2 * depth_m / (3 * radius_m))
    assert force == pytest.approx(exact, rel=1e-10)
    assert force == pytest.approx(np.pi * modulus_Pa * depth_m**2, rel=1e-3)
    tau = fr.hydroelastic_sphere_slip_torque(0.5, force, radius_m, modulus_Pa)
    assert tau == pytest.approx(moment, rel=1e-3)


@pytest.mark.parametrize("depth_ratio", [1e-5, 5e-4, 2e-3, 0.05, 0.19, 0.32, 0.6, 0.95])
def test_hydroelastic_exact_sphere_closed_form_matches_adaptive_quadrature(depth_ratio):
    radius_m, modulus_Pa, mu = 0.01, 1e6, 0.7
    depth_m = depth_ratio * radius_m
    a = np.sqrt(radius_m**2 - (radius_m - depth_m) ** 2)

    def p(r):
        return fr.hydroelastic_sphere_pressure(r, depth_m, radius_m, modulus_Pa)

    f_ref = integrate.quad(lambda r: 2 * np.pi * r * p(r), 0, a, epsabs=0, epsrel=1e-12)[0]
    m_ref = mu * integrate.quad(lambda r: 2 * np.pi * r * r * p(r), 0, a, epsabs=0, epsrel=1e-12)[0]
    assert fr.hydroelastic_sphere_depth(f_ref, radius_m, modulus_Pa) == pytest.approx(
        depth_m, rel=1e-9
    )
    assert fr.hydroelastic_sphere_contact_radius(
        f_ref, radius_m, modulus_Pa, exact=True
    ) == pytest.approx(a, rel=1e-9)
    exact = fr.hydroelastic_sphere_slip_torque(mu, f_ref, radius_m, modulus_Pa, exact=True)
    assert exact == pytest.approx(m_ref, rel=1e-7)
    # below the small-depth (8/15) mu a F, by ~0.13 delta / R
    small = fr.hydroelastic_sphere_slip_torque(mu, f_ref, radius_m, modulus_Pa)
    assert exact <= small
    if depth_ratio < 0.05:
        assert 1 - exact / small == pytest.approx(0.131 * depth_ratio, rel=0.05)


def test_hydroelastic_exact_sphere_pads_of_the_station():
    # R = 10 mm, E = 1 MPa, mu 1: the numbers the procedures' pad theory uses
    f = np.array([10.0, 25.0])
    exact = fr.hydroelastic_sphere_slip_torque(1.0, f, 0.01, 1e6, exact=True)
    small = fr.hydroelastic_sphere_slip_torque(1.0, f, 0.01, 1e6)
    assert exact / small - 1 == pytest.approx([-0.02571, -0.04352], abs=2e-5)
    local_k = np.log(exact[1] / exact[0]) / np.log(2.5)
    assert local_k == pytest.approx(1.230, abs=1e-3)  # below 5/4 at finite depth


def test_hydroelastic_sphere_depth_rejects_a_force_beyond_the_flattened_sphere():
    f_max = np.pi * 1e6 * 0.01**2 / 3
    assert fr.hydroelastic_sphere_depth(f_max, 0.01, 1e6) == pytest.approx(0.01, rel=1e-6)
    with pytest.raises(ValueError, match=r"normal_force_N = .* exceeds"):
        fr.hydroelastic_sphere_depth([1.0, 1.01 * f_max], 0.01, 1e6)
    with pytest.raises(ValueError, match="normal_force_N"):
        fr.hydroelastic_sphere_slip_torque(0.5, np.nan, 0.01, 1e6, exact=True)


# --------------------------------------------------------------------------- fits


def test_fit_power_law_exact():
    f = np.geomspace(0.5, 30.0, 12)
    beta, k = fr.fit_power_law(f, 0.017 * f**1.4)
    assert beta == pytest.approx(0.017, rel=1e-10)
    assert k == pytest.approx(1.4, rel=1e-10)


@pytest.mark.parametrize(("beta", "k"), [(0.01, 4.0 / 3.0), (0.05, 1.25), (0.002, 1.0)])
def test_fit_power_law_with_noise(rng, beta, k):
    f = rng.uniform(1.0, 40.0, size=200)
    tau = beta * f**k * np.exp(rng.normal(0.0, 0.02, size=f.size))
    beta_hat, k_hat = fr.fit_power_law(f, tau)
    assert k_hat == pytest.approx(k, abs=0.01)
    assert beta_hat == pytest.approx(beta, rel=0.03)


def test_fit_power_law_ignores_zero_points():
    f = np.array([0.0, 1.0, 2.0, 4.0])
    beta, k = fr.fit_power_law(f, 0.1 * f**1.5)
    assert (beta, k) == (pytest.approx(0.1), pytest.approx(1.5))


def test_fit_recovers_five_quarters_for_hydroelastic_and_four_thirds_for_hertz():
    f = np.linspace(0.5, 50.0, 30)
    tau_hydro = fr.hydroelastic_sphere_slip_torque(0.8, f, 0.01, 2e5)
    assert fr.fit_power_law(f, tau_hydro)[1] == pytest.approx(5.0 / 4.0, rel=1e-10)
    a = fr.hertz_contact_radius(f, 0.01, fr.effective_modulus(1e6, 0.45))
    tau_hertz = fr.hertz_slip_moment(0.8, f, a)
    assert fr.fit_power_law(f, tau_hertz)[1] == pytest.approx(4.0 / 3.0, rel=1e-10)


@pytest.mark.parametrize(
    ("f", "tau", "match"),
    [
        ([1.0], [0.1], "at least 2 points"),
        ([0.0, 0.0, 1.0], [0.0, 0.1, 0.1], "at least 2 points"),
        ([2.0, 2.0], [0.1, 0.2], "distinct"),
        ([1.0, 2.0], [0.1], "same length"),
        ([[1.0, 2.0]], [[0.1, 0.2]], "normal_force_N must have 1 dimension"),
    ],
)
def test_fit_power_law_clear_errors(f, tau, match):
    with pytest.raises(ValueError, match=match):
        fr.fit_power_law(f, tau)


# --------------------------------------------------------------------------- bad input


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: fr.coulomb_slip_force(np.nan, 0.5), "normal_force_N must be finite"),
        (lambda: fr.coulomb_slip_force([1.0, np.inf], 0.5), "normal_force_N must be finite"),
        (lambda: fr.coulomb_slip_force(-1.0, 0.5), r"normal_force_N must be >= 0, got -1\.0"),
        (lambda: fr.coulomb_slip_force(1.0, -0.5), r"mu must be >= 0, got -0\.5"),
        (lambda: fr.coulomb_slip_force(1.0, 0.5, -0.1), "offset_force_N"),
        (lambda: fr.safety_margin(1.0, 0.0), r"slip_force_N must be > 0, got 0\.0"),
        (lambda: fr.safety_margin(-1.0, 2.0), "tangential_force_N"),
        (lambda: fr.static_friction_limit(1.0, -0.1), "mu_s"),
        (lambda: fr.kinetic_friction_force(1.0, np.nan), "mu_d"),
        (lambda: fr.is_sticking(1.0, -2.0, 0.5), "normal_force_N"),
        (lambda: fr.torsional_slip_torque(1.0, -0.1), "beta"),
        (lambda: fr.torsional_slip_torque(1.0, 0.1, k=0.0), "k must be > 0"),
        (lambda: fr.hertz_contact_radius(1.0, 0.0, 1e6), r"radius_m must be > 0, got 0\.0"),
        (lambda: fr.hertz_contact_radius(1.0, -0.01, 1e6), r"radius_m must be > 0, got -0\.01"),
        (lambda: fr.hertz_contact_radius(1.0, 0.01, 0.0), "effective_modulus_Pa"),
        (lambda: fr.hertz_contact_radius(-1.0, 0.01, 1e6), "normal_force_N"),
        (lambda: fr.hertz_slip_moment(-0.1, 1.0, 1e-3), "mu"),
        (lambda: fr.hertz_slip_moment(0.5, 1.0, -1e-3), "contact_radius_m"),
        (lambda: fr.uniform_disk_slip_moment(0.5, np.inf, 1e-3), "normal_force_N"),
        (lambda: fr.paraboloid_slip_moment(0.5, 1.0, np.nan), "contact_radius_m"),
        (lambda: fr.effective_modulus(1e6, 0.6), r"poisson_ratio_1 must be in \[-1\.0, 0\.5\]"),
        (lambda: fr.effective_modulus(1e6, 0.3, 1e6, -1.5), "poisson_ratio_2"),
        (lambda: fr.effective_modulus(-1e6, 0.3), "youngs_modulus_1_Pa"),
        (lambda: fr.effective_modulus(1e6, 0.3, 0.0), "youngs_modulus_2_Pa"),
        (lambda: fr.effective_modulus(1e6, 0.3, np.nan), "youngs_modulus_2_Pa must be finite"),
        (lambda: fr.effective_modulus(1e6, 0.3, -np.inf), "youngs_modulus_2_Pa"),
        (lambda: fr.effective_modulus(1e6, 0.3, "steel"), "youngs_modulus_2_Pa"),
        (lambda: fr.hydroelastic_sphere_contact_radius(1.0, 0.0, 1e5), "radius_m"),
        (lambda: fr.hydroelastic_sphere_contact_radius(1.0, 0.01, -1e5), "hydroelastic_modulus"),
        (lambda: fr.hydroelastic_sphere_slip_torque(-0.5, 1.0, 0.01, 1e5), "mu"),
        (lambda: fr.patch_slip_moment(0.5, lambda r: -np.ones_like(r), 1e-3), "pressure_Pa_fn"),
        (lambda: fr.patch_slip_moment(0.5, lambda r: r * np.nan, 1e-3), "pressure_Pa_fn"),
        (lambda: fr.patch_slip_moment(0.5, 3.0, 1e-3), "pressure_Pa_fn must be callable"),
        (lambda: fr.patch_slip_moment(0.5, np.ones_like, -1e-3), "contact_radius_m"),
        (lambda: fr.patch_slip_moment(0.5, np.ones_like, 1e-3, n=0), "n must be"),
        (lambda: fr.fit_power_law([1.0, -2.0], [0.1, 0.2]), "normal_force_N"),
        (lambda: fr.fit_power_law([1.0, 2.0], [0.1, np.nan]), "torque_Nm"),
    ],
)
def test_bad_input_names_argument(call, match):
    with pytest.raises(ValueError, match=match):
        call()
