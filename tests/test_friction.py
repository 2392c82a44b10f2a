"""Tests for affordance.friction: the slip laws and power-law fits (also of the contact
patches of affordance.soft_contact, whose own tests are tests/test_soft_contact.py)."""

from __future__ import annotations

import numpy as np
import pytest

from affordance import friction as fr
from affordance import soft_contact as sc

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
    tau_hydro = sc.hydroelastic_sphere_slip_torque(0.8, f, 0.01, 2e5)
    assert fr.fit_power_law(f, tau_hydro)[1] == pytest.approx(5.0 / 4.0, rel=1e-10)
    a = sc.hertz_contact_radius(f, 0.01, sc.effective_modulus(1e6, 0.45))
    tau_hertz = sc.hertz_slip_moment(0.8, f, a)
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
        (lambda: sc.hertz_contact_radius(1.0, 0.0, 1e6), r"radius_m must be > 0, got 0\.0"),
        (lambda: sc.hertz_contact_radius(1.0, -0.01, 1e6), r"radius_m must be > 0, got -0\.01"),
        (lambda: sc.hertz_contact_radius(1.0, 0.01, 0.0), "effective_modulus_Pa"),
        (lambda: sc.hertz_contact_radius(-1.0, 0.01, 1e6), "normal_force_N"),
        (lambda: sc.hertz_slip_moment(-0.1, 1.0, 1e-3), "mu"),
        (lambda: sc.hertz_slip_moment(0.5, 1.0, -1e-3), "contact_radius_m"),
        (lambda: sc.uniform_disk_slip_moment(0.5, np.inf, 1e-3), "normal_force_N"),
        (lambda: sc.paraboloid_slip_moment(0.5, 1.0, np.nan), "contact_radius_m"),
        (lambda: sc.effective_modulus(1e6, 0.6), r"poisson_ratio_1 must be in \[-1\.0, 0\.5\]"),
        (lambda: sc.effective_modulus(1e6, 0.3, 1e6, -1.5), "poisson_ratio_2"),
        (lambda: sc.effective_modulus(-1e6, 0.3), "youngs_modulus_1_Pa"),
        (lambda: sc.effective_modulus(1e6, 0.3, 0.0), "youngs_modulus_2_Pa"),
        (lambda: sc.effective_modulus(1e6, 0.3, np.nan), "youngs_modulus_2_Pa must be finite"),
        (lambda: sc.effective_modulus(1e6, 0.3, -np.inf), "youngs_modulus_2_Pa"),
        (lambda: sc.effective_modulus(1e6, 0.3, "steel"), "youngs_modulus_2_Pa"),
        (lambda: sc.hydroelastic_sphere_contact_radius(1.0, 0.0, 1e5), "radius_m"),
        (lambda: sc.hydroelastic_sphere_contact_radius(1.0, 0.01, -1e5), "hydroelastic_modulus"),
        (lambda: sc.hydroelastic_sphere_slip_torque(-0.5, 1.0, 0.01, 1e5), "mu"),
        (lambda: sc.patch_slip_moment(0.5, lambda r: -np.ones_like(r), 1e-3), "pressure_Pa_fn"),
        (lambda: sc.patch_slip_moment(0.5, lambda r: r * np.nan, 1e-3), "pressure_Pa_fn"),
        (lambda: sc.patch_slip_moment(0.5, 3.0, 1e-3), "pressure_Pa_fn must be callable"),
        (lambda: sc.patch_slip_moment(0.5, np.ones_like, -1e-3), "contact_radius_m"),
        (lambda: sc.patch_slip_moment(0.5, np.ones_like, 1e-3, n=0), "n must be"),
        (lambda: fr.fit_power_law([1.0, -2.0], [0.1, 0.2]), "normal_force_N"),
        (lambda: fr.fit_power_law([1.0, 2.0], [0.1, np.nan]), "torque_Nm"),
    ],
)
def test_bad_input_names_argument(call, match):
    with pytest.raises(ValueError, match=match):
        call()
