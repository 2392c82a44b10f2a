"""Sliding (seed 001 Fig. 7): the right gripper holds the object firmly; the left hand,
grasping at ^O x_H with the grip force f_n, moves along ``y_H`` at a slow constant speed
until the grasp slips.  ``f_slip`` is the peak tangential force at the left wrist (F/T
only, moved into H), the curve of seed 001 Fig. 3."""

from __future__ import annotations

from affordance.procedures._common import EpisodeWorld, Outcome, grip_sequence, slip_window
from affordance.signals import extract_force_slip
from affordance.station import plan_line

__all__ = ["run"]


def run(scenario, spec, episode, options, meshcat=None) -> Outcome:
    """One sliding episode; see the module docstring."""
    o = options

    def plans(station, probe):
        y_H = station.X_WH(probe, "left").rotation().matrix()[:, 1].copy()
        plan = plan_line(
            station, "left", probe, y_H, o.slide_speed_m_s, o.slide_max_s,
            start_time_s=o.act_start_s, ramp_s=o.ramp_s,
        )  # fmt: skip
        return {"left": plan}

    world = EpisodeWorld(scenario, spec, plans, options=o, meshcat=meshcat)
    callbacks = grip_sequence(world, episode.grip_force_N)
    run_ = world.run(o.act_start_s + o.slide_max_s, callbacks, act_start_s=o.act_start_s)
    event = extract_force_slip(
        run_.t,
        run_.left_S,
        X_HS=world.X_HS,
        settings=o.force_settings,
        **slip_window(run_, o.act_start_s),
    )
    x = episode.pose_x_m
    gt = {
        "gt_f_slip_N": run_.gt_peak("gt_f_t_N", o.act_start_s),
        "gt_mu_static": spec.mu_static_at(x),
        "gt_extra": {
            "gt_expected_f_slip_N": spec.ground_truth_f_slip_N(x, episode.grip_force_N),
            "gt_mu_kinetic": spec.mu_kinetic_at(x),
        },
    }
    return Outcome(event=event, run=run_, world=world, gt=gt)
