"""Compliant hydroelastic sphere pads: contact mechanics and Drake contact properties.

Drake's compliant hydroelastic sphere of radius ``R`` and hydroelastic modulus ``E`` has
the pressure field ``p(x) = E (R - |x|) / R``: zero on the surface, linear in the depth
below it (Drake ``make_sphere_field.h``).  Pressed with the normal force ``F`` against a
rigid plane to the depth ``delta`` (``delta << R``), a point of the plane at the radius
``rho`` from the contact centre lies ``delta - rho^2 / (2 R)`` below the sphere surface, so

    p(rho) = E (delta - rho^2 / (2 R)) / R,      a = sqrt(2 R delta),
    F      = integral p dA = pi E delta^2        (delta = sqrt(F / (pi E))),
    tau    = mu integral p rho dA = (8/15) mu a F.

The contact radius grows as ``a ~ F^(1/4)`` and the torsional slip limit of one pad as
``tau ~ F^(5/4)``; a parallel gripper with two pads has twice that about the grasp axis.
This is the hydroelastic counterpart of the Hertzian slip moment of [Bogaard] Eqs. 3-4
(there ``a ~ F^(1/3)``, ``tau = (3 pi / 16) mu a F``) and the nonlinear torsional friction
``tau_slip ~ f_n^gamma`` of [Vina] Sec. III-A (Eq. 3).

The formulas themselves live in :mod:`affordance.soft_contact`
(``hydroelastic_sphere_contact_radius``, ``hydroelastic_sphere_slip_torque``); this module
gives them the pad-facing names the simulation uses and adds the two-pad prefactor.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from affordance._validation import as_nonnegative, as_positive
from affordance.soft_contact import (
    hydroelastic_sphere_contact_radius,
    hydroelastic_sphere_slip_torque,
)

__all__ = [
    "SPHERE_PAD_TORSION_EXPONENT",
    "SpherePad",
    "sphere_pad_contact_radius",
    "sphere_pad_penetration",
    "sphere_pad_torsion_prefactor",
    "sphere_pad_torsional_limit",
]

#: Exponent k of ``tau_slip = beta f_n^k`` for hydroelastic sphere pads (see module doc).
SPHERE_PAD_TORSION_EXPONENT = 1.25


def _scalar_or_array(x):
    return float(x) if np.ndim(x) == 0 else np.asarray(x)


def sphere_pad_penetration(normal_force_N, radius_m, modulus_Pa):
    """Depth ``delta = sqrt(F / (pi E))`` of a compliant hydroelastic sphere on a rigid plane.

    Parameters
    ----------
    normal_force_N : float or array_like
        Normal force on the pad, N (>= 0).
    radius_m : float
        Sphere radius R, m (enters only through the validity condition ``delta << R``).
    modulus_Pa : float
        Drake ``hydroelastic_modulus`` E, Pa.

    Returns
    -------
    float or ndarray
        Penetration depth, m.  [Bogaard] Eq. 3 (hydroelastic analogue, see module doc).

    Examples
    --------
    >>> round(sphere_pad_penetration(np.pi, 0.01, 1e6) * 1e3, 6)
    1.0
    """
    f = as_nonnegative("normal_force_N", normal_force_N)
    as_positive("radius_m", radius_m)
    e = as_positive("modulus_Pa", modulus_Pa)
    return _scalar_or_array(np.sqrt(f / (np.pi * e)))


def sphere_pad_contact_radius(normal_force_N, radius_m, modulus_Pa):
    """Contact radius ``a = sqrt(2 R delta) = sqrt(2 R) (F / (pi E))^(1/4)``.

    Parameters
    ----------
    normal_force_N : float or array_like
        Normal force on the pad, N (>= 0).
    radius_m : float
        Sphere radius R, m.
    modulus_Pa : float
        Drake ``hydroelastic_modulus`` E, Pa.

    Returns
    -------
    float or ndarray
        Radius of the circular contact patch, m ([Bogaard] Eq. 3, hydroelastic analogue).

    Examples
    --------
    >>> round(sphere_pad_contact_radius(10.0, 0.01, 1e6) * 1e3, 3)
    5.973
    >>> sphere_pad_contact_radius([0.0, np.pi], 0.01, 1e6) * 1e3
    array([0.        , 4.47213595])
    """
    return _scalar_or_array(
        hydroelastic_sphere_contact_radius(normal_force_N, radius_m, modulus_Pa)
    )


def sphere_pad_torsional_limit(mu, normal_force_N, radius_m, modulus_Pa):
    """Torsional slip limit of ONE compliant sphere pad: ``tau = (8/15) mu a F``.

    Integrating the Coulomb traction ``mu p(rho)`` times its lever ``rho`` over the patch
    of the linear hydroelastic pressure field gives ``(8/15) mu a F`` with
    ``a = sqrt(2 R) (F / (pi E))^(1/4)``, so ``tau ~ F^(5/4)`` ([Vina] Sec. III-A Eq. 3 with
    ``gamma = 5/4``; [Bogaard] Eq. 4 is the Hertzian ``3 pi / 16`` counterpart).  A two-pad
    grasp resists twice this about the grasp axis.

    Parameters
    ----------
    mu : float or array_like
        Coulomb coefficient of the pad/object pair (>= 0).
    normal_force_N : float or array_like
        Normal force on the pad, N (>= 0).
    radius_m : float
        Sphere radius R, m.
    modulus_Pa : float
        Drake ``hydroelastic_modulus`` E, Pa.

    Returns
    -------
    float or ndarray
        Slip torque about the pad normal, N m.

    Examples
    --------
    >>> round(sphere_pad_torsional_limit(0.7, 10.0, 0.01, 1e6), 6)
    0.022301
    """
    return _scalar_or_array(
        hydroelastic_sphere_slip_torque(mu, normal_force_N, radius_m, modulus_Pa)
    )


def sphere_pad_torsion_prefactor(mu, radius_m, modulus_Pa, *, n_pads: int = 2) -> float:
    """Prefactor ``beta`` of ``tau_slip = beta f_n^(5/4)`` for ``n_pads`` sphere pads.

    ``beta = n_pads (8/15) mu sqrt(2 R) (pi E)^(-1/4)`` where every pad carries the grip force
    ``f_n`` (a parallel gripper); see :func:`sphere_pad_torsional_limit`.

    Examples
    --------
    >>> beta = sphere_pad_torsion_prefactor(0.7, 0.01, 1e6)
    >>> bool(np.isclose(beta * 10.0**1.25, 2 * sphere_pad_torsional_limit(0.7, 10.0, 0.01, 1e6)))
    True
    """
    m = float(as_nonnegative("mu", mu))
    r = float(as_positive("radius_m", radius_m))
    e = float(as_positive("modulus_Pa", modulus_Pa))
    if n_pads < 1:
        raise ValueError(f"n_pads must be >= 1, got {n_pads!r}")
    return n_pads * 8.0 / 15.0 * m * np.sqrt(2.0 * r) * (np.pi * e) ** -0.25


@dataclass(frozen=True)
class SpherePad:
    """A compliant hydroelastic sphere fingertip pad.

    Defaults (R = 10 mm, E = 1 MPa) give a contact radius of 4.0-7.1 mm at grip forces of
    2-20 N (:func:`sphere_pad_contact_radius`), a few mm as for a rubber fingertip, and a
    penetration of 0.8-2.5 mm.  ``resolution_hint_m`` picks the refinement level of Drake's
    octahedron-based sphere mesh (measured face counts fit level
    ``ceil(log2(pi R / (2 h)))``): for R = 10 mm, 10 mm is level 1 (about 27 faces in a
    10 N patch), 5 mm level 2 (43 faces), 2-3 mm level 3 (105 faces).

    Level 2 (5 mm) is the default: its torsional limit is within 1-4 % of
    :func:`sphere_pad_torsional_limit` at every grip force in 2-20 N (fitted k = 1.244; the
    exact spherical cap, delta/R up to 0.25, gives k = 1.238), at about twice the step cost
    of level 1.  Level 1 (:meth:`fast`) fits k = 1.247-1.250 over 2-20 N but only on
    average: single grip forces deviate by -8 % to +10 % as the patch grows across its few
    elements.  Both need the pad to touch at a mesh VERTEX -- the mesh has vertices on the
    +-x, +-y, +-z axes of the geometry frame, so keep one along the pad normal; tilted
    0.3 rad off it, levels 1-2 give k = 1.20 (a facet nearly parallel to the object face)
    while level 3 gives 1.233 at any orientation, at a quarter of level 2's speed.  See
    ``benchmarks/bench_sim.py`` for the trade-off table.

    Attributes
    ----------
    radius_m : float
        Sphere radius R, m.
    modulus_Pa : float
        Drake ``hydroelastic_modulus`` E, Pa.
    resolution_hint_m : float
        Drake ``resolution_hint`` of the compliant mesh, m.
    dissipation_s_per_m : float
        Hunt-Crossley dissipation, s/m.
    """

    radius_m: float = 0.01
    modulus_Pa: float = 1.0e6
    resolution_hint_m: float = 0.005
    dissipation_s_per_m: float = 10.0

    def __post_init__(self) -> None:
        as_positive("radius_m", self.radius_m)
        as_positive("modulus_Pa", self.modulus_Pa)
        as_positive("resolution_hint_m", self.resolution_hint_m)
        as_nonnegative("dissipation_s_per_m", self.dissipation_s_per_m)

    @classmethod
    def fast(cls, **kwargs) -> SpherePad:
        """Level-1 mesh (``resolution_hint_m = radius_m``): about half the step time of the
        default, torsional limits right only on average over grip forces (see above)."""
        radius = kwargs.get("radius_m", cls.radius_m)
        return cls(**({"resolution_hint_m": radius} | kwargs))

    def contact_radius_m(self, normal_force_N):
        """Contact radius at ``normal_force_N`` (:func:`sphere_pad_contact_radius`)."""
        return sphere_pad_contact_radius(normal_force_N, self.radius_m, self.modulus_Pa)

    def torsional_limit_Nm(self, mu, normal_force_N):
        """Slip torque of one pad (:func:`sphere_pad_torsional_limit`)."""
        return sphere_pad_torsional_limit(mu, normal_force_N, self.radius_m, self.modulus_Pa)

    def proximity_properties(self, mu_static: float, mu_dynamic: float):
        """Drake ``ProximityProperties`` of a compliant hydroelastic pad with this material."""
        from pydrake.geometry import (
            AddCompliantHydroelasticProperties,
            AddContactMaterial,
            ProximityProperties,
        )
        from pydrake.multibody.plant import CoulombFriction

        props = ProximityProperties()
        AddContactMaterial(
            dissipation=self.dissipation_s_per_m,
            friction=CoulombFriction(float(mu_static), float(mu_dynamic)),
            properties=props,
        )
        AddCompliantHydroelasticProperties(self.resolution_hint_m, self.modulus_Pa, props)
        return props

    def sdf_proximity_xml(self, mu_static: float, mu_dynamic: float) -> str:
        """The ``<drake:proximity_properties>`` block for an SDFormat ``<collision>``.

        >>> print(SpherePad().sdf_proximity_xml(1.0, 0.7))  # doctest: +NORMALIZE_WHITESPACE
        <drake:proximity_properties> <drake:compliant_hydroelastic/>
        <drake:hydroelastic_modulus>1000000.0</drake:hydroelastic_modulus>
        <drake:mesh_resolution_hint>0.005</drake:mesh_resolution_hint>
        <drake:hunt_crossley_dissipation>10.0</drake:hunt_crossley_dissipation>
        <drake:mu_static>1.0</drake:mu_static> <drake:mu_dynamic>0.7</drake:mu_dynamic>
        </drake:proximity_properties>
        """
        return (
            "<drake:proximity_properties>\n"
            "  <drake:compliant_hydroelastic/>\n"
            f"  <drake:hydroelastic_modulus>{float(self.modulus_Pa)!r}"
            "</drake:hydroelastic_modulus>\n"
            f"  <drake:mesh_resolution_hint>{float(self.resolution_hint_m)!r}"
            "</drake:mesh_resolution_hint>\n"
            f"  <drake:hunt_crossley_dissipation>{float(self.dissipation_s_per_m)!r}"
            "</drake:hunt_crossley_dissipation>\n"
            f"  <drake:mu_static>{float(mu_static)!r}</drake:mu_static>\n"
            f"  <drake:mu_dynamic>{float(mu_dynamic)!r}</drake:mu_dynamic>\n"
            "</drake:proximity_properties>"
        )
