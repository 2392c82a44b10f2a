"""Kalman filter / RTS smoother: filterpy equivalence, closed-form responses, validation."""

from __future__ import annotations

import numpy as np
import pytest

from affordance.signals.kalman import SAMPLE_RATE_HZ, SensorNoise, WrenchKalman, cv_model

FS = SAMPLE_RATE_HZ


def _t(n: int) -> np.ndarray:
    return np.arange(n) / FS


def _wrench(rng: np.random.Generator, n: int, noise_factor: float = 1.0) -> np.ndarray:
    """Ramps, a drop and a sine on different channels plus sensor noise."""
    t = _t(n)
    w = np.zeros((n, 6))
    w[:, 0] = 0.5
    w[:, 1] = np.where(t < 1.0, 8.0 * t, 6.0)
    w[:, 2] = 0.3 * np.sin(2 * np.pi * 3.0 * t)
    w[:, 3] = np.where(t < 1.2, 0.05 * t, 0.04)
    w[:, 5] = -0.01
    return w + noise_factor * rng.standard_normal((n, 6)) * SensorNoise().channel_std()


@pytest.mark.parametrize("smooth", [False, True])
@pytest.mark.parametrize("cutoff_hz", [5.0, 20.0, 60.0])
def test_numpy_equals_filterpy(rng, smooth, cutoff_hz):
    n = 800
    t, w = _t(n), _wrench(rng, n)
    a = WrenchKalman(cutoff_hz=cutoff_hz)
    b = WrenchKalman(cutoff_hz=cutoff_hz, backend="filterpy")
    ra = a.smooth(t, w) if smooth else a.filter(t, w)
    rb = b.smooth(t, w) if smooth else b.filter(t, w)
    np.testing.assert_allclose(ra.value, rb.value, rtol=0, atol=1e-9)
    np.testing.assert_allclose(ra.rate, rb.rate, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(ra.value_std, rb.value_std, rtol=1e-9, atol=0)
    assert ra.smoothed is smooth


def test_stream_equals_batch_filter(rng):
    n = 800
    t, w = _t(n), _wrench(rng, n)
    kf = WrenchKalman()
    batch = kf.filter(t, w)
    stream = kf.stream()
    values = np.array([stream.update(row)[0].copy() for row in w])
    np.testing.assert_allclose(values, batch.value, atol=1e-12)
    np.testing.assert_allclose(stream.value_std, batch.value_std[-1], rtol=1e-12)
    stream.reset()
    assert stream.n == 0 and stream.value is None


@pytest.mark.parametrize("smooth", [False, True])
def test_ramp_is_tracked_without_lag(smooth):
    """Constant-velocity model: a ramp is a noise-free trajectory of the model."""
    n = 1300
    t = _t(n)
    w = np.outer(t, [1.0, -2.0, 3.0, 0.01, -0.02, 0.03]) + np.array([0, 1, 0, 0, 0.1, 0])
    kf = WrenchKalman()
    res = kf.smooth(t, w) if smooth else kf.filter(t, w)
    np.testing.assert_allclose(res.value[200:], w[200:], atol=1e-8)
    np.testing.assert_allclose(
        res.rate[200:], np.tile([1.0, -2, 3, 0.01, -0.02, 0.03], (n - 200, 1))
    )


def test_mean_independent_of_noise_level_std_scales(rng):
    n = 900
    t, w = _t(n), _wrench(rng, n)
    a = WrenchKalman(SensorNoise()).smooth(t, w)
    b = WrenchKalman(SensorNoise().scaled(10.0)).smooth(t, w)
    np.testing.assert_allclose(a.value, b.value, atol=1e-12)
    np.testing.assert_allclose(b.value_std, 10.0 * a.value_std, rtol=1e-12)


@pytest.mark.parametrize(("f_over_fc", "expected"), [(0.25, 1 / (1 + 0.25**4)), (1.0, 0.5)])
def test_smoother_is_wiener_smoother(f_over_fc, expected):
    """Steady state H(f) = 1 / (1 + (f/f_c)^4): amplitude of a sine through the smoother."""
    n = 6500
    t = _t(n)
    fc = 20.0
    w = np.zeros((n, 6))
    w[:, 1] = np.sin(2 * np.pi * f_over_fc * fc * t)
    y = WrenchKalman(cutoff_hz=fc).smooth(t, w).value[1000:-1000, 1]
    gain = np.sqrt(np.mean(y**2) / np.mean(w[1000:-1000, 1] ** 2))
    assert gain == pytest.approx(expected, rel=0.01)


def test_noise_gain_closed_form():
    """Variance reduction = (f_s/2) / (0.833 f_c): 19.5x for f_c = 20 Hz at 650 Hz."""
    kf = WrenchKalman(cutoff_hz=20.0)
    closed = (FS / 2) / (3 * np.pi / (8 * np.sqrt(2)) * 20.0)
    assert closed == pytest.approx(19.5, abs=0.05)
    assert 1 / kf.noise_gain() == pytest.approx(closed, rel=0.01)
    assert 1 / kf.noise_gain(smooth=False) == pytest.approx(5.34, abs=0.05)


def test_smoother_reduces_noise_variance_on_constant_signal(rng):
    """Stated factor: ~19.5x (smoother) and ~5.3x (causal filter), f_c = 20 Hz."""
    n = 39000  # 60 s
    t = _t(n)
    std = SensorNoise().channel_std()
    w = np.array([1.0, -2.0, 0.0, 0.1, 0.0, -0.1]) + rng.standard_normal((n, 6)) * std
    kf = WrenchKalman()
    for smooth, factor in ((True, 19.5), (False, 5.34)):
        est = kf.smooth(t, w).value if smooth else kf.filter(t, w).value
        resid = (est[500:-500] - w.mean(axis=0)) / std
        raw = (w[500:-500] - w.mean(axis=0)) / std
        measured = raw.var() / resid.var()
        assert measured == pytest.approx(1 / kf.noise_gain(smooth=smooth), rel=0.1)
        assert measured == pytest.approx(factor, rel=0.1)


def test_reported_std_matches_steady_state_covariance():
    """The smoother's posterior std is below the filter's, which is below the sensor's."""
    n = 2000
    t, w = _t(n), np.zeros((n, 6))
    f = WrenchKalman().filter(t, w).value_std[1000]
    s = WrenchKalman().smooth(t, w).value_std[1000]
    std = SensorNoise().channel_std()
    assert np.all(s < f) and np.all(f < std)


def test_cv_model_matrices():
    F, Q, P0 = cv_model(0.01, 10.0)
    q = 0.01 * (2 * np.pi * 10.0) ** 4
    np.testing.assert_allclose(F, [[1, 0.01], [0, 1]])
    np.testing.assert_allclose(Q, q * np.array([[1e-6 / 3, 5e-5], [5e-5, 0.01]]))
    assert P0[0, 0] == 1.0 and np.allclose(Q, Q.T)


@pytest.mark.parametrize(
    ("t", "w", "match"),
    [
        (np.array([0.0, 0.1, 0.3]), np.zeros((3, 6)), "uniformly sampled"),
        (np.arange(3) / FS, np.zeros((3, 5)), r"shape \(n, 6\)"),
        (np.arange(4) / FS, np.zeros((3, 6)), "3 samples"),
        (np.arange(3) / FS, np.array([[0, 0, np.nan, 0, 0, 0]] * 3), "wrench must be finite"),
        (np.array([0.0]), np.zeros((1, 6)), "at least 2"),
    ],
)
def test_bad_inputs_raise(t, w, match):
    with pytest.raises(ValueError, match=match):
        WrenchKalman().smooth(t, w)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [({"cutoff_hz": 0.0}, "cutoff_hz"), ({"backend": "scipy"}, "backend")],
)
def test_bad_settings_raise(kwargs, match):
    with pytest.raises(ValueError, match=match):
        WrenchKalman(**kwargs)
    with pytest.raises(ValueError, match="force_std_N"):
        SensorNoise(force_std_N=-1.0)


def test_result_to_pandas(rng):
    n = 100
    res = WrenchKalman().filter(_t(n), _wrench(rng, n))
    df = res.to_pandas()
    assert list(df.columns[:7]) == ["t", "fx", "fy", "fz", "tx", "ty", "tz"]
    assert df.shape == (n, 19)
    np.testing.assert_array_equal(df["fy_rate"].to_numpy(), res.rate[:, 1])
