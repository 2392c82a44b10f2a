"""gpytorch backend: ``ExactGP`` in float64, exact Cholesky, L-BFGS-B on autograd gradients.

Everything here works in the estimator's normalized units.

* Parametrization: every positive hyperparameter is ``exp(raw)`` (a
  ``Positive`` constraint with an exponential transform), so the raw
  parameters are exactly scikit-learn's ``theta`` = ``[log sigma_f**2,
  log l_1..l_N, log sigma_n**2]`` and both backends search the same box. A
  constant mean is a learnable ``ConstantMean`` appended to ``theta``.
* Exactness: ``max_cholesky_size`` is raised so that gpytorch never switches
  to conjugate gradients / Lanczos (its default above 800 points), and
  ``fast_pred_var`` stays off.
* Jitter: a failed Cholesky is retried by linear_operator with a diagonal
  jitter escalating from 1e-8 by factors of 10 (``cholesky_max_tries``)
  instead of raising ``NotPSDError``; if that still fails, the objective
  returns ``+inf`` and L-BFGS-B backs off.
* Kernels: ``RBFKernel`` for the squared exponential, ``MaternKernel(nu)`` for the
  Matérn kernels (gpytorch's own implementation, a third beside scikit-learn's
  and :mod:`affordance.gp.matern`).
* Objective: gpytorch's ``ExactMarginalLogLikelihood`` divides by the number
  of points; it is multiplied back so the objective equals scikit-learn's.
"""

from __future__ import annotations

import contextlib
import warnings

import gpytorch
import numpy as np
import torch
from linear_operator.utils.errors import NotPSDError

from affordance.gp._hyper import SearchSpace, optimize_restarts
from affordance.gp.kernel import check_kernel
from affordance.gp.matern import MATERN_NU

__all__ = ["Posterior", "kernel_terms", "make_objective", "optimize"]

#: Escalating jitter tries: 1e-8, 1e-7, ..., 1e-3 (normalized units).
CHOLESKY_MAX_TRIES = 6
#: Up to this many training points, torch runs single-threaded inside this backend.
SINGLE_THREAD_MAX_N = 1000
_DTYPE = torch.float64


def _exp_positive() -> gpytorch.constraints.Positive:
    return gpytorch.constraints.Positive(transform=torch.exp, inv_transform=torch.log)


def _covar_module(n_features: int, kernel: str) -> gpytorch.kernels.ScaleKernel:
    """``ScaleKernel(RBFKernel)`` or ``ScaleKernel(MaternKernel(nu))`` with exp transforms."""
    if check_kernel(kernel) == "se":
        base = gpytorch.kernels.RBFKernel(
            ard_num_dims=n_features, lengthscale_constraint=_exp_positive()
        )
    else:
        base = gpytorch.kernels.MaternKernel(
            nu=MATERN_NU[kernel], ard_num_dims=n_features, lengthscale_constraint=_exp_positive()
        )
    return gpytorch.kernels.ScaleKernel(base, outputscale_constraint=_exp_positive())


class _ExactSE(gpytorch.models.ExactGP):
    def __init__(self, x, y, likelihood, n_features: int, constant_mean: bool, kernel="se"):
        super().__init__(x, y, likelihood)
        self.mean_module = (
            gpytorch.means.ConstantMean() if constant_mean else gpytorch.means.ZeroMean()
        )
        self.covar_module = _covar_module(n_features, kernel)

    def forward(self, x):
        return gpytorch.distributions.MultivariateNormal(self.mean_module(x), self.covar_module(x))


@contextlib.contextmanager
def _exact_settings(n_train: int, training: bool):
    """Exact Cholesky everywhere, escalating jitter, and one torch thread for small problems.

    For ``n_train <= SINGLE_THREAD_MAX_N`` torch's intra-op thread count is set
    to 1 for the duration and restored afterwards: on small matrices the
    thread pool only adds overhead (tens of times slower on a busy 2-core
    machine), and the number is process-global, so it is never left changed.
    """
    threads = torch.get_num_threads()
    with contextlib.ExitStack() as stack:
        stack.enter_context(gpytorch.settings.max_cholesky_size(10**9))
        stack.enter_context(gpytorch.settings.fast_pred_var(False))
        stack.enter_context(gpytorch.settings.cholesky_jitter(float_value=1e-6, double_value=1e-8))
        stack.enter_context(gpytorch.settings.cholesky_max_tries(CHOLESKY_MAX_TRIES))
        stack.enter_context(gpytorch.settings.debug(False))
        if training:  # dense kernels: less overhead per evaluation of the likelihood
            stack.enter_context(gpytorch.settings.lazily_evaluate_kernels(False))
        # (prediction stays lazy so the variance needs only the kernel's diagonal)
        stack.enter_context(warnings.catch_warnings())
        warnings.simplefilter("ignore", gpytorch.utils.warnings.GPInputWarning)
        if n_train <= SINGLE_THREAD_MAX_N:
            torch.set_num_threads(1)
        try:
            yield
        finally:
            torch.set_num_threads(threads)


class _Model:
    """An ExactGP, its likelihood and its raw parameters in ``theta`` order.

    ``noise``: fixed per-point noise variances (n,) instead of a learnable
    ``sigma_n**2`` (then ``theta`` has no noise entry).
    """

    def __init__(self, Xn, yn, constant_mean: bool, kernel: str = "se", noise=None):
        self.x = torch.as_tensor(np.asarray(Xn, dtype=float), dtype=_DTYPE)
        self.y = torch.as_tensor(np.asarray(yn, dtype=float), dtype=_DTYPE)
        if noise is None:
            self.likelihood = gpytorch.likelihoods.GaussianLikelihood(
                noise_constraint=_exp_positive()
            ).to(_DTYPE)
        else:  # exact per-point noise: no rounding up to gpytorch's 1e-6 floor
            with gpytorch.settings.min_fixed_noise(double_value=0.0):
                self.likelihood = gpytorch.likelihoods.FixedNoiseGaussianLikelihood(
                    noise=torch.as_tensor(np.asarray(noise, dtype=float), dtype=_DTYPE),
                    learn_additional_noise=False,
                ).to(_DTYPE)
        self.model = _ExactSE(
            self.x, self.y, self.likelihood, self.x.shape[1], constant_mean, kernel
        ).to(_DTYPE)
        cov = self.model.covar_module
        self.params = [cov.raw_outputscale, cov.base_kernel.raw_lengthscale]
        if noise is None:
            self.params.append(self.likelihood.noise_covar.raw_noise)
        if constant_mean:
            self.params.append(self.model.mean_module.raw_constant)

    def set_theta(self, theta) -> None:
        flat = torch.as_tensor(np.asarray(theta, dtype=float), dtype=_DTYPE)
        i = 0
        with torch.no_grad():
            for p in self.params:
                p.copy_(flat[i : i + p.numel()].reshape(p.shape))
                i += p.numel()


def make_objective(Xn, yn, constant_mean: bool, kernel: str = "se"):
    """``theta -> (-lml, -grad)`` by torch autograd (``theta`` with a trailing ``c`` if any)."""
    m = _Model(Xn, yn, constant_mean, kernel)
    m.model.train()
    m.likelihood.train()
    mll = gpytorch.mlls.ExactMarginalLogLikelihood(m.likelihood, m.model)
    n = m.y.shape[0]

    def fun(theta):
        m.set_theta(theta)
        for p in m.params:
            p.grad = None
        with _exact_settings(n, training=True), warnings.catch_warnings():
            warnings.simplefilter("ignore", gpytorch.utils.warnings.NumericalWarning)  # jitter
            try:
                loss = -mll(m.model(m.x), m.y) * n
                loss.backward()
            except NotPSDError:
                return np.inf, np.zeros(len(theta))
        value = float(loss.detach())
        if not np.isfinite(value):
            return np.inf, np.zeros(len(theta))
        grad = torch.cat([p.grad.reshape(-1) for p in m.params]).numpy().astype(float)
        return value, grad

    return fun


def kernel_terms(Xn, theta_kernel, kernel: str = "se"):
    """``K_f`` (n, n) and ``contract(W) -> [sum_ij W_ij dK_ij/dtheta_k]_k`` by torch autograd.

    ``theta_kernel = [log sigma_f**2, log l_1..l_N]`` (no noise entry); used by the
    censored-data likelihood (:mod:`affordance.gp.censored`), which needs only the kernel.
    """
    x = torch.as_tensor(np.asarray(Xn, dtype=float), dtype=_DTYPE)
    cov = _covar_module(x.shape[1], kernel).to(_DTYPE)
    params = [cov.raw_outputscale, cov.base_kernel.raw_lengthscale]
    flat = torch.as_tensor(np.asarray(theta_kernel, dtype=float), dtype=_DTYPE)
    with torch.no_grad():
        params[0].copy_(flat[:1].reshape(params[0].shape))
        params[1].copy_(flat[1:].reshape(params[1].shape))
    with _exact_settings(x.shape[0], training=True):
        K = cov(x).to_dense()
    Kf = K.detach().numpy().astype(float)

    def contract(W):
        Wt = torch.as_tensor(np.asarray(W, dtype=float), dtype=_DTYPE)
        grads = torch.autograd.grad((Wt * K).sum(), params, retain_graph=True)
        return torch.cat([g.reshape(-1) for g in grads]).numpy().astype(float)

    return Kf, contract


def optimize(Xn, yn, starts, space: SearchSpace, constant_mean: bool, kernel: str = "se"):
    """ML-II with gpytorch; returns ``(Optimum, theta, mean_constant)`` (normalized)."""
    fun = make_objective(Xn, yn, constant_mean, kernel)
    n_extra = 1 if constant_mean else 0
    best = optimize_restarts(fun, starts, space, n_unbounded=n_extra)
    theta = best.theta[: space.lower.size]
    c = float(best.theta[-1]) if constant_mean else 0.0
    return best, theta, c


class Posterior:
    """Latent posterior in normalized units from an ExactGP in eval mode.

    ``noise``: per-point noise variances (n,) in place of ``sigma_n**2`` (the
    pseudo-observations of censored data), or None.

    gpytorch evaluates the dense test-test covariance even when only its
    diagonal is needed, so the estimator predicts in chunks of
    :attr:`chunk_size` rows (O(m * chunk) work instead of O(m^2)).
    """

    chunk_size = 1024

    def __init__(self, Xn, yn, theta, mean_constant: float, jitter: float, kernel="se", noise=None):
        constant_mean = mean_constant != 0.0
        if noise is not None:
            noise = np.asarray(noise, dtype=float) + jitter
        self.m = _Model(Xn, yn, constant_mean, kernel, noise)
        t = np.asarray(theta, dtype=float).copy()
        if noise is None:
            t[-1] = np.log(np.exp(t[-1]) + jitter)
        else:
            t = t[:-1]  # the noise is fixed per point
        self.m.set_theta(np.concatenate([t, [mean_constant]]) if constant_mean else t)
        self.m.model.eval()
        self.m.likelihood.eval()

    def predict(self, Zn, return_var: bool = False, return_cov: bool = False):
        """Mean and, on request, latent variance (unclamped diagonal) or covariance."""
        z = torch.as_tensor(np.asarray(Zn, dtype=float), dtype=_DTYPE)
        skip = gpytorch.settings.skip_posterior_variances(not (return_var or return_cov))
        with torch.no_grad(), _exact_settings(self.m.y.shape[0], training=False), skip:
            f = self.m.model(z)
            mean = f.mean.numpy().astype(float)
            if return_cov:
                return mean, f.covariance_matrix.numpy().astype(float)
            if return_var:
                return mean, f.lazy_covariance_matrix.diagonal().numpy().astype(float)
            return mean, None
