"""The limit-surface interface: one grip force, the (f_t, |tau_n|) plane.

A limit surface (LS) is the boundary of the loads a contact holds without
slipping, at one grip force ([Vina] Fig. 4, [Bogaard] Fig. 2, [Costanzo] Sec.
II-A).  Every surface here is a convex, down-closed region of the quadrant
``f_t >= 0``, ``|tau_n| >= 0`` bounded by a decreasing curve from
``(max_force_N, 0)`` to ``(0, max_torque_Nm)``.  Forces enter as tangential
magnitudes (must be >= 0), torques as signed values of which only ``|tau|``
counts.  All methods are vectorized over loads (numpy broadcasting; scalars in,
scalars out).

Conventions
-----------
*Load ratio* ``lambda(F, M)``: the load as a fraction of the boundary along its
ray from the origin, i.e. ``(F, M) / lambda`` lies on the boundary.  It is 0 at
no load, 1 on the boundary, > 1 outside, positively homogeneous of degree 1 and
nondecreasing in ``F`` and ``M`` (the gauge function of the region).

*Ray hit*: ``(F, M) / lambda``, the boundary point on the load's ray.  A zero
load has no ray; it is given the pure-torque direction, hitting
``(0, max_torque_Nm)``.

*Boundary normal*: the gradient of ``lambda`` at the ray hit,
``(d lambda / dF [1/N], d lambda / dM [1/(N m)])``.  It is the outward normal
scaled so that ``normal . hit = 1``; near the boundary ``lambda ~ normal . load``.
Its ratio ``n_F / n_M`` is a length: for the virtual LS it is the CoR offset
``c`` (the normal of the LS is the twist, [Costanzo] Eq. 4).

*Generalized safety margin* ([Bogaard] Eq. 5, Fig. 2): inside the surface
(``lambda <= 1``) ``R_y = (M_max(F) - M) / M_max(F)`` and
``R_x = (F_max(M) - F) / F_max(M)`` exactly as in the paper, both in [0, 1], 1 at
no load.  Outside (``lambda > 1``), where ``M_max(F)`` may vanish (``F > F_max``)
and the paper's ratio is undefined or unbounded, both margins are the *radial
margin* ``1 - lambda`` (< 0): minus the overload along the load's ray (-0.2: the
load is 20 % beyond the boundary in its own direction).  On the boundary all
three are 0, so each margin is continuous across it; the only discontinuities
are the paper's own, at the intercepts (``R_y = 1`` on the open segment
``M = 0, F < F_max`` but 0 at ``(F_max, 0)``; likewise ``R_x`` at
``(0, M_max)``).  Both are finite everywhere, nonincreasing in ``F`` and ``M``
and nondecreasing as the surface grows.  Loads within a relative 1e-9 of the
boundary count as on it (``contains`` is True, margins are 0).
"""

from __future__ import annotations

import abc

import numpy as np

from affordance._validation import as_finite, as_nonnegative

__all__ = ["BOUNDARY_RTOL", "LimitSurface"]

BOUNDARY_RTOL = 1e-9


def _out(x: np.ndarray):
    """0-d arrays become numpy scalars."""
    return x[()] if isinstance(x, np.ndarray) and x.ndim == 0 else x


def as_load(force_N, torque_Nm) -> tuple[np.ndarray, np.ndarray]:
    """Validated, broadcast ``(f_t >= 0, |tau_n|)`` float arrays."""
    f = as_nonnegative("force_N", force_N)
    t = np.abs(as_finite("torque_Nm", torque_Nm))
    try:
        return np.broadcast_arrays(f, t)
    except ValueError as exc:
        raise ValueError(
            f"force_N and torque_Nm must broadcast together, got shapes {f.shape} and {t.shape}"
        ) from exc


def _unit(x):
    """Clip to [0, 1] (``np.clip`` has a large per-call overhead on small arrays)."""
    return np.minimum(np.maximum(x, 0.0), 1.0)


class LimitSurface(abc.ABC):
    """Abstract limit surface in the ``(f_t, |tau_n|)`` plane at one grip force.

    Subclasses set ``max_force_N`` and ``max_torque_Nm`` and implement the four
    private kernels on validated nonnegative arrays.
    """

    max_force_N: float
    max_torque_Nm: float

    # -- kernels (validated arrays) -------------------------------------------------------
    @abc.abstractmethod
    def _torque_at_force(self, f: np.ndarray) -> np.ndarray:
        """``M_max(F)`` for ``0 <= F <= F_max``."""

    @abc.abstractmethod
    def _force_at_torque(self, t: np.ndarray) -> np.ndarray:
        """``F_max(M)`` for ``0 <= M <= M_max``."""

    @abc.abstractmethod
    def _load_ratio(self, f: np.ndarray, t: np.ndarray) -> np.ndarray:
        """The gauge ``lambda(F, M)``."""

    @abc.abstractmethod
    def _gradient(self, f: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``grad lambda`` at boundary points ``(f, t)``."""

    # -- public API ---------------------------------------------------------------------
    def max_torque_at_force(self, force_N):
        """``M_max(F)``: the largest torque held with tangential force ``F`` (0 beyond F_max)."""
        f = as_nonnegative("force_N", force_N)
        inside = f < self.max_force_N
        out = np.zeros_like(f)
        out[inside] = self._torque_at_force(f[inside])
        return _out(out)

    def max_force_at_torque(self, torque_Nm):
        """``F_max(M)``: the largest tangential force held with torque ``|M|`` (0 beyond M_max)."""
        t = np.abs(as_finite("torque_Nm", torque_Nm))
        inside = t < self.max_torque_Nm
        out = np.zeros_like(t)
        out[inside] = self._force_at_torque(t[inside])
        return _out(out)

    def load_ratio(self, force_N, torque_Nm):
        """``lambda``: the load as a fraction of the boundary along its ray (1 on it)."""
        f, t = as_load(force_N, torque_Nm)
        return _out(self._load_ratio(f, t))

    def contains(self, force_N, torque_Nm):
        """True where the load is held: inside or on the boundary (within 1e-9)."""
        f, t = as_load(force_N, torque_Nm)
        return _out(self._load_ratio(f, t) <= 1.0 + BOUNDARY_RTOL)

    def ray_hit(self, force_N, torque_Nm):
        """``(F, M) / lambda``: the boundary point on the load's ray.

        A zero load is given the pure-torque ray (hit ``(0, max_torque_Nm)``).
        """
        f, t = as_load(force_N, torque_Nm)
        return tuple(_out(x) for x in self._ray_hit(f, t))

    def _ray_hit(self, f: np.ndarray, t: np.ndarray):
        lam = self._load_ratio(f, t)
        zero = lam <= 0.0
        safe = np.where(zero, 1.0, lam)
        fh = np.where(zero, 0.0, f / safe)
        th = np.where(zero, self.max_torque_Nm, t / safe)
        return fh, th

    def boundary_normal(self, force_N, torque_Nm):
        """``grad lambda`` at the ray hit: ``(n_F [1/N], n_M [1/(N m)])``, ``n . hit = 1``."""
        f, t = as_load(force_N, torque_Nm)
        return tuple(_out(x) for x in self._gradient(*self._ray_hit(f, t)))

    def boundary_slope(self, force_N):
        """``dM_max/dF`` [m] at ``0 <= F <= F_max`` (``-inf`` where the tangent is vertical)."""
        f = as_nonnegative("force_N", force_N)
        if np.any(f > self.max_force_N):
            raise ValueError(
                f"force_N must be <= max_force_N = {self.max_force_N!r}, "
                f"got {f[f > self.max_force_N].ravel()[:3]}"
            )
        m = np.zeros_like(f)
        inner = f < self.max_force_N
        m[inner] = self._torque_at_force(f[inner])
        g_f, g_m = self._gradient(f, m)
        g_f, g_m = np.broadcast_arrays(g_f, g_m)
        slope = np.full(f.shape, -np.inf)
        np.divide(-g_f, g_m, out=slope, where=g_m > 0)
        slope += 0.0  # no -0.0
        return _out(slope)

    def safety_margins(self, force_N, torque_Nm):
        """The generalized safety margin ``(R_y, R_x)`` ([Bogaard] Eq. 5; see module notes).

        ``R_y`` is the torque margin ``(M_max(F) - M) / M_max(F)``, ``R_x`` the force
        margin ``(F_max(M) - F) / F_max(M)``; 1 at no load, 0 on the boundary and
        ``1 - lambda < 0`` outside.

        >>> from affordance.limit_surface import LinearLimitSurface
        >>> ls = LinearLimitSurface(5.0, 0.02)
        >>> [round(float(r), 6) for r in ls.safety_margins(2.0, 0.006)]  # inside: Eq. 5
        [0.5, 0.428571]
        >>> [round(float(r), 6) for r in ls.safety_margins(6.0, 0.0)]  # F > F_max: 1 - lambda
        [-0.2, -0.2]
        """
        f, t = as_load(force_N, torque_Nm)
        return tuple(_out(x) for x in self._margins(f, t))

    def _margins(self, f: np.ndarray, t: np.ndarray):
        lam = self._load_ratio(f, t)
        inside = lam < 1.0 - BOUNDARY_RTOL
        outside = lam > 1.0 + BOUNDARY_RTOL
        m_cap = np.zeros_like(f)
        f_cap = np.zeros_like(f)
        m_cap[inside] = self._torque_at_force(f[inside])
        f_cap[inside] = self._force_at_torque(t[inside])
        r_y = np.zeros_like(f)
        r_x = np.zeros_like(f)
        np.divide(t, m_cap, out=r_y, where=inside & (m_cap > 0))
        np.divide(f, f_cap, out=r_x, where=inside & (f_cap > 0))
        r_y = np.where(inside, _unit(1.0 - r_y), 0.0)
        r_x = np.where(inside, _unit(1.0 - r_x), 0.0)
        radial = 1.0 - lam
        return np.where(outside, radial, r_y), np.where(outside, radial, r_x)

    def boundary(self, n: int = 256) -> tuple[np.ndarray, np.ndarray]:
        """``n`` boundary points from ``(F_max, 0)`` to ``(0, M_max)``, evenly spaced in the
        angle of the normalized plane ``(F / F_max, M / M_max)``; endpoints exact."""
        if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 2:
            raise ValueError(f"n must be an integer >= 2, got {n!r}")
        theta = np.linspace(0.0, 0.5 * np.pi, int(n))
        x, y = np.cos(theta), np.sin(theta)
        x[-1], y[0], y[-1] = 0.0, 0.0, 1.0
        return self._ray_hit(x * self.max_force_N, y * self.max_torque_Nm)

    def __repr__(self) -> str:
        return (
            f"{type(self).__name__}(max_force_N={self.max_force_N:.6g}, "
            f"max_torque_Nm={self.max_torque_Nm:.6g})"
        )
