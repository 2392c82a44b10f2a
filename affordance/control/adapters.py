"""Adapters from limit-surface objects to the controllers' injected callables.

The controllers only need plain functions; these build them from any object
with the (duck-typed) interfaces of ``affordance.limit_surface``:

* :class:`LimitSurfaceLike` -- ``safety_margins(force_N, torque_Nm) -> (R_y, R_x)``
  for one grip force ([Bogaard] Eq. 5); a factory ``grip_force_N -> surface``
  gives the GSM PI's ``r_y(grip_force_N, f_t_N, tau_n_Nm)``.
* :class:`VirtualLimitSurfaceLike` -- [Costanzo]'s virtual LS at one grip force:
  ``min_grip_force_N(force_N, torque_Nm)`` (Eq. 13),
  ``cor_from_wrench(force_N, torque_Nm)`` (normalized CoR ``c~``) and
  ``wrench_at_cor(c_m) -> (f_tLS_N, tau_nLS_Nm)``; with the contact radius it
  gives ``g = |tau_nLS| + |c f_tLS|`` (Eq. 8, ``c = c~ * radius``).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

__all__ = [
    "LimitSurfaceLike",
    "VirtualLimitSurfaceLike",
    "max_friction_torque_from_vls",
    "min_grip_force_from_vls",
    "r_y_from_limit_surface",
]


class LimitSurfaceLike(Protocol):
    def safety_margins(self, force_N, torque_Nm): ...


class VirtualLimitSurfaceLike(Protocol):
    def min_grip_force_N(self, force_N, torque_Nm): ...

    def cor_from_wrench(self, force_N, torque_Nm): ...

    def wrench_at_cor(self, c_m): ...


def r_y_from_limit_surface(
    surface_at: Callable[[float], LimitSurfaceLike],
) -> Callable[[float, float, float], float]:
    """``r_y(grip_force_N, f_t_N, tau_n_Nm)`` from a grip-force -> surface factory.

    >>> class Disk:  # R_y = 1 - |tau| / (0.004 F)
    ...     def __init__(self, f): self.f = f
    ...     def safety_margins(self, force_N, torque_Nm):
    ...         return 1 - abs(torque_Nm) / (0.004 * self.f), 1 - force_N / self.f
    >>> r_y = r_y_from_limit_surface(Disk)
    >>> round(r_y(5.0, 1.0, 0.01), 6)
    0.5
    """

    def r_y(grip_force_N: float, f_t_N: float, tau_n_Nm: float) -> float:
        return float(surface_at(grip_force_N).safety_margins(f_t_N, abs(tau_n_Nm))[0])

    return r_y


def min_grip_force_from_vls(vls: VirtualLimitSurfaceLike) -> Callable[[float, float], float]:
    """``min_grip_force(f_t_N, tau_n_Nm)`` from a virtual LS ([Costanzo] Eq. 13)."""

    def min_grip_force(f_t_N: float, tau_n_Nm: float) -> float:
        return float(vls.min_grip_force_N(abs(f_t_N), abs(tau_n_Nm)))

    return min_grip_force


def max_friction_torque_from_vls(
    vls_at: Callable[[float], VirtualLimitSurfaceLike],
    contact_radius_m: float,
    max_cor: float = 1e3,
) -> Callable[[float, float, float], float]:
    """``g(grip_force_N, f_t_N, tau_n_Nm) = |tau_nLS| + |c f_tLS|`` ([Costanzo] Eq. 8).

    ``vls_at(grip_force_N)`` builds the virtual LS at that grip; the CoR is
    estimated from the measured wrench, saturated at ``max_cor`` contact radii
    ([Costanzo]: "a saturation value larger than the maximum radius").
    """
    radius = float(contact_radius_m)

    def g(grip_force_N: float, f_t_N: float, tau_n_Nm: float) -> float:
        vls = vls_at(grip_force_N)
        c_tilde = min(abs(float(vls.cor_from_wrench(abs(f_t_N), abs(tau_n_Nm)))), max_cor)
        c_m = c_tilde * radius
        try:  # the universal approximators ([Costanzo] Sec. II-A): cheap enough for 650 Hz
            f_ls, tau_ls = vls.wrench_at_cor(c_m, exact=False)
        except TypeError:  # a surface without approximators
            f_ls, tau_ls = vls.wrench_at_cor(c_m)
        return abs(float(tau_ls)) + abs(c_m * float(f_ls))

    return g
