"""Discrete filters of the grip controllers: ZOH low-pass and Tustin C_d ([Costanzo])."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal

from affordance.control.filters import (
    FirstOrderLowPass,
    LeadLag,
    lead_lag_tustin,
    lowpass_zoh_pole,
)
from affordance.control.sliding import sliding_alpha

DT = 1.0 / 650.0
Z, P = 5.3, 1.5  # [Costanzo] Sec. IV: C_d = (s + 5.3)/(s + 1.5)
W0 = math.sqrt(Z * P)


def _discrete_response(b0: float, b1: float, a1: float, w: float, dt: float) -> complex:
    zinv = np.exp(-1j * w * dt)
    return (b0 + b1 * zinv) / (1.0 + a1 * zinv)


@pytest.mark.parametrize("tau", [0.005, 0.02, 0.5])
def test_lowpass_step_samples_lie_on_the_exponential(tau: float) -> None:
    f = FirstOrderLowPass(tau)
    f.step(0.0, DT)  # prime at 0
    ys = np.array([f.step(1.0, DT) for _ in range(400)])
    t = DT * np.arange(1, 401)
    np.testing.assert_allclose(ys, 1.0 - np.exp(-t / tau), rtol=0, atol=1e-12)


def test_lowpass_zero_tau_passes_through_and_pole_vectorizes() -> None:
    f = FirstOrderLowPass(0.0)
    assert [f.step(x, DT) for x in (1.0, -2.0, 3.5)] == [1.0, -2.0, 3.5]
    np.testing.assert_allclose(lowpass_zoh_pole(DT, [0.0, 0.02]), [0.0, math.exp(-DT / 0.02)])
    with pytest.raises(ValueError, match="time_constant_s"):
        FirstOrderLowPass(-1.0)


@pytest.mark.parametrize("prewarp", [None, W0])
@pytest.mark.parametrize("dt", [1 / 500, DT, 1 / 50])
def test_cd_dc_gain_is_exactly_z_over_p(prewarp: float | None, dt: float) -> None:
    b0, b1, a1 = lead_lag_tustin(Z, P, dt, prewarp)
    assert (b0 + b1) / (1.0 + a1) == pytest.approx(Z / P, rel=1e-13)
    assert abs(a1) < 1.0  # stable pole


def test_cd_step_response_settles_at_dc_gain() -> None:
    c = LeadLag(Z, P, W0)
    ys = [c.step(1.0, DT) for _ in range(int(8.0 / DT))]
    assert ys[-1] == pytest.approx(Z / P, rel=1e-4)
    assert ys[0] == pytest.approx(1.0, abs=0.01)  # high-frequency gain of (s+z)/(s+p) is 1


@pytest.mark.parametrize(
    ("w", "tol"), [(0.1, 1e-6), (1.0, 1e-6), (W0, 1e-12), (10.0, 1e-4), (100.0, 2e-3)]
)
def test_cd_frequency_response_matches_continuous(w: float, tol: float) -> None:
    b0, b1, a1 = lead_lag_tustin(Z, P, DT, W0)
    h_cont = (1j * w + Z) / (1j * w + P)
    h_disc = _discrete_response(b0, b1, a1, w, DT)
    assert abs(h_disc - h_cont) / abs(h_cont) < tol


def test_cd_plain_tustin_matches_scipy_bilinear() -> None:
    bz, az = signal.bilinear([1.0, Z], [1.0, P], fs=1.0 / DT)
    b0, b1, a1 = lead_lag_tustin(Z, P, DT, None)
    np.testing.assert_allclose([b0, b1], bz / az[0], rtol=1e-12)
    np.testing.assert_allclose([1.0, a1], az / az[0], rtol=1e-12)


def test_prewarp_must_be_below_nyquist() -> None:
    with pytest.raises(ValueError, match="prewarp_rad_s"):
        lead_lag_tustin(Z, P, DT, math.pi / DT)


@pytest.mark.parametrize("rate_hz", [500.0, 650.0, 1000.0])
def test_sliding_alpha_keeps_the_time_constant(rate_hz: float) -> None:
    dt = 1.0 / rate_hz
    a = float(sliding_alpha(dt, 0.5))
    n = round(0.5 / dt)
    assert (1.0 - a) ** n == pytest.approx(math.exp(-n * dt / 0.5), rel=1e-12)
    if rate_hz == 500.0:
        assert a == pytest.approx(0.004, abs=1e-5)  # [Costanzo] Sec. IV
