"""scikit-learn backend: ``GaussianProcessRegressor(ConstantKernel * RBF + WhiteKernel)``.

(``Matern(nu)`` in place of ``RBF`` for the Matérn kernels: scikit-learn's own
implementation and analytic gradients, a second one beside
:mod:`affordance.gp.matern`.)

Everything here works in the estimator's normalized units. To optimize the
*same* objective as the gpytorch backend:

* ``normalize_y=False`` always. scikit-learn's ``normalize_y=True`` would
  subtract the sample mean and divide by the sample standard deviation, which
  is neither the paper's zero-mean prior nor an ML-II constant mean; the
  estimator scales the targets itself (scale only for a zero mean).
* ``alpha=0``: no extra diagonal beyond the ``WhiteKernel`` noise (gpytorch
  adds none either; a failed Cholesky returns ``-inf`` and L-BFGS-B backs off).
* A constant mean is profiled out: at each ``theta`` the likelihood is
  evaluated at the generalized-least-squares constant ``c*(theta)``. The
  maximum over ``theta`` of the profiled likelihood is the joint ML-II
  maximum over ``(theta, c)`` that gpytorch's learnable ``ConstantMean``
  reaches, and by the envelope theorem its gradient is the plain gradient at
  ``c*``, so scikit-learn's own likelihood code does the work.
* Restarts: the shared starting points are run by a ``optimizer`` callable
  inside one ``fit`` (``n_restarts_optimizer=0``).

Predictions use a second regressor with the noise moved from the kernel to
``alpha`` (plus any jitter), so that ``predict(return_std=True)`` is the
*latent* standard deviation: with a ``WhiteKernel`` inside the kernel,
scikit-learn's std includes the noise (scikit-learn issue #22945).
"""

from __future__ import annotations

import warnings

import numpy as np
from scipy.linalg import cholesky
from sklearn.exceptions import ConvergenceWarning
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, ConstantKernel, Matern, WhiteKernel

from affordance.gp._hyper import Optimum, SearchSpace, optimize_restarts
from affordance.gp.kernel import check_kernel, cholesky_with_jitter, profile_mean_constant
from affordance.gp.matern import MATERN_NU

__all__ = ["Posterior", "kernel_terms", "make_kernel", "make_objective", "optimize"]


def _base_kernel(length_scale, bounds, kernel: str):
    """scikit-learn's ``RBF`` or ``Matern(nu)`` with the given length scales and bounds."""
    if check_kernel(kernel) == "se":
        return RBF(length_scale, bounds)
    return Matern(length_scale, bounds, nu=MATERN_NU[kernel])


class _ProfiledMeanGPR(GaussianProcessRegressor):
    """GPR whose likelihood is maximized over a constant mean (profiled, see module doc)."""

    def log_marginal_likelihood(self, theta=None, eval_gradient=False, clone_kernel=True):
        if theta is None:
            return super().log_marginal_likelihood(theta, eval_gradient, clone_kernel)
        K = self.kernel_.clone_with_theta(theta)(self.X_train_)
        K[np.diag_indices_from(K)] += self.alpha
        try:
            L = cholesky(K, lower=True, check_finite=False)
        except np.linalg.LinAlgError:
            return (-np.inf, np.zeros_like(theta)) if eval_gradient else -np.inf
        y_raw = self.y_train_
        self.y_train_ = y_raw - profile_mean_constant(L, y_raw)
        try:
            return super().log_marginal_likelihood(theta, eval_gradient, clone_kernel)
        finally:
            self.y_train_ = y_raw


def make_kernel(theta, space: SearchSpace, kernel: str = "se"):
    """``ConstantKernel(sigma_f^2) * RBF(l) + WhiteKernel(sigma_n^2)`` at ``theta`` in ``space``.

    ``RBF`` is ``Matern(l, nu)`` for a Matérn ``kernel``.
    """
    t = np.asarray(theta, dtype=float)
    lo, hi = np.exp(space.lower), np.exp(space.upper)
    return ConstantKernel(np.exp(t[0]), (lo[0], hi[0])) * _base_kernel(
        np.exp(t[1:-1]), np.column_stack([lo[1:-1], hi[1:-1]]), kernel
    ) + WhiteKernel(np.exp(t[-1]), (lo[-1], hi[-1]))


def kernel_terms(Xn, theta_kernel, kernel: str = "se"):
    """``K_f`` (n, n) and ``contract(W) -> [sum_ij W_ij dK_ij/dtheta_k]_k`` by scikit-learn.

    ``theta_kernel = [log sigma_f**2, log l_1..l_N]`` (no noise entry); used by the
    censored-data likelihood (:mod:`affordance.gp.censored`), which needs only the kernel.
    """
    t = np.asarray(theta_kernel, dtype=float)
    free = ConstantKernel(np.exp(t[0]), (1e-300, 1e300)) * _base_kernel(
        np.exp(t[1:]), (1e-300, 1e300), kernel
    )
    Kf, dK = free(np.asarray(Xn, dtype=float), eval_gradient=True)

    def contract(W):
        return np.einsum("ij,ijk->k", np.asarray(W, dtype=float), dK)

    return Kf, contract


def _regressor(Xn, yn, theta, space, constant_mean: bool, optimizer, kernel: str = "se"):
    cls = _ProfiledMeanGPR if constant_mean else GaussianProcessRegressor
    gpr = cls(
        kernel=make_kernel(theta, space, kernel),
        alpha=0.0,
        optimizer=optimizer,
        n_restarts_optimizer=0,
        normalize_y=False,
        copy_X_train=True,
    )
    return gpr


def make_objective(Xn, yn, space: SearchSpace, constant_mean: bool, kernel: str = "se"):
    """``theta -> (-lml, -grad)`` evaluated by scikit-learn (normalized units)."""
    theta0 = space.starts(0, 0)[0]
    gpr = _regressor(Xn, yn, theta0, space, constant_mean, optimizer=None, kernel=kernel)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        gpr.fit(Xn, yn)

    def fun(theta):
        lml, grad = gpr.log_marginal_likelihood(np.asarray(theta), eval_gradient=True)
        return -float(lml), -np.asarray(grad, dtype=float)

    return fun


def optimize(Xn, yn, starts, space: SearchSpace, constant_mean: bool, kernel: str = "se"):
    """ML-II with scikit-learn; returns ``(Optimum, theta, mean_constant)`` (normalized)."""
    record: dict[str, Optimum] = {}

    def optimizer(obj_func, initial_theta, bounds):
        best = optimize_restarts(obj_func, starts, space)
        record["best"] = best
        return best.theta, best.neg_lml

    gpr = _regressor(Xn, yn, starts[0], space, constant_mean, optimizer=optimizer, kernel=kernel)
    with warnings.catch_warnings():
        # bound and convergence warnings are raised by the estimator, in original units
        warnings.simplefilter("ignore", ConvergenceWarning)
        try:
            gpr.fit(Xn, yn)
        except np.linalg.LinAlgError:
            # the optimum was found; only scikit-learn's final jitter-free Cholesky failed
            if "best" not in record:
                raise
    best = record["best"]
    theta = np.asarray(best.theta, dtype=float)
    c = 0.0
    if constant_mean:
        K = make_kernel(theta, space, kernel)(Xn)
        c = profile_mean_constant(cholesky_with_jitter(K)[0], yn)
    return best, theta, c


class Posterior:
    """Latent posterior in normalized units from scikit-learn's ``predict``.

    ``noise``: per-point noise variances (n,) in place of ``sigma_n**2`` (the
    pseudo-observations of censored data), or None.
    """

    chunk_size = 4096

    def __init__(self, Xn, yn, theta, mean_constant: float, jitter: float, kernel="se", noise=None):
        t = np.asarray(theta, dtype=float)
        base = _base_kernel(np.exp(t[1:-1]), "fixed", kernel)
        self.mean_constant = float(mean_constant)
        if noise is None:
            alpha = float(np.exp(t[-1]) + jitter)
        else:
            alpha = np.asarray(noise, dtype=float) + jitter
        self.gpr = GaussianProcessRegressor(
            kernel=ConstantKernel(np.exp(t[0]), "fixed") * base,
            alpha=alpha,
            optimizer=None,
            normalize_y=False,
        ).fit(Xn, np.asarray(yn, dtype=float) - self.mean_constant)

    def predict(self, Zn, return_var: bool = False, return_cov: bool = False):
        """Mean (with the constant) and, on request, latent variance or covariance."""
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message="Predicted variances smaller than 0")
            if return_cov:
                mean, cov = self.gpr.predict(Zn, return_cov=True)
                return mean + self.mean_constant, cov
            if return_var:
                mean, std = self.gpr.predict(Zn, return_std=True)
                return mean + self.mean_constant, std**2
            return self.gpr.predict(Zn) + self.mean_constant, None
