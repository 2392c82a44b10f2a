"""Synthetic slip signals with a known answer (for tests, benchmarks and examples).

The shape is [Vina] Fig. 3: zero until ``t_start_s``, a linear ramp to ``peak`` at
``t_peak_s`` (static friction, Eq. 2), then an exponential drop with time constant
``drop_tau_s`` to the ``kinetic`` plateau.  ``kinetic = peak`` gives a knee (a ramp
that stops rising); ``t_peak_s`` beyond the record gives a ramp without slip.
"""

from __future__ import annotations

import numpy as np

from affordance._validation import as_finite, as_nonnegative, as_positive
from affordance.signals.kalman import SAMPLE_RATE_HZ, SensorNoise

__all__ = ["noisy_wrench", "slip_profile", "time_vector"]


def time_vector(duration_s: float, sample_rate_hz: float = SAMPLE_RATE_HZ) -> np.ndarray:
    """``t_k = k / f_s`` for ``k = 0 .. round(duration f_s) - 1``.

    >>> time_vector(0.01)
    array([0.        , 0.00153846, 0.00307692, 0.00461538, 0.00615385,
           0.00769231])
    """
    n = round(float(as_positive("duration_s", duration_s)) * sample_rate_hz)
    return np.arange(n) / float(as_positive("sample_rate_hz", sample_rate_hz))


def slip_profile(
    t,
    *,
    t_start_s: float,
    t_peak_s: float,
    peak: float,
    kinetic: float,
    drop_tau_s: float = 0.01,
) -> np.ndarray:
    """Ramp-peak-drop profile of [Vina] Fig. 3 (noise-free).

    >>> p = slip_profile(np.array([0.0, 1.0, 2.0, 100.0]), t_start_s=0.0, t_peak_s=2.0,
    ...                  peak=8.0, kinetic=6.0)
    >>> p.round(6).tolist()
    [0.0, 4.0, 8.0, 6.0]
    """
    t = as_finite("t", t)
    t0 = float(as_finite("t_start_s", t_start_s))
    tp = float(as_finite("t_peak_s", t_peak_s))
    if tp <= t0:
        raise ValueError(f"t_peak_s must be > t_start_s, got {tp!r} <= {t0!r}")
    peak = float(as_finite("peak", peak))
    kinetic = float(as_finite("kinetic", kinetic))
    tau = float(as_positive("drop_tau_s", drop_tau_s))
    ramp = peak * np.clip((t - t0) / (tp - t0), 0.0, None)
    after = kinetic + (peak - kinetic) * np.exp(-np.clip(t - tp, 0.0, None) / tau)
    return np.where(t <= tp, ramp, after)


def noisy_wrench(
    profiles: dict[str, np.ndarray],
    n: int,
    *,
    noise: SensorNoise | None = None,
    noise_factor: float = 1.0,
    seed: int = 0,
) -> np.ndarray:
    """``(n, 6)`` wrench from per-channel profiles (``{"fy": ..., "tx": ...}``) plus
    seeded white noise at ``noise_factor`` times the sensor level.

    >>> w = noisy_wrench({"fy": np.ones(3)}, 3, noise_factor=0.0)
    >>> w[:, 1].tolist(), w.shape
    ([1.0, 1.0, 1.0], (3, 6))
    """
    noise = SensorNoise() if noise is None else noise
    factor = float(as_nonnegative("noise_factor", noise_factor))
    names = ("fx", "fy", "fz", "tx", "ty", "tz")
    w = np.zeros((int(n), 6))
    for name, prof in profiles.items():
        if name not in names:
            raise ValueError(f"profile name must be one of {names}, got {name!r}")
        w[:, names.index(name)] = as_finite(name, prof)
    rng = np.random.default_rng(seed)
    return w + factor * rng.standard_normal((int(n), 6)) * noise.channel_std()
