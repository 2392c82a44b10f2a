"""The linear limit surface of [Vina] (Eqs. 4, 9, 10).

Joining the pure-force and pure-torque slip points gives the conservative bound

    f_t / f_slip + |tau_n| / tau_slip <= 1,

[Vina] Eq. 10 (``f_t < -(f_slip / tau_slip) tau_n + f_slip``), which with
``f_slip = mu_s f_n`` and ``tau_slip = beta_s f_n`` is Eq. 4.
"""

from __future__ import annotations

import numpy as np

from affordance._validation import as_positive
from affordance.limit_surface.base import LimitSurface

__all__ = ["LinearLimitSurface"]


class LinearLimitSurface(LimitSurface):
    """``F / F_max + M / M_max <= 1`` ([Vina] Eq. 10).

    Parameters
    ----------
    max_force_N : float
        ``f_slip``, the pure-force intercept (> 0).
    max_torque_Nm : float
        ``tau_slip``, the pure-torque intercept (> 0).

    Examples
    --------
    >>> ls = LinearLimitSurface(5.0, 0.02)
    >>> float(ls.max_torque_at_force(2.5)), float(ls.load_ratio(2.5, 0.01))
    (0.01, 1.0)
    >>> [round(float(r), 6) for r in ls.safety_margins(1.0, 0.004)]
    [0.75, 0.75]
    >>> [round(float(r), 6) for r in ls.safety_margins(5.0, 0.01)]  # outside: 1 - lambda
    [-0.5, -0.5]
    """

    def __init__(self, max_force_N: float, max_torque_Nm: float) -> None:
        self.max_force_N = float(as_positive("max_force_N", max_force_N, ndim=0))
        self.max_torque_Nm = float(as_positive("max_torque_Nm", max_torque_Nm, ndim=0))

    def _torque_at_force(self, f: np.ndarray) -> np.ndarray:
        return self.max_torque_Nm * (1.0 - f / self.max_force_N)

    def _force_at_torque(self, t: np.ndarray) -> np.ndarray:
        return self.max_force_N * (1.0 - t / self.max_torque_Nm)

    def _load_ratio(self, f: np.ndarray, t: np.ndarray) -> np.ndarray:
        return f / self.max_force_N + t / self.max_torque_Nm

    def _gradient(self, f: np.ndarray, t: np.ndarray):
        shape = np.broadcast(f, t).shape
        return np.full(shape, 1.0 / self.max_force_N), np.full(shape, 1.0 / self.max_torque_Nm)
