"""Wrenches of a two-finger (parallel-gripper) grasp: grasp matrix, internal wrench, loads.

Wrench convention
-----------------
A wrench in this library is a 6-vector ordered **force first**,
``[fx, fy, fz, tx, ty, tz]`` (N, N·m), as users type ``FX FY FZ TX TY TZ``
and as [Costanzo] writes ``h^T = (f^T tau^T)``.  Arrays have shape ``(..., 6)``.
The torque is about the origin of the frame the wrench is expressed in.
Drake's ``SpatialForce`` is ordered **torque first** ``[tau; f]``: convert with
:func:`wrench_from_drake` / :func:`wrench_to_drake`.

Frames (Drake monogram notation)
--------------------------------
* Grasp frame ``g`` ([Costanzo] Sec. II, Fig. 1): origin between the pads,
  ``z_g`` the grasp normal (normal to both pads).
* Hand frame ``H`` ([Vina] Fig. 5, the frame of this library): ``x_H`` is the
  grasp / rotation axis (normal to the finger pads), ``y_H``-``z_H`` the plane
  in which the object can translate.

The functions that split a wrench into normal and tangential parts take
``normal_axis="x"`` (default, hand frame ``H``) or ``normal_axis="z"`` ([Costanzo]
grasp frame ``g``); the two tangential axes are the other two, in cyclic order
(``x -> (y, z)``, ``y -> (z, x)``, ``z -> (x, y)``).

Finger wrenches ([Costanzo] Eqs. 1-2)
-----------------------------------
``h_i`` is the wrench finger ``i``'s sensor reads, the object acting on finger
``i``, expressed in the grasp frame about its origin; finger 1 sits on the
``+normal`` side.  Then ``h_E = W [h_1; h_2] = h_1 + h_2`` is the external load
on the object, and ``h_I = V^+ [h_1; h_2] = (h_1 - h_2)/2`` the internal
wrench, whose normal force is the grasping force ``f_n`` (> 0 when squeezing).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from affordance._validation import as_finite

__all__ = [
    "GraspLoads",
    "HandLoads",
    "external_wrench",
    "grasp_loads",
    "grasp_matrix",
    "hand_loads",
    "internal_wrench",
    "internal_wrench_map",
    "transform_wrench",
    "wrench_from_drake",
    "wrench_to_drake",
]

_AXES = {"x": 0, "y": 1, "z": 2}
_NAMES = "xyz"


def _as_wrench(name: str, value) -> np.ndarray:
    """Finite float array of shape (..., 6)."""
    w = as_finite(name, value)
    if w.ndim == 0 or w.shape[-1] != 6:
        raise ValueError(f"{name} must have shape (..., 6), got shape {w.shape}")
    return w


def _axis_index(normal_axis) -> int:
    if isinstance(normal_axis, str) and normal_axis.lower() in _AXES:
        return _AXES[normal_axis.lower()]
    is_int = isinstance(normal_axis, int | np.integer) and not isinstance(normal_axis, bool)
    if is_int and 0 <= int(normal_axis) <= 2:
        return int(normal_axis)
    raise ValueError(f"normal_axis must be 'x', 'y', 'z' or 0, 1, 2, got {normal_axis!r}")


def _tangential_indices(normal: int) -> tuple[int, int]:
    return (normal + 1) % 3, (normal + 2) % 3


# --------------------------------------------------------------------------- Drake order


def wrench_from_drake(v) -> np.ndarray:
    """Reorder Drake's torque-first ``[tau; f]`` into our force-first ``[f, tau]``.

    Accepts a ``(..., 6)`` array or a pydrake ``SpatialForce`` (anything with
    ``get_coeffs()``).

    Examples
    --------
    >>> wrench_from_drake([0.1, 0.2, 0.3, 1.0, 2.0, 3.0])
    array([1. , 2. , 3. , 0.1, 0.2, 0.3])
    """
    if hasattr(v, "get_coeffs"):
        v = v.get_coeffs()
    d = _as_wrench("v", v)
    return np.concatenate([d[..., 3:], d[..., :3]], axis=-1)


def wrench_to_drake(v) -> np.ndarray:
    """Reorder our force-first ``[f, tau]`` into Drake's torque-first ``[tau; f]``.

    ``pydrake.multibody.math.SpatialForce(wrench_to_drake(w))`` builds a
    ``SpatialForce`` from a single wrench.

    Examples
    --------
    >>> wrench_to_drake([1.0, 2.0, 3.0, 0.1, 0.2, 0.3])
    array([0.1, 0.2, 0.3, 1. , 2. , 3. ])
    """
    w = _as_wrench("v", v)
    return np.concatenate([w[..., 3:], w[..., :3]], axis=-1)


# --------------------------------------------------------------------------- [Costanzo]


def grasp_matrix() -> np.ndarray:
    """Grasp matrix of two soft fingers with the virtual stick, ``W = [I6 I6]`` (6x12).

    ``h_E^g = W [h_1^g; h_2^g]`` ([Costanzo] Eq. 1).

    Examples
    --------
    >>> grasp_matrix().shape
    (6, 12)
    """
    eye = np.eye(6)
    return np.hstack([eye, eye])


def internal_wrench_map() -> np.ndarray:
    """Internal-wrench map ``V^+ = [I6/2, -I6/2]`` (6x12), [Costanzo] Eq. 2.

    ``V`` spans the null space of ``W``: ``W @ V^+.T == 0``.

    Examples
    --------
    >>> bool(np.allclose(grasp_matrix() @ internal_wrench_map().T, 0.0))
    True
    """
    eye = np.eye(6)
    return np.hstack([0.5 * eye, -0.5 * eye])


def _finger_pair(h1_g, h2_g) -> tuple[np.ndarray, np.ndarray]:
    h1 = _as_wrench("h1_g", h1_g)
    h2 = _as_wrench("h2_g", h2_g)
    try:
        np.broadcast_shapes(h1.shape, h2.shape)
    except ValueError as exc:
        raise ValueError(
            f"h1_g and h2_g must have broadcastable shapes, got {h1.shape} and {h2.shape}"
        ) from exc
    return h1, h2


def external_wrench(h1_g, h2_g) -> np.ndarray:
    """External wrench on the object ``h_E = W [h_1; h_2] = h_1 + h_2`` ([Costanzo] Eq. 1).

    Parameters
    ----------
    h1_g, h2_g : array_like, shape (..., 6)
        Finger wrenches ``[f, tau]`` in the grasp frame, about its origin.

    Examples
    --------
    >>> external_wrench([0, 0, 5, 0, 0, 0], [0, 1, -5, 0, 0, 0.2])
    array([0. , 1. , 0. , 0. , 0. , 0.2])
    """
    h1, h2 = _finger_pair(h1_g, h2_g)
    return h1 + h2


def internal_wrench(h1_g, h2_g) -> np.ndarray:
    """Internal wrench ``h_I = V^+ [h_1; h_2] = (h_1 - h_2)/2`` ([Costanzo] Eq. 2).

    Examples
    --------
    >>> internal_wrench([0, 0, 5, 0, 0, 0], [0, 0, -5, 0, 0, 0])
    array([0., 0., 5., 0., 0., 0.])
    """
    h1, h2 = _finger_pair(h1_g, h2_g)
    return 0.5 * (h1 - h2)


class GraspLoads(NamedTuple):
    """``(f_n, f_t, tau_n)`` of [Costanzo] Sec. II; unpacks like a tuple."""

    grasping_force_N: np.ndarray
    """Normal component of the internal wrench, ``f_n`` (> 0 when squeezing)."""
    tangential_force_N: np.ndarray
    """Norm of the tangential force of the external wrench, ``f_t`` >= 0."""
    torsion_Nm: np.ndarray
    """``|tau_n|``, magnitude of the external torque about the normal axis."""


def grasp_loads(h1_g, h2_g, normal_axis="x") -> GraspLoads:
    """Grasping force, tangential force and torsional moment of a two-finger grasp.

    Following [Costanzo] Sec. II: ``f_n`` is the normal component of the internal
    wrench ``(h_1 - h_2)/2``; ``f_t`` the norm of the two tangential force
    components of the external wrench ``h_1 + h_2`` ([Costanzo] aligns ``y_g``
    with it, so there it is the y component); ``tau_n`` the magnitude of the
    external torque about the normal axis (the signed value is
    ``external_wrench(h1_g, h2_g)[..., 3 + axis]``).

    Parameters
    ----------
    h1_g, h2_g : array_like, shape (..., 6)
        Finger wrenches ``[f, tau]`` (object on finger ``i``), same frame, same
        reference point; finger 1 on the ``+normal`` side.
    normal_axis : {"x", "y", "z"} or int, default "x"
        The grasp normal: ``"x"`` for the hand frame ``H`` of [Vina] Fig. 5,
        ``"z"`` for the grasp frame ``g`` of [Costanzo].

    Returns
    -------
    GraspLoads
        ``(grasping_force_N, tangential_force_N, torsion_Nm)``.

    Examples
    --------
    >>> f_n, f_t, tau_n = grasp_loads([6, 0, 3, 0.1, 0, 0], [-6, 0, 1, 0.1, 0, 0])
    >>> float(f_n), float(f_t), float(tau_n)
    (6.0, 4.0, 0.2)
    >>> grasp_loads([0, 0, 6, 0, 0, 0], [0, 0, -6, 0, 0, 0], normal_axis="z")[0]
    array(6.)
    """
    axis = _axis_index(normal_axis)
    t1, t2 = _tangential_indices(axis)
    ext = external_wrench(h1_g, h2_g)
    inner = internal_wrench(h1_g, h2_g)
    f_n = inner[..., axis]
    f_t = np.hypot(ext[..., t1], ext[..., t2])
    tau_n = np.abs(ext[..., 3 + axis])
    return GraspLoads(f_n, f_t, tau_n)


# --------------------------------------------------------------------------- hand frame


@dataclass(frozen=True)
class HandLoads:
    """Split of a hand-frame wrench into the loads of [Vina] Sec. III-A / IV.

    All arrays share the wrench's leading shape (``()`` for one wrench,
    ``(n,)`` for ``n``); ``tangential_direction`` has a trailing 2.
    """

    normal_force_N: np.ndarray
    """Force along the normal axis (``x_H``), signed."""
    tangential_force_N: np.ndarray
    """``f_t``: norm of the force in the tangential plane (``y_H``-``z_H``)."""
    torsion_Nm: np.ndarray
    """``tau_n = |torque about the normal axis|``."""
    torsion_signed_Nm: np.ndarray
    """Torque about the normal axis, signed (right-hand rule)."""
    tangential_direction: np.ndarray
    """Unit direction ``(..., 2)`` of the tangential force in (``y_H``, ``z_H``);
    ``(0, 0)`` where the tangential force is exactly zero."""
    tangential_angle_rad: np.ndarray
    """``atan2(f_z, f_y)`` of the tangential force (0 where it is zero)."""
    normal_axis: str = "x"
    """Which axis is the grasp normal."""

    @property
    def tangential_axes(self) -> tuple[str, str]:
        """Names of the two tangential axes, e.g. ``("y", "z")``."""
        t1, t2 = _tangential_indices(_AXES[self.normal_axis])
        return _NAMES[t1], _NAMES[t2]

    def to_pandas(self):
        """One row per wrench.

        Examples
        --------
        >>> hand_loads([[1, 3, 4, 0.5, 0, 0]]).to_pandas().columns.tolist()[:3]
        ['normal_force_N', 'tangential_force_N', 'torsion_Nm']
        """
        import pandas as pd

        a1, a2 = self.tangential_axes
        direction = np.atleast_2d(self.tangential_direction)
        return pd.DataFrame(
            {
                "normal_force_N": np.atleast_1d(self.normal_force_N),
                "tangential_force_N": np.atleast_1d(self.tangential_force_N),
                "torsion_Nm": np.atleast_1d(self.torsion_Nm),
                "torsion_signed_Nm": np.atleast_1d(self.torsion_signed_Nm),
                f"tangential_direction_{a1}": direction[..., 0].ravel(),
                f"tangential_direction_{a2}": direction[..., 1].ravel(),
                "tangential_angle_rad": np.atleast_1d(self.tangential_angle_rad),
            }
        )


def hand_loads(wrench_H, normal_axis="x") -> HandLoads:
    """Split hand-frame wrenches into normal force, tangential force and torsion.

    [Vina] Fig. 5 / Eq. 9: ``f_t`` is the force in the ``y_H``-``z_H`` plane
    (its norm), ``tau_n`` the torque about ``x_H``.

    Parameters
    ----------
    wrench_H : array_like, shape (..., 6)
        ``[f, tau]`` in frame ``H`` about its origin (e.g. the wrist F/T
        reading moved there with :func:`transform_wrench`).
    normal_axis : {"x", "y", "z"} or int, default "x"
        The grasp normal (``x_H`` in [Vina]).

    Examples
    --------
    >>> loads = hand_loads([2.0, 3.0, -4.0, -0.5, 0.1, 0.0])
    >>> float(loads.tangential_force_N), float(loads.torsion_Nm)
    (5.0, 0.5)
    >>> loads.tangential_direction, float(loads.torsion_signed_Nm)
    (array([ 0.6, -0.8]), -0.5)
    """
    w = _as_wrench("wrench_H", wrench_H)
    axis = _axis_index(normal_axis)
    t1, t2 = _tangential_indices(axis)
    f_a, f_b = w[..., t1], w[..., t2]
    f_t = np.hypot(f_a, f_b)
    safe = np.where(f_t > 0, f_t, 1.0)
    direction = np.stack([f_a / safe, f_b / safe], axis=-1)
    torsion = w[..., 3 + axis]
    return HandLoads(
        normal_force_N=w[..., axis],
        tangential_force_N=f_t,
        torsion_Nm=np.abs(torsion),
        torsion_signed_Nm=torsion,
        tangential_direction=direction,
        tangential_angle_rad=np.arctan2(f_b, f_a),
        normal_axis=_NAMES[axis],
    )


# --------------------------------------------------------------------------- transforms


def _rotation_translation(X_BA) -> tuple[np.ndarray, np.ndarray]:
    """(R_BA, p_BA) from a 4x4 matrix, an (R, p) pair or a pydrake RigidTransform."""
    if hasattr(X_BA, "GetAsMatrix4"):
        X_BA = X_BA.GetAsMatrix4()
    if isinstance(X_BA, tuple | list) and len(X_BA) == 2:
        R, p = X_BA
        if hasattr(R, "matrix"):  # pydrake RotationMatrix
            R = R.matrix()
        R = as_finite("X_BA rotation", R)
        p = as_finite("X_BA translation", p)
    else:
        X = as_finite("X_BA", X_BA)
        if X.shape[-2:] != (4, 4):
            raise ValueError(
                f"X_BA must be a (..., 4, 4) homogeneous matrix, an (R_BA, p_BA) pair or "
                f"a RigidTransform, got shape {X.shape}"
            )
        R, p = X[..., :3, :3], X[..., :3, 3]
    if R.ndim < 2 or R.shape[-2:] != (3, 3):
        raise ValueError(f"X_BA rotation must have shape (..., 3, 3), got {R.shape}")
    if p.ndim < 1 or p.shape[-1] != 3:
        raise ValueError(f"X_BA translation must have shape (..., 3), got {p.shape}")
    gram = np.einsum("...ki,...kj->...ij", R, R)
    if not np.allclose(gram, np.eye(3), atol=1e-6) or (np.linalg.det(R) <= 0).any():
        raise ValueError("X_BA rotation must be orthonormal with determinant +1")
    return R, p


def transform_wrench(wrench_A, X_BA) -> np.ndarray:
    """Re-express a wrench from frame A (about ``Ao``) in frame B (about ``Bo``).

    With ``X_BA = (R_BA, p_BA)`` the pose of A in B (``p_B = R_BA p_A + p_BA``,
    so ``p_BA`` is the position of ``Ao`` from ``Bo`` in B), the force is only
    rotated, and the torque picks up the lever arm from ``Bo`` to the line of
    action through ``Ao``:

    ``f_B = R_BA f_A``,
    ``tau_B = R_BA tau_A + p_BA × f_B``.

    (Moment about ``Bo`` = moment about ``Ao`` + ``(p_Ao - p_Bo) × f``.)  This
    is Drake's ``F_Ao_A.Rotate(R_BA).Shift(-p_BA)``, in force-first order.  The
    power ``wrench · twist`` is invariant, and transforms compose:
    ``transform_wrench(transform_wrench(w, X_BA), X_CB) ==
    transform_wrench(w, X_CB @ X_BA)``.

    Parameters
    ----------
    wrench_A : array_like, shape (..., 6)
        ``[f, tau]`` expressed in A, torque about ``Ao`` (e.g. the wrist F/T
        reading in the sensor frame S).
    X_BA : (..., 4, 4) array, (R_BA, p_BA) pair, or pydrake RigidTransform
        Pose of frame A in frame B (e.g. ``X_HS`` to move S to the hand frame H).

    Returns
    -------
    numpy.ndarray, shape (..., 6)
        ``[f_B, tau_B]``, torque about ``Bo``.

    Examples
    --------
    A 10 N force along ``z_A`` at ``Ao``, which sits 0.1 m along ``x_B`` from
    ``Bo``, makes ``0.1 x 10 = 1`` N·m about ``-y_B``:

    >>> transform_wrench([0, 0, 10, 0, 0, 0], (np.eye(3), [0.1, 0, 0]))
    array([ 0.,  0., 10.,  0., -1.,  0.])
    """
    w = _as_wrench("wrench_A", wrench_A)
    R, p = _rotation_translation(X_BA)
    f_B = np.einsum("...ij,...j->...i", R, w[..., :3])
    tau_B = np.einsum("...ij,...j->...i", R, w[..., 3:]) + np.cross(p, f_B)
    return np.concatenate([f_B, tau_B], axis=-1)
