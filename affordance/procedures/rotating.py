"""Rotating ([Vina] Fig. 9): the right gripper holds the object fixed; the left hand
rotates about its grasp axis ``x_H`` (through H, the fingertips' centre) until the grasp
slips in torsion.  ``tau_slip`` is the peak ``|t_x|`` at the left wrist in H (F/T only,
with the change of the rotating hand's own weight since the tare removed).

The paper found this action inconsistent with pushes (Fig. 12): the hand's motion loads
the grasp with forces as well as the torque; the dataset keeps both wrist wrenches so a
study can show whether that holds here."""

from __future__ import annotations

from affordance.procedures._common import Outcome, run_motion
from affordance.signals import extract_torque_slip
from affordance.station import plan_rotation

__all__ = ["run"]


def run(scenario, spec, episode, options, meshcat=None) -> Outcome:
    """One rotating episode; see the module docstring."""
    o = options

    def plans(station, probe):
        x_H = station.X_WH(probe, "left").rotation().matrix()[:, 0].copy()
        plan = plan_rotation(
            station, "left", probe, x_H, o.rotate_rate_rad_s, o.rotate_max_s,
            start_time_s=o.act_start_s, ramp_s=o.torsion_ramp_s, ramp_down_s=o.ramp_s,
        )  # fmt: skip
        return {"left": plan}

    world, run_, event = run_motion(
        scenario,
        spec,
        episode,
        o,
        plans,
        o.rotate_max_s,
        extract_torque_slip,
        o.torque_settings,
        meshcat=meshcat,
    )
    return Outcome(event=event, run=run_, world=world, gt=torsion_truth(spec, episode, run_, o))


def torsion_truth(spec, episode, run_, o) -> dict:
    """Ground truth of a torsional episode: simulator peak and the pad theory."""
    x = episode.pose_x_m
    return {
        "gt_tau_slip_Nm": run_.gt_peak("gt_tau_n_Nm", o.act_start_s),
        "gt_mu_static": spec.mu_static_at(x),
        "gt_extra": {
            "gt_expected_tau_slip_Nm": spec.ground_truth_tau_slip_Nm(x, episode.grip_force_N),
            "gt_f_t_at_onset_N": run_.gt_at_onset("gt_f_t_N"),
            "gt_mu_kinetic": spec.mu_kinetic_at(x),
        },
    }
