"""The closed loop's optional signal stages: what the controllers' wrench and the hand's
command pass through besides the station's own sensor and servo.

A regulation scenario lists its stages (``stages:``, a tuple of the objects below, at most
one of each kind; a YAML file tags each with ``kind:``, :mod:`affordance._config`), and
:func:`~affordance.regulation.closed_loop.build_closed_loop` wires each one it is given:

* :class:`LeverFilter` -- a low-pass on the torsion's lever term of the wrench the
  controllers see (:class:`~affordance.regulation.systems.HandWrenchSystem`
  ``lever_filter_s``);
* :class:`LagCompensation` -- the gripper driver inverts the finger servo's force lag
  (:class:`~affordance.regulation.systems.GripLagCompensatorSystem`).

Without a stage the loop is the station as it is.  The controllers' own reference-shaping
stages (the peak hold and its gate, the observer's input filter) are parts of their configs
(:mod:`affordance.control.slip`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import ClassVar, Union

from affordance._validation import as_positive

__all__ = [
    "LagCompensation",
    "LeverFilter",
    "LoopStage",
    "check_stages",
    "find_stage",
    "with_stage",
]


@dataclass(frozen=True)
class LeverFilter:
    """First-order low-pass of the torsion's lever term ``-R_HS (p_SH x f)`` in the wrench
    every controller sees; ``time_constant_s`` in s (no default: the scenario's, e.g. the
    quick lift's :data:`~affordance.regulation.lift.LEVER_FILTER_S`).  Why: the moment of the
    force over the 0.12 m from the sensor carries nearly all of the torsion's noise."""

    KIND: ClassVar[str] = "lever_filter"
    time_constant_s: float

    def __post_init__(self) -> None:
        as_positive("lever_filter_s", self.time_constant_s)


@dataclass(frozen=True)
class LagCompensation:
    """The gripper driver makes the grip follow the command with ``time_constant_s`` (s; no
    default: the scenario's, e.g. :data:`~affordance.regulation.lift.LAG_COMPENSATION_S`)
    instead of the finger servo's ``kd / F'`` (12-80 ms;
    :mod:`affordance.control.actuator`), for every controller alike.  Why: the servo alone
    lags longer than a fast lift takes to move the weight onto the hand."""

    KIND: ClassVar[str] = "lag_compensation"
    time_constant_s: float

    def __post_init__(self) -> None:
        as_positive("lag_compensation_s", self.time_constant_s)


LoopStage = Union[LeverFilter, LagCompensation]  # noqa: UP007 - a runtime union the loader reads
"""One stage of the loop; the tag is its ``KIND``."""

_KINDS = {c.KIND: c for c in LoopStage.__args__}


def check_stages(stages: Sequence[LoopStage]) -> tuple[LoopStage, ...]:
    """``stages`` as a tuple; a ValueError for something that is no stage or a repeated kind."""
    out = tuple(stages)
    seen = set()
    for s in out:
        if not isinstance(s, LoopStage.__args__):
            raise ValueError(f"stages must be {' or '.join(_KINDS)} stages, got {s!r}")
        if s.KIND in seen:
            raise ValueError(f"stages name {s.KIND} twice (one of each kind)")
        seen.add(s.KIND)
    return out


def find_stage(stages: Sequence[LoopStage], cls: type):
    """The stage of class ``cls`` in ``stages`` (None: off)."""
    return next((s for s in stages if isinstance(s, cls)), None)


def with_stage(stages: Sequence[LoopStage], cls: type, stage=None) -> tuple[LoopStage, ...]:
    """``stages`` with its ``cls`` stage replaced by ``stage`` (None: removed; appended if
    there was none)."""
    out = [s for s in stages if not isinstance(s, cls)]
    if stage is not None:
        at = next((i for i, s in enumerate(stages) if isinstance(s, cls)), len(out))
        out.insert(at, stage)
    return tuple(out)
