"""Vectorized closed forms of the unit shapes for the batch query (linear, elliptic, fitted).

:meth:`affordance.query.AffordanceModel.query` evaluates the load ratio, its gradient, the
capacities ``M_max(x)`` / ``F_max(y)``, the safety margins ([Bogaard] Eq. 5) and the Newton
solve of the minimum grip force on 1e5 queries at once.  Going through the generic
:class:`~affordance.limit_surface.LimitSurface` API validates and copies every argument;
here the same formulas as the scalar fast path (:mod:`affordance.query.fast`) run as plain
numpy ufuncs on already validated arrays.  The virtual shape has no closed form and keeps
the generic path (:class:`GenericOps`).  The tests hold both to the scalar path at 1e-9.
"""

from __future__ import annotations

import numpy as np

from affordance.limit_surface.base import BOUNDARY_RTOL

__all__ = ["GenericOps", "margins", "min_grip", "shape_ops"]

#: A Newton step below this leaves an error ~ step^2, under 1e-14 in log g.
_STEP_DONE = 1e-7


class _ClosedForm:
    def lam_grad(self, x, y):
        """``(lam, lam_x, lam_y)``: the load ratio and its gradient at the ray hit."""
        lam = self.lam(x, y)
        return (lam, *self.grad_hit(x, y, lam))


class _LinearOps(_ClosedForm):
    """``lam = x + y``: [Vina] Eq. 10 in normalized coordinates."""

    @staticmethod
    def lam(x, y):
        return x + y

    @staticmethod
    def grad_hit(x, y, lam):
        """Gradient of lam at the ray hit ``(x, y) / lam``: (1, 1) everywhere (scalars)."""
        return 1.0, 1.0

    @staticmethod
    def m_max(x):
        return np.maximum(1.0 - x, 0.0)

    @staticmethod
    def f_max(y):
        return np.maximum(1.0 - y, 0.0)

    @staticmethod
    def h(m):
        return 1.0 - m


class _EllipticOps(_ClosedForm):
    """``lam = hypot(x, y)`` ([Bogaard] Fig. 2)."""

    @staticmethod
    def lam(x, y):
        return np.hypot(x, y)

    @staticmethod
    def grad_hit(x, y, lam):
        pos = lam > 0
        safe = np.where(pos, lam, 1.0)
        return np.where(pos, x / safe, 0.0), np.where(pos, y / safe, 1.0)

    @staticmethod
    def m_max(x):
        return np.sqrt(np.maximum((1.0 - x) * (1.0 + x), 0.0))

    @staticmethod
    def f_max(y):
        return np.sqrt(np.maximum((1.0 - y) * (1.0 + y), 0.0))

    @staticmethod
    def h(m):
        return np.sqrt(1.0 - m * m)


class _SuperellipticOps(_ClosedForm):
    """``lam = (x^p + y^p)^(1/p)``, the fitted shape."""

    def __init__(self, p: float):
        self.p = float(p)

    def lam(self, x, y):
        p = self.p
        return (x**p + y**p) ** (1.0 / p)

    def grad_hit(self, x, y, lam):
        p = self.p
        pos = lam > 0
        g = np.where(pos, lam, 1.0) ** (1.0 - p)
        return np.where(pos, g * x ** (p - 1.0), 0.0), np.where(pos, g * y ** (p - 1.0), 1.0)

    def m_max(self, x):
        p = self.p
        return np.maximum(1.0 - np.minimum(x, 1.0) ** p, 0.0) ** (1.0 / p)

    def f_max(self, y):
        p = self.p
        return np.maximum(1.0 - np.minimum(y, 1.0) ** p, 0.0) ** (1.0 / p)

    def h(self, m):
        p = self.p
        return (1.0 - m**p) ** (1.0 / p)


class GenericOps(_ClosedForm):
    """The same operations through a :class:`LimitSurface` unit shape (the public API)."""

    def __init__(self, shape, h):
        self.shape = shape
        self.h = h

    def lam(self, x, y):
        return np.asarray(self.shape.load_ratio(x, y), dtype=float)

    def grad_hit(self, x, y, lam):
        n_f, n_t = self.shape.boundary_normal(x, y)
        return np.broadcast_arrays(np.asarray(n_f, dtype=float), np.asarray(n_t, dtype=float))

    def m_max(self, x):
        return np.asarray(self.shape.max_torque_at_force(x), dtype=float)

    def f_max(self, y):
        return np.asarray(self.shape.max_force_at_torque(y), dtype=float)


class _VirtualOps(GenericOps):
    """The virtual shape: load ratio and gradient from one table lookup of the ray.

    :meth:`VirtualLimitSurface._hit` gives the CoR parameter of the load's ray and the
    boundary point on it; the load ratio and the normal (0-homogeneous, the same at the
    load and at its ray hit) follow from that one lookup instead of three.
    """

    def __init__(self, shape, h):
        super().__init__(shape, h)
        self._vls = shape._vls

    def lam_grad(self, x, y):
        both, fl, tl, dlf, dlt = self._vls._hit(x, y)
        lam = np.where(both, (x + y) / (fl + tl), x + y)
        den = np.where(both, dlf - dlt, 1.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            g_x = np.where(both, -dlt / (fl * den), np.where(y > 0, 0.0, 1.0))
            g_y = np.where(both, dlf / (tl * den), np.where(y > 0, 1.0, 0.0))
        zero = lam <= 0.0  # a zero load gets the pure-torque ray, as ray_hit does
        return lam, np.where(zero, 0.0, g_x), np.where(zero, 1.0, g_y)


def shape_ops(surface: str, exponent: float, shape, h):
    """Vectorized operations of the unit shape (closed form where one exists)."""
    if surface == "linear":
        return _LinearOps()
    if surface == "elliptic":
        return _EllipticOps()
    if surface == "fitted":
        return _SuperellipticOps(exponent)
    if surface == "virtual" and hasattr(getattr(shape, "_vls", None), "_hit"):
        return _VirtualOps(shape, h)
    return GenericOps(shape, h)


def margins(x, y, lam, mm, ff):
    """``(R_y, R_x)`` of [Bogaard] Eq. 5 on the unit shape.

    ``lam`` is the load ratio, ``mm = M_max(x)`` and ``ff = F_max(y)`` the capacities.
    """
    inside = lam < 1.0 - BOUNDARY_RTOL
    outside = lam > 1.0 + BOUNDARY_RTOL
    with np.errstate(divide="ignore", invalid="ignore"):
        r_y = np.where(mm > 0, np.clip(1.0 - y / mm, 0.0, 1.0), 0.0)
        r_x = np.where(ff > 0, np.clip(1.0 - x / ff, 0.0, 1.0), 0.0)
    radial = np.where(outside, 1.0 - lam, 0.0)
    return np.where(inside, r_y, radial), np.where(inside, r_x, radial)


def min_grip(ops, f, tau, a_f, a_t, k: float, target: float, start=None) -> np.ndarray:
    """Smallest g with ``lam(f / (a_f g), tau / (a_t g^k)) = target``, Newton on log g.

    ``a_f``, ``a_t`` are the lower bounds per newton of grip (force) and per N^k (torque).
    The load ratio is a gauge, so d log(lam) / d log(g) = -(x lam_x + k y lam_y) / lam lies
    in [-k, -1] and Newton from log(lam(1) / target) / ((1 + k) / 2) converges in a few
    steps.  ``start = (g, lam, slope)``, the load ratio and its log-log slope at the
    query's own grip, replaces that start by one exact Newton step from ``g`` (no shape
    evaluation: the query already has them).  Each query
    stops on its own once its step is below ``_STEP_DONE`` = 1e-7 (quadratic convergence:
    the next step would be below 1e-14); only the queries still moving are iterated.
    """
    out = np.where((f == 0) & (tau == 0), 0.0, np.inf)
    live = np.flatnonzero((a_f > 0) & (a_t > 0) & ~((f == 0) & (tau == 0)))
    if live.size == 0:
        return out
    fl, tl, af, at = f[live], tau[live], a_f[live], a_t[live]
    if start is None:
        t = np.log(ops.lam(fl / af, tl / at) / target) / (0.5 * (1.0 + k))
    else:
        g0, lam0, slope0 = (np.broadcast_to(v, f.shape)[live] for v in start)
        t = np.log(g0) + (np.log(lam0) - np.log(target)) / slope0
    t_all, idx = t, None  # idx: positions in t_all of the queries still iterated
    log_target = np.log(target)
    for _ in range(50):
        g = np.exp(t)
        x = fl / (af * g)
        y = tl / (at * g**k)
        lam, gx, gy = ops.lam_grad(x, y)
        slope = -(x * gx + k * y * gy) / lam
        step = (np.log(lam) - log_target) / slope
        t -= step
        # Quadratic convergence: after a step below 1e-7 the next is ~(k - 1) step^2 / 2 <
        # 1e-14, below the 1e-13 at which the scalar path stops: converged.
        moving = np.abs(step) >= _STEP_DONE
        n_moving = int(np.count_nonzero(moving))
        if n_moving == 0:
            break
        if n_moving < moving.size:  # drop the converged queries
            if idx is None:
                t_all = t
                idx = np.flatnonzero(moving)
            else:
                t_all[idx] = t
                idx = idx[moving]
            fl, tl, af, at, t = fl[moving], tl[moving], af[moving], at[moving], t[moving]
    if idx is not None:
        t_all[idx] = t
    else:
        t_all = t
    out[live] = np.exp(t_all)
    return out
