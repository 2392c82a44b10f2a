"""Matérn kernels: closed forms, exact LML gradient, three implementations, fast path, a step."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from scipy.special import gamma, kv
from sklearn.gaussian_process.kernels import ConstantKernel, Matern

from affordance.gp import HyperparameterBoundWarning, SlipBoundGP, _gpytorch, _sklearn, coverage
from affordance.gp._hyper import SearchSpace
from affordance.gp.kernel import (
    KERNELS,
    ard_kernel,
    check_kernel,
    kernel_terms,
    log_marginal_likelihood,
)
from affordance.gp.matern import (
    MATERN_NU,
    matern_ard_kernel,
    matern_gradient_factor,
    matern_of_distance,
)

MATERN = ["matern52", "matern32", "matern12"]
BACKENDS = ["gpytorch", "sklearn"]


def _bessel_matern(r, nu):
    """The general Matérn (GPML Eq. 4.14) through the modified Bessel function K_nu."""
    a = np.sqrt(2.0 * nu) * r
    return 2.0 ** (1.0 - nu) / gamma(nu) * a**nu * kv(nu, a)


def _data(seed, n=12, d=2):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-2.0, 2.0, (n, d))
    return X, np.sin(X[:, 0]) + 0.3 * X[:, -1] + 0.1 * rng.standard_normal(n)


@pytest.mark.parametrize("name", MATERN)
def test_closed_forms_match_the_bessel_form(name):
    nu = MATERN_NU[name]
    r = np.array([1e-3, 0.1, 0.5, 1.0, 2.0, 5.0])
    np.testing.assert_allclose(matern_of_distance(r, nu), _bessel_matern(r, nu), rtol=1e-10)
    assert matern_of_distance(0.0, nu) == 1.0
    # g(r) = -(1/r) dk/dr against a central difference of the closed form
    h = 1e-6
    dk = (matern_of_distance(r + h, nu) - matern_of_distance(r - h, nu)) / (2 * h)
    np.testing.assert_allclose(matern_gradient_factor(r[1:], nu), -dk[1:] / r[1:], rtol=1e-6)


def test_hand_values():
    """k(r = 1) by hand: e^-1, (1 + sqrt 3) e^-sqrt3, (1 + sqrt 5 + 5/3) e^-sqrt5."""
    got = [
        matern_ard_kernel([[0.0, 0.0]], [[0.6, 0.8]], 2.0, 1.0, nu)[0, 0] for nu in (0.5, 1.5, 2.5)
    ]
    s3, s5 = np.sqrt(3.0), np.sqrt(5.0)
    want = 4.0 * np.array([np.exp(-1.0), (1 + s3) * np.exp(-s3), (1 + s5 + 5 / 3) * np.exp(-s5)])
    np.testing.assert_allclose(got, want, rtol=1e-14)


@pytest.mark.parametrize("name", MATERN)
def test_matches_sklearn_matern(name):
    X, _ = _data(0, 9, 3)
    ell = np.array([0.5, 1.3, 4.0])
    ours = ard_kernel(X, X[:4], 1.7, ell, kernel=name)
    ref = (ConstantKernel(1.7**2) * Matern(ell, nu=MATERN_NU[name]))(X, X[:4])
    np.testing.assert_allclose(ours, ref, rtol=1e-12)
    np.testing.assert_array_equal(np.diag(ard_kernel(X, X, 1.7, ell, kernel=name)), 1.7**2)


def test_kernel_names():
    assert KERNELS[0] == "se"
    with pytest.raises(ValueError, match=r"kernel must be one of 'se'.*got 'rbf'"):
        check_kernel("rbf")
    with pytest.raises(ValueError, match="kernel must be one of"):
        SlipBoundGP(kernel="matern72").fit([[0.0], [1.0]], [1.0, 2.0])


@pytest.mark.parametrize("name", MATERN)
@pytest.mark.parametrize("mean_constant", [0.0, 0.7])
def test_lml_gradient_matches_finite_differences(name, mean_constant):
    X, y = _data(1)
    theta = np.array([0.3, -0.2, 0.5, -3.0])
    _, grad = log_marginal_likelihood(theta, X, y, mean_constant, True, kernel=name)
    h = 1e-6
    fd = []
    for i in range(theta.size + 1):
        e = np.zeros(theta.size + 1)
        e[i] = h
        up = log_marginal_likelihood(theta + e[:-1], X, y, mean_constant + e[-1], kernel=name)
        dn = log_marginal_likelihood(theta - e[:-1], X, y, mean_constant - e[-1], kernel=name)
        fd.append((up - dn) / (2 * h))
    np.testing.assert_allclose(grad, fd, rtol=1e-6, atol=1e-7)


@pytest.mark.parametrize("name", MATERN)
def test_backend_objectives_match_reference(name):
    """numpy, scikit-learn's Matern and gpytorch's MaternKernel: same LML and gradient."""
    X, y = _data(2)
    theta = np.array([0.3, -0.2, 0.5, -3.0])
    space = SearchSpace.from_sigma_bounds((1e-2, 1e1), [(1e-2, 1e3)] * 2, (1e-4, 1e1))
    ref, ref_grad = log_marginal_likelihood(theta, X, y, eval_gradient=True, kernel=name)
    v_sk, g_sk = _sklearn.make_objective(X, y, space, False, kernel=name)(theta)
    v_gp, g_gp = _gpytorch.make_objective(X, y, False, kernel=name)(theta)
    assert v_sk == pytest.approx(-ref, rel=1e-12)
    np.testing.assert_allclose(g_sk, -ref_grad[:-1], rtol=1e-9, atol=1e-10)
    # gpytorch forms squared distances as |a|^2 + |b|^2 - 2ab: ~1e-8 on Matérn 1/2's diagonal
    assert v_gp == pytest.approx(-ref, rel=1e-6)
    np.testing.assert_allclose(g_gp, -ref_grad[:-1], rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize("name", KERNELS)
def test_kernel_terms_agree_across_implementations(name):
    X, _ = _data(3, 10, 2)
    t = np.array([0.2, -0.4, 0.3])
    W = np.random.default_rng(4).standard_normal((10, 10))
    W = W + W.T
    K0, c0 = kernel_terms(X, t, name)
    for terms in (_sklearn.kernel_terms, _gpytorch.kernel_terms):
        K1, c1 = terms(X, t, name)
        np.testing.assert_allclose(K1, K0, rtol=1e-7, atol=1e-7)
        np.testing.assert_allclose(c1(W), c0(W), rtol=1e-6, atol=1e-6)


@pytest.mark.parametrize("name", MATERN)
@pytest.mark.parametrize("mean", ["zero", "constant"])
def test_backends_fit_the_same_hyperparameters(name, mean):
    X, y = _data(5, 18, 2)
    y = y + 3.0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", HyperparameterBoundWarning)
        fits = {
            b: SlipBoundGP(backend=b, mean=mean, kernel=name, n_restarts=1).fit(X, y)
            for b in BACKENDS
        }
    g, s = fits["gpytorch"], fits["sklearn"]
    assert g.log_marginal_likelihood_ == pytest.approx(s.log_marginal_likelihood_, rel=1e-6)
    assert g.log_marginal_likelihood_ == pytest.approx(g.log_marginal_likelihood(), rel=1e-6)
    assert g.sigma_f_ == pytest.approx(s.sigma_f_, rel=0.02)
    np.testing.assert_allclose(g.length_scale_, s.length_scale_, rtol=0.02)
    assert g.sigma_n_ == pytest.approx(s.sigma_n_, rel=0.02)
    Xq = np.random.default_rng(6).uniform(-2.5, 2.5, (15, 2))
    for a, b in zip(g.predict(Xq, return_std=True), s.predict(Xq, return_std=True), strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-3)


@pytest.mark.filterwarnings("ignore::affordance.gp.HyperparameterBoundWarning")
@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("name", MATERN)
@pytest.mark.parametrize("d", [1, 2])
def test_fast_predictor_matches_predict(backend, name, d):
    X, y = _data(7, 16, d)
    gp = SlipBoundGP(backend=backend, mean="constant", kernel=name, n_restarts=1).fit(X, y)
    Xq = np.random.default_rng(8).uniform(-2.5, 2.5, (30, d))
    Xq[0] = X[3]  # a training point: distance 0 exactly
    for kind in ("latent", "observation"):
        m, s = gp.predict(Xq, return_std=True, kind=kind)
        mb, sb = gp.predictor_.predict_batch(Xq, kind=kind)
        np.testing.assert_allclose(mb, m, rtol=1e-10, atol=1e-10 * np.abs(m).max())
        np.testing.assert_allclose(sb, s, rtol=1e-10, atol=1e-10 * s.max())
        for i in range(0, 30, 6):
            mo, so = gp.predictor_.predict_one(float(Xq[i, 0]) if d == 1 else Xq[i], kind=kind)
            assert mo == pytest.approx(m[i], rel=1e-10)
            assert so == pytest.approx(s[i], rel=1e-10, abs=1e-10 * s.max())


@pytest.mark.filterwarnings("ignore::affordance.gp.HyperparameterBoundWarning")
@pytest.mark.parametrize("backend", BACKENDS)
def test_save_load_round_trips_the_kernel(tmp_path, backend):
    X, y = _data(9, 14, 2)
    gp = SlipBoundGP(backend=backend, kernel="matern32", n_restarts=1).fit(X, y)
    gp.save(tmp_path / "m.npz")
    back = SlipBoundGP.load(tmp_path / "m.npz")
    assert back.kernel == "matern32" and back.predictor_.kernel == "matern32"
    Xq = np.random.default_rng(1).uniform(-2.0, 2.0, (10, 2))
    for a, b in zip(
        gp.predict(Xq, return_std=True), back.predict(Xq, return_std=True), strict=True
    ):
        np.testing.assert_array_equal(a, b)


def _step(x):
    """A friction step of 30 % over ~1 mm at x = 0 (f_slip at mu 0.4 -> 0.52, f_n = 25 N)."""
    return 10.0 * (1.0 + 0.3 * 0.5 * (1.0 + np.tanh(x / 0.0005)))


@pytest.mark.parametrize("data_seed", [0, 1])
def test_matern_follows_a_step_that_se_calls_noise(data_seed):
    """20 poses over 100 mm, 0.1 N noise, a sensor floor of 0.08 N on sigma_n.

    SE explains the 3 N step as noise (sigma_n ~ 0.45 N, band off the truth beside the
    step); Matérn 1/2 keeps sigma_n at the floor and follows it; LOO says so too.
    """
    rng = np.random.default_rng(data_seed)
    x = np.linspace(-0.05, 0.05, 20)
    y = _step(x) + 0.1 * rng.standard_normal(x.size)
    xd = np.linspace(-0.05, 0.05, 401)
    fits = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", HyperparameterBoundWarning)  # sigma_n on the floor
        for name in ("se", "matern12"):
            fits[name] = SlipBoundGP(
                backend="sklearn", mean="constant", kernel=name, sigma_n_bounds=(0.08, 20.0)
            ).fit(x[:, None], y)
    se, m12 = fits["se"], fits["matern12"]
    assert se.sigma_n_ > 0.3  # 3x the true noise: the step called noise
    assert m12.sigma_n_ < 0.1
    cov = {}
    for name, gp in fits.items():
        mean, std = gp.predict(xd[:, None], return_std=True)
        cov[name] = coverage(_step(xd), mean, std, side="two_sided")
    assert cov["matern12"] >= 0.95
    assert cov["se"] < 0.9
    loo_se = se.loo().summary.log_predictive_density
    loo_m12 = m12.loo().summary.log_predictive_density
    assert loo_m12 > loo_se + 1.0
