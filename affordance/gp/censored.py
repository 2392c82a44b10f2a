"""Censored slip observations: a Tobit likelihood approximated by Expectation Propagation.

"No slip is information too" (issue 15): a sliding episode whose load reached
its maximum ``F_max`` without slip says ``f_slip(x) > F_max`` (right-censored,
a lower bound); an episode that slipped under the object's own weight says the
limit is below the load at that moment (left-censored, an upper bound). With
``y = f(x) + eps``, ``eps ~ N(0, sigma_n**2)`` as for exact points, a censored
point with bound ``b`` and sign ``s`` (+1: value > b, -1: value < b) has the
Tobit likelihood

.. math::

    p(\\text{censored} \\mid f) = \\Phi\\big(s\\,(f - b) / \\sigma_n\\big).

Expectation Propagation (GPML Sec. 3.6, Alg. 3.5; Groot & Lucas 2012,
"Gaussian process regression with censored data using expectation
propagation") replaces each censored likelihood by a Gaussian site
``N(f_i | mu~_i, v~_i)`` chosen so that the posterior marginal matches the
moments of the "tilted" distribution cavity x likelihood (GPML Eq. 3.58 with
the noise inside the probit). Exact points keep their Gaussian likelihood,
which is its own site. The approximate posterior is then *exactly* a GP
regression with pseudo-targets (``y_i`` at exact points, ``mu~_i`` at censored
ones) and per-point noise variances (``sigma_n**2``, ``v~_i``): prediction,
the fast predictor and save / load reuse the Gaussian machinery with a noise
vector. The approximate log marginal likelihood (GPML Eq. 3.65) is

.. math::

    \\log Z_{EP} = \\log N(\\tilde y \\mid c, K + \\operatorname{diag}\\tilde v)
        + \\sum_{i\\,\\text{cens.}} \\Big[\\log \\Phi(z_i)
        + \\tfrac12 \\log 2\\pi(v_{-i} + \\tilde v_i)
        + \\frac{(\\mu_{-i} - \\tilde\\mu_i)^2}{2 (v_{-i} + \\tilde v_i)}\\Big]

(``mu_-i``, ``v_-i``: the cavity), with no censored point the Gaussian log
marginal likelihood. At an EP fixed point its gradient with respect to the
kernel hyperparameters and the constant mean is that of the Gaussian term at
fixed sites (GPML Eq. 5.27); ``sigma_n`` adds the explicit derivative of each
``log Phi(z_i)`` at a fixed cavity (the cavity terms are stationary there).

Everything here works in the estimator's normalized units. EP is sequential
(one site after another, rank-one updates of the posterior over the censored
points, a fresh Cholesky factorization after each sweep) and deterministic: it
always starts from sites that carry no information.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.linalg import cho_solve, cholesky, solve_triangular
from scipy.special import log_ndtr

from affordance.gp._hyper import Optimum, SearchSpace, optimize_restarts
from affordance.gp.kernel import unpack_theta

__all__ = [
    "CENSORED_ABOVE",
    "CENSORED_BELOW",
    "EXACT",
    "EPResult",
    "check_censored",
    "log_z_gradient",
    "make_objective",
    "optimize",
    "run_ep",
    "tobit_site",
]

#: ``censored`` codes: an exact observation, "true value > y" (a lower bound, no slip
#: up to the largest load), "true value < y" (an upper bound, slipped under a smaller load).
EXACT, CENSORED_ABOVE, CENSORED_BELOW = 0, 1, -1
#: Smallest site precision (normalized units): a site that carries less information is
#: kept at this precision (variance 1e10 against a prior variance of at most 1e2).
TAU_MIN = 1e-10
#: EP stops when no posterior marginal mean or variance at a censored point moves by
#: more than this between sweeps (normalized units), or after MAX_SWEEPS sweeps.
EP_TOL = 1e-10
MAX_SWEEPS = 200
_LOG_2PI = np.log(2.0 * np.pi)


def check_censored(censored, n: int) -> np.ndarray | None:
    """Codes per point as an int array (n,), or None when every point is exact.

    ``censored``: None, or (n,) values in {0, +1, -1} (see :data:`EXACT`).

    >>> check_censored([0, 1, -1], 3)
    array([ 0,  1, -1])
    >>> check_censored([0, 0], 2) is None
    True
    """
    if censored is None:
        return None
    c = np.asarray(censored)
    if c.shape != (n,):
        raise ValueError(f"censored must have shape ({n},) to match y, got {c.shape}")
    if not np.all(np.isin(c, (EXACT, CENSORED_ABOVE, CENSORED_BELOW))):
        bad = c[~np.isin(c, (EXACT, CENSORED_ABOVE, CENSORED_BELOW))][0]
        raise ValueError(
            f"censored values must be 0 (exact), +1 (true value > y) or -1 "
            f"(true value < y), got {bad.item()!r}"
        )
    c = c.astype(int)
    if not c.any():
        return None
    if not (c == EXACT).any():
        raise ValueError("censored: at least one observation must be exact (0), got none")
    return c


def tobit_site(cav_mean, cav_var, bound, sign, noise_var):
    """Moment-matched site of the Tobit likelihood ``Phi(s (f - b) / sigma_n)``.

    Parameters
    ----------
    cav_mean, cav_var : arrays (m,)
        Cavity mean and variance of the latent ``f_i`` (normalized units).
    bound, sign : arrays (m,)
        ``b_i`` (normalized target units) and ``s_i`` in {+1, -1}.
    noise_var : float
        ``sigma_n**2`` (normalized).

    Returns
    -------
    log_z, tau, nu, z, ratio : arrays (m,)
        ``log Phi(z)`` (the tilted normalizer), the site's natural parameters
        ``tau = 1/v~``, ``nu = mu~/v~`` (``tau >= 0`` exactly: the likelihood is
        log-concave), ``z = s (mu_- - b) / sqrt(sigma_n**2 + v_-)`` and
        ``N(z) / Phi(z)``.

    Examples
    --------
    A bound far below the cavity carries no information (``tau`` ~ 0):

    >>> round(float(tobit_site(5.0, 1.0, -5.0, 1.0, 0.01)[1]), 12)
    0.0
    """
    m = np.asarray(cav_mean, dtype=float)
    v = np.asarray(cav_var, dtype=float)
    s = np.asarray(sign, dtype=float)
    denom = np.sqrt(noise_var + v)
    z = s * (m - np.asarray(bound, dtype=float)) / denom
    log_z = log_ndtr(z)
    ratio = np.exp(-0.5 * z * z - 0.5 * _LOG_2PI - log_z)
    p = np.clip(ratio * (z + ratio), 0.0, 1.0)  # in [0, 1] in exact arithmetic
    w = v / (noise_var + v)
    one_minus_q = noise_var / (noise_var + v) + w * (1.0 - p)  # 1 - q, q = p w, no cancellation
    mu_hat = m + s * v * ratio / denom  # tilted mean (GPML Eq. 3.58)
    tau = p * w / (v * one_minus_q)
    nu = (mu_hat - m * one_minus_q) / (v * one_minus_q)
    return log_z, tau, nu, z, ratio


@dataclass
class EPResult:
    """EP fixed point (normalized units): sites, cavities, the pseudo-GP and ``log Z_EP``."""

    site_mean: np.ndarray  # (m,) mu~ at the censored points
    site_var: np.ndarray  # (m,) v~ at the censored points
    cav_mean: np.ndarray  # (m,)
    cav_var: np.ndarray  # (m,)
    pseudo_y: np.ndarray  # (n,) y at exact points, mu~ at censored ones
    noise: np.ndarray  # (n,) sigma_n**2 at exact points, v~ at censored ones
    L: np.ndarray  # (n, n) Cholesky factor of K + diag(noise)
    alpha: np.ndarray  # (n,) (K + diag(noise))^-1 (pseudo_y - c)
    log_z: float
    z: np.ndarray  # (m,) Tobit z at the cavity
    ratio: np.ndarray  # (m,) N(z) / Phi(z)
    n_sweeps: int
    converged: bool


def _refresh(Kf, pseudo_y, noise, c, idx):
    """Fresh factorization; posterior mean (m,) and covariance (m, m) at the censored points."""
    L = cholesky(Kf + np.diag(noise), lower=True, check_finite=False)
    alpha = cho_solve((L, True), pseudo_y - c, check_finite=False)
    V = solve_triangular(L, Kf[:, idx], lower=True, check_finite=False)
    return L, alpha, c + Kf[idx] @ alpha, Kf[np.ix_(idx, idx)] - V.T @ V


def _cavity(Sigma_diag, mu, tau, nu):
    tau_cav = np.maximum(1.0 / Sigma_diag - tau, TAU_MIN)
    return (mu / Sigma_diag - nu) / tau_cav, 1.0 / tau_cav


def _sweep(mu, Sigma, tau, nu, bound, sign, noise_var) -> None:
    """One sequential EP sweep over the censored sites, in place (GPML Alg. 3.5)."""
    for k in range(tau.size):
        cm, cv = _cavity(Sigma[k, k], mu[k], tau[k], nu[k])
        _, t_new, n_new, _, _ = tobit_site(cm, cv, bound[k], sign[k], noise_var)
        if t_new < TAU_MIN:  # no information: a flat site centred on the cavity
            t_new, n_new = TAU_MIN, TAU_MIN * cm
        dtau, dnu = t_new - tau[k], n_new - nu[k]
        s_k = Sigma[:, k].copy()
        denom = 1.0 + dtau * Sigma[k, k]
        Sigma -= (dtau / denom) * np.outer(s_k, s_k)
        mu += ((dnu - dtau * mu[k]) / denom) * s_k
        tau[k], nu[k] = t_new, n_new


def run_ep(Kf, y, noise_var: float, censored, mean_constant: float = 0.0) -> EPResult:
    """EP for a GP with Gaussian exact points and Tobit censored points (normalized units).

    Parameters
    ----------
    Kf : (n, n) prior covariance (no noise).
    y : (n,) targets; at a censored point the bound ``b``.
    noise_var : ``sigma_n**2``.
    censored : (n,) codes (see :data:`EXACT`), at least one nonzero.
    mean_constant : prior mean ``c``.

    Raises ``numpy.linalg.LinAlgError`` when ``K + diag(noise)`` is not positive definite.
    """
    y = np.asarray(y, dtype=float)
    idx = np.flatnonzero(censored)
    sign, bound = np.asarray(censored, dtype=float)[idx], y[idx]
    tau = np.full(idx.size, TAU_MIN)
    nu = TAU_MIN * bound  # flat sites
    pseudo_y, noise = y.copy(), np.full(y.size, float(noise_var))
    converged, sweeps = False, 0
    mu_prev = var_prev = None
    while True:
        noise[idx], pseudo_y[idx] = 1.0 / tau, nu / tau
        L, alpha, mu, Sigma = _refresh(Kf, pseudo_y, noise, mean_constant, idx)
        var = np.diag(Sigma).copy()
        if mu_prev is not None:
            change = max(np.max(np.abs(mu - mu_prev)), np.max(np.abs(var - var_prev)))
            converged = bool(change <= EP_TOL)
        if converged or sweeps >= MAX_SWEEPS:
            break
        mu_prev, var_prev = mu.copy(), var
        _sweep(mu, Sigma, tau, nu, bound, sign, noise_var)
        sweeps += 1
    cav_mean, cav_var = _cavity(var, mu, tau, nu)
    log_phi, _, _, z, ratio = tobit_site(cav_mean, cav_var, bound, sign, noise_var)
    r = pseudo_y - mean_constant
    log_z = -0.5 * r @ alpha - np.log(np.diag(L)).sum() - 0.5 * y.size * _LOG_2PI
    tot = cav_var + noise[idx]
    log_z += np.sum(
        log_phi + 0.5 * (_LOG_2PI + np.log(tot)) + (cav_mean - pseudo_y[idx]) ** 2 / (2 * tot)
    )
    return EPResult(
        site_mean=pseudo_y[idx].copy(),
        site_var=noise[idx].copy(),
        cav_mean=cav_mean,
        cav_var=cav_var,
        pseudo_y=pseudo_y,
        noise=noise,
        L=L,
        alpha=alpha,
        log_z=float(log_z),
        z=z,
        ratio=ratio,
        n_sweeps=sweeps,
        converged=converged,
    )


def log_z_gradient(ep: EPResult, contract, noise_var: float, censored) -> np.ndarray:
    """Gradient of ``log Z_EP`` w.r.t. ``[log sigma_f**2, log l_1..l_N, log sigma_n**2, c]``.

    ``contract(W) -> [sum_ij W_ij dK_ij/dtheta_k]`` over the kernel entries (a
    backend's ``kernel_terms``). At the EP fixed point (see the module docstring).
    """
    n = ep.alpha.size
    Kinv = cho_solve((ep.L, True), np.eye(n), check_finite=False)
    W = np.outer(ep.alpha, ep.alpha) - Kinv
    g_kernel = 0.5 * np.asarray(contract(W), dtype=float)
    exact = np.asarray(censored) == EXACT
    cav_var = ep.cav_var
    g_noise = 0.5 * noise_var * np.sum(np.diag(W)[exact])
    g_noise += np.sum(-0.5 * ep.z * ep.ratio * noise_var / (noise_var + cav_var))
    return np.concatenate([g_kernel, [g_noise, ep.alpha.sum()]])


def make_objective(
    Zn, yn, censored, kernel_terms: Callable, constant_mean: bool
) -> Callable[[np.ndarray], tuple[float, np.ndarray]]:
    """``theta -> (-log Z_EP, -grad)`` for L-BFGS-B (``theta`` with a trailing ``c`` if any).

    ``kernel_terms(Zn, theta_kernel) -> (K_f, contract)`` comes from a backend (or
    :func:`affordance.gp.kernel.kernel_terms`): the EP itself is shared numpy code.
    """
    Zn = np.asarray(Zn, dtype=float)
    yn = np.asarray(yn, dtype=float)

    def fun(x):
        x = np.asarray(x, dtype=float)
        theta = x[:-1] if constant_mean else x
        c = float(x[-1]) if constant_mean else 0.0
        sn2 = unpack_theta(theta)[2] ** 2
        try:
            Kf, contract = kernel_terms(Zn, theta[:-1])
            ep = run_ep(Kf, yn, sn2, censored, c)
        except np.linalg.LinAlgError:
            return np.inf, np.zeros(x.size)
        if not np.isfinite(ep.log_z):
            return np.inf, np.zeros(x.size)
        grad = log_z_gradient(ep, contract, sn2, censored)
        return -ep.log_z, -(grad if constant_mean else grad[:-1])

    return fun


def optimize(Zn, yn, censored, starts, space: SearchSpace, constant_mean: bool, kernel_terms):
    """ML-II on ``log Z_EP`` from the shared starts; returns ``(Optimum, theta, c)``.

    The constant mean is optimized jointly (starting at 0, the normalized mean):
    with censored points it cannot be profiled out in closed form.
    """
    fun = make_objective(Zn, yn, censored, kernel_terms, constant_mean)
    best: Optimum = optimize_restarts(fun, starts, space, n_unbounded=int(constant_mean))
    theta = best.theta[: space.lower.size]
    c = float(best.theta[-1]) if constant_mean else 0.0
    return best, theta, c


def state_arrays(gp) -> dict[str, np.ndarray]:
    """The arrays that save a censored fit (codes, normalized sites, EP status); {} without.

    Used by :mod:`affordance.gp.io`: a loaded model rebuilds its pseudo-GP from these
    sites without rerunning EP, so its predictions are identical.
    """
    sites = getattr(gp, "_sites_n", None)
    if sites is None:
        return {}
    return {
        "censored": np.asarray(gp._censored, dtype=np.int64),
        "site_mean_n": np.asarray(sites[1], dtype=float),
        "site_var_n": np.asarray(sites[2], dtype=float),
        "ep_converged": np.asarray(int(bool(gp.ep_converged_)), dtype=np.int64),
    }


def restore_state(gp, arrays, prefix: str = "") -> None:
    """Set a loaded model's censoring state from :func:`state_arrays`' entries (validated)."""
    n = gp.y_train_.size
    gp._censored, gp._sites_n, gp.ep_converged_ = None, None, True
    gp.censored_ = np.zeros(n, int)
    if prefix + "censored" not in arrays:
        return
    codes = check_censored(np.asarray(arrays[prefix + "censored"]), n)
    if codes is None:
        raise ValueError("saved censored codes are all 0, but EP sites were saved")
    idx = np.flatnonzero(codes)
    mean = np.asarray(arrays[prefix + "site_mean_n"], dtype=float)
    var = np.asarray(arrays[prefix + "site_var_n"], dtype=float)
    if mean.shape != idx.shape or var.shape != idx.shape:
        raise ValueError(
            f"saved EP sites must have shape {idx.shape} (one per censored point), "
            f"got {mean.shape} and {var.shape}"
        )
    if not (np.isfinite(mean).all() and np.isfinite(var).all() and (var > 0).all()):
        raise ValueError("saved EP sites must be finite with positive variances")
    gp._censored, gp.censored_ = codes, codes
    gp._sites_n = (idx, mean, var)
    gp.ep_converged_ = bool(arrays[prefix + "ep_converged"])
