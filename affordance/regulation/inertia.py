"""The hand's own inertia in the wrist reading, from the robot's kinematics.

A wrist F/T sensor reads the load of everything below it: the grasp *and* the hand (palm,
fingers, pads) accelerating with the arm.  With the hand's spatial momentum ``L`` about the
world origin ``Wo`` (in W), the sensor reading of the load the hand puts on the flange is

    ``w_S = contact + gravity - dL/dt``   (about S, in S)

(Newton-Euler for the bodies below the sensor weld), so adding ``dL/dt`` back removes the
hand's inertia; the tare has already removed its weight at rest.  In a fast lift (4 m/s^2)
the 0.6 kg hand adds ~2.5 N to the reading, more than a light object's weight.  The robot
knows its hand's mass properties and measures its joints, so this is what it can compute:
:class:`HandInertiaSystem` evaluates ``L`` from the arm's and hand's joint states in a private
plant context every sample and differentiates it over the sample period (backward
difference; the estimate is half a sample late).  The offline extraction of the training
procedures does the same with a central difference
(:meth:`affordance.procedures._common.EpisodeWorld._hand_motion`).
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from affordance._validation import as_positive
from affordance.sim.contact_truth import _cross
from affordance.sim.ft_sensor import hand_momentum_W

__all__ = ["HandInertiaSystem"]


class HandInertiaSystem(LeafSystem):
    """``dL/dt`` of the bodies below one wrist sensor, about S and in S, ``[f, m]``.

    Input ports ``"arm_state"`` and ``"hand_state"``: the station's ``<arm>.state`` and
    ``<hand>.state`` (``[q, v]`` of each model instance).  Output port ``"wrench_S"`` (6):
    the inertial wrench to ADD to the tared wrist reading (:mod:`affordance.regulation.inertia`).
    Sampled every ``period_s`` (the sensor's rate); the first sample outputs zero (no
    previous momentum yet).  Non-finite joint states are not differentiated: the output
    holds its last value.

    Parameters
    ----------
    station : affordance.station.Station
        The built station (its plant and the side's model instances are read, not stored
        contexts).
    side : str
        ``"left"`` or ``"right"``.
    period_s : float
        Sample period, s (the F/T rate, 1/650 s).
    """

    def __init__(self, station, side: str = "left", *, period_s: float = 1.0 / 650.0) -> None:
        super().__init__()
        plant = station.plant
        s = station.side(side)
        self._plant = plant
        self._context = plant.CreateDefaultContext()  # private: only our kinematics
        self._arm, self._hand = s.arm, s.hand
        self._S = s.ft_weld.frame_on_child()
        parent = s.ft_weld.parent_body().index()
        self._bodies = [plant.get_body(i) for i in plant.GetBodyIndices(s.hand) if i != parent]
        self._inertia = [b.CalcSpatialInertiaInBodyFrame(self._context) for b in self._bodies]
        self._dt = float(as_positive("period_s", period_s))
        n_arm = plant.num_positions(s.arm) + plant.num_velocities(s.arm)
        n_hand = plant.num_positions(s.hand) + plant.num_velocities(s.hand)
        self.DeclareVectorInputPort("arm_state", n_arm)
        self.DeclareVectorInputPort("hand_state", n_hand)
        # state: momentum about Wo in W [linear, angular] (6), primed (1), dL/dt in S (6)
        self._state = self.DeclareDiscreteState(13)
        self.DeclarePeriodicDiscreteUpdateEvent(self._dt, 0.0, self._update)
        self.DeclareVectorOutputPort(
            "wrench_S",
            6,
            self._calc,
            prerequisites_of_calc={self.discrete_state_ticket(self._state)},
        )

    def momentum_W(self, arm_state, hand_state) -> tuple[np.ndarray, np.ndarray]:
        """``(L_W, X_WS)``: the hand's momentum about Wo in W ``[linear, angular]`` and the
        sensor frame's pose, at the given joint states."""
        plant, ctx = self._plant, self._context
        plant.SetPositionsAndVelocities(ctx, self._arm, arm_state)
        plant.SetPositionsAndVelocities(ctx, self._hand, hand_state)
        return hand_momentum_W(self._bodies, self._inertia, ctx), self._S.CalcPoseInWorld(ctx)

    def _update(self, context, discrete_state) -> None:
        x = context.get_discrete_state(self._state).get_value()
        arm = self.get_input_port(0).Eval(context)
        hand = self.get_input_port(1).Eval(context)
        out = discrete_state.get_mutable_vector(self._state)
        if not (np.all(np.isfinite(arm)) and np.all(np.isfinite(hand))):
            return  # keep the last estimate
        L, X_WS = self.momentum_W(arm, hand)
        if x[6] < 0.5:
            out.SetFromVector([*L, 1.0, *np.zeros(6)])
            return
        dL = (L - x[:6]) / self._dt  # net wrench on the hand about Wo, in W
        f_W = dL[:3]
        m_S_W = dL[3:] - _cross(X_WS.translation(), f_W)
        R_SW = X_WS.rotation().matrix().T
        out.SetFromVector([*L, 1.0, *(R_SW @ f_W), *(R_SW @ m_S_W)])

    def _calc(self, context, output: BasicVector) -> None:
        output.SetFromVector(context.get_discrete_state(self._state).get_value()[7:])
