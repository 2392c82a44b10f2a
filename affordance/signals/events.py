"""Slip events from wrist force/torque signals alone ([Vina] Sec. III-A, V-A, Figs. 3, 7-9).

Wrenches are ``(n, 6)`` arrays ``[fx, fy, fz, tx, ty, tz]`` **in the hand frame H**
(x_H = grasp axis = rotation axis, y_H-z_H = translation plane), sampled uniformly
(650 Hz).  The tangential force is ``f_t = hypot(f_y, f_z)`` and the normal torque
``tau_n = t_x`` ([Vina] Sec. III-B).  A wrist reading in the sensor frame S can be
passed with ``X_HS`` (pose of S in H: a 4x4 matrix, ``(R_HS, p_HS)`` or a
RigidTransform): it is moved to H with :func:`affordance.grasp.transform_wrench`
first, the sensor noise is propagated to H (``p_HS x f`` adds force noise to the
torques), and saturation is checked on the sensor's own axes.

[Vina] Fig. 3: under a growing load the friction force follows the load until
``f = mu_s f_n = f_slip`` (Eq. 2); then the object slips and the force drops to the
kinetic level.  ``f_slip`` (and ``tau_slip``, Eq. 3) is the *peak*.  A simulator
with equal static and kinetic friction shows no drop: the ramp just stops rising
(a *knee*).  Both are detected; the first one after ``act_start_s`` wins:

1. Smooth the wrench (:class:`~affordance.signals.kalman.WrenchKalman`, RTS) and
   form the scalar signal ``s`` (``f_t`` or ``|t_x|``).
2. **Drop**: the first local maximum of the smoothed ``s`` that rose by
   ``>= min_rise_sigma sigma`` and is followed, within ``drop_window_s``, by a fall of
   ``>= max(drop_fraction * peak, drop_sigma * sigma_smoothed)``.
   **Knee**: the first sample where a line fit over the previous ``fit_window_s``
   rises significantly (``>= slope_sigma`` slope stds) and a line fit over the next
   ``fit_window_s`` is flat (``|slope| <= knee_slope_ratio`` times the ramp slope)
   and fits to the noise level (chi-square test).
3. **Refine** on the raw samples.  *Drop*: the onset ``k`` is the last ramp sample,
   the first ``k`` (from the smoothed peak minus ``break_window_s`` on) after which the
   raw samples fall below the extrapolated ramp line (2 in a row by > 3 sigma, or 3 by
   > 2 sigma) -- unless the load then crept on (partial slip bends the ramp before the
   peak) up to a step down (the drop): then ``k`` is the sample before the largest step
   (``_later_step``) and the fit below covers only the creep; the value is the ramp fit
   ending at ``k``: a line over the longest
   window (``fit_window_s`` x 1, 2, 4, ..., within the upper half of the rise) on which
   a parabola is not significantly better, else the concave parabola's maximum (its
   vertex: a sub-sample parabolic peak).  *Knee*: a continuous two-slope (hinge)
   least-squares fit on a fixed window; the break minimizes the residual (sub-sample
   by a parabola through the residuals) and the value is the hinge height there.
   Fitting the raw ramp keeps the estimate unbiased where a smoother rounds the
   corner (the smoothed peak is ~10 samples early and low) and where the raw maximum
   is biased up by the noise.

Failures are results, not exceptions: ``detected=False`` with a ``reason``
(window too short, saturated, noisy, no slip).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import pandas as pd

from affordance._validation import as_nonnegative
from affordance.signals._detect import (
    SlipSettings,
    _at,
    _channel,
    _detect,
    _f_t_at,
    _prepare,
)
from affordance.signals._push import detect_push, earlier_break, push_onset_wrench
from affordance.signals.kalman import SensorNoise, WrenchKalman

__all__ = [
    "KINDS",
    "SlipEvent",
    "SlipSettings",
    "events_to_pandas",
    "extract_force_slip",
    "extract_push_event",
    "extract_torque_slip",
]

KINDS = ("force", "torque", "push")
_NAN = float("nan")


@dataclass(frozen=True)
class SlipEvent:
    """One slip event (or a failure to find one).

    ``kind``: ``"force"`` (``value`` = f_slip, N), ``"torque"`` (``value`` = tau_slip =
    peak ``|t_x|``, N m) or ``"push"`` (``value`` = f_t* at slip onset, N).
    ``onset_time_s``: time of the peak/knee (s); ``peak_index``: nearest sample index
    (-1 if not detected); ``f_t_N``/``tau_n_Nm``: ``f_t`` and signed ``t_x`` at onset;
    ``shape``: ``"drop"`` or ``"knee"``; ``reason``: why not detected (else None).
    """

    kind: str
    value: float
    onset_time_s: float
    peak_index: int
    f_t_N: float
    tau_n_Nm: float
    detected: bool
    reason: str | None = None
    shape: str | None = None

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"kind must be one of {KINDS}, got {self.kind!r}")
        if self.detected == (self.reason is not None):
            raise ValueError("a SlipEvent has a reason exactly when it is not detected")

    @classmethod
    def failure(cls, kind: str, reason: str) -> SlipEvent:
        return cls(kind, _NAN, _NAN, -1, _NAN, _NAN, False, reason, None)

    def to_dict(self) -> dict:
        """Plain-Python dict of the fields (floats, ints, bools, str/None)."""
        return asdict(self)

    def to_pandas(self) -> pd.DataFrame:
        return pd.DataFrame([self.to_dict()])


def events_to_pandas(events) -> pd.DataFrame:
    """One row per :class:`SlipEvent`."""
    return pd.DataFrame([e.to_dict() for e in events], columns=list(SlipEvent.__annotations__))


def _event(kind, prep, x, value, shape, f_t, tau_n) -> SlipEvent:
    return SlipEvent(
        kind=kind,
        value=float(value),
        onset_time_s=float(prep.t[0] + x * prep.dt),
        peak_index=round(x),
        f_t_N=float(f_t),
        tau_n_Nm=float(tau_n),
        detected=True,
        reason=None,
        shape=shape,
    )


def _onset(kind: str, channel: str, t, wrench_H, window: tuple, noise, settings, X_HS):
    """``(prep, (x_onset, value, shape))`` of the slip on ``channel`` in the actuation
    ``window = (start s, end s or None)``, or the failed :class:`SlipEvent` of ``kind``
    that says why none was found."""
    prep = _prepare(t, wrench_H, window[0], window[1], noise, settings, X_HS)
    if isinstance(prep, str):
        return SlipEvent.failure(kind, prep)
    raw, sm, sigma, bad = _channel(prep, channel)
    if bad:
        return SlipEvent.failure(kind, bad)
    out = _detect(prep, raw, sm, sigma)
    if isinstance(out, str):
        return SlipEvent.failure(kind, out)
    return prep, out


def extract_force_slip(
    t, wrench_H, *, act_start_s: float, act_end_s: float | None = None,
    noise: SensorNoise | None = None, settings: SlipSettings | None = None, X_HS=None,
) -> SlipEvent:  # fmt: skip
    """``f_slip``: the peak of ``f_t = hypot(f_y, f_z)`` in a sliding episode ([Vina] Fig. 7).

    ``act_start_s``/``act_end_s`` bound the actuation (the search window); pass
    ``act_end_s`` when the procedure stops loading, so that a hold is not a knee.
    ``tau_n_Nm`` is ``t_x`` at the onset.  Returns ``detected=False`` with a reason
    when no slip is found.
    """
    found = _onset("force", "f_t", t, wrench_H, (act_start_s, act_end_s), noise, settings, X_HS)
    if isinstance(found, SlipEvent):
        return found
    prep, (x, value, shape) = found
    tau = _at(prep, prep.raw[:, 3], x)
    return _event("force", prep, x, value, shape, value, tau)


def extract_torque_slip(
    t, wrench_H, *, act_start_s: float, act_end_s: float | None = None,
    noise: SensorNoise | None = None, settings: SlipSettings | None = None, X_HS=None,
) -> SlipEvent:  # fmt: skip
    """``tau_slip``: the peak of ``|t_x|`` in a pushing or rotating episode ([Vina] Figs. 8-9).

    ``tau_n_Nm`` is the signed ``t_x`` at the onset, ``f_t_N`` the tangential force there.
    """
    found = _onset("torque", "tau_n", t, wrench_H, (act_start_s, act_end_s), noise, settings, X_HS)
    if isinstance(found, SlipEvent):
        return found
    prep, (x, value, shape) = found
    f_t = _f_t_at(prep, x)
    tau = math.copysign(value, _at(prep, prep.raw[:, 3], x))
    return _event("torque", prep, x, value, shape, f_t, tau)


def extract_push_event(
    t, wrench_H, *, act_start_s: float, act_end_s: float | None = None,
    noise: SensorNoise | None = None, settings: SlipSettings | None = None, X_HS=None,
    history_start_s: float | None = None, min_ramp_s: float = 0.01,
    onset_channels: tuple[str, ...] = ("f_t", "tau_n"),
) -> SlipEvent:  # fmt: skip
    """The wrench ``(f_t*, tau_n*)`` at slip onset of a test push ([Vina] Sec. V-B).

    The load ramps until slip; the onset is the earlier of the breaks (drop or knee)
    of ``f_t`` and ``|t_x|``, not the global maximum, at or after ``act_start_s`` (the
    push's start).  ``history_start_s`` (<= ``act_start_s``): where the load history
    starts -- e.g. the hand-over, after which the object's weight alone loads the grasp;
    a slip right after the push starts is then still a break after a significant rise.
    The torque is detected on the sensor's torque plus the lever term of its smoothed
    forces (:mod:`affordance.signals._push`), and both components come from channel-wise
    fits ending at the onset with a hinge at the push start; ``value`` is ``f_t*``.  An
    onset less than ``min_ramp_s`` after the push's start is not resolvable from the
    ramp: ``detected=False`` with that reason.

    ``onset_channels``: where the onset is searched, ``("f_t", "tau_n")`` (default) or one
    of them.  A push whose line of action is put to *lower* the weight's torque (a force
    push, :mod:`affordance.procedures.test_push`) makes ``|t_x|`` fall by design, which is
    no slip: search it on ``("f_t",)`` (``tau_n*`` is still reported at the onset).
    """

    onset_channels = tuple(onset_channels)
    if not onset_channels or any(c not in ("f_t", "tau_n") for c in onset_channels):
        raise ValueError(
            f"onset_channels must be a non-empty subset of ('f_t', 'tau_n'), got {onset_channels!r}"
        )

    prep = _prepare(t, wrench_H, act_start_s, act_end_s, noise, settings, X_HS, history_start_s)
    min_ramp_s = float(as_nonnegative("min_ramp_s", min_ramp_s))
    if isinstance(prep, str):
        return SlipEvent.failure("push", prep)
    if X_HS is None:
        smooth_S = prep.smooth
    else:
        kf = WrenchKalman(SensorNoise() if noise is None else noise, prep.cfg.cutoff_hz)
        smooth_S = kf.smooth(prep.t, prep.raw_S).value
    found, reasons, channels = detect_push(prep, smooth_S, onset_channels)
    if not found:
        return SlipEvent.failure("push", "; ".join(reasons))
    x, which, (_, _value, shape) = min(found)
    ramp_s = (x - prep.j0) * prep.dt
    if ramp_s < min_ramp_s:
        return SlipEvent.failure(
            "push",
            f"slip onset ({which}) {ramp_s * 1e3:.1f} ms after the push start, under "
            f"min_ramp_s = {min_ramp_s * 1e3:g} ms: the load at the onset is not resolved",
        )
    w = push_onset_wrench(prep, x)
    f_t = math.hypot(w[1], w[2])
    why = earlier_break(prep, x, channels)
    if why is not None:
        return SlipEvent.failure("push", why)
    return _event("push", prep, x, f_t, shape, f_t, float(w[3]))
