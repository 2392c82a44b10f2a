"""Thin Drake ``LeafSystem`` wrappers around the pure grip controllers.

Ports
    wrench-based controllers (GSM PI, slipping avoidance, controlled sliding):
        input  ``wrench_H`` (6): ``[fx, fy, fz, tx, ty, tz]`` in the hand frame,
               ``x_H`` the grasp axis (``f_t = hypot(fy, fz)``, ``tau_n = tx``);
        input  ``grip_force_measured_N`` (1), optional: when unconnected the
               controller evaluates its models at its own last command.
    PID baseline:
        inputs ``grip_force_target_N`` (1) and ``grip_force_measured_N`` (1).
    all:
        output ``grip_force_command_N`` (1) and ``fault`` (1, 0.0 or 1.0).

Timing
    A periodic discrete update at ``period_s`` (650 Hz by default, offset 0)
    samples the inputs and advances the controller; the outputs read the
    discrete state only (no direct feedthrough, one-period delay, no algebraic
    loops when the gripper closes the loop).

State
    The controller's complete state (:meth:`GripController.get_state`) lives
    in the context's discrete state.  The Python controller object is only a
    scratch evaluator: every update loads its state from the context first, so
    two contexts never share state (contexts are not safe to update from
    several threads at once).
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, Context, DiscreteValues, LeafSystem

from affordance._validation import as_positive
from affordance.control.base import GripController
from affordance.control.pid import DeadZonePIDController

__all__ = ["CONTROL_RATE_HZ", "GripControllerSystem"]

CONTROL_RATE_HZ = 650.0
"""Default rate of the discrete controllers, Hz."""


class GripControllerSystem(LeafSystem):
    """Drake system around any controller of :mod:`affordance.control`.

    Parameters
    ----------
    controller : GripController
        Its current state becomes the default discrete state.
    period_s : float
        Update period, s (default 1/650).

    Examples
    --------
    >>> from affordance.control import ControlledSlidingController
    >>> sys = GripControllerSystem(ControlledSlidingController())
    >>> [sys.get_input_port(i).get_name() for i in range(sys.num_input_ports())]
    ['wrench_H', 'grip_force_measured_N']
    >>> [sys.get_output_port(i).get_name() for i in range(sys.num_output_ports())]
    ['grip_force_command_N', 'fault']
    """

    def __init__(self, controller: GripController, period_s: float = 1.0 / CONTROL_RATE_HZ):
        super().__init__()
        self._ctrl = controller
        self._period = float(as_positive("period_s", period_s))
        self._is_pid = isinstance(controller, DeadZonePIDController)
        x0 = np.asarray(controller.get_state(), dtype=float)
        self._n = x0.size
        self._state_index = self.DeclareDiscreteState(x0)
        if self._is_pid:
            self._target = self.DeclareVectorInputPort("grip_force_target_N", 1)
            self._measured = self.DeclareVectorInputPort("grip_force_measured_N", 1)
        else:
            self._wrench = self.DeclareVectorInputPort("wrench_H", 6)
            self._measured = self.DeclareVectorInputPort("grip_force_measured_N", 1)
        ticket = {self.discrete_state_ticket(self._state_index)}
        self.DeclareVectorOutputPort(
            "grip_force_command_N", 1, self._calc_command, prerequisites_of_calc=ticket
        )
        self.DeclareVectorOutputPort("fault", 1, self._calc_fault, prerequisites_of_calc=ticket)
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._update)

    @property
    def controller(self) -> GripController:
        """The scratch controller (its attributes mirror the last updated context)."""
        return self._ctrl

    @property
    def period_s(self) -> float:
        return self._period

    def state_names(self) -> tuple[str, ...]:
        """Names of the discrete-state entries."""
        return self._ctrl.state_names()

    def initialize(self, context: Context, initial_force_N: float | None = None) -> None:
        """Reset the controller state in ``context`` (e.g. when switching modality)."""
        self._ctrl.reset(initial_force_N)
        context.SetDiscreteState(self._state_index, np.asarray(self._ctrl.get_state()))

    def _update(self, context: Context, discrete_state: DiscreteValues) -> None:
        ctrl = self._ctrl
        ctrl.set_state(context.get_discrete_state(self._state_index).value())
        if self._is_pid:
            target = self._target.Eval(context)[0]
            measured = self._measured.Eval(context)[0]
            ctrl.step(float(target), float(measured), self._period)
        else:
            wrench = self._wrench.Eval(context)
            measured = (
                float(self._measured.Eval(context)[0]) if self._measured.HasValue(context) else None
            )
            ctrl.step_wrench(wrench, self._period, measured)
        discrete_state.get_mutable_vector(self._state_index).SetFromVector(
            np.asarray(ctrl.get_state(), dtype=float)
        )

    def _calc_command(self, context: Context, output: BasicVector) -> None:
        output.SetAtIndex(0, context.get_discrete_state(self._state_index).GetAtIndex(self._n - 2))

    def _calc_fault(self, context: Context, output: BasicVector) -> None:
        output.SetAtIndex(0, context.get_discrete_state(self._state_index).GetAtIndex(self._n - 1))
