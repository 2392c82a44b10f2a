"""GROUND TRUTH slip limits of the simulated world, from the station's own contact patch.

The object model's analytic limits (:meth:`ObjectSpec.ground_truth_f_slip_N`,
``tau_slip = 2 (8/15) mu_s a f_n``) integrate the paraboloid pressure of a *continuous*
hydroelastic sphere.  The station's pads are tetrahedral meshes (:class:`SpherePad`, level 2
by default): Drake's contact patch is a set of polygons (tet ∩ face triangle) and its
discrete solvers put one contact point per polygon, at its centroid ``c_i`` with the normal
force ``p(c_i) A_i``.  The slip limits of the simulated world are therefore the sums

    f_slip(x)   = sum_pads sum_i w_i,             w_i = mu_s(x + r_x,i) p_i A_i,
    tau_slip(x) = min_c sum_pads sum_i w_i |r_i - c|,

with ``r_i`` the polygon centroid's offset from the grasp axis ``x_H`` (through H, the
grasp centre, as the procedures measure the torque ``t_x`` in H) and ``r_x,i`` its part
along the object's length ``x_O``.  ``tau_slip`` is the limit of a pure twist: the object
turns about the point ``c`` where the friction forces cancel (the ``w``-weighted
geometric median of the contact points), which is H on a face of one coefficient and
moves off-centre, lowering the limit by up to ~0.5 %, where ``mu_s`` varies across the
patch (the simulator's own torsional slips there are 0.4-0.9 % below the sum about H).
The polygonal patch has its pressure concentrated slightly nearer the centre than the
paraboloid (the inscribed polyhedron's facets are flatter than the sphere), so
``tau_slip`` is ~6 % below the analytic formula while ``sum p A = f_n`` holds exactly: see
``tests/test_station_truth.py``.

A grasp face of uniform thickness makes the patch (polygons, areas, pressures, offsets) the
same wherever along ``x_O`` the grasp is; only ``mu_s`` under it changes.  So one static
grasp per grip force (:func:`measure_contact_patch`, ~1 s, cached) gives the truth on any
grid of poses (:func:`simulated_slip_limits`, pure numpy).  Polygons are assigned the
coefficient at their centroid, except those that straddle a friction edge: these are cut
there, as Drake clips them at each friction geometry's boundary, one point per piece with the
polygon's linear pressure at the piece's centroid.

Validation only: a learner may not use it.
"""

from __future__ import annotations

import dataclasses as dc
import itertools
import math
from functools import lru_cache

import numpy as np
import pandas as pd

from affordance._validation import as_finite, as_positive
from affordance.sim.pads import SpherePad

__all__ = [
    "ContactPatch",
    "PatchesAlong",
    "measure_contact_patch",
    "measure_contact_patches",
    "simulated_slip_limits",
    "sweep_contact_patch",
]

_SETTLE_S = 0.3  # the grip settles (sum p A = f_n within 0.05 %) by 0.3 s after the tare


@dc.dataclass(frozen=True)
class ContactPatch:
    """The hydroelastic contact polygons of both left pads in a static grasp.

    Attributes
    ----------
    object_name : str
        The object (shipped name or sidecar path).
    grip_force_N : float
        Commanded grip force of the left hand.
    pad : SpherePad
        The pads' model (mesh level from ``resolution_hint_m``).
    pose_x_m : float
        ``^O x_H`` of the grasp where the patch was measured.
    time_s : float
        Simulated time of the measurement.
    pad_index : ndarray of int, shape (n,)
        Which pad (0: finger_a, 1: finger_b) each polygon belongs to.
    r_x_m : ndarray, shape (n,)
        Polygon centroid's offset from H along ``x_O``.
    lever_m : ndarray, shape (n,)
        Polygon centroid's distance from the grasp axis ``x_H``.
    area_m2, pressure_Pa : ndarray, shape (n,)
        Polygon area and the pressure at its centroid.
    solver_normal_force_N : tuple of float
        Each pad's normal force from the contact results (the solver's), for comparison
        with ``sum p A``.
    v_m : ndarray, shape (n,)
        Polygon centroid's in-plane offset normal to ``x_O`` (``lever = hypot(r_x, v)``).
    pressure_gradient_Pa_m : ndarray, shape (n, 2)
        In-plane gradient ``(dp/du, dp/dv)`` of the (linear) pressure over each polygon.
    vertex_offsets : ndarray of int, shape (n + 1,)
        Polygon ``i``'s vertices are ``vertices_m[vertex_offsets[i]:vertex_offsets[i + 1]]``.
    vertices_m : ndarray, shape (m, 2)
        Polygon vertices ``(u, v)`` in the patch plane (u along ``x_O``, from the axis).
    wedge_along_N, wedge_across_N : float
        The pads' net *normal* force on the object (``sum p A n``) along the sliding
        direction ``y_H`` and across it in the slip plane (``z_H``), N: zero between
        parallel faces; on a tapered object the tilted faces squeeze it towards its thick
        end, and a slide's load is the friction limit plus that push
        (:func:`simulated_slip_limits`).
    """

    object_name: str
    grip_force_N: float
    pad: SpherePad
    pose_x_m: float
    time_s: float
    pad_index: np.ndarray
    r_x_m: np.ndarray
    lever_m: np.ndarray
    area_m2: np.ndarray
    pressure_Pa: np.ndarray
    solver_normal_force_N: tuple[float, ...]
    v_m: np.ndarray
    pressure_gradient_Pa_m: np.ndarray
    vertex_offsets: np.ndarray
    vertices_m: np.ndarray
    wedge_along_N: float = 0.0
    wedge_across_N: float = 0.0

    @property
    def normal_force_N(self) -> np.ndarray:
        """``sum p A`` of each pad, shape (2,)."""
        w = self.pressure_Pa * self.area_m2
        return np.array([w[self.pad_index == k].sum() for k in (0, 1)])

    def summary(self) -> dict:
        """Where it was measured and what it holds (for a report), JSON-ready."""
        return {"pose_x_m": self.pose_x_m, "n_polygons": int(self.area_m2.size),
                "normal_force_N": self.normal_force_N.tolist(),
                "wedge_along_N": self.wedge_along_N,
                "pad_resolution_hint_m": self.pad.resolution_hint_m}  # fmt: skip

    @property
    def contact_radius_m(self) -> float:
        """Largest polygon-centroid lever (a lower bound of the patch radius)."""
        return float(self.lever_m.max())

    def to_pandas(self) -> pd.DataFrame:
        """One row per polygon: ``pad, r_x_m, lever_m, area_m2, pressure_Pa``."""
        return pd.DataFrame(
            {
                "pad": self.pad_index,
                "r_x_m": self.r_x_m,
                "lever_m": self.lever_m,
                "area_m2": self.area_m2,
                "pressure_Pa": self.pressure_Pa,
            }
        )


def _default_pose(spec) -> float:
    """A pose whose patch lies on one friction segment, where the right gripper fits."""
    from affordance.station.layout import EDGE_MARGIN_M

    half = spec.length_m / 2
    lo, hi = -half + 0.085, half - EDGE_MARGIN_M  # right gripper >= 7 cm away, on the face
    edges, _ = spec._segments(kinetic=False)
    best, best_room = 0.5 * (lo + hi), -math.inf
    for a, b in itertools.pairwise(edges):
        x = min(max(0.5 * (a + b), lo), hi)
        room = min(x - a, b - x)
        if room > best_room:
            best, best_room = x, room
    return float(best)


def measure_contact_patch(
    object_name: str,
    grip_force_N: float,
    *,
    pad: SpherePad | None = None,
    pose_x_m: float | None = None,
    settle_s: float = _SETTLE_S,
) -> ContactPatch:
    """Measure both left pads' contact polygons in a static grasp in the station.

    The episode's own scene (:func:`affordance.procedures._common.make_scenario`: same
    pads, grasp depth, right-gripper hold, tare and grip-closing timeline, stick/slip law)
    is simulated until ``settle_s`` after the left hand closes, without any arm motion; the
    polygons are read from the
    contact results (GROUND TRUTH).  Cached per (object, grip force, pad, pose, settle).

    Parameters
    ----------
    object_name : str
        A shipped object (aliases such as ``"box"`` allowed) or a sidecar path.
    grip_force_N : float
        The left hand's grip force, N.
    pad : SpherePad, optional
        The left hand's pad (default) or its fast variant (level-1 mesh); others raise.
    pose_x_m : float, optional
        ``^O x_H`` of the grasp (default: the middle of the widest friction segment).
    settle_s : float
        Simulated time to let the grip settle after the left hand closes (at the end of
        the tare, ``EpisodeOptions.tare_end_s``).

    Returns
    -------
    ContactPatch
    """
    from affordance.procedures._common import resolve_object
    from affordance.station.hardware import LEFT_HAND, LEFT_HAND_FAST

    name = resolve_object(object_name)
    f = float(as_positive("grip_force_N", grip_force_N))
    pad = LEFT_HAND.sphere_pad if pad is None else pad
    if pad not in (LEFT_HAND.sphere_pad, LEFT_HAND_FAST.sphere_pad):
        raise ValueError(
            f"pad must be the left hand's pad ({LEFT_HAND.sphere_pad!r}) or its fast variant "
            f"({LEFT_HAND_FAST.sphere_pad!r}), got {pad!r}"
        )
    x = None if pose_x_m is None else float(as_finite("pose_x_m", pose_x_m))
    settle = float(as_positive("settle_s", settle_s))
    return _measure(name, f, pad, x, settle)


@lru_cache(maxsize=32)
def _measure(name: str, grip_force_N: float, pad: SpherePad, pose_x_m, settle_s) -> ContactPatch:
    world, x0 = _settled(name, grip_force_N, pad, pose_x_m, settle_s)
    return _read_patch(world, name, grip_force_N, pad, x0, settle_s)


@lru_cache(maxsize=2)
def _settled(name: str, grip_force_N: float, pad: SpherePad, pose_x_m, settle_s):
    """The static grasp's world, ``settle_s`` after the left hand closed, and its pose."""
    from affordance.procedures._common import EpisodeWorld, grip_sequence, make_scenario
    from affordance.procedures.options import EpisodeOptions
    from affordance.station.hardware import LEFT_HAND
    from affordance.station.objects import object_spec_for

    spec = object_spec_for(name)
    x0 = _default_pose(spec) if pose_x_m is None else pose_x_m
    fast = pad != LEFT_HAND.sphere_pad
    options = EpisodeOptions(noise=False, fast_pad_mesh=fast)
    scenario, spec = make_scenario(name, x0, 0.0, 0.0, noise=False, seed=0, fast_pad_mesh=fast)
    world = EpisodeWorld(scenario, spec, None, options=options)
    callbacks = grip_sequence(world, grip_force_N)
    h = world.plant.time_step()
    world.law.reset(world.root)
    # the left hand closes at the end of the tare (EpisodeOptions.tare_end_s); settle after
    for k in range(1, math.ceil((options.tare_end_s + settle_s) / h - 1e-9) + 1):
        world.simulator.AdvanceTo(k * h)
        world.law.update(world.root)
        for cb in callbacks:
            cb(world.root, k * h)
    return world, float(x0)


def _read_patch(world, name: str, grip_force_N: float, pad: SpherePad, x0: float,
                settle_s: float, solver_N=None) -> ContactPatch:  # fmt: skip
    """Both left pads' polygons in ``world``'s current configuration (GROUND TRUTH).

    ``solver_N``: None reads the contact results of the last step (its polygons and the
    solver's pad forces); a pair of pad forces reads the polygons of the current
    configuration from SceneGraph instead (the plant's contact results are sampled at the
    last step, blind to a pose set since) and reports those forces.
    """
    from affordance.sim.contact_truth import geometry_body_map

    st = world.station
    pc = st.plant_context(world.root)
    if solver_N is None:
        results = st.plant.get_contact_results_output_port().Eval(pc)
        found = [(results.hydroelastic_contact_info(k).contact_surface(),
                  results.hydroelastic_contact_info(k).F_Ac_W().translational())
                 for k in range(results.num_hydroelastic_contacts())]  # fmt: skip
    else:
        from pydrake.geometry import HydroelasticContactRepresentation

        query = st.plant.get_geometry_query_input_port().Eval(pc)
        surfaces, _ = query.ComputeContactSurfacesWithFallback(
            HydroelasticContactRepresentation.kPolygon
        )  # point contacts: not the pads'
        found = [(surface, None) for surface in surfaces]
    pads = [int(b.index()) for b in world.pads]
    body = geometry_body_map(st.plant, [st.object_body, *world.pads])
    o = int(st.object_body.index())
    X_OW = st.object_body.EvalPoseInWorld(pc).inverse()
    X_OH = st.X_OH(world.root, "left")
    p_OH, x_H = X_OH.translation(), X_OH.rotation().matrix()[:, 0]
    e_u = np.array([1.0, 0.0, 0.0]) - x_H[0] * x_H  # x_O in the patch plane
    e_u /= np.linalg.norm(e_u)
    e_v = np.cross(x_H, e_u)
    R_OW = X_OW.rotation().matrix()
    x_H_W = st.X_WH(world.root, "left").rotation().matrix()[:, 0]
    rows, solver, verts, grads, push = [], [0.0, 0.0], [], [], np.zeros(3)
    for s, F_W in found:
        pair = {body.get(s.id_M()), body.get(s.id_N())}
        if o not in pair or not pair & set(pads):
            continue
        if s.is_triangle():  # pragma: no cover - discrete plants use polygons
            raise RuntimeError("expected a polygonal contact surface (discrete plant)")
        i = pads.index(next(iter(pair & set(pads))))
        mesh, field = s.poly_mesh_W(), s.poly_e_MN()
        solver[i] += 0.0 if F_W is None else abs(float(F_W @ x_H_W))
        for face in range(mesh.num_faces()):
            c_W = mesh.element_centroid(face)
            r = X_OW.multiply(c_W) - p_OH
            n_O = R_OW @ np.asarray(mesh.face_normal(face), float).reshape(
                3
            )  # the pad pushes towards the grasp centre
            n_O *= -math.copysign(1.0, float(n_O @ x_H)) * math.copysign(1.0, float(r @ x_H))
            push += mesh.area(face) * field.EvaluateCartesian(face, c_W) * n_O
            u, v = float(r @ e_u), float(r @ e_v)
            poly = mesh.element(face)
            uv = [X_OW.multiply(mesh.vertex(poly.vertex(j))) - p_OH
                  for j in range(poly.num_vertices())]  # fmt: skip
            verts.append(np.array([[q @ e_u, q @ e_v] for q in uv]))
            g = R_OW @ field.EvaluateGradient(face)
            grads.append((g @ e_u, g @ e_v))
            rows.append((i, u, math.hypot(u, v), mesh.area(face),
                         field.EvaluateCartesian(face, c_W), v))  # fmt: skip
    if not rows or {r[0] for r in rows} != {0, 1}:
        raise RuntimeError(
            f"the left pads do not both touch {name!r} at x = {x0} m {settle_s} s after the "
            "grip closed"
        )
    a = np.array(rows, dtype=float)
    return ContactPatch(
        object_name=name,
        grip_force_N=grip_force_N,
        pad=pad,
        pose_x_m=float(x0),
        time_s=float(world.root.get_time()),
        pad_index=a[:, 0].astype(int),
        r_x_m=a[:, 1],
        lever_m=a[:, 2],
        area_m2=a[:, 3],
        pressure_Pa=a[:, 4],
        solver_normal_force_N=(solver[0], solver[1]) if solver_N is None else tuple(solver_N),
        v_m=a[:, 5],
        pressure_gradient_Pa_m=np.array(grads, dtype=float),
        vertex_offsets=np.cumsum([0, *(len(q) for q in verts)]),
        vertices_m=np.vstack(verts),
        wedge_along_N=float(push @ X_OH.rotation().matrix()[:, 1]),
        wedge_across_N=float(push @ X_OH.rotation().matrix()[:, 2]),
    )


@dc.dataclass(frozen=True)
class PatchesAlong:
    """Contact patches measured at knot poses along ``x_O``, for an object whose patch
    depends on the pose (a varying thickness tilts the faces and changes the squeeze).

    ``patches``: one :class:`ContactPatch` per knot, in increasing ``pose_x_m``, all at
    one grip force and pad.  :func:`simulated_slip_limits` evaluates a pose with the two
    knots around it and interpolates linearly (beyond the knots: the nearest one).
    """

    patches: tuple[ContactPatch, ...]

    @property
    def knots_x_m(self) -> np.ndarray:
        return np.array([p.pose_x_m for p in self.patches])

    @property
    def grip_force_N(self) -> float:
        return self.patches[0].grip_force_N

    def summary(self) -> dict:
        """Each knot's :meth:`ContactPatch.summary`, as lists, JSON-ready."""
        rows = [p.summary() for p in self.patches]
        return {k: [r[k] for r in rows] for k in rows[0]}


def measure_contact_patches(object_name: str, grip_force_N: float, knots_x_m, *,
                            pad: SpherePad | None = None) -> PatchesAlong:  # fmt: skip
    """:func:`measure_contact_patch` at each of ``knots_x_m`` (m, increasing; ~1 s each)."""
    knots = np.atleast_1d(as_finite("knots_x_m", knots_x_m)).astype(float)
    if knots.size < 1 or np.any(np.diff(knots) <= 0.0):
        raise ValueError(f"knots_x_m must be increasing, got {knots!r}")
    return PatchesAlong(tuple(measure_contact_patch(object_name, grip_force_N, pad=pad,
                                                    pose_x_m=float(k)) for k in knots))  # fmt: skip


def sweep_contact_patch(
    object_name: str,
    grip_force_N: float,
    poses_x_m,
    *,
    pad: SpherePad | None = None,
    settle_s: float = _SETTLE_S,
) -> PatchesAlong:
    """The patch of one settled static grasp at each of ``poses_x_m``, slid along ``x_O``.

    :func:`measure_contact_patch`'s grasp, settled once; then the object is moved along its
    own ``x_O`` (kinematically, the grip untouched) so that ``^O x_H`` is each pose, and
    Drake's contact surface is read there: the polygons Drake itself forms at that pose
    (the pad's tetrahedra cut by the face triangles and the strip geometries), where a
    single moved patch keeps those of the pose it was measured at and misses the
    single-point quadrature's change with the pose (up to 0.6 % on ``tau_slip`` on a
    striped ramp; ``docs/experiments/truth_ripple.md``).  Uniform thickness only (a
    varying one changes the squeeze: :func:`measure_contact_patches`); a few ms per pose.
    """
    from pydrake.math import RigidTransform

    from affordance.procedures._common import resolve_object
    from affordance.station.hardware import LEFT_HAND
    from affordance.station.objects import object_spec_for

    name = resolve_object(object_name)
    poses = np.atleast_1d(as_finite("poses_x_m", poses_x_m)).astype(float)
    if poses.size < 1 or np.any(np.diff(poses) <= 0.0):
        raise ValueError(f"poses_x_m must be increasing, got {poses!r}")
    spec = object_spec_for(name)
    if spec.thickness_m and np.ptp(spec.thickness_m) > 0:
        raise ValueError(f"object {name!r} has a varying thickness: measure_contact_patches")
    f = float(as_positive("grip_force_N", grip_force_N))
    pad = LEFT_HAND.sphere_pad if pad is None else pad
    settled = measure_contact_patch(name, f, pad=pad, settle_s=settle_s)  # validates pad
    world, x0 = _settled(name, f, pad, None, float(settle_s))
    st = world.station
    pc = st.plant_context(world.root)
    q0, X_WO = st.plant.GetPositions(pc).copy(), st.object_body.EvalPoseInWorld(pc)
    try:
        patches = []
        for x in poses:
            st.plant.SetFreeBodyPose(pc, st.object_body,
                                     X_WO @ RigidTransform([-(x - x0), 0.0, 0.0]))  # fmt: skip
            patches.append(_read_patch(world, name, f, pad, float(x), float(settle_s),
                                       settled.solver_normal_force_N))  # fmt: skip
    finally:
        st.plant.SetPositions(pc, q0)
    return PatchesAlong(tuple(patches))


def simulated_slip_limits(spec, x_m, grip_force_N: float, patch, *, twist: str = "free"):
    """Slip limits of the simulated world at the grasp poses ``x_m`` (GROUND TRUTH).

    ``f_slip(x) = |L + P_y, P_z|`` with the friction limit ``L = sum_i w_i``,
    ``w_i = mu_s(x + r_x,i) p_i A_i`` over both pads' polygons (see the module docstring),
    and ``P`` the pads' net normal push in the slip plane (``wedge_along_N``,
    ``wedge_across_N``: zero between parallel faces; a slide along ``y_H`` towards a
    taper's thin end carries ``L`` less the squeeze towards the thick end).
    ``tau_slip(x) = min_c sum_i w_i |r_i - c|``, the limit of a pure twist (no net force;
    :func:`_twist_limit`), which is ``sum_i w_i |r_i|`` about H on a face of one
    coefficient; ``twist="H"``: that sum about H on any face (a twist about H held by a
    stiff arm, an upper bound).  ``mu_s`` from ``spec`` (:meth:`ObjectSpec.mu_static_at`),
    evaluated at the polygon centroid's ``x_O`` (clipped to the object's length).

    Parameters
    ----------
    spec : ObjectSpec
        The object (its friction profile).
    x_m : float or array_like
        Grasp positions ``^O x_H``, m.
    grip_force_N : float
        Must equal ``patch.grip_force_N`` (the patch depends on it).
    patch : ContactPatch or PatchesAlong
        From :func:`measure_contact_patch` for this object and grip (uniform thickness),
        or :func:`measure_contact_patches` (any object; required for a varying thickness).

    Returns
    -------
    (f_slip_N, tau_slip_Nm) : float or ndarray each
    """
    if twist not in ("free", "H"):
        raise ValueError(f"twist must be 'free' or 'H', got {twist!r}")
    x = as_finite("x_m", x_m)
    g = float(as_positive("grip_force_N", grip_force_N))
    if not math.isclose(g, patch.grip_force_N, rel_tol=1e-9):
        raise ValueError(
            f"grip_force_N {g!r} differs from the patch's {patch.grip_force_N!r} N; measure "
            "the patch at this grip force (measure_contact_patch)"
        )
    if isinstance(patch, ContactPatch) and spec.thickness_m and np.ptp(spec.thickness_m) > 0:
        raise ValueError(
            f"object {spec.name!r} has a varying thickness; its patch depends on the pose "
            "(measure it along the poses: measure_contact_patches)"
        )
    half = spec.length_m / 2
    if np.any(np.abs(x) > half + 1e-12):
        raise ValueError(f"x_m must be within +-{half!r} m (the object's length), got {x!r}")
    xs = np.atleast_1d(x).astype(float)
    if isinstance(patch, ContactPatch):
        f, tau = _limits(spec, xs, patch, twist)
    else:
        f, tau = _interpolated(spec, xs, patch, twist)
    if x.ndim == 0:
        return float(f[0]), float(tau[0])
    return f.reshape(x.shape), tau.reshape(x.shape)


def _interpolated(spec, xs: np.ndarray, along: PatchesAlong, twist: str):
    """Each pose from the two knots' patches around it, linearly (the nearest beyond)."""
    knots = along.knots_x_m
    if knots.size == 1:
        return _limits(spec, xs, along.patches[0], twist)
    hi = np.clip(np.searchsorted(knots, xs), 1, knots.size - 1)
    t = np.clip((xs - knots[hi - 1]) / (knots[hi] - knots[hi - 1]), 0.0, 1.0)
    f, tau = np.zeros(xs.size), np.zeros(xs.size)
    for k, patch in enumerate(along.patches):
        weight = np.where(hi - 1 == k, 1.0 - t, 0.0) + np.where(hi == k, t, 0.0)
        use = weight > 0.0
        if use.any():
            fk, tk = _limits(spec, xs[use], patch, twist)
            f[use] += weight[use] * fk
            tau[use] += weight[use] * tk
    return f, tau


def _limits(spec, xs: np.ndarray, patch: ContactPatch, twist: str):
    half = spec.length_m / 2
    edges, mus = spec._segments(kinetic=False)
    f, tau = np.empty(xs.size), np.empty(xs.size)
    u_range = _u_range(patch)  # pose-independent: once
    for j, xj in enumerate(xs):
        u_mu = np.clip(xj + patch.r_x_m, -half, half) - xj
        r, w = _quadrature(patch, edges[1:-1] - xj, mus, u_mu, u_range)
        f[j] = math.hypot(float(w.sum()) + patch.wedge_along_N, patch.wedge_across_N)
        tau[j] = _twist_limit(r, w) if twist == "free" else float(w @ np.hypot(r[:, 0], r[:, 1]))
    return f, tau


def _quadrature(patch: ContactPatch, cut: np.ndarray, mus: np.ndarray, u_mu: np.ndarray,
                u_range: tuple[np.ndarray, np.ndarray] | None = None):  # fmt: skip
    """Contact points ``r`` (n, 2) in the grasp plane (``u`` along ``x_O``, ``v``) and their
    friction limits ``w = mu_s p A`` (n,): one per polygon at its centroid, or, for a
    polygon that straddles a friction edge ``u = cut``, one per piece (as Drake clips a
    pad's polygons at each friction geometry's boundary) at the piece's centroid with the
    pressure of the polygon's plane.  ``u_mu``: where each centroid reads ``mu_s``;
    ``u_range``: each polygon's lowest and highest ``u`` (:func:`_u_range`)."""
    u_lo, u_hi = _u_range(patch) if u_range is None else u_range
    crossing = np.searchsorted(cut, u_lo, side="right") != np.searchsorted(cut, u_hi)
    whole = ~crossing
    m = mus[np.searchsorted(cut, u_mu, side="right")]
    r = [np.stack([patch.r_x_m[whole], patch.v_m[whole]], axis=1)]
    w = [m[whole] * (patch.pressure_Pa * patch.area_m2)[whole]]
    for i in np.flatnonzero(crossing):
        ri, wi = _clipped(patch, i, cut, mus)
        r.append(ri)
        w.append(wi)
    return np.concatenate(r), np.concatenate(w)


def _u_range(patch: ContactPatch) -> tuple[np.ndarray, np.ndarray]:
    """Each polygon's lowest and highest ``u`` (along ``x_O``)."""
    u, starts = patch.vertices_m[:, 0], patch.vertex_offsets[:-1]
    return np.minimum.reduceat(u, starts), np.maximum.reduceat(u, starts)


def _twist_limit(r: np.ndarray, w: np.ndarray, tol_m: float = 1e-12) -> float:
    """Torque limit of a pure twist (no net force): ``min_c sum_i w_i |r_i - c|``.

    A patch of friction limits ``w_i`` at ``r_i`` twisted without a net force turns about
    the point ``c`` where the friction forces ``w_i (r_i - c) / |r_i - c|`` sum to zero:
    the ``w``-weighted geometric median (Weiszfeld's iteration), which minimizes the
    torque.  A symmetric patch on one coefficient turns about its centre, ``sum w |r|``;
    where ``mu_s`` varies across the patch (the varnish band's flanks) the centre moves
    towards the grippier side and the limit is lower (~1 % there).

    >>> r = np.array([[-1.0, 0.0], [1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    >>> _twist_limit(r, np.ones(4))  # symmetric: about the centre
    4.0
    >>> round(_twist_limit(r, np.array([1.0, 3.0, 1.0, 1.0])), 6)  # pinned at the heavy point
    4.828427
    """
    c = (w @ r) / w.sum()
    for _ in range(200):
        d = np.maximum(np.hypot(*(r - c).T), 1e-15)
        c_new = ((w / d) @ r) / np.sum(w / d)
        done = np.hypot(*(c_new - c)) < tol_m
        c = c_new
        if done:
            break
    return float(w @ np.hypot(*(r - c).T))


def _clipped(patch: ContactPatch, i: int, cut: np.ndarray, mus: np.ndarray):
    """Points (k, 2) and limits (k,) of polygon ``i`` cut at the mu edges ``u = cut``."""
    poly = patch.vertices_m[patch.vertex_offsets[i] : patch.vertex_offsets[i + 1]]
    c0 = np.array([patch.r_x_m[i], patch.v_m[i]])
    g = patch.pressure_gradient_Pa_m[i]
    bounds = np.concatenate([[-np.inf], cut, [np.inf]])
    pts, lim = [], []
    for k, mu in enumerate(mus):
        lo, hi = bounds[k], bounds[k + 1]
        if hi <= poly[:, 0].min() or lo >= poly[:, 0].max():
            continue
        piece = _clip_halfplane(_clip_halfplane(poly, lo, +1.0), hi, -1.0)
        area, c = _area_centroid(piece)
        if area <= 0.0:
            continue
        pts.append(c)
        lim.append(mu * (patch.pressure_Pa[i] + g @ (c - c0)) * area)
    return np.array(pts).reshape(-1, 2), np.array(lim)


def _clip_halfplane(poly: np.ndarray, u0: float, sign: float) -> np.ndarray:
    """The part of a convex polygon with ``sign * (u - u0) >= 0`` (Sutherland-Hodgman)."""
    if not np.isfinite(u0) or poly.shape[0] == 0:
        return poly
    d = sign * (poly[:, 0] - u0)
    out = []
    for k in range(poly.shape[0]):
        a, b, da, db = poly[k - 1], poly[k], d[k - 1], d[k]
        if da >= 0.0:
            if db < 0.0:
                out.append(a + (b - a) * (da / (da - db)))
        elif db >= 0.0:
            out.append(a + (b - a) * (da / (da - db)))
        if db >= 0.0:
            out.append(b)
    return np.array(out).reshape(-1, 2)


def _area_centroid(poly: np.ndarray) -> tuple[float, np.ndarray]:
    """Area and centroid of a simple polygon (shoelace)."""
    if poly.shape[0] < 3:
        return 0.0, np.zeros(2)
    x, y = poly[:, 0], poly[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    a2 = cross.sum()
    if abs(a2) < 1e-300:
        return 0.0, np.zeros(2)
    c = np.array([((x + xn) * cross).sum(), ((y + yn) * cross).sum()]) / (3.0 * a2)
    return abs(a2) / 2.0, c
