"""Sliding ([Vina] Fig. 7): the right gripper holds the object firmly; the left hand,
grasping at ^O x_H with the grip force f_n, moves along ``y_H`` at a slow constant speed
until the grasp slips.  ``f_slip`` is the peak tangential force at the left wrist (F/T
only, moved into H), the curve of [Vina] Fig. 3.  A grasp that still holds when the load
reaches the hand's ceiling (``EpisodeOptions.slide_max_force_N``) is a *censored*
observation: ``f_slip`` is above the largest load measured (the dataset's ``censored``
status, used as a lower bound by the GP fit)."""

from __future__ import annotations

from affordance.procedures._common import Outcome, load_bound, run_motion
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

    world, run_, event = run_motion(
        scenario,
        spec,
        episode,
        o,
        plans,
        o.slide_max_s,
        extract_force_slip,
        o.force_settings,
        meshcat=meshcat,
        load_ceiling_N=o.slide_max_force_N,
    )
    # the hand pulled to its load ceiling and the grasp held: f_slip is above that load
    bound = load_bound(run_, o.act_start_s) if world.load_capped else None
    x = episode.pose_x_m
    gt = {
        "gt_f_slip_N": run_.gt_peak("gt_f_t_N", o.act_start_s),
        "gt_mu_static": spec.mu_static_at(x),
        "gt_extra": {
            "gt_expected_f_slip_N": spec.ground_truth_f_slip_N(x, episode.grip_force_N),
            "gt_mu_kinetic": spec.mu_kinetic_at(x),
        },
    }
    return Outcome(event=event, run=run_, world=world, gt=gt, censored_bound=bound)
