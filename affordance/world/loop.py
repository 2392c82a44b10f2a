"""The one step loop: the only code that advances a plant.

:func:`advance` steps a ``Simulator`` one plant step at a time (``k * dt``, on the discrete
plant's own update times), updates the stick/slip law (:class:`~affordance.sim.stick_slip.
StickSlipFriction`) after each step and then hands a :class:`Step` to every observer in
order.  Sensors, controllers' bookkeeping, load schedules, recorders and stop rules are all
observers with one signature, ``observer(step) -> bool | None``; one that returns True ends
the loop after this step.  Why one loop: a new sensor or scenario is added once, and the
order "plant step -> friction law -> observers" is the same in every experiment.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

from affordance._validation import as_positive

__all__ = ["Observer", "SimulationFailed", "SimulationStats", "Step", "advance"]


class SimulationFailed(RuntimeError):
    """Drake could not advance the plant (solver failure); the message names the time."""


class Step:
    """The state handed to observers after one plant step.

    ``root``: the simulator's root context; ``t``: its time, s (``k * dt``); ``k``: the step
    index since t = 0; :attr:`pad_truth`: the GROUND TRUTH of the law's pads now, evaluated
    at most once per step (the law's own when it was fed, else on first use).
    """

    __slots__ = ("_law", "_truth", "k", "root", "t")

    def __init__(self, root, t: float, k: int, law=None, truth=None) -> None:
        self.root, self.t, self.k = root, t, k
        self._law, self._truth = law, truth

    @property
    def pad_truth(self) -> list:
        """:meth:`StickSlipFriction.pad_truth` now (one evaluation per step at most)."""
        if self._truth is None:
            if self._law is None:
                raise ValueError("pad_truth needs a stick/slip law in the loop")
            self._truth = self._law.pad_truth(self.root)
        return self._truth


class Observer(Protocol):
    """Anything that runs after each plant step: ``observer(step)``; True stops the loop."""

    def __call__(self, step: Step) -> bool | None: ...


@dataclass(frozen=True)
class SimulationStats:
    """What :func:`advance` did: plant steps, friction re-assignments, simulated and wall
    time (s), and whether an observer stopped it before ``t_final``."""

    steps: int
    assignments: int
    sim_time_s: float
    wall_time_s: float
    stopped: bool = False

    @property
    def real_time_factor(self) -> float:
        return self.sim_time_s / self.wall_time_s if self.wall_time_s > 0 else math.inf


def advance(
    simulator,
    law,
    t_final: float,
    observers: Sequence[Observer] = (),
    *,
    dt: float | None = None,
    reset: bool = False,
    feed_truth: bool = False,
) -> SimulationStats:
    """Step ``simulator`` to ``t_final``: per plant step ``AdvanceTo(k * dt)``, then
    ``law.update``, then each observer; stop early when an observer returns True.

    ``dt``: the step, s (default: the law's plant time step; required without a law).
    ``reset``: ``law.reset`` first, at the current time.  ``feed_truth``: evaluate the pad
    truth every step and give it to the law (one contact parse shared by the law and the
    recorders that read :attr:`Step.pad_truth`); False lets the law parse at its own
    cadence (:class:`~affordance.sim.stick_slip.StickSlipFriction` ``refresh_steps``).
    Without a law and observers this is one ``AdvanceTo`` (the engine's own speed).  A
    ``t_final`` off the step grid ends with a partial step.  Raises :class:`SimulationFailed`
    when Drake fails.
    """
    if law is None and dt is None:
        raise ValueError("dt is required when law is None")
    h = float(as_positive("dt", law.plant.time_step() if dt is None else dt))
    root = simulator.get_mutable_context()
    t0 = root.get_time()
    if t_final < t0:
        raise ValueError(f"t_final must be >= the current time {t0!r}, got {t_final!r}")
    k0 = math.floor(t0 / h + 1e-9)
    k_end = math.floor(t_final / h + 1e-9)
    n0 = law.num_assignments if law is not None else 0
    start = time.perf_counter()
    if law is not None and reset:
        law.reset(root)
    k, stopped = k0, False
    if law is None and not observers:
        _advance_to(simulator, t_final)
        k = k_end
    else:
        while k < k_end and not stopped:
            k += 1
            t = k * h
            _advance_to(simulator, t)
            truth = None
            if law is not None:
                truth = law.pad_truth(root) if feed_truth else None
                law.update(root, truth)
            step = Step(root, t, k, law, truth)
            for observer in observers:
                if observer(step):
                    stopped = True
    if not stopped and root.get_time() < t_final:
        _advance_to(simulator, t_final)
    return SimulationStats(
        steps=k - k0,
        assignments=(law.num_assignments - n0) if law is not None else 0,
        sim_time_s=root.get_time() - t0,
        wall_time_s=time.perf_counter() - start,
        stopped=stopped,
    )


def _advance_to(simulator, t: float) -> None:
    try:
        simulator.AdvanceTo(t)
    except RuntimeError as exc:
        raise SimulationFailed(f"the simulation failed at t = {t:.4f} s: {exc}") from None
