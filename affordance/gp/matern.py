"""Matérn ARD kernels with half-integer smoothness (numpy reference math).

The squared exponential of [Vina] Eq. 6 is infinitely differentiable: a GP
with it cannot follow a friction step (a label's edge, a tape) and ML-II
explains the step as noise instead. The Matérn family (GPML Eq. 4.14; Stein
1999) has sample paths that are only ``ceil(nu) - 1`` times differentiable, so
it can change quickly where the data say so. With ``r`` the scaled distance

.. math::

    r = \\sqrt{\\textstyle\\sum_j (x_j - x'_j)^2 / l_j^2}

the three half-integer members used here are (GPML Eqs. 4.16-4.17)

.. math::

    k_{1/2} &= \\sigma_f^2 \\exp(-r) \\\\
    k_{3/2} &= \\sigma_f^2 (1 + \\sqrt3\\, r) \\exp(-\\sqrt3\\, r) \\\\
    k_{5/2} &= \\sigma_f^2 (1 + \\sqrt5\\, r + \\tfrac53 r^2) \\exp(-\\sqrt5\\, r)

and, for the exact gradient of the log marginal likelihood with respect to
``log l_j`` (GPML Eq. 5.9), ``dk/dlog l_j = g(r) (x_j - x'_j)**2 / l_j**2``
with ``g(r) = -(1/r) dk/dr``:

.. math::

    g_{1/2} = \\sigma_f^2 e^{-r} / r, \\quad
    g_{3/2} = 3 \\sigma_f^2 e^{-\\sqrt3 r}, \\quad
    g_{5/2} = \\tfrac53 \\sigma_f^2 (1 + \\sqrt5\\, r) e^{-\\sqrt5 r}

(the squared exponential has ``g = k``). ``g_{1/2}`` is singular at ``r = 0``
but its product with ``(x_j - x'_j)**2 / l_j**2 <= r**2`` is not; it is set to
0 there (the limit). The length-scale convention is scikit-learn's ``Matern``
and gpytorch's ``MaternKernel`` (the ``sqrt(2 nu)`` inside the kernel), so the
three implementations share one ``theta``.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "MATERN_NU",
    "matern_ard_kernel",
    "matern_gradient_factor",
    "matern_of_distance",
    "scaled_sq_distance",
]

#: Kernel name -> smoothness ``nu`` (half-integers: closed forms, GPML Eq. 4.16).
MATERN_NU: dict[str, float] = {"matern12": 0.5, "matern32": 1.5, "matern52": 2.5}

_SQRT3 = np.sqrt(3.0)
_SQRT5 = np.sqrt(5.0)


def _check_nu(nu: float) -> float:
    nu = float(nu)
    if nu not in (0.5, 1.5, 2.5):
        raise ValueError(f"nu must be 0.5, 1.5 or 2.5, got {nu!r}")
    return nu


def scaled_sq_distance(X1, X2, length_scale) -> np.ndarray:
    """``sum_j (x_j - x'_j)**2 / l_j**2`` for all pairs, (n1, n2), feature by feature.

    Summed per feature (no ``|a|^2 + |b|^2 - 2ab`` cancellation), so identical
    points have distance exactly 0.

    >>> scaled_sq_distance([[0.0, 0.0]], [[3.0, 4.0]], [1.0, 2.0])
    array([[13.]])
    """
    A = np.atleast_2d(np.asarray(X1, dtype=float))
    B = np.atleast_2d(np.asarray(X2, dtype=float))
    ell = np.broadcast_to(np.asarray(length_scale, dtype=float), (A.shape[1],))
    d2 = np.zeros((A.shape[0], B.shape[0]))
    for j in range(A.shape[1]):
        diff = (A[:, j, None] - B[None, :, j]) / ell[j]
        d2 += diff * diff
    return d2


def matern_of_distance(r, nu: float) -> np.ndarray:
    """Unit-variance Matérn correlation ``k(r) / sigma_f**2`` at scaled distances ``r`` >= 0.

    Parameters
    ----------
    r : array
        Scaled distance ``sqrt(sum_j d_j**2 / l_j**2)`` (dimensionless).
    nu : {0.5, 1.5, 2.5}

    Returns
    -------
    ndarray, same shape as ``r``

    Examples
    --------
    >>> matern_of_distance(np.array([0.0, 1.0]), 0.5)
    array([1.        , 0.36787944])
    """
    nu = _check_nu(nu)
    r = np.asarray(r, dtype=float)
    if nu == 0.5:
        return np.exp(-r)
    if nu == 1.5:
        a = _SQRT3 * r
        return (1.0 + a) * np.exp(-a)
    a = _SQRT5 * r
    return (1.0 + a + a * a / 3.0) * np.exp(-a)


def matern_gradient_factor(r, nu: float) -> np.ndarray:
    """``g(r) = -(1/r) dk/dr`` of the unit-variance Matérn (0 at ``r = 0`` for nu = 1/2).

    ``dk/dlog l_j = sigma_f**2 g(r) d_j**2 / l_j**2`` (see the module docstring).

    >>> matern_gradient_factor(np.array([0.0, 1.0]), 1.5).round(6)
    array([3.      , 0.530764])
    """
    nu = _check_nu(nu)
    r = np.asarray(r, dtype=float)
    if nu == 0.5:
        safe = np.where(r > 0.0, r, 1.0)
        return np.where(r > 0.0, np.exp(-r) / safe, 0.0)
    if nu == 1.5:
        return 3.0 * np.exp(-_SQRT3 * r)
    a = _SQRT5 * r
    return (5.0 / 3.0) * (1.0 + a) * np.exp(-a)


def matern_ard_kernel(X1, X2, sigma_f: float, length_scale, nu: float) -> np.ndarray:
    """Matérn ARD covariance (no noise term) between the rows of ``X1`` and ``X2``.

    Parameters
    ----------
    X1, X2 : array of shape (n1, N) and (n2, N)
        Inputs (feature units, e.g. m for a grasp position).
    sigma_f : float
        Signal standard deviation (target units).
    length_scale : float or array of shape (N,)
        In feature units.
    nu : {0.5, 1.5, 2.5}

    Returns
    -------
    ndarray of shape (n1, n2)

    Examples
    --------
    >>> matern_ard_kernel([[0.0], [1.0]], [[0.0]], 2.0, 1.0, nu=0.5).ravel()
    array([4.        , 1.47151776])
    """
    r = np.sqrt(scaled_sq_distance(X1, X2, length_scale))
    return sigma_f**2 * matern_of_distance(r, nu)
