"""The limit surface of the left hand's two sphere pads, for controllers and for scoring.

Both pads of the left hand are Drake compliant hydroelastic spheres
(:mod:`affordance.sim.pads`): each presses with the grip force ``f_n`` over a disk of radius
``a(f_n) = a0 (f_n / f0)^(k - 1)`` with the paraboloid pressure ``p ~ 1 - (r/a)^2``; ``a0``
and ``k`` (1.238, 5/4 in the small-depth limit) make its torsional limit the finite-depth
sphere's within 0.9 % over 1-30 N.  [Costanzo]'s
virtual limit surface (Sec. II-A) of the pair, both pads carrying the same wrench about the
grasp axis ``x_H``, is that of ONE virtual pad with twice the friction coefficient:
``f_t,max = 2 mu f_n`` and ``tau_max = 2 (8/15) mu a f_n`` (the paraboloid's
``k = <rho^2>/<rho> = 8/15``).  :class:`TwoPadGripModel` wraps that
:class:`~affordance.limit_surface.VirtualLimitSurface` and exposes what the controllers need:

* ``min_grip_force(f_t_N, tau_n_Nm)`` -- [Costanzo] Eq. 13, f_nLS;
* ``max_friction_torque(grip_force_N, f_t_N, tau_n_Nm)`` -- [Costanzo] Eq. 8, ``g``;
* ``r_y(grip_force_N, f_t_N, tau_n_Nm)`` -- [Bogaard] Eq. 5, the vertical safety margin.

The same class with the object's ground-truth coefficient gives the ground-truth minimum grip
force used only to SCORE runs (``ObjectSpec.ground_truth_f_slip_N`` / ``..._tau_slip_Nm`` are
its two intercepts, checked in ``tests/test_regulation.py``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from affordance._validation import as_positive
from affordance.limit_surface import VirtualLimitSurface
from affordance.sim.pads import SpherePad
from affordance.soft_contact import hydroelastic_sphere_slip_torque

__all__ = ["TwoPadGripModel", "paraboloid_pressure"]

_REFERENCE_FORCE_N = 10.0
_FIT_RANGE_N = (1.0, 30.0)


@lru_cache(maxsize=8)
def _torsion_power_law(radius_m: float, modulus_Pa: float) -> tuple[float, float]:
    """``(k, a0)``: ``tau = (8/15) mu a0 (f_n / f0)^(k - 1) f_n`` fitted (least squares in
    log) to the finite-depth sphere (:func:`affordance.soft_contact.hydroelastic_sphere_slip_torque`
    with ``exact=True``) over ``_FIT_RANGE_N``.  Within 0.9 % over that range for the left
    hand's pads (the small-depth 5/4 law is 1-4.4 % high
    at 5-25 N)."""
    f = np.geomspace(*_FIT_RANGE_N, 16)
    tau = hydroelastic_sphere_slip_torque(1.0, f, radius_m, modulus_Pa, exact=True)
    k, log_beta = (float(v) for v in np.polyfit(np.log(f), np.log(tau), 1))
    f0 = _REFERENCE_FORCE_N
    return k, math.exp(log_beta) * f0**k / ((8.0 / 15.0) * f0)


def paraboloid_pressure(rho):
    """Shape of a hydroelastic sphere pad's pressure, ``1 - rho^2`` (one module-level object:
    the limit surface caches its approximators per callable)."""
    return 1.0 - rho * rho


@dataclass(frozen=True)
class TwoPadGripModel:
    """Virtual limit surface of two identical sphere pads with combined coefficient ``mu``.

    Parameters
    ----------
    mu : float
        Combined (pad, object) friction coefficient of ONE pad contact.
    pad : SpherePad
        The pads (radius, hydroelastic modulus).
    n_pads : int
        Number of pads pressing with the grip force (2 for a parallel gripper).

    Examples
    --------
    >>> m = TwoPadGripModel(0.8)
    >>> round(m.min_grip_force(3.2, 0.0), 6)  # pure force: f_t / (2 mu)
    2.0
    """

    mu: float
    pad: SpherePad = field(default_factory=SpherePad)
    n_pads: int = 2

    def __post_init__(self) -> None:
        as_positive("mu", self.mu)
        if int(self.n_pads) != self.n_pads or self.n_pads < 1:
            raise ValueError(f"n_pads must be a positive integer, got {self.n_pads!r}")
        k, a0 = _torsion_power_law(self.pad.radius_m, self.pad.modulus_Pa)
        vls = VirtualLimitSurface(
            self.n_pads * self.mu,
            _REFERENCE_FORCE_N,
            a0,
            paraboloid_pressure,
            radius_exponent=k - 1.0,
        )
        object.__setattr__(self, "_vls", vls)
        object.__setattr__(self, "_cache", {})

    @property
    def virtual_mu(self) -> float:
        """``n_pads * mu``: the coefficient of the virtual pad (``f_t,max / f_n``)."""
        return self.n_pads * self.mu

    @property
    def torsion_exponent(self) -> float:
        """``tau_max ~ f_n^k``: ``k`` of the finite-depth sphere over 1-30 N (1.238 for the
        left hand's pads; 5/4 in the small-depth limit)."""
        return 1.0 + self._vls.radius_exponent

    def surface(self, grip_force_N: float) -> VirtualLimitSurface:
        """The limit surface at ``grip_force_N`` (>= 1 mN), cached for 650 Hz loops on a grid
        of relative step 1e-4 (R_y then errs by < 1e-4)."""
        key = round(math.log(max(float(grip_force_N), 1e-3)) * 1e4)
        cache = self._cache
        ls = cache.get(key)
        if ls is None:
            if len(cache) > 4096:
                cache.clear()
            ls = cache[key] = self._vls.at_normal_force(math.exp(key * 1e-4))
        return ls

    def max_force_N(self, grip_force_N: float) -> float:
        """Translational slip force ``n mu f_n``."""
        return self.virtual_mu * float(grip_force_N)

    def max_torque_Nm(self, grip_force_N: float) -> float:
        """Torsional slip torque ``n (8/15) mu a(f_n) f_n`` (``a`` from the fitted law)."""
        vls = self._vls
        return float(
            vls.max_torque_Nm
            * (float(grip_force_N) / vls.normal_force_N) ** (1.0 + vls.radius_exponent)
        )

    def min_grip_force(self, f_t_N: float, tau_n_Nm: float) -> float:
        """[Costanzo] Eq. 13: the smallest grip force whose surface holds ``(f_t, |tau_n|)``."""
        return float(self._vls.min_grip_force_N(abs(float(f_t_N)), abs(float(tau_n_Nm))))

    def max_friction_torque(self, grip_force_N: float, f_t_N: float, tau_n_Nm: float) -> float:
        """[Costanzo] Eq. 8, ``g = |tau_nLS| + |c f_tLS|`` at the load's CoR (``c`` capped at
        1e3 contact radii)."""
        ls = self.surface(grip_force_N)
        f, t = abs(float(f_t_N)), abs(float(tau_n_Nm))
        c_tilde = min(float(ls.cor_from_wrench(f, t)), 1e3)
        c_m = c_tilde * ls.contact_radius_m
        f_ls, tau_ls = ls.wrench_at_cor(c_m, exact=False)
        return abs(float(tau_ls)) + abs(c_m * float(f_ls))

    def r_y(self, grip_force_N: float, f_t_N: float, tau_n_Nm: float) -> float:
        """[Bogaard] Eq. 5: ``(M_max(F) - M) / M_max(F)`` (``1 - lambda < 0`` outside)."""
        if not math.isfinite(grip_force_N):
            return math.nan
        ls = self.surface(grip_force_N)
        return float(ls.safety_margins(abs(float(f_t_N)), abs(float(tau_n_Nm)))[0])
