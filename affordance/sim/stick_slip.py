"""Static/kinetic (stick/slip) Coulomb friction for Drake's discrete solvers.

Drake's discrete contact solvers (SAP, lagged, similar) use only the DYNAMIC coefficient: a
sliding grasp in Drake 1.51 peaks at ``mu_d f_n`` (measured peak/kinetic = 1.000), so the
static peak ``f_slip = mu_s f_n`` of [Vina] Sec. III-A Eq. 2 / Fig. 3 never shows.  This
module makes the static peak part of the simulated world: a state machine on the GROUND
TRUTH relative slip of pads and object (:mod:`affordance.sim.contact_truth`) switches the
Coulomb coefficient in the SceneGraph *context* (``SceneGraph.AssignRole(context, ...,
RoleAssign.kReplace)``) from ``mu_s`` to ``mu_d`` when the grasp starts to slip and back
when it sticks again.

Each pad has its own stick/slip state (:class:`SlipThresholds` on that pad's slip).  The
object's geometries carry ONE coefficient for all pads, so while some pads slip and others
stick (partial slip: at lift-off a box tilting in the compliant pads slides on one pad while
it sticks on the other) the coefficient is the normal-force-weighted mean
``mu = sum_i mu_i n_i / sum_i n_i`` of the pads' own coefficients (``mu_s`` sticking,
``mu_d`` slipping): the grasp's total Coulomb capacity ``sum_i mu_i n_i`` is then exact, only
its split between the pads is not.  (Switching every pad to ``mu_d`` when one slips -- the
law's former behaviour, ``partial_slip=False`` -- takes 25 % of its static capacity from a
pad that still sticks, and turns a local slip at lift-off into a whole grasp spinning at the
kinetic level.)

Only the object's geometries are re-assigned: re-assigning a compliant pad re-meshes it
(2.4 ms per switch with the default level-2 pad mesh, 6-18 ms for finer ones) while the rigid
object costs about 0.2 ms.  Drake combines the two
coefficients of a contact pair as ``mu = 2 mu_1 mu_2 / (mu_1 + mu_2)`` (:func:`combined_friction`),
so the object's coefficient is solved from the pad's for the wanted COMBINED value
(:func:`object_friction_for`); it is the combined coefficient that equals ``mu_s`` or ``mu_d``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from math import sqrt

import numpy as np
from pydrake.geometry import ProximityProperties, RoleAssign
from pydrake.multibody.plant import CoulombFriction

from affordance._validation import as_nonnegative, as_positive
from affordance.sim.contact_truth import (
    _cross,
    body_kinematics,
    compute_pad_contact_truth,
    geometry_body_map,
)

__all__ = [
    "SlipThresholds",
    "StickSlipFriction",
    "Transition",
    "combined_friction",
    "object_friction_for",
]


def combined_friction(mu_1, mu_2):
    """Drake's combined Coulomb coefficient of a contact pair, ``2 mu_1 mu_2 / (mu_1 + mu_2)``.

    (Drake ``CalcContactFrictionFromSurfaceProperties``; 0 when both are 0.)

    >>> combined_friction(1.0, 1.0), combined_friction(1.0, 0.5)
    (1.0, 0.6666666666666666)
    >>> combined_friction([0.0, 2.0], [0.0, 2.0])
    array([0., 2.])
    """
    a = as_nonnegative("mu_1", mu_1)
    b = as_nonnegative("mu_2", mu_2)
    s = a + b
    out = np.divide(2.0 * a * b, s, out=np.zeros(np.broadcast(a, b).shape), where=s > 0)
    return float(out) if out.ndim == 0 else out


def object_friction_for(mu_combined, mu_pad):
    """The object's coefficient that makes ``combined_friction(mu_pad, mu_obj) == mu_combined``.

    Inverting ``mu_c = 2 mu_p mu_o / (mu_p + mu_o)`` gives ``mu_o = mu_c mu_p / (2 mu_p - mu_c)``;
    reachable for ``0 <= mu_c < 2 mu_p`` (``mu_o -> inf`` as ``mu_c -> 2 mu_p``).

    >>> object_friction_for(0.7, 1.0)
    0.5384615384615384
    >>> round(combined_friction(1.0, object_friction_for(0.7, 1.0)), 12)
    0.7
    >>> object_friction_for(2.0, 1.0)
    Traceback (most recent call last):
    ...
    ValueError: mu_combined must be < 2 mu_pad = 2.0 to be reachable, got 2.0
    """
    c = as_nonnegative("mu_combined", mu_combined)
    p = as_positive("mu_pad", mu_pad)
    if (c >= 2.0 * p).any():
        raise ValueError(
            f"mu_combined must be < 2 mu_pad = {float(np.max(2.0 * p))!r} to be reachable, "
            f"got {float(np.max(c))!r}"
        )
    out = c * p / (2.0 * p - c)
    return float(out) if out.ndim == 0 else out


@dataclass(frozen=True)
class SlipThresholds:
    """Hysteresis of the stick/slip state machine on the ground-truth slip speed.

    The slip speed of a pad is the fastest slip in its contact patch,
    ``|v_t(C)| + |spin| a`` (tangential slip at the centroid C plus the relative spin about the
    normal times the patch radius a; ``PadContactTruth.max_slip_speed_m_s``), so translational
    and torsional slip are judged alike.  A pad goes stick -> slip when its slip speed exceeds
    ``slip_speed_on_m_s`` and slip -> stick when it falls below ``slip_speed_off_m_s``
    (:class:`StickSlipFriction` says how the pads' states set the coefficient).

    Drake's discrete friction is regularized: under a growing twist the patch slips from the
    rim inwards and the friction torque reaches its Coulomb limit only once the slip speed in
    most of the patch is well above the regularization scale (a fraction of a mm/s); judging
    by the rim speed makes the captured fraction the same at every grip force.  With ``on`` =
    2 mm/s the switch captures the translational peak within 0.3 % and the torsional one
    within 0.4 % of the Coulomb limit, provided the twist is fast enough for the rim to
    reach ``on`` at all (``rate > slip_speed_on / a``: 0.5 rad/s for a 4 mm patch; the rig
    twists at 0.6 rad/s).  Under a steady load the creep in stick is a few um/s (5 um/s with
    a 100 g box hanging in a 10 N grasp), far below ``off``.
    """

    slip_speed_on_m_s: float = 2e-3
    slip_speed_off_m_s: float = 5e-4

    def __post_init__(self) -> None:
        for name in ("slip_speed_on_m_s", "slip_speed_off_m_s"):
            as_positive(name, getattr(self, name))
        if self.slip_speed_off_m_s > self.slip_speed_on_m_s:
            raise ValueError(
                f"slip_speed_off_m_s ({self.slip_speed_off_m_s!r}) must be <= "
                f"slip_speed_on_m_s ({self.slip_speed_on_m_s!r})"
            )


@dataclass(frozen=True)
class Transition:
    """A switch of the grasp's state, time and new state -- ``"slip"`` (every touching pad
    slips), ``"partial"`` (some do) or ``"stick"`` (none does) -- and the ground-truth slip of
    the pad whose switch caused it.

    ``max_slip_speed_m_s`` is that pad's criterion (:class:`SlipThresholds`),
    ``slip_speed_m_s`` and ``spin_rad_s`` its centroid slip speed and relative spin.
    """

    time_s: float
    state: str
    max_slip_speed_m_s: float
    slip_speed_m_s: float
    spin_rad_s: float


class StickSlipFriction:
    """Stick/slip Coulomb law on one object gripped by pads, acting through the SceneGraph.

    Parameters
    ----------
    plant, scene_graph
        The discrete ``MultibodyPlant`` and its ``SceneGraph`` (as in the simulator's diagram).
    object_body, pad_bodies
        The gripped body and the fingertip bodies.  Every pad geometry must carry the same
        Coulomb coefficient ``mu_pad`` (its dynamic value is what Drake uses).
    mu_static, mu_kinetic
        Target COMBINED (pad, object) coefficients in stick and in slip,
        ``0 <= mu_kinetic <= mu_static < 2 mu_pad``.
    thresholds
        :class:`SlipThresholds` of the state machine.
    mu_of_contact_point
        Optional ``p_O -> (mu_s, mu_d)``: position-dependent friction (ground truth of a
        "varying object"), evaluated at the contact centroid in the object's frame O.  With
        two pads it is evaluated at their normal-force-weighted mean centroid and applied to
        every object geometry: a single collision geometry has a single coefficient, so pads
        on regions of different friction get the mean point's value.  To give each pad its own
        region, build the object from several collision geometries (patches) and use
        ``geometry_friction``.
    geometry_friction
        Optional ``GeometryId -> (mu_s, mu_d)`` for object geometries with their own
        coefficients; it takes precedence over ``mu_of_contact_point`` and the constants.
    mu_tolerance
        A geometry is re-assigned only when its target changes by more than this (matters for
        ``mu_of_contact_point``, whose value moves with the contact).
    exact_normals
        Use the area-weighted face normals of hydroelastic patches (costly in Python) instead
        of the pad-origin-to-centroid direction (exact for sphere pads centred on the body).
    partial_slip
        True (default): every pad has its own state and a partial slip mixes the
        coefficients (see the module docstring).  False: the former global law, every pad
        ``mu_d`` from the moment any pad slips until every pad sticks again.
    refresh_steps
        The contact results are parsed at least every ``refresh_steps`` updates.  In between,
        the slip speed is estimated from the bodies' current velocities at the last parsed
        contact centroids and normals (fixed in the pad frames), and a full parse is done
        whenever that estimate comes within a factor 2 of the threshold that would switch the
        state -- so switches are decided on freshly parsed contacts.  ``1`` parses every step;
        ``mu_of_contact_point`` parses every step too (the position matters).

    Use: build the diagram, create the ``Simulator``, then :meth:`reset` once and call
    :meth:`update` after every plant step (:func:`affordance.world.advance` does both).
    """

    def __init__(
        self,
        plant,
        scene_graph,
        object_body,
        pad_bodies: Sequence,
        mu_static: float,
        mu_kinetic: float,
        *,
        thresholds: SlipThresholds | None = None,
        mu_of_contact_point: Callable[[np.ndarray], tuple[float, float]] | None = None,
        geometry_friction: Mapping | None = None,
        mu_tolerance: float = 1e-3,
        exact_normals: bool = False,
        partial_slip: bool = True,
        refresh_steps: int = 8,
    ) -> None:
        if not plant.is_finalized() or not plant.time_step() > 0:
            raise ValueError("StickSlipFriction needs a finalized, discrete MultibodyPlant")
        self._plant = plant
        self._sg = scene_graph
        self._object = int(object_body.index())
        self._pads = [int(b.index()) for b in pad_bodies]
        if not self._pads:
            raise ValueError("pad_bodies must name at least one body")
        self._bodies = {int(b.index()): b for b in (object_body, *pad_bodies)}
        self.thresholds = SlipThresholds() if thresholds is None else thresholds
        self._mu_of_point = mu_of_contact_point
        self._mu_tol = float(as_nonnegative("mu_tolerance", mu_tolerance))
        self._exact_normals = bool(exact_normals)
        self.partial_slip = bool(partial_slip)
        if int(refresh_steps) < 1:
            raise ValueError(f"refresh_steps must be >= 1, got {refresh_steps!r}")
        self._refresh = int(refresh_steps)
        self._cache: list | None = None  # per touching pad: (pad index, p_PC, n_P, radius)
        self._since_full = 0
        self._geometry_body = geometry_body_map(plant, [object_body, *pad_bodies])
        inspector = scene_graph.model_inspector()
        pad_mu = {
            inspector.GetProximityProperties(g)
            .GetProperty("material", "coulomb_friction")
            .dynamic_friction()
            for b in pad_bodies
            for g in plant.GetCollisionGeometriesForBody(b)
        }
        if len(pad_mu) != 1:
            raise ValueError(
                f"all pad geometries must share one Coulomb coefficient, got {sorted(pad_mu)!r}"
            )
        self.mu_pad = float(pad_mu.pop())
        self._object_geometries = list(plant.GetCollisionGeometriesForBody(object_body))
        if not self._object_geometries:
            raise ValueError(f"object body {object_body.name()!r} has no collision geometry")
        self._base = {
            g: ProximityProperties(inspector.GetProximityProperties(g))
            for g in self._object_geometries
        }
        self._constant = self._check_pair("mu_static/mu_kinetic", (mu_static, mu_kinetic))
        self._per_geometry = {}
        for g, pair in dict(geometry_friction or {}).items():
            if g not in self._base:
                raise ValueError(f"geometry_friction names {g!r}, not a geometry of the object")
            self._per_geometry[g] = self._check_pair(f"geometry_friction[{g!r}]", pair)
        self.state = "stick"
        self._slipping: dict[int, bool] = dict.fromkeys(self._pads, False)
        self._slip_weight = 0.0  # normal-force share of the slipping pads (0 stick, 1 slip)
        self.transitions: list[Transition] = []
        self.num_assignments = 0
        self._assigned: dict = {}

    def _check_pair(self, name: str, pair) -> tuple[float, float]:
        mu_s, mu_d = (float(x) for x in pair)
        as_nonnegative(f"{name} mu_static", mu_s)
        as_nonnegative(f"{name} mu_kinetic", mu_d)
        if mu_d > mu_s:
            raise ValueError(f"{name}: mu_kinetic {mu_d!r} must be <= mu_static {mu_s!r}")
        if mu_s >= 2.0 * self.mu_pad:
            raise ValueError(
                f"{name}: mu_static {mu_s!r} must be < 2 mu_pad = {2.0 * self.mu_pad!r} to be "
                "reachable by changing the object's coefficient alone; raise the pads' mu"
            )
        return mu_s, mu_d

    @property
    def plant(self):
        return self._plant

    # -- ground truth -------------------------------------------------------------------
    def pad_truth(self, root_context):
        """Ground-truth :class:`~affordance.sim.contact_truth.PadContactTruth` per pad now."""
        pc = self._plant.GetMyContextFromRoot(root_context)
        X, V = body_kinematics(pc, self._bodies)
        return compute_pad_contact_truth(
            self._plant.get_contact_results_output_port().Eval(pc),
            X,
            V,
            self._object,
            self._pads,
            self._geometry_body,
            need_normals=self._exact_normals,
        )

    def combined_coefficient(self, root_context, object_geometry=None) -> float:
        """The combined (pad, object) coefficient now in force, read back from SceneGraph."""
        g = self._object_geometries[0] if object_geometry is None else object_geometry
        sgc = self._sg.GetMyContextFromRoot(root_context)
        inspector = self._sg.get_query_output_port().Eval(sgc).inspector()
        props = inspector.GetProximityProperties(g)
        mu_o = props.GetProperty("material", "coulomb_friction").dynamic_friction()
        return combined_friction(self.mu_pad, mu_o)

    # -- law ----------------------------------------------------------------------------
    def _targets(self, truth) -> dict:
        """Wanted combined coefficient of every object geometry in the current state:
        ``mu_s + w (mu_d - mu_s)``, ``w`` the slipping pads' share of the normal force."""
        share = self._slip_weight

        def mix(pair):
            return pair[0] + share * (pair[1] - pair[0])

        default = self._constant
        if self._mu_of_point is None and not self._per_geometry:
            return dict.fromkeys(self._object_geometries, mix(default))
        if self._mu_of_point is not None:
            touching = [t for t in truth if t.in_contact]
            if touching:
                w = np.array([max(t.normal_force_N, 0.0) for t in touching]) + 1e-300
                p_O = np.array([t.p_OC for t in touching]).T @ w / w.sum()
            else:
                p_O = np.zeros(3)
            default = self._check_pair("mu_of_contact_point(p_O)", self._mu_of_point(p_O))
        return {g: mix(self._per_geometry.get(g, default)) for g in self._object_geometries}

    def _assign(self, root_context, targets: dict, *, force: bool = False) -> bool:
        sgc = None
        for g, mu_c in targets.items():
            old = self._assigned.get(g)
            if not force and old is not None and abs(old - mu_c) <= self._mu_tol:
                continue
            if sgc is None:
                sgc = self._sg.GetMyMutableContextFromRoot(root_context)
            mu_o = object_friction_for(mu_c, self.mu_pad)
            props = ProximityProperties(self._base[g])
            props.UpdateProperty("material", "coulomb_friction", CoulombFriction(mu_o, mu_o))
            self._sg.AssignRole(sgc, self._plant.get_source_id(), g, props, RoleAssign.kReplace)
            self._assigned[g] = mu_c
            self.num_assignments += 1
        return sgc is not None

    def reset(self, root_context) -> None:
        """Start in stick: assign the static coefficients and clear the transitions."""
        self.state = "stick"
        self._slipping = dict.fromkeys(self._pads, False)
        self._slip_weight = 0.0
        self.transitions = []
        self._assigned = {}
        self._cache = None
        self._assign(root_context, self._targets(self.pad_truth(root_context)), force=True)

    def _estimate(self, root_context) -> list[tuple[int, float]]:
        """``(pad, slip speed)`` of every cached touching pad from the current body
        velocities at its cached contact centroid and normal."""
        X, V = body_kinematics(self._plant.GetMyContextFromRoot(root_context), self._bodies)
        X_WO, V_WO = X[self._object], V[self._object]
        p_WO, v_WO, w_WO = X_WO.translation(), V_WO.translational(), V_WO.rotational()
        speeds = []
        for pad, p_PC, n_P, radius in self._cache:
            X_WP, V_WP = X[pad], V[pad]
            p_WC = X_WP.multiply(p_PC)
            n = X_WP.rotation().multiply(n_P)
            w_rel = w_WO - V_WP.rotational()
            v = (
                v_WO
                + _cross(w_WO, p_WC - p_WO)
                - V_WP.translational()
                - _cross(V_WP.rotational(), p_WC - X_WP.translation())
            )
            v_t = v - (v @ n) * n
            speeds.append((pad, sqrt(v_t @ v_t) + abs(w_rel @ n) * radius))
        return speeds

    def _remember(self, root_context, truth) -> None:
        X, _ = body_kinematics(self._plant.GetMyContextFromRoot(root_context), self._bodies)
        cache = []
        for pad, t in zip(self._pads, truth, strict=True):
            if t.in_contact:
                X_PW = X[pad].inverse()
                cache.append(
                    (
                        pad,
                        X_PW.multiply(t.p_WC),
                        X_PW.rotation().multiply(t.normal_W),
                        t.patch_radius_m,
                    )
                )
        self._cache = cache
        self._since_full = 0

    def update(self, root_context, truth: Sequence | None = None) -> bool:
        """Advance the state machine from the current plant state; True if it re-assigned.

        ``truth``: the current :meth:`pad_truth` when the caller computed it anyway (e.g. to
        record the ground truth every step); the law then uses it and skips its own
        evaluation.  It must be the truth of this law's pads, in their order, at this state.
        """
        th = self.thresholds
        if truth is not None:
            if len(truth) != len(self._pads):
                raise ValueError(f"truth must have one entry per pad ({len(self._pads)}), "
                                 f"got {len(truth)}")  # fmt: skip
        elif (
            self._cache is not None
            and self._since_full < self._refresh
            and self._mu_of_point is None
            and self.state != "partial"  # the mix follows the normal forces: parse
        ):
            far = all(
                v > 2.0 * th.slip_speed_off_m_s
                if self._slipping[pad]
                else v < 0.5 * th.slip_speed_on_m_s
                for pad, v in self._estimate(root_context)
            )
            if far:  # no switch possible: nothing to do
                self._since_full += 1
                return False
        if truth is None:
            truth = self.pad_truth(root_context)
            self._remember(root_context, truth)
        else:  # the caller's truth; a later update without one re-evaluates in full
            self._cache = None
        self._advance(root_context, truth)
        return self._assign(root_context, self._targets(truth))

    def _advance(self, root_context, truth) -> None:
        """Each pad's state machine, then the grasp's state and the slipping share."""
        th = self.thresholds
        switched = None
        for pad, t in zip(self._pads, truth, strict=True):
            was = self._slipping[pad]
            v = t.max_slip_speed_m_s if t.in_contact else 0.0
            now = v >= th.slip_speed_off_m_s if was else v > th.slip_speed_on_m_s
            if now != was:
                self._slipping[pad] = now
                switched = t
        touching = [(pad, t) for pad, t in zip(self._pads, truth, strict=True) if t.in_contact]
        slipping = [(pad, t) for pad, t in touching if self._slipping[pad]]
        if not self.partial_slip:  # former global law: one slipping pad makes all kinetic
            if self.state == "stick":
                all_slip = bool(slipping)
            else:
                all_slip = any(t.max_slip_speed_m_s >= th.slip_speed_off_m_s for _, t in touching)
            new = "slip" if all_slip else "stick"
            self._slip_weight = 1.0 if all_slip else 0.0
        else:
            n_all = sum(max(t.normal_force_N, 0.0) for _, t in touching)
            n_slip = sum(max(t.normal_force_N, 0.0) for _, t in slipping)
            if not slipping:
                new, w = "stick", 0.0
            elif len(slipping) == len(touching):
                new, w = "slip", 1.0
            else:
                new = "partial"
                w = n_slip / n_all if n_all > 0.0 else len(slipping) / len(touching)
            self._slip_weight = w
        if new != self.state:
            self.state = new
            if switched is None:  # e.g. a pad lost contact
                switched = max((t for _, t in touching), key=lambda t: t.max_slip_speed_m_s,
                               default=None)  # fmt: skip
            v = switched.max_slip_speed_m_s if switched is not None else 0.0
            u = switched.slip_speed_m_s if switched is not None else 0.0
            w_spin = switched.spin_rad_s if switched is not None else 0.0
            self.transitions.append(Transition(root_context.get_time(), new, v, u, w_spin))
