"""Reference math of affordance.gp.kernel against scikit-learn and finite differences."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel

from affordance.gp import _gpytorch, _sklearn
from affordance.gp._hyper import SearchSpace
from affordance.gp.kernel import (
    cholesky_with_jitter,
    log_marginal_likelihood,
    pack_theta,
    profile_mean_constant,
    se_ard_kernel,
    unpack_theta,
)


def _data(rng, n=12, d=2):
    X = rng.uniform(-2.0, 2.0, (n, d))
    y = np.sin(X[:, 0]) + 0.3 * X[:, -1] + 0.1 * rng.standard_normal(n)
    return X, y


def _space(d):
    return SearchSpace.from_sigma_bounds((1e-2, 1e1), [(1e-2, 1e3)] * d, (1e-4, 1e1))


def test_se_ard_kernel_matches_sklearn(rng):
    X, _ = _data(rng, 9, 3)
    ell = np.array([0.5, 1.3, 4.0])
    ours = se_ard_kernel(X, X[:4], 1.7, ell)
    ref = (ConstantKernel(1.7**2) * RBF(ell))(X, X[:4])
    np.testing.assert_allclose(ours, ref, rtol=1e-13)
    np.testing.assert_array_equal(np.diag(se_ard_kernel(X, X, 1.7, ell)), 1.7**2)


def test_pack_unpack_round_trip():
    sf, ell, sn = unpack_theta(pack_theta(2.5, [0.1, 7.0], 0.03))
    assert sf == pytest.approx(2.5) and sn == pytest.approx(0.03)
    np.testing.assert_allclose(ell, [0.1, 7.0])


@pytest.mark.parametrize("d", [1, 3])
def test_lml_matches_sklearn(rng, d):
    X, y = _data(rng, 15, d)
    theta = pack_theta(0.8, np.linspace(0.5, 2.0, d), 0.2)
    kernel = ConstantKernel(0.8**2) * RBF(np.linspace(0.5, 2.0, d)) + WhiteKernel(0.04)
    gpr = GaussianProcessRegressor(kernel, alpha=0.0, optimizer=None).fit(X, y)
    assert log_marginal_likelihood(theta, X, y) == pytest.approx(
        gpr.log_marginal_likelihood(gpr.kernel_.theta), rel=1e-12
    )


@pytest.mark.parametrize("mean_constant", [0.0, 0.7])
def test_lml_gradient_matches_finite_differences(rng, mean_constant):
    X, y = _data(rng)
    theta = np.array([0.3, -0.2, 0.5, -3.0])
    _, grad = log_marginal_likelihood(theta, X, y, mean_constant, eval_gradient=True)
    h = 1e-6
    fd = []
    for i in range(theta.size + 1):
        e = np.zeros(theta.size + 1)
        e[i] = h
        up = log_marginal_likelihood(theta + e[:-1], X, y, mean_constant + e[-1])
        dn = log_marginal_likelihood(theta - e[:-1], X, y, mean_constant - e[-1])
        fd.append((up - dn) / (2 * h))
    np.testing.assert_allclose(grad, fd, rtol=1e-6, atol=1e-7)


@pytest.mark.parametrize("constant_mean", [False, True])
def test_backend_objectives_match_reference(rng, constant_mean):
    """gpytorch's autograd, scikit-learn's analytic gradient and numpy agree."""
    X, y = _data(rng)
    theta = np.array([0.3, -0.2, 0.5, -3.0])
    f_sk = _sklearn.make_objective(X, y, _space(2), constant_mean)
    f_gp = _gpytorch.make_objective(X, y, constant_mean)
    if constant_mean:
        # scikit-learn profiles the constant out; gpytorch takes it as a parameter
        L, _ = cholesky_with_jitter(
            se_ard_kernel(X, X, *unpack_theta(theta)[:2]) + np.exp(theta[-1]) * np.eye(12)
        )
        c = profile_mean_constant(L, y)
        ref, ref_grad = log_marginal_likelihood(theta, X, y, c, eval_gradient=True)
        assert ref_grad[-1] == pytest.approx(0.0, abs=1e-10)  # c* is stationary in c
        v_gp, g_gp = f_gp(np.append(theta, c))
        np.testing.assert_allclose(g_gp, -ref_grad, rtol=1e-9, atol=1e-10)
    else:
        ref, ref_grad = log_marginal_likelihood(theta, X, y, eval_gradient=True)
        v_gp, g_gp = f_gp(theta)
        np.testing.assert_allclose(g_gp, -ref_grad[:-1], rtol=1e-9, atol=1e-10)
    v_sk, g_sk = f_sk(theta)
    assert v_sk == pytest.approx(-ref, rel=1e-12)
    assert v_gp == pytest.approx(-ref, rel=1e-10)
    np.testing.assert_allclose(g_sk, -ref_grad[:-1], rtol=1e-9, atol=1e-10)


def test_gpytorch_gradient_matches_finite_differences(rng):
    X, y = _data(rng, 10, 1)
    fun = _gpytorch.make_objective(X, y, constant_mean=True)
    x0 = np.array([0.1, 0.2, -2.5, 0.3])
    _, grad = fun(x0)
    h = 1e-6
    fd = [(fun(x0 + h * e)[0] - fun(x0 - h * e)[0]) / (2 * h) for e in np.eye(4)]
    np.testing.assert_allclose(grad, fd, rtol=1e-6, atol=1e-7)


def test_cholesky_jitter_escalates_on_singular_matrix():
    K = np.ones((4, 4))  # rank 1
    L, jitter = cholesky_with_jitter(K)
    assert jitter > 0.0
    np.testing.assert_allclose(L @ L.T, K + jitter * np.eye(4), atol=1e-12)
    with pytest.raises(np.linalg.LinAlgError, match="not positive definite"):
        cholesky_with_jitter(-np.eye(3))


def test_lml_not_positive_definite_is_minus_inf():
    theta = pack_theta(1.0, [1.0], 1e-300)
    value, grad = log_marginal_likelihood(theta, np.zeros((3, 1)), np.ones(3), eval_gradient=True)
    assert value == -np.inf and not grad.any()
