"""One episode of a training or test procedure: :func:`run_episode` -> :class:`EpisodeOutcome`.

``run_episode(spec)`` validates the :class:`~affordance.procedures.spec.EpisodeSpec`
(``ValueError`` naming the field), builds the dual-arm station with the left grasp at the
spec's pose, runs the procedure (:mod:`~affordance.procedures.sliding`,
:mod:`~affordance.procedures.pushing`, :mod:`~affordance.procedures.rotating`,
:mod:`~affordance.procedures.test_push`), extracts the slip event from the left wrist's
F/T signal alone and returns the dataset row (:class:`~affordance.dataset.EpisodeRecord`)
with its 650 Hz signal table.  A failed grasp, an IK failure, a diverging simulation or
an undetected slip gives ``record.status == "failed"`` with the reason; nothing raises.

Signal table (:mod:`affordance.dataset` schema): ``left_*`` is the left wrist's reading
tared before the grasp, with the change of the hand's own weight since the tare removed,
moved into the left hand frame H ([Vina] Fig. 5; the frame the slip extraction uses);
``right_*`` the right wrist's tared reading in the right gripper's H; ``q_<side>_j<i>`` /
``v_<side>_j<i>`` the arm joints, ``gripper_<side>_width_m`` the pad gaps; ``gt_*`` the
GROUND TRUTH of the left pads' contact in H (validation only, see ``Truth.NAMES``).

Ground truth in the record (validation only): ``gt_f_slip_N`` / ``gt_tau_slip_Nm`` is the
simulator's slip-onset load (the peak of the pads' tangential force / torque about
``x_H`` on the object, from the contact results, between the action's start and the
stick/slip switch); ``gt_extra["gt_expected_f_slip_N"]`` / ``["gt_expected_tau_slip_Nm"]``
the object model's analytic value (:class:`~affordance.station.objects.ObjectSpec`).  For
a test push, ``gt_f_slip_N`` / ``gt_tau_slip_Nm`` are the analytic pure limits at the pose
and ``gt_f_t_star_N`` / ``gt_tau_n_star_Nm`` the simulator's wrench at slip onset.
``gt_extra["gt_onset_pose_x_m"]`` is the true ``^O x_H`` at the simulator's slip onset.

Grasp pose at slip onset (a measurement, a learning input): in the two-handed procedures
(sliding, pushing, rotating) ``pose_extra["pose_onset_x_m"]`` is ``^O x_H`` at the F/T
onset from both arms' joint encoders and the designed right grasp that holds the object
(:meth:`~affordance.procedures._common.EpisodeWorld.kinematic_pose_x_m`): the commanded
pose plus the arms' settling and the grasp's pre-slip creep.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import pandas as pd

from affordance.dataset import EpisodeRecord
from affordance.dataset.record import PROCEDURES
from affordance.dataset.tables import WRENCH_COLUMNS
from affordance.procedures import pushing, rotating, sliding, test_push
from affordance.procedures._common import EpisodeFailure, graspable_object_ref, make_scenario
from affordance.procedures.options import EpisodeOptions
from affordance.procedures.spec import EpisodeSpec
from affordance.station.hardware import LEFT_HAND
from affordance.station.layout import EDGE_MARGIN_M
from affordance.station.objects import object_spec_for

__all__ = ["EpisodeOutcome", "run_episode", "validate_spec"]

_TWO_HANDED = ("sliding", "pushing", "rotating")  # the right hand holds the object


@dataclass(frozen=True)
class EpisodeOutcome:
    """The result of :func:`run_episode`.

    ``real_time_factor`` is simulated time over the wall time of the stepping loop,
    ``cpu_real_time_factor`` over its CPU time (steadier on a shared machine);
    ``wall_time_s`` the whole episode (build, simulate, extract).
    """

    record: EpisodeRecord
    signals: pd.DataFrame
    real_time_factor: float
    wall_time_s: float
    sim_time_s: float = math.nan
    cpu_real_time_factor: float = math.nan

    @property
    def signals_or_none(self) -> pd.DataFrame | None:
        """The signals for :meth:`DatasetWriter.write_episode`: ``None`` when the episode
        failed before it recorded anything (``signals`` is then an empty table)."""
        return self.signals if len(self.signals) >= 2 else None

    def to_dict(self) -> dict:
        """The record's columns plus the timing (JSON-friendly floats; NaN kept)."""
        return {
            **self.record.to_dict(),
            "real_time_factor": self.real_time_factor,
            "wall_time_s": self.wall_time_s,
            "sim_time_s": self.sim_time_s,
            "n_samples": len(self.signals),
        }


def _procedures():
    return {"sliding": sliding, "pushing": pushing, "rotating": rotating, "test_push": test_push}


def validate_spec(spec: EpisodeSpec) -> str:
    """Check ``spec`` before any simulation; return the shipped object's name.

    Raises ``ValueError`` naming the field and what was expected.
    """
    if not isinstance(spec, EpisodeSpec):
        raise ValueError(f"spec must be an EpisodeSpec, got {type(spec).__name__}")
    if spec.procedure not in PROCEDURES:
        raise ValueError(f"procedure must be one of {PROCEDURES}, got {spec.procedure!r}")
    name = graspable_object_ref(spec.object)
    obj = object_spec_for(name)
    for field in ("pose_x_m", "pose_y_m", "pose_angle_rad", "grip_force_N"):
        v = getattr(spec, field)
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise ValueError(f"{field} must be a finite number, got {v!r}")
    f_max = LEFT_HAND.max_force_N
    if not 0 < spec.grip_force_N <= f_max:
        raise ValueError(
            f"grip_force_N must be in (0, {f_max:g}] N (the left hand's force range), "
            f"got {spec.grip_force_N!r}"
        )
    half = obj.length_m / 2 - EDGE_MARGIN_M
    if abs(spec.pose_x_m) > half + 1e-12:
        raise ValueError(
            f"pose_x_m must be within +-{half:.4g} m on the {obj.name} "
            f"(length {obj.length_m:g} m), got {spec.pose_x_m!r}"
        )
    if abs(spec.pose_angle_rad) > math.pi + 1e-12:
        raise ValueError(f"pose_angle_rad must be within +-pi, got {spec.pose_angle_rad!r}")
    if isinstance(spec.seed, bool) or not isinstance(spec.seed, int) or spec.seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {spec.seed!r}")
    return name


def run_episode(
    spec: EpisodeSpec, *, options: EpisodeOptions | None = None, meshcat=None
) -> EpisodeOutcome:
    """Run one episode of ``spec.procedure`` (see the module docstring).

    Deterministic for a given ``spec`` (the seed drives the sensor noise and, for test
    pushes, the push).  ``meshcat``: an optional ``pydrake.geometry.Meshcat``; the episode
    is recorded into it (``StartRecording``/``PublishRecording``).
    """
    start = time.perf_counter()
    name = validate_spec(spec)
    o = EpisodeOptions() if options is None else options
    if not isinstance(o, EpisodeOptions):
        raise ValueError(f"options must be EpisodeOptions, got {type(o).__name__}")
    base = {
        "episode_id": spec.episode_id,
        "object": object_spec_for(name).name,
        "procedure": spec.procedure,
        "pose_x_m": spec.pose_x_m,
        "grip_force_N": spec.grip_force_N,
        "seed": spec.seed,
        "pose_extra": {"pose_y_m": spec.pose_y_m, "pose_angle_rad": spec.pose_angle_rad},
    }
    scenario, obj = make_scenario(
        name,
        spec.pose_x_m,
        spec.pose_y_m,
        spec.pose_angle_rad,
        noise=o.noise,
        seed=spec.seed,
        fast_pad_mesh=o.fast_pad_mesh,
        arm_gain_scale=o.arm_gain_scale,
    )
    if meshcat is not None:
        meshcat.StartRecording()
    try:
        out = _procedures()[spec.procedure].run(scenario, obj, spec, o, meshcat)
    except EpisodeFailure as exc:
        return _failed(base, str(exc), start)
    finally:
        if meshcat is not None:
            meshcat.StopRecording()
            meshcat.PublishRecording()
    run = out.run
    gt = dict(out.gt)
    extra = {
        k: (float(v) if v is not None else math.nan) for k, v in gt.pop("gt_extra", {}).items()
    }
    extra["gt_onset_time_s"] = run.t_slip if run.t_slip is not None else math.nan
    extra["gt_onset_pose_x_m"] = run.gt_at_onset("gt_pose_x_m")
    extra["gt_normal_force_N"] = 0.5 * (
        run.gt_at_onset("gt_normal_force_a_N") + run.gt_at_onset("gt_normal_force_b_N")
    )
    onset = getattr(out.event, "onset_time_s", math.nan)
    if spec.procedure in _TWO_HANDED and math.isfinite(onset):
        base["pose_extra"]["pose_onset_x_m"] = out.world.kinematic_pose_x_m(run, onset)
    if out.censored_bound is not None and run.t_slip is None:
        record = _censored(base, gt, extra, out.censored_bound, spec.procedure)
    else:
        record = EpisodeRecord.from_slip_event(out.event, **base, **gt, gt_extra=extra)
    if record.status == "completed" and run.t_slip is None:
        record = _replace_failed(record, "no slip in the simulated world during the action")
    return EpisodeOutcome(
        record=record,
        signals=run.signals,
        real_time_factor=run.sim_time_s / run.wall_sim_s if run.wall_sim_s > 0 else math.inf,
        wall_time_s=time.perf_counter() - start,
        sim_time_s=run.sim_time_s,
        cpu_real_time_factor=run.sim_time_s / run.cpu_sim_s if run.cpu_sim_s > 0 else math.inf,
    )


def _censored(base: dict, gt: dict, extra: dict, bound: float, procedure: str) -> EpisodeRecord:
    """A censored record: the grasp held up to the load ceiling, the value is that load."""
    column = "f_slip_N" if procedure == "sliding" else "tau_slip_Nm"
    unit = "N" if procedure == "sliding" else "N m"
    return EpisodeRecord(
        **base,
        status="censored",
        failure_reason=f"no slip up to the load ceiling: {column} > {bound:.4g} {unit} (the "
        "largest load the wrist measured)",
        **{column: bound},
        **{k: v for k, v in gt.items() if k in ("gt_mu_static",)},
        gt_extra=extra,
    )


def _replace_failed(record: EpisodeRecord, reason: str) -> EpisodeRecord:
    d = record.to_dict()
    for k in ("f_slip_N", "tau_slip_Nm", "f_t_star_N", "tau_n_star_Nm", "onset_time_s"):
        d[k] = math.nan
    d.update(status="failed", failure_reason=reason)
    return EpisodeRecord.from_dict(d)


def _failed(base: dict, reason: str, start: float) -> EpisodeOutcome:
    record = EpisodeRecord(**base, status="failed", failure_reason=reason)
    signals = pd.DataFrame({c: np.zeros(0) for c in ("t", *WRENCH_COLUMNS)})
    return EpisodeOutcome(
        record=record,
        signals=signals,
        real_time_factor=math.nan,
        wall_time_s=time.perf_counter() - start,
        sim_time_s=0.0,
    )
