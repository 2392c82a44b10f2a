"""Least-squares line fits over many windows at once (prefix sums), for the break search.

A window ``[lo, hi]`` (inclusive sample indices, ``x`` = index) gets the fit
``y ~ my + b (x - mx)`` and its residual sum of squares.  ``O(1)`` per window.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar

__all__ = [
    "Lines",
    "Prefix",
    "end_value",
    "hinge_fit",
    "left_value",
    "robust_noise_std",
    "saturating_value",
]


@dataclass(frozen=True)
class Lines:
    """Line fits of windows: centroid ``(mx, my)``, slope ``b`` (per sample), ``sse``, ``n``."""

    mx: np.ndarray
    my: np.ndarray
    b: np.ndarray
    sse: np.ndarray
    n: np.ndarray

    def at(self, x) -> np.ndarray:
        """Fitted value at (fractional) index ``x``."""
        return self.my + self.b * (np.asarray(x, dtype=float) - self.mx)


class Prefix:
    """Prefix sums of ``1, x, x^2, y, xy, y^2`` for window line fits.

    >>> p = Prefix(np.array([0.0, 1.0, 2.0, 3.0, 10.0]))
    >>> fit = p.lines(np.array([0]), np.array([3]))
    >>> float(fit.b[0]), float(fit.at(3)[0]), abs(float(fit.sse[0])) < 1e-12
    (1.0, 3.0, True)
    """

    def __init__(self, y: np.ndarray) -> None:
        y = np.asarray(y, dtype=float)
        self.ref = float(y[0]) if y.size else 0.0
        yc = y - self.ref
        x = np.arange(y.size, dtype=float)
        z = np.zeros(1)
        self._c = [np.concatenate([z, np.cumsum(a)]) for a in (x, x * x, yc, x * yc, yc * yc)]

    def lines(self, lo, hi) -> Lines:
        lo = np.asarray(lo, dtype=np.intp)
        hi = np.asarray(hi, dtype=np.intp)
        n = (hi - lo + 1).astype(float)
        sx, sxx, sy, sxy, syy = (c[hi + 1] - c[lo] for c in self._c)
        mx, my = sx / n, sy / n
        cxx = sxx - n * mx * mx
        cxy = sxy - n * mx * my
        cyy = syy - n * my * my
        with np.errstate(invalid="ignore", divide="ignore"):
            b = np.where(cxx > 0, cxy / cxx, 0.0)
        sse = np.maximum(cyy - b * cxy, 0.0)
        return Lines(mx, my + self.ref, b, sse, n)


def hinge_fit(pre: Prefix, breaks, lo: int, hi: int):
    """Continuous two-slope (hinge) fits ``y ~ a + b_l min(x - k, 0) + b_r max(x - k, 0)``.

    One fixed window ``[lo, hi]`` for every break ``k`` (so that the residuals compare
    models, not noise realizations).  Returns ``(a, b_l, b_r, sse)`` arrays (slopes per
    sample).

    >>> y = np.minimum(np.arange(50.0), 30.0)
    >>> a, bl, br, sse = hinge_fit(Prefix(y), np.array([29, 30, 31]), 10, 49)
    >>> int(np.argmin(sse)), [round(float(v), 9) + 0.0 for v in (a[1], bl[1], br[1])]
    (1, [30.0, 1.0, 0.0])
    """
    k = np.asarray(breaks, dtype=np.intp)
    if np.any((k <= lo) | (k >= hi)):
        raise ValueError(f"breaks must lie inside ({lo}, {hi})")
    lo = np.full_like(k, lo)
    hi = np.full_like(k, hi)
    kf = k.astype(float)
    cx, cxx, cy, cxy, cyy = pre._c

    def sums(a, b):
        n = (b - a + 1).astype(float)
        sx, sxx = cx[b + 1] - cx[a], cxx[b + 1] - cxx[a]
        sy, sxy = cy[b + 1] - cy[a], cxy[b + 1] - cxy[a]
        su = sx - kf * n
        return n, su, sxx - 2 * kf * sx + kf * kf * n, sy, sxy - kf * sy

    nl, sul, suul, syl, suyl = sums(lo, k)
    nr, sur, suur, syr, suyr = sums(k + 1, hi)
    A = np.zeros((k.size, 3, 3))
    A[:, 0, 0] = nl + nr
    A[:, 0, 1] = A[:, 1, 0] = sul
    A[:, 0, 2] = A[:, 2, 0] = sur
    A[:, 1, 1] = suul
    A[:, 2, 2] = suur
    rhs = np.stack([syl + syr, suyl, suyr], axis=1)
    theta = np.linalg.solve(A, rhs[:, :, None])[:, :, 0]
    syy = cyy[hi + 1] - cyy[lo]
    sse = np.maximum(syy - np.sum(theta * rhs, axis=1), 0.0)
    return theta[:, 0] + pre.ref, theta[:, 1], theta[:, 2], sse


def robust_noise_std(y: np.ndarray) -> float:
    """White-noise std from first differences: ``1.4826 MAD(diff y) / sqrt(2)``.

    The median removes a ramp's constant step; the MAD ignores a few jumps.

    >>> rng = np.random.default_rng(0)
    >>> round(robust_noise_std(np.linspace(0, 5, 20000) + rng.normal(0, 0.1, 20000)), 2)
    0.1
    """
    d = np.diff(np.asarray(y, dtype=float))
    if d.size == 0:
        return 0.0
    return float(1.4826 * np.median(np.abs(d - np.median(d))) / np.sqrt(2.0))


def _poly_sse(x: np.ndarray, y: np.ndarray, deg: int):
    c = np.polynomial.polynomial.polyfit(x, y, deg)
    return c, float(np.sum((y - np.polynomial.polynomial.polyval(x, c)) ** 2))


def left_value(y: np.ndarray, lo_min: int, hi: int, n_min: int, sigma: float, quad_sigma2: float):
    """Value at the end of a ramp ``y[.. hi]``: a line, or a parabola if significantly curved.

    Windows ending at ``hi`` of ``n_min, 2 n_min, 4 n_min, ...`` samples (not before
    ``lo_min``) are tried longest first; the longest on which a parabola is *not*
    significantly better (``SSE_line - SSE_parabola <= quad_sigma2 sigma^2``, an F-type
    test) gives a line, evaluated at ``hi``.  If all are curved, the concave parabola
    on the shortest window gives its maximum over the window (the vertex if inside:
    a parabolic sub-sample peak).  Returns ``(x_peak, value, model)``.

    >>> y = 5.0 - (np.arange(40.0) - 30.5) ** 2 * 0.01
    >>> x, v, m = left_value(y, 0, 39, 20, 0.001, 25.0)
    >>> round(x, 6), round(v, 6), m
    (30.5, 5.0, 'parabola')
    >>> left_value(np.arange(100.0), 0, 99, 20, 0.01, 25.0)[1:]
    (99.0, 'line')
    """
    n_max = hi - lo_min + 1
    if n_max < 3:
        return float(hi), float(y[hi]), "line"
    sizes = []
    n = min(n_min, n_max)
    while n < n_max:
        sizes.append(n)
        n *= 2
    sizes.append(n_max)
    y = np.asarray(y, dtype=float)
    first = None
    for n in reversed(sizes):
        x = np.arange(hi - n + 1, hi + 1, dtype=float) - hi
        yy = y[hi - n + 1 : hi + 1]
        c1, sse1 = _poly_sse(x, yy, 1)
        if n < 8:
            return float(hi), float(c1[0]), "line"
        c2, sse2 = _poly_sse(x, yy, 2)
        if sse1 - sse2 <= quad_sigma2 * sigma**2:
            return float(hi), float(c1[0]), "line"
        first = (x, c1, c2)
    x, c1, c2 = first
    if c2[2] >= 0:  # convex: no peak inside, the ramp end is the best estimate
        return float(hi), float(c1[0]), "line"
    cands = [x[0], 0.0]
    xv = -c2[1] / (2.0 * c2[2])
    if x[0] < xv < 0.0:
        cands.append(xv)
    vals = np.polynomial.polynomial.polyval(np.array(cands), c2)
    j = int(np.argmax(vals))
    return float(cands[j] + hi), float(vals[j]), "parabola"


def end_value(
    y: np.ndarray, lo_min: int, hi: int, sigma: float, gamma: float = 2.0, n0: int = 8
) -> tuple[int, float, float]:
    """Value at the end ``hi`` of a ramp that may bend: local line fits with an adaptive
    window (the intersection-of-confidence-intervals rule).

    Lines over windows ending at ``hi`` of ``n0, 2 n0, 4 n0, ...`` samples (not before
    ``lo_min``) give end values ``v_n`` with standard errors
    ``s_n = sigma sqrt((4 n - 2) / (n (n + 1)))``.  The window grows while the intervals
    ``[v_n - gamma s_n, v_n + gamma s_n]`` of all windows so far still intersect
    (Katkovnik's ICI rule, a Lepski-type bias/variance balance): on a straight ramp the
    longest window wins (least noise); where the ramp bends into the peak, as a grasp's
    pre-slip creep saturates the load at its friction limit, a longer window's line
    overshoots the end and is rejected.  Returns ``(n, value, standard_error)``.

    >>> x = np.arange(400.0)
    >>> n, v, _ = end_value(0.01 * x, 0, 399, 0.01)  # a straight ramp: the longest window
    >>> n, round(v, 9)
    (256, 3.99)
    >>> y = np.minimum(0.01 * x, 3.0)  # bent 100 samples before the end: no overshoot
    >>> n, v, _ = end_value(y, 0, 399, 0.01)
    >>> n <= 64, round(v, 6)
    (True, 3.0)
    """
    y = np.asarray(y, dtype=float)
    lower, upper, best = -np.inf, np.inf, None
    n = int(n0)
    while n <= hi - lo_min + 1:
        x = np.arange(1 - n, 1, dtype=float)
        c = np.polynomial.polynomial.polyfit(x, y[hi - n + 1 : hi + 1], 1)
        se = sigma * np.sqrt((4.0 * n - 2.0) / (n * (n + 1.0)))
        lower, upper = max(lower, c[0] - gamma * se), min(upper, c[0] + gamma * se)
        if lower > upper:
            break
        best = (n, float(c[0]), float(se))
        n *= 2
    return best if best is not None else (1, float(y[hi]), float(sigma))


def saturating_value(y: np.ndarray, lo: int, hi: int, n_tau: int = 48):
    """End value of a saturating creep ``y[lo .. hi] ~ c0 + c1 exp(-(x - lo) / T)``.

    A grasp loaded past its knee creeps towards its limit like a first-order lag; a line
    over that bend overshoots the end (a concave curve lies below its line fit at both
    ends), a short window near the end averages little noise.  For each ``T`` of a
    log-spaced grid (two samples to 20 window lengths: from a step to a line) the model
    is linear in ``(c0, c1)``; the ``T`` of least squares wins (refined between grid
    points), or a line if that fits better.  Returns ``(x_end, value, model)`` with
    ``value`` the fit at ``hi``.

    >>> x = np.arange(300.0)
    >>> y = 2.0 - 0.5 * np.exp(-x / 40.0)
    >>> _, v, model = saturating_value(y, 0, 299)
    >>> bool(abs(v - y[-1]) < 1e-8), model
    (True, 'saturating')
    >>> _, v, model = saturating_value(0.01 * x, 0, 299)  # a straight ramp stays a line
    >>> round(v, 9), model
    (2.99, 'line')
    """
    yy = np.asarray(y[lo : hi + 1], dtype=float)
    n = yy.size
    if n < 4:
        return float(hi), float(yy[-1]), "line"
    x = np.arange(n, dtype=float)
    ones = np.ones(n)

    def fit(log_tau: float) -> tuple[float, float]:
        g = np.exp(-x / np.exp(log_tau))
        A = np.stack([ones, g], axis=1)
        c, *_ = np.linalg.lstsq(A, yy, rcond=None)
        return float(np.sum((A @ c - yy) ** 2)), float(c[0] + c[1] * g[-1])

    grid = np.linspace(np.log(2.0), np.log(20.0 * n), n_tau)
    sse = np.array([fit(v)[0] for v in grid])
    j = int(np.argmin(sse))
    lo_b, hi_b = grid[max(j - 1, 0)], grid[min(j + 1, n_tau - 1)]
    best = minimize_scalar(lambda v: fit(v)[0], bounds=(lo_b, hi_b), method="bounded",
                           options={"xatol": 1e-4})  # fmt: skip
    log_tau = float(best.x) if best.fun <= sse[j] else float(grid[j])
    sse_exp, value = fit(log_tau)
    c_line, sse_line = _poly_sse(x, yy, 1)  # T -> infinity: a line
    if sse_line < sse_exp:
        return float(hi), float(c_line[0] + c_line[1] * x[-1]), "line"
    return float(hi), value, "saturating"
