"""Causal slip detector (drop test with hysteresis)."""

from __future__ import annotations

import numpy as np
import pytest

from affordance.signals import OnlineSlipDetector, SensorNoise
from affordance.signals.synthetic import noisy_wrench, slip_profile, time_vector

T = time_vector(3.0)
N = T.size
I_PEAK = 975  # 1.5 s


def _load(second_slip: bool = False) -> np.ndarray:
    p = slip_profile(T, t_start_s=0.5, t_peak_s=1.5, peak=8.0, kinetic=6.0, drop_tau_s=0.01)
    if second_slip:  # stick again, load builds to 9 N at 2.3 s, slips down to 6 N
        p = p + slip_profile(T, t_start_s=1.8, t_peak_s=2.3, peak=3.0, kinetic=0.0)
    return p


@pytest.mark.parametrize("noise_factor", [1.0, 10.0])
@pytest.mark.parametrize("offset", range(3))
def test_detects_the_drop_soon_after_the_peak(seed, noise_factor, offset):
    w = noisy_wrench({"fy": _load()}, N, noise_factor=noise_factor, seed=seed + offset)
    det = OnlineSlipDetector(noise=SensorNoise().scaled(noise_factor))
    flags = det.run(w)
    first = int(np.argmax(flags))
    assert flags.any() and I_PEAK < first <= I_PEAK + (4 if noise_factor == 1 else 12)
    assert flags[first:].all()  # hysteresis: no chatter on the kinetic plateau
    assert det.n_events == 1
    assert abs(det.onset_indices[0] - I_PEAK) <= (2 if noise_factor == 1 else 25)


@pytest.mark.parametrize("noise_factor", [1.0, 10.0])
def test_no_slip_no_alarm(seed, noise_factor):
    ramp = slip_profile(T, t_start_s=0.5, t_peak_s=5.0, peak=8.0, kinetic=6.0)
    det = OnlineSlipDetector(noise=SensorNoise().scaled(noise_factor))
    for load in (ramp, np.zeros(N), np.full(N, 4.0)):
        det.reset()
        w = noisy_wrench({"fy": load}, N, noise_factor=noise_factor, seed=seed)
        assert not det.run(w).any()


def test_stick_slip_twice(seed):
    w = noisy_wrench({"fy": 0.6 * _load(True), "fz": 0.8 * _load(True)}, N, seed=seed)
    det = OnlineSlipDetector()
    flags = det.run(w)
    assert det.n_events == 2
    assert abs(det.onset_indices[0] - I_PEAK) <= 2
    assert abs(det.onset_indices[1] - round(2.3 * 650)) <= 3
    assert not flags[round(2.2 * 650)]  # sticking again before the second peak


def test_torque_channel(seed):
    p = slip_profile(T, t_start_s=0.5, t_peak_s=1.5, peak=0.08, kinetic=0.06)
    det = OnlineSlipDetector("tau_n")
    flags = det.run(noisy_wrench({"tx": -p}, N, seed=seed))
    assert det.n_events == 1 and I_PEAK < int(np.argmax(flags)) <= I_PEAK + 4
    assert det.level == pytest.approx(0.06, abs=0.005)


def test_bad_settings():
    with pytest.raises(ValueError, match="signal"):
        OnlineSlipDetector("f_n")
    with pytest.raises(ValueError, match="drop_sigma"):
        OnlineSlipDetector(drop_sigma=-1.0)
    with pytest.raises(ValueError, match="sample must be finite"):
        OnlineSlipDetector().update([0, np.nan, 0, 0, 0, 0])
