"""Compensation of the gripper's force-loop lag (the actuator between controller and grasp).

The station's finger servo (:func:`affordance.station.control.gripper_servo_law`) is the
low-level force loop of [Costanzo] Sec. II ("a low-level linear force control loop commands the
velocity of the gripper fingers"): a finger stalled on the object moves at
``v = (u - f) / kd`` while the grip force ``f`` grows with the pad compression ``delta`` as
``f = F(delta)``.  Hence the grip follows the command ``u`` through a first-order lag::

    f' = (u - f) / T_a(f),        T_a(f) = (kd + d f) / F'(delta(f))

(``F'`` the pad's contact stiffness, ``d`` its Hunt-Crossley dissipation).  The station's
hydroelastic sphere pads stiffen with the force, so ``T_a`` is 55 ms at 1.2 N, 27 ms at
10 N and 25 ms at 20 N (``kd = 200 N s/m``, ``d = 10 s/m``; a measured 5 -> 15 N step
closes its last 5 % with ~30 ms): a lift that moves the object's weight from the table to
the hand in 15-20 ms outruns it, whatever the controller computes.

:class:`GripperLagCompensator` inverts that known lag (a property of the gripper and its pads,
not of the object): it runs the model ``f_hat`` of the grip on its own commands and sends::

    u_k = f_hat_k + (1 - e^{-dt/T_d}) / (1 - e^{-dt/T_a(f_hat_k)}) (r_k - f_hat_k)

so that the modelled grip follows the reference ``r`` with the faster time constant ``T_d``
(exact under zero-order hold for the frozen ``T_a``); ``u`` is clipped to the gripper's range
and the model is advanced with the clipped command, so a saturated gripper is tracked
honestly.  The model is open loop (the gripper's reported force is not fed back: the
servo's estimate contains the finger's own dynamics at the sampling rate and closing a loop
on it oscillates).  ``T_d >= T_a`` passes ``r`` through unchanged.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from affordance._validation import as_in_range, as_nonnegative, as_positive

__all__ = ["GripperLagCompensator", "GripperLagConfig", "pad_force_lag_s"]


def pad_force_lag_s(kd_N_s_per_m: float, pad) -> Callable[[float], float]:
    """``T_a(f) = (kd + d f) / F'(f)`` of a force-limited finger servo pressing a sphere pad
    (``pad``: :class:`~affordance.sim.pads.SpherePad`, ``d`` its Hunt-Crossley dissipation,
    which adds ``d f`` to the servo's damping).  The pad's law
    (:func:`~affordance.sim.pads.sphere_pad_penetration`) is ``F = pi E delta^2``, so
    ``F' = 2 pi E delta = 2 sqrt(pi E F)``; the force is floored at 1 mN.

    >>> from affordance.sim.pads import SpherePad
    >>> lag = pad_force_lag_s(200.0, SpherePad())
    >>> round(lag(10.0), 4), round(lag(1.2), 4)
    (0.0268, 0.0546)
    """
    kd = float(as_positive("kd_N_s_per_m", kd_N_s_per_m))
    pi_e = math.pi * float(as_positive("modulus_Pa", pad.modulus_Pa))
    diss = float(getattr(pad, "dissipation_s_per_m", 0.0))

    def lag(force_N: float) -> float:
        f = force_N if force_N > 1e-3 else 1e-3
        return (kd + diss * f) / (2.0 * math.sqrt(pi_e * f))

    return lag


@dataclass(frozen=True)
class GripperLagConfig:
    """Settings of :class:`GripperLagCompensator`.

    Attributes
    ----------
    response_time_s : float
        Wanted time constant ``T_d`` of the grip's response to the reference, s.
    min_force_N, max_force_N : float
        The gripper's command range, N.
    """

    response_time_s: float = 0.004
    min_force_N: float = 0.0
    max_force_N: float = 40.0

    def __post_init__(self) -> None:
        as_positive("response_time_s", self.response_time_s)
        as_nonnegative("min_force_N", self.min_force_N)
        as_in_range("max_force_N", self.max_force_N, self.min_force_N, math.inf)


class GripperLagCompensator:
    """Dynamic inversion of the first-order force lag ``T_a(f)`` (module docstring).

    Parameters
    ----------
    lag_s : callable
        ``T_a(f)`` in s (e.g. :func:`pad_force_lag_s`).
    config : GripperLagConfig

    Examples
    --------
    A constant 20 ms lag, 5 ms wanted: a step of the reference from 2 to 10 N first sends
    a bigger step, then the command settles on the reference.

    >>> comp = GripperLagCompensator(lambda f: 0.02, GripperLagConfig(0.005))
    >>> comp.reset(2.0)
    >>> u = [comp.step(10.0, 1 / 650) for _ in range(200)]
    >>> round(u[0], 2) > 10.0, round(u[-1], 6), round(comp.force_hat_N, 6)
    (True, 10.0, 10.0)
    """

    def __init__(self, lag_s: Callable[[float], float], config: GripperLagConfig | None = None):
        self.config = GripperLagConfig() if config is None else config
        self._lag = lag_s
        self._dt = math.nan
        self._a_d = 0.0
        self.reset()

    def reset(self, force_N: float | None = None) -> None:
        """Start with the grip (and its model) at ``force_N`` (default: ``min_force_N``)."""
        c = self.config
        f = c.min_force_N if force_N is None else float(force_N)
        self.force_hat_N = min(max(f, c.min_force_N), c.max_force_N)
        self.command_N = self.force_hat_N

    def command(self, reference_N: float, dt_s: float) -> tuple[float, float]:
        """``(u, f_hat_next)`` for the reference ``reference_N`` now, without stepping."""
        if dt_s != self._dt:
            self._a_d = -math.expm1(-float(as_positive("dt_s", dt_s)) / self.config.response_time_s)
            self._dt = dt_s
        c = self.config
        f = self.force_hat_N
        if not math.isfinite(reference_N):
            return self.command_N, f
        a_a = -math.expm1(-dt_s / max(self._lag(f), 1e-9))
        gain = self._a_d / a_a if a_a < self._a_d else 1.0
        u = f + gain * (reference_N - f)
        u = c.max_force_N if u > c.max_force_N else (c.min_force_N if u < c.min_force_N else u)
        return u, f + a_a * (u - f)

    def step(self, reference_N: float, dt_s: float) -> float:
        """The command for the coming period; a non-finite reference holds the last one."""
        u, self.force_hat_N = self.command(reference_N, dt_s)
        self.command_N = u
        return u
