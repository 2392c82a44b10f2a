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

__all__ = ["measure_contact_patch", "measure_contact_patches"]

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
    st = world.station
    pc = st.plant_context(world.root)
    results = st.plant.get_contact_results_output_port().Eval(pc)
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
    for k in range(results.num_hydroelastic_contacts()):
        info = results.hydroelastic_contact_info(k)
        s = info.contact_surface()
        pair = {body.get(s.id_M()), body.get(s.id_N())}
        if o not in pair or not pair & set(pads):
            continue
        if s.is_triangle():  # pragma: no cover - discrete plants use polygons
            raise RuntimeError("expected a polygonal contact surface (discrete plant)")
        i = pads.index(next(iter(pair & set(pads))))
        mesh, field = s.poly_mesh_W(), s.poly_e_MN()
        solver[i] += abs(float(info.F_Ac_W().translational() @ x_H_W))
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
        solver_normal_force_N=(solver[0], solver[1]),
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
