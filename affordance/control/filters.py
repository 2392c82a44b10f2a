"""Discrete first-order filters used by the grip controllers.

Two continuous filters are discretized here, both as one-pole, one-zero
difference equations on plain floats (no numpy in the step):

Low-pass ``1 / (tau s + 1)`` ([Bogaard] Sec. III-H input filter, tau = 0.02 s)
    Exact zero-order-hold (step-invariant) discretization
    ``y_k = a y_{k-1} + (1 - a) x_k`` with ``a = exp(-dt / tau)``: with a
    constant input the samples lie exactly on ``1 - exp(-t / tau)``.  The
    current sample enters directly (no one-step delay).

Lead/lag ``(s + z) / (s + p)`` ([Costanzo] Sec. IV: ``C_d = (s + 5.3)/(s + 1.5)``)
    Bilinear (Tustin) transform with frequency pre-warping,
    ``s <- K (1 - q^-1) / (1 + q^-1)``, ``K = w0 / tan(w0 dt / 2)``
    (``K = 2 / dt`` without pre-warping).  Tustin keeps the DC gain ``z / p``
    exactly, maps the stable pole into the unit disk for every ``dt`` and
    matches the continuous response exactly at ``w0``; the default ``w0`` is the
    geometric mean ``sqrt(z p)`` of the corner frequencies, where the lag
    network's phase is largest.  At 650 Hz the warping is tiny (w0 dt ~ 4e-3),
    so pre-warping is cheap insurance rather than a necessity.
"""

from __future__ import annotations

import math

import numpy as np

from affordance._validation import as_nonnegative, as_positive

__all__ = [
    "FirstOrderLowPass",
    "LeadLag",
    "lead_lag_tustin",
    "lowpass_zoh_pole",
]


def lowpass_zoh_pole(dt_s, time_constant_s) -> np.ndarray:
    """Pole ``a = exp(-dt / tau)`` of the ZOH-discretized low-pass ``1/(tau s + 1)``.

    ``tau = 0`` gives ``a = 0`` (no filtering).  Vectorized.

    >>> round(float(lowpass_zoh_pole(1 / 650, 0.02)), 6)  # [Bogaard] Sec. III-H at 650 Hz
    0.925961
    >>> float(lowpass_zoh_pole(1 / 650, 0.0))
    0.0
    """
    dt = as_positive("dt_s", dt_s)
    tau = as_nonnegative("time_constant_s", time_constant_s)
    with np.errstate(divide="ignore"):
        return np.where(tau > 0, np.exp(-dt / np.where(tau > 0, tau, 1.0)), 0.0)


def lead_lag_tustin(
    zero_rad_s: float, pole_rad_s: float, dt_s: float, prewarp_rad_s: float | None = None
) -> tuple[float, float, float]:
    """Tustin coefficients ``(b0, b1, a1)`` of ``(s + z)/(s + p)``.

    The difference equation is ``y_k = b0 x_k + b1 x_{k-1} - a1 y_{k-1}`` with
    ``b0 = (K + z)/(K + p)``, ``b1 = (z - K)/(K + p)``, ``a1 = (p - K)/(K + p)``
    and ``K = w0 / tan(w0 dt / 2)`` (or ``2/dt`` when ``prewarp_rad_s`` is None).

    Parameters
    ----------
    zero_rad_s, pole_rad_s : float
        Corner frequencies ``z, p`` > 0 in rad/s ([Costanzo]: 5.3 and 1.5).
    dt_s : float
        Sample period > 0, s.
    prewarp_rad_s : float or None
        Pre-warping frequency ``w0`` in (0, pi/dt) rad/s.

    >>> b0, b1, a1 = lead_lag_tustin(5.3, 1.5, 1 / 650)
    >>> round((b0 + b1) / (1 + a1), 12)  # DC gain z/p ([Costanzo] C_d)
    3.533333333333
    """
    z = float(as_positive("zero_rad_s", zero_rad_s))
    p = float(as_positive("pole_rad_s", pole_rad_s))
    dt = float(as_positive("dt_s", dt_s))
    if prewarp_rad_s is None:
        k = 2.0 / dt
    else:
        w0 = float(as_positive("prewarp_rad_s", prewarp_rad_s))
        if w0 * dt >= math.pi:
            raise ValueError(f"prewarp_rad_s must be below pi/dt = {math.pi / dt!r}, got {w0!r}")
        k = w0 / math.tan(0.5 * w0 * dt)
    den = k + p
    return (k + z) / den, (z - k) / den, (p - k) / den


class FirstOrderLowPass:
    """Stateful ZOH low-pass ``y_k = a y_{k-1} + (1 - a) x_k``.

    The first sample after :meth:`reset` initializes the state (no start-up
    transient from an arbitrary initial value).

    >>> f = FirstOrderLowPass(0.02)
    >>> f.step(1.0, 1 / 650), round(f.step(0.0, 1 / 650), 6)
    (1.0, 0.925961)
    """

    __slots__ = ("_a", "_dt", "primed", "time_constant_s", "y")

    def __init__(self, time_constant_s: float) -> None:
        self.time_constant_s = float(as_nonnegative("time_constant_s", time_constant_s))
        self._dt = math.nan
        self._a = 0.0
        self.reset()

    def reset(self) -> None:
        self.y = 0.0
        self.primed = False

    def step(self, x: float, dt_s: float) -> float:
        if dt_s != self._dt:
            self._a = float(lowpass_zoh_pole(dt_s, self.time_constant_s))
            self._dt = dt_s
        if self.primed:
            self.y = self._a * self.y + (1.0 - self._a) * x
        else:
            self.y = x
            self.primed = True
        return self.y


class LeadLag:
    """Stateful Tustin-discretized ``(s + z)/(s + p)`` starting from rest.

    ``prewarp_rad_s`` None: plain Tustin (``K = 2/dt``).

    >>> c = LeadLag(5.3, 1.5, prewarp_rad_s=(5.3 * 1.5) ** 0.5)
    >>> ys = [c.step(1.0, 1 / 650) for _ in range(20000)]
    >>> round(ys[0], 6), round(ys[-1], 6)  # high-frequency gain ~1, DC gain 5.3/1.5
    (1.00292, 3.533333)
    """

    __slots__ = ("_a1", "_b0", "_b1", "_dt", "pole_rad_s", "prewarp_rad_s", "x1", "y", "zero_rad_s")

    def __init__(
        self, zero_rad_s: float, pole_rad_s: float, prewarp_rad_s: float | None = None
    ) -> None:
        self.zero_rad_s = float(as_positive("zero_rad_s", zero_rad_s))
        self.pole_rad_s = float(as_positive("pole_rad_s", pole_rad_s))
        self.prewarp_rad_s = prewarp_rad_s
        self._dt = math.nan
        self._b0 = self._b1 = self._a1 = 0.0
        self.reset()

    def reset(self) -> None:
        self.x1 = 0.0
        self.y = 0.0

    def coefficients(self, dt_s: float) -> tuple[float, float, float]:
        """``(b0, b1, a1)`` for the sample period ``dt_s``."""
        return lead_lag_tustin(self.zero_rad_s, self.pole_rad_s, dt_s, self.prewarp_rad_s)

    def step(self, x: float, dt_s: float) -> float:
        if dt_s != self._dt:
            self._b0, self._b1, self._a1 = self.coefficients(dt_s)
            self._dt = dt_s
        self.y = self._b0 * x + self._b1 * self.x1 - self._a1 * self.y
        self.x1 = x
        return self.y
