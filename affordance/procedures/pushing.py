"""Pushing ([Vina] Fig. 8): the left hand holds the object; the right gripper pushes the
object's end around the axis ``x_H`` of the left fingertips until the object rotates in the
left hand.  ``tau_slip`` is the peak ``|t_x|`` at the left wrist in H (F/T only; the left
wrist does not move).

How the push is made: the right gripper keeps its firm grasp of the object's end (its
"corner", 15 cm from the left hand at the default poses) and its arm moves that grasp on
an arc about the left ``x_H`` axis.  A contact-only push (a closed fingertip on an edge)
would first need the left hand to carry the object alone: the uniform box's weight at
^O x_H = 5 cm off its centre twists the grasp by ``m g x = 0.15 N m``, three times what a
10 N grasp holds (0.05 N m), so most poses of a campaign would slip before any push.  With
the right gripper carrying the weight, the left grasp sees the push's torque from zero.
"""

from __future__ import annotations

from affordance.procedures._common import Outcome, run_motion
from affordance.procedures.rotating import torsion_truth
from affordance.signals import extract_torque_slip
from affordance.station import plan_rotation

__all__ = ["run"]


def run(scenario, spec, episode, options, meshcat=None) -> Outcome:
    """One pushing episode; see the module docstring."""
    o = options

    def plans(station, probe):
        X_WH = station.X_WH(probe, "left")
        x_H = X_WH.rotation().matrix()[:, 0].copy()
        plan = plan_rotation(
            station, "right", probe, x_H, o.push_rate_rad_s, o.push_max_s,
            point_W=X_WH.translation(), start_time_s=o.act_start_s,
            ramp_s=o.torsion_ramp_s, ramp_down_s=o.ramp_s,
        )  # fmt: skip
        return {"right": plan}

    world, run_, event = run_motion(
        scenario,
        spec,
        episode,
        o,
        plans,
        o.push_max_s,
        extract_torque_slip,
        o.torque_settings,
        meshcat=meshcat,
    )
    return Outcome(event=event, run=run_, world=world, gt=torsion_truth(spec, episode, run_, o))
