"""A dry-run episode: the object's ground-truth slip loads as synthetic F/T signals.

:func:`synthetic_episode` has the signature of :func:`affordance.procedures.run_episode`
but needs no simulation: it builds the left wrist wrench (hand frame H) of the episode's
procedure from the object's ground truth at the grasp pose, with the ramp-peak-drop shape of
[Vina] Fig. 3 (:mod:`affordance.signals.synthetic`) and seeded Mini45-level sensor noise,
and extracts the slip value with the same detector the real procedures use
(:mod:`affordance.signals.events`).  The result is a real, deterministic dataset of what an
ideal station would measure, in seconds; use it to try a campaign YAML
(``affordance campaign --dry-run``), and to test and benchmark the campaign runner.

Per procedure, at ``x = pose_x_m`` and grip force ``f_n``:

* ``sliding``: ``f_t`` ramps to ``f_slip = ground_truth_f_slip_N(x, f_n)`` and drops to the
  kinetic level ``f_slip mu_k(x) / mu_s(x)``;
* ``pushing`` / ``rotating``: ``t_x`` ramps to ``tau_slip = ground_truth_tau_slip_Nm(x, f_n)``
  (rotating also loads a small tangential force, as the paper's rotation does);
* ``test_push``: ``(f_t, t_x)`` ramp along a seeded random direction to the elliptic limit
  surface ``(f_t / f_slip)^2 + (t_x / tau_slip)^2 = 1`` ([Vina] Eq. 4).

The right wrist reads the reaction (minus the left load) with its own noise.  Ground truth
goes in the ``gt_*`` fields and columns (validation only).
"""

from __future__ import annotations

import dataclasses as dc
import math
import time

import numpy as np
import pandas as pd

from affordance._validation import as_nonnegative, as_positive
from affordance.campaign.object_check import resolve_object
from affordance.dataset import WRENCH_COLUMNS, EpisodeRecord
from affordance.signals.events import (
    extract_force_slip,
    extract_push_event,
    extract_torque_slip,
)
from affordance.signals.kalman import SAMPLE_RATE_HZ, SensorNoise
from affordance.signals.synthetic import noisy_wrench, slip_profile, time_vector

__all__ = ["SyntheticOptions", "SyntheticOutcome", "synthetic_episode"]


@dc.dataclass(frozen=True)
class SyntheticOptions:
    """Settings of a dry-run episode.

    ``min_wall_time_s`` makes an episode last at least that long (it sleeps the rest):
    it emulates a simulation's cost when testing or benchmarking the runner's machinery
    (it changes no signal, so it is not part of the dataset's identity: a campaign resumes
    at another pace).
    ``slide_max_force_N``: the sliding load ceiling, as the station's procedure
    (:class:`affordance.procedures.EpisodeOptions`): a slip force above it gives a
    censored record at the ceiling (the ramp stops there, nothing slips).
    """

    duration_s: float = 3.0
    act_start_s: float = 0.5
    noise_factor: float = 1.0
    min_wall_time_s: float = dc.field(default=0.0, metadata={"identity": False})
    slide_max_force_N: float = 60.0

    def __post_init__(self) -> None:
        as_positive("SyntheticOptions.duration_s", self.duration_s)
        as_nonnegative("SyntheticOptions.act_start_s", self.act_start_s)
        as_nonnegative("SyntheticOptions.noise_factor", self.noise_factor)
        as_nonnegative("SyntheticOptions.min_wall_time_s", self.min_wall_time_s)
        as_positive("SyntheticOptions.slide_max_force_N", self.slide_max_force_N)
        if self.act_start_s + 1.0 >= self.duration_s:
            raise ValueError(
                "SyntheticOptions: duration_s must exceed act_start_s + 1 s, got "
                f"{self.duration_s!r} and {self.act_start_s!r}"
            )

    def to_dict(self) -> dict:
        return dc.asdict(self)


@dc.dataclass(frozen=True)
class SyntheticOutcome:
    """Result of :func:`synthetic_episode` (the fields of a procedure's outcome)."""

    record: EpisodeRecord
    signals: pd.DataFrame
    real_time_factor: float
    wall_time_s: float

    def to_dict(self) -> dict:
        return {
            "record": self.record.to_dict(),
            "n_samples": len(self.signals),
            "real_time_factor": self.real_time_factor,
            "wall_time_s": self.wall_time_s,
        }


def _censored_record(record: EpisodeRecord, t, left, t0: float, pose_extra) -> EpisodeRecord:
    """No slip up to the ceiling: the bound is the largest 31 ms moving average of the
    measured ``f_t``, as the station's sliding records it
    (:func:`affordance.procedures._common.load_bound`)."""
    f = np.hypot(left[:, 1], left[:, 2])[t >= t0]
    bound = float(np.max(np.convolve(f, np.ones(20) / 20, mode="valid")))
    d = record.to_dict()
    reason = f"no slip up to the load ceiling: f_slip_N > {bound:.4g} N"
    d.update(status="censored", f_slip_N=bound, onset_time_s=math.nan, failure_reason=reason)
    d.pop("pose_onset_x_m", None)
    return EpisodeRecord.from_dict(d)


def _profiles(procedure: str, t, shape: dict, limits: tuple, direction: float, cap) -> tuple:
    """``(profiles, gt)``: the ideal wrench channels of the procedure's slip (``limits =
    (f_slip N, tau_slip N m, kinetic/static ratio)``; a test push along ``direction`` rad)
    and the test push's true onset loads.  ``cap`` (N): a sliding ramp that stops at the
    load ceiling and holds there, so nothing slips; ``None`` otherwise."""
    f_slip, tau_slip, kin = limits
    profiles: dict[str, np.ndarray] = {}
    gt: dict[str, float] = {}
    if cap is not None:  # the ramp stops at the load ceiling and holds there: nothing slips
        profiles["fy"] = slip_profile(t, peak=cap, kinetic=cap, **shape)
    elif procedure == "sliding":
        profiles["fy"] = slip_profile(t, peak=f_slip, kinetic=kin * f_slip, **shape)
    elif procedure in ("pushing", "rotating"):
        profiles["tx"] = slip_profile(t, peak=tau_slip, kinetic=kin * tau_slip, **shape)
        if procedure == "rotating":  # the rotation also drags the object sideways
            profiles["fz"] = slip_profile(t, peak=0.1 * f_slip, kinetic=0.1 * f_slip, **shape)
    else:
        f_star, tau_star = f_slip * math.cos(direction), tau_slip * math.sin(direction)
        profiles["fy"] = slip_profile(t, peak=f_star, kinetic=kin * f_star, **shape)
        profiles["tx"] = slip_profile(t, peak=tau_star, kinetic=kin * tau_star, **shape)
        gt = {"gt_f_t_star_N": f_star, "gt_tau_n_star_Nm": tau_star}
    return profiles, gt


def synthetic_episode(spec, *, options: SyntheticOptions | None = None, meshcat=None):
    """Run one dry-run episode of ``spec`` (an :class:`~affordance.campaign.EpisodeSpec`).

    Deterministic for a given ``spec.seed``.  Raises ``ValueError`` for an invalid spec
    (unknown procedure or object, pose off the object).  ``meshcat`` is ignored (there is
    nothing to draw).
    """
    t_wall = time.perf_counter()
    opts = SyntheticOptions() if options is None else options
    obj = resolve_object(spec.object)
    x, f_n = float(spec.pose_x_m), float(spec.grip_force_N)
    if spec.procedure not in ("sliding", "pushing", "rotating", "test_push"):
        raise ValueError(f"spec.procedure: unknown procedure {spec.procedure!r}")
    mu_s, mu_k = obj.mu_static_at(x), obj.mu_kinetic_at(x)
    f_slip = float(obj.ground_truth_f_slip_N(x, f_n))
    tau_slip = float(obj.ground_truth_tau_slip_Nm(x, f_n))
    kin = mu_k / mu_s if mu_s > 0 else 1.0
    rng = np.random.default_rng(spec.seed)
    t = time_vector(opts.duration_s, SAMPLE_RATE_HZ)
    t0 = opts.act_start_s
    t_peak = t0 + float(rng.uniform(0.5, 0.8)) * (opts.duration_s - t0 - 0.3)
    direction = float(rng.uniform(0.15, 0.85)) * 0.5 * math.pi  # test pushes only
    shape = {"t_start_s": t0, "t_peak_s": t_peak}
    capped = spec.procedure == "sliding" and f_slip > opts.slide_max_force_N
    profiles, gt = _profiles(spec.procedure, t, shape, (f_slip, tau_slip, kin), direction,
                             opts.slide_max_force_N if capped else None)  # fmt: skip
    noise = SensorNoise()
    seed_l, seed_r = (int(s) for s in rng.integers(0, 2**63 - 1, size=2))
    left = noisy_wrench(profiles, t.size, noise=noise, noise_factor=opts.noise_factor, seed=seed_l)
    minus = {k: -v for k, v in profiles.items()}
    right = noisy_wrench(minus, t.size, noise=noise, noise_factor=opts.noise_factor, seed=seed_r)
    extract = {"sliding": extract_force_slip, "pushing": extract_torque_slip,
               "rotating": extract_torque_slip, "test_push": extract_push_event}  # fmt: skip
    event = extract[spec.procedure](t, left, act_start_s=t0, noise=noise)
    pose_extra = {"pose_y_m": float(spec.pose_y_m), "pose_angle_rad": float(spec.pose_angle_rad)}
    if spec.procedure != "test_push" and event.detected:  # no creep: the onset pose is x
        pose_extra["pose_onset_x_m"] = x
    record = EpisodeRecord.from_slip_event(
        event,
        episode_id=spec.episode_id,
        object=obj.name,
        procedure=spec.procedure,
        pose_x_m=x,
        grip_force_N=f_n,
        seed=int(spec.seed),
        gt_f_slip_N=f_slip,
        gt_tau_slip_Nm=tau_slip,
        gt_mu_static=float(mu_s),
        pose_extra=pose_extra,
        gt_extra={"gt_onset_time_s": t_peak, **gt},
    )
    if capped:
        record = _censored_record(record, t, left, t0, pose_extra)
    signals = pd.DataFrame(
        {"t": t, **dict(zip(WRENCH_COLUMNS, np.hstack([left, right]).T, strict=True))}
    )
    signals["gt_slipping"] = t > t_peak
    elapsed = time.perf_counter() - t_wall
    if elapsed < opts.min_wall_time_s:
        time.sleep(opts.min_wall_time_s - elapsed)
    wall = time.perf_counter() - t_wall
    return SyntheticOutcome(record, signals, opts.duration_s / wall, wall)
