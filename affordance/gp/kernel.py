"""ARD kernels, log marginal likelihood and its gradient (numpy).

This is the reference math of the package. The reference kernel is [Vina]'s
squared exponential (Sec. III-B, Eq. 6, with one length scale per input
feature, "automatic relevance determination"):

.. math::

    k(\\mathbf x, \\mathbf x') = \\sigma_f^2 \\exp\\Big[-\\tfrac12 \\sum_{j=1}^{N}
        \\frac{(x_j - x'_j)^2}{l_j^2}\\Big] + \\sigma_n^2\\,\\delta(\\mathbf x, \\mathbf x')

The log marginal likelihood of targets :math:`\\mathbf y` with constant prior
mean :math:`c` (zero for the paper's model) is (GPML Eq. 2.30; the GPML toolbox
the paper used reports its negative)

.. math::

    \\log p(\\mathbf y\\mid X) = -\\tfrac12 \\mathbf r^\\top K_y^{-1}\\mathbf r
        - \\tfrac12 \\log|K_y| - \\tfrac n2 \\log 2\\pi,
    \\qquad \\mathbf r = \\mathbf y - c, \\quad K_y = K_f + \\sigma_n^2 I

and its gradient with respect to a log-hyperparameter :math:`\\theta_i` is
:math:`\\tfrac12 \\operatorname{tr}((\\alpha\\alpha^\\top - K_y^{-1})\\,\\partial K_y/
\\partial\\theta_i)` with :math:`\\alpha = K_y^{-1}\\mathbf r` (GPML Eq. 5.9).

The hyperparameter vector ``theta`` is, as in scikit-learn's
``ConstantKernel * RBF + WhiteKernel``:
``[log sigma_f**2, log l_1, ..., log l_N, log sigma_n**2]``.

The Matérn kernels ``"matern52"``, ``"matern32"``, ``"matern12"`` (see
:mod:`affordance.gp.matern`) replace the exponential by a Matérn function of
the same scaled distance and share this ``theta`` layout; :data:`KERNELS` lists
the names, smoothest first.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import cho_solve, cholesky

from affordance.gp.matern import (
    MATERN_NU,
    matern_gradient_factor,
    matern_of_distance,
    scaled_sq_distance,
)

__all__ = [
    "JITTER_LADDER",
    "KERNELS",
    "ard_kernel",
    "check_kernel",
    "cholesky_with_jitter",
    "kernel_terms",
    "log_marginal_likelihood",
    "pack_theta",
    "profile_mean_constant",
    "se_ard_kernel",
    "unpack_theta",
]

#: Diagonal jitters tried in turn (in units of the normalized signal variance)
#: when a Cholesky factorization fails: 0, then 1e-8 escalating to 1e-2.
JITTER_LADDER: tuple[float, ...] = (0.0, 1e-8, 1e-7, 1e-6, 1e-5, 1e-4, 1e-3, 1e-2)

#: Kernel names, smoothest first: [Vina]'s squared exponential (the reference), then
#: Matérn 5/2, 3/2, 1/2 (sample paths twice, once, not differentiable).
KERNELS: tuple[str, ...] = ("se", "matern52", "matern32", "matern12")


def check_kernel(kernel) -> str:
    """``kernel`` if it is one of :data:`KERNELS`, else a one-line ``ValueError``.

    >>> check_kernel("matern32")
    'matern32'
    """
    if not isinstance(kernel, str) or kernel not in KERNELS:
        raise ValueError(f"kernel must be one of {', '.join(map(repr, KERNELS))}, got {kernel!r}")
    return kernel


def se_ard_kernel(X1, X2, sigma_f: float, length_scale) -> np.ndarray:
    """Squared-exponential ARD covariance (no noise term), [Vina] Eq. 6.

    ``k(x, x') = sigma_f**2 * exp(-0.5 * sum_j (x_j - x'_j)**2 / l_j**2)``.
    Distances are summed feature by feature (no ``|a|^2 + |b|^2 - 2ab``
    cancellation), so ``k(x, x) == sigma_f**2`` exactly.

    Parameters
    ----------
    X1, X2 : array of shape (n1, N) and (n2, N)
    sigma_f : float
        Signal standard deviation.
    length_scale : float or array of shape (N,)

    Returns
    -------
    ndarray of shape (n1, n2)

    Examples
    --------
    >>> se_ard_kernel([[0.0], [1.0]], [[0.0]], sigma_f=2.0, length_scale=1.0).ravel()
    array([4.        , 2.42612264])
    """
    return sigma_f**2 * np.exp(-0.5 * scaled_sq_distance(X1, X2, length_scale))


def ard_kernel(X1, X2, sigma_f: float, length_scale, kernel: str = "se") -> np.ndarray:
    """Covariance (no noise term) of the named kernel (see :data:`KERNELS`), (n1, n2).

    ``"se"`` is :func:`se_ard_kernel`; the Matérn kernels are
    :func:`affordance.gp.matern.matern_ard_kernel`.

    >>> ard_kernel([[0.0], [1.0]], [[0.0]], 1.0, 1.0, kernel="matern12").ravel()
    array([1.        , 0.36787944])
    """
    if check_kernel(kernel) == "se":
        return se_ard_kernel(X1, X2, sigma_f, length_scale)
    r = np.sqrt(scaled_sq_distance(X1, X2, length_scale))
    return sigma_f**2 * matern_of_distance(r, MATERN_NU[kernel])


def _kernel_and_factor(X, sigma_f, ell, kernel: str) -> tuple[np.ndarray, np.ndarray]:
    """``K_f`` and ``G`` with ``dK_f/dlog l_j = G * d_j**2 / l_j**2`` (``G = K_f`` for SE)."""
    if kernel == "se":
        Kf = se_ard_kernel(X, X, sigma_f, ell)
        return Kf, Kf
    r = np.sqrt(scaled_sq_distance(X, X, ell))
    nu = MATERN_NU[kernel]
    return sigma_f**2 * matern_of_distance(r, nu), sigma_f**2 * matern_gradient_factor(r, nu)


def kernel_terms(X, theta_kernel, kernel: str = "se"):
    """``K_f`` (n, n) and ``contract(W) -> [sum_ij W_ij dK_ij/dtheta_k]_k`` (numpy reference).

    ``theta_kernel = [log sigma_f**2, log l_1..l_N]`` (``theta`` without its noise
    entry). The backends' ``kernel_terms`` compute the same with scikit-learn and torch.

    >>> Kf, contract = kernel_terms([[0.0], [1.0]], [0.0, 0.0])
    >>> contract(np.eye(2))  # d trace(K_f) / d theta: 2 sigma_f**2, and 0 for the length scale
    array([2., 0.])
    """
    X = np.atleast_2d(np.asarray(X, dtype=float))
    t = np.asarray(theta_kernel, dtype=float)
    ell = np.exp(t[1:])
    Kf, G = _kernel_and_factor(X, float(np.exp(0.5 * t[0])), ell, check_kernel(kernel))

    def contract(W):
        W = np.asarray(W, dtype=float)
        out = [np.sum(W * Kf)]
        for j in range(X.shape[1]):
            diff = (X[:, j, None] - X[None, :, j]) / ell[j]
            out.append(np.sum(W * G * diff * diff))
        return np.array(out)

    return Kf, contract


def pack_theta(sigma_f: float, length_scale, sigma_n: float) -> np.ndarray:
    """``[log sigma_f**2, log l_1..l_N, log sigma_n**2]``.

    >>> pack_theta(1.0, [1.0, np.e], np.exp(-1.0))
    array([ 0.,  0.,  1., -2.])
    """
    ell = np.atleast_1d(np.asarray(length_scale, dtype=float))
    return np.concatenate([[2.0 * np.log(sigma_f)], np.log(ell), [2.0 * np.log(sigma_n)]])


def unpack_theta(theta) -> tuple[float, np.ndarray, float]:
    """Inverse of :func:`pack_theta`: ``(sigma_f, length_scale, sigma_n)``.

    >>> unpack_theta([0.0, 0.0, 1.0, -2.0])[1]
    array([1.        , 2.71828183])
    """
    t = np.asarray(theta, dtype=float)
    return float(np.exp(0.5 * t[0])), np.exp(t[1:-1]), float(np.exp(0.5 * t[-1]))


def cholesky_with_jitter(K: np.ndarray, scale: float = 1.0) -> tuple[np.ndarray, float]:
    """Lower Cholesky factor of ``K + jitter * scale * I``, escalating the jitter.

    Tries each value of :data:`JITTER_LADDER` in turn and returns the factor
    and the absolute jitter that was added (0.0 when none was needed).

    Raises
    ------
    numpy.linalg.LinAlgError
        When even the largest jitter leaves ``K`` not positive definite.

    Examples
    --------
    >>> L, jitter = cholesky_with_jitter(np.ones((2, 2)))
    >>> jitter > 0.0
    True
    """
    for rel in JITTER_LADDER:
        jitter = rel * scale
        A = K if jitter == 0.0 else K + jitter * np.eye(K.shape[0])
        try:
            return cholesky(A, lower=True, check_finite=False), jitter
        except np.linalg.LinAlgError:
            continue
    raise np.linalg.LinAlgError(
        f"covariance matrix not positive definite even with a diagonal jitter of "
        f"{JITTER_LADDER[-1] * scale:.1e}"
    )


def profile_mean_constant(L: np.ndarray, y: np.ndarray) -> float:
    """Maximum-likelihood constant mean for a fixed kernel (generalized least squares).

    ``c* = (1^T K^-1 y) / (1^T K^-1 1)``, with ``L`` the lower Cholesky factor of
    ``K``. Maximizing the likelihood over ``c`` this way (profiling) reaches
    the same optimum as optimizing ``c`` jointly with the kernel parameters.

    >>> L = np.linalg.cholesky(np.eye(3))
    >>> profile_mean_constant(L, np.array([1.0, 2.0, 6.0]))
    3.0
    """
    ones = np.ones(L.shape[0])
    k_inv_1 = cho_solve((L, True), ones, check_finite=False)
    return float(k_inv_1 @ y / (k_inv_1 @ ones))


def log_marginal_likelihood(
    theta, X, y, mean_constant: float = 0.0, eval_gradient: bool = False, kernel: str = "se"
):
    """Log marginal likelihood of the ARD kernel + noise GP (nats), optionally with gradient.

    Parameters
    ----------
    theta : array of shape (N + 2,)
        ``[log sigma_f**2, log l_1..l_N, log sigma_n**2]`` (see :func:`pack_theta`).
    X : array of shape (n, N)
    y : array of shape (n,)
    mean_constant : float
        Constant prior mean ``c`` (0 for the paper's zero-mean model).
    eval_gradient : bool
        Also return the gradient with respect to ``[theta..., c]``
        (shape ``(N + 3,)``; the last entry is ``d/dc = 1^T alpha``).
    kernel : str
        One of :data:`KERNELS` (default ``"se"``, [Vina] Eq. 6).

    Returns
    -------
    float, or (float, ndarray)
        ``-inf`` (and a zero gradient) when ``K_y`` is not positive definite.

    Examples
    --------
    One point, unit prior variance, no noise: ``log N(0 | 0, 1)``.

    >>> theta = pack_theta(1.0, [1.0], 1e-300)
    >>> round(log_marginal_likelihood(theta, [[0.0]], [0.0]), 6)
    -0.918939
    """
    X = np.atleast_2d(np.asarray(X, dtype=float))
    r = np.asarray(y, dtype=float).ravel() - mean_constant
    theta = np.asarray(theta, dtype=float)
    sigma_f, ell, sigma_n = unpack_theta(theta)
    n = X.shape[0]
    Kf, G = _kernel_and_factor(X, sigma_f, ell, check_kernel(kernel))
    Ky = Kf + sigma_n**2 * np.eye(n)
    try:
        L = cholesky(Ky, lower=True, check_finite=False)
    except np.linalg.LinAlgError:
        return (-np.inf, np.zeros(theta.size + 1)) if eval_gradient else -np.inf
    alpha = cho_solve((L, True), r, check_finite=False)
    lml = -0.5 * r @ alpha - np.log(np.diag(L)).sum() - 0.5 * n * np.log(2.0 * np.pi)
    if not eval_gradient:
        return float(lml)
    W = np.outer(alpha, alpha) - cho_solve((L, True), np.eye(n), check_finite=False)
    grad = np.empty(theta.size + 1)
    grad[0] = 0.5 * np.sum(W * Kf)  # dK/dlog sigma_f^2 = Kf
    for j in range(X.shape[1]):
        diff = (X[:, j, None] - X[None, :, j]) / ell[j]
        grad[1 + j] = 0.5 * np.sum(W * G * diff * diff)  # dK/dlog l_j = G * d_j^2 / l_j^2
    grad[-2] = 0.5 * sigma_n**2 * np.trace(W)  # dK/dlog sigma_n^2 = sigma_n^2 I
    grad[-1] = alpha.sum()
    return float(lml), grad
