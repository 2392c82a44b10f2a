"""Internals of the slip-event extraction (see :mod:`affordance.signals.events`)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
from scipy.signal import find_peaks

from affordance._validation import as_finite, as_positive
from affordance.grasp import transform_wrench
from affordance.signals._fits import (
    Prefix,
    end_value,
    hinge_fit,
    left_value,
    robust_noise_std,
    saturating_value,
)
from affordance.signals.kalman import (
    CHANNELS,
    SensorNoise,
    WrenchKalman,
    check_time,
    check_wrench,
)

__all__ = ["SlipSettings"]


@dataclass(frozen=True)
class SlipSettings:
    """Settings of the slip-event extraction (algorithm: :mod:`affordance.signals.events`).

    ``cutoff_hz``: smoother bandwidth; ``fit_window_s``: ramp/line-fit window (and
    knee windows); ``break_window_s``: search margin around the smoothed peak;
    ``drop_window_s``: how soon after a peak the fall must come; ``drop_fraction``,
    ``drop_sigma``: the fall must exceed ``max(drop_fraction * peak, drop_sigma *
    sigma_smoothed)``; ``min_rise_sigma``: a peak/knee must have risen this many noise
    stds; ``knee_slope_ratio``, ``slope_sigma``: knee tests; ``quad_sigma2``: residual
    gain (in sigma^2) for a parabola over a line; ``bend_gamma``: ``None`` (default), a
    drop's value is the ramp's long line or parabola at the onset; a number ``g``: a
    bend-aware end (``_bend_aware_end``), where an adaptive short window (confidence
    intervals of ``g`` standard errors) overrides the long fit when they disagree by more
    than ``g`` of its standard errors, and the onset moves to the plateau's end -- for a
    high-SNR channel whose ramp bends sharply into its peak (the station's sliding);
    ``max_noise_factor``: estimated noise above this many times the spec is a "noisy"
    failure; ``force_range_N``, ``torque_range_Nm``, ``saturation_fraction``: saturation
    (Mini45 SI-290-10 range).
    """

    cutoff_hz: float = 20.0
    fit_window_s: float = 0.2
    break_window_s: float = 0.03
    drop_window_s: float = 0.1
    drop_fraction: float = 0.02
    drop_sigma: float = 8.0
    min_rise_sigma: float = 10.0
    knee_slope_ratio: float = 0.2
    slope_sigma: float = 8.0
    quad_sigma2: float = 25.0
    bend_gamma: float | None = None
    max_noise_factor: float = 20.0
    force_range_N: float = 290.0
    torque_range_Nm: float = 10.0
    saturation_fraction: float = 0.98

    def __post_init__(self) -> None:
        for name, value in asdict(self).items():
            if name == "bend_gamma" and value is None:  # None: off
                continue
            as_positive(name, value)


@dataclass(frozen=True)
class _Prep:
    t: np.ndarray
    dt: float
    raw: np.ndarray
    smooth: np.ndarray
    gain: float
    i0: int
    i1: int
    spec: np.ndarray
    cfg: SlipSettings
    j0: int = -1  # first sample an onset may have (i0 unless a history precedes the action)
    raw_S: np.ndarray | None = None  # the reading in the sensor frame S
    M: np.ndarray | None = None  # w_H = w_S @ M (identity without X_HS)
    spec_S: np.ndarray | None = None  # noise std per channel of raw_S


def _prepare(
    t, wrench, act_start_s, act_end_s, noise, settings, X_HS=None, history_start_s=None
) -> _Prep | str:
    w = check_wrench(wrench, "wrench_H" if X_HS is None else "wrench_S")
    t, dt = check_time(t, w.shape[0])
    cfg = SlipSettings() if settings is None else settings
    noise = SensorNoise() if noise is None else noise
    spec = spec_S = noise.channel_std()
    w_in = w
    M = np.eye(6)
    if X_HS is not None:
        w = transform_wrench(w, X_HS)
        # noise std in H: rows of M are the unit wrenches of S seen in H (p x f adds torque)
        M = transform_wrench(np.eye(6), X_HS)
        spec = np.sqrt(((M * spec[:, None]) ** 2).sum(axis=0))
    start = float(as_finite("act_start_s", act_start_s))
    end = t[-1] if act_end_s is None else float(as_finite("act_end_s", act_end_s))
    if end <= start:
        raise ValueError(f"act_end_s must be > act_start_s, got {end!r} <= {start!r}")
    j0 = int(np.searchsorted(t, start - 1e-9 * dt, side="left"))
    i0 = j0
    if history_start_s is not None:
        h0 = float(as_finite("history_start_s", history_start_s))
        if h0 > start:
            raise ValueError(f"history_start_s must be <= act_start_s, got {h0!r} > {start!r}")
        i0 = int(np.searchsorted(t, h0 - 1e-9 * dt, side="left"))
    i1 = int(np.searchsorted(t, end + 1e-9 * dt, side="right")) - 1
    kf = WrenchKalman(noise, cfg.cutoff_hz)
    smooth = kf.smooth(t, w).value
    prep = _Prep(t, dt, w, smooth, kf.noise_gain(dt), i0, i1, spec, cfg, j0, w_in, M, spec_S)
    n_min = 2 * _n(cfg.fit_window_s, dt) + 2
    if i1 - j0 + 1 < n_min:
        return (
            f"window too short: {max(i1 - j0 + 1, 0)} samples in "
            f"[{start:g}, {end:g}] s, need >= {n_min}"
        )
    seg = w_in[i0 : i1 + 1]  # the sensor's own axes
    limit = np.repeat([cfg.force_range_N, cfg.torque_range_Nm], 3) * cfg.saturation_fraction
    over = np.abs(seg) >= limit
    if over.any():
        j = int(np.argmax(over.any(axis=0)))
        return (
            f"saturated: |{CHANNELS[j]}| reached "
            f"{np.abs(seg[:, j]).max():.4g} >= {limit[j]:.4g} (sensor range x "
            f"{cfg.saturation_fraction:g})"
        )
    return prep


def _n(seconds: float, dt: float, minimum: int = 4) -> int:
    return max(minimum, round(seconds / dt))


def _sigma(prep: _Prep, channels: tuple[int, ...]) -> tuple[float, str | None]:
    """Noise std of the scalar signal: max(spec, robust estimate from the data)."""
    seg = prep.raw[prep.i0 : prep.i1 + 1]
    spec = max(float(prep.spec[j]) for j in channels)
    est = max(robust_noise_std(seg[:, j]) for j in channels)
    if est > prep.cfg.max_noise_factor * spec:
        return est, (
            f"noisy: estimated noise std {est:.3g} > {prep.cfg.max_noise_factor:g} x "
            f"sensor spec {spec:.3g}"
        )
    return max(spec, est), None


def _detect(
    prep: _Prep, raw: np.ndarray, smooth: np.ndarray, sigma: float, sigma_smooth=None,
    sigma_knee=None,
):  # fmt: skip
    """Return ``(x_onset, value, shape)`` (global fractional index) or a reason string.

    ``sigma_knee``: the (larger) noise the knee tests assume (default ``sigma``).
    ``sigma``: noise std of ``raw``; ``sigma_smooth``: of ``smooth`` (default: ``sigma``
    times the smoother's white-noise gain; pass it when ``raw`` is not white).
    """
    cfg, dt, i0, i1 = prep.cfg, prep.dt, prep.i0, prep.i1
    n_fit = _n(cfg.fit_window_s, dt, 8)
    n_brk = _n(cfg.break_window_s, dt)
    n_drop = _n(cfg.drop_window_s, dt, 2)
    sig_s = sigma * math.sqrt(prep.gain) if sigma_smooth is None else float(sigma_smooth)
    min_rise = cfg.min_rise_sigma * sigma
    seg = smooth[i0 : i1 + 1]
    runmin = np.minimum.accumulate(seg)

    p_drop = _drop(prep, seg, runmin, min_rise, cfg.drop_sigma * sig_s, n_drop)
    pre = Prefix(raw)
    ks, right, sig_b, p_knee = _knee(prep, pre, smooth, runmin, n_fit, sigma, sigma_knee)
    if p_drop is None and p_knee is None:
        slope = float(right.b[-1]) / dt if ks.size else 0.0
        rising = ks.size and right.b[-1] >= 3.0 * sig_b
        why = (
            f"signal still rising at the end of the window ({slope:.3g}/s)"
            if rising
            else "no peak followed by a drop and no knee"
        )
        return (
            f"no slip detected in [{prep.t[i0]:.4g}, {prep.t[i1]:.4g}] s: {why} "
            f"(noise std {sigma:.3g}, drop threshold >= {cfg.drop_sigma * sig_s:.3g})"
        )
    if p_drop is not None and (p_knee is None or p_knee > p_drop - n_fit):
        return _refine_drop(pre, raw, smooth, runmin, p_drop, sigma, prep, n_fit, n_brk)
    if p_drop is not None and _creeps(pre, p_knee, p_drop, sigma):
        # the peak is the end of the creep: fit it from the knee on, not the bend's curve
        return _refine_drop(pre, raw, smooth, runmin, p_drop, sigma, prep, n_fit, n_brk, p_knee)
    return _refine_knee(pre, p_knee, prep, n_fit)


def _drop(prep: _Prep, seg, runmin, min_rise: float, drop_sigmas: float, n_drop: int):
    """The first local max of ``seg`` (the smoothed window) with a rise of ``min_rise``
    before it and a fall of ``drop_fraction`` of it (at least ``drop_sigmas``, the noise
    threshold) within ``n_drop`` samples after, before a new high; global index or None."""
    cfg, i0 = prep.cfg, prep.i0
    peaks, _ = find_peaks(seg)
    peaks = peaks[peaks >= prep.j0 - i0]  # an onset comes in the action, after its history
    for p in peaks[seg[peaks] - runmin[peaks] >= min_rise]:
        level = seg[p]
        thr = max(cfg.drop_fraction * abs(level), drop_sigmas)
        ahead = seg[p + 1 : p + 1 + n_drop]
        higher = np.flatnonzero(ahead > level)  # the fall must come before a new high
        if higher.size:
            ahead = ahead[: higher[0]]
        if ahead.size and level - ahead.min() >= thr:
            return i0 + int(p)
    return None


def _knee(prep: _Prep, pre: Prefix, smooth, runmin, n_fit: int, sigma: float, sigma_knee):
    """``(candidates, right fits, slope std, knee)``: the first index with a significant
    ramp of ``n_fit`` samples before it and a flat, well-fitting line after (None if none)."""
    cfg, i0, i1 = prep.cfg, prep.i0, prep.i1
    ks = np.arange(max(i0 + n_fit - 1, prep.j0), i1 - n_fit + 2)
    left = pre.lines(ks - n_fit + 1, ks)
    right = pre.lines(ks, ks + n_fit - 1)
    sig_k = sigma if sigma_knee is None else max(float(sigma_knee), sigma)
    sig_b = sig_k / math.sqrt(n_fit * (n_fit**2 - 1) / 12.0)
    dof = n_fit - 2
    chi_ok = right.sse <= dof * sig_k**2 * (1.0 + 4.0 * math.sqrt(2.0 / dof))
    cond = (
        (left.b >= cfg.slope_sigma * sig_b)
        & (np.abs(right.b) <= cfg.knee_slope_ratio * left.b)
        & chi_ok
        & (smooth[ks] - runmin[ks - i0] >= cfg.min_rise_sigma * sig_k)
    )
    return ks, right, sig_b, int(ks[np.argmax(cond)]) if cond.any() else None


def _creeps(pre: Prefix, k_knee: int, k_drop: int, sigma: float) -> bool:
    """Whether the load kept rising from a knee up to a later drop (partial-slip creep).

    A torsional grasp bends into a long, slowly rising creep before it breaks: the peak
    ([Vina]: ``tau_slip`` is the peak torque) is the drop's, not the bend's.  The test:
    the slope of a line over ``[knee, drop]`` is positive at >= 2 of its standard errors
    (``sigma / sqrt(n (n^2 - 1) / 12)``).  A flat hold after a knee (equal static and
    kinetic friction) that falls when the motion stops passes it 2 % of the time, and its
    end then has the knee's level anyway.
    """
    fit = pre.lines(np.array([k_knee]), np.array([k_drop]))
    n = float(fit.n[0])
    if n < 8:
        return False
    return bool(fit.b[0] >= 2.0 * sigma / math.sqrt(n * (n * n - 1.0) / 12.0))


def _refine_drop(pre, raw, smooth, runmin, c, sigma, prep, n_fit, n_brk, knee=None):
    i0, i1 = prep.i0, prep.i1
    # the ramp window starts no earlier than the upper half of the rise (or the knee that
    # began a creep up to this drop)
    half = runmin[c - i0] + 0.5 * (smooth[c] - runmin[c - i0])
    below = np.flatnonzero(smooth[i0 : c + 1] <= half)
    lo_lim = i0 + (int(below[-1]) if below.size else 0)
    if knee is not None:
        lo_lim = max(lo_lim, min(int(knee), c - n_fit))
    # the onset is the last ramp sample: the first k (from c - n_brk on) after which the
    # raw samples fall below the extrapolated ramp line (2 in a row by > 3 sigma or 3 in a
    # row by > 2 sigma: a false alarm per tested k has odds ~1e-5)
    ks = np.arange(max(c - n_brk, lo_lim + 4), min(c + 3 * n_brk, i1 - 3) + 1)
    k = c
    if ks.size:
        fit = pre.lines(np.maximum(ks - n_fit + 1, lo_lim), ks)
        r = np.stack([raw[ks + j] - fit.at(ks + j) for j in (1, 2, 3)]) / sigma
        hit = ((r[0] < -3.0) & (r[1] < -3.0)) | (r[:3].max(axis=0) < -2.0)
        if hit.any():
            k = int(ks[np.argmax(hit)])
        k_step = _later_step(raw, k, ks[-1], sigma, smooth[c], prep.cfg)
        if k_step > k:  # the creep from the bend up to the drop: fit it alone
            lo_lim, k = (k, k_step) if knee is None else (lo_lim, k_step)
    if knee is not None:  # a creep from the knee: its first-order approach to the limit
        # (ending _DROP_GUARD samples early: the wrist sees the break through the hand's
        # dynamics, so the last samples before the located onset may already fall)
        _, value, _ = saturating_value(raw, lo_lim, max(k - _DROP_GUARD, lo_lim + 8))
        x = float(k)
    elif prep.cfg.bend_gamma is not None:
        x, value = _bend_aware_end(raw, lo_lim, k, sigma, prep, n_fit, n_brk)
    else:
        x, value, _ = left_value(raw, lo_lim, k, n_fit, sigma, prep.cfg.quad_sigma2)
    return x, value, "drop"


def _plateau_end(raw, k, hi, level, sigma) -> int:
    """The last sample before the first two in a row more than ``3 sigma`` below
    ``level`` in ``(k, hi]``; ``k`` if there are none.

    The line test that located ``k`` fires at the first samples below the extrapolated
    ramp.  Where the ramp bends into a plateau (pre-slip creep saturating the load at the
    friction limit), that is some samples before the break, often at a high noise
    sample; the load stays at the plateau ``level`` until it actually falls.
    """
    r = raw[k + 1 : hi + 1]
    below = r < level - 3.0 * sigma
    hit = np.flatnonzero(below[:-1] & below[1:])
    return k + int(hit[0]) if hit.size else k


_DROP_GUARD = 3


def _end_level(raw, lo, k, sigma, cfg, n_fit) -> tuple[float, float]:
    """The ramp's value at ``k``: the long line (or parabola) of
    :func:`~affordance.signals._fits.left_value` -- precise on a straight or gently
    curved ramp -- unless it lies outside ``bend_gamma`` standard errors of the adaptive
    short window's (:func:`~affordance.signals._fits.end_value`, intervals of
    ``bend_gamma`` standard errors): the ramp then bends into the peak too sharply for it
    (pre-slip creep saturating the load at the friction limit over the last ~10-30 ms),
    and the short window's value is the end's.  Returns ``(value, standard error of the
    short window)``."""
    g = cfg.bend_gamma
    _, v_long, _ = left_value(raw, lo, k, n_fit, sigma, cfg.quad_sigma2)
    _, v_short, se = end_value(raw, lo, k, sigma, g)
    return (v_long if abs(v_long - v_short) <= g * se else v_short), se


def _bend_aware_end(raw, lo, k, sigma, prep, n_fit, n_brk) -> tuple[float, float]:
    """Onset and value of a drop whose ramp may bend into a plateau (``bend_gamma`` set).

    The line test that located ``k`` fires at the first samples below the extrapolated
    ramp: where the ramp bends into a plateau, that is some samples before the break,
    often at a high noise sample.  So: step back off samples already on the fall (the
    wrist can lead the simulator's break by a sample), then forward to the plateau's end
    (:func:`_plateau_end`) if the load held its level up to there (the value is the
    larger of the two ends': the plateau's level, where noise pulled one end down).
    """
    cfg = prep.cfg
    value, se = _end_level(raw, lo, k, sigma, cfg, n_fit)
    for _ in range(_DROP_GUARD):
        before, se_b = _end_level(raw, lo, k - 1, sigma, cfg, n_fit)
        if raw[k] >= before - 3.0 * sigma:
            break
        k, value, se = k - 1, before, se_b
    k_end = _plateau_end(raw, k, min(k + n_brk, prep.i1), value, sigma)
    if k_end > k:
        v_end, _ = _end_level(raw, lo, k_end, sigma, cfg, n_fit)
        n = k_end - k
        held = raw[k + 1 : k_end + 1].mean() >= value - 3.0 * math.hypot(se, sigma / math.sqrt(n))
        if held:  # the onset is the plateau's end; its level the better-supported one
            k, value = k_end, max(value, v_end)
    return float(k), value


def _later_step(raw, k, k_max, sigma, level, cfg, m=8):
    """The last sample before the largest step down in ``raw`` in ``[k, k_max]``, if that
    step is a drop (``>= max(drop_fraction * level, 6 x`` its noise std)) at least ``m``
    samples after ``k`` and the load in between did not fall below its level at ``k`` (on
    average, nor by such a drop in any ``m``-sample mean); else ``k``.

    Partial slip bends the ramp into a slow creep up to the peak; the fall below the
    extrapolated ramp then comes at the bend, before the peak and the drop (a step).
    """
    k_max = min(int(k_max), raw.size - m - 1)
    if k_max - k < m or k - m + 1 < 0:
        return k
    c = np.concatenate([[0.0], np.cumsum(raw)])
    j = np.arange(k, k_max + 1)
    before = (c[j + 1] - c[j + 1 - m]) / m
    after = (c[j + 1 + m] - c[j + 1]) / m
    step = before - after
    i = int(np.argmax(step))
    thr = max(cfg.drop_fraction * abs(level), 6.0 * sigma * math.sqrt(2.0 / m))
    if i < m or step[i] < thr:
        return k
    # a creep: the load between k and the step stayed at or above its level at k (a
    # gradual fall after k, e.g. a slow drop, keeps k), and never fell by a drop in between
    # (a slip at k whose object then catches on a grippier part of the face and loads up
    # again to a second, larger break keeps k)
    between = raw[k + 1 : j[i] + 1]
    lowest = float(np.min(after[: i + 1 - m]))  # m-sample means inside (k, j[i]]
    creep = between.mean() >= before[0] and lowest >= before[0] - thr
    return int(j[i]) if creep else k


def _refine_knee(pre, c, prep, n_fit):
    """Continuous hinge fit around the coarse knee; sub-sample break by a parabola on SSE."""
    i0, i1 = prep.i0, prep.i1
    ks = np.arange(max(c - n_fit // 2, i0 + 2), min(c + n_fit, i1 - 2) + 1)
    lo, hi = max(int(ks[0]) - n_fit, i0), min(int(ks[-1]) + n_fit, i1)
    a, bl, br, sse = hinge_fit(pre, ks, lo, hi)
    j = int(np.argmin(sse))
    dx = 0.0
    if 0 < j < ks.size - 1:
        s0, s1, s2 = sse[j - 1], sse[j], sse[j + 1]
        den = s0 - 2.0 * s1 + s2
        dx = float(np.clip(0.5 * (s0 - s2) / den, -0.5, 0.5)) if den > 0 else 0.0
    value = a[j] + (bl[j] if dx < 0 else br[j]) * dx
    return float(ks[j] + dx), float(value), "knee"


def _at(prep: _Prep, y: np.ndarray, x: float) -> float:
    """Value of channel ``y`` at fractional index ``x`` from the line fit ending there."""
    k = int(np.clip(math.floor(x + 1e-9), prep.i0, prep.i1))
    lo = max(k - _n(prep.cfg.fit_window_s, prep.dt, 8) + 1, prep.i0)
    pre = Prefix(y[lo : k + 1])
    return float(pre.lines(np.array([0]), np.array([k - lo])).at(x - lo)[0])


def _f_t_at(prep: _Prep, x: float) -> float:
    """``f_t`` at ``x`` from line fits of ``f_y`` and ``f_z`` (unbiased where ``f_t`` ~ noise)."""
    return math.hypot(_at(prep, prep.raw[:, 1], x), _at(prep, prep.raw[:, 2], x))


def _channel(prep: _Prep, which: str):
    """Raw and smoothed scalar signal and its noise: ``f_t`` or ``|t_x|``."""
    if which == "f_t":
        raw = np.hypot(prep.raw[:, 1], prep.raw[:, 2])
        sm = np.hypot(prep.smooth[:, 1], prep.smooth[:, 2])
        sigma, bad = _sigma(prep, (1, 2))
    else:
        raw, sm = np.abs(prep.raw[:, 3]), np.abs(prep.smooth[:, 3])
        sigma, bad = _sigma(prep, (3,))
    return raw, sm, sigma, bad
