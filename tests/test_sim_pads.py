"""Sphere-pad contact mechanics (closed forms vs numerical integration) and Drake properties."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad

from affordance.sim.pads import (
    SPHERE_PAD_TORSION_EXPONENT,
    SpherePad,
    sphere_pad_contact_radius,
    sphere_pad_penetration,
    sphere_pad_torsion_prefactor,
    sphere_pad_torsional_limit,
)


def _integrate_linear_field(delta_m, radius_m, modulus_Pa, mu):
    """Second implementation: integrate p = E (delta - rho^2/2R)/R over the patch."""
    a = np.sqrt(2 * radius_m * delta_m)

    def p(r):
        return modulus_Pa * (delta_m - r * r / (2 * radius_m)) / radius_m

    force = quad(lambda r: p(r) * 2 * np.pi * r, 0, a)[0]
    torque = mu * quad(lambda r: p(r) * 2 * np.pi * r * r, 0, a)[0]
    return force, torque, a


@pytest.mark.parametrize("normal_force_N", [0.5, 2.0, 10.0, 20.0])
@pytest.mark.parametrize(("radius_m", "modulus_Pa"), [(0.01, 1e6), (0.02, 4e6), (0.005, 3e5)])
def test_closed_forms_match_integration(normal_force_N, radius_m, modulus_Pa):
    mu = 0.8
    delta = sphere_pad_penetration(normal_force_N, radius_m, modulus_Pa)
    force, torque, a = _integrate_linear_field(delta, radius_m, modulus_Pa, mu)
    assert force == pytest.approx(normal_force_N, rel=1e-9)
    assert sphere_pad_contact_radius(normal_force_N, radius_m, modulus_Pa) == pytest.approx(a)
    assert sphere_pad_torsional_limit(mu, normal_force_N, radius_m, modulus_Pa) == pytest.approx(
        torque, rel=1e-9
    )


def test_power_law_exponent_and_prefactor():
    f = np.geomspace(1.0, 40.0, 9)
    tau = 2 * sphere_pad_torsional_limit(0.7, f, 0.01, 1e6)
    k, log_beta = np.polyfit(np.log(f), np.log(tau), 1)
    assert k == pytest.approx(SPHERE_PAD_TORSION_EXPONENT, abs=1e-12)
    assert np.exp(log_beta) == pytest.approx(sphere_pad_torsion_prefactor(0.7, 0.01, 1e6))
    # one pad vs two pads
    assert sphere_pad_torsion_prefactor(0.7, 0.01, 1e6, n_pads=1) * 2 == pytest.approx(
        sphere_pad_torsion_prefactor(0.7, 0.01, 1e6)
    )


def test_vectorized_and_scalar():
    out = sphere_pad_torsional_limit(0.5, [1.0, 2.0], 0.01, 1e6)
    assert isinstance(out, np.ndarray) and out.shape == (2,)
    assert isinstance(sphere_pad_torsional_limit(0.5, 1.0, 0.01, 1e6), float)
    assert sphere_pad_torsional_limit(0.5, 0.0, 0.01, 1e6) == 0.0


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"normal_force_N": -1.0}, "normal_force_N"),
        ({"radius_m": 0.0}, "radius_m"),
        ({"modulus_Pa": np.nan}, "modulus_Pa"),
        ({"mu": -0.1}, "mu"),
    ],
)
def test_bad_inputs_name_the_argument(kwargs, name):
    args = {"mu": 0.5, "normal_force_N": 1.0, "radius_m": 0.01, "modulus_Pa": 1e6} | kwargs
    with pytest.raises(ValueError, match=name):
        sphere_pad_torsional_limit(**args)


def test_sphere_pad_validation():
    with pytest.raises(ValueError, match="resolution_hint_m"):
        SpherePad(resolution_hint_m=0.0)
    pad = SpherePad()
    assert pad.contact_radius_m(10.0) == pytest.approx(sphere_pad_contact_radius(10.0, 0.01, 1e6))
    # default pad: contact radius "a few mm" over the 2-20 N grip range
    a = pad.contact_radius_m(np.array([2.0, 20.0]))
    assert 0.003 < a[0] < a[1] < 0.008


@pytest.mark.drake
def test_proximity_properties_roundtrip():
    pad = SpherePad(modulus_Pa=2e6, resolution_hint_m=0.004)
    props = pad.proximity_properties(1.0, 0.7)
    assert props.GetProperty("hydroelastic", "hydroelastic_modulus") == 2e6
    assert props.GetProperty("hydroelastic", "resolution_hint") == 0.004
    friction = props.GetProperty("material", "coulomb_friction")
    assert (friction.static_friction(), friction.dynamic_friction()) == (1.0, 0.7)
