"""Normalized limit-surface shapes for the affordance layer.

The affordance model scales one *shape* by the learned limits: the force limit
``F`` (from the f_slip GP) and the torque limit ``T`` (from the tau_slip GP).
A shape is a :class:`~affordance.limit_surface.LimitSurface` whose loads are
given in normalized coordinates ``(f / F, tau / T)``; it is the same at every grip
force for the linear ([Vina] Eq. 10), elliptic ([Bogaard] Fig. 2) and virtual
([Costanzo] Sec. II-A: the normalized curves depend only on the pressure shape)
surfaces.  The generalized safety margins ([Bogaard] Eq. 5) and the load ratio are
invariant under this per-axis scaling, so they are computed on the shape.

This module adds one shape the limit-surface package does not have: the
superellipse ``(f/F)^p + (tau/T)^p = 1`` with ``p`` fitted to combined-load slip
events (``p = 1`` is the linear bound, ``p = 2`` the ellipse), the "fitted"
surface of the affordance model.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import minimize_scalar

from affordance._validation import as_nonnegative, as_positive
from affordance.limit_surface import (
    EllipticLimitSurface,
    LimitSurface,
    LinearLimitSurface,
    VirtualLimitSurface,
)

__all__ = [
    "SHAPES",
    "SuperellipticLimitSurface",
    "fit_superellipse_exponent",
    "normalized_boundary",
    "unit_shape",
]

SHAPES = ("linear", "elliptic", "virtual", "fitted")


class SuperellipticLimitSurface(LimitSurface):
    """``(F / F_max)^p + (M / M_max)^p <= 1`` for ``p >= 1`` (convex).

    >>> ls = SuperellipticLimitSurface(2.0, 0.05, exponent=2.0)
    >>> round(float(ls.max_torque_at_force(1.2)), 6)   # same as the ellipse
    0.04
    """

    def __init__(self, max_force_N: float, max_torque_Nm: float, exponent: float = 2.0):
        self.max_force_N = float(as_positive("max_force_N", max_force_N))
        self.max_torque_Nm = float(as_positive("max_torque_Nm", max_torque_Nm))
        p = float(as_positive("exponent", exponent))
        if p < 1.0:
            raise ValueError(f"exponent must be >= 1 for a convex surface, got {p!r}")
        self.exponent = p

    def _torque_at_force(self, f):
        x = np.clip(f / self.max_force_N, 0.0, 1.0)
        return self.max_torque_Nm * (1.0 - x**self.exponent) ** (1.0 / self.exponent)

    def _force_at_torque(self, t):
        y = np.clip(t / self.max_torque_Nm, 0.0, 1.0)
        return self.max_force_N * (1.0 - y**self.exponent) ** (1.0 / self.exponent)

    def _load_ratio(self, f, t):
        p = self.exponent
        return ((f / self.max_force_N) ** p + (t / self.max_torque_Nm) ** p) ** (1.0 / p)

    def _gradient(self, f, t):
        p = self.exponent
        x, y = f / self.max_force_N, t / self.max_torque_Nm
        lam = np.maximum(self._load_ratio(f, t), 1e-300)
        g = lam ** (1.0 - p)
        return g * x ** (p - 1.0) / self.max_force_N, g * y ** (p - 1.0) / self.max_torque_Nm

    def __repr__(self) -> str:
        return (
            f"SuperellipticLimitSurface(max_force_N={self.max_force_N!r}, "
            f"max_torque_Nm={self.max_torque_Nm!r}, exponent={self.exponent!r})"
        )


def fit_superellipse_exponent(
    force_ratio, torque_ratio, *, bounds: tuple[float, float] = (1.0, 6.0)
) -> float:
    """Exponent ``p`` of the superellipse through normalized slip points.

    Minimizes the squared log load ratio ``sum log(((x^p + y^p)^(1/p))^2`` of slip
    events ``(x, y) = (f*/F, tau*/T)`` (each should lie on the boundary).

    >>> x = np.linspace(0.1, 0.9, 9)
    >>> y = (1 - x**3) ** (1 / 3)
    >>> round(fit_superellipse_exponent(x, y), 4)
    3.0
    """
    x = as_nonnegative("force_ratio", force_ratio).ravel()
    y = as_nonnegative("torque_ratio", torque_ratio).ravel()
    if x.shape != y.shape or x.size == 0:
        raise ValueError(
            f"force_ratio and torque_ratio must be non-empty and of equal length, "
            f"got {x.size} and {y.size}"
        )
    keep = (x + y) > 0
    x, y = x[keep], y[keep]

    def cost(p: float) -> float:
        lam = (x**p + y**p) ** (1.0 / p)
        return float(np.sum(np.log(lam) ** 2))

    res = minimize_scalar(cost, bounds=bounds, method="bounded", options={"xatol": 1e-8})
    return float(res.x)


def unit_shape(
    surface: str,
    *,
    exponent: float = 2.0,
    pressure: str = "uniform",
    contact_radius_m: float = 0.005,
) -> LimitSurface:
    """The normalized shape: a surface with ``max_force_N = max_torque_Nm = 1``.

    For the virtual surface the normalized curve does not depend on mu, the grip force
    or the radius ([Costanzo] Sec. II-A), so it is traced once and normalized.

    >>> unit_shape("linear").max_torque_at_force(0.25)
    np.float64(0.75)
    """
    if surface == "linear":
        return LinearLimitSurface(1.0, 1.0)
    if surface == "elliptic":
        return EllipticLimitSurface(1.0, 1.0)
    if surface == "fitted":
        return SuperellipticLimitSurface(1.0, 1.0, exponent=exponent)
    if surface == "virtual":
        return _NormalizedVirtual(
            VirtualLimitSurface(1.0, 1.0, contact_radius_m, pressure=pressure)
        )
    raise ValueError(f"surface must be one of {SHAPES}, got {surface!r}")


def normalized_boundary(shape: LimitSurface):
    """``h(m)``: the unit shape's force capacity at normalized torque ``m`` in [0, 1].

    Closed forms for the linear (``1 - m``), elliptic (``sqrt(1 - m^2)``) and superelliptic
    (``(1 - m^p)^(1/p)``) shapes; otherwise the shape's own ``max_force_at_torque``.

    >>> h = normalized_boundary(unit_shape("elliptic"))
    >>> float(h(np.array([0.6]))[0])
    0.8
    """
    if isinstance(shape, LinearLimitSurface):
        return lambda m: 1.0 - m
    if isinstance(shape, EllipticLimitSurface):
        return lambda m: np.sqrt(1.0 - m * m)
    if isinstance(shape, SuperellipticLimitSurface):
        p = shape.exponent
        return lambda m: (1.0 - m**p) ** (1.0 / p)
    return lambda m: np.asarray(shape.max_force_at_torque(m), dtype=float)


class _NormalizedVirtual(LimitSurface):
    """A virtual limit surface seen in normalized coordinates (f / F_max, tau / M_max)."""

    def __init__(self, vls: VirtualLimitSurface):
        self._vls = vls
        self._F = float(vls.max_force_N)
        self._T = float(vls.max_torque_Nm)
        self.max_force_N = 1.0
        self.max_torque_Nm = 1.0

    def _torque_at_force(self, f):
        return np.asarray(self._vls.max_torque_at_force(f * self._F)) / self._T

    def _force_at_torque(self, t):
        return np.asarray(self._vls.max_force_at_torque(t * self._T)) / self._F

    def _load_ratio(self, f, t):
        return np.asarray(self._vls.load_ratio(f * self._F, t * self._T))

    def _gradient(self, f, t):
        g_f, g_t = self._vls._gradient(f * self._F, t * self._T)
        return np.asarray(g_f) * self._F, np.asarray(g_t) * self._T

    def __repr__(self) -> str:
        return f"unit_shape('virtual') of {self._vls!r}"
