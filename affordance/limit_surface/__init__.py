"""Limit surfaces: which (tangential force, torque) loads a grasp holds without slipping.

Every surface lives in the ``(f_t, |tau_n|)`` plane at one grip force and shares
the :class:`LimitSurface` interface (intercepts, ``M_max(F)``, ``F_max(M)``,
``contains``, the generalized safety margin ``(R_y, R_x)`` of [Bogaard] Eq. 5,
the load ratio, ray hits, boundary normals and a traced boundary):

* :class:`LinearLimitSurface` -- [Vina] Eqs. 4, 10;
* :class:`EllipticLimitSurface` -- [Bogaard] Fig. 2;
* :class:`VirtualLimitSurface` -- [Costanzo] Sec. II-A (pressure integration, universal
  approximators, the CoR inverse and the minimum grip force of Eq. 13);
* fits from measured slip points ([Bogaard] Sec. III-D, App. A):
  :func:`fit_ellipse`, :func:`fit_ellipses_by_normal_force`, :class:`QuadraticSurface`,
  :class:`FittedLimitSurface`, and the error record :func:`fit_errors`.
"""

from affordance.limit_surface.base import BOUNDARY_RTOL, LimitSurface
from affordance.limit_surface.elliptic import EllipticLimitSurface
from affordance.limit_surface.fit import (
    FitErrors,
    FittedEllipticLimitSurface,
    FittedLimitSurface,
    QuadraticSurface,
    fit_ellipse,
    fit_ellipses_by_normal_force,
    fit_errors,
    fit_quadratic_surface,
)
from affordance.limit_surface.linear import LinearLimitSurface
from affordance.limit_surface.virtual import VirtualLimitSurface

__all__ = [
    "BOUNDARY_RTOL",
    "EllipticLimitSurface",
    "FitErrors",
    "FittedEllipticLimitSurface",
    "FittedLimitSurface",
    "LimitSurface",
    "LinearLimitSurface",
    "QuadraticSurface",
    "VirtualLimitSurface",
    "fit_ellipse",
    "fit_ellipses_by_normal_force",
    "fit_errors",
    "fit_quadratic_surface",
]
