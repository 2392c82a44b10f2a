"""Censored observations (Tobit likelihood by EP): exact posterior by quadrature, log Z and its
gradient, backends, the information a censored point carries, save / load, fast path, LOO."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from scipy.special import log_ndtr

from affordance.gp import SlipBoundGP
from affordance.gp.censored import check_censored, make_objective, run_ep
from affordance.gp.kernel import kernel_terms, se_ard_kernel

SF, ELL, SN = 1.3, 0.4, 0.15
X3 = np.array([[0.0], [0.5], [1.0]])
Y3 = np.array([1.0, 2.5, 1.5])
XQ = np.array([[0.25], [0.5], [0.8], [2.0]])


def _exact_posterior(X, y, cens, xq):
    """Mean and std of f(xq) under the exact posterior (zero prior mean), by quadrature.

    Conditioned on the exact points the censored latents g and f(xq) are jointly Gaussian;
    the Tobit factors Phi(s (g - b) / sigma_n) reweight g on a grid (1-D or 2-D), and f(xq)
    follows from g linearly.
    """
    Xa = np.vstack([X, xq])
    K = se_ard_kernel(Xa, Xa, SF, ELL)
    iE, iC = np.flatnonzero(cens == 0), np.flatnonzero(cens != 0)
    iQ = len(y) + np.arange(len(xq))
    rest = np.r_[iC, iQ]
    A = np.linalg.solve(K[np.ix_(iE, iE)] + SN**2 * np.eye(iE.size), K[np.ix_(iE, rest)])
    mean = A.T @ y[iE]
    cov = K[np.ix_(rest, rest)] - K[np.ix_(rest, iE)] @ A
    m = iC.size
    mg, Sgg, Sqg = mean[:m], cov[:m, :m], cov[m:, :m]
    sd = np.sqrt(np.diag(Sgg))
    axes = [
        np.linspace(mg[i] - 10 * sd[i], mg[i] + 10 * sd[i], 4001 if m == 1 else 1201)
        for i in range(m)
    ]
    G = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, m)
    d = G - mg
    logw = -0.5 * np.einsum("ij,jk,ik->i", d, np.linalg.inv(Sgg), d)
    for k, i in enumerate(iC):
        logw += log_ndtr(cens[i] * (G[:, k] - y[i]) / SN)
    w = np.exp(logw - logw.max())
    log_evidence_g = np.log(w.sum()) + logw.max()
    w /= w.sum()
    Eg = w @ G
    Cg = (G - Eg).T @ ((G - Eg) * w[:, None])
    B = Sqg @ np.linalg.inv(Sgg)
    f_mean = mean[m:] + B @ (Eg - mg)
    f_cov = cov[m:, m:] - B @ Sqg.T + B @ Cg @ B.T
    return f_mean, np.sqrt(np.diag(f_cov)), log_evidence_g, (axes, Sgg)


def _at_fixed(cens, backend="sklearn", y=Y3):
    return SlipBoundGP.from_hyperparameters(
        X3, y, sigma_f=SF, length_scale=ELL, sigma_n=SN, censored=cens, backend=backend
    )


@pytest.mark.parametrize("cens", [[0, 1, 0], [0, -1, 0], [1, 0, 0]])
def test_one_censored_point_is_exact(cens):
    """One non-Gaussian site: EP's moments are the exact posterior's (quadrature to 1e-9)."""
    cens = np.array(cens)
    gp = _at_fixed(cens)
    m, s = gp.predict(XQ, return_std=True)
    me, se, _, _ = _exact_posterior(X3, Y3, cens, XQ)
    np.testing.assert_allclose(m, me, atol=1e-9)
    np.testing.assert_allclose(s, se, atol=1e-9)
    # log Z: log N(y_E | 0, K_EE + sn^2 I) + log Phi(s (m_g - b) / sqrt(sn^2 + S_gg)), exact
    iE, i = np.flatnonzero(cens == 0), int(np.flatnonzero(cens)[0])
    K = se_ard_kernel(X3, X3, SF, ELL)
    Ky = K[np.ix_(iE, iE)] + SN**2 * np.eye(iE.size)
    a = np.linalg.solve(Ky, K[iE, i])
    mg, vg = a @ Y3[iE], K[i, i] - K[i, iE] @ a
    log_n = -0.5 * Y3[iE] @ np.linalg.solve(Ky, Y3[iE]) - 0.5 * np.linalg.slogdet(2 * np.pi * Ky)[1]
    log_z = log_n + log_ndtr(cens[i] * (mg - Y3[i]) / np.sqrt(SN**2 + vg))
    assert gp.log_marginal_likelihood_ == pytest.approx(log_z, abs=1e-10)


@pytest.mark.parametrize("cens", [[0, 1, 1], [1, 0, -1]])
def test_two_censored_points_close_to_the_exact_posterior(cens):
    cens = np.array(cens)
    gp = _at_fixed(cens)
    assert gp.ep_converged_
    m, s = gp.predict(XQ, return_std=True)
    me, se, _, _ = _exact_posterior(X3, Y3, cens, XQ)
    # EP's approximation error: measured 5e-4 (mean) and 3e-3 (std) at SF = 1.3
    np.testing.assert_allclose(m, me, atol=0.005 * SF)
    np.testing.assert_allclose(s, se, rtol=0.02)


@pytest.mark.parametrize("kernel", ["se", "matern32"])
@pytest.mark.parametrize("constant", [False, True])
def test_log_z_gradient_matches_finite_differences(kernel, constant):
    rng = np.random.default_rng(0)
    X = rng.uniform(0.0, 3.0, (12, 2))
    y = np.sin(X[:, 0]) + 0.2 * X[:, 1] + 0.05 * rng.standard_normal(12)
    cens = np.zeros(12, int)
    cens[[1, 4, 7]] = [1, -1, 1]
    y[[1, 4, 7]] += [-0.3, 0.2, 0.4]  # bounds on either side of the values
    fun = make_objective(X, y, cens, lambda Z, t: kernel_terms(Z, t, kernel), constant)
    x0 = np.array([0.2, -0.3, 0.4, -3.0] + ([0.1] if constant else []))
    _, grad = fun(x0)
    h = 1e-5
    fd = [(fun(x0 + h * e)[0] - fun(x0 - h * e)[0]) / (2 * h) for e in np.eye(x0.size)]
    np.testing.assert_allclose(grad, fd, rtol=1e-5, atol=1e-6)


def test_without_censored_points_the_fit_is_unchanged():
    rng = np.random.default_rng(1)
    X = rng.uniform(0.0, 3.0, (14, 1))
    y = 5.0 + np.sin(X[:, 0]) + 0.1 * rng.standard_normal(14)
    a = SlipBoundGP(backend="sklearn", mean="constant").fit(X, y)
    b = SlipBoundGP(backend="sklearn", mean="constant").fit(X, y, censored=np.zeros(14))
    assert a.sigma_n_ == b.sigma_n_ and a.log_marginal_likelihood_ == b.log_marginal_likelihood_
    np.testing.assert_array_equal(
        a.predict(X, return_std=True)[1], b.predict(X, return_std=True)[1]
    )
    assert not hasattr(b, "site_mean_") and not b.censored_.any()


def _rubber_patch(seed):
    """20 poses; a high-friction patch (20 N at its centre) where the 15 N load ran out."""
    rng = np.random.default_rng(seed)
    x = np.linspace(-0.05, 0.05, 20)
    y = 10.0 + 10.0 * np.exp(-0.5 * (x / 0.012) ** 2) + 0.1 * rng.standard_normal(20)
    cens = np.where(y > 15.0, 1, 0)
    return x[:, None], np.where(cens == 1, 15.0, y), cens


@pytest.mark.parametrize("backend", ["sklearn", "gpytorch"])
def test_no_slip_bounds_push_the_posterior_above_the_largest_load(backend):
    X, y, cens = _rubber_patch(1)
    assert cens.sum() == 6
    gp = SlipBoundGP(backend=backend, mean="constant").fit(X, y, censored=cens)
    exact = cens == 0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the dropped fit's sigma_n sits on its bound
        dropped = SlipBoundGP(backend=backend, mean="constant").fit(X[exact], y[exact])
    Xc = X[cens == 1]
    m, s = gp.predict(Xc, return_std=True)
    md, sd = dropped.predict(Xc, return_std=True)
    assert np.all(m > 15.0)  # every censored pose: above the largest load, as observed
    assert np.all(m - 2 * s > 14.5)  # and the latent 2-sigma bound nearly respects it
    # the bounds are information: higher and narrower than without them (where, with
    # the sklearn backend, ML-II lands in an optimum that dips to 12 N inside the patch)
    assert np.all(m > md) and np.all(s < sd)
    assert np.all(gp.site_var_ > 0) and gp.site_mean_.shape == (6,)


def test_backends_agree_on_a_censored_fit():
    X, y, cens = _rubber_patch(2)
    g = SlipBoundGP(backend="gpytorch", mean="constant").fit(X, y, censored=cens)
    s = SlipBoundGP(backend="sklearn", mean="constant").fit(X, y, censored=cens)
    assert g.log_marginal_likelihood_ == pytest.approx(s.log_marginal_likelihood_, rel=1e-6)
    assert g.sigma_f_ == pytest.approx(s.sigma_f_, rel=0.02)
    assert g.sigma_n_ == pytest.approx(s.sigma_n_, rel=0.02)
    np.testing.assert_allclose(g.length_scale_, s.length_scale_, rtol=0.02)
    Xq = np.linspace(-0.06, 0.06, 25)[:, None]
    for a, b in zip(g.predict(Xq, return_std=True), s.predict(Xq, return_std=True), strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-3)
    assert g.log_marginal_likelihood() == pytest.approx(g.log_marginal_likelihood_, rel=1e-8)


def test_upper_bounds_mirror_lower_bounds():
    """Negating targets and censoring signs negates the posterior mean, keeps the std."""
    X, y, cens = _rubber_patch(0)
    up = SlipBoundGP(backend="sklearn", mean="constant").fit(X, y, censored=cens)
    down = SlipBoundGP(backend="sklearn", mean="constant").fit(X, -y, censored=-cens)
    Xq = np.linspace(-0.05, 0.05, 11)[:, None]
    (mu, su), (md, sd) = up.predict(Xq, return_std=True), down.predict(Xq, return_std=True)
    np.testing.assert_allclose(md, -mu, rtol=1e-5)
    np.testing.assert_allclose(sd, su, rtol=1e-4)


@pytest.mark.filterwarnings("ignore::affordance.gp.HyperparameterBoundWarning")
@pytest.mark.parametrize("backend", ["sklearn", "gpytorch"])
def test_save_load_and_fast_path(tmp_path, backend):
    X, y, cens = _rubber_patch(1)
    gp = SlipBoundGP(backend=backend, mean="constant", kernel="matern32").fit(X, y, censored=cens)
    Xq = np.linspace(-0.06, 0.06, 31)[:, None]
    for kind in ("latent", "observation"):
        m, s = gp.predict(Xq, return_std=True, kind=kind)
        mb, sb = gp.predictor_.predict_batch(Xq, kind=kind)
        np.testing.assert_allclose(mb, m, rtol=1e-10)
        np.testing.assert_allclose(sb, s, rtol=1e-10)
        assert gp.predictor_.predict_one(0.01, kind=kind)[0] == pytest.approx(
            gp.predict([[0.01]], kind=kind)[0], rel=1e-10
        )
    gp.save(tmp_path / "f.npz")
    back = SlipBoundGP.load(tmp_path / "f.npz")
    np.testing.assert_array_equal(back.censored_, cens)
    np.testing.assert_array_equal(back.site_mean_, gp.site_mean_)
    for a, b in zip(
        gp.predict(Xq, return_std=True), back.predict(Xq, return_std=True), strict=True
    ):
        np.testing.assert_array_equal(a, b)
    assert back.log_marginal_likelihood() == pytest.approx(gp.log_marginal_likelihood_, rel=1e-8)


def test_loo_with_censored_points():
    """Exact points: the pseudo-GP without point i (sites fixed); censored: the EP cavity."""
    X, y, cens = _rubber_patch(1)
    gp = SlipBoundGP(backend="sklearn", mean="constant").fit(X, y, censored=cens)
    res = gp.loo()
    _, yp, noise, _ = gp._factor
    sf, sn = gp.sigma_f_ / gp._y_scale, gp.sigma_n_ / gp._y_scale
    Zn = (X - gp._z_offset) / gp._z_scale
    K = se_ard_kernel(Zn, Zn, sf, gp.length_scale_ / gp._z_scale)
    idx = np.flatnonzero(cens)
    ep = run_ep(K, (y - gp._y_offset) / gp._y_scale, sn**2, cens, gp._c)
    for i in range(y.size):
        keep = np.arange(y.size) != i
        Ky = K[np.ix_(keep, keep)] + np.diag(noise[keep])
        k = K[keep, i]
        mu = gp._c + k @ np.linalg.solve(Ky, yp[keep] - gp._c)
        var = sf**2 - k @ np.linalg.solve(Ky, k) + sn**2
        assert res.mean[i] == pytest.approx(gp._y_offset + gp._y_scale * mu, rel=1e-9)
        assert res.std[i] == pytest.approx(gp._y_scale * np.sqrt(var), rel=1e-7)
    np.testing.assert_allclose(res.mean[idx], gp._y_offset + gp._y_scale * ep.cav_mean, rtol=1e-9)
    assert res.summary.n == int((cens == 0).sum())
    assert np.all(res.log_predictive[idx] <= 0.0)  # log-probabilities of the bounds


def test_censored_input_errors():
    assert check_censored(None, 3) is None
    with pytest.raises(ValueError, match=r"censored must have shape \(3,\)"):
        check_censored([0, 1], 3)
    with pytest.raises(ValueError, match="got 2"):
        check_censored([0, 2, 0], 3)
    with pytest.raises(ValueError, match="at least one observation must be exact"):
        SlipBoundGP(backend="sklearn").fit(X3, Y3, censored=[1, 1, -1])
