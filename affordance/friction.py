"""Friction laws of a soft-finger grasp: the slip force and the slip torque.

Pure numpy, SI units, vectorized over arrays of loads (scalars in give 0-d
arrays out).  Every argument is validated with :mod:`affordance._validation`.

Translation (Coulomb)
    [Bogaard] Eq. 1 ``F_slip = F0 + mu F_z``; [Vina] Eqs. 1-2
    ``f_f <= mu_s f_n``, ``f_slip = mu_s f_n``; the safety margin [Bogaard] Eq. 2.

Rotation (torsional friction)
    [Vina] Eq. 3 ``tau_slip = beta f_n^k`` with ``k = 4/3`` for a Hertzian
    contact ([Bogaard] Eqs. 3-4: ``a ∝ F^(1/3)`` and ``M_slip ∝ a F``); the
    simulator's hydroelastic pads give ``k = 5/4`` (:mod:`affordance.soft_contact`,
    which holds the contact patches these exponents come from).
"""

from __future__ import annotations

import numpy as np

from affordance._validation import as_nonnegative, as_positive

__all__ = [
    "coulomb_slip_force",
    "fit_power_law",
    "is_sticking",
    "kinetic_friction_force",
    "safety_margin",
    "static_friction_limit",
    "torsional_slip_torque",
]

HERTZ_TORSION_EXPONENT = 4.0 / 3.0
"""Exponent ``k`` of ``tau_slip = beta f_n^k`` for a Hertzian contact ([Vina] Eq. 3)."""


# --------------------------------------------------------------------------- translation


def coulomb_slip_force(normal_force_N, mu, offset_force_N=0.0) -> np.ndarray:
    """Largest tangential force before translational slip (Coulomb with offset).

    ``F_slip = F0 + mu F_z`` ([Bogaard] Eq. 1), where ``F0`` is the small
    friction present at zero grip force.

    Parameters
    ----------
    normal_force_N : array_like
        Grip (normal) force ``F_z`` >= 0, N.
    mu : array_like
        Friction coefficient >= 0.
    offset_force_N : array_like, default 0
        Slip force at zero grip ``F0`` >= 0, N.

    Returns
    -------
    numpy.ndarray
        ``F_slip`` in N, broadcast over the inputs.

    Examples
    --------
    >>> coulomb_slip_force([0.0, 10.0], mu=0.5, offset_force_N=0.2)
    array([0.2, 5.2])
    """
    f_n = as_nonnegative("normal_force_N", normal_force_N)
    mu = as_nonnegative("mu", mu)
    f0 = as_nonnegative("offset_force_N", offset_force_N)
    return f0 + mu * f_n


def safety_margin(tangential_force_N, slip_force_N) -> np.ndarray:
    """Frictional safety margin: 1 with no load, 0 at the onset of slip.

    ``SM = (F_slip - F_t) / F_slip`` ([Bogaard] Eq. 2).  Negative values mean
    the load exceeds the slip force (the contact slides); they are not clipped.

    Parameters
    ----------
    tangential_force_N : array_like
        Magnitude of the tangential load ``F_t`` >= 0, N.
    slip_force_N : array_like
        Slip force ``F_slip`` > 0, N (e.g. from :func:`coulomb_slip_force`).

    Examples
    --------
    >>> safety_margin([0.0, 2.5, 5.0, 6.0], 5.0)
    array([ 1. ,  0.5,  0. , -0.2])
    """
    f_t = as_nonnegative("tangential_force_N", tangential_force_N)
    f_slip = as_positive("slip_force_N", slip_force_N)
    return (f_slip - f_t) / f_slip


def static_friction_limit(normal_force_N, mu_s) -> np.ndarray:
    """Maximum static friction force ``f_slip = mu_s f_n`` ([Vina] Eq. 2).

    Examples
    --------
    >>> static_friction_limit([0.0, 4.0], 0.8)
    array([0. , 3.2])
    """
    f_n = as_nonnegative("normal_force_N", normal_force_N)
    mu_s = as_nonnegative("mu_s", mu_s)
    return mu_s * f_n


def kinetic_friction_force(normal_force_N, mu_d) -> np.ndarray:
    """Sliding (dynamic) friction force ``f_d = mu_d f_n`` ([Vina] Sec. III-A, Fig. 3).

    After slip starts the friction drops from the static peak to this level,
    with ``mu_d < mu_s`` typically (not enforced).

    Examples
    --------
    >>> kinetic_friction_force([0.0, 4.0], 0.5)
    array([0., 2.])
    """
    f_n = as_nonnegative("normal_force_N", normal_force_N)
    mu_d = as_nonnegative("mu_d", mu_d)
    return mu_d * f_n


def is_sticking(tangential_force_N, normal_force_N, mu_s) -> np.ndarray:
    """Whether the contact sticks: ``f_f <= mu_s f_n`` ([Vina] Eq. 1).

    Equality (the static peak) still counts as sticking; slip starts beyond it.

    Parameters
    ----------
    tangential_force_N : array_like
        Magnitude of the friction (tangential) force ``f_f`` >= 0, N.
    normal_force_N : array_like
        Normal force ``f_n`` >= 0, N.
    mu_s : array_like
        Static friction coefficient >= 0.

    Returns
    -------
    numpy.ndarray of bool

    Examples
    --------
    >>> is_sticking([1.0, 2.0, 2.1], 4.0, 0.5)
    array([ True,  True, False])
    """
    f_t = as_nonnegative("tangential_force_N", tangential_force_N)
    f_n = as_nonnegative("normal_force_N", normal_force_N)
    mu_s = as_nonnegative("mu_s", mu_s)
    return f_t <= mu_s * f_n


# --------------------------------------------------------------------------- torsion


def torsional_slip_torque(normal_force_N, beta, k=HERTZ_TORSION_EXPONENT) -> np.ndarray:
    """Maximum static torsional friction ``tau_slip = beta f_n^k`` ([Vina] Eq. 3).

    ``k = 4/3`` for a Hertzian contact (the paper's value); Drake hydroelastic
    sphere pads give ``k = 5/4`` (see :func:`hydroelastic_sphere_slip_torque`).

    Parameters
    ----------
    normal_force_N : array_like
        Normal force ``f_n`` >= 0, N.
    beta : array_like
        Coefficient ``beta_s`` >= 0, in N·m / N^k.
    k : float, default 4/3
        Exponent > 0.

    Examples
    --------
    >>> torsional_slip_torque([0.0, 8.0], beta=0.01)
    array([0.  , 0.16])
    """
    f_n = as_nonnegative("normal_force_N", normal_force_N)
    beta = as_nonnegative("beta", beta)
    k = as_positive("k", k)
    return beta * f_n**k


def fit_power_law(normal_force_N, torque_Nm) -> tuple[float, float]:
    """Fit ``torque = beta f_n^k`` by least squares in log-log space ([Vina] Eq. 3).

    Solves ``log(torque) = log(beta) + k log(f_n)``.  Points where either value
    is 0 carry no log-log information and are left out.

    Parameters
    ----------
    normal_force_N : array_like, shape (n,)
        Normal forces >= 0, N.
    torque_Nm : array_like, shape (n,)
        Slip torques >= 0, N·m.

    Returns
    -------
    (beta, k) : tuple of float

    Raises
    ------
    ValueError
        If fewer than two points have both values > 0, or their normal forces
        are all equal (the exponent is then undetermined).

    Examples
    --------
    >>> f = [1.0, 8.0, 27.0]
    >>> beta, k = fit_power_law(f, torsional_slip_torque(f, beta=0.02, k=4 / 3))
    >>> round(beta, 6), round(k, 6)
    (0.02, 1.333333)
    """
    f_n = as_nonnegative("normal_force_N", normal_force_N, ndim=1)
    tau = as_nonnegative("torque_Nm", torque_Nm, ndim=1)
    if f_n.shape != tau.shape:
        raise ValueError(
            f"normal_force_N and torque_Nm must have the same length, "
            f"got {f_n.shape[0]} and {tau.shape[0]}"
        )
    keep = (f_n > 0) & (tau > 0)
    if keep.sum() < 2:
        raise ValueError(
            "fit_power_law needs at least 2 points with normal_force_N > 0 and "
            f"torque_Nm > 0, got {int(keep.sum())}"
        )
    x = np.log(f_n[keep])
    y = np.log(tau[keep])
    if np.ptp(x) == 0.0:
        raise ValueError(
            "fit_power_law needs at least 2 distinct positive normal_force_N values, "
            f"got only {float(f_n[keep][0])!r}"
        )
    design = np.column_stack([np.ones_like(x), x])
    (log_beta, k), *_ = np.linalg.lstsq(design, y, rcond=None)
    return float(np.exp(log_beta)), float(k)
