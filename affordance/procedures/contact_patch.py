"""GROUND TRUTH contact patch of a static grasp, measured in the episode's own scene.

The simulated world's slip limits (:func:`affordance.station.truth.simulated_slip_limits`)
integrate the station's hydroelastic contact polygons; this module measures them: one
static grasp of the procedures' scene per grip force (and pose), ~1 s of simulation each,
cached.  Validation only: a learner may not use it.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from pydrake.geometry import HydroelasticContactRepresentation
from pydrake.math import RigidTransform

from affordance._validation import as_finite, as_positive
from affordance.procedures._common import (
    EpisodeWorld,
    graspable_object_ref,
    grip_sequence,
    make_scenario,
)
from affordance.procedures.options import EpisodeOptions
from affordance.sim.contact_truth import geometry_body_map
from affordance.sim.pads import SpherePad
from affordance.station.hardware import LEFT_HAND, LEFT_HAND_FAST
from affordance.station.objects import object_spec_for
from affordance.station.truth import ContactPatch, PatchesAlong, default_patch_pose

__all__ = ["measure_contact_patch", "measure_contact_patches", "sweep_contact_patch"]

_SETTLE_S = 0.3  # the grip settles (sum p A = f_n within 0.05 %) by 0.3 s after the tare


def measure_contact_patch(
    object_name: str,
    grip_force_N: float,
    *,
    pad: SpherePad | None = None,
    pose_x_m: float | None = None,
    settle_s: float = _SETTLE_S,
) -> ContactPatch:
    """Measure both left pads' contact polygons in a static grasp in the station.

    The episode's own scene (:func:`~affordance.procedures._common.make_scenario` and
    :class:`~affordance.procedures._common.EpisodeWorld`: same pads, grasp depth,
    right-gripper hold, tare and grip-closing timeline, stick/slip law) is stepped with the
    core's loop (:func:`affordance.world.advance`) until ``settle_s`` after the left hand
    closes, without any arm motion; the polygons are read from the contact results (GROUND
    TRUTH).  Cached per (object, grip force, pad, pose, settle).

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
    name = graspable_object_ref(object_name)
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
    spec = object_spec_for(name)
    x0 = default_patch_pose(spec) if pose_x_m is None else pose_x_m
    fast = pad != LEFT_HAND.sphere_pad
    options = EpisodeOptions(noise=False, fast_pad_mesh=fast)
    scenario, spec = make_scenario(name, x0, 0.0, 0.0, noise=False, seed=0, fast_pad_mesh=fast)
    world = EpisodeWorld(scenario, spec, None, options=options)
    observers = grip_sequence(world, grip_force_N)
    h = world.plant.time_step()
    # the left hand closes at the end of the tare (EpisodeOptions.tare_end_s); settle after
    n = math.ceil((options.tare_end_s + settle_s) / h - 1e-9)
    world.world.run(n * h, observers, reset=True)
    return world, float(x0)


def _read_patch(world, name: str, grip_force_N: float, pad: SpherePad, x0: float,
                settle_s: float, solver_N=None) -> ContactPatch:  # fmt: skip
    """Both left pads' polygons in ``world``'s current configuration (GROUND TRUTH).

    ``solver_N``: None reads the contact results of the last step (its polygons and the
    solver's pad forces); a pair of pad forces reads the polygons of the current
    configuration from SceneGraph instead (the plant's contact results are sampled at the
    last step, blind to a pose set since) and reports those forces.
    """
    st = world.station
    pc = st.plant_context(world.root)
    if solver_N is None:
        results = st.plant.get_contact_results_output_port().Eval(pc)
        found = [(results.hydroelastic_contact_info(k).contact_surface(),
                  results.hydroelastic_contact_info(k).F_Ac_W().translational())
                 for k in range(results.num_hydroelastic_contacts())]  # fmt: skip
    else:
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
    name = graspable_object_ref(object_name)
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
            st.plant.SetFreeBodyPose(
                pc, st.object_body, X_WO @ RigidTransform([-(x - x0), 0.0, 0.0])
            )
            patches.append(_read_patch(world, name, f, pad, float(x), float(settle_s),
                                       settled.solver_normal_force_N))  # fmt: skip
    finally:
        st.plant.SetPositions(pc, q0)
    return PatchesAlong(tuple(patches))
