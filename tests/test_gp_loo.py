"""Closed-form leave-one-out predictions against brute-force refits at fixed hyperparameters."""

from __future__ import annotations

import numpy as np
import pytest

from affordance.gp import LOOResult, SlipBoundGP


def physics_mean(X):
    return 4.0 + 0.5 * np.asarray(X)[:, 0]


def _data(seed, n=15, d=2):
    rng = np.random.default_rng(seed)
    X = rng.uniform(0.0, 3.0, (n, d))
    return X, 6.0 + np.sin(2.0 * X[:, 0]) + X[:, -1] + 0.1 * rng.standard_normal(n)


def _brute_force(gp, X, y, settings, censored=None):
    """Drop point i, condition on the rest at the fitted hyperparameters, predict y_i."""
    means, stds = [], []
    for i in range(y.size):
        keep = np.arange(y.size) != i
        g = SlipBoundGP.from_hyperparameters(
            X[keep],
            y[keep],
            sigma_f=gp.sigma_f_,
            length_scale=gp.length_scale_,
            sigma_n=gp.sigma_n_,
            mean_constant=getattr(gp, "mean_constant_", None),
            **settings,
        )
        m, s = g.predict(X[i : i + 1], return_std=True, kind="observation")
        means.append(m[0])
        stds.append(s[0])
    return np.array(means), np.array(stds)


@pytest.mark.filterwarnings("ignore::affordance.gp.HyperparameterBoundWarning")
@pytest.mark.parametrize(
    "settings",
    [
        {"backend": "sklearn", "mean": "zero", "kernel": "se"},
        {"backend": "gpytorch", "mean": "constant", "kernel": "se"},
        {"backend": "sklearn", "mean": "constant", "kernel": "matern32"},
        {"backend": "sklearn", "mean": physics_mean, "kernel": "matern12"},
    ],
)
def test_closed_form_matches_brute_force(settings):
    X, y = _data(0)
    gp = SlipBoundGP(n_restarts=1, **settings).fit(X, y)
    res = gp.loo()
    assert isinstance(res, LOOResult)
    m, s = _brute_force(gp, X, y, settings)
    np.testing.assert_allclose(res.mean, m, rtol=1e-9)
    np.testing.assert_allclose(res.std, s, rtol=1e-9)
    z = (y - m) / s
    np.testing.assert_allclose(res.z, z, rtol=1e-8, atol=1e-9)
    logp = -0.5 * np.log(2 * np.pi * s**2) - 0.5 * z**2
    assert res.summary.log_predictive_density == pytest.approx(logp.sum(), rel=1e-9)
    assert res.summary.rms_z == pytest.approx(np.sqrt(np.mean(z**2)), rel=1e-8)
    assert res.summary.max_abs_z == pytest.approx(np.max(np.abs(z)), rel=1e-8)
    assert res.summary.frac_abs_z_gt_2 == np.mean(np.abs(z) > 2)
    assert res.summary.n == y.size


def test_calibrated_model_has_standard_normal_residuals():
    """120 draws of a known GP at its true hyperparameters: rms z ~ 1, ~4.6 % beyond 2."""
    rng = np.random.default_rng(3)
    x = np.sort(rng.uniform(0.0, 20.0, 120))
    d = x[:, None] - x[None, :]
    K = 1.5**2 * np.exp(-0.5 * d**2) + 0.2**2 * np.eye(x.size)
    y = np.linalg.cholesky(K) @ rng.standard_normal(x.size)
    gp = SlipBoundGP.from_hyperparameters(
        x[:, None], y, sigma_f=1.5, length_scale=1.0, sigma_n=0.2, backend="sklearn"
    )
    s = gp.loo().summary
    assert 0.85 < s.rms_z < 1.15
    assert s.frac_abs_z_gt_2 < 0.12


def test_to_pandas():
    X, y = _data(1, 10, 1)
    res = SlipBoundGP(backend="sklearn", n_restarts=0).fit(X, y).loo()
    df = res.to_pandas()
    assert list(df.columns) == ["mean", "std", "z", "log_predictive", "censored"]
    assert len(df) == 10 and (df["censored"] == 0).all()
    assert list(res.summary.to_pandas().columns)[:3] == ["n", "rms_z", "max_abs_z"]
