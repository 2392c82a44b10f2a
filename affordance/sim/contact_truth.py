"""GROUND TRUTH of the pad/object contacts, read from Drake's ``ContactResults``.

For validation and for the simulated world's own laws (:mod:`affordance.sim.stick_slip`)
only: a learner or controller that stands in for the robot may NOT use it -- the robot
senses the grasp through its wrist F/T sensor (:mod:`affordance.sim.ft_sensor`) alone.

Per pad P (a body carrying fingertip geometry) the truth is the contact between P and the
object O, hydroelastic patches and point pairs alike:

* ``force_W``: the force on O from P, ``f = f_n n + f_t``; ``normal_force_N = f . n`` (grip)
  and the friction force ``f_t``;
* ``moment_C_W``: the moment on O from P about the contact centroid C; its normal part
  ``torsion_Nm = m . n`` is the torsional friction ([Vina] Sec. III-A);
* ``p_WC`` / ``p_OC``: the centroid (normal-force weighted over patches and points), in W and
  in O's body frame;
* ``normal_W``: unit contact normal pointing from P into O (area-weighted face normals of a
  hydroelastic patch, Drake's ``nhat`` of a point pair), oriented so that ``f . n >= 0``;
* ``slip_velocity_W``: velocity of O's material point at C relative to P's, tangential part;
  ``spin_rad_s = (w_O - w_P) . n``, the relative rotation rate about the normal;
  ``patch_radius_m``: ``sqrt(area / pi)`` of the patch, so ``|v_t| + |spin| patch_radius_m``
  bounds the slip speed anywhere in the patch (``PadContactTruth.max_slip_speed_m_s``).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from math import pi, sqrt

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialVelocity
from pydrake.multibody.plant import ContactResults
from pydrake.systems.framework import BasicVector, LeafSystem

__all__ = [
    "PAD_TRUTH_FIELDS",
    "ContactTruthSystem",
    "PadContactTruth",
    "body_kinematics",
    "compute_pad_contact_truth",
    "contact_truth_names",
    "geometry_body_map",
]

#: (name, size) of one pad's block in :class:`ContactTruthSystem`'s output vector.
PAD_TRUTH_FIELDS = (
    ("force_W", 3),
    ("moment_C_W", 3),
    ("p_WC", 3),
    ("p_OC", 3),
    ("normal_W", 3),
    ("slip_velocity_W", 3),
    ("spin_rad_s", 1),
    ("patch_radius_m", 1),
    ("normal_force_N", 1),
    ("torsion_Nm", 1),
    ("in_contact", 1),
)
_PAD_SIZE = sum(n for _, n in PAD_TRUTH_FIELDS)


@dataclass(frozen=True)
class PadContactTruth:
    """Ground-truth contact between one pad and the object (see the module docstring).

    The derived quantities (normal force, torsion, slip speeds) are computed once, on first
    use: the stick/slip law and the truth record read them every step.
    """

    force_W: np.ndarray
    moment_C_W: np.ndarray
    p_WC: np.ndarray
    p_OC: np.ndarray
    normal_W: np.ndarray
    slip_velocity_W: np.ndarray
    spin_rad_s: float
    patch_radius_m: float  # sqrt(area / pi) of a patch; max point distance from C for points
    num_elements: int  # hydroelastic faces + point pairs

    @property
    def in_contact(self) -> bool:
        return self.num_elements > 0

    @cached_property
    def normal_force_N(self) -> float:
        return float(self.force_W @ self.normal_W)

    @cached_property
    def friction_force_W(self) -> np.ndarray:
        return self.force_W - self.normal_force_N * self.normal_W

    @cached_property
    def torsion_Nm(self) -> float:
        return float(self.moment_C_W @ self.normal_W)

    @cached_property
    def slip_speed_m_s(self) -> float:
        """Tangential slip speed at the centroid C."""
        return sqrt(float(self.slip_velocity_W @ self.slip_velocity_W))

    @cached_property
    def max_slip_speed_m_s(self) -> float:
        """Fastest slip in the patch: ``|v_t(C)| + |spin| * patch_radius_m``."""
        return self.slip_speed_m_s + abs(self.spin_rad_s) * self.patch_radius_m

    def as_vector(self) -> np.ndarray:
        """The pad block of :data:`PAD_TRUTH_FIELDS`, shape (23,)."""
        return np.concatenate(
            [
                self.force_W,
                self.moment_C_W,
                self.p_WC,
                self.p_OC,
                self.normal_W,
                self.slip_velocity_W,
                [
                    self.spin_rad_s,
                    self.patch_radius_m,
                    self.normal_force_N,
                    self.torsion_Nm,
                    float(self.in_contact),
                ],
            ]
        )


def _no_contact() -> PadContactTruth:
    z = np.zeros(3)
    return PadContactTruth(z, z, z, z, z, z, 0.0, 0.0, 0)


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b for 3-vectors (np.cross is ~20x slower on single vectors; Python floats, the
    same IEEE products and differences as numpy's scalars, another 2x)."""
    a0, a1, a2 = a.tolist()
    b0, b1, b2 = b.tolist()
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def _patch_normal(surface) -> np.ndarray:
    """Area-weighted mean face normal of a hydroelastic contact surface (unnormalized)."""
    area, normal = surface.area, surface.face_normal
    return sum((area(f) * normal(f) for f in range(surface.num_faces())), np.zeros(3))


def compute_pad_contact_truth(
    contact_results: ContactResults,
    X_WB: list,
    V_WB: list,
    object_index: int,
    pad_indices: list[int],
    geometry_body: dict,
    *,
    need_normals: bool = True,
) -> list[PadContactTruth]:
    """Ground truth of every pad's contact with the object (GROUND TRUTH: validation only).

    Parameters
    ----------
    contact_results : ContactResults
        From the plant's ``get_contact_results_output_port()``.
    X_WB, V_WB : list or dict
        Poses and spatial velocities of the object and the pads, indexed by ``BodyIndex``:
        the plant's ``get_body_poses_output_port`` / ``get_body_spatial_velocities_output_port``
        lists, or :func:`body_kinematics` of just those bodies (the same values, without
        copying every body's).
    object_index, pad_indices : int, list of int
        Body indices of the object and of the pads.
    geometry_body : dict
        ``GeometryId -> body index`` for the collision geometries of object and pads.
    need_normals : bool
        If False, skip the per-face normal average of hydroelastic patches (the costly part)
        and use the direction from the pad body's origin to the centroid (exact for a sphere
        pad centred on its body origin).

    Returns
    -------
    list of PadContactTruth
        One per pad, in the order of ``pad_indices``.
    """
    pads = {int(p): i for i, p in enumerate(pad_indices)}
    o = int(object_index)
    elements = [[] for _ in pad_indices]  # per pad: (f, m_C, p_C, n, count, area) on O

    for k in range(contact_results.num_hydroelastic_contacts()):
        info = contact_results.hydroelastic_contact_info(k)
        s = info.contact_surface()
        bM = geometry_body.get(s.id_M())
        bN = geometry_body.get(s.id_N())
        if bM == o and bN in pads:
            sign, pad = 1.0, pads[bN]
        elif bN == o and bM in pads:
            sign, pad = -1.0, pads[bM]
        else:
            continue
        F = info.F_Ac_W()  # on the body of M, at the centroid C
        f, m = (
            (F.translational(), F.rotational())
            if sign > 0
            else (-F.translational(), -F.rotational())
        )
        p_C = s.centroid()
        n = _patch_normal(s) if need_normals else p_C - X_WB[pad_indices[pad]].translation()
        elements[pad].append((f, m, p_C, _oriented(n, f), s.num_faces(), s.total_area()))

    for k in range(contact_results.num_point_pair_contacts()):
        info = contact_results.point_pair_contact_info(k)
        bA, bB = int(info.bodyA_index()), int(info.bodyB_index())
        if bB == o and bA in pads:
            sign, pad = 1.0, pads[bA]
        elif bA == o and bB in pads:
            sign, pad = -1.0, pads[bB]
        else:
            continue
        f = sign * info.contact_force()  # contact_force() acts on body B
        n = _oriented(np.array(info.point_pair().nhat_BA_W), f)
        elements[pad].append((f, np.zeros(3), info.contact_point(), n, 1, 0.0))

    X_WO, V_WO = X_WB[o], V_WB[o]
    p_WO, v_WO, w_WO = X_WO.translation(), V_WO.translational(), V_WO.rotational()
    X_OW = None
    out = []
    for i, elems in enumerate(elements):
        if not elems:
            out.append(_no_contact())
            continue
        f, m_C, p_WC, n, count, radius = elems[0] if len(elems) == 1 else _aggregate(elems)
        if len(elems) == 1:
            radius = sqrt(radius / pi)
        X_OW = X_WO.inverse() if X_OW is None else X_OW
        p = pad_indices[i]
        V_WP = V_WB[p]
        w_WP = V_WP.rotational()
        v = (v_WO + _cross(w_WO, p_WC - p_WO)) - (
            V_WP.translational() + _cross(w_WP, p_WC - X_WB[p].translation())
        )  # the velocity of O's material point at C less P's
        out.append(
            PadContactTruth(
                force_W=f,
                moment_C_W=m_C,
                p_WC=p_WC,
                p_OC=X_OW.multiply(p_WC),
                normal_W=n,
                slip_velocity_W=v - (v @ n) * n,
                spin_rad_s=float((w_WO - w_WP) @ n),
                patch_radius_m=radius,
                num_elements=int(count),
            )
        )
    return out


def body_kinematics(plant_context, bodies: dict) -> tuple[dict, dict]:
    """``({index: X_WB}, {index: V_WB})`` now of ``bodies`` (``{BodyIndex as int: Body}``):
    the entries of the plant's body-pose and body-velocity ports for those bodies only (the
    same kinematics cache; the ports copy every body of the plant into Python, ~20x dearer
    for the station's 28 bodies)."""
    X, V = {}, {}
    for i, body in bodies.items():
        X[i] = body.EvalPoseInWorld(plant_context)
        V[i] = body.EvalSpatialVelocityInWorld(plant_context)
    return X, V


def _oriented(n: np.ndarray, f: np.ndarray) -> np.ndarray:
    """``n`` normalized and flipped so that the force ``f`` on the object has ``f . n >= 0``."""
    nn = sqrt(n @ n)
    if nn == 0.0:
        return n
    return n / nn if f @ n >= 0 else n / -nn


def _aggregate(elems):
    """Several patches / points of one pad -> one (f, m_C, centroid C, n, count, radius)."""
    w = np.array([max(abs(float(e[0] @ e[3])), 1e-300) for e in elems])  # normal forces
    f = sum((e[0] for e in elems), np.zeros(3))
    p_WC = np.array([e[2] for e in elems]).T @ w / w.sum()
    m_C = sum((e[1] + _cross(e[2] - p_WC, e[0]) for e in elems), np.zeros(3))
    n = np.array([e[3] for e in elems]).T @ w
    nn = sqrt(n @ n)
    # radius: farthest point / patch edge (patch of area A about its own centroid) from C
    radius = max(sqrt(float((e[2] - p_WC) @ (e[2] - p_WC))) + sqrt(e[5] / pi) for e in elems)
    return f, m_C, p_WC, (n / nn if nn > 0 else n), sum(e[4] for e in elems), radius


def contact_truth_names(num_pads: int) -> list[str]:
    """Column names of :class:`ContactTruthSystem`'s output, e.g. ``pad0_force_W_x``.

    >>> contact_truth_names(1)[:4]
    ['pad0_force_W_x', 'pad0_force_W_y', 'pad0_force_W_z', 'pad0_moment_C_W_x']
    >>> contact_truth_names(2)[-3:]
    ['total_moment_Oo_W_x', 'total_moment_Oo_W_y', 'total_moment_Oo_W_z']
    """
    names = []
    blocks = [(f"pad{i}_{n}", s) for i in range(num_pads) for n, s in PAD_TRUTH_FIELDS]
    blocks += [("total_force_W", 3), ("total_moment_Oo_W", 3)]
    for name, size in blocks:
        names += [f"{name}_{c}" for c in "xyz"] if size == 3 else [name]
    return names


class ContactTruthSystem(LeafSystem):
    """GROUND TRUTH contact forces, torsion, centroids and slip of each pad on the object.

    Input ports (connect from the plant): ``"contact_results"``, ``"body_poses"``,
    ``"body_spatial_velocities"``.  Output port ``"contact_truth"``: for each pad in order the
    block :data:`PAD_TRUTH_FIELDS` (23 numbers), then the total force on the object and its
    total moment about the object's origin Oo, both in W (6 numbers); column names from
    :func:`contact_truth_names`.  Validation only: the learner may not use it.
    """

    def __init__(self, plant, object_body, pad_bodies) -> None:
        super().__init__()
        self._object = int(object_body.index())
        self._pads = [int(b.index()) for b in pad_bodies]
        if not self._pads:
            raise ValueError("pad_bodies must name at least one body")
        self._geometry_body = geometry_body_map(plant, [object_body, *pad_bodies])
        self.DeclareAbstractInputPort("contact_results", AbstractValue.Make(ContactResults()))
        self.DeclareAbstractInputPort("body_poses", AbstractValue.Make([RigidTransform()]))
        self.DeclareAbstractInputPort(
            "body_spatial_velocities", AbstractValue.Make([SpatialVelocity()])
        )
        self._size = _PAD_SIZE * len(self._pads) + 6
        self.DeclareVectorOutputPort("contact_truth", self._size, self._calc_truth)

    @property
    def names(self) -> list[str]:
        return contact_truth_names(len(self._pads))

    def connect(self, builder, plant) -> None:
        """Connect the three input ports to ``plant``'s output ports."""
        builder.Connect(plant.get_contact_results_output_port(), self.get_input_port(0))
        builder.Connect(plant.get_body_poses_output_port(), self.get_input_port(1))
        builder.Connect(plant.get_body_spatial_velocities_output_port(), self.get_input_port(2))

    def _calc_truth(self, context, output: BasicVector) -> None:
        X_WB = self.get_input_port(1).Eval(context)
        truth = compute_pad_contact_truth(
            self.get_input_port(0).Eval(context),
            X_WB,
            self.get_input_port(2).Eval(context),
            self._object,
            self._pads,
            self._geometry_body,
        )
        p_WOo = X_WB[self._object].translation()
        f_tot = sum((t.force_W for t in truth), np.zeros(3))
        m_tot = sum((t.moment_C_W + _cross(t.p_WC - p_WOo, t.force_W) for t in truth), np.zeros(3))
        output.SetFromVector(np.concatenate([*(t.as_vector() for t in truth), f_tot, m_tot]))


def geometry_body_map(plant, bodies) -> dict:
    """``GeometryId -> body index`` for the collision geometries of ``bodies``."""
    out = {}
    for b in bodies:
        for g in plant.GetCollisionGeometriesForBody(b):
            out[g] = int(b.index())
    return out
