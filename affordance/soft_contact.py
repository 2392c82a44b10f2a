"""Contact patches of a soft finger and their full-slip moments: Hertz, Drake's
hydroelastic compliant sphere, and any axisymmetric pressure by quadrature.

Pure numpy, SI units, vectorized (scalars in give 0-d arrays out); every argument is
validated with :mod:`affordance._validation`.  The friction laws these moments enter
(``tau_slip = beta f_n^k``) are in :mod:`affordance.friction`.

Why the simulator's pads give ``k = 5/4``
    Drake's hydroelastic compliant sphere has pressure ``E * depth / R``, i.e.
    linear in depth.  Pressed on a rigid flat by ``delta`` (small against ``R``)
    the pressure on the patch is the paraboloid
    ``p(r) = (E/R) (delta - r^2 / (2R)) = p0 (1 - r^2/a^2)`` with
    ``a^2 = 2 R delta`` and ``p0 = E delta / R``.  Integrating,
    ``F = pi p0 a^2 / 2 = pi E delta^2 = pi E a^4 / (4 R^2)`` so
    ``a = (4 R^2 F / (pi E))^(1/4) ∝ F^(1/4)``, and the full-slip moment of a
    paraboloid patch is ``M = mu (8/15) a F``.  Hence ``tau_slip ∝ F^(5/4)``
    exactly, not the ``F^(4/3)`` of a Hertzian (elastic half-space) contact.

Finite depth
    The paraboloid is the ``delta << R`` limit.  Compliant finger pads work at
    ``delta / R`` of 0.1-0.4 (a 10 mm sphere of ``E = 1 MPa`` at 25 N: 0.32), where
    the exact sphere (pressure ``E (1 - sqrt(r^2 + h^2) / R)``, ``h = R - delta``)
    holds 2.6 % (10 N) to 4.4 % (25 N) less torque than ``mu (8/15) a F``:
    :func:`hydroelastic_sphere_depth` and ``exact=True`` of
    :func:`hydroelastic_sphere_contact_radius` / :func:`hydroelastic_sphere_slip_torque`.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from affordance._validation import as_finite, as_in_range, as_nonnegative, as_positive

__all__ = [
    "HYDROELASTIC_SPHERE_TORSION_EXPONENT",
    "effective_modulus",
    "hertz_contact_radius",
    "hertz_slip_moment",
    "hydroelastic_sphere_contact_radius",
    "hydroelastic_sphere_depth",
    "hydroelastic_sphere_pressure",
    "hydroelastic_sphere_slip_torque",
    "paraboloid_slip_moment",
    "patch_slip_moment",
    "uniform_disk_slip_moment",
]

HYDROELASTIC_SPHERE_TORSION_EXPONENT = 5.0 / 4.0
"""Exponent ``k`` for a Drake hydroelastic compliant sphere on a rigid flat."""


# --------------------------------------------------------------------------- Hertz


def effective_modulus(
    youngs_modulus_1_Pa,
    poisson_ratio_1,
    youngs_modulus_2_Pa=np.inf,
    poisson_ratio_2=0.0,
) -> np.ndarray:
    """Effective (contact) modulus ``E*`` of two elastic bodies ([Bogaard] Eq. 3).

    ``1/E* = (1 - nu1^2)/E1 + (1 - nu2^2)/E2``.  The default second body is
    rigid (``E2 = inf``), giving ``E* = E1 / (1 - nu1^2)``.

    Parameters
    ----------
    youngs_modulus_1_Pa : array_like
        Young's modulus of body 1 > 0, Pa.
    poisson_ratio_1 : array_like
        Poisson ratio of body 1 in [-1, 0.5].
    youngs_modulus_2_Pa : array_like, default inf
        Young's modulus of body 2 > 0, Pa; ``inf`` means rigid.
    poisson_ratio_2 : array_like, default 0
        Poisson ratio of body 2 in [-1, 0.5].

    Raises
    ------
    ValueError
        For bad values, or when both compliances vanish (``E*`` would be inf).

    Examples
    --------
    >>> round(float(effective_modulus(1.0e6, 0.5)), 3)  # rubber on a rigid flat
    1333333.333
    >>> float(effective_modulus(2.0e6, 0.0, 2.0e6, 0.0))
    1000000.0
    """
    e1 = as_positive("youngs_modulus_1_Pa", youngs_modulus_1_Pa)
    nu1 = as_in_range("poisson_ratio_1", poisson_ratio_1, -1.0, 0.5)
    try:
        e2_raw = np.asarray(youngs_modulus_2_Pa, dtype=float)
    except (TypeError, ValueError):
        as_finite("youngs_modulus_2_Pa", youngs_modulus_2_Pa)  # raises, naming the argument
        raise
    rigid = np.isposinf(e2_raw)
    e2 = as_positive("youngs_modulus_2_Pa", np.where(rigid, 1.0, e2_raw))
    nu2 = as_in_range("poisson_ratio_2", poisson_ratio_2, -1.0, 0.5)
    compliance = (1.0 - nu1**2) / e1 + np.where(rigid, 0.0, (1.0 - nu2**2) / e2)
    if (compliance <= 0).any():
        raise ValueError(
            "poisson_ratio_1 and poisson_ratio_2 give zero total compliance "
            "(nu = -1 with a rigid or nu = -1 partner): effective modulus is infinite"
        )
    return 1.0 / compliance


def hertz_contact_radius(normal_force_N, radius_m, effective_modulus_Pa) -> np.ndarray:
    """Hertz contact-patch radius of a sphere on a flat ([Bogaard] Eq. 3).

    ``a = (3 R F_z / (4 E*))^(1/3)``, so ``a ∝ F_z^(1/3)``.

    Parameters
    ----------
    normal_force_N : array_like
        Normal force ``F_z`` >= 0, N.
    radius_m : array_like
        Sphere (fingertip) radius ``R`` > 0, m.
    effective_modulus_Pa : array_like
        ``E*`` > 0, Pa (see :func:`effective_modulus`).

    Examples
    --------
    >>> a = hertz_contact_radius(10.0, 0.01, 1.0e6)  # (3*0.01*10/4e6)^(1/3)
    >>> round(float(a), 9)
    0.004217163
    """
    f_n = as_nonnegative("normal_force_N", normal_force_N)
    r = as_positive("radius_m", radius_m)
    e_star = as_positive("effective_modulus_Pa", effective_modulus_Pa)
    return np.cbrt(3.0 * r * f_n / (4.0 * e_star))


def _moment_args(mu, normal_force_N, contact_radius_m) -> tuple:
    """``(mu, f_n N, a m)`` of a closed-form slip moment, each checked ``>= 0``."""
    return (
        as_nonnegative("mu", mu),
        as_nonnegative("normal_force_N", normal_force_N),
        as_nonnegative("contact_radius_m", contact_radius_m),
    )


def hertz_slip_moment(mu, normal_force_N, contact_radius_m) -> np.ndarray:
    """Full-slip torsional moment of a Hertzian patch ([Bogaard] Eq. 4).

    ``M_slip = mu (3 pi / 16) a F_z``, from ``p(r) = p0 sqrt(1 - r^2/a^2)``.

    Examples
    --------
    >>> round(float(hertz_slip_moment(0.5, 10.0, 0.004)), 9)  # 0.5*3pi/16*0.004*10
    0.011780972
    """
    mu, f_n, a = _moment_args(mu, normal_force_N, contact_radius_m)
    return mu * (3.0 * np.pi / 16.0) * a * f_n


def uniform_disk_slip_moment(mu, normal_force_N, contact_radius_m) -> np.ndarray:
    """Full-slip torsional moment of a uniformly loaded disk: ``M = (2/3) mu F_z a``.

    From ``mu ∫ p r dA`` with constant ``p = F / (pi a^2)`` (the uniform
    distribution of [Costanzo] Sec. II-A, Fig. 2).

    Examples
    --------
    >>> round(float(uniform_disk_slip_moment(0.5, 10.0, 0.006)), 12)
    0.02
    """
    mu, f_n, a = _moment_args(mu, normal_force_N, contact_radius_m)
    return (2.0 / 3.0) * mu * f_n * a


def paraboloid_slip_moment(mu, normal_force_N, contact_radius_m) -> np.ndarray:
    """Full-slip torsional moment of a paraboloid patch: ``M = mu (8/15) a F``.

    Pressure ``p(r) = p0 (1 - r^2/a^2)``: ``F = pi p0 a^2 / 2`` and
    ``mu ∫ p r dA = mu (4 pi / 15) p0 a^3 = mu (8/15) a F``.  This is the
    patch of a Drake hydroelastic sphere on a rigid flat (module docstring).

    Examples
    --------
    >>> round(float(paraboloid_slip_moment(0.5, 10.0, 0.006)), 12)
    0.016
    """
    mu, f_n, a = _moment_args(mu, normal_force_N, contact_radius_m)
    return mu * (8.0 / 15.0) * a * f_n


# --------------------------------------------------------------------------- hydroelastic


def hydroelastic_sphere_contact_radius(
    normal_force_N, radius_m, hydroelastic_modulus_Pa, *, exact: bool = False
) -> np.ndarray:
    """Patch radius of a Drake hydroelastic compliant sphere on a rigid flat.

    Drake's sphere pressure field is ``E * depth / R`` (``E`` the hydroelastic
    modulus).  At penetration ``delta << R`` the patch pressure is
    ``p(r) = E (delta - r^2/(2R)) / R`` for ``r <= a = sqrt(2 R delta)``, which
    integrates to ``F = pi E delta^2 = pi E a^4 / (4 R^2)``; hence

    ``a = (4 R^2 F / (pi E))^(1/4)``, i.e. ``a ∝ F^(1/4)`` (Hertz: ``F^(1/3)``,
    [Bogaard] Eq. 3).

    This is the small-depth (paraboloid) limit.  With the exact sphere depth
    ``R - sqrt((R - delta)^2 + r^2)`` the force is
    ``pi E delta^2 (1 - 2 delta / (3 R))``, so the closed form is within 1 % for
    ``delta < 0.015 R``.  Drake also interpolates the field linearly on a tetrahedral mesh,
    so coarse meshes deviate a little.  A compliant (not rigid) partner changes
    the patch (the two pressure fields meet where they are equal).

    Parameters
    ----------
    normal_force_N : array_like
        Normal force ``F`` >= 0, N.
    radius_m : array_like
        Sphere radius ``R`` > 0, m.
    hydroelastic_modulus_Pa : array_like
        Hydroelastic modulus ``E`` > 0, Pa.
    exact : bool, default False
        The exact sphere: ``a = sqrt(2 R delta - delta^2)`` with ``delta`` from
        :func:`hydroelastic_sphere_depth`, instead of the small-depth closed form.

    Examples
    --------
    >>> import numpy as np
    >>> a = hydroelastic_sphere_contact_radius(np.pi * 1e5 * 1e-3**2, 0.01, 1e5)
    >>> round(float(a), 12)  # delta = 1 mm  ->  a = sqrt(2 R delta)
    0.004472135955
    >>> f = np.pi * 1e5 * 1e-3**2 * (1 - 2 * 1e-3 / (3 * 0.01))  # exact force at delta = 1 mm
    >>> round(float(hydroelastic_sphere_contact_radius(f, 0.01, 1e5, exact=True)), 12)
    0.004358898944
    """
    f_n = as_nonnegative("normal_force_N", normal_force_N)
    r = as_positive("radius_m", radius_m)
    e = as_positive("hydroelastic_modulus_Pa", hydroelastic_modulus_Pa)
    if exact:
        d = hydroelastic_sphere_depth(f_n, r, e)
        return np.sqrt(np.maximum(2.0 * r * d - d * d, 0.0))
    return (4.0 * r**2 * f_n / (np.pi * e)) ** 0.25


def hydroelastic_sphere_depth(normal_force_N, radius_m, hydroelastic_modulus_Pa) -> np.ndarray:
    """Penetration ``delta`` of a Drake hydroelastic sphere pressed on a rigid flat by ``F``.

    Integrating the sphere's pressure ``p = E (1 - s / R)`` (``s`` the distance from the
    centre) over the plane cut at height ``h = R - delta`` gives exactly

    ``F = pi E delta^2 (1 - 2 delta / (3 R))``, ``0 <= delta <= R``,

    increasing in ``delta`` up to ``F_max = pi E R^2 / 3`` (the sphere pressed flat to its
    centre).  Solved by Newton's method from the small-depth root ``sqrt(F / (pi E))``.

    Raises
    ------
    ValueError
        If ``F > pi E R^2 / 3``: no penetration of the sphere carries that force.

    Examples
    --------
    >>> d = hydroelastic_sphere_depth(np.pi * 1e6 * 2e-3**2 * (1 - 2 * 2e-3 / 0.03), 0.01, 1e6)
    >>> round(float(d) * 1e3, 12)
    2.0
    """
    f_n = as_nonnegative("normal_force_N", normal_force_N)
    r = as_positive("radius_m", radius_m)
    e = as_positive("hydroelastic_modulus_Pa", hydroelastic_modulus_Pa)
    f_n, r, e = np.broadcast_arrays(f_n, r, e)
    f_max = np.pi * e * r**2 / 3.0
    if np.any(f_n > f_max):
        i = np.unravel_index(np.argmax(f_n - f_max), f_n.shape)
        raise ValueError(
            f"normal_force_N = {float(f_n[i])!r} exceeds what the sphere (radius_m = "
            f"{float(r[i])!r}, hydroelastic_modulus_Pa = {float(e[i])!r}) can carry: "
            f"pi E R^2 / 3 = {float(f_max[i])!r} N"
        )
    d = np.minimum(np.sqrt(f_n / (np.pi * e)), r)
    for _ in range(50):  # F(delta) is increasing and concave near R: converges in < 10 steps
        g = np.pi * e * d * d * (1.0 - 2.0 * d / (3.0 * r)) - f_n
        dg = 2.0 * np.pi * e * d * (1.0 - d / r)
        step = np.divide(g, dg, out=np.zeros_like(g), where=dg > 0)
        d = np.clip(d - step, 0.0, r)
        if np.all(np.abs(step) <= 1e-15 * r):
            break
    return d


def hydroelastic_sphere_pressure(r_m, depth_m, radius_m, hydroelastic_modulus_Pa):
    """Patch pressure of the exact sphere at distance ``r`` from the patch centre, Pa.

    ``p(r) = E (1 - sqrt(r^2 + (R - delta)^2) / R)`` for ``r <= a``, 0 outside; the
    paraboloid ``E (delta - r^2 / 2R) / R`` is its small-depth limit.

    >>> round(float(hydroelastic_sphere_pressure(0.0, 1e-3, 0.01, 1e6)), 9)  # E delta / R
    100000.0
    """
    r = np.asarray(r_m, dtype=float)
    h = as_positive("radius_m", radius_m) - as_nonnegative("depth_m", depth_m)
    e = as_positive("hydroelastic_modulus_Pa", hydroelastic_modulus_Pa)
    return np.maximum(e * (1.0 - np.sqrt(r * r + h * h) / radius_m), 0.0)


def hydroelastic_sphere_slip_torque(
    mu, normal_force_N, radius_m, hydroelastic_modulus_Pa, *, exact: bool = False
) -> np.ndarray:
    """Full-slip torque of a Drake hydroelastic sphere pad on a rigid flat.

    Combines :func:`hydroelastic_sphere_contact_radius` and
    :func:`paraboloid_slip_moment`:

    ``tau_slip = mu (8/15) F (4 R^2 F / (pi E))^(1/4) = beta F^(5/4)``,
    ``beta = mu (8/15) (4 R^2 / (pi E))^(1/4)``.

    The torsional exponent is exactly 5/4, not the 4/3 of [Vina] Eq. 3 for a
    Hertzian contact; this is why the simulator's sphere pads give
    ``tau ~ f_n^1.25``.

    ``exact=True``: the finite-depth sphere, ``M = 2 pi mu int_0^a p(r) r^2 dr`` with the
    pressure of :func:`hydroelastic_sphere_pressure`, in closed form
    (``s = sqrt(r^2 + h^2)``, ``h = R - delta``, ``a^2 + h^2 = R^2``):

    ``M = 2 pi mu E [a^3 / 3 - (a (2 a^2 + h^2) R / 8 - (h^4 / 8) ln((a + R) / h)) / R]``.

    It is ``(8/15) a F (1 - t/21 - 5 t^2/252 + ...)`` in ``t = delta / R`` (exact ``a``, used
    below ``t = 1e-3``, where the closed form loses digits), and below the small-depth value
    by ~``0.13 delta / R`` (2.6 % for a 10 mm, 1 MPa pad at 10 N, 4.4 % at 25 N); the local
    exponent ``d ln M / d ln F`` falls below 5/4 as the
    depth grows.

    Examples
    --------
    >>> tau = hydroelastic_sphere_slip_torque(0.5, [1.0, 16.0], 0.01, 1e5)
    >>> round(float(tau[1] / tau[0]), 12)  # 16^(5/4)
    32.0
    >>> exact = hydroelastic_sphere_slip_torque(0.8, 25.0, 0.01, 1e6, exact=True)
    >>> round(float(exact / hydroelastic_sphere_slip_torque(0.8, 25.0, 0.01, 1e6)), 4)
    0.9565
    """
    if not exact:
        a = hydroelastic_sphere_contact_radius(normal_force_N, radius_m, hydroelastic_modulus_Pa)
        return paraboloid_slip_moment(mu, normal_force_N, a)
    mu = as_nonnegative("mu", mu)
    d = hydroelastic_sphere_depth(normal_force_N, radius_m, hydroelastic_modulus_Pa)
    r = np.asarray(radius_m, dtype=float)
    e = np.asarray(hydroelastic_modulus_Pa, dtype=float)
    h = r - d
    a = np.sqrt(np.maximum(2.0 * r * d - d * d, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        log = np.where(h > 0, np.log((a + r) / np.where(h > 0, h, 1.0)), 0.0)
    inner = a**3 / 3.0 - (a * (2.0 * a * a + h * h) * r / 8.0 - h**4 / 8.0 * log) / r
    closed = 2.0 * np.pi * e * np.maximum(inner, 0.0)
    # the closed form cancels to ~eps (R/a)^2; below delta = 1e-3 R use its series
    t = d / r
    force = np.pi * e * d * d * (1.0 - 2.0 * t / 3.0)
    series = (8.0 / 15.0) * a * force * (1.0 - t / 21.0 - 5.0 * t * t / 252.0)
    return mu * np.where(t < 1e-3, series, closed)


# --------------------------------------------------------------------------- quadrature


def patch_slip_moment(
    mu,
    pressure_Pa_fn: Callable[[np.ndarray], np.ndarray],
    contact_radius_m,
    n: int = 64,
) -> tuple[np.ndarray, np.ndarray]:
    """Normal force and full-slip moment of an axisymmetric pressure on a disk.

    ``F = ∫ p dA = 2 pi ∫_0^a p(r) r dr`` and
    ``M = mu ∫ p r dA = 2 pi mu ∫_0^a p(r) r^2 dr`` ([Costanzo] Sec. II-A; seed
    000 Eq. 4 is the Hertzian case), by ``n``-point Gauss-Legendre quadrature
    after the substitution ``r = a sin(theta)``, which smooths the square-root
    edge of Hertzian-like pressures (and the integrable ``1/sqrt`` edge of a
    flat punch) so that polynomial, Hertzian and paraboloid patches are exact
    to rounding.

    Parameters
    ----------
    mu : array_like
        Friction coefficient >= 0.
    pressure_Pa_fn : callable
        ``p(r)`` in Pa for radii ``r`` in m.  It is called once with ``r`` of
        shape ``np.shape(contact_radius_m) + (n,)``; for an array of radii use
        ``a[..., None]`` inside it to broadcast.  Must return finite values >= 0
        of that shape (or broadcastable to it).
    contact_radius_m : array_like
        Patch radius ``a`` >= 0, m.
    n : int, default 64
        Number of quadrature nodes (>= 1).

    Returns
    -------
    (normal_force_N, slip_moment_Nm) : tuple of numpy.ndarray

    Examples
    --------
    >>> f, m = patch_slip_moment(0.5, lambda r: np.full_like(r, 1.0e4), 0.01)
    >>> round(float(f / (np.pi * 1e4 * 0.01**2)), 12)  # uniform: F = p pi a^2
    1.0
    >>> round(float(m / uniform_disk_slip_moment(0.5, f, 0.01)), 12)
    1.0
    """
    mu = as_nonnegative("mu", mu)
    a = as_nonnegative("contact_radius_m", contact_radius_m)
    if not callable(pressure_Pa_fn):
        raise ValueError(f"pressure_Pa_fn must be callable, got {pressure_Pa_fn!r}")
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
        raise ValueError(f"n must be a positive integer, got {n!r}")
    nodes, weights = np.polynomial.legendre.leggauss(int(n))
    theta = 0.25 * np.pi * (nodes + 1.0)  # [-1, 1] -> [0, pi/2]
    w = 0.25 * np.pi * weights
    sin_t, cos_t = np.sin(theta), np.cos(theta)
    r = a[..., None] * sin_t
    p = as_nonnegative("pressure_Pa_fn(r)", pressure_Pa_fn(r))
    p = np.broadcast_to(p, r.shape)
    # dr = a cos(theta) dtheta
    jac = a[..., None] * cos_t
    force = 2.0 * np.pi * np.sum(w * p * r * jac, axis=-1)
    moment = 2.0 * np.pi * mu * np.sum(w * p * r**2 * jac, axis=-1)
    return force, moment
