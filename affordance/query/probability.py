"""Probability that a load lies outside a limit surface whose size is uncertain.

The two Gaussian processes of [Vina] Sec. III-B give, at a grasp pose, independent Gaussian
predictive distributions for the maximum tangential force F ~ N(m_F, s_F^2) and the maximum
torque T ~ N(m_T, s_T^2).  A limit surface of fixed *shape* scaled by (F, T) (linear,
[Vina] Eq. 10; elliptic, [Bogaard] Fig. 2; virtual, [Costanzo] Sec. II-A: their normalized
curves do not depend on the grip force) is written through its normalized boundary
h(m) = F_max(m T) / F, with h(0) = 1, h(1) = 0, decreasing.  A load (f, tau) slips when

    f >= F h(tau / T)   (and always when T <= tau).

Conditioning on T and integrating over it,

    P_slip = Phi((tau - m_T) / s_T)
             + integral_{T > tau} p(T) Phi((f / h(tau / T) - m_F) / s_F) dT,

which the change of variables u = Phi((T - m_T) / s_T) turns into a smooth integral over
u in [u0, 1], evaluated with Gauss-Legendre quadrature.  Loads inside the surface spanned
by the limits 7 standard deviations below their means get P = 0 (the error is below
2 Phi(-7) ~ 2.6e-12), those outside the one 7 above get P = 1, without quadrature; inside
the quadrature, Phi of more than 9 standard deviations is taken as 0 or 1 (|error| below
Phi(-9) ~ 1e-19).  This
is an analytic reduction, not Monte Carlo; :func:`slip_probability_mc` is the Monte Carlo
reference it is tested against.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy.special import ndtr, ndtri

from affordance._validation import as_finite, as_nonnegative

__all__ = ["slip_probability", "slip_probability_mc", "slip_probability_unchecked"]

ShapeFn = Callable[[np.ndarray], np.ndarray]

_NODES: dict[int, tuple[np.ndarray, np.ndarray]] = {}

#: Loads this many predictive stds inside (outside) the surface get P = 0 (1) exactly.
_PRUNE_SIGMA = 7.0

#: Beyond this many stds Phi is 0 or 1 to within 1e-18 (Phi(-9) = 1.1e-19).
_Z_TAIL = 9.0


def _gauss_legendre(n: int) -> tuple[np.ndarray, np.ndarray]:
    if n not in _NODES:
        x, w = np.polynomial.legendre.leggauss(n)
        _NODES[n] = (0.5 * (x + 1.0), 0.5 * w)  # on [0, 1]
    return _NODES[n]


def _inputs(force_N, torque_Nm, f_mean, f_std, t_mean, t_std):
    f = as_nonnegative("force_N", force_N)
    tau = np.abs(as_finite("torque_Nm", torque_Nm))
    mf = as_finite("f_mean", f_mean)
    sf = as_nonnegative("f_std", f_std)
    mt = as_finite("t_mean", t_mean)
    st = as_nonnegative("t_std", t_std)
    return np.broadcast_arrays(f, tau, mf, sf, mt, st)


def slip_probability(
    force_N,
    torque_Nm,
    f_mean,
    f_std,
    t_mean,
    t_std,
    shape: ShapeFn,
    *,
    n_nodes: int = 32,
) -> np.ndarray:
    """P(load outside the limit surface) for Gaussian, independent force and torque limits.

    Parameters
    ----------
    force_N, torque_Nm : array_like, shape (n,)
        The load: tangential force magnitude f_t and torsional moment tau_n (its magnitude is
        used).
    f_mean, f_std, t_mean, t_std : array_like, shape (n,)
        Predictive mean and standard deviation of the force limit f_slip and the torque limit
        tau_slip ([Vina] Fig. 10-11).  A zero std means a known limit.
    shape : callable
        Normalized boundary h(m) for m = tau / T in [0, 1]: h(0) = 1, h(1) = 0 (for example
        ``lambda m: 1 - m`` for the linear surface of [Vina] Eq. 10).
    n_nodes : int
        Gauss-Legendre nodes for the integral over the torque limit.

    Returns
    -------
    ndarray, shape (n,)
        Slip probability in [0, 1].

    Examples
    --------
    A pure force equal to the mean force limit slips with probability 1/2:

    >>> round(float(slip_probability(2.0, 0.0, 2.0, 0.1, 0.05, 0.005, lambda m: 1 - m)), 12)
    0.5

    Known limits (zero std) reduce to the deterministic test, here inside the linear surface:

    >>> float(slip_probability(1.0, 0.02, 2.0, 0.0, 0.05, 0.0, lambda m: 1 - m))
    0.0
    """
    f, tau, mf, sf, mt, st = _inputs(force_N, torque_Nm, f_mean, f_std, t_mean, t_std)
    shape_out = f.shape
    f, tau, mf, sf, mt, st = (
        np.atleast_1d(a).astype(float).ravel() for a in (f, tau, mf, sf, mt, st)
    )
    p = slip_probability_unchecked(f, tau, mf, sf, mt, st, shape, n_nodes=n_nodes)
    return p.reshape(shape_out)


def slip_probability_unchecked(f, tau, mf, sf, mt, st, shape: ShapeFn, *, n_nodes: int = 32):
    """:func:`slip_probability` on validated 1-D float arrays of one length (no checks).

    For callers that already hold finite arrays (:meth:`AffordanceModel.query`): ``f``,
    ``tau``, ``sf``, ``st`` >= 0.
    """
    p = np.empty(f.size)
    # Certain answers first: inside the surface spanned by (m - z s) the load slips only if a
    # limit falls more than z sigma below its mean (probability <= 2 Phi(-z) ~ 2.6e-12 for
    # z = 7); outside the one spanned by (m + z s) it holds only if one lies z sigma above.
    z = _PRUNE_SIGMA
    with np.errstate(divide="ignore", invalid="ignore"):
        f_a, t_a = mf - z * sf, mt - z * st
        hold = (f_a > 0) & (t_a > tau)
        hold &= f < f_a * _h(shape, np.where(hold, tau / t_a, 1.0))
        f_b, t_b = mf + z * sf, mt + z * st
        slip = (t_b <= tau) | (f_b <= 0)
        slip |= ~slip & (f >= f_b * _h(shape, np.where(slip, 1.0, tau / t_b)))
    p[hold] = 0.0
    p[slip & ~hold] = 1.0
    rest = ~(hold | slip)
    if rest.any():
        p[rest] = _quadrature(
            f[rest], tau[rest], mf[rest], sf[rest], mt[rest], st[rest], shape, n_nodes
        )
    return p


def _h(shape: ShapeFn, m: np.ndarray) -> np.ndarray:
    return np.asarray(shape(np.clip(m, 0.0, 1.0)), dtype=float)


def _quadrature(f, tau, mf, sf, mt, st, shape: ShapeFn, n_nodes: int) -> np.ndarray:
    """The integral of the module docstring, Gauss-Legendre in u (1-D arrays)."""
    if f.size < 8 or not ((st > 0).all() and (sf > 0).all()):
        return _quadrature_general(f, tau, mf, sf, mt, st, shape, n_nodes)
    # Many loads, all stds positive (GP queries): the same formulas in place on one
    # (n, nodes) block, Phi evaluated only where it is not 0 or 1 to double precision.
    u0 = ndtr((tau - mt) / st)  # probability mass of T <= tau: slip for sure
    x, w = _gauss_legendre(n_nodes)
    T = np.multiply((1.0 - u0)[:, None], x[None, :])
    T += u0[:, None]
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        ndtri(T, out=T)
        T *= st[:, None]
        T += mt[:, None]
        below = tau[:, None] >= T  # the torque limit is already exceeded: slip
        M = np.divide(tau[:, None], T)
        np.clip(M, 0.0, 1.0, out=M)
        H = np.asarray(shape(M), dtype=float)
        # threshold f / h (inf where h = 0), standardized: P(F <= threshold)
        thr = np.divide(f[:, None], H, out=np.full(H.shape, np.inf), where=H > 0)
        thr -= mf[:, None]
        thr /= sf[:, None]
    # Phi(z) only where it is neither 0 nor 1 to double precision (|error| < 1e-18 outside)
    mid = (thr > -_Z_TAIL) & (thr < _Z_TAIL)
    pf = (thr >= _Z_TAIL).astype(float)
    pf[mid] = ndtr(thr[mid])
    pf[below] = 1.0
    return np.clip(u0 + (1.0 - u0) * (pf @ w), 0.0, 1.0)


def _quadrature_general(f, tau, mf, sf, mt, st, shape: ShapeFn, n_nodes: int) -> np.ndarray:
    """:func:`_quadrature` allowing zero stds (known limits)."""
    st_safe = np.where(st > 0, st, 1.0)
    sf_safe = np.where(sf > 0, sf, 1.0)
    u0 = np.where(st > 0, ndtr((tau - mt) / st_safe), (mt <= tau).astype(float))
    x, w = _gauss_legendre(n_nodes)
    u = u0[:, None] + (1.0 - u0[:, None]) * x[None, :]
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        T = np.where(st[:, None] > 0, mt[:, None] + st[:, None] * ndtri(u), mt[:, None])
        h = _h(shape, tau[:, None] / T)
        thr = np.where(h > 0, f[:, None] / h, np.inf)
        zf = (thr - mf[:, None]) / sf_safe[:, None]
        pf = np.where(sf[:, None] > 0, ndtr(zf), (thr >= mf[:, None]).astype(float))
    pf = np.where(tau[:, None] < T, pf, 1.0)
    return np.clip(u0 + (1.0 - u0) * (pf @ w), 0.0, 1.0)


def slip_probability_mc(
    force_N,
    torque_Nm,
    f_mean,
    f_std,
    t_mean,
    t_std,
    shape: ShapeFn,
    *,
    n_samples: int = 100_000,
    seed: int = 0,
) -> np.ndarray:
    """Monte Carlo reference for :func:`slip_probability` (same arguments, seeded).

    >>> p = slip_probability_mc(2.0, 0.0, 2.0, 0.1, 0.05, 0.005, lambda m: 1 - m, seed=1)
    >>> abs(float(p) - 0.5) < 0.01
    True
    """
    f, tau, mf, sf, mt, st = _inputs(force_N, torque_Nm, f_mean, f_std, t_mean, t_std)
    shape_out = f.shape
    f, tau, mf, sf, mt, st = (
        np.atleast_1d(a).astype(float).ravel() for a in (f, tau, mf, sf, mt, st)
    )
    rng = np.random.default_rng(seed)
    out = np.empty(f.size)
    for i in range(f.size):
        F = mf[i] + sf[i] * rng.standard_normal(n_samples)
        T = mt[i] + st[i] * rng.standard_normal(n_samples)
        with np.errstate(divide="ignore", invalid="ignore"):
            m = np.clip(tau[i] / T, 0.0, 1.0)
            h = np.asarray(shape(m), dtype=float)
            slip = (tau[i] >= T) | (F <= 0) | (f[i] >= F * h)
        out[i] = slip.mean()
    return out.reshape(shape_out)
