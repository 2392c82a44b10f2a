"""Benchmarks of affordance.signals (pytest-benchmark).

Run: ``.venv/bin/pytest benchmarks/bench_signals.py --benchmark-only --benchmark-group-by=group``

One episode: 10 s at 650 Hz (6500 samples), 6 channels, ATI Mini45-level noise, a
sliding ramp to an 8 N peak at 6 s with a drop to 6 N.  Goal: smoothing plus extraction
well under 0.5 s.  "cold" clears the cache of the covariance recursion (first episode
of a given length); "warm" reuses it (every further episode of that length).  The
filterpy backend is the reference (one ``KalmanFilter`` per channel).  Compare medians:
the project's machines are shared 2-core boxes, so means and maxima are noisy.
"""

from __future__ import annotations

import numpy as np
import pytest

from affordance.signals import (
    OnlineSlipDetector,
    WrenchKalman,
    extract_force_slip,
    extract_push_event,
    extract_torque_slip,
)
from affordance.signals import kalman as kalman_module
from affordance.signals.synthetic import noisy_wrench, slip_profile, time_vector

T = time_vector(10.0)
P = slip_profile(T, t_start_s=0.5, t_peak_s=6.0, peak=8.0, kinetic=6.0)
W = noisy_wrench({"fy": 0.6 * P, "fz": 0.8 * P, "tx": 0.01 * P}, T.size, seed=0)


def _cold():
    kalman_module._cached_covariances.cache_clear()
    return (), {}


@pytest.mark.benchmark(group="smoother 10 s x 6 ch")
def test_smooth_numpy_warm(benchmark):
    res = benchmark(WrenchKalman().smooth, T, W)
    assert res.value.shape == (T.size, 6)


@pytest.mark.benchmark(group="smoother 10 s x 6 ch")
def test_smooth_numpy_cold_cache(benchmark):
    def run():
        return WrenchKalman().smooth(T, W)

    benchmark.pedantic(run, setup=_cold, rounds=10)


@pytest.mark.benchmark(group="smoother 10 s x 6 ch")
def test_smooth_filterpy(benchmark):
    kf = WrenchKalman(backend="filterpy")
    res = benchmark.pedantic(kf.smooth, args=(T, W), rounds=3)
    assert res.value.shape == (T.size, 6)


@pytest.mark.benchmark(group="causal filter 10 s x 6 ch")
def test_filter_numpy(benchmark):
    benchmark(WrenchKalman().filter, T, W)


@pytest.mark.benchmark(group="causal filter 10 s x 6 ch")
def test_filter_filterpy(benchmark):
    benchmark.pedantic(WrenchKalman(backend="filterpy").filter, args=(T, W), rounds=3)


@pytest.mark.benchmark(group="extraction (smoothing included) 10 s")
@pytest.mark.parametrize(
    "fn", [extract_force_slip, extract_torque_slip, extract_push_event], ids=lambda f: f.__name__
)
def test_extract_warm(benchmark, fn):
    ev = benchmark(fn, T, W, act_start_s=0.5)
    assert ev.detected


@pytest.mark.benchmark(group="extraction (smoothing included) 10 s")
def test_extract_force_bend_aware_warm(benchmark):
    """The station's force extraction (``bend_gamma = 1``, EpisodeOptions.force_settings)."""
    from affordance.signals import SlipSettings

    ev = benchmark(extract_force_slip, T, W, act_start_s=0.5, settings=SlipSettings(bend_gamma=1.0))
    assert ev.detected and abs(ev.value - 8.0) < 0.04


@pytest.mark.benchmark(group="extraction (smoothing included) 10 s")
def test_extract_force_cold(benchmark):
    def run():
        return extract_force_slip(T, W, act_start_s=0.5)

    ev = benchmark.pedantic(run, setup=_cold, rounds=10)
    assert ev.detected and abs(ev.value - 8.0) < 0.04


@pytest.mark.benchmark(group="online detector, per sample")
def test_online_update(benchmark):
    det = OnlineSlipDetector()
    rows = iter(np.tile(W, (50, 1)))
    benchmark(lambda: det.update(next(rows)))
