"""Scenario (b): quickly lifting an object of unknown weight (seed 002 Sec. IV, Figs. 5-6).

The object rests on the table; the left hand grasps it off its mass centre with a small
contact force (seed 002: 1.2 N, "a small force to ensure a contact with the sensor"), the
controller takes over while it still rests, then the arm lifts it straight up by
``lift_height_m`` at ``speed_m_s`` (slow: 0.05 m/s; fast: 0.25 m/s, with the station's
0.1 s velocity ramps that is ~4 m/s^2 of peak acceleration: the inertial load adds to the
weight, seed 002's "100 % speed override").  The controllers know neither the mass nor when
the lift starts; the grip must follow the wrist load as it appears.  Scored from the lift's
start (slip reference) on, like scenario (a).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

from pydrake.common.schema import Transform
from pydrake.geometry import Meshcat
from pydrake.math import RigidTransform

from affordance._validation import as_nonnegative, as_positive
from affordance.regulation.closed_loop import SIDE, Phase, Recorder, build_closed_loop
from affordance.regulation.controllers import ControllerSpec
from affordance.regulation.scenarios import WRENCH_FILTER_S, _models, grasp_scenario
from affordance.regulation.score import RegulationResult, RegulationRun, score_trace
from affordance.station import get_object, plan_line

__all__ = ["LIFT_SPEEDS", "LiftScenarioConfig", "run_quick_lift"]

#: Arm speeds of the two lifts, m/s.
LIFT_SPEEDS = {"slow": 0.05, "fast": 0.25}

_TABLE_TOP_Z_M = 0.75  # the table of dual_arm.dmd.yaml: top surface at z = 0.75 m
_CLEARANCE_M = 2e-4  # the object starts this far above the table top (drops onto it)


@dataclass(frozen=True)
class LiftScenarioConfig:
    """Scenario (b) settings.

    Attributes
    ----------
    object_name : str
        A station object with a scenario of the same name.
    grasp_x_m : float
        ``^O x_H`` (off the mass centre: the lift loads the grasp in torsion too).
    speed : {"slow", "fast"}
        :data:`LIFT_SPEEDS`.
    lift_height_m : float
        Height of the lift.
    contact_force_N : float
        Grip while the object rests and the controller's start (seed 002: 1.2 N).
    settle_s, lift_delay_s, hold_s : float
        Set-up on the table, then the controller alone on the resting object, then the lift,
        then the object held up.
    model_mu : float or None
        Controllers' friction coefficient (None: the object's nominal one at the grasp).
    noise, seed
        Wrist-sensor noise and its seed.
    """

    object_name: str = "uniform_box"
    grasp_x_m: float = 0.03
    speed: str = "slow"
    lift_height_m: float = 0.08
    contact_force_N: float = 1.2
    settle_s: float = 0.2
    lift_delay_s: float = 0.2
    hold_s: float = 0.5
    model_mu: float | None = None
    wrench_filter_s: float = WRENCH_FILTER_S
    noise: bool = True
    seed: int = 0

    def __post_init__(self) -> None:
        as_nonnegative("wrench_filter_s", self.wrench_filter_s)
        if self.speed not in LIFT_SPEEDS:
            raise ValueError(f"speed must be one of {', '.join(LIFT_SPEEDS)}, got {self.speed!r}")
        for name in ("lift_height_m", "contact_force_N", "settle_s", "lift_delay_s"):
            as_positive(name, getattr(self, name))
        as_nonnegative("hold_s", self.hold_s)
        if self.model_mu is not None:
            as_positive("model_mu", self.model_mu)

    @property
    def lift_start_s(self) -> float:
        return self.settle_s + self.lift_delay_s

    @property
    def lift_duration_s(self) -> float:
        """Duration of the line (cruise distance + one ramp of 0.1 s)."""
        return self.lift_height_m / LIFT_SPEEDS[self.speed] + 0.1

    @property
    def duration_s(self) -> float:
        return self.lift_start_s + self.lift_duration_s + self.hold_s


def run_quick_lift(
    config: LiftScenarioConfig,
    controller: ControllerSpec | str = "slip_avoidance",
    *,
    meshcat: Meshcat | None = None,
) -> RegulationRun:
    """Run scenario (b) with ``controller`` and score it from the lift's start (``meshcat``:
    an optional visualizer)."""
    spec = ControllerSpec(controller) if isinstance(controller, str) else controller
    c = config
    obj = get_object(c.object_name)
    model, truth = _models(obj, c.grasp_x_m, c.model_mu)
    if spec.name == "constant" and spec.constant_force_N is None:
        # "just sufficient for the weight at rest", with slipping avoidance's 10 % margin
        weight = obj.mass_kg * 9.81
        spec = ControllerSpec(
            "constant", constant_force_N=1.1 * truth.min_grip_force(weight, weight * c.grasp_x_m)
        )
    scenario = grasp_scenario(
        c.object_name, c.grasp_x_m, c.contact_force_N, noise=c.noise, seed=c.seed
    )
    X_WO = scenario.object.X_WO.GetDeterministicValue()
    p = X_WO.translation().copy()
    p[2] = _TABLE_TOP_Z_M + obj.size_m[2] / 2.0 + _CLEARANCE_M
    scenario.object.X_WO = Transform(RigidTransform(X_WO.rotation(), p))
    speed = LIFT_SPEEDS[c.speed]

    def lift(station, context):
        return plan_line(
            station,
            SIDE,
            context,
            [0.0, 0.0, 1.0],
            speed,
            c.lift_duration_s,
            start_time_s=c.lift_start_s,
        )

    loop = build_closed_loop(
        scenario,
        [Phase(spec, c.settle_s)],
        model,
        setup_force_N=c.contact_force_N,
        arm_plan=lift,
        wrench_filter_s=c.wrench_filter_s,
        meshcat=meshcat,
    )
    rec = Recorder(loop, truth)
    start = time.perf_counter()
    loop.advance(c.lift_start_s, callbacks=[rec])
    rec.set_reference()
    loop.advance(c.duration_s, callbacks=[rec])
    wall = time.perf_counter() - start
    trace = rec.to_pandas()
    # the load is on the hand once the table no longer carries it: score from the lift on,
    # the grip ratio only where the hand carries at least half the weight
    scores = score_trace(trace, t_ref_s=c.lift_start_s)
    carried = trace[(trace["t"] > c.lift_start_s) & (trace["gt_f_t_N"] > 0.5 * obj.mass_kg * 9.81)]
    if len(carried):
        scores["mean_grip_force_ratio"] = float(
            carried["grip_measured_N"].mean() / carried["gt_min_grip_N"].mean()
        )
        scores["mean_min_grip_force_N"] = float(carried["gt_min_grip_N"].mean())
    result = RegulationResult(
        scenario="quick_lift",
        controller=spec.name,
        object=c.object_name,
        variant=c.speed,
        seed=c.seed,
        sim_time_s=c.duration_s,
        wall_time_s=wall,
        **scores,
    )
    return RegulationRun(result, trace)
