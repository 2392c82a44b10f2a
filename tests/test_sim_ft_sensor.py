"""Wrist F/T sensor: sampling at exactly 650 Hz, noise model, taring, and the sign at the wrist."""

from __future__ import annotations

import numpy as np
import pytest

from affordance.sim.ft_sensor import FTSensorNoise, Tare

RATE = 650.0


def _run_sensor(source_values, t_final, *, noise, seed=0, ramp=False):
    """Feed a standalone WristFTSensor with a constant (or ramp a + b t) wrench and log it."""
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput, TrajectorySource
    from pydrake.trajectories import PiecewisePolynomial

    from affordance.sim.ft_sensor import WristFTSensor

    builder = DiagramBuilder()
    if ramp:
        a, b = np.asarray(source_values[0]), np.asarray(source_values[1])
        traj = PiecewisePolynomial.FirstOrderHold(
            [0.0, t_final + 1.0], np.stack([a, a + b * (t_final + 1.0)], axis=1)
        )
        src = builder.AddSystem(TrajectorySource(traj))
    else:
        src = builder.AddSystem(ConstantVectorSource(np.asarray(source_values, dtype=float)))
    sensor = builder.AddSystem(WristFTSensor(rate_hz=RATE, noise=noise, seed=seed))
    builder.Connect(src.get_output_port(), sensor.get_input_port())
    logs = [
        LogVectorOutput(sensor.GetOutputPort(name), builder, 1.0 / RATE)
        for name in ("wrench_S", "wrench_S_true")
    ]
    diagram = builder.Build()
    sim = Simulator(diagram)
    sim.AdvanceTo(t_final)
    ctx = sim.get_context()
    return (
        logs[0].FindLog(ctx).sample_times(),
        logs[0].FindLog(ctx).data().T,
        logs[1].FindLog(ctx).data().T,
    )


# --- pure numpy ---------------------------------------------------------------------------


def test_noise_draws_are_a_pure_function_of_seed_and_index(seed):
    noise = FTSensorNoise()
    a = [noise.sample_noise(seed, k)[0] for k in (0, 1, 4095, 4096, 10_000)]
    b = [noise.sample_noise(seed, k)[0] for k in (10_000, 4096, 4095, 1, 0)][::-1]
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    assert not np.array_equal(noise.sample_noise(seed, 3)[0], noise.sample_noise(seed + 1, 3)[0])
    assert not np.array_equal(noise.sample_noise(seed, 3)[0], noise.sample_noise(seed, 4)[0])


def test_default_noise_is_mini45_level():
    n = FTSensorNoise()
    np.testing.assert_allclose(n.step, [1 / 16] * 3 + [1 / 752] * 3)
    np.testing.assert_allclose(n.std, [0.03] * 3 + [0.0005] * 3)
    assert not n.drift.any()
    assert not FTSensorNoise.noiseless().std.any()
    with pytest.raises(ValueError, match="force_std_N"):
        FTSensorNoise(force_std_N=-0.1)


def test_apply_quantizes_to_the_step():
    n = FTSensorNoise(0.0, 0.0, 0.5, 0.25)
    out = n.apply(np.array([0.26, -0.24, 1.1, 0.13, -0.12, 0.3]), np.zeros(6), np.zeros(6))
    np.testing.assert_array_equal(out, [0.5, -0.0, 1.0, 0.25, -0.0, 0.25])


def test_tare_subtracts_the_window_mean(rng):
    t = np.arange(1000) / RATE
    w = rng.normal(size=(1000, 6)) * 0.01 + np.array([1, 2, 3, 0.1, 0.2, 0.3])
    w[t >= 0.5] += np.array([0, 0, -0.981, 0, 0, 0])  # grasp a 100 g mass at 0.5 s
    tare = Tare(0.1, 0.4).fit(t, w)
    assert tare.n_samples_ == int(np.sum((t >= 0.1) & (t < 0.4)))
    np.testing.assert_allclose(tare.offset_, w[(t >= 0.1) & (t < 0.4)].mean(axis=0))
    tared = tare.transform(w)
    assert tared[t >= 0.6, 2].mean() == pytest.approx(-0.981, abs=0.003)
    with pytest.raises(ValueError, match="no samples"):
        Tare(5.0, 6.0).fit(t, w)
    with pytest.raises(ValueError, match="not fitted"):
        Tare(0.0, 1.0).transform(w)
    with pytest.raises(ValueError, match="end_s"):
        Tare(1.0, 1.0)


# --- Drake: sampling and noise statistics --------------------------------------------------


@pytest.mark.drake
def test_samples_exactly_at_650_hz_with_the_value_at_the_sample_instant():
    """Sample k is logged at t_k = k/650 and holds the input AT t_k (zero-order hold)."""
    a = np.array([1.0, -2.0, 3.0, 0.1, -0.2, 0.3])
    b = np.array([0.5, 1.0, -1.5, 0.01, 0.02, -0.03])
    t, meas, true = _run_sensor((a, b), 0.5, noise=FTSensorNoise.noiseless(), ramp=True)
    k = np.arange(t.size)
    np.testing.assert_array_equal(t, k * (1.0 / RATE))
    np.testing.assert_allclose(t, k / RATE, rtol=0, atol=1e-15)
    assert t.size == int(0.5 * RATE) + 1
    np.testing.assert_allclose(true, a + np.outer(t, b), rtol=0, atol=1e-12)
    np.testing.assert_array_equal(meas, true)


@pytest.mark.drake
def test_white_noise_statistics_and_seeding(seed):
    w0 = np.array([1.0, -2.0, 5.0, 0.1, 0.0, -0.05])
    noise = FTSensorNoise(force_step_N=0.0, torque_step_Nm=0.0)  # white noise alone
    _, meas, true = _run_sensor(w0, 6.0, noise=noise, seed=seed)
    e = meas - w0
    n = e.shape[0]
    np.testing.assert_array_equal(true, np.tile(w0, (n, 1)))
    np.testing.assert_allclose(e.std(axis=0), noise.std, rtol=0.05)
    assert np.all(np.abs(e.mean(axis=0)) < 4 * noise.std / np.sqrt(n))
    # axes independent
    c = np.corrcoef(e.T)
    assert np.abs(c[~np.eye(6, dtype=bool)]).max() < 5 / np.sqrt(n)
    # seeded: same seed -> identical; other seed -> different
    _, again, _ = _run_sensor(w0, 6.0, noise=noise, seed=seed)
    _, other, _ = _run_sensor(w0, 6.0, noise=noise, seed=seed + 1)
    np.testing.assert_array_equal(meas, again)
    assert not np.array_equal(meas, other)


@pytest.mark.drake
def test_quantization_with_noise_is_on_the_grid_and_unbiased(seed):
    w0 = np.array([1.01, -2.02, 5.0, 0.1, 0.0, -0.05])
    noise = FTSensorNoise()  # Mini45 default: noise + 1/16 N and 1/752 N m counts
    _, meas, _ = _run_sensor(w0, 4.0, noise=noise, seed=seed)
    counts = meas / noise.step
    np.testing.assert_allclose(counts, np.round(counts), rtol=0, atol=1e-9)
    # noise of about half a count dithers the quantizer: the mean is within a tenth of a count
    assert np.all(np.abs(meas.mean(axis=0) - w0) < noise.step / 10)


@pytest.mark.drake
def test_bias_random_walk_increments(seed):
    drift = FTSensorNoise(0.0, 0.0, 0.0, 0.0, 0.2, 0.004)
    w0 = np.zeros(6)
    _, meas, _ = _run_sensor(w0, 8.0, noise=drift, seed=seed)
    assert np.array_equal(meas[0], w0)  # b_0 = 0
    inc = np.diff(meas, axis=0)
    np.testing.assert_allclose(inc.std(axis=0), drift.drift / np.sqrt(RATE), rtol=0.05)


@pytest.mark.drake
def test_tare_system_subtracts_the_window_mean_online():
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import LogVectorOutput, TrajectorySource
    from pydrake.trajectories import PiecewisePolynomial

    from affordance.sim.ft_sensor import TareSystem

    w1 = np.array([1.0, 2.0, 3.0, 0.1, 0.2, 0.3])
    w2 = w1 + np.array([0.0, 0.0, -0.981, 0.0, 0.0, 0.0])
    traj = PiecewisePolynomial.ZeroOrderHold([0.0, 0.2, 1.0], np.stack([w1, w2, w2], axis=1))
    builder = DiagramBuilder()
    src = builder.AddSystem(TrajectorySource(traj))
    tare = builder.AddSystem(TareSystem(0.05, 0.15, rate_hz=RATE))
    builder.Connect(src.get_output_port(), tare.get_input_port())
    log = LogVectorOutput(tare.get_output_port(), builder, 1.0 / RATE)
    sim = Simulator(builder.Build())
    sim.AdvanceTo(0.4)
    data = log.FindLog(sim.get_context())
    t, out = data.sample_times(), data.data().T
    np.testing.assert_allclose(out[t < 0.05], np.tile(w1, ((t < 0.05).sum(), 1)))  # untared yet
    np.testing.assert_allclose(out[(t > 0.16) & (t < 0.19)], 0.0, atol=1e-12)
    np.testing.assert_allclose(out[t > 0.21], np.tile(w2 - w1, ((t > 0.21).sum(), 1)), atol=1e-12)
