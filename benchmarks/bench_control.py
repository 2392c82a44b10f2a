"""Step latency of the grip controllers (goal: <= 100 µs per 650 Hz step).

Run: ``.venv/bin/pytest benchmarks/bench_control.py --benchmark-only``.
Each benchmark calls one ``step`` with plausible, slowly varying inputs; the
Drake cases advance a ``Simulator`` by one 650 Hz period (one discrete update
of the wrapper plus the simulator's own bookkeeping).
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from affordance.control import (
    ControlledSlidingConfig,
    ControlledSlidingController,
    DeadZonePIDController,
    GsmPIController,
    LuGreObserver,
    SlipAvoidanceController,
)
from affordance.control.slip import HoldGate, ObserverFilter, PeakHold, SlipAvoidanceConfig
from affordance.control.ukf import (
    LuGreUKFObserver,
    ScalarLuGreUKFObserver,
    SlipAvoidanceUKFController,
)

DT = 1.0 / 650.0
_TORQUES = itertools.cycle([0.010 + 0.002 * math.sin(0.01 * k) for k in range(1000)])


def _r_y(grip_N: float, f_t_N: float, tau_Nm: float) -> float:
    return 1.0 - abs(tau_Nm) / (1.16e-3 * grip_N ** (4.0 / 3.0))


def _f_ls(f_t_N: float, tau_Nm: float) -> float:
    return math.hypot(f_t_N / 0.8, tau_Nm / 0.0053)


def _g(grip_N: float, f_t_N: float, tau_Nm: float) -> float:
    return 0.0053 * grip_N


@pytest.mark.benchmark(group="control-step")
def test_gsm_pi_step(benchmark) -> None:
    ctrl = GsmPIController(_r_y)
    benchmark(lambda: ctrl.step(1.0, next(_TORQUES), DT))


@pytest.mark.benchmark(group="control-step")
def test_slip_avoidance_step(benchmark) -> None:
    ctrl = SlipAvoidanceController(_f_ls, _g)
    benchmark(lambda: ctrl.step(1.0, next(_TORQUES), DT))


@pytest.mark.benchmark(group="control-step")
def test_slip_avoidance_lift_settings_step(benchmark) -> None:
    """With the quick lift's peak hold, observer low-pass, held path's filter and its gate
    (two more f_nLS evaluations per step for the static term's noise std)."""
    config = SlipAvoidanceConfig(
        observer_filter=ObserverFilter(0.01),
        hold=PeakHold(0.05, static_filter_s=0.01, gate=HoldGate(3.0, 0.1)),
    )
    ctrl = SlipAvoidanceController(_f_ls, _g, config)
    benchmark(lambda: ctrl.step(1.0, next(_TORQUES), DT))


@pytest.mark.benchmark(group="control-step")
@pytest.mark.parametrize("implementation", ["scalar", "filterpy"])
def test_slip_avoidance_ukf_step(benchmark, implementation: str) -> None:
    """The UKF observer variant: its closed-loop (scalar) form and the filterpy reference."""
    config = SlipAvoidanceConfig(hold=PeakHold(0.05))
    ctrl = SlipAvoidanceUKFController(_f_ls, _g, config, implementation=implementation)
    benchmark(lambda: ctrl.step(1.0, next(_TORQUES), DT))


@pytest.mark.benchmark(group="control-step")
def test_controlled_sliding_step(benchmark) -> None:
    ctrl = ControlledSlidingController(ControlledSlidingConfig(mu=0.8))
    benchmark(lambda: ctrl.step(1.0 + next(_TORQUES), 0.0, DT))


@pytest.mark.benchmark(group="control-step")
def test_dead_zone_pid_step(benchmark) -> None:
    ctrl = DeadZonePIDController()
    benchmark(lambda: ctrl.step(5.0, 400.0 * next(_TORQUES), DT))


@pytest.mark.benchmark(group="observer-step")
def test_lugre_observer_step(benchmark) -> None:
    obs = LuGreObserver()
    benchmark(lambda: obs.step(next(_TORQUES), 0.012, DT))


@pytest.mark.benchmark(group="observer-step")
@pytest.mark.parametrize(
    "cls", [ScalarLuGreUKFObserver, LuGreUKFObserver], ids=["scalar", "filterpy"]
)
def test_lugre_ukf_observer_step(benchmark, cls) -> None:
    ukf = cls()
    benchmark(lambda: ukf.step(next(_TORQUES), 0.012))


def _drake_simulator(controller):
    pytest.importorskip("pydrake")
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource

    from affordance.control.drake_systems import GripControllerSystem

    builder = DiagramBuilder()
    system = builder.AddSystem(GripControllerSystem(controller))
    src = builder.AddSystem(ConstantVectorSource(np.array([0.0, 3.0, 4.0, 0.012, 0.0, 0.0])))
    builder.Connect(src.get_output_port(), system.GetInputPort("wrench_H"))
    sim = Simulator(builder.Build())
    sim.Initialize()
    return sim


@pytest.mark.benchmark(group="drake-period")
@pytest.mark.parametrize("name", ["gsm_pi", "slip_avoidance", "slip_avoidance_ukf"])
def test_drake_wrapper_one_period(benchmark, name: str) -> None:
    ctrl = {
        "gsm_pi": lambda: GsmPIController(_r_y),
        "slip_avoidance": lambda: SlipAvoidanceController(_f_ls, _g),
        "slip_avoidance_ukf": lambda: SlipAvoidanceUKFController(_f_ls, _g),
    }[name]()
    sim = _drake_simulator(ctrl)
    k = itertools.count(1)
    benchmark(lambda: sim.AdvanceTo((next(k) + 0.5) * DT))  # exactly one update per call
