"""Controlled sliding for gripper and object pivoting ([Costanzo] Sec. II-D, Eq. 15).

The grip is brought from its current value down to the smallest value that
still holds the object, ``f_t / mu``, through a first-order discrete filter::

    f_nCS(k+1) = (1 - alpha_CS) f_nCS(k) + alpha_CS f_t(k) / mu          (15)

[Costanzo] uses ``alpha_CS = 0.004`` at 500 Hz for a time constant of 0.5 s.
Rescaled to any rate with the same time constant ``T``::

    alpha_CS = 1 - exp(-dt / T)

which is the exact ZOH pole of ``1/(T s + 1)``: after ``n`` steps with a
constant load the remaining gap is ``(1 - alpha)^n = exp(-n dt / T)``, so the
filter reaches 63.2 % of the way after exactly ``T`` seconds at any rate
(500 Hz: 0.003992, the paper's 0.004; 650 Hz: 0.003072).  ``f_t`` is the
tangential load (the object's weight when it hangs), ``hypot(fy, fz)`` of the
hand-frame wrench.  ``step`` returns ``f_nCS(k+1)``, the value commanded for
the coming period.  :meth:`ControlledSlidingController.reset` takes the grip at
the moment the planner switches to this modality.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from affordance._validation import as_in_range, as_nonnegative, as_positive
from affordance.control.base import GripController

__all__ = ["ControlledSlidingConfig", "ControlledSlidingController", "sliding_alpha"]


def sliding_alpha(dt_s, time_constant_s=0.5) -> np.ndarray:
    """``alpha_CS = 1 - exp(-dt / T)`` of [Costanzo] Eq. 15 (vectorized).

    >>> np.round(sliding_alpha([1 / 500, 1 / 650], 0.5), 6)  # 500 Hz: the paper's 0.004
    array([0.003992, 0.003072])
    """
    dt = as_positive("dt_s", dt_s)
    t = as_positive("time_constant_s", time_constant_s)
    return -np.expm1(-dt / t)


@dataclass(frozen=True)
class ControlledSlidingConfig:
    """Settings of :class:`ControlledSlidingController`.

    Attributes
    ----------
    mu : float
        Friction coefficient of the grasp ([Costanzo] tasks: 0.7 box, 0.9 bottle).
    time_constant_s : float
        Filter time constant T, s ([Costanzo]: 0.5).
    min_force_N, max_force_N : float
        Command limits, N.
    """

    mu: float = 0.7
    time_constant_s: float = 0.5
    min_force_N: float = 0.0
    max_force_N: float = 80.0

    def __post_init__(self) -> None:
        as_positive("mu", self.mu)
        as_positive("time_constant_s", self.time_constant_s)
        as_nonnegative("min_force_N", self.min_force_N)
        as_in_range("max_force_N", self.max_force_N, self.min_force_N, math.inf)


class ControlledSlidingController(GripController):
    """First-order descent of the grip towards ``f_t / mu`` ([Costanzo] Eq. 15).

    >>> cs = ControlledSlidingController(ControlledSlidingConfig(mu=0.5))
    >>> cs.reset(10.0)
    >>> a = float(sliding_alpha(1 / 650))
    >>> cs.step(2.0, 0.0, 1 / 650) == (1 - a) * 10.0 + a * 2.0 / 0.5
    True
    """

    _STATE = ()

    def __init__(self, config: ControlledSlidingConfig | None = None) -> None:
        self.config = ControlledSlidingConfig() if config is None else config
        self._dt = math.nan
        self._alpha = 0.0
        self.reset()

    def reset(self, initial_force_N: float | None = None) -> None:
        """Start the descent from ``initial_force_N`` (the grip when sliding is enabled)."""
        c = self.config
        f0 = c.max_force_N if initial_force_N is None else float(initial_force_N)
        self._reset_common(min(max(f0, c.min_force_N), c.max_force_N))

    @property
    def alpha(self) -> float:
        """alpha_CS of the last ``dt`` used."""
        return self._alpha

    def step(
        self, f_t_N: float, tau_n_Nm: float, dt_s: float, grip_force_N: float | None = None
    ) -> float:
        """One period of Eq. 15; ``tau_n_Nm`` and ``grip_force_N`` are unused."""
        if dt_s != self._dt:
            self._alpha = float(sliding_alpha(dt_s, self.config.time_constant_s))
            self._dt = dt_s
        if not (math.isfinite(f_t_N) and math.isfinite(tau_n_Nm)):
            return self._hold()
        c = self.config
        a = self._alpha
        u = (1.0 - a) * self.command_N + a * abs(f_t_N) / c.mu
        u = c.max_force_N if u > c.max_force_N else (c.min_force_N if u < c.min_force_N else u)
        self.command_N = u
        self.fault = False
        return u

    def step_wrench(self, wrench_H, dt_s: float, grip_force_N: float | None = None) -> float:
        """:meth:`step` from a hand-frame wrench ``[fx, fy, fz, tx, ty, tz]``."""
        return self.step(math.hypot(wrench_H[1], wrench_H[2]), wrench_H[3], dt_s, grip_force_N)
