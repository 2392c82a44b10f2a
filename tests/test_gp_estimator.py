"""SlipBoundGP: backend agreement, posterior properties, ML-II optimum, recovery, coverage."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from affordance.gp import (
    GPConvergenceWarning,
    HyperparameterBoundWarning,
    SlipBoundGP,
    coverage,
)
from affordance.gp.kernel import se_ard_kernel

BACKENDS = ["gpytorch", "sklearn"]


def _smooth(seed: int, n: int, d: int, offset: float = 0.0):
    rng = np.random.default_rng(seed)
    X = rng.uniform(0.0, 4.0, (n, d))
    f = np.sin(1.3 * X[:, 0]) + (0.5 * np.cos(X[:, 1]) if d > 1 else 0.0)
    return X, offset + f + 0.1 * rng.standard_normal(n)


def _draw_gp(seed: int, n: int, m: int, sigma_f=1.5, length_scale=(1.0,), sigma_n=0.2):
    """n training and m test observations of one realization of a known GP."""
    rng = np.random.default_rng(seed)
    ell = np.asarray(length_scale)
    X = rng.uniform(0.0, 20.0, (n + m, ell.size))
    K = se_ard_kernel(X, X, sigma_f, ell) + 1e-10 * np.eye(n + m)
    y = np.linalg.cholesky(K) @ rng.standard_normal(n + m) + sigma_n * rng.standard_normal(n + m)
    return X[:n], y[:n], X[n:], y[n:]


@pytest.mark.parametrize("mean", ["zero", "constant"])
@pytest.mark.parametrize("d", [1, 2])
@pytest.mark.parametrize("data_seed", [0, 1, 2])
def test_backends_agree(data_seed, d, mean):
    X, y = _smooth(data_seed, 16 if d == 1 else 30, d, offset=3.0)
    Xq = np.random.default_rng(99).uniform(-1.0, 5.0, (25, d))
    fits = {b: SlipBoundGP(backend=b, mean=mean, n_restarts=2).fit(X, y) for b in BACKENDS}
    g, s = fits["gpytorch"], fits["sklearn"]
    assert g.sigma_f_ == pytest.approx(s.sigma_f_, rel=0.02)
    np.testing.assert_allclose(g.length_scale_, s.length_scale_, rtol=0.02)
    assert g.sigma_n_ == pytest.approx(s.sigma_n_, rel=0.02)
    assert g.log_marginal_likelihood_ == pytest.approx(s.log_marginal_likelihood_, rel=1e-6)
    if mean == "constant":
        assert g.mean_constant_ == pytest.approx(s.mean_constant_, rel=0.02)
    for kind in ("latent", "observation"):
        mg, sg = g.predict(Xq, return_std=True, kind=kind)
        ms, ss = s.predict(Xq, return_std=True, kind=kind)
        np.testing.assert_allclose(mg, ms, rtol=1e-3)
        np.testing.assert_allclose(sg, ss, rtol=1e-3)


@pytest.mark.parametrize("backend", BACKENDS)
def test_reported_lml_is_reference_lml_and_a_local_maximum(backend):
    X, y = _smooth(3, 20, 2)
    gp = SlipBoundGP(backend=backend, mean="constant", n_restarts=2).fit(X, y)
    best = gp.log_marginal_likelihood()
    assert gp.log_marginal_likelihood_ == pytest.approx(best, rel=1e-9)
    h = 0.05  # +-5 % on every hyperparameter
    for name in ("sigma_f", "sigma_n", "mean_constant"):
        value = getattr(gp, name + "_")
        for step in (np.exp(h), np.exp(-h)):
            new = value * step if name != "mean_constant" else value + (step - 1.0)
            assert gp.log_marginal_likelihood(**{name: new}) < best
    for j in range(2):
        for step in (np.exp(h), np.exp(-h)):
            ell = gp.length_scale_.copy()
            ell[j] *= step
            assert gp.log_marginal_likelihood(length_scale=ell) < best


@pytest.mark.parametrize("backend", BACKENDS)
def test_std_is_sqrt_diag_cov(backend):
    X, y = _smooth(4, 15, 2)
    gp = SlipBoundGP(backend=backend, n_restarts=1).fit(X, y)
    Xq = np.random.default_rng(5).uniform(0.0, 4.0, (7, 2))
    for kind in ("latent", "observation"):
        m1, std = gp.predict(Xq, return_std=True, kind=kind)
        m2, cov = gp.predict(Xq, return_cov=True, kind=kind)
        np.testing.assert_allclose(m1, m2, rtol=1e-12)
        np.testing.assert_allclose(std, np.sqrt(np.diag(cov)), rtol=1e-9)
        np.testing.assert_allclose(cov, cov.T, atol=1e-14)
    _, s_lat = gp.predict(Xq, return_std=True, kind="latent")
    _, s_obs = gp.predict(Xq, return_std=True, kind="observation")
    np.testing.assert_allclose(s_obs**2, s_lat**2 + gp.sigma_n_**2, rtol=1e-10)


@pytest.mark.parametrize("backend", BACKENDS)
def test_tiny_noise_interpolates_training_targets(backend):
    x = np.linspace(0.0, 3.0, 12)[:, None]
    y = 5.0 + np.sin(2.0 * x[:, 0])
    with warnings.catch_warnings():
        # sigma_n on its lower bound; the line search stops at rounding level there
        warnings.simplefilter("ignore", GPConvergenceWarning)
        gp = SlipBoundGP(backend=backend, sigma_n_bounds=(1e-6, 1.0), n_restarts=1).fit(x, y)
    mean, std = gp.predict(x, return_std=True, kind="latent")
    np.testing.assert_allclose(mean, y, atol=1e-4)
    assert np.all(std < 1e-3 * gp.sigma_f_)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("mean", ["zero", "constant", "physics"])
def test_far_from_data_reverts_to_prior(backend, mean):
    X, y = _smooth(6, 14, 1, offset=4.0)
    prior = {"zero": "zero", "constant": "constant", "physics": _physics_mean}[mean]
    gp = SlipBoundGP(backend=backend, mean=prior, n_restarts=1).fit(X, y)
    far = np.array([[1e3], [-5e2]])
    m, s = gp.predict(far, return_std=True, kind="latent")
    expected = {"zero": 0.0, "constant": getattr(gp, "mean_constant_", None), "physics": None}
    expected["physics"] = _physics_mean(far)
    np.testing.assert_allclose(m, expected[mean], atol=1e-9)
    np.testing.assert_allclose(s, gp.sigma_f_, rtol=1e-9)
    _, s_obs = gp.predict(far, return_std=True, kind="observation")
    np.testing.assert_allclose(s_obs, np.hypot(gp.sigma_f_, gp.sigma_n_), rtol=1e-9)


def _physics_mean(X):
    return 4.0 + 0.1 * np.asarray(X)[:, 0]


@pytest.mark.parametrize("backend", BACKENDS)
def test_bounds_lower_is_below_upper_and_observation_is_wider(backend):
    X, y = _smooth(7, 14, 1, offset=8.0)
    gp = SlipBoundGP(backend=backend, n_restarts=1).fit(X, y)
    lo, hi = gp.lower_bound(X), gp.upper_bound(X)
    mean = gp.predict(X)
    np.testing.assert_allclose((lo + hi) / 2, mean, rtol=1e-12)
    assert np.all(gp.lower_bound(X, kind="observation") < gp.lower_bound(X, kind="latent"))
    np.testing.assert_allclose(gp.lower_bound(X, k=0.0), mean, rtol=1e-12)


def test_hyperparameters_recovered_and_band_covers_fresh_draws(seed):
    """200 points from a known GP (sigma_f 1.5, l 1, sigma_n 0.2) on [0, 20].

    Tolerances from a 12-seed Monte Carlo of this exact setup: the relative
    errors had standard deviations of 15 % (sigma_f: only ~20 length scales
    of signal inform the variance), 7 % (l) and 7 % (sigma_n); the bounds
    below are ~3.5 of those. The two-sided 2-sigma observation band of a
    calibrated model holds 95.4 % of fresh observations; the average over
    three datasets of 1000 test points each must lie in [0.92, 0.98].
    """
    covs = []
    for i in range(3):
        X, y, Xt, yt = _draw_gp(seed + i, 200, 1000)
        gp = SlipBoundGP(backend="sklearn", n_restarts=1, random_state=i).fit(X, y)
        assert gp.sigma_f_ == pytest.approx(1.5, rel=0.5)
        assert gp.length_scale_[0] == pytest.approx(1.0, rel=0.25)
        assert gp.sigma_n_ == pytest.approx(0.2, rel=0.25)
        m, s = gp.predict(Xt, return_std=True, kind="observation")
        covs.append(coverage(yt, m, s, k=2.0, side="two_sided"))
        assert 0.88 <= covs[-1] <= 0.995
    assert 0.92 <= np.mean(covs) <= 0.98


def test_gpytorch_recovers_ard_length_scales(seed):
    """2-D ARD on 150 points: the short length scale is resolved, the long one is longer."""
    X, y, _, _ = _draw_gp(seed, 150, 0, sigma_f=1.0, length_scale=(1.0, 8.0), sigma_n=0.1)
    gp = SlipBoundGP(backend="gpytorch", n_restarts=1).fit(X, y)
    assert gp.length_scale_[0] == pytest.approx(1.0, rel=0.3)
    assert gp.length_scale_[1] > 3.0
    assert gp.sigma_n_ == pytest.approx(0.1, rel=0.3)


def test_restarts_are_seeded():
    X, y = _smooth(8, 14, 2)
    a = SlipBoundGP(backend="sklearn", n_restarts=3, random_state=5).fit(X, y)
    b = SlipBoundGP(backend="sklearn", n_restarts=3, random_state=5).fit(X, y)
    assert a.sigma_f_ == b.sigma_f_ and a.sigma_n_ == b.sigma_n_
    np.testing.assert_array_equal(a.length_scale_, b.length_scale_)


def _label_staircase(x):
    """f_slip of a label box at 25 N: friction strips of 15 mm, edges smoothed over ~5 mm."""
    edges = np.array([-0.03, -0.015, 0.0, 0.06, 0.075, 0.09])
    mus = np.array([0.8, 0.65, 0.5, 0.3, 0.45, 0.6, 0.8])
    steps = (0.5 * (1.0 + np.tanh((x[:, None] - edges) / 0.0025))) @ np.diff(mus)
    return 50.0 * (mus[0] + steps)


@pytest.mark.parametrize("data_seed", [0, 1])
def test_first_restart_at_the_sampling_scale_finds_the_resolving_optimum(data_seed):
    """A densely sampled (3 mm) friction staircase has two ML-II optima: a smooth curve with
    1 N of "noise" (l ~ 31 mm) and the resolving one (l ~ 7 mm, sigma_n ~ the 0.5 % noise).
    From the default start and one log-uniform draw the search lands in the first (LML some
    13 nats lower; 30 draws were needed to find the second); with the sampling-scale
    restart one restart is enough."""
    rng = np.random.default_rng(data_seed)
    x = np.linspace(-0.045, 0.12, 56)
    y = _label_staircase(x) * (1.0 + 0.005 * rng.standard_normal(x.size))
    gp = SlipBoundGP(backend="sklearn", mean="constant", n_restarts=1).fit(x[:, None], y)
    assert gp.length_scale_[0] < 0.012
    assert gp.sigma_n_ < 0.5
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", HyperparameterBoundWarning)
        smooth = SlipBoundGP(
            backend="sklearn", mean="constant", n_restarts=3, length_scale_bounds=(0.02, 0.2)
        ).fit(x[:, None], y)
    assert smooth.sigma_n_ > 0.5  # the other optimum: the steps explained as noise
    assert gp.log_marginal_likelihood_ > smooth.log_marginal_likelihood_ + 5.0


def test_bound_warning_names_the_parameter():
    x = np.linspace(0.0, 1.0, 10)[:, None]
    y = 2.0 + 0.0 * x[:, 0]
    with pytest.warns(HyperparameterBoundWarning, match=r"length_scale\[0\] = .* upper bound"):
        SlipBoundGP(backend="sklearn", n_restarts=0).fit(x, y)


def test_sklearn_api_conventions():
    gp = SlipBoundGP(backend="sklearn", mean="constant", n_restarts=4)
    assert gp.get_params()["n_restarts"] == 4
    assert not hasattr(gp, "sigma_f_")
    X, y = _smooth(9, 14, 1)
    assert gp.fit(X, y) is gp
    assert gp.n_features_in_ == 1 and gp.X_train_.shape == (14, 1)
    assert gp.score(X, y) > 0.9
    np.testing.assert_array_equal(gp.predict(X[:, 0]), gp.predict(X))


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("mean", ["zero", "constant"])
def test_from_hyperparameters_reproduces_the_fit(backend, mean):
    X, y = _smooth(10, 18, 2, offset=2.0)
    gp = SlipBoundGP(backend=backend, mean=mean, n_restarts=1).fit(X, y)
    given = SlipBoundGP.from_hyperparameters(
        X,
        y,
        sigma_f=gp.sigma_f_,
        length_scale=gp.length_scale_,
        sigma_n=gp.sigma_n_,
        mean_constant=getattr(gp, "mean_constant_", None),
        backend=backend,
        mean=mean,
    )
    Xq = np.random.default_rng(3).uniform(0.0, 4.0, (9, 2))
    pairs = zip(gp.predict(Xq, return_std=True), given.predict(Xq, return_std=True), strict=True)
    for a, b in pairs:
        np.testing.assert_allclose(a, b, rtol=1e-9)
    assert given.log_marginal_likelihood_ == pytest.approx(gp.log_marginal_likelihood_, rel=1e-9)
    assert given.n_iter_ == 0


def test_from_hyperparameters_errors():
    X, y = _smooth(11, 10, 1)
    kw = {"sigma_f": 1.0, "length_scale": 1.0, "sigma_n": 0.1}
    with pytest.raises(ValueError, match="mean_constant is required"):
        SlipBoundGP.from_hyperparameters(X, y, mean="constant", **kw)
    with pytest.raises(ValueError, match="cannot select features by ARD"):
        SlipBoundGP.from_hyperparameters(X, y, feature_selection="ard", **kw)
    with pytest.raises(ValueError, match="length_scale must have 1 value"):
        SlipBoundGP.from_hyperparameters(X, y, **{**kw, "length_scale": [1.0, 2.0]})
    with pytest.raises(ValueError, match="sigma_n must be > 0"):
        SlipBoundGP.from_hyperparameters(X, y, **{**kw, "sigma_n": 0.0})
