"""Typed results of regulation runs and their scoring from the recorded trace.

A :class:`RegulationResult` holds the numbers of one run (ground truth, measured after the
controller took over); :class:`RegulationRun` adds the 650 Hz trace
(:class:`~affordance.regulation.closed_loop.Recorder` columns); :class:`ScoreTable` collects
results and renders them with ``to_pandas``.

Definitions ([Bogaard] Sec. IV-C/D, [Costanzo] Sec. IV):

* ``max_slip_m`` / ``max_rotation_rad``: largest translation of O in H and largest rotation
  angle of O relative to H since the reference instant (the controller's take-over);
* ``held``: ``max_slip_m <= slip_tolerance_m`` and ``max_rotation_rad <=
  rotation_tolerance_rad``; ``dropped``: the object ended more than ``drop_distance_m`` from
  where it was held or turned by more than ``drop_rotation_rad`` (it left the grasp or
  pivoted away);
* ``mean_grip_force_ratio``: mean grip over the mean ground-truth minimum grip (the truth
  model's f_nLS of the ground-truth grasp load from the pad contacts, ``gt_min_grip_N``);
  ``peak_...`` likewise with maxima.  The grip is the pads' ground-truth normal force
  ``gt_grip_N`` (``grip_measured_N``, the servo's estimate, where a trace lacks it): the
  estimate misses the pad force while the fingers move, e.g. reads 0 while a falling
  command lets them back off a still-pressed pad;
* pivoting: ``pivot_onset_time_s`` is the first stick -> slip switch of the simulated
  friction law after the release began, or the instant the object has turned by 0.01 rad
  about ``x_H`` since the release if that comes first (ground truth), ``R_y_at_pivot_onset`` the
  controllers' predicted R_y there: a straight line fitted to the 650 Hz prediction over the
  40 samples (62 ms) before the onset and evaluated at it (averages the wrist sensor's noise
  without the lag of a plain mean while the grip falls); ``gt_R_y_at_pivot_onset`` the same
  with the truth model and the noiseless wrench (0 if the model were exact and the
  onset were detected without delay).  Grip, torque and force at onset: the same fit.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field, fields

import numpy as np
import pandas as pd

__all__ = ["RegulationResult", "RegulationRun", "ScoreTable", "score_trace"]

ONSET_WINDOW = 40
ONSET_ROTATION_RAD = 0.01


@dataclass(frozen=True)
class RegulationResult:
    """The score of one run (see the module docstring for the definitions)."""

    scenario: str
    controller: str
    object: str
    variant: str
    seed: int
    held: bool
    dropped: bool
    max_slip_m: float
    max_rotation_rad: float
    final_slip_m: float
    final_rotation_rad: float
    mean_grip_force_N: float
    peak_grip_force_N: float
    mean_min_grip_force_N: float
    peak_min_grip_force_N: float
    mean_grip_force_ratio: float
    peak_grip_force_ratio: float
    fault_samples: int
    pivot_onset_time_s: float = math.nan
    R_y_at_pivot_onset: float = math.nan
    gt_R_y_at_pivot_onset: float = math.nan
    grip_at_pivot_onset_N: float = math.nan
    tau_n_at_pivot_onset_Nm: float = math.nan
    f_t_at_pivot_onset_N: float = math.nan
    final_rotation_x_rad: float = math.nan
    on_rim_at_end: bool | None = None
    sim_time_s: float = math.nan
    wall_time_s: float = math.nan

    def to_dict(self) -> dict:
        """Plain types; NaN becomes None (valid JSON)."""
        out = {}
        for k, v in asdict(self).items():
            if isinstance(v, float | np.floating):
                v = float(v)
                out[k] = v if math.isfinite(v) else None
            elif isinstance(v, bool | np.bool_):
                out[k] = bool(v)
            else:
                out[k] = v
        return out

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2)


@dataclass(frozen=True)
class RegulationRun:
    """A result and its 650 Hz trace."""

    result: RegulationResult
    trace: pd.DataFrame = field(repr=False)


@dataclass
class ScoreTable:
    """Results of several runs."""

    results: list[RegulationResult] = field(default_factory=list)

    def append(self, result: RegulationResult) -> None:
        self.results.append(result)

    def to_pandas(self) -> pd.DataFrame:
        cols = [f.name for f in fields(RegulationResult)]
        return pd.DataFrame([asdict(r) for r in self.results], columns=cols)

    def to_dict(self) -> list[dict]:
        return [r.to_dict() for r in self.results]


def score_trace(
    trace: pd.DataFrame,
    *,
    t_ref_s: float,
    t_end_s: float | None = None,
    slip_tolerance_m: float = 5e-3,
    rotation_tolerance_rad: float = 0.1,
    drop_distance_m: float = 0.02,
    drop_rotation_rad: float = 0.3,
) -> dict:
    """Hold/drop and grip-force numbers of ``trace`` over ``t_ref_s <= t <= t_end_s``."""
    t = trace["t"].to_numpy()
    end = np.inf if t_end_s is None else t_end_s
    sel = (t > t_ref_s + 1e-9) & (t <= end + 1e-9)
    if not sel.any():
        raise ValueError(f"the trace has no samples in [{t_ref_s!r}, {end!r}] s")
    part = trace[sel]
    slip = part["gt_slip_m"].to_numpy()
    rot = part["gt_rotation_rad"].to_numpy()
    grip = part["gt_grip_N" if "gt_grip_N" in part else "grip_measured_N"].to_numpy()
    need = part["gt_min_grip_N"].to_numpy()
    max_slip, max_rot = float(slip.max()), float(rot.max())
    return {
        "held": bool(max_slip <= slip_tolerance_m and max_rot <= rotation_tolerance_rad),
        "dropped": bool(slip[-1] > drop_distance_m or rot[-1] > drop_rotation_rad),
        "max_slip_m": max_slip,
        "max_rotation_rad": max_rot,
        "final_slip_m": float(slip[-1]),
        "final_rotation_rad": float(rot[-1]),
        "mean_grip_force_N": float(grip.mean()),
        "peak_grip_force_N": float(grip.max()),
        "mean_min_grip_force_N": float(need.mean()),
        "peak_min_grip_force_N": float(need.max()),
        "mean_grip_force_ratio": float(grip.mean() / need.mean()),
        "peak_grip_force_ratio": float(grip.max() / need.max()),
        "fault_samples": int((part["fault"].to_numpy() > 0.5).sum()),
    }


def pivot_onset(
    trace: pd.DataFrame, t_release_s: float, *, rotation_on_rad: float = ONSET_ROTATION_RAD
) -> dict:
    """Ground-truth onset of pivoting after ``t_release_s`` and the margins just before it.

    The onset is the first sample after the release where the simulated friction law is in
    slip (``gt_slipping``) or the object has turned about ``x_H`` by more than
    ``rotation_on_rad`` since the release (a slow pivot whose rim speed stays below the law's
    2 mm/s switch); NaNs if neither happens.
    """
    t = trace["t"].to_numpy()
    after = t >= t_release_s - 1e-9
    rot_x = trace["gt_rotation_x_rad"].to_numpy()
    turned = np.zeros_like(after)
    if after.any():
        i0 = int(np.flatnonzero(after)[0])
        turned = after & (np.abs(rot_x - rot_x[i0]) > rotation_on_rad)
    slipping = ((trace["gt_slipping"].to_numpy() > 0.5) & after) | turned
    keys = (
        "pivot_onset_time_s",
        "R_y_at_pivot_onset",
        "gt_R_y_at_pivot_onset",
        "grip_at_pivot_onset_N",
        "tau_n_at_pivot_onset_Nm",
        "f_t_at_pivot_onset_N",
    )
    if not slipping.any():
        return dict.fromkeys(keys, math.nan)
    i = int(np.flatnonzero(slipping)[0])
    lo = max(i - ONSET_WINDOW, 0)
    win = trace.iloc[lo : max(i, lo + 1)]
    t_w = win["t"].to_numpy()

    def at_onset(values) -> float:
        v = np.asarray(values, dtype=float)
        if v.size < 3:
            return float(v.mean())
        _slope, intercept = np.polyfit(t_w - t[i], v, 1)
        return float(intercept)

    return {
        "pivot_onset_time_s": float(t[i]),
        "R_y_at_pivot_onset": at_onset(win["R_y_pred"]),
        "gt_R_y_at_pivot_onset": at_onset(win["gt_R_y"]),
        "grip_at_pivot_onset_N": at_onset(win["grip_measured_N"]),
        "tau_n_at_pivot_onset_Nm": at_onset(win["tau_n_Nm"].abs()),
        "f_t_at_pivot_onset_N": at_onset(win["f_t_N"]),
    }
