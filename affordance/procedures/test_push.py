"""Test pushes ([Vina] Sec. V-B, "manually pushed"): the left hand holds the object alone
and an external force -- a person's hand -- pushes it with a growing force at a random
point and direction until it slips.  The event is the wrench ``(f_t*, tau_n*)`` in H at
slip onset (F/T only, :func:`affordance.signals.extract_push_event`).

Sequence: both hands grasp; the right gripper lets go by ramping its grip force to zero
over ``release_s`` (the object's weight passes smoothly to the left hand) and opens; then
the push ramps at ``test_push_rate_N_s`` per 10 N of grip (an
``ExternallyAppliedSpatialForce`` on the object; a torque push's direction is fixed in the
world, a force push's in the object, see below).  The load
on the grasp is the object's weight plus the push: where the weight alone twists the grasp
past its torsional limit (off-centre poses at low grip force) the object slips during the
hand-over (decided from the simulated world, standing in for the robot seeing the object
turn in its hand): that slip is the episode's event, a combined load like a push's
(:func:`_handover_event`); only a hand-over slip the wrist does not show fails.  The slip
extraction searches for the onset from the push's start, with the load history from
the hand-over's start (:func:`affordance.signals.extract_push_event`).

Two kinds of push (a seeded choice, ``test_push_force_share`` of them force pushes), so
that the test events probe both bounds ([Vina] Fig. 10 *and* Fig. 11):

* **Torque pushes** load the grasp mainly in torsion about ``x_H``.  The push point is on
  the top, bottom or far end face (seeded choice), at least 4 cm from the hand along
  ``x_O``, on the face's centre line; the direction is the face's inward normal turned by up
  to 45 degrees in the ``x_O``-``z_O`` plane (both ``f_t`` and a torque about ``x_H``).
* **Force pushes** load it mainly in translation: the line of action runs along ``x_O``
  towards the hand (turned by up to 30 degrees in the ``x_O``-``z_O`` plane), through the
  grasp point H offset by the lever that balances the weight's torque about ``x_H`` at the
  object's nominal slip force ``2 mu_s f_n`` (``mu_s`` of its plain faces, the object's
  mass and centre of mass: what a person pushing "straight through the grip" allows for).
  The direction follows the object (a hand pushing along the box follows it as the arm
  yields under the load; fixed in the world, a 1-2 degree turn of the hand moves the line
  of action by the few mm of that lever).
  At the onset ``F*`` the torque is then ``|1 - F* / (2 mu_s f_n)|`` times the weight's,
  a minor share of the torsional limit, and ``f_t`` reaches ``f_slip``.  The push point
  is where that line enters the object (end face, or top / bottom face at least 4 cm from
  the hand); the ramp is ``test_push_force_rate_N_s`` per 10 N of grip (the force limit is
  ~10x the torque pushes' load at slip).  Its onset is searched on ``f_t`` only, with the
  sliding procedure's settings (``force_settings``): the torque falls by design.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce

from affordance.procedures._common import (
    EpisodeFailure,
    EpisodeWorld,
    Outcome,
    grip_sequence,
    right_grasp_x,
)
from affordance.signals import SlipEvent, extract_push_event, extract_torque_slip
from affordance.world import Step

__all__ = ["force_push_point", "push_point", "run"]

_HAND_CLEARANCE_M = 0.04
_OPEN_SETTLE_S = 0.15  # the right gripper opens and the weight settles in the left hand
_FACE_INSET_M = 0.01
_FORCE_PUSH_ANGLE = math.radians(30.0)
_MAX_DRAWS = 32


def push_point(spec, pose_x_m: float, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Seeded push point ``p_O`` and unit direction ``d_O`` of a torque push (frame O)."""
    L, h = spec.length_m, float(spec.size_m[2])
    far = -1.0 if pose_x_m >= 0 else 1.0  # the end farther from the hand
    face = int(rng.integers(3))
    angle = float(rng.uniform(-math.pi / 4, math.pi / 4))
    if face < 2:  # top (0) or bottom (1) face: x away from the hand
        lo, hi = -L / 2 + _FACE_INSET_M, L / 2 - _FACE_INSET_M
        options = [(lo, pose_x_m - _HAND_CLEARANCE_M), (pose_x_m + _HAND_CLEARANCE_M, hi)]
        options = [(a, b) for a, b in options if b > a]
        widths = np.array([b - a for a, b in options])
        a, b = options[int(rng.choice(len(options), p=widths / widths.sum()))]
        x = float(rng.uniform(a, b))
        z = h / 2 if face == 0 else -h / 2
        normal = np.array([0.0, 0.0, -1.0 if face == 0 else 1.0])
    else:  # the far end face
        x = far * L / 2
        z = float(rng.uniform(-h / 2 + _FACE_INSET_M, h / 2 - _FACE_INSET_M))
        normal = np.array([-far, 0.0, 0.0])
    return np.array([x, 0.0, z]), _turn(normal, angle)


def _turn(d: np.ndarray, angle: float) -> np.ndarray:
    """``d`` (in the x-z plane) turned by ``angle`` about y, normalized."""
    c, s = math.cos(angle), math.sin(angle)
    out = np.array([c * d[0] + s * d[2], 0.0, -s * d[0] + c * d[2]])
    return out / np.linalg.norm(out)


def _moment_y(r: np.ndarray, F: np.ndarray) -> float:
    """The y component of ``r x F`` (the torque about the grasp axis, ``x_H = +-y_O``)."""
    return float(r[2] * F[0] - r[0] * F[2])


def force_push_point(spec, p_OH: np.ndarray, weight_torque_Nm: float, reference_force_N: float,
                     rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """Seeded point ``p_O`` and direction ``d_O`` of a force push (see the module doc).

    ``p_OH``: the grasp point H in O; ``weight_torque_Nm``: the weight's torque about the y
    axis through it; ``reference_force_N``: the push force at which the push's torque about
    that axis cancels it.  The line of action ``q + s d`` has the moment
    ``(q - p_OH) x d = -weight_torque_Nm / reference_force_N`` (its y component); the point
    is where it enters the object's box, on a face at least 4 cm from the hand along
    ``x_O`` (else another angle is drawn; the last resort is the line along ``x_O``).
    """
    L, h = spec.length_m, float(spec.size_m[2])
    g = np.array([float(p_OH[0]), 0.0, float(p_OH[2])])
    far = -1.0 if g[0] >= 0 else 1.0
    lever = -float(weight_torque_Nm) / float(reference_force_N)
    half = np.array([L / 2, np.inf, h / 2])
    for attempt in range(_MAX_DRAWS + 1):
        angle = float(rng.uniform(-_FORCE_PUSH_ANGLE, _FORCE_PUSH_ANGLE))
        if attempt == _MAX_DRAWS:
            angle = 0.0
        d = _turn(np.array([-far, 0.0, 0.0]), angle)
        q = g - lever * np.array([d[2], 0.0, -d[0]])  # (q - g) x d = lever (y component)
        # the ray q + s d enters the box [-L/2, L/2] x [-h/2, h/2] at s = max of the slabs' entries
        s_in = max((-np.sign(d[i]) * half[i] - q[i]) / d[i] for i in (0, 2) if d[i] != 0.0)
        p = q + s_in * d
        on_end = abs(abs(p[0]) - L / 2) < 1e-9
        ok = (abs(p[2]) <= h / 2 - _FACE_INSET_M) if on_end else (
            abs(p[0] - g[0]) >= _HAND_CLEARANCE_M and abs(p[0]) <= L / 2 - _FACE_INSET_M
        )  # fmt: skip
        if ok:
            break
    assert abs(_moment_y(p - g, d) - lever) < 1e-9
    return p, d


def _handover_event(run_, world, o, t_release: float, t_push: float, episode) -> SlipEvent:
    """The slip of a grasp that the object's own weight overcame during the hand-over.

    The release ramps the weight's wrench into the left grasp; where its torque about x_H
    exceeds the grasp's limit the object turns in the hand before any push: a combined-load
    slip event like a push's.  It is the peak of ``|t_x|`` on the release's ramp (the
    torque falls as the object turns), with ``f_t`` at that instant.
    """
    ev = extract_torque_slip(run_.t, run_.left_S, X_HS=world.X_HS, act_start_s=t_release,
                             act_end_s=t_push, settings=o.torque_settings)  # fmt: skip
    if not ev.detected:
        raise EpisodeFailure(
            f"the object slipped in the left hand under its own weight during the hand-over "
            f"(t = {run_.t_slip:.3f} s at ^O x_H = {episode.pose_x_m:g} m, "
            f"{episode.grip_force_N:g} N grasp) but the wrist's reading shows no slip event "
            f"({ev.reason})"
        )
    return SlipEvent("push", ev.f_t_N, ev.onset_time_s, ev.peak_index, ev.f_t_N, ev.tau_n_Nm,
                     True, None, f"handover-{ev.shape}")  # fmt: skip


def run(scenario, spec, episode, options, meshcat=None) -> Outcome:
    """One test push; see the module docstring."""
    o = options
    world = EpisodeWorld(scenario, spec, None, options=o, meshcat=meshcat)
    st = world.station
    observers = grip_sequence(world, episode.grip_force_N)
    rng = np.random.default_rng(episode.seed)
    plant, body = st.plant, st.object_body
    p_O, d_O = push_point(spec, episode.pose_x_m, rng)  # drawn first: torque pushes as before
    force_push = bool(rng.uniform() < o.test_push_force_share)
    rate = o.test_push_rate_N_s * episode.grip_force_N / 10.0
    if force_push:
        pc0 = plant.GetMyContextFromRoot(world.root)
        p_OH = st.X_OH(world.root, "left").translation()
        W_O = (
            body.get_mass(pc0)
            * body.EvalPoseInWorld(pc0).rotation().inverse().multiply(
                plant.gravity_field().gravity_vector()
            )
        )  # fmt: skip
        weight_torque = _moment_y(body.CalcCenterOfMassInBodyFrame(pc0) - p_OH, W_O)
        reference = 2.0 * spec.mu_static * episode.grip_force_N
        p_O, d_O = force_push_point(spec, p_OH, weight_torque, reference, rng)
        rate = o.test_push_force_rate_N_s * episode.grip_force_N / 10.0
    t_release = o.act_start_s
    t_push = t_release + o.release_s + _OPEN_SETTLE_S
    port = plant.get_applied_spatial_force_input_port()
    width = float(spec.thickness_at(right_grasp_x(spec, episode.pose_x_m))) + 0.02
    state = {"d_W": None, "opened": False}

    def release(step: Step) -> None:
        root, t = step.root, step.t
        f0 = o.right_grip_force_N
        if t_release <= t < t_release + o.release_s:
            f = f0 * (1.0 - (t - t_release) / o.release_s)
            st.set_gripper_command(root, "right", width_m=0.0, force_N=max(f, 0.0))
        elif t >= t_release + o.release_s and not state["opened"]:
            st.set_gripper_command(root, "right", width_m=width, force_N=f0)
            state["opened"] = True

    def push(step: Step) -> None:
        t = step.t
        pc = plant.GetMyMutableContextFromRoot(step.root)
        F = np.zeros(3)
        if t >= t_push:
            # a force push follows the object (its line of action stays where it was put);
            # a torque push's direction is fixed in the world from the push's start
            if force_push or state["d_W"] is None:
                state["d_W"] = body.EvalPoseInWorld(pc).rotation().multiply(d_O)
            F = rate * (t - t_push) * state["d_W"]
        f = ExternallyAppliedSpatialForce()
        f.body_index = body.index()
        f.p_BoBq_B = p_O
        f.F_Bq_W = SpatialForce(np.zeros(3), F)
        port.FixValue(pc, [f])

    push(Step(world.root, 0.0, 0))
    run_ = world.run(
        t_push + o.test_push_max_s,
        [*observers, release, push],
        act_start_s=t_release,
        window_start_s=t_push,
    )
    during_release = run_.t_slip is not None and run_.t_slip < t_push
    if during_release:
        event = _handover_event(run_, world, o, t_release, t_push, episode)
    else:
        # the load history starts at the hand-over: the weight's share of the load is part
        # of the ramp (a slip right after the push starts is still a break after a rise)
        event = extract_push_event(
            run_.t, run_.left_S, X_HS=world.X_HS, act_start_s=t_push,
            settings=o.force_settings if force_push else o.torque_settings,
            history_start_s=t_release,
            onset_channels=("f_t",) if force_push else ("f_t", "tau_n"),
        )  # fmt: skip
    x, f_n = episode.pose_x_m, episode.grip_force_N
    gt = {
        "gt_f_slip_N": spec.ground_truth_f_slip_N(x, f_n),
        "gt_tau_slip_Nm": spec.ground_truth_tau_slip_Nm(x, f_n),
        "gt_mu_static": spec.mu_static_at(x),
        "gt_extra": {
            "gt_f_t_star_N": run_.gt_at_onset("gt_f_t_N"),
            "gt_tau_n_star_Nm": run_.gt_at_onset("gt_tau_n_Nm"),
            "gt_push_x_m": float(p_O[0]),
            "gt_push_z_m": float(p_O[2]),
            "gt_push_dir_x": float(d_O[0]),
            "gt_push_dir_z": float(d_O[2]),
            "gt_push_force_dominated": float(force_push),
            "gt_handover_slip": float(during_release),
        },
    }
    return Outcome(event=event, run=run_, world=world, gt=gt)
