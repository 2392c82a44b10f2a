"""Test-push event internals (see :func:`affordance.signals.events.extract_push_event`).

Two things make a test push harder than a training push:

* the slip may come right after the push starts (the object's own weight already loads
  the grasp close to its limit), so the load history before the push -- the weight-bearing
  phase after the hand-over -- is part of the ramp (``history_start_s``);
* ``tau_n = t_x`` in H is mostly the sensor's *force* noise times the lever from S to H
  (``t_x^H = t_x^S + (p_HS x f)_x``: 0.03 N x 0.12 m = 0.0036 N m against the torque
  channel's own 0.0005 N m).  The forces of a push ramp smoothly through a torsional
  slip, so the torque is detected and evaluated on ``t^S`` (raw) plus the lever term
  of the *smoothed* forces: the noise drops to about the torque channel's own.

The values at the onset come from least-squares fits of each sensor channel on a window
ending at the onset, with a hinge at the push start (flat weight-bearing load before it,
the push's polynomial ramp after): forces linear (a parabola if significantly better) on
``fit_window_s``, torques a parabola on the same window (the torque rounds just before a
torsional slip); then ``w_H = w_S M``.

The history is for the torque: ``f_t`` is searched from the push's start (a push may
lower the weight's share of ``f_t``, which is no slip).  The onset of a drop is moved to
the start of the fall (:func:`drop_start`: the stick/slip switch, not the bend of the
ramp before it), and an onset after an unresolved earlier fall of the torque is a failure
(:func:`earlier_break`), never a later break's wrench.  Measured on the default campaign
(graded label box, 25 N, 4 torque and 6 force pushes): onsets within 2 samples of the
simulator's switch in 10/10, ``f_t*`` median 0.1 % / max 1.5 %; ``tau_n*`` of the torque
pushes within 1.4 %; of the force pushes (``|tau_n*|`` 9-37 % of its limit) within 5 mN m
(relative 3-50 %: the 12 cm lever from S to H times the force channels' error at 15-40 N,
and the F/T's tare offset, ~0.002 N m).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from affordance.signals._detect import _detect, _n, _sigma
from affordance.signals._fits import robust_noise_std

__all__ = ["clean_torque", "detect_push", "drop_start", "earlier_break", "push_onset_wrench"]


def clean_torque(prep, smooth_S: np.ndarray):
    """``|t_x^H|`` with the force (lever) part smoothed, its smoothed version and its noise."""
    M, raw_S = prep.M, prep.raw_S
    col = M[:, 3]
    raw = raw_S[:, 3:] @ col[3:] + smooth_S[:, :3] @ col[:3]
    sm = prep.smooth[:, 3]
    spec_S = prep.spec_S
    spec = math.sqrt(
        float(np.sum((col[3:] * spec_S[3:]) ** 2))
        + prep.gain * float(np.sum((col[:3] * spec_S[:3]) ** 2))
    )
    seg = raw[prep.i0 : prep.i1 + 1]

    est = robust_noise_std(seg)
    if est > prep.cfg.max_noise_factor * spec:
        return (
            np.abs(raw),
            np.abs(sm),
            est,
            (
                f"noisy: estimated noise std {est:.3g} > {prep.cfg.max_noise_factor:g} x "
                f"sensor spec {spec:.3g}"
            ),
        )
    return np.abs(raw), np.abs(sm), max(spec, est), None


def _hinge_fit(y, j0, k, x, n, deg, lo_min):
    """Fit ``y`` on ``[lo, k]`` with ``a + sum c_d u^d`` (``u = max(i - j0, 0)`` when the
    window crosses the push start ``j0``, else ``u = i - k``); value at ``x`` and SSE."""
    lo = max(k - n + 1, lo_min)
    if lo >= j0 - 1:  # all in the push: a plain polynomial
        lo = max(k - n + 1, j0)
        idx = np.arange(lo, k + 1, dtype=float)
        u, ux = idx - k, x - k
        deg = min(deg, idx.size - 2)
    else:
        lo = max(j0 - n, lo_min)
        idx = np.arange(lo, k + 1, dtype=float)
        u, ux = np.maximum(idx - j0, 0.0), max(x - j0, 0.0)
        deg = min(deg, max(int(np.count_nonzero(u > 0)) - 1, 0))
    A = np.stack([u**d for d in range(deg + 1)], axis=1)
    yy = y[lo : k + 1]
    c, *_ = np.linalg.lstsq(A, yy, rcond=None)
    sse = float(np.sum((yy - A @ c) ** 2))
    return float(sum(c[d] * ux**d for d in range(deg + 1))), sse


def _channel_at(prep, y, k, x, n, sigma, deg):
    """A channel's value at the onset: degree ``deg``, or 1 -> 2 by the parabola test."""
    if deg == 2:
        return _hinge_fit(y, prep.j0, k, x, n, 2, prep.i0)[0]
    v1, s1 = _hinge_fit(y, prep.j0, k, x, n, 1, prep.i0)
    v2, s2 = _hinge_fit(y, prep.j0, k, x, n, 2, prep.i0)
    return v2 if s1 - s2 > prep.cfg.quad_sigma2 * sigma**2 else v1


def push_onset_wrench(prep, x: float) -> np.ndarray:
    """The wrench in H at the fractional onset index ``x`` (channel-wise hinge fits in S)."""
    k = int(np.clip(math.floor(x + 1e-9), prep.j0, prep.i1))
    n = _n(prep.cfg.fit_window_s, prep.dt, 8)
    w_S = np.array(
        [
            _channel_at(prep, prep.raw_S[:, j], k, x, n, float(prep.spec_S[j]), 2 if j >= 3 else 1)
            for j in range(6)
        ]
    )
    return w_S @ prep.M


def detect_push(prep, smooth_S, onset_channels=("f_t", "tau_n")):
    """Onset candidates ``[(x, which, (x, value, shape))]`` of the ``onset_channels``,
    failure reasons and the channels ``{which: (raw, sigma)}``."""
    found, reasons, channels = [], [], {}
    for which in onset_channels:
        if which == "f_t":
            # f_t from the push's start: the push can *lower* the weight's share of f_t (a
            # fall that is no slip), and a translational slip needs a push ramp
            p = replace(prep, i0=prep.j0)
            raw = np.hypot(prep.raw[:, 1], prep.raw[:, 2])
            sm = np.hypot(prep.smooth[:, 1], prep.smooth[:, 2])
            sigma, bad = _sigma(p, (1, 2))
            out = bad or _detect(p, raw, sm, sigma)
        else:
            p = prep
            raw, sm, sigma, bad = clean_torque(prep, smooth_S)
            # ``sm`` is the smoothed H torque: its noise is the H channel's via the smoother
            sig_sm = max(sigma, float(prep.spec[3])) * math.sqrt(prep.gain)
            # knees (a ramp that stops rising) at the H channel's noise: the clean torque's
            # small noise would take a bend of a curved push ramp for a knee
            sig_h = max(sigma, float(prep.spec[3]))
            out = bad or _detect(prep, raw, sm, sigma, sig_sm, sig_h)
        channels[which] = (raw, sigma)
        if isinstance(out, str):
            reasons.append(f"{which}: {out}")
        else:
            if out[2] == "drop":
                out = (drop_start(raw, out[0], p, sigma), *out[1:])
            found.append((out[0], which, out))
    return found, reasons, channels


def drop_start(raw: np.ndarray, x: float, prep, sigma: float) -> float:
    """Move a drop onset to the start of the fall: the slip.

    Near a slip the load's ramp rounds into a plateau (micro-slip) and falls only when the
    grasp slides (the stick/slip switch).  From ``break_window_s`` before ``x`` on, the
    running maximum of a 5-sample mean is the plateau level; the onset is the sample
    before the first two in a row more than ``3 sigma`` below it (within
    ``drop_window_s``).
    """
    n_drop = _n(prep.cfg.drop_window_s, prep.dt, 2)
    # from a little before x: a refined ramp end can already lie on the fall
    k0 = max(math.floor(x + 1e-9) - _n(prep.cfg.break_window_s, prep.dt), prep.j0)
    k1 = min(k0 + n_drop, prep.i1 - 2)
    if k1 <= k0 + 2:
        return x
    r = raw[k0 : k1 + 3]
    m = np.convolve(r, np.ones(5) / 5, mode="same")
    level = np.maximum.accumulate(m)
    below = r < level - 3.0 * sigma
    hit = np.flatnonzero(below[:-1] & below[1:])
    if not hit.size or hit[0] == 0:
        return x
    return float(k0 + int(hit[0]) - 1)


def earlier_break(prep, x: float, channels: dict) -> str | None:
    """Why an onset at ``x`` is not the first slip, or ``None``.

    The torque channel: if its load (5-sample mean) stood clearly higher (``4 sigma``) at
    the push start or between it and ``x`` than just before ``x``, it fell before the
    detected onset: an earlier slip, e.g. one within a few samples of the push start
    that the smoothed signal cannot resolve.
    """
    k = math.floor(x + 1e-9)
    for which, (raw, sigma) in channels.items():
        if which != "tau_n":  # a push may lower |f| (it opposes the weight): no slip
            continue
        seg = raw[max(prep.j0 - 5, prep.i0) : k + 1]  # from the load at the push start
        if seg.size < 10:
            continue
        means = np.convolve(seg, np.ones(5) / 5, mode="valid")
        level, now = float(np.max(means)), float(means[-1])
        if level > now + 4.0 * sigma:
            return (
                f"{which} fell from {level:.4g} to {now:.4g} before the detected onset at "
                f"t = {prep.t[0] + x * prep.dt:.4g} s: an unresolved earlier slip (near "
                "the push start?)"
            )
    return None
