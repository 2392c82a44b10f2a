"""What every grip controller shares: fault policy, state vector, wrench split.

Fault policy
    A non-finite sensor value (or a non-finite value returned by an injected
    model such as ``r_y`` or ``min_grip_force``) never reaches the controller's
    state: the step returns the last safe command unchanged, sets ``fault`` to
    True and counts it in ``fault_count``; filters, integrators and observers
    are left exactly as they were.  The first valid sample clears ``fault`` and
    the controller continues from the held state (no reset, no bump).  Before
    any valid sample the "last safe command" is the configured initial force.
    A bad ``dt_s`` is a programming error and raises ``ValueError``.

State vector
    ``get_state()`` / ``set_state()`` expose the complete internal state as a
    flat list of floats whose last two entries are the command (N) and the
    fault flag (0/1); the Drake wrappers keep it in the context's discrete
    state so that contexts stay independent.

Wrench convention
    ``wrench_H = [fx, fy, fz, tx, ty, tz]`` in the hand frame H with ``x_H``
    the grasp axis: the tangential load is ``f_t = hypot(fy, fz)`` and the
    torsional load ``tau_n = tx`` (signed).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from affordance._validation import as_positive

__all__ = ["GripController", "wrench_loads"]


def wrench_loads(wrench_H: Sequence[float]) -> tuple[float, float]:
    """``(f_t, tau_n) = (hypot(fy, fz), tx)`` of a hand-frame wrench.

    >>> wrench_loads([5.0, 3.0, 4.0, 0.02, 0.0, 0.0])
    (5.0, 0.02)
    """
    return math.hypot(wrench_H[1], wrench_H[2]), float(wrench_H[3])


class GripController:
    """Base class: ``command_N``, ``fault``, ``fault_count`` and the state vector.

    Subclasses list their own float state in ``_STATE`` (attribute names) and
    implement ``reset``.
    """

    _STATE: tuple[str, ...] = ()

    command_N: float
    fault: bool
    fault_count: int

    def _reset_common(self, initial_force_N: float) -> None:
        self.command_N = float(initial_force_N)
        self.fault = False
        self.fault_count = 0

    def _hold(self) -> float:
        self.fault = True
        self.fault_count += 1
        return self.command_N

    @staticmethod
    def _check_dt(dt_s: float) -> float:
        return float(as_positive("dt_s", dt_s))

    @classmethod
    def state_names(cls) -> tuple[str, ...]:
        """Names of :meth:`get_state`'s entries."""
        return (*cls._STATE, "command_N", "fault")

    def get_state(self) -> list[float]:
        values = [float(_get(self, name)) for name in self._STATE]
        return [*values, self.command_N, 1.0 if self.fault else 0.0]

    def set_state(self, values: Sequence[float]) -> None:
        names = self._STATE
        if len(values) != len(names) + 2:
            raise ValueError(
                f"state must have {len(names) + 2} entries {self.state_names()}, got {len(values)}"
            )
        for name, value in zip(names, values, strict=False):
            _set(self, name, float(value))
        self.command_N = float(values[-2])
        self.fault = bool(values[-1] > 0.5)


def _get(obj, dotted: str):
    for part in dotted.split("."):
        obj = getattr(obj, part)
    return obj


def _set(obj, dotted: str, value: float) -> None:
    head, _, tail = dotted.rpartition(".")
    if head:
        obj = _get(obj, head)
    current = getattr(obj, tail)
    setattr(obj, tail, bool(value > 0.5) if isinstance(current, bool) else value)
