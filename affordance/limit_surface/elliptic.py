"""The elliptic limit surface of [Bogaard] (Sec. II-C, III-A, Fig. 2).

At one grip force the slip boundary of a soft finger is close to the ellipse
(Howe and Cutkosky, [Bogaard] refs. [12], [13])

    (f_t / F_max)^2 + (|tau_n| / M_max)^2 <= 1.
"""

from __future__ import annotations

import numpy as np

from affordance._validation import as_positive
from affordance.limit_surface.base import BOUNDARY_RTOL, LimitSurface, as_load

__all__ = ["EllipticLimitSurface"]


class EllipticLimitSurface(LimitSurface):
    """``(F / F_max)^2 + (M / M_max)^2 <= 1`` ([Bogaard] Fig. 2).

    Parameters
    ----------
    max_force_N : float
        Semi-axis along the tangential force (> 0).
    max_torque_Nm : float
        Semi-axis along the torque (> 0).

    Examples
    --------
    >>> ls = EllipticLimitSurface(5.0, 0.02)
    >>> round(float(ls.max_torque_at_force(3.0)), 12)
    0.016
    >>> [round(float(r), 6) for r in ls.safety_margins(3.0, 0.008)]
    [0.5, 0.345346]
    >>> round(float(ls.load_ratio(6.0, 0.016)), 6)  # outside
    1.442221
    """

    def __init__(self, max_force_N: float, max_torque_Nm: float) -> None:
        self.max_force_N = float(as_positive("max_force_N", max_force_N, ndim=0))
        self.max_torque_Nm = float(as_positive("max_torque_Nm", max_torque_Nm, ndim=0))

    def _torque_at_force(self, f: np.ndarray) -> np.ndarray:
        x = f / self.max_force_N
        return self.max_torque_Nm * np.sqrt((1.0 - x) * (1.0 + x))

    def _force_at_torque(self, t: np.ndarray) -> np.ndarray:
        y = t / self.max_torque_Nm
        return self.max_force_N * np.sqrt((1.0 - y) * (1.0 + y))

    def _load_ratio(self, f: np.ndarray, t: np.ndarray) -> np.ndarray:
        return np.hypot(f / self.max_force_N, t / self.max_torque_Nm)

    def _gradient(self, f: np.ndarray, t: np.ndarray):
        return f / self.max_force_N**2, t / self.max_torque_Nm**2

    def safety_margins(self, force_N, torque_Nm):
        """``(R_y, R_x)`` as :meth:`LimitSurface.safety_margins`, in closed form.

        Inside, with ``x = F / F_max`` and ``y = M / M_max``:
        ``R_y = 1 - y / sqrt(1 - x^2)``, ``R_x = 1 - x / sqrt(1 - y^2)``.  Evaluated in
        cache-sized blocks with in-place ufuncs (this is the controller's hot path).
        """
        f, t = as_load(force_N, torque_Nm)
        shape = f.shape
        f, t = f.reshape(-1), t.reshape(-1)
        n = f.size
        r_y, r_x = np.empty(n), np.empty(n)
        c = max(min(_BLOCK, n), 1)
        x, y, lam = np.empty(c), np.empty(c), np.empty(c)
        held, out = np.empty(c, dtype=bool), np.empty(c, dtype=bool)
        a, b = 1.0 / self.max_force_N, 1.0 / self.max_torque_Nm
        # outside the roots may be NaN / the ratios inf: those entries are replaced below
        with np.errstate(invalid="ignore", divide="ignore"):
            for s in range(0, n, c):
                e = min(s + c, n)
                k = e - s
                np.multiply(f[s:e], a, out=x[:k])
                np.multiply(t[s:e], b, out=y[:k])
                _margins_block(x[:k], y[:k], r_y[s:e], r_x[s:e], lam[:k], held[:k], out[:k])
        if not shape:
            return r_y[0], r_x[0]
        return r_y.reshape(shape), r_x.reshape(shape)


_BLOCK = 16384


def _margins_block(x, y, r_y, r_x, lam, not_inside, outside) -> None:
    np.multiply(x, x, out=r_y)
    np.multiply(y, y, out=r_x)
    np.add(r_y, r_x, out=lam)
    np.sqrt(lam, out=lam)
    for r, num in ((r_y, y), (r_x, x)):  # r = 1 - num / sqrt(1 - other^2), in [0, 1]
        np.subtract(1.0, r, out=r)
        np.sqrt(r, out=r)
        np.divide(num, r, out=r)
        np.subtract(1.0, r, out=r)
        np.maximum(r, 0.0, out=r)
        np.minimum(r, 1.0, out=r)
    np.subtract(1.0, lam, out=lam)  # the radial margin 1 - lambda
    np.less(lam, BOUNDARY_RTOL, out=not_inside)  # outside or on the boundary
    np.less(lam, -BOUNDARY_RTOL, out=outside)
    np.multiply(lam, outside, out=lam)  # 1 - lambda outside, exactly 0 on the boundary
    np.copyto(r_y, lam, where=not_inside)
    np.copyto(r_x, lam, where=not_inside)
