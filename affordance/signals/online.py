"""Causal slip detector for control loops: a drop test with hysteresis.

The wrench (hand frame H) is filtered causally (:class:`~affordance.signals.kalman.KalmanStream`)
and the scalar load ``s`` (``f_t = hypot(f_y, f_z)`` or ``|t_x|``) is tracked as a
Schmitt trigger on its draw-down ([Vina] Fig. 3: at slip the friction load drops
from the static peak to the kinetic level):

* *sticking*: track the peak; declare slip when ``peak - s >= thr`` (and the peak rose
  ``>= min_rise_sigma sigma`` above the lowest level since the last state change);
* *slipping*: track the trough; declare sticking again when the load recovers
  ``s - trough >= max(thr, release_fraction * (peak - trough))`` (a new stick phase:
  the load builds up again; the filter's undershoot after a sharp drop recovers less);

with ``thr = max(drop_fraction * level, drop_sigma * sigma_filtered)``.  The two
thresholds in opposite directions are the hysteresis: noise alone cannot toggle the
state.  (A knee without a drop is not detected online; use
:func:`~affordance.signals.events.extract_force_slip` offline.)
"""

from __future__ import annotations

import math

import numpy as np

from affordance._validation import as_positive
from affordance.signals.kalman import SAMPLE_RATE_HZ, SensorNoise, WrenchKalman

__all__ = ["OnlineSlipDetector"]


class OnlineSlipDetector:
    """Sample-by-sample slip detector: ``update(sample) -> bool`` (True while slipping).

    Parameters
    ----------
    signal : {"f_t", "tau_n"}
        Watch the tangential force or the normal torque ``|t_x|``.
    noise, cutoff_hz, sample_rate_hz
        Sensor noise, causal filter bandwidth and sample rate.
    drop_fraction, drop_sigma, min_rise_sigma, release_fraction
        Thresholds (see the module docstring).

    Attributes
    ----------
    slipping : bool
    level : float
        Filtered ``s`` after the last sample.
    n_events : int
        Number of stick -> slip transitions so far.
    onset_indices : list[int]
        Sample index (0-based, counted since :meth:`reset`) of the peak of each event.

    Examples
    --------
    >>> det = OnlineSlipDetector()
    >>> load = list(np.linspace(0.0, 5.0, 300)) + [3.0] * 50     # ramp, then a 2 N drop
    >>> flags = [det.update([0.0, f, 0.0, 0.0, 0.0, 0.0]) for f in load]
    >>> any(flags[:300]), flags[-1], det.n_events
    (False, True, 1)
    """

    def __init__(
        self,
        signal: str = "f_t",
        *,
        noise: SensorNoise | None = None,
        cutoff_hz: float = 20.0,
        sample_rate_hz: float = SAMPLE_RATE_HZ,
        drop_fraction: float = 0.02,
        drop_sigma: float = 8.0,
        min_rise_sigma: float = 10.0,
        release_fraction: float = 0.5,
    ) -> None:
        if signal not in ("f_t", "tau_n"):
            raise ValueError(f"signal must be 'f_t' or 'tau_n', got {signal!r}")
        self.signal = signal
        self.noise = SensorNoise() if noise is None else noise
        self.cutoff_hz = float(as_positive("cutoff_hz", cutoff_hz))
        self.sample_rate_hz = float(as_positive("sample_rate_hz", sample_rate_hz))
        self.drop_fraction = float(as_positive("drop_fraction", drop_fraction))
        self.drop_sigma = float(as_positive("drop_sigma", drop_sigma))
        self.min_rise_sigma = float(as_positive("min_rise_sigma", min_rise_sigma))
        self.release_fraction = float(as_positive("release_fraction", release_fraction))
        kf = WrenchKalman(self.noise, self.cutoff_hz)
        dt = 1.0 / self.sample_rate_hz
        self._stream = kf.stream(dt)
        std = self.noise.force_std_N if signal == "f_t" else self.noise.torque_std_Nm
        self.sigma_filtered = float(std) * math.sqrt(kf.noise_gain(dt, smooth=False))
        self.reset()

    def reset(self) -> None:
        """Forget the history (start of a new episode)."""
        self._stream.reset()
        self.slipping = False
        self.level = math.nan
        self.n_events = 0
        self.onset_indices: list[int] = []
        self._n = 0
        self._peak = -math.inf
        self._peak_index = -1
        self._low = math.inf
        self._trough = math.inf

    def _threshold(self, ref: float) -> float:
        return max(self.drop_fraction * abs(ref), self.drop_sigma * self.sigma_filtered)

    def update(self, sample) -> bool:
        """Feed one ``[fx, fy, fz, tx, ty, tz]`` sample (frame H); return ``slipping``."""
        value, _ = self._stream.update(sample)
        s = math.hypot(value[1], value[2]) if self.signal == "f_t" else abs(float(value[3]))
        self.level = s
        i = self._n
        self._n += 1
        if not self.slipping:
            self._low = min(self._low, s)
            if s > self._peak:
                self._peak, self._peak_index = s, i
            rose = self._peak - self._low >= self.min_rise_sigma * self.sigma_filtered
            if rose and self._peak - s >= self._threshold(self._peak):
                self.slipping = True
                self.n_events += 1
                self.onset_indices.append(self._peak_index)
                self._trough = s
        else:
            self._trough = min(self._trough, s)
            need = max(
                self._threshold(self._trough), self.release_fraction * (self._peak - self._trough)
            )
            if s - self._trough >= need:
                self.slipping = False
                self._peak, self._peak_index, self._low = s, i, self._trough
        return self.slipping

    def run(self, wrench) -> np.ndarray:
        """Feed an ``(n, 6)`` array; return the ``(n,)`` boolean slipping flags."""
        w = np.asarray(wrench, dtype=float)
        return np.array([self.update(row) for row in w], dtype=bool)
