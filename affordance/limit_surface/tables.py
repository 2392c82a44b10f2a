"""Monotone cubic-Hermite tables in ``u = ln c~`` with fast inversion.

The virtual limit surface needs the inverse of monotone functions of the CoR
([Costanzo] Sec. II-C: find ``c~`` from a measured wrench).  A table of values and
exact derivatives on a uniform grid in ``u`` gives a C1 cubic-Hermite
interpolant; inverting it takes a bisection for the cell, a linear guess and
two Newton steps on the cubic, both as vectorized numpy and as a plain-Python
scalar path (no array allocation, for per-sample control loops).  Beyond the
grid the function is continued linearly with the end slope, which is the exact
asymptote of ``ln f~`` and ``ln tau~`` at both ends to the table's precision.
"""

from __future__ import annotations

import bisect
import functools
import math

import numpy as np

from affordance.limit_surface.approximators import CorApproximator

__all__ = ["CorTables", "HermiteTable", "cor_tables"]

U_MIN = math.log(1e-5)
U_MAX = math.log(1e5)
N_GRID = 1025


def _unit(x):
    """Clip to [0, 1] (``np.clip`` has a large per-call overhead on small arrays)."""
    return np.minimum(np.maximum(x, 0.0), 1.0)


class HermiteTable:
    """Cubic-Hermite interpolant of a strictly monotone ``y(u)`` on a uniform grid.

    >>> u = np.linspace(0.0, 1.0, 11)
    >>> tab = HermiteTable(0.0, 0.1, u**3 + u, 3 * u**2 + 1)
    >>> round(float(tab.eval(np.array(0.55))[0]), 12), round(tab.invert_scalar(0.55**3 + 0.55), 9)
    (0.716375, 0.55)
    """

    def __init__(self, u0: float, h: float, y: np.ndarray, dy: np.ndarray) -> None:
        self.u0, self.h, self.n = float(u0), float(h), len(y)
        self.y = np.asarray(y, dtype=float)
        self.dy = np.asarray(dy, dtype=float)
        self.sign = 1.0 if self.y[-1] > self.y[0] else -1.0
        self._ys = (self.sign * self.y).tolist()
        self._yl = self.y.tolist()
        self._dyl = self.dy.tolist()
        self.u_max = self.u0 + self.h * (self.n - 1)
        # per-cell power-basis coefficients of the Hermite cubic in t in [0, 1] (Horner)
        y0, y1 = self.y[:-1], self.y[1:]
        m0, m1 = self.h * self.dy[:-1], self.h * self.dy[1:]
        a2 = 3.0 * (y1 - y0) - 2.0 * m0 - m1
        a3 = 2.0 * (y0 - y1) + m0 + m1
        self._coef = np.column_stack([y0, m0, a2, a3])
        self._coefl = [tuple(row) for row in self._coef.tolist()]

    # -- evaluation ---------------------------------------------------------------------
    def eval(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(y(u), dy/du)``, vectorized."""
        x = (np.asarray(u, dtype=float) - self.u0) / self.h
        i = np.minimum(np.maximum(np.floor(x), 0), self.n - 2).astype(np.intp)
        t = _unit(x - i)
        val, der = self._cubic(i, t)
        lo, hi = x < 0, x > self.n - 1
        if lo.any() or hi.any():
            du_lo = np.asarray(u, dtype=float) - self.u0
            du_hi = np.asarray(u, dtype=float) - self.u_max
            val = np.where(lo, self.y[0] + self.dy[0] * du_lo, val)
            val = np.where(hi, self.y[-1] + self.dy[-1] * du_hi, val)
            der = np.where(lo, self.dy[0], np.where(hi, self.dy[-1], der))
        return val, der

    def _cubic(self, i, t):
        c = self._coef[i]
        a0, a1, a2, a3 = c[..., 0], c[..., 1], c[..., 2], c[..., 3]
        val = ((a3 * t + a2) * t + a1) * t + a0
        der = (3.0 * a3 * t + 2.0 * a2) * t + a1
        return val, der / self.h

    def eval_scalar(self, u: float) -> tuple[float, float]:
        """``(y(u), dy/du)`` for one float, in plain Python."""
        x = (u - self.u0) / self.h
        if x <= 0.0:
            return self._yl[0] + self._dyl[0] * (u - self.u0), self._dyl[0]
        if x >= self.n - 1:
            return self._yl[-1] + self._dyl[-1] * (u - self.u_max), self._dyl[-1]
        i = int(x)
        return self._cubic_scalar(i, x - i)

    def _cubic_scalar(self, i: int, t: float) -> tuple[float, float]:
        a0, a1, a2, a3 = self._coefl[i]
        return ((a3 * t + a2) * t + a1) * t + a0, ((3.0 * a3 * t + 2.0 * a2) * t + a1) / self.h

    # -- inversion ----------------------------------------------------------------------
    def invert(self, target: np.ndarray) -> np.ndarray:
        """``u`` with ``y(u) = target``, vectorized."""
        yt = np.asarray(target, dtype=float)
        ys = self.sign * yt
        arr = self.sign * self.y
        i = np.minimum(np.maximum(np.searchsorted(arr, ys, side="right") - 1, 0), self.n - 2)
        y0, y1 = self.y[i], self.y[i + 1]
        t = _unit((yt - y0) / (y1 - y0))
        c = self._coef[i]
        a0, a1, a2, a3 = c[..., 0], c[..., 1], c[..., 2], c[..., 3]
        for _ in range(2):  # Newton on the cubic, in t
            val = ((a3 * t + a2) * t + a1) * t + a0 - yt
            t = _unit(t - val / ((3.0 * a3 * t + 2.0 * a2) * t + a1))
        u = self.u0 + self.h * (i + t)
        u = np.where(ys < arr[0], self.u0 + (yt - self.y[0]) / self.dy[0], u)
        return np.where(ys > arr[-1], self.u_max + (yt - self.y[-1]) / self.dy[-1], u)

    def invert_scalar(self, target: float) -> float:
        """``u`` with ``y(u) = target`` for one float, in plain Python."""
        ys = self.sign * target
        if ys <= self._ys[0]:
            return self.u0 + (target - self._yl[0]) / self._dyl[0]
        if ys >= self._ys[-1]:
            return self.u_max + (target - self._yl[-1]) / self._dyl[-1]
        i = bisect.bisect_right(self._ys, ys) - 1
        a0, a1, a2, a3 = self._coefl[i]
        t = (target - a0) / (self._yl[i + 1] - a0)
        for _ in range(2):  # Newton on the cubic, in t
            t -= (((a3 * t + a2) * t + a1) * t + a0 - target) / ((3.0 * a3 * t + 2.0 * a2) * t + a1)
            t = 0.0 if t < 0.0 else (1.0 if t > 1.0 else t)
        return self.u0 + self.h * (i + t)


class CorTables:
    """Hermite tables of ``ln f~``, ``ln tau~`` and their combinations for one shape."""

    def __init__(self, approximator: CorApproximator) -> None:
        u = np.linspace(U_MIN, U_MAX, N_GRID)
        c = np.exp(u)
        self.approximator = approximator
        self.u0, self.h = U_MIN, float(u[1] - u[0])
        lf, dlf, _ = approximator.log_force(c)
        lt, dlt, _ = approximator.log_torque(c)
        self._lf, self._dlf, self._lt, self._dlt = lf, dlf, lt, dlt
        self.log_force = HermiteTable(self.u0, self.h, lf, dlf)
        self.log_torque = HermiteTable(self.u0, self.h, lt, dlt)
        self.ratio = self.grip(0.0)

    @functools.lru_cache(maxsize=16)  # noqa: B019 (tables live as long as the process)
    def grip(self, gamma: float) -> HermiteTable:
        """Table of ``ln tau~ - (1 + gamma) ln f~`` (decreasing in ``u``)."""
        g = 1.0 + gamma
        return HermiteTable(self.u0, self.h, self._lt - g * self._lf, self._dlt - g * self._dlf)


@functools.lru_cache(maxsize=64)
def cor_tables(approximator: CorApproximator) -> CorTables:
    """Cached :class:`CorTables` per approximator."""
    return CorTables(approximator)
