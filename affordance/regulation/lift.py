"""Scenario (b): quickly lifting an object of unknown weight ([Costanzo] Sec. IV, Figs. 5-6).

The object rests on the table; the left hand grasps it off its mass centre with a small
contact force ([Costanzo]: 1.2 N, "a small force to ensure a contact with the sensor"), the
controller takes over while it still rests, then the arm lifts it straight up by
``lift_height_m`` at ``speed_m_s`` (slow: 0.05 m/s; fast: 0.25 m/s, with the station's
0.1 s velocity ramps that is ~4 m/s^2 of peak acceleration: the inertial load adds to the
weight, [Costanzo]'s "100 % speed override").  The controllers know neither the mass nor when
the lift starts; the grip must follow the wrist load as it appears.  Scored from the lift's
start (slip reference) on, like scenario (a).

The table top is made compliant (hydroelastic, :data:`TABLE_MODULUS_PA`) for these runs: a
rigid box on the rigid table falls back to Drake's point contact, ONE point per box-box pair,
and the box, also held by the light grip, rocks between table and pads at the 650 Hz Nyquist
rate (+-0.03 N m on the wrist, 0.5 N of phantom tangential load, measured) -- a load on the
grasp no real table makes; a compliant top gives a pressure patch and a still object
(+-1e-4 N m).  :func:`compliant_table` does it in the SceneGraph context (model files
untouched).
"""

from __future__ import annotations

import functools
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import ClassVar

from pydrake.common.schema import Transform
from pydrake.geometry import (
    AddCompliantHydroelasticProperties,
    Meshcat,
    ProximityProperties,
    RoleAssign,
)
from pydrake.math import RigidTransform

from affordance._config import ConfigError, load_config
from affordance._validation import as_nonnegative, as_positive
from affordance.regulation.closed_loop import SIDE, Phase, Recorder, build_closed_loop
from affordance.regulation.controller_specs import (
    ConstantSpec,
    ControllerSpec,
    controller_spec,
)
from affordance.regulation.scenarios import (
    WRENCH_FILTER_S,
    _models,
    check_model_choice,
    grasp_scenario,
)
from affordance.regulation.score import RegulationResult, RegulationRun, score_trace
from affordance.regulation.shaping import (
    LagCompensation,
    LeverFilter,
    LoopStage,
    check_stages,
    find_stage,
)
from affordance.regulation.systems import grasp_torsion_noise_std_Nm
from affordance.station import object_spec_for, plan_line
from affordance.world import scale_arm_gains

__all__ = [
    "ARM_STIFFNESS_SCALE",
    "LAG_COMPENSATION_S",
    "LEVER_FILTER_S",
    "LIFT_GSM_GRIP",
    "LIFT_SPEEDS",
    "LIFT_STAGES",
    "PRESETS_PATH",
    "SLIP_HOLD_NOISE_SIGMAS",
    "SLIP_OBSERVER_FILTER_S",
    "SLIP_RELEASE_S",
    "SLIP_STATIC_FILTER_S",
    "SLIP_TRANSIENT_HOLD_S",
    "SLIP_TRANSIENT_SIGMAS",
    "TABLE_MODULUS_PA",
    "LiftScenarioConfig",
    "compliant_table",
    "lift_controller",
    "lift_presets",
    "run_quick_lift",
]

#: Arm speeds of the two lifts, m/s.
LIFT_SPEEDS = {"slow": 0.05, "fast": 0.25}

#: Response time the gripper driver's lag compensation gives the grip in the lift runs (s;
#: :mod:`affordance.control.actuator`): the finger servo alone lags the command by 25-55 ms,
#: longer than the 15-20 ms in which the lift moves the weight from the table to the hand.
LAG_COMPENSATION_S = 0.004

#: Joint stiffness of the lifting arm in the lift runs over the station's default (kp times
#: this, kd times its square root; default 4).  Why: the default impedance, made for the
#: training procedures' slow pushes, lets the hand lag and shake off the fast lift's line, and
#: the wrist reads that shake.  Measurements: docs/experiments/regulation_tuning.md
#: (``arm_stiffness``).
ARM_STIFFNESS_SCALE = 4.0

#: Time constant of the low-pass on the torsion's lever term in the lift runs, s (default
#: 3 ms; :class:`~affordance.regulation.systems.HandWrenchSystem` ``lever_filter_s``), for
#: every controller alike.  Why: the moment of the force over the 0.12 m from the sensor
#: carries nearly all of the torsion's noise (3 ms leaves 2.2 of 4.25 mN m); longer filters
#: lag real load.  Measurements: docs/experiments/regulation_tuning.md (``lever_filter``).
LEVER_FILTER_S = 0.003

LIFT_STAGES = (LeverFilter(LEVER_FILTER_S), LagCompensation(LAG_COMPENSATION_S))
"""The quick lift's loop stages (:mod:`affordance.regulation.shaping`): the lever filter and
the lag compensation above."""

PRESETS_PATH = Path(__file__).with_name("quick_lift_presets.yaml")
"""The quick lift's controller presets: a YAML file of per-controller configs (``kind:``),
read by the typed configuration loader (:mod:`affordance._config`)."""


@functools.cache
def lift_presets() -> dict[str, ControllerSpec]:
    """The quick lift's controller presets by controller name (:data:`PRESETS_PATH`)."""
    presets = load_config(PRESETS_PATH, dict[str, ControllerSpec], what="controller presets")
    for name, spec in presets.items():
        if spec.name != name:
            raise ConfigError(f"{PRESETS_PATH}: {name}: the preset of {name} is a {spec.name}")
    return presets


# The quick lift's slipping-avoidance and GSM PI settings, from the presets (docstrings there;
# the measurements: docs/experiments/regulation_tuning.md, ``lift_hold`` and ``gsm_grip``).
_HOLD = lift_presets()["slip_avoidance"].hold
SLIP_RELEASE_S = _HOLD.release_time_constant_s
SLIP_OBSERVER_FILTER_S = lift_presets()["slip_avoidance"].observer_filter_s
SLIP_STATIC_FILTER_S = _HOLD.static_filter_s
SLIP_TRANSIENT_SIGMAS = _HOLD.gate.sigmas
SLIP_TRANSIENT_HOLD_S = _HOLD.gate.hold_s
SLIP_HOLD_NOISE_SIGMAS = _HOLD.noise_sigmas
LIFT_GSM_GRIP = lift_presets()["gsm_pi"].grip

#: Hydroelastic modulus of the table top in the lift runs (Pa): stiff (the object sinks
#: ~10 um into it) but a patch, not one point, carries the resting object.
TABLE_MODULUS_PA = 1e7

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
        Grip while the object rests and the controller's start ([Costanzo]: 1.2 N).
    settle_s, lift_delay_s, hold_s : float
        Set-up on the table, then the controller alone on the resting object, then the lift,
        then the object held up.
    model_mu : float or None
        Controllers' friction coefficient (None: the object's nominal one at the grasp).
    learned_model : str or None
        Path of a saved affordance model (``affordance fit``): the controllers' bounds are
        its lower bound at the grasp pose (:class:`~affordance.regulation.learned.
        LearnedGripModel`) instead of the pads' model at ``model_mu``.
    arm_stiffness_scale : float
        The left arm's joint stiffness over the station's default (kp times this, kd times
        its square root; 1: the default; :data:`ARM_STIFFNESS_SCALE`).
    stages : tuple of LeverFilter, LagCompensation
        The loop's stages (:mod:`affordance.regulation.shaping`; default :data:`LIFT_STAGES`,
        for every controller alike; ``()``: the station as it is).
    inertia_compensation : bool
        Remove the hand's own inertia from the wrench the controllers see
        (:class:`~affordance.regulation.inertia.HandInertiaSystem`; default False).  Why off:
        the hand's inertia on the wrist is margin the fast lift-off uses (measurements:
        docs/experiments/regulation_tuning.md).
    noise, seed
        Wrist-sensor noise and its seed.
    """

    KIND: ClassVar[str] = "quick_lift"
    object_name: str = "uniform_box"
    grasp_x_m: float = 0.03
    speed: str = "slow"
    lift_height_m: float = 0.08
    contact_force_N: float = 1.2
    settle_s: float = 0.2
    lift_delay_s: float = 0.2
    hold_s: float = 0.5
    model_mu: float | None = None
    learned_model: str | None = None
    wrench_filter_s: float = WRENCH_FILTER_S
    arm_stiffness_scale: float = ARM_STIFFNESS_SCALE
    stages: tuple[LoopStage, ...] = LIFT_STAGES
    inertia_compensation: bool = False
    noise: bool = True
    seed: int = 0

    def __post_init__(self) -> None:
        as_nonnegative("wrench_filter_s", self.wrench_filter_s)
        object.__setattr__(self, "stages", check_stages(self.stages))
        if self.speed not in LIFT_SPEEDS:
            raise ValueError(f"speed must be one of {', '.join(LIFT_SPEEDS)}, got {self.speed!r}")
        for name in (
            "lift_height_m",
            "contact_force_N",
            "settle_s",
            "lift_delay_s",
            "arm_stiffness_scale",
        ):
            as_positive(name, getattr(self, name))
        as_nonnegative("hold_s", self.hold_s)
        check_model_choice(self.model_mu, self.learned_model)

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


def build_lift_loop(
    scenario,
    spec: ControllerSpec,
    model,
    config,
    speed_m_s: float,
    setup_force_N: float,
    *,
    inertia_compensation: bool = False,
    meshcat: Meshcat | None = None,
):
    """The closed loop of a lifting scenario: ``spec`` grips from ``config.settle_s``, the
    left arm lifts H straight up at ``speed_m_s`` for ``config.lift_duration_s`` from
    ``config.lift_start_s``, on the compliant table (:func:`compliant_table`).  ``config``
    also gives ``wrench_filter_s`` and the loop's ``stages`` (the quick lift's and the
    pour's configs both do)."""

    def lift(station, context):
        return plan_line(
            station,
            SIDE,
            context,
            [0.0, 0.0, 1.0],
            speed_m_s,
            config.lift_duration_s,
            start_time_s=config.lift_start_s,
        )

    loop = build_closed_loop(
        scenario,
        [Phase(spec, config.settle_s)],
        model,
        setup_force_N=setup_force_N,
        arm_plan=lift,
        wrench_filter_s=config.wrench_filter_s,
        stages=config.stages,
        inertia_compensation=inertia_compensation,
        meshcat=meshcat,
    )
    compliant_table(loop)
    return loop


def record_lift(loop, truth, config, observers=()):
    """Run ``loop`` to ``config.duration_s`` with a :class:`Recorder` (slip reference at
    ``config.lift_start_s``) and ``observers``; returns ``(trace, wall time s)``."""
    rec = Recorder(loop, truth)
    steps = [rec, *observers]
    start = time.perf_counter()
    loop.advance(config.lift_start_s, steps)
    rec.set_reference()
    loop.advance(config.duration_s, steps)
    return rec.to_pandas(), time.perf_counter() - start


def lift_controller(name: str, config: LiftScenarioConfig) -> ControllerSpec:
    """The quick lift's preset of controller ``name`` (:func:`lift_presets`; a controller
    without one as published); the hold's gate counts in the lever-filtered torsion's noise
    (:func:`~affordance.regulation.systems.grasp_torsion_noise_std_Nm`) when
    ``config.stages`` hold a :class:`~affordance.regulation.shaping.LeverFilter`."""
    spec = lift_presets().get(name) or controller_spec(name)
    hold = getattr(spec, "hold", None)
    lever = find_stage(config.stages, LeverFilter)
    if hold is not None and lever is not None:
        std = grasp_torsion_noise_std_Nm(lever.time_constant_s)
        spec = replace(spec, hold=replace(hold, noise_std_tau_n_Nm=std))
    return spec


def run_quick_lift(
    config: LiftScenarioConfig,
    controller: ControllerSpec | str = "slip_avoidance",
    *,
    meshcat: Meshcat | None = None,
) -> RegulationRun:
    """Run scenario (b) with ``controller`` and score it from the lift's start (``meshcat``:
    an optional visualizer)."""
    spec = lift_controller(controller, config) if isinstance(controller, str) else controller
    c = config
    obj = object_spec_for(c.object_name)
    model, truth = _models(obj, c.grasp_x_m, c.model_mu, c.learned_model)
    if spec.name == "constant" and spec.force_N is None:
        # "just sufficient for the weight at rest", with slipping avoidance's 10 % margin
        weight = obj.mass_kg * 9.81
        spec = ConstantSpec(force_N=1.1 * truth.min_grip_force(weight, weight * c.grasp_x_m))
    scenario = grasp_scenario(
        c.object_name, c.grasp_x_m, c.contact_force_N, noise=c.noise, seed=c.seed
    )
    scale_arm_gains(scenario, c.arm_stiffness_scale, [SIDE])
    X_WO = scenario.object.X_WO.GetDeterministicValue()
    p = X_WO.translation().copy()
    p[2] = _TABLE_TOP_Z_M + obj.size_m[2] / 2.0 + _CLEARANCE_M
    scenario.object.X_WO = Transform(RigidTransform(X_WO.rotation(), p))
    loop = build_lift_loop(
        scenario,
        spec,
        model,
        c,
        LIFT_SPEEDS[c.speed],
        c.contact_force_N,
        inertia_compensation=c.inertia_compensation,
        meshcat=meshcat,
    )
    trace, wall = record_lift(loop, truth, c)
    # the load is on the hand once the table no longer carries it: score from the lift on,
    # the grip ratio only where the hand carries at least half the weight
    scores = score_trace(trace, t_ref_s=c.lift_start_s)
    carried = trace[(trace["t"] > c.lift_start_s) & (trace["gt_f_t_N"] > 0.5 * obj.mass_kg * 9.81)]
    if len(carried):
        scores["mean_grip_force_ratio"] = float(
            carried["gt_grip_N"].mean() / carried["gt_min_grip_N"].mean()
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


def compliant_table(loop, modulus_Pa: float = TABLE_MODULUS_PA) -> int:
    """Make the station table's collision geometries compliant-hydroelastic in the loop's
    SceneGraph CONTEXT (friction and dissipation kept; the model files are untouched);
    returns how many geometries changed (0: the scenario has no table)."""
    station = loop.station
    plant, sg = station.plant, station.scene_graph
    if not plant.HasModelInstanceNamed("table"):
        return 0
    table = plant.GetModelInstanceByName("table")
    inspector = sg.model_inspector()
    sgc = sg.GetMyMutableContextFromRoot(loop.root_context)
    n = 0
    for index in plant.GetBodyIndices(table):
        for g in plant.GetCollisionGeometriesForBody(plant.get_body(index)):
            old = inspector.GetProximityProperties(g)
            props = ProximityProperties()
            for name in ("coulomb_friction", "hunt_crossley_dissipation"):
                if old.HasProperty("material", name):
                    props.AddProperty("material", name, old.GetProperty("material", name))
            hint = 0.02
            if old.HasProperty("hydroelastic", "resolution_hint"):
                hint = old.GetProperty("hydroelastic", "resolution_hint")
            AddCompliantHydroelasticProperties(hint, float(modulus_Pa), props)
            sg.AssignRole(sgc, plant.get_source_id(), g, props, RoleAssign.kReplace)
            n += 1
    return n
