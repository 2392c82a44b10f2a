"""PhysicsInformedSlipGP: mu(pose) f_n and beta(pose) f_n^(4/3) ([Vina] Eqs. 2-3)."""

from __future__ import annotations

import numpy as np
import pytest

from affordance.gp import (
    FORCE_EXPONENT,
    TORQUE_EXPONENT,
    ExtrapolationComparison,
    PhysicsInformedSlipGP,
    SlipBoundGP,
    compare_extrapolation,
)


def _mu(x):
    return 0.5 + 3.0 * x + 0.05 * np.sin(60.0 * x)


def _dataset(seed, forces, n_pose=15, exponent=FORCE_EXPONENT, rel_noise=0.03):
    rng = np.random.default_rng(seed)
    x = np.tile(np.linspace(0.0, 0.1, n_pose), len(forces))
    f_n = np.repeat(forces, n_pose).astype(float)
    y = _mu(x) * f_n**exponent * (1.0 + rel_noise * rng.standard_normal(x.size))
    return x[:, None], f_n, y


@pytest.mark.parametrize("backend", ["gpytorch", "sklearn"])
def test_physics_variant_extrapolates_to_held_out_grip_forces(seed, backend):
    """Train at 5-15 N, test at 30-40 N: only the physics variant stays at the noise floor."""
    X, f_n, y = _dataset(seed, [5.0, 10.0, 15.0, 30.0, 40.0])
    held_out = f_n >= 30.0
    rec = compare_extrapolation(X, f_n, y, held_out, backend=backend, n_restarts=1)
    assert isinstance(rec, ExtrapolationComparison)
    assert rec.n_train == 45 and rec.n_test == 30
    noise_rms = np.sqrt(np.mean((0.03 * _mu(X[held_out, 0]) * f_n[held_out]) ** 2))
    assert rec.rmse_physics < 1.5 * noise_rms
    assert rec.rmse_physics < 0.7 * rec.rmse_plain
    assert rec.coverage_physics >= 0.85
    assert rec.to_pandas().shape == (1, 9)


def test_prediction_scales_with_the_grip_force():
    X, f_n, y = _dataset(1, [5.0, 10.0, 15.0])
    gp = PhysicsInformedSlipGP(backend="sklearn", n_restarts=1).fit(X, f_n, y)
    xq = np.linspace(0.0, 0.1, 6)[:, None]
    m10, s10 = gp.predict(xq, 10.0, return_std=True, kind="observation")
    m40, s40 = gp.predict(xq, np.full(6, 40.0), return_std=True, kind="observation")
    np.testing.assert_allclose(m40, 4.0 * m10, rtol=1e-12)
    np.testing.assert_allclose(s40, 4.0 * s10, rtol=1e-12)
    np.testing.assert_allclose(gp.lower_bound(xq, 40.0), m40 - 2.0 * s40, rtol=1e-12)
    np.testing.assert_allclose(gp.upper_bound(xq, 40.0), m40 + 2.0 * s40, rtol=1e-12)
    mu_hat = gp.coefficient_gp_.predict(xq)
    np.testing.assert_allclose(mu_hat, _mu(xq[:, 0]), atol=0.03)
    _, cov = gp.predict(xq, 40.0, return_cov=True)
    np.testing.assert_allclose(np.sqrt(np.diag(cov)), gp.predict(xq, 40.0, return_std=True)[1])


def test_torque_exponent_recovers_beta():
    X, f_n, tau = _dataset(2, [5.0, 10.0, 20.0], exponent=TORQUE_EXPONENT, rel_noise=0.01)
    gp = PhysicsInformedSlipGP(exponent=TORQUE_EXPONENT, backend="sklearn", n_restarts=1)
    gp.fit(X, f_n, tau)
    xq = np.array([[0.05]])
    assert gp.predict(xq, 40.0)[0] == pytest.approx(_mu(0.05) * 40.0 ** (4.0 / 3.0), rel=0.03)
    assert isinstance(gp.coefficient_gp_, SlipBoundGP)


def test_physics_input_errors():
    X, f_n, y = _dataset(0, [5.0, 10.0])
    gp = PhysicsInformedSlipGP(backend="sklearn")
    with pytest.raises(ValueError, match="normal_force_N must be > 0"):
        gp.fit(X, np.zeros_like(f_n), y)
    with pytest.raises(ValueError, match="normal_force_N must have one value or one per pose"):
        gp.fit(X, f_n[:3], y)
    with pytest.raises(ValueError, match="y must have 30 values"):
        gp.fit(X, f_n, y[:5])
    with pytest.raises(ValueError, match="exponent must be > 0"):
        PhysicsInformedSlipGP(exponent=0.0).fit(X, f_n, y)
    with pytest.raises(ValueError, match="test_mask must select some but not all"):
        compare_extrapolation(X, f_n, y, np.zeros(30, bool))
