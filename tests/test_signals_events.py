"""Slip-event extraction on synthetic signals with a known answer ([Vina] Fig. 3 shape)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from affordance.signals import (
    SensorNoise,
    SlipEvent,
    SlipSettings,
    events_to_pandas,
    extract_force_slip,
    extract_push_event,
    extract_torque_slip,
)
from affordance.signals.synthetic import noisy_wrench, slip_profile, time_vector

T = time_vector(3.0)
N = T.size
T_PEAK, F_SLIP, F_KIN = 1.5, 8.0, 6.0
I_PEAK = round(T_PEAK * 650)


def _sliding(seed, *, noise_factor=1.0, drop_tau_s=0.01, kinetic=F_KIN, angle=0.5, t_peak=T_PEAK):
    """f_t ramps 0 -> 8 N (0.5 s -> 1.5 s) in the y-z plane, drops to the kinetic level."""
    p = slip_profile(
        T, t_start_s=0.5, t_peak_s=t_peak, peak=F_SLIP, kinetic=kinetic, drop_tau_s=drop_tau_s
    )
    profiles = {"fx": 0.2 + 0 * p, "fy": p * math.cos(angle), "fz": p * math.sin(angle)}
    profiles["tx"] = 0.002 * p
    return noisy_wrench(profiles, N, noise_factor=noise_factor, seed=seed)


@pytest.mark.parametrize("offset", range(3))
@pytest.mark.parametrize("drop_tau_s", [0.002, 0.01, 0.03])
def test_force_slip_peak_and_onset_at_sensor_noise(seed, offset, drop_tau_s):
    w = _sliding(seed + offset, drop_tau_s=drop_tau_s)
    ev = extract_force_slip(T, w, act_start_s=0.5)
    assert ev.detected and ev.reason is None and ev.kind == "force" and ev.shape == "drop"
    assert ev.value == pytest.approx(F_SLIP, rel=0.005)
    assert abs(ev.onset_time_s - T_PEAK) <= 2 / 650 + 1e-12
    assert abs(ev.peak_index - I_PEAK) <= 2
    assert ev.f_t_N == ev.value
    assert ev.tau_n_Nm == pytest.approx(0.002 * F_SLIP, abs=5e-4)


@pytest.mark.parametrize("offset", range(5))
def test_force_slip_with_ten_times_the_noise(seed, offset):
    w = _sliding(seed + offset, noise_factor=10.0)
    ev = extract_force_slip(T, w, act_start_s=0.5)
    assert ev.detected
    assert ev.value == pytest.approx(F_SLIP, rel=0.02)
    assert abs(ev.onset_time_s - T_PEAK) <= 10 / 650


def _bend_into_peak(seed, *, limit=16.0, slope=9.0, tau_s=0.009, t_drop=2.0):
    """The station's sliding peak: a 9 N/s ramp that bends (pre-slip creep) into a
    first-order approach to the friction limit, time constant 9 ms (slope-continuous),
    for 20 ms, then the stick/slip drop to 75 %."""
    d = slope * tau_s
    t_bend = t_drop - 0.02
    t0 = t_bend - (limit - d) / slope
    ramp = slope * np.clip(T - t0, 0.0, None)
    approach = limit - d * np.exp(-(T - t_bend) / tau_s)
    p = np.where(t_bend >= T, ramp, np.where(t_drop >= T, approach, 0.75 * limit))
    i = int(np.searchsorted(T, t_drop, side="right")) - 1
    return noisy_wrench({"fy": p, "tx": 0.002 * p}, N, seed=seed), float(p[i])


BEND = SlipSettings(bend_gamma=1.0)  # the station's force extraction (EpisodeOptions)


@pytest.mark.parametrize("offset", range(8))
def test_bend_aware_force_slip_is_the_plateau_before_the_drop(seed, offset):
    w, peak = _bend_into_peak(seed + offset)
    ev = extract_force_slip(T, w, act_start_s=0.5, settings=BEND)
    assert ev.detected and ev.shape == "drop"
    assert ev.value == pytest.approx(peak, rel=4e-3)
    assert abs(ev.onset_time_s - 2.0) <= 5.5 / 650  # at the plateau's end, or in the bend


def test_bend_aware_force_slip_removes_the_long_lines_overshoot():
    """A line over the whole ramp, evaluated at the break, overshoots a peak that the ramp
    bends into (+0.4 % mean over 24 seeds, like the campaign's old sliding bias); the
    adaptive short window (intersection of confidence intervals) halves it (+0.17 %)."""
    err = {"long": [], "bend": []}
    for seed in range(24):
        w, peak = _bend_into_peak(seed)
        for key, cfg in (("long", SlipSettings()), ("bend", BEND)):
            err[key].append(extract_force_slip(T, w, act_start_s=0.5, settings=cfg).value / peak)
    long_bias, bend_bias = np.mean(err["long"]) - 1.0, np.mean(err["bend"]) - 1.0
    assert long_bias > 3e-3
    assert abs(bend_bias) < 2.5e-3
    assert np.std(err["bend"]) < 2e-3


@pytest.mark.parametrize("offset", range(3))
@pytest.mark.parametrize("drop_tau_s", [0.002, 0.01, 0.03])
def test_bend_aware_force_slip_on_a_straight_ramp_is_the_long_fit(seed, offset, drop_tau_s):
    """No bend: the bend-aware end agrees with the long line within its noise."""
    w = _sliding(seed + offset, drop_tau_s=drop_tau_s)
    a = extract_force_slip(T, w, act_start_s=0.5)
    b = extract_force_slip(T, w, act_start_s=0.5, settings=BEND)
    assert b.value == pytest.approx(F_SLIP, rel=0.005)
    assert abs(b.value - a.value) <= 0.004 * F_SLIP
    assert abs(b.onset_time_s - T_PEAK) <= 2 / 650 + 1e-12


def test_peak_is_not_the_raw_maximum(seed):
    """The raw maximum is biased up by the noise; the ramp fit is not."""
    w = _sliding(seed, noise_factor=10.0)
    ev = extract_force_slip(T, w, act_start_s=0.5)
    raw_max = np.hypot(w[:, 1], w[:, 2]).max()
    assert raw_max > F_SLIP + 0.1  # the noise maximum near the top
    assert abs(ev.value - F_SLIP) < abs(raw_max - F_SLIP)


@pytest.mark.parametrize("noise_factor", [1.0, 10.0])
def test_knee_without_drop(seed, noise_factor):
    """Equal static and kinetic friction: the ramp stops rising (a knee)."""
    w = _sliding(seed, noise_factor=noise_factor, kinetic=F_SLIP)
    ev = extract_force_slip(T, w, act_start_s=0.5)
    assert ev.detected and ev.shape == "knee"
    tol = 0.005 if noise_factor == 1 else 0.02
    assert ev.value == pytest.approx(F_SLIP, rel=tol)
    if noise_factor == 1:
        assert abs(ev.onset_time_s - T_PEAK) <= 2 / 650


@pytest.mark.parametrize("noise_factor", [1.0, 10.0])
def test_ramp_without_slip_is_not_detected(seed, noise_factor):
    w = _sliding(seed, noise_factor=noise_factor, t_peak=6.0)  # still rising at the end
    ev = extract_force_slip(T, w, act_start_s=0.5)
    assert not ev.detected
    assert "no slip detected" in ev.reason
    assert math.isnan(ev.value) and ev.peak_index == -1


def test_flat_signal_is_not_detected(seed):
    w = noisy_wrench({"fy": np.full(N, 3.0)}, N, seed=seed)
    ev = extract_force_slip(T, w, act_start_s=0.5)
    assert not ev.detected and "no peak followed by a drop and no knee" in ev.reason


def test_hold_after_act_end_is_not_a_knee(seed):
    """A ramp that stops because the procedure stopped: pass act_end_s."""
    w = _sliding(seed, kinetic=F_SLIP)  # knee at 1.5 s
    assert extract_force_slip(T, w, act_start_s=0.5).detected
    ev = extract_force_slip(T, w, act_start_s=0.5, act_end_s=1.45)
    assert not ev.detected and "still rising" in ev.reason


def test_events_before_act_start_are_ignored(seed):
    w = _sliding(seed)
    ev = extract_force_slip(T, w, act_start_s=1.7)  # only the kinetic plateau is left
    assert not ev.detected


def test_saturation_is_a_failure(seed):
    w = _sliding(seed)
    w[1000:1010, 2] = 300.0
    ev = extract_force_slip(T, w, act_start_s=0.5)
    assert not ev.detected and ev.reason.startswith("saturated: |fz|")


def test_too_noisy_is_a_failure(seed):
    w = _sliding(seed, noise_factor=50.0)
    ev = extract_force_slip(T, w, act_start_s=0.5)
    assert not ev.detected and ev.reason.startswith("noisy")
    # declaring the real noise level accepts it (and the 8 N slip at 1.5 N noise is found)
    ev2 = extract_force_slip(
        T, w, act_start_s=0.5, noise=SensorNoise().scaled(50.0), settings=SlipSettings()
    )
    assert ev2.reason is None or not ev2.reason.startswith("noisy")


def test_window_too_short_is_a_failure(seed):
    ev = extract_force_slip(T, _sliding(seed), act_start_s=1.0, act_end_s=1.2)
    assert not ev.detected and ev.reason.startswith("window too short")


@pytest.mark.parametrize("sign", [1.0, -1.0])
@pytest.mark.parametrize("offset", range(2))
def test_torque_slip_for_pushing(seed, sign, offset):
    """|t_x| ramps to tau_slip = 0.08 N m at 1.7 s, then drops to 0.06 N m ([Vina] Fig. 8)."""
    p = slip_profile(T, t_start_s=0.5, t_peak_s=1.7, peak=0.08, kinetic=0.06, drop_tau_s=0.01)
    w = noisy_wrench({"tx": sign * p, "fy": np.full(N, 0.5)}, N, seed=seed + offset)
    ev = extract_torque_slip(T, w, act_start_s=0.5)
    assert ev.detected and ev.kind == "torque"
    assert ev.value == pytest.approx(0.08, rel=0.005)
    assert ev.tau_n_Nm == pytest.approx(sign * ev.value)
    assert abs(ev.onset_time_s - 1.7) <= 2 / 650
    assert ev.f_t_N == pytest.approx(0.5, abs=0.025)  # line-fit endpoint: std 0.005 N


@pytest.mark.parametrize("trigger", ["force", "torque"])
def test_push_event_wrench_at_onset_not_global_max(seed, trigger):
    """A test push: f_t and t_x ramp together; one of them slips (drops) at 1.4 s while the
    other keeps rising; later the load rises again above the slip level, so the global max
    is elsewhere."""
    ramp = slip_profile(T, t_start_s=0.5, t_peak_s=1.4, peak=1.0, kinetic=1.0)
    ramp = np.where(T <= 1.4, ramp, 1.0 + (T - 1.4) / 0.9)  # keeps rising, no break
    slip = slip_profile(T, t_start_s=0.5, t_peak_s=1.4, peak=1.0, kinetic=0.8, drop_tau_s=0.01)
    later = np.clip(T - 2.0, 0.0, None) * 2.0
    f = 5.0 * ((slip if trigger == "force" else ramp) + later)
    tau = 0.05 * ((slip if trigger == "torque" else ramp) + later)
    w = noisy_wrench({"fy": f * 0.6, "fz": -f * 0.8, "tx": tau}, N, seed=seed)
    ev = extract_push_event(T, w, act_start_s=0.5)
    assert ev.detected and ev.kind == "push"
    assert ev.f_t_N == pytest.approx(5.0, rel=0.01) and ev.value == ev.f_t_N
    assert ev.tau_n_Nm == pytest.approx(0.05, rel=0.01)
    assert abs(ev.onset_time_s - 1.4) <= 2 / 650
    assert np.hypot(w[:, 1], w[:, 2]).max() > 1.5 * ev.f_t_N  # global max is later


def test_push_without_slip_reports_both_channels(seed):
    p = slip_profile(T, t_start_s=0.5, t_peak_s=9.0, peak=10.0, kinetic=0.0)
    w = noisy_wrench({"fy": p, "tx": 0.01 * p}, N, seed=seed)
    ev = extract_push_event(T, w, act_start_s=0.5)
    assert not ev.detected
    assert "f_t: no slip" in ev.reason and "tau_n: no slip" in ev.reason


def test_slip_event_record():
    ev = SlipEvent("force", 8.0, 1.5, 975, 8.0, 0.01, True, None, "drop")
    d = ev.to_dict()
    assert list(d) == [
        "kind", "value", "onset_time_s", "peak_index", "f_t_N", "tau_n_Nm",
        "detected", "reason", "shape",
    ]  # fmt: skip
    assert d["value"] == 8.0 and d["reason"] is None
    df = events_to_pandas([ev, SlipEvent.failure("torque", "no slip detected")])
    assert isinstance(df, pd.DataFrame) and df.shape == (2, 9)
    assert df["detected"].tolist() == [True, False]
    assert ev.to_pandas().iloc[0]["peak_index"] == 975


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (("slide", 1.0, 0.0, 0, 1.0, 0.0, True, None, None), "kind"),
        (("force", 1.0, 0.0, 0, 1.0, 0.0, True, "why", None), "reason"),
        (("force", 1.0, 0.0, 0, 1.0, 0.0, False, None, None), "reason"),
    ],
)
def test_slip_event_validation(args, match):
    with pytest.raises(ValueError, match=match):
        SlipEvent(*args)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"act_start_s": float("nan")}, "act_start_s must be finite"),
        ({"act_start_s": 1.0, "act_end_s": 0.5}, "act_end_s must be > act_start_s"),
    ],
)
def test_bad_arguments_raise(kwargs, match):
    with pytest.raises(ValueError, match=match):
        extract_force_slip(T, np.zeros((N, 6)), **kwargs)
    with pytest.raises(ValueError, match="drop_fraction"):
        SlipSettings(drop_fraction=0.0)


def test_sensor_frame_input_with_X_HS(seed):
    """A reading in the sensor frame S plus X_HS gives the same event as the H-frame wrench."""
    from affordance.grasp import transform_wrench

    w_H = _sliding(seed)
    c, s = math.cos(0.7), math.sin(0.7)
    R_HS = np.array([[0.0, 0.0, 1.0], [c, -s, 0.0], [s, c, 0.0]])  # x_H along z_S
    p_HS = np.array([0.0, 0.01, -0.06])
    w_S = transform_wrench(w_H, (R_HS.T, -R_HS.T @ p_HS))
    assert not np.allclose(w_S, w_H)
    a = extract_force_slip(T, w_H, act_start_s=0.5)
    b = extract_force_slip(T, w_S, act_start_s=0.5, X_HS=(R_HS, p_HS))
    assert b.detected and b.peak_index == a.peak_index
    assert b.value == pytest.approx(a.value, rel=1e-9)
    assert b.tau_n_Nm == pytest.approx(a.tau_n_Nm, abs=1e-9)
    w_S[1000, 2] = 300.0  # saturation is judged on the sensor's own axes
    bad = extract_force_slip(T, w_S, act_start_s=0.5, X_HS=(R_HS, p_HS))
    assert bad.reason.startswith("saturated: |fz|")


# what the station's test pushes use (EpisodeOptions.torque_settings)
_TORQUE_SETTINGS = SlipSettings(
    min_rise_sigma=5.0, drop_sigma=5.0, cutoff_hz=10.0, fit_window_s=0.1
)


def _early_slip_push(seed, t_slip_s, *, tau_limit=0.06, weight_share=0.93):
    """A test push after a hand-over, read by a sensor 12 cm from H (frame S): the weight
    loads the torsion to ``weight_share`` of its limit (ramp 0.3 -> 0.6 s), the push
    starts at 1.0 s and slips in torsion at ``t_slip_s``; f_t keeps rising after it."""
    from affordance.grasp import transform_wrench

    t_push = 1.0
    handover = np.clip((T - 0.3) / 0.3, 0.0, 1.0)
    push = np.clip(T - t_push, 0.0, None)  # s since the push start
    f_t = 1.0 * handover + 8.0 * push
    rate = tau_limit * (1.0 - weight_share) / (t_slip_s - t_push)
    tau = tau_limit * weight_share * handover + rate * push
    tau = np.where(t_slip_s >= T, tau, 0.75 * tau_limit)
    w_H = np.zeros((N, 6))
    w_H[:, 1], w_H[:, 2], w_H[:, 3] = 0.6 * f_t, -0.8 * f_t, -tau
    X_HS = np.eye(4)
    X_HS[2, 3] = -0.12
    w_S = transform_wrench(w_H, np.linalg.inv(X_HS))
    names = ("fx", "fy", "fz", "tx", "ty", "tz")
    w_S = noisy_wrench({c: w_S[:, i] for i, c in enumerate(names)}, N, seed=seed)
    f_star = 1.0 + 8.0 * (t_slip_s - t_push)
    return w_S, X_HS, f_star, -tau_limit


@pytest.mark.parametrize("t_slip_s", [1.05, 1.2])
def test_push_event_with_early_slip_uses_the_load_history(seed, t_slip_s):
    """The slip comes 32-130 samples after the push starts (the weight nearly slips the
    grasp): with the history from the hand-over the onset is the torque's break, and
    f_t* and tau_n* are the wrench there, not a later break of f_t."""
    w_S, X_HS, f_star, tau_star = _early_slip_push(seed, t_slip_s)
    ev = extract_push_event(
        T, w_S, X_HS=X_HS, act_start_s=1.0, history_start_s=0.2, settings=_TORQUE_SETTINGS
    )
    assert ev.detected, ev.reason
    assert abs(ev.onset_time_s - t_slip_s) <= 2 / 650
    assert ev.f_t_N == pytest.approx(f_star, rel=0.02)
    # 32 ramp samples: the clean torque (noise ~0.0008 N m) scatters the value by ~1.5 %
    assert ev.tau_n_Nm == pytest.approx(tau_star, rel=0.04)


@pytest.mark.parametrize("t_slip_s", [1.003, 1.01, 1.03])
def test_push_event_slip_at_the_push_start_is_a_failure_with_reason(seed, t_slip_s):
    """A slip within ~30 ms of the push start may not be resolved by the smoothed signal:
    the event is then a failure with a reason, never the wrench at a later (plateau)
    break; where it is resolved it is right."""
    w_S, X_HS, f_star, tau_star = _early_slip_push(seed, t_slip_s)
    ev = extract_push_event(
        T, w_S, X_HS=X_HS, act_start_s=1.0, history_start_s=0.2, settings=_TORQUE_SETTINGS
    )
    if ev.detected:
        assert abs(ev.onset_time_s - t_slip_s) <= 2 / 650
        assert ev.f_t_N == pytest.approx(f_star, rel=0.02)
        assert ev.tau_n_Nm == pytest.approx(tau_star, rel=0.04)
    else:
        assert "push start" in ev.reason or "no slip" in ev.reason, ev.reason


def test_push_event_history_after_the_push_start_is_an_error():
    w_S, X_HS, *_ = _early_slip_push(0, 1.05)
    with pytest.raises(ValueError, match="history_start_s"):
        extract_push_event(T, w_S, X_HS=X_HS, act_start_s=1.0, history_start_s=1.1)


def _creep_then_drop(seed, *, t_bend=1.6, t_drop=1.7, peak=0.08, bend=0.076):
    """|t_x| ramps to ``bend`` at ``t_bend`` (partial slip starts), creeps slowly up to
    ``peak`` at ``t_drop``, then drops to 0.75 peak (the station's pushing episodes)."""
    t = T
    ramp = bend * np.clip((t - 0.5) / (t_bend - 0.5), 0.0, None)
    creep = bend + (peak - bend) * (t - t_bend) / (t_drop - t_bend)
    after = 0.75 * peak + 0.25 * peak * np.exp(-np.clip(t - t_drop, 0.0, None) / 0.005)
    p = np.where(t <= t_bend, ramp, np.where(t <= t_drop, creep, after))
    return noisy_wrench({"tx": p, "fy": np.full(N, 0.5)}, N, seed=seed)


@pytest.mark.parametrize("offset", range(3))
def test_torque_slip_after_a_partial_slip_creep_is_the_peak_before_the_drop(seed, offset):
    """Partial slip bends the ramp into a slow creep before the real drop: the slip torque
    is the value just before the drop, not the value at the bend (5 % lower here)."""
    w = _creep_then_drop(seed + offset)
    ev = extract_torque_slip(T, w, act_start_s=0.5)
    assert ev.detected
    assert ev.value == pytest.approx(0.08, rel=0.01)
    assert 1.6 <= ev.onset_time_s <= 1.7 + 3 / 650  # in the creep, not at the bend


def _long_creep(seed, noise_factor, *, limit=0.056):
    """The station's slow twists (torsion_ramp_s = 1 s): |t_x| rises in ~0.1 s to 85 % of
    the limit (the knee), creeps towards it for ~0.35 s (a first-order lag and a slow
    steady part, the shape of the station's contact torque), drops to 80 %.  Noise: the
    H-frame torque noise of the 12 cm lever (0.004 N m per sample)."""
    t = T
    rise = np.clip((t - 0.5) / 0.1, 0.0, 1.0)
    lag = np.exp(-np.clip(t - 0.6, 0.0, None) / 0.05)
    creep = limit * (1.0 - 0.10 * lag - 0.05 * (0.95 - t) / 0.35)
    p = np.where(t <= 0.6, 0.85 * limit * rise, creep)
    p = np.where(t <= 0.95, p, 0.8 * limit)
    noise = SensorNoise(torque_std_Nm=0.004)
    return noisy_wrench({"tx": p}, N, noise=noise, noise_factor=noise_factor, seed=seed), noise


@pytest.mark.parametrize("offset", range(6))
def test_torque_slip_after_a_long_first_order_creep_is_its_end(seed, offset):
    """A knee, then a 0.35 s creep up to the drop: the peak is the creep's end (not the
    knee, 15 % low, nor a line over the bend, which overshoots), from a saturating fit."""
    w, noise = _long_creep(seed + offset, 1.0)
    ev = extract_torque_slip(T, w, act_start_s=0.5, noise=noise)
    assert ev.detected, ev.reason
    # white noise 0.004 N m (7 % of the limit per sample) over ~230 creep samples: the end
    # value scatters by 1.4 % (std over 200 seeds); a knee found late in the creep, where
    # the rest of the rise is within the noise, is as good; the bend is 15 % low
    assert ev.value == pytest.approx(0.056, rel=0.045)
    assert 0.6 <= ev.onset_time_s <= 0.95 + 3 / 650


def test_torque_slip_after_a_long_creep_without_noise_is_exact():
    w, noise = _long_creep(0, 0.0)
    ev = extract_torque_slip(T, w, act_start_s=0.5, noise=noise)
    i = int(np.searchsorted(T, 0.95, side="right")) - 1  # the last sample before the drop
    assert ev.value == pytest.approx(abs(w[i, 3]), rel=2e-3)
