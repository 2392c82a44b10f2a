"""Drake LeafSystem wrappers: ports, 650 Hz discrete updates, pure contexts, faults."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("pydrake")

from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from affordance.control import (
    ControlledSlidingConfig,
    ControlledSlidingController,
    DeadZonePIDController,
    GsmPIController,
    SlipAvoidanceController,
)
from affordance.control.drake_systems import GripControllerSystem

pytestmark = pytest.mark.drake

T = 1.0 / 650.0
WRENCH = np.array([0.5, 3.0, 4.0, 0.012, 0.0, 0.0])  # f_t = 5 N, tau_n = 12 N mm


def _controller(name: str):
    if name == "gsm_pi":
        return GsmPIController(lambda f, ft, tau: 1.0 - abs(tau) / (0.004 * f))
    if name == "slip":
        return SlipAvoidanceController(
            lambda ft, tau: math.hypot(ft / 0.8, tau / 0.005), lambda f, ft, tau: 0.005 * f
        )
    if name == "sliding":
        c = ControlledSlidingController(ControlledSlidingConfig(mu=0.5))
        c.reset(20.0)
        return c
    return DeadZonePIDController()


def _diagram(name: str, wrench=WRENCH, measured: float | None = None):
    builder = DiagramBuilder()
    system = builder.AddSystem(GripControllerSystem(_controller(name)))
    if name == "pid":
        target = builder.AddSystem(ConstantVectorSource([6.0]))
        builder.Connect(target.get_output_port(), system.GetInputPort("grip_force_target_N"))
        meas = builder.AddSystem(ConstantVectorSource([2.0 if measured is None else measured]))
        builder.Connect(meas.get_output_port(), system.GetInputPort("grip_force_measured_N"))
    else:
        src = builder.AddSystem(ConstantVectorSource(np.asarray(wrench, dtype=float)))
        builder.Connect(src.get_output_port(), system.GetInputPort("wrench_H"))
        if measured is not None:
            meas = builder.AddSystem(ConstantVectorSource([measured]))
            builder.Connect(meas.get_output_port(), system.GetInputPort("grip_force_measured_N"))
    return builder.Build(), system


def _pure(name: str, n: int, wrench=WRENCH, measured: float | None = None) -> float:
    ctrl = _controller(name)
    for _ in range(n):
        if name == "pid":
            u = ctrl.step(6.0, 2.0 if measured is None else measured, T)
        else:
            u = ctrl.step_wrench(wrench, T, measured)
    return u


@pytest.mark.parametrize("name", ["gsm_pi", "slip", "sliding", "pid"])
def test_wrapper_matches_the_pure_controller(name: str) -> None:
    diagram, system = _diagram(name)
    sim = Simulator(diagram)
    sim.AdvanceTo(40 * T)  # events at 0, T, ..., 39 T
    ctx = system.GetMyContextFromRoot(sim.get_context())
    cmd = system.GetOutputPort("grip_force_command_N").Eval(ctx)[0]
    assert cmd == pytest.approx(_pure(name, 40), rel=1e-12)
    assert system.GetOutputPort("fault").Eval(ctx)[0] == 0.0


def test_measured_grip_port_is_used_when_connected() -> None:
    diagram, system = _diagram("gsm_pi", measured=4.5)
    sim = Simulator(diagram)
    sim.AdvanceTo(20 * T)
    ctx = system.GetMyContextFromRoot(sim.get_context())
    cmd = system.GetOutputPort("grip_force_command_N").Eval(ctx)[0]
    assert cmd == pytest.approx(_pure("gsm_pi", 20, measured=4.5), rel=1e-12)
    assert cmd != pytest.approx(_pure("gsm_pi", 20), rel=1e-6)


def test_contexts_stay_independent() -> None:
    diagram, system = _diagram("slip")
    sim_a = Simulator(diagram)
    sim_a.AdvanceTo(30 * T)
    fresh = diagram.CreateDefaultContext()
    sub = system.GetMyContextFromRoot(fresh)
    assert system.GetOutputPort("grip_force_command_N").Eval(sub)[0] == 1.2  # initial command
    sim_b = Simulator(diagram, fresh)
    sim_b.AdvanceTo(10 * T)
    ctx_a = system.GetMyContextFromRoot(sim_a.get_context())
    ctx_b = system.GetMyContextFromRoot(sim_b.get_context())
    out = system.GetOutputPort("grip_force_command_N")
    assert out.Eval(ctx_b)[0] == pytest.approx(_pure("slip", 10), rel=1e-12)
    assert out.Eval(ctx_a)[0] == pytest.approx(_pure("slip", 30), rel=1e-12)
    assert len(system.state_names()) == ctx_a.get_discrete_state(0).size()


def test_nan_wrench_raises_the_fault_port_and_holds() -> None:
    bad = WRENCH.copy()
    bad[3] = np.nan
    diagram, system = _diagram("sliding", wrench=bad)
    sim = Simulator(diagram)
    sim.AdvanceTo(10 * T)
    ctx = system.GetMyContextFromRoot(sim.get_context())
    assert system.GetOutputPort("grip_force_command_N").Eval(ctx)[0] == 20.0  # held
    assert system.GetOutputPort("fault").Eval(ctx)[0] == 1.0


def test_initialize_resets_the_context_state() -> None:
    diagram, system = _diagram("sliding")
    sim = Simulator(diagram)
    sim.AdvanceTo(10 * T)
    ctx = system.GetMyContextFromRoot(sim.get_mutable_context())
    system.initialize(ctx, 7.0)
    assert system.GetOutputPort("grip_force_command_N").Eval(ctx)[0] == 7.0
    assert system.period_s == T
