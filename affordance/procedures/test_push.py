"""Test pushes (seed 001 Sec. V-B, "manually pushed"): the left hand holds the object alone
and an external force -- a person's hand -- pushes it with a growing force at a random
point and direction until it slips.  The event is the wrench ``(f_t*, tau_n*)`` in H at
slip onset (F/T only, :func:`affordance.signals.extract_push_event`).

Sequence: both hands grasp; the right gripper lets go by ramping its grip force to zero
over ``release_s`` (the object's weight passes smoothly to the left hand) and opens; then
the push ramps at ``test_push_rate_N_s`` per 10 N of grip (an
``ExternallyAppliedSpatialForce`` on the object, direction fixed in the world).  The load
on the grasp is the object's weight plus the push: where the weight alone twists the grasp
past its torsional limit (off-centre poses at low grip force) the object slips during the
hand-over and the episode is marked failed with that reason (decided from the simulated
world, standing in for the robot seeing the object turn in its hand).  The slip
extraction searches for the onset from the push's start, with the load history from
the hand-over's start (:func:`affordance.signals.extract_push_event`).

The push point is on the top, bottom or far end face (seeded choice), at least 4 cm from
the hand along ``x_O``, on the face's centre line; the direction is the face's inward
normal turned by up to 45 degrees in the ``x_O``-``z_O`` plane (both ``f_t`` and a torque
about ``x_H``).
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
from affordance.signals import extract_push_event

__all__ = ["push_point", "run"]

_HAND_CLEARANCE_M = 0.04
_OPEN_SETTLE_S = 0.15  # the right gripper opens and the weight settles in the left hand
_FACE_INSET_M = 0.01


def push_point(spec, pose_x_m: float, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Seeded push point ``p_O`` and unit direction ``d_O`` on the object (frame O)."""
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
    c, s = math.cos(angle), math.sin(angle)
    d = np.array([c * normal[0] + s * normal[2], 0.0, -s * normal[0] + c * normal[2]])
    return np.array([x, 0.0, z]), d / np.linalg.norm(d)


def run(scenario, spec, episode, options, meshcat=None) -> Outcome:
    """One test push; see the module docstring."""
    o = options
    world = EpisodeWorld(scenario, spec, None, options=o, meshcat=meshcat)
    st = world.station
    callbacks = grip_sequence(world, episode.grip_force_N)
    rng = np.random.default_rng(episode.seed)
    p_O, d_O = push_point(spec, episode.pose_x_m, rng)
    t_release = o.act_start_s
    t_push = t_release + o.release_s + _OPEN_SETTLE_S
    rate = o.test_push_rate_N_s * episode.grip_force_N / 10.0
    plant, body = st.plant, st.object_body
    port = plant.get_applied_spatial_force_input_port()
    width = float(spec.thickness_at(right_grasp_x(spec, episode.pose_x_m))) + 0.02
    state = {"d_W": None, "opened": False}

    def release(root, t):
        f0 = o.right_grip_force_N
        if t_release <= t < t_release + o.release_s:
            f = f0 * (1.0 - (t - t_release) / o.release_s)
            st.set_gripper_command(root, "right", width_m=0.0, force_N=max(f, 0.0))
        elif t >= t_release + o.release_s and not state["opened"]:
            st.set_gripper_command(root, "right", width_m=width, force_N=f0)
            state["opened"] = True

    def push(root, t):
        pc = plant.GetMyMutableContextFromRoot(root)
        F = np.zeros(3)
        if t >= t_push:
            if state["d_W"] is None:
                state["d_W"] = body.EvalPoseInWorld(pc).rotation().multiply(d_O)
            F = rate * (t - t_push) * state["d_W"]
        f = ExternallyAppliedSpatialForce()
        f.body_index = body.index()
        f.p_BoBq_B = p_O
        f.F_Bq_W = SpatialForce(np.zeros(3), F)
        port.FixValue(pc, [f])

    push(world.root, 0.0)
    run_ = world.run(
        t_push + o.test_push_max_s,
        [*callbacks, release, push],
        act_start_s=t_release,
        window_start_s=t_push,
    )
    during_release = run_.t_slip is not None and run_.t_slip < t_push
    if during_release:
        raise EpisodeFailure(
            f"the object slipped in the left hand under its own weight during the hand-over "
            f"(t = {run_.t_slip:.3f} s; its weight's torque about x_H at ^O x_H = "
            f"{episode.pose_x_m:g} m exceeds a {episode.grip_force_N:g} N grasp)"
        )
    # the load history starts at the hand-over: the weight's share of the load is part of
    # the ramp (a slip right after the push starts is still a break after a rise)
    event = extract_push_event(
        run_.t, run_.left_S, X_HS=world.X_HS, act_start_s=t_push, settings=o.torque_settings,
        history_start_s=t_release,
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
        },
    }
    return Outcome(event=event, run=run_, world=world, gt=gt)
