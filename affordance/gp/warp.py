"""Arc-length input warping: a non-stationary GP for slip limits with sharp edges.

A stationary kernel has one length scale.  A box with a sticker has a plain face, where the
slip force does not change over decimetres, and the sticker's edges, where it changes by a
third over the pads' patch (a few millimetres): a length scale that follows the edges makes
the band as wide on the plain face as at the edges, one that suits the face is
overconfident at the edges.  Warping the input gives the GP a length scale that varies
along the object (Sampson & Guttorp 1992; Snoek et al. 2014 learn the warp): the GP is
stationary in ``u = w(x)``, and ``w`` stretches ``x`` where the slip limit changes.

Here the warp is the *arc length* of the measured profile, normalized by its level: with
the distinct sampled poses ``x_0 < ... < x_m`` (replicates averaged) and the slope
``s_i = |y_{i+1} - y_i| / ((x_{i+1} - x_i) ybar)`` of the piecewise-linear interpolant,

.. math::

    u(x_{i+1}) - u(x_i) = (x_{i+1} - x_i) \\sqrt{1 + (\\kappa s_i)^2},

piecewise linear between the poses and the identity (slope 1) beyond them.  ``kappa`` (m)
sets how strongly a relative change stretches the axis: 0 is the plain GP; 0.1 m makes a
30 % step over 10 mm about four times longer.  Several profiles that share the structure
(f_slip and tau_slip integrate one friction map, [Vina] Eqs. 2-3) may be warped
together: the slope is then the largest of theirs.  The warp is fixed by the data before
ML-II (an empirical choice, like a kernel chosen by cross-validation; ``kappa`` is chosen
by :func:`affordance.gp.select_kernel`'s ``warps``).
"""

from __future__ import annotations

import numpy as np

from affordance._validation import as_finite, as_nonnegative

__all__ = ["arc_length_warp", "check_warp", "warp_inputs"]


def _profile(x, y) -> tuple[np.ndarray, np.ndarray]:
    x = np.round(as_finite("x", x).reshape(-1), 12)
    y = as_finite("y", y).reshape(-1)
    if x.shape != y.shape:
        raise ValueError(f"x and y must have the same length, got {x.size} and {y.size}")
    xs = np.unique(x)
    return xs, np.array([float(np.mean(y[x == v])) for v in xs])


def arc_length_warp(
    profiles, kappa_m: float, dilate_m: float = 0.0
) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """The knots ``(x, u)`` of the arc-length warp of ``profiles`` (see the module doc).

    ``profiles``: a list of ``(x, y)`` arrays (poses in m, slip values in any unit; each is
    normalized by its mean ``|y|``).  ``dilate_m``: every interval takes the largest slope
    of the intervals within this distance of it (its neighbours always; default 0: none),
    so a flat-looking interval beside an edge, where a shoulder or two tapes' gap can hide
    between the poses, is stretched like the edge.
    Returns the union of their distinct poses and ``u`` there (``u = x`` at the first pose).

    The second segment falls by 5 over 0.02 m at a mean level of 8.33: ``s = 30 / m``, so
    with ``kappa = 0.1 m`` it is ``sqrt(1 + 3^2) = 3.16`` times longer.

    >>> x, u = arc_length_warp([([0.0, 0.01, 0.03], [10.0, 10.0, 5.0])], 0.1)
    >>> [round(v, 4) for v in u]
    [0.0, 0.01, 0.0732]
    """
    kappa = float(as_nonnegative("kappa_m", kappa_m))
    curves = [_profile(x, y) for x, y in profiles]
    knots = np.unique(np.concatenate([c[0] for c in curves]))
    if knots.size < 2:
        return tuple(knots.tolist()), tuple(knots.tolist())
    mids = 0.5 * (knots[1:] + knots[:-1])
    slope = np.zeros(mids.size)
    for xs, ys in curves:
        level = float(np.mean(np.abs(ys)))
        if xs.size < 2 or not level > 0.0:
            continue
        seg = np.clip(np.searchsorted(xs, mids) - 1, 0, xs.size - 2)
        s = np.abs(np.diff(ys) / np.diff(xs)) / level
        inside = (mids > xs[0]) & (mids < xs[-1])
        slope = np.maximum(slope, np.where(inside, s[seg], 0.0))
    if dilate_m > 0.0:  # an edge's neighbourhood is stretched too: structure clusters
        lo, hi = knots[:-1], knots[1:]
        gap = np.maximum(lo[:, None] - hi[None, :], lo[None, :] - hi[:, None])
        slope = np.max(np.where(gap <= float(dilate_m), slope[None, :], 0.0), axis=1)
    du = np.diff(knots) * np.sqrt(1.0 + (kappa * slope) ** 2)
    u = knots[0] + np.concatenate([[0.0], np.cumsum(du)])
    return tuple(float(v) for v in knots), tuple(float(v) for v in u)


def check_warp(warp):
    """``None`` or a valid ``(x_knots, u_knots)`` pair as float arrays; ``ValueError`` else."""
    if warp is None:
        return None
    try:
        xk, uk = (np.asarray(v, dtype=float).reshape(-1) for v in warp)
    except (TypeError, ValueError):
        raise ValueError(f"input_warp must be None or (x_knots, u_knots), got {warp!r}") from None
    if xk.size != uk.size or xk.size < 1 or not (np.isfinite(xk).all() and np.isfinite(uk).all()):
        raise ValueError("input_warp: x and u knots must be finite and of equal length")
    if np.any(np.diff(xk) <= 0) or np.any(np.diff(uk) < 0):
        raise ValueError("input_warp: knots must be increasing (a monotone map)")
    return xk, uk


def warp_inputs(X: np.ndarray, warp) -> np.ndarray:
    """``X`` (n, d) with its first feature mapped through the warp (identity beyond the
    knots, with slope 1); ``warp=None`` returns ``X``."""
    if warp is None:
        return X
    xk, uk = warp
    out = np.array(X, dtype=float, copy=True)
    x = out[:, 0]
    u = np.interp(x, xk, uk)
    u = np.where(x < xk[0], uk[0] + (x - xk[0]), u)
    out[:, 0] = np.where(x > xk[-1], uk[-1] + (x - xk[-1]), u)
    return out
