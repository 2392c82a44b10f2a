"""The virtual limit surface of [Costanzo] (Sec. II-A, II-C, Eq. 13).

A soft pad of radius ``a`` pressed with ``f_n`` carries an axisymmetric pressure;
rotation about a CoR at ``c`` from the pad centre gives the friction wrench
``(f_t(c), tau_n(c))`` (:mod:`.pressure`), and sweeping ``c`` from 0 to infinity
traces the LS from ``(0, tau_max)`` to ``(mu f_n, 0)``.  Normalized,
``f~ = f_t / (mu f_n)`` and ``tau~ = tau_n / tau_max`` depend on ``c~ = c / a``
only; they are evaluated through the universal approximators of
:mod:`.approximators` and monotone tables (:mod:`.tables`).

Grip scaling.  ``f_t,max = mu f_n`` and ``tau_max = k mu f_n a(f_n)`` with
``k = 2/3`` (uniform), ``3 pi / 16`` (Hertz, [Bogaard] Eq. 4).  The contact radius
follows ``a(f) = a0 (f / f0)^gamma`` (``radius_exponent = gamma``: 0 for a fixed
pad, 1/3 for a Hertz contact, [Bogaard] Eq. 3, 1/4 for Drake hydroelastic sphere
pads), ``(f0, a0) = (normal_force_N, contact_radius_m)``.

Minimum grip force ([Costanzo] Eq. 13).  The smallest ``f`` whose LS holds the
load ``(F, M)`` puts it on that LS: ``F = mu f f~(c~)`` and
``M = k mu f a(f) tau~(c~)``.  Eliminating ``f`` leaves one monotone equation in
the CoR,

    tau~(c~) / f~(c~)^(1 + gamma) = M (mu f0)^gamma / (k a0 F^(1 + gamma)),

solved by table inversion; then ``f_nLS = F / (mu f~(c~))`` (Eq. 13), or from the
torque equation where ``f~`` is small.  With ``gamma = 0`` this is the ray
condition ``tau~ / f~ = M f_max / (F tau_max)``.  Pure torque gives
``f^(1+gamma) = M f0^gamma / (k mu a0)``, pure force ``F / mu``, no load 0.
"""

from __future__ import annotations

import math

import numpy as np

from affordance._validation import as_finite, as_in_range, as_nonnegative, as_positive
from affordance.limit_surface.approximators import approximator_for
from affordance.limit_surface.base import BOUNDARY_RTOL, LimitSurface, _out, as_load
from affordance.limit_surface.pressure import normalized_wrench, pressure_shape
from affordance.limit_surface.tables import cor_tables

__all__ = ["VirtualLimitSurface"]

_INF = math.inf


class VirtualLimitSurface(LimitSurface):
    """[Costanzo]'s virtual LS of a soft pad at one grip force.

    Parameters
    ----------
    mu : float
        Friction coefficient (> 0).
    normal_force_N : float
        Grip force ``f0`` (> 0) of this surface.
    contact_radius_m : float
        Pad radius ``a0`` (> 0) at ``normal_force_N``.
    pressure : "uniform", "hertz" or callable
        Pressure shape; a callable maps ``rho = r / a`` (array in [0, 1]) to a
        nonnegative pressure at any scale (its approximators are fitted on first use,
        ~0.5 s, and cached per callable object).
    radius_exponent : float
        ``gamma`` in ``a(f) = a0 (f / f0)^gamma``, in [0, 1].

    Notes
    -----
    Python floats given to ``min_grip_force_N``, ``cor_from_wrench``, ``safety_margins``,
    ``load_ratio`` and ``contains`` take plain-Python paths (a few microseconds, no
    array allocation) that return floats equal to the numpy paths' to ~1e-15.
    ``wrench_at_cor`` integrates exactly by default (~0.2 ms); per-sample callers that
    only need the LS point ([Costanzo] Eq. 8) should pass ``exact=False``.

    Examples
    --------
    >>> ls = VirtualLimitSurface(0.5, 10.0, 0.005)
    >>> ls.max_force_N, round(ls.max_torque_Nm, 9)  # mu f_n, (2/3) mu f_n a
    (5.0, 0.016666667)
    >>> f, t = ls.wrench_at_cor(0.005)  # CoR on the pad edge
    >>> round(float(f), 4), round(float(t), 6)
    (4.2441, 0.007074)
    >>> round(ls.min_grip_force_N(float(f), float(t)), 2)  # Eq. 13 recovers f_n
    10.0
    >>> round(float(ls.cor_from_wrench(f, t)), 3)
    1.0
    """

    def __init__(
        self,
        mu: float,
        normal_force_N: float,
        contact_radius_m: float,
        pressure="uniform",
        *,
        radius_exponent: float = 0.0,
    ) -> None:
        self.mu = float(as_positive("mu", mu, ndim=0))
        self.normal_force_N = float(as_positive("normal_force_N", normal_force_N, ndim=0))
        self.contact_radius_m = float(as_positive("contact_radius_m", contact_radius_m, ndim=0))
        gamma = as_finite("radius_exponent", radius_exponent, ndim=0)
        self.radius_exponent = float(as_in_range("radius_exponent", gamma, 0.0, 1.0))
        self.pressure = pressure
        self.shape = pressure_shape(pressure)
        self.approximator = approximator_for(self.shape)
        self._tables = cor_tables(self.approximator)
        self._grip = self._tables.grip(self.radius_exponent)
        k = self.shape.torque_coefficient
        self.max_force_N = self.mu * self.normal_force_N
        self.max_torque_Nm = k * self.mu * self.normal_force_N * self.contact_radius_m
        g1 = 1.0 + self.radius_exponent
        self._g1, self._inv_g1 = g1, 1.0 / g1
        self._log_q0 = self.radius_exponent * math.log(self.mu * self.normal_force_N) - math.log(
            k * self.contact_radius_m
        )
        self._log_ratio0 = math.log(self.max_force_N / self.max_torque_Nm)
        self._torque_only = self.normal_force_N**self.radius_exponent / (
            k * self.mu * self.contact_radius_m
        )

    def __repr__(self) -> str:
        return (
            f"VirtualLimitSurface(mu={self.mu:g}, normal_force_N={self.normal_force_N:g}, "
            f"contact_radius_m={self.contact_radius_m:g}, pressure={self.shape.name!r}, "
            f"radius_exponent={self.radius_exponent:g})"
        )

    # -- grip scaling -------------------------------------------------------------------
    def contact_radius_at(self, normal_force_N):
        """``a(f) = a0 (f / f0)^gamma`` [m]."""
        f = as_positive("normal_force_N", normal_force_N)
        return _out(self.contact_radius_m * (f / self.normal_force_N) ** self.radius_exponent)

    def at_normal_force(self, normal_force_N: float) -> VirtualLimitSurface:
        """The same pad at another grip force (radius by the ``radius_exponent`` law)."""
        a = float(self.contact_radius_at(float(as_positive("normal_force_N", normal_force_N))))
        return VirtualLimitSurface(
            self.mu, normal_force_N, a, self.pressure, radius_exponent=self.radius_exponent
        )

    # -- the CoR parametrization --------------------------------------------------------
    def wrench_at_cor(self, c_m, *, exact: bool = True):
        """Friction wrench ``(f_t [N], tau_n [N m])`` for a CoR at ``c_m >= 0`` from the centre.

        ``exact=True`` integrates the pressure ([Costanzo] Sec. II-A, accurate to ~1e-11
        of the maxima); ``exact=False`` evaluates the fitted approximators.
        """
        c = as_nonnegative("c_m", c_m) / self.contact_radius_m
        if exact:
            f, t = normalized_wrench(self.shape, c)
            t = t / self.shape.torque_coefficient
        else:
            f, t = self.approximator.force(c), self.approximator.torque(c)
        return _out(self.max_force_N * f), _out(self.max_torque_Nm * t)

    def cor_from_wrench(self, force_N, torque_Nm):
        """Normalized CoR ``c~`` whose LS point lies on the load's ray ([Costanzo] Sec. II-C).

        ``tau~(c~) / f~(c~) = (M / F) (f_max / tau_max)``; ``inf`` for a pure force, 0
        for a pure torque and, by convention, for no load (the pure-torque ray).
        """
        if _is_scalar(force_N) and _is_scalar(torque_Nm):
            f, t = _check_scalar(force_N, torque_Nm)
            if f == 0.0 or t == 0.0:
                return _INF if t == 0.0 and f > 0.0 else 0.0
            u = self._tables.ratio.invert_scalar(math.log(t) - math.log(f) + self._log_ratio0)
            return _exp(u)
        f, t = as_load(force_N, torque_Nm)
        return _out(self._cor(f / self.max_force_N, t / self.max_torque_Nm))

    def _cor(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        both = (x > 0) & (y > 0)
        target = np.log(np.where(both, y, 1.0)) - np.log(np.where(both, x, 1.0))
        with np.errstate(over="ignore"):  # c~ beyond 1e308: a pure force
            c = np.exp(self._tables.ratio.invert(target))
        return np.where(both, c, np.where((y == 0) & (x > 0), np.inf, 0.0))

    # -- minimum grip force (Eq. 13) ------------------------------------------------------
    def min_grip_force_N(self, force_N, torque_Nm, *, return_cor: bool = False):
        """Smallest grip force whose LS holds the load ([Costanzo] Eq. 13, with ``a(f)``).

        Floats take a plain-Python path (a few microseconds); arrays are vectorized.
        With ``return_cor=True`` also returns ``c~`` of the load on that LS.
        """
        if _is_scalar(force_N) and _is_scalar(torque_Nm):
            f, t = _check_scalar(force_N, torque_Nm)
            fn, c = self._min_grip_scalar(f, t)
            return (fn, c) if return_cor else fn
        f, t = as_load(force_N, torque_Nm)
        fn, c = self._min_grip(f, t)
        return (_out(fn), _out(c)) if return_cor else _out(fn)

    def _min_grip_scalar(self, f: float, t: float) -> tuple[float, float]:
        if f == 0.0:
            return (0.0, 0.0) if t == 0.0 else ((t * self._torque_only) ** self._inv_g1, 0.0)
        if t == 0.0:
            return f / self.mu, _INF
        u = self._grip.invert_scalar(math.log(t) - self._g1 * math.log(f) + self._log_q0)
        if u < 0.0:  # CoR inside the pad: f~ small, the torque equation is better conditioned
            lt = self._tables.log_torque.eval_scalar(u)[0]
            fn = (t * self._torque_only * math.exp(-min(lt, 0.0))) ** self._inv_g1
        else:
            lf = self._tables.log_force.eval_scalar(u)[0]
            fn = f / (self.mu * math.exp(min(lf, 0.0)))
        return fn, _exp(u)

    def _min_grip(self, f: np.ndarray, t: np.ndarray):
        both = (f > 0) & (t > 0)
        fs, ts = np.where(both, f, 1.0), np.where(both, t, 1.0)
        u = self._grip.invert(np.log(ts) - self._g1 * np.log(fs) + self._log_q0)
        inner = u < 0.0  # CoR inside the pad: use the torque equation (f~ small)
        lt = np.minimum(self._tables.log_torque.eval(np.minimum(u, 0.0))[0], 0.0)
        lf = np.minimum(self._tables.log_force.eval(np.maximum(u, 0.0))[0], 0.0)
        by_torque = (ts * self._torque_only * np.exp(-lt)) ** self._inv_g1
        by_force = fs / (self.mu * np.exp(lf))
        fn = np.where(inner, by_torque, by_force)
        pure_torque = (t * self._torque_only) ** self._inv_g1
        fn = np.where(both, fn, np.where(f > 0, f / self.mu, pure_torque))
        with np.errstate(over="ignore"):
            c = np.exp(u)
        c = np.where(both, c, np.where((f > 0) & (t == 0), np.inf, 0.0))
        return fn, c

    # -- plain-Python scalar paths of the LimitSurface API (per-sample control loops) ----
    def load_ratio(self, force_N, torque_Nm):
        if _is_scalar(force_N) and _is_scalar(torque_Nm):
            return self._load_ratio_scalar(*_check_scalar(force_N, torque_Nm))
        return super().load_ratio(force_N, torque_Nm)

    def contains(self, force_N, torque_Nm):
        if _is_scalar(force_N) and _is_scalar(torque_Nm):
            lam = self._load_ratio_scalar(*_check_scalar(force_N, torque_Nm))
            return lam <= 1.0 + BOUNDARY_RTOL
        return super().contains(force_N, torque_Nm)

    def safety_margins(self, force_N, torque_Nm):
        if _is_scalar(force_N) and _is_scalar(torque_Nm):
            return self._margins_scalar(*_check_scalar(force_N, torque_Nm))
        return super().safety_margins(force_N, torque_Nm)

    def _load_ratio_scalar(self, f: float, t: float) -> float:
        x, y = f / self.max_force_N, t / self.max_torque_Nm
        if x == 0.0 or y == 0.0:
            return x + y
        tab = self._tables
        u = tab.ratio.invert_scalar(math.log(y) - math.log(x))
        lf = min(tab.log_force.eval_scalar(u)[0], 0.0)
        lt = min(tab.log_torque.eval_scalar(u)[0], 0.0)
        return (x + y) / (math.exp(lf) + math.exp(lt))

    def _margins_scalar(self, f: float, t: float) -> tuple[float, float]:
        lam = self._load_ratio_scalar(f, t)
        if lam > 1.0 + BOUNDARY_RTOL:
            return 1.0 - lam, 1.0 - lam
        if lam >= 1.0 - BOUNDARY_RTOL:
            return 0.0, 0.0
        tab = self._tables
        x, y = f / self.max_force_N, t / self.max_torque_Nm
        m_cap = self.max_torque_Nm
        if x > 0.0:
            u = tab.log_force.invert_scalar(math.log(x))
            m_cap *= math.exp(min(tab.log_torque.eval_scalar(u)[0], 0.0))
        f_cap = self.max_force_N
        if y > 0.0:
            u = tab.log_torque.invert_scalar(math.log(y))
            f_cap *= math.exp(min(tab.log_force.eval_scalar(u)[0], 0.0))
        r_y = 1.0 - t / m_cap if m_cap > 0.0 else 0.0
        r_x = 1.0 - f / f_cap if f_cap > 0.0 else 0.0
        return min(max(r_y, 0.0), 1.0), min(max(r_x, 0.0), 1.0)

    # -- LimitSurface kernels -------------------------------------------------------------
    def _torque_at_force(self, f: np.ndarray) -> np.ndarray:
        x = f / self.max_force_N
        pos = x > 0
        with np.errstate(divide="ignore"):
            u = self._tables.log_force.invert(np.log(np.where(pos, x, 1.0)))
        lt = np.minimum(self._tables.log_torque.eval(u)[0], 0.0)
        return np.where(pos, self.max_torque_Nm * np.exp(lt), self.max_torque_Nm)

    def _force_at_torque(self, t: np.ndarray) -> np.ndarray:
        y = t / self.max_torque_Nm
        pos = y > 0
        u = self._tables.log_torque.invert(np.log(np.where(pos, y, 1.0)))
        lf = np.minimum(self._tables.log_force.eval(u)[0], 0.0)
        return np.where(pos, self.max_force_N * np.exp(lf), self.max_force_N)

    def _hit(self, x: np.ndarray, y: np.ndarray):
        """``u`` of the ray and the normalized boundary point ``(f~, tau~)`` on it."""
        both = (x > 0) & (y > 0)
        target = np.log(np.where(both, y, 1.0)) - np.log(np.where(both, x, 1.0))
        u = self._tables.ratio.invert(target)
        lf, dlf = self._tables.log_force.eval(u)
        lt, dlt = self._tables.log_torque.eval(u)
        return both, np.exp(np.minimum(lf, 0.0)), np.exp(np.minimum(lt, 0.0)), dlf, dlt

    def _load_ratio(self, f: np.ndarray, t: np.ndarray) -> np.ndarray:
        x, y = f / self.max_force_N, t / self.max_torque_Nm
        both, fl, tl = self._hit(x, y)[:3]
        return np.where(both, (x + y) / (fl + tl), x + y)

    def _gradient(self, f: np.ndarray, t: np.ndarray):
        x, y = f / self.max_force_N, t / self.max_torque_Nm
        both, fl, tl, dlf, dlt = self._hit(x, y)
        den = np.where(both, dlf - dlt, 1.0)
        g_x = np.where(both, -dlt / (fl * den), np.where(y > 0, 0.0, 1.0))
        g_y = np.where(both, dlf / (tl * den), np.where(y > 0, 1.0, 0.0))
        return g_x / self.max_force_N, g_y / self.max_torque_Nm


def _exp(u: float) -> float:
    return math.exp(u) if u < 709.0 else _INF


def _is_scalar(x) -> bool:
    return isinstance(x, float | int) and not isinstance(x, bool)


def _check_scalar(force_N, torque_Nm) -> tuple[float, float]:
    f, t = float(force_N), float(torque_Nm)
    if not 0.0 <= f < _INF:
        as_nonnegative("force_N", f)
    if not -_INF < t < _INF:
        as_finite("torque_Nm", t)
    return f, abs(t)
