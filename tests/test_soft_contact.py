"""Tests for affordance.soft_contact: contact radii, closed-form slip moments, the patch
quadrature and Drake's hydroelastic sphere (against adaptive quadrature)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import integrate

from affordance import soft_contact as sc


def test_hertz_contact_radius_hand_computed():
    # 3 R F / (4 E*) = 3 * 0.01 * 1.6 / (4 * 1.5e6) = 8e-9  ->  a = 2e-3 m
    assert sc.hertz_contact_radius(1.6, 0.01, 1.5e6) == pytest.approx(2.0e-3, rel=1e-12)
    # a ∝ F^(1/3): 8x the force doubles the radius
    a = sc.hertz_contact_radius(np.array([1.0, 8.0]), 0.02, 1e6)
    assert a[1] / a[0] == pytest.approx(2.0, rel=1e-12)
    assert sc.hertz_contact_radius(0.0, 0.01, 1e6) == 0.0


def test_effective_modulus():
    assert sc.effective_modulus(1.0e6, 0.5) == pytest.approx(1.0e6 / 0.75)
    assert sc.effective_modulus(1.0e6, 0.0) == pytest.approx(1.0e6)
    # two identical bodies: half the single-body-on-rigid modulus
    assert sc.effective_modulus(3e6, 0.3, 3e6, 0.3) == pytest.approx(0.5 * 3e6 / (1 - 0.09))
    # symmetric in the two bodies
    assert sc.effective_modulus(2e6, 0.4, 5e7, 0.2) == pytest.approx(
        sc.effective_modulus(5e7, 0.2, 2e6, 0.4)
    )
    # a very stiff partner approaches the rigid default
    assert sc.effective_modulus(1e6, 0.45, 1e15, 0.3) == pytest.approx(
        sc.effective_modulus(1e6, 0.45), rel=1e-8
    )


def test_effective_modulus_zero_compliance_raises():
    with pytest.raises(ValueError, match="poisson_ratio_1"):
        sc.effective_modulus(1e6, -1.0)


@pytest.mark.parametrize(
    ("fn", "coefficient"),
    [
        (sc.hertz_slip_moment, 3.0 * np.pi / 16.0),
        (sc.uniform_disk_slip_moment, 2.0 / 3.0),
        (sc.paraboloid_slip_moment, 8.0 / 15.0),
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
        (_uniform, sc.uniform_disk_slip_moment),
        (_hertzian, sc.hertz_slip_moment),
        (_paraboloid, sc.paraboloid_slip_moment),
    ],
    ids=["uniform", "hertz", "paraboloid"],
)
@pytest.mark.parametrize(("f", "a", "mu"), [(1.0, 1e-3, 0.3), (25.0, 7e-3, 1.1)])
def test_patch_slip_moment_reproduces_closed_forms(pressure, closed_form, f, a, mu):
    force, moment = sc.patch_slip_moment(mu, pressure(f, a), a)
    assert force == pytest.approx(f, rel=1e-6)
    assert moment == pytest.approx(closed_form(mu, f, a), rel=1e-6)


def test_patch_slip_moment_vectorized_radii():
    a = np.array([1e-3, 2e-3, 5e-3])
    p0 = 1e5
    force, moment = sc.patch_slip_moment(0.5, lambda r: p0 * (1 - (r / a[:, None]) ** 2), a)
    assert force.shape == moment.shape == (3,)
    np.testing.assert_allclose(force, np.pi * p0 * a**2 / 2, rtol=1e-10)
    np.testing.assert_allclose(moment, sc.paraboloid_slip_moment(0.5, force, a), rtol=1e-10)


def test_patch_slip_moment_matches_adaptive_quadrature():
    # a pressure with no closed form, checked against scipy.integrate.quad
    a, mu = 4e-3, 0.7

    def p(r):
        return 2e4 * np.exp(-((r / a) ** 2)) * np.sqrt(np.clip(1 - (r / a) ** 2, 0, None))

    force, moment = sc.patch_slip_moment(mu, p, a)
    f_ref = integrate.quad(lambda r: 2 * np.pi * r * p(r), 0, a)[0]
    m_ref = mu * integrate.quad(lambda r: 2 * np.pi * r**2 * p(r), 0, a)[0]
    assert force == pytest.approx(f_ref, rel=1e-7)
    assert moment == pytest.approx(m_ref, rel=1e-7)


def test_patch_slip_moment_zero_radius_is_zero_load():
    force, moment = sc.patch_slip_moment(0.5, lambda r: np.ones_like(r), 0.0)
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
    force, moment = sc.patch_slip_moment(
        mu, _drake_sphere_pressure(depth_m, radius_m, modulus_Pa), a
    )
    # F = pi E delta^2
    assert force == pytest.approx(np.pi * modulus_Pa * depth_m**2, rel=1e-10)
    assert sc.hydroelastic_sphere_contact_radius(force, radius_m, modulus_Pa) == pytest.approx(
        a, rel=1e-10
    )
    assert sc.hydroelastic_sphere_slip_torque(mu, force, radius_m, modulus_Pa) == pytest.approx(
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

    force, moment = sc.patch_slip_moment(0.5, p, a)
    # exact integral: F = pi E delta^2 (1 - 2 delta / (3 R)), a 2/3 * 1e-3 correction here
    exact = np.pi * modulus_Pa * depth_m**2 * (1 - 2 * depth_m / (3 * radius_m))
    assert force == pytest.approx(exact, rel=1e-10)
    assert force == pytest.approx(np.pi * modulus_Pa * depth_m**2, rel=1e-3)
    tau = sc.hydroelastic_sphere_slip_torque(0.5, force, radius_m, modulus_Pa)
    assert tau == pytest.approx(moment, rel=1e-3)


@pytest.mark.parametrize("depth_ratio", [1e-5, 5e-4, 2e-3, 0.05, 0.19, 0.32, 0.6, 0.95])
def test_hydroelastic_exact_sphere_closed_form_matches_adaptive_quadrature(depth_ratio):
    radius_m, modulus_Pa, mu = 0.01, 1e6, 0.7
    depth_m = depth_ratio * radius_m
    a = np.sqrt(radius_m**2 - (radius_m - depth_m) ** 2)

    def p(r):
        return sc.hydroelastic_sphere_pressure(r, depth_m, radius_m, modulus_Pa)

    f_ref = integrate.quad(lambda r: 2 * np.pi * r * p(r), 0, a, epsabs=0, epsrel=1e-12)[0]
    m_ref = mu * integrate.quad(lambda r: 2 * np.pi * r * r * p(r), 0, a, epsabs=0, epsrel=1e-12)[0]
    assert sc.hydroelastic_sphere_depth(f_ref, radius_m, modulus_Pa) == pytest.approx(
        depth_m, rel=1e-9
    )
    assert sc.hydroelastic_sphere_contact_radius(
        f_ref, radius_m, modulus_Pa, exact=True
    ) == pytest.approx(a, rel=1e-9)
    exact = sc.hydroelastic_sphere_slip_torque(mu, f_ref, radius_m, modulus_Pa, exact=True)
    assert exact == pytest.approx(m_ref, rel=1e-7)
    # below the small-depth (8/15) mu a F, by ~0.13 delta / R
    small = sc.hydroelastic_sphere_slip_torque(mu, f_ref, radius_m, modulus_Pa)
    assert exact <= small
    if depth_ratio < 0.05:
        assert 1 - exact / small == pytest.approx(0.131 * depth_ratio, rel=0.05)


def test_hydroelastic_exact_sphere_pads_of_the_station():
    # R = 10 mm, E = 1 MPa, mu 1: the numbers the procedures' pad theory uses
    f = np.array([10.0, 25.0])
    exact = sc.hydroelastic_sphere_slip_torque(1.0, f, 0.01, 1e6, exact=True)
    small = sc.hydroelastic_sphere_slip_torque(1.0, f, 0.01, 1e6)
    assert exact / small - 1 == pytest.approx([-0.02571, -0.04352], abs=2e-5)
    local_k = np.log(exact[1] / exact[0]) / np.log(2.5)
    assert local_k == pytest.approx(1.230, abs=1e-3)  # below 5/4 at finite depth


def test_hydroelastic_sphere_depth_rejects_a_force_beyond_the_flattened_sphere():
    f_max = np.pi * 1e6 * 0.01**2 / 3
    assert sc.hydroelastic_sphere_depth(f_max, 0.01, 1e6) == pytest.approx(0.01, rel=1e-6)
    with pytest.raises(ValueError, match=r"normal_force_N = .* exceeds"):
        sc.hydroelastic_sphere_depth([1.0, 1.01 * f_max], 0.01, 1e6)
    with pytest.raises(ValueError, match="normal_force_N"):
        sc.hydroelastic_sphere_slip_torque(0.5, np.nan, 0.01, 1e6, exact=True)
