"""Scenario (d): pouring with rotational slip in the hand ([Vina] Fig. 6).

"The robot exploits the rotational slippage to pour the contents of the cereal box into the
bowl by letting the box rest against an edge of the bowl and allowing it to rotate slightly
in the hand while the manipulator moves upwards" ([Vina] Sec. V).

Set-up (the station's ``pouring`` scenario: the bowl welded on the table, the cereal box in
the left hand).  The box stands upright, held near its top off its mass centre
(``^O x_H = grasp_x_m``, on the side away from the bowl); the bottom face rests, at
``^O x = rim_x_m``, on the top edge of the bowl's wall panel nearest to the robot's left
(the box starts ``clearance_m`` above it and settles onto it while the set-up grip holds).
Gravity pulls the overhanging side of the box down about the grasp axis; the rim carries
it.  When the arm moves straight up, the bottom can stay on the rim only if the box turns in
the hand -- by about ``lift / (rim_x - grasp_x)`` -- its overhanging side dipping into the
bowl (the pour), while the grasp must not let the box slide down (translation).

Controllers: ``controlled_sliding`` ([Costanzo] Eq. 15) is the modality for it; slipping
avoidance (or any other) is the comparison: it fights the rotation (the box then lifts off
the rim or the grip saturates).  Ground truth (scoring only): translation of the box's
material point at the grasp centre in H (``max_slip_m``, should stay ~0), rotation of the
box in the hand about ``x_H`` (``final_rotation_x_rad``, should happen), ``dropped`` (the box
slid more than ``drop_distance_m`` in the hand or the pads lost it), and whether the box
still touched the bowl at the end (``on_rim_at_end``).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import ClassVar

import numpy as np
from pydrake.common.schema import Transform
from pydrake.geometry import Box, Meshcat, SceneGraph
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant

from affordance._validation import as_nonnegative, as_positive
from affordance.regulation.controller_specs import (
    ControlledSlidingSpec,
    ControllerSpec,
    controller_spec,
)
from affordance.regulation.lift import build_lift_loop, record_lift
from affordance.regulation.scenarios import (
    STICTION_TOLERANCE_M_S,
    WRENCH_FILTER_S,
    _models,
    check_model_choice,
)
from affordance.regulation.score import RegulationResult, RegulationRun, score_trace
from affordance.regulation.shaping import LoopStage, check_stages
from affordance.station import SCENARIOS_URL, add_package, load_scenario, object_spec_for
from affordance.world import Step, arrange_grasps

__all__ = [
    "POUR_SLIDING_MARGIN",
    "PourScenarioConfig",
    "bowl_rim_W",
    "pour_controller",
    "pour_scenario",
    "run_pouring",
]

#: Controlled sliding's margin in the pour (``ControlledSlidingSpec.margin``): at 1 ([Costanzo]
#: as published, the translational limit at the static coefficient) the box slides 2 cm down
#: the pads instead of turning; at 2 it turns (docs/experiments/regulation_tuning.md,
#: ``pour_margin``).
POUR_SLIDING_MARGIN = 2.0

_BOWL_X_W = np.array([0.55, 0.12, 0.75])  # the pouring scenario's weld: table (0.75, 0, 0.75)
_RIM_PANEL = "wall_9"  # the panel at -y_W of the bowl (wall_k at 30k degrees)


@dataclass(frozen=True)
class PourScenarioConfig:
    """Scenario (d) settings.

    Attributes
    ----------
    grasp_x_m : float
        ``^O x_H`` of the grasp (the box's mass centre is at ``x_O = 0``).
    rim_x_m : float
        ``x_O`` where the box's bottom face rests on the rim (> ``grasp_x_m``).
    clearance_m : float
        Initial gap between the bottom face and the rim.
    setup_force_N : float
        Grip while the box settles onto the rim.
    lift_speed_m_s, lift_height_m : float
        The arm's straight-up motion (with the station's 0.1 s velocity ramps).
    settle_s, lift_delay_s, hold_s : float
        Set-up, then the controller alone (the box resting on the rim), then the lift, then
        the arm at rest.
    model_mu, learned_model, wrench_filter_s, noise, seed
        As in the other scenarios.
    stages : tuple of LeverFilter, LagCompensation
        The loop's stages (:mod:`affordance.regulation.shaping`; default none: nothing is
        fast here).
    drop_distance_m : float
        Translation in the hand that counts as a drop.
    sliding_margin : float
        Controlled sliding's margin over ``f_t / mu`` when the controller spec leaves it None
        (:data:`POUR_SLIDING_MARGIN`).
    """

    KIND: ClassVar[str] = "pouring"
    grasp_x_m: float = -0.04
    rim_x_m: float = 0.04
    clearance_m: float = 5e-4
    setup_force_N: float = 8.0
    lift_speed_m_s: float = 0.02
    lift_height_m: float = 0.02
    settle_s: float = 0.3
    lift_delay_s: float = 0.5
    hold_s: float = 0.3
    model_mu: float | None = None
    learned_model: str | None = None
    wrench_filter_s: float = WRENCH_FILTER_S
    stages: tuple[LoopStage, ...] = ()
    noise: bool = True
    seed: int = 0
    drop_distance_m: float = 0.02
    sliding_margin: float = POUR_SLIDING_MARGIN

    def __post_init__(self) -> None:
        if not self.rim_x_m > self.grasp_x_m:
            raise ValueError(
                f"rim_x_m ({self.rim_x_m!r}) must be beyond grasp_x_m ({self.grasp_x_m!r}) on "
                "the side of the mass centre"
            )
        for name in (
            "setup_force_N",
            "lift_speed_m_s",
            "lift_height_m",
            "settle_s",
            "lift_delay_s",
            "drop_distance_m",
        ):
            as_positive(name, getattr(self, name))
        as_positive("sliding_margin", self.sliding_margin)
        for name in (
            "clearance_m",
            "hold_s",
            "wrench_filter_s",
        ):
            as_nonnegative(name, getattr(self, name))
        object.__setattr__(self, "stages", check_stages(self.stages))
        check_model_choice(self.model_mu, self.learned_model)

    @property
    def lift_start_s(self) -> float:
        return self.settle_s + self.lift_delay_s

    @property
    def lift_duration_s(self) -> float:
        return self.lift_height_m / self.lift_speed_m_s + 0.1

    @property
    def duration_s(self) -> float:
        return self.lift_start_s + self.lift_duration_s + self.hold_s


def bowl_rim_W() -> np.ndarray:
    """World position of the top edge's midpoint of the bowl panel :data:`_RIM_PANEL` (the
    highest corners of that panel box, from the bowl's SDF through Drake's parser)."""
    plant = MultibodyPlant(0.0)
    sg = SceneGraph()
    plant.RegisterAsSourceForSceneGraph(sg)
    parser = Parser(plant)
    add_package(parser)
    parser.AddModels(url="package://affordance_models/objects/bowl.sdf")
    plant.Finalize()
    inspector = sg.model_inspector()
    for g in inspector.GetAllGeometryIds():
        if inspector.GetName(g).endswith(_RIM_PANEL):
            shape = inspector.GetShape(g)
            if not isinstance(shape, Box):  # pragma: no cover - model changed
                raise ValueError(f"{_RIM_PANEL} is no box")
            X_BG = inspector.GetPoseInFrame(g)
            h = 0.5 * np.array([shape.width(), shape.depth(), shape.height()])
            corners = np.array(
                [
                    X_BG.multiply(h * np.array([sx, sy, sz]))
                    for sx in (-1, 1)
                    for sy in (-1, 1)
                    for sz in (-1, 1)
                ]
            )
            top = corners[np.argsort(corners[:, 2])[-2:]].mean(axis=0)
            return _BOWL_X_W + top
    raise ValueError(f"the bowl has no geometry {_RIM_PANEL!r}")  # pragma: no cover


def pour_scenario(config: PourScenarioConfig, setup_force_N: float):
    """The station's ``pouring`` scenario with the box placed on the rim (module docstring)."""
    c = config
    scenario = load_scenario(SCENARIOS_URL, scenario_name="pouring")
    spec = object_spec_for(scenario.object.name)
    rim = bowl_rim_W()
    X_WO = scenario.object.X_WO.GetDeterministicValue()
    R_WO = X_WO.rotation()
    # the bottom face's point at x_O = rim_x_m sits clearance_m above the rim edge
    p_O_contact = np.array([c.rim_x_m, 0.0, -spec.size_m[2] / 2.0])
    p_WO = rim + np.array([0.0, 0.0, c.clearance_m]) - R_WO.multiply(p_O_contact)
    p_WO[0] = rim[0]  # centred on the panel along the grasp axis
    scenario.object.X_WO = Transform(RigidTransform(R_WO, p_WO))
    arrange_grasps(
        scenario, spec, c.grasp_x_m, setup_force_N=setup_force_N, noise=c.noise,
        sensor_seeds=(c.seed, c.seed), stiction_tolerance_m_s=STICTION_TOLERANCE_M_S,
    )  # fmt: skip
    return scenario


def pour_controller(name: str, config: PourScenarioConfig) -> ControllerSpec:
    """The pour's preset of controller ``name``: controlled sliding at the scenario's
    ``sliding_margin``; the others as published."""
    if name == "controlled_sliding":
        return ControlledSlidingSpec(margin=config.sliding_margin)
    return controller_spec(name)


def run_pouring(
    config: PourScenarioConfig,
    controller: ControllerSpec | str = "controlled_sliding",
    *,
    meshcat: Meshcat | None = None,
) -> RegulationRun:
    """Run scenario (d) with ``controller`` active from the take-over and score it."""
    spec = pour_controller(controller, config) if isinstance(controller, str) else controller
    c = config
    scenario = pour_scenario(c, c.setup_force_N)
    obj = object_spec_for(scenario.object.name)
    model, truth = _models(obj, c.grasp_x_m, c.model_mu, c.learned_model)
    if spec.name == "constant" and spec.force_N is None:
        spec = replace(spec, force_N=c.setup_force_N)

    loop = build_lift_loop(
        scenario, spec, model, c, c.lift_speed_m_s, c.setup_force_N, meshcat=meshcat
    )
    bowl_contact = _BowlContact(loop)
    trace, wall = record_lift(loop, truth, c, [bowl_contact])
    trace["gt_bowl_force_N"] = bowl_contact.values
    scores = score_trace(
        trace, t_ref_s=c.lift_start_s, drop_distance_m=c.drop_distance_m, drop_rotation_rad=np.inf
    )
    after = trace[trace["t"] > c.lift_start_s]
    lost = bool(after["gt_grip_N"].iloc[-1] < 0.1)
    scores["dropped"] = bool(scores["dropped"] or lost)
    result = RegulationResult(
        scenario="pouring",
        controller=spec.name,
        object=obj.name,
        variant=(f"rim, margin {spec.margin:g}" if spec.name == "controlled_sliding" else "rim"),
        seed=c.seed,
        sim_time_s=c.duration_s,
        wall_time_s=wall,
        **scores,
        final_rotation_x_rad=float(after["gt_rotation_x_rad"].iloc[-1]),
        on_rim_at_end=bool(after["gt_bowl_force_N"].iloc[-20:].mean() > 0.05),
    )
    return RegulationRun(result, trace)


class _BowlContact:
    """Observer: total contact force between the held object and the bowl (ground truth)."""

    def __init__(self, loop) -> None:
        self.loop = loop
        plant = loop.station.plant
        self._plant = plant
        self._obj = loop.station.object_body.index()
        self._bowl = plant.GetBodyByName("body", plant.GetModelInstanceByName("bowl")).index()
        self.values: list[float] = []

    def __call__(self, step: Step) -> None:
        plant = self._plant
        pc = plant.GetMyContextFromRoot(step.root)
        results = plant.get_contact_results_output_port().Eval(pc)
        inspector = self.loop.station.scene_graph.model_inspector()
        total = np.zeros(3)
        pair = {self._obj, self._bowl}
        for i in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(i)
            if {info.bodyA_index(), info.bodyB_index()} == pair:
                total += info.contact_force()
        for i in range(results.num_hydroelastic_contacts()):
            info = results.hydroelastic_contact_info(i)
            s = info.contact_surface()
            a = plant.GetBodyFromFrameId(inspector.GetFrameId(s.id_M())).index()
            b = plant.GetBodyFromFrameId(inspector.GetFrameId(s.id_N())).index()
            if {a, b} == pair:
                total += info.F_Ac_W().translational()
        self.values.append(float(np.linalg.norm(total)))
