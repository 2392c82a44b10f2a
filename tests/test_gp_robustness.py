"""SlipBoundGP on awkward data (duplicates, constants, tiny n, extreme scales) and bad input."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from sklearn.exceptions import NotFittedError

from affordance.gp import GPConvergenceWarning, SlipBoundGP

BACKENDS = ["gpytorch", "sklearn"]


def _fit_quietly(gp, X, y):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", GPConvergenceWarning)  # bound warnings are expected here
        return gp.fit(X, y)


def _data(seed=0, n=14):
    rng = np.random.default_rng(seed)
    x = np.sort(rng.uniform(0.0, 0.1, n))[:, None]
    return x, 8.0 + 20.0 * x[:, 0] + np.sin(60.0 * x[:, 0]) + 0.1 * rng.standard_normal(n)


@pytest.mark.parametrize("backend", BACKENDS)
def test_duplicate_inputs_estimate_the_noise(backend, rng):
    x = np.repeat(np.linspace(0.0, 1.0, 8), 4)[:, None]
    y = np.sin(3.0 * x[:, 0]) + 0.2 * rng.standard_normal(x.shape[0])
    gp = _fit_quietly(SlipBoundGP(backend=backend, mean="constant", n_restarts=1), x, y)
    assert gp.sigma_n_ == pytest.approx(0.2, rel=0.35)
    m, s = gp.predict(x, return_std=True)
    assert np.all(np.isfinite(m)) and np.all(s > 0)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("mean", ["zero", "constant"])
def test_constant_targets(backend, mean):
    x = np.linspace(0.0, 1.0, 10)[:, None]
    gp = _fit_quietly(SlipBoundGP(backend=backend, mean=mean, n_restarts=1), x, np.full(10, 5.0))
    m, s = gp.predict(np.array([[0.5], [3.0]]), return_std=True, kind="observation")
    np.testing.assert_allclose(m, 5.0, rtol=1e-3)
    assert np.all(np.isfinite(s)) and np.all(s >= 0) and np.all(s < 0.1)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("n", [1, 2])
def test_one_and_two_points(backend, n):
    x = np.array([[0.02], [0.07]])[:n]
    y = np.array([8.0, 9.0])[:n]
    gp = _fit_quietly(SlipBoundGP(backend=backend, mean="constant", n_restarts=1), x, y)
    m, s = gp.predict(np.array([[0.0], [0.05], [1.0]]), return_std=True, kind="observation")
    assert np.all(np.isfinite(m)) and np.all(np.isfinite(s)) and np.all(s > 0)
    assert np.all((m > 7.0) & (m < 10.0))
    assert np.isfinite(gp.log_marginal_likelihood_)
    gp0 = _fit_quietly(SlipBoundGP(backend=backend, n_restarts=1), x, y)
    assert np.all(np.isfinite(gp0.predict(x, return_std=True)[1]))


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("scale_x, scale_y", [(1e-6, 1e6), (1e6, 1e-6), (1e-6, 1e-6)])
def test_scaled_problem_gives_scaled_answers(backend, scale_x, scale_y):
    x, y = _data(1)
    xq = np.linspace(-0.02, 0.12, 9)[:, None]
    ref = SlipBoundGP(backend=backend, mean="constant", n_restarts=1).fit(x, y)
    gp = SlipBoundGP(backend=backend, mean="constant", n_restarts=1).fit(x * scale_x, y * scale_y)
    m0, s0 = ref.predict(xq, return_std=True)
    m1, s1 = gp.predict(xq * scale_x, return_std=True)
    np.testing.assert_allclose(m1, m0 * scale_y, rtol=1e-6)
    np.testing.assert_allclose(s1, s0 * scale_y, rtol=1e-5)
    assert gp.sigma_f_ == pytest.approx(ref.sigma_f_ * scale_y, rel=1e-5)
    assert gp.length_scale_[0] == pytest.approx(ref.length_scale_[0] * scale_x, rel=1e-5)
    assert gp.sigma_n_ == pytest.approx(ref.sigma_n_ * scale_y, rel=1e-5)
    lml_shift = -x.shape[0] * np.log(scale_y)  # Jacobian of y -> scale_y * y
    assert gp.log_marginal_likelihood_ == pytest.approx(
        ref.log_marginal_likelihood_ + lml_shift, rel=1e-6, abs=1e-6
    )


@pytest.mark.parametrize(
    "X, y, match",
    [
        ([[0.0], [np.nan]], [1.0, 2.0], r"X must be finite, got nan"),
        ([[0.0], [1.0]], [1.0, np.inf], r"y must be finite, got inf"),
        ([[0.0], [1.0]], [1.0, 2.0, 3.0], r"y must have shape \(2,\)"),
        ([[0.0], [1.0]], [[1.0, 2.0], [3.0, 4.0]], r"y must have shape \(2,\)"),
        (np.empty((0, 1)), np.empty(0), r"at least 1 sample"),
        (np.zeros((2, 2, 2)), [1.0, 2.0], r"X must have shape \(n_samples, n_features\)"),
        ("abc", [1.0], r"X must be a number or an array"),
    ],
)
def test_bad_training_data(X, y, match):
    with pytest.raises(ValueError, match=match):
        SlipBoundGP(backend="sklearn").fit(X, y)


@pytest.mark.parametrize(
    "settings, match",
    [
        ({"backend": "numpy"}, "backend must be 'gpytorch' or 'sklearn'"),
        ({"mean": "linear"}, "mean must be 'zero', 'constant' or a callable"),
        ({"n_restarts": -1}, "n_restarts must be an integer >= 0"),
        ({"random_state": 1.5}, "random_state must be an int or None"),
        ({"feature_selection": "lasso"}, "feature_selection must be"),
        ({"sigma_n_bounds": (1.0, 0.1)}, "sigma_n_bounds must be 'auto' or"),
        ({"sigma_f_bounds": (-1.0, 1.0)}, "sigma_f_bounds must be > 0"),
        ({"length_scale_bounds": [(1, 2), (1, 2), (1, 2)]}, "length_scale_bounds must be"),
        ({"ard_threshold": 0.0}, "ard_threshold must be > 0"),
    ],
)
def test_bad_settings_fail_at_fit(settings, match):
    x, y = _data()
    gp = SlipBoundGP(**settings)  # __init__ only stores
    with pytest.raises(ValueError, match=match):
        gp.fit(x, y)


def test_predict_errors():
    x, y = _data()
    with pytest.raises(NotFittedError):
        SlipBoundGP().predict(x)
    with pytest.raises(NotFittedError):
        SlipBoundGP().lower_bound(x)
    gp = SlipBoundGP(backend="sklearn", n_restarts=0).fit(x, y)
    with pytest.raises(ValueError, match="fitted with 1"):
        gp.predict(np.zeros((3, 2)))
    with pytest.raises(ValueError, match="X must be finite"):
        gp.predict([[np.inf]])
    with pytest.raises(ValueError, match="kind must be 'latent' or 'observation'"):
        gp.predict(x, kind="noisy")
    with pytest.raises(ValueError, match="at most one of return_std and return_cov"):
        gp.predict(x, return_std=True, return_cov=True)
    with pytest.raises(ValueError, match="k must be >= 0"):
        gp.lower_bound(x, k=-1.0)
    assert gp.predict(0.05).shape == (1,)
    assert gp.predict(np.empty((0, 1))).shape == (0,)


def test_physics_mean_must_return_one_value_per_sample():
    x, y = _data()
    with pytest.raises(ValueError, match=r"mean\(X\) must return shape \(14,\)"):
        SlipBoundGP(mean=lambda X: np.zeros(3)).fit(x, y)
    with pytest.raises(ValueError, match=r"mean\(X\) must be finite"):
        SlipBoundGP(mean=lambda X: np.full(len(X), np.nan)).fit(x, y)
