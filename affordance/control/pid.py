"""PID grip-force controller with a dead zone: the baseline ([USDConvNet] Sec. 3.3).

[USDConvNet] (50 Hz loop) computes, per sample ``i``::

    e_r(i) = f_target(i) - f_measured(i)
    e(i)   = 0.01 e_r(i)  if |e_r(i)| < thr (150 mN)  else  e_r(i)        (dead zone)
    u(i)   = Kp e(i) + Ki sum e(i) + Kd [e(i) - e(i-1)],  Kp 0.4, Ki 0.04, Kd 0.5

Inside the dead zone [USDConvNet] scales the error by 0.01 rather than zeroing
it; ``dead_zone_gain`` (default 0.01) reproduces that, ``dead_zone_gain = 0``
zeroes it.  The integrator accumulates the dead-zoned error, so inside the
zone it creeps at 1 % of the rate (``dead_zone_gain = 0``: it holds exactly).

Our discrete form (any rate, gains in SI)
    The per-sample gains at 50 Hz are converted to rate-independent ones:
    ``Ki = 0.04 * 50 = 2.0 1/s`` (sum -> integral ``sum e dt``) and
    ``Kd = 0.5 / 50 = 0.01 s`` (difference -> derivative).  [USDConvNet]'s ``u`` is
    a finger flexion (0..4095) of a position-controlled hand; here ``u`` is a
    grip-force command in N, so the gains are N per N and the threshold is
    0.150 N (assumption: flexion ~ force in contact, unit scale).  The
    derivative acts on the measurement (no kick on target steps) through a
    first-order filter with ``tau_d = 0.02 s`` ([USDConvNet]'s sample period),
    ``d(k) = a d(k-1) + (1 - a) (y(k) - y(k-1)) / dt``, ``a = exp(-dt/tau_d)``::

        I(k) = I(k-1) + e(k) dt             (frozen when saturated and pushing out)
        F(k) = clamp([f_target] + Kp e(k) + Ki I(k) - Kd d(k), F_min, F_max)

    ``feedforward=True`` adds the target itself (the PID then only trims the
    low-level force loop's error); the default (False) is [USDConvNet]'s absolute
    form, in which the integrator carries the steady command.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from affordance._validation import as_in_range, as_nonnegative
from affordance.control.base import GripController
from affordance.control.filters import lowpass_zoh_pole

__all__ = ["DeadZonePIDConfig", "DeadZonePIDController"]


@dataclass(frozen=True)
class DeadZonePIDConfig:
    """Gains of :class:`DeadZonePIDController` ([USDConvNet] Sec. 3.3, rescaled from 50 Hz).

    Attributes
    ----------
    kp : float
        Proportional gain, N/N (0.4).
    ki_per_s : float
        Integral gain, N/(N s) (0.04 per sample at 50 Hz = 2.0).
    kd_s : float
        Derivative gain on the measurement, N s/N (0.5 per sample at 50 Hz = 0.01).
    threshold_N : float
        Dead-zone threshold on |e_r|, N (0.150).
    dead_zone_gain : float
        Error scale inside the dead zone ([USDConvNet]: 0.01; 0 zeroes the error).
    derivative_time_constant_s : float
        Derivative filter time constant, s (0.02; 0: raw difference).
    feedforward : bool
        Add the target to the PID output.
    initial_force_N, min_force_N, max_force_N : float
        Start command and limits, N.
    """

    kp: float = 0.4
    ki_per_s: float = 0.04 * 50.0
    kd_s: float = 0.5 / 50.0
    threshold_N: float = 0.150
    dead_zone_gain: float = 0.01
    derivative_time_constant_s: float = 0.02
    feedforward: bool = False
    initial_force_N: float = 0.0
    min_force_N: float = 0.0
    max_force_N: float = 80.0

    def __post_init__(self) -> None:
        for name in ("kp", "ki_per_s", "kd_s", "threshold_N", "derivative_time_constant_s"):
            as_nonnegative(name, getattr(self, name))
        as_in_range("dead_zone_gain", self.dead_zone_gain, 0.0, 1.0)
        as_nonnegative("min_force_N", self.min_force_N)
        as_in_range("max_force_N", self.max_force_N, self.min_force_N, math.inf)
        as_in_range("initial_force_N", self.initial_force_N, self.min_force_N, self.max_force_N)

    @classmethod
    def from_per_sample(
        cls, kp: float = 0.4, ki: float = 0.04, kd: float = 0.5, rate_hz: float = 50.0, **kwargs
    ) -> DeadZonePIDConfig:
        """Config from per-sample gains at ``rate_hz`` ([USDConvNet]: 0.4, 0.04, 0.5 at 50 Hz).

        >>> c = DeadZonePIDConfig.from_per_sample()
        >>> c.kp, c.ki_per_s, c.kd_s
        (0.4, 2.0, 0.01)
        """
        return cls(kp=kp, ki_per_s=ki * rate_hz, kd_s=kd / rate_hz, **kwargs)


class DeadZonePIDController(GripController):
    """Grip-force PID with [USDConvNet]'s dead zone and conditional integration.

    ``step(target_N, measured_N, dt_s)`` returns the grip-force command in N.

    >>> pid = DeadZonePIDController()
    >>> round(pid.step(5.0, 0.0, 0.01), 6)  # 0.4*5 + 2.0*5*0.01 (no derivative yet)
    2.1
    """

    _STATE = ("integral_Ns", "y_prev_N", "derivative_N_per_s", "primed")

    def __init__(self, config: DeadZonePIDConfig | None = None) -> None:
        self.config = DeadZonePIDConfig() if config is None else config
        self._dt = math.nan
        self._ad = 0.0
        self.reset()

    def reset(self, initial_force_N: float | None = None) -> None:
        c = self.config
        f0 = c.initial_force_N if initial_force_N is None else initial_force_N
        self._reset_common(min(max(f0, c.min_force_N), c.max_force_N))
        self.integral_Ns = 0.0
        self.y_prev_N = 0.0
        self.derivative_N_per_s = 0.0
        self.primed = False
        self.error_N = 0.0

    def dead_zone(self, error_N: float) -> float:
        """[USDConvNet]'s dead zone on the raw error."""
        c = self.config
        return error_N * c.dead_zone_gain if abs(error_N) < c.threshold_N else error_N

    def step(self, target_N: float, measured_N: float, dt_s: float) -> float:
        if dt_s != self._dt:
            self._ad = float(
                lowpass_zoh_pole(self._check_dt(dt_s), self.config.derivative_time_constant_s)
            )
            self._dt = dt_s
        if not (math.isfinite(target_N) and math.isfinite(measured_N)):
            return self._hold()
        c = self.config
        e = self.dead_zone(target_N - measured_N)
        if self.primed:
            a = self._ad
            d = a * self.derivative_N_per_s + (1.0 - a) * (measured_N - self.y_prev_N) / dt_s
        else:
            d = 0.0
        base = target_N if c.feedforward else 0.0
        i_new = self.integral_Ns
        u_held = base + c.kp * e + c.ki_per_s * i_new - c.kd_s * d
        if not ((u_held >= c.max_force_N and e > 0.0) or (u_held <= c.min_force_N and e < 0.0)):
            i_new += e * dt_s
        u = base + c.kp * e + c.ki_per_s * i_new - c.kd_s * d
        u = c.max_force_N if u > c.max_force_N else (c.min_force_N if u < c.min_force_N else u)
        self.integral_Ns = i_new
        self.y_prev_N = measured_N
        self.derivative_N_per_s = d
        self.primed = True
        self.error_N = e
        self.command_N = u
        self.fault = False
        return u
