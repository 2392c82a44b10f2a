"""Score matrices: every controller on scenarios (a), (b) and (d), every object and seed on
scenario (c)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import replace

from affordance.regulation.controller_specs import ControlledSlidingSpec
from affordance.regulation.lift import LiftScenarioConfig, run_quick_lift
from affordance.regulation.pour import PourScenarioConfig, pour_controller, run_pouring
from affordance.regulation.scenarios import (
    PIVOT_GRASPS,
    LoadScenarioConfig,
    PivotScenarioConfig,
    run_increasing_load,
    run_pivoting,
)
from affordance.regulation.score import RegulationResult, ScoreTable

__all__ = [
    "LOAD_CONTROLLERS",
    "POUR_CONTROLLERS",
    "lift_matrix",
    "load_matrix",
    "pivot_table",
    "pour_matrix",
]

#: Controllers scored on scenarios (a) and (b) (the UKF observer variant next to the published
#: observer).
LOAD_CONTROLLERS = (
    "slip_avoidance",
    "slip_avoidance_ukf",
    "gsm_pi",
    "pid",
    "controlled_sliding",
    "constant",
)

#: Controllers scored on scenario (d): the modality for it first.
POUR_CONTROLLERS = ("controlled_sliding", "slip_avoidance", "gsm_pi", "pid", "constant")


def load_matrix(
    config: LoadScenarioConfig | None = None,
    *,
    controllers: Sequence[str] = LOAD_CONTROLLERS,
    variants: Sequence[str] = ("mass", "torque"),
    progress: Callable[[RegulationResult], None] | None = None,
) -> ScoreTable:
    """Scenario (a) for each controller and load variant."""
    base = LoadScenarioConfig() if config is None else config
    table = ScoreTable()
    for variant in variants:
        for name in controllers:
            run = run_increasing_load(replace(base, variant=variant), name)
            table.append(run.result)
            if progress is not None:
                progress(run.result)
    return table


def pivot_table(
    config: PivotScenarioConfig | None = None,
    *,
    objects: Sequence[str] = tuple(PIVOT_GRASPS),
    seeds: Sequence[int] = (0, 1, 2),
    hold: str = "slip_avoidance",
    progress: Callable[[RegulationResult], None] | None = None,
) -> ScoreTable:
    """Scenario (c) for each object and seed ([Bogaard] Table I: three runs per object)."""
    base = PivotScenarioConfig() if config is None else config
    table = ScoreTable()
    for obj in objects:
        for seed in seeds:
            cfg = replace(base, object_name=obj, seed=int(seed), grasp_x_m=None)
            run = run_pivoting(cfg, hold)
            table.append(run.result)
            if progress is not None:
                progress(run.result)
    return table


def lift_matrix(
    config: LiftScenarioConfig | None = None,
    *,
    controllers: Sequence[str] = LOAD_CONTROLLERS,
    speeds: Sequence[str] = ("slow", "fast"),
    progress: Callable[[RegulationResult], None] | None = None,
) -> ScoreTable:
    """Scenario (b) for each controller and arm speed."""
    base = LiftScenarioConfig() if config is None else config
    table = ScoreTable()
    for speed in speeds:
        for name in controllers:
            run = run_quick_lift(replace(base, speed=speed), name)
            table.append(run.result)
            if progress is not None:
                progress(run.result)
    return table


def pour_matrix(
    config: PourScenarioConfig | None = None,
    *,
    controllers: Sequence[str] = POUR_CONTROLLERS,
    progress: Callable[[RegulationResult], None] | None = None,
) -> ScoreTable:
    """Scenario (d) for each controller; controlled sliding also as [Costanzo] publishes it
    (``sliding_margin`` 1, variant ``"rim, margin 1"``)."""
    base = PourScenarioConfig() if config is None else config
    table = ScoreTable()
    specs = [pour_controller(name, base) for name in controllers]
    if "controlled_sliding" in controllers:
        specs.insert(1, ControlledSlidingSpec(margin=1.0))
    for spec in specs:
        result = run_pouring(base, spec).result
        table.append(result)
        if progress is not None:
            progress(result)
    return table
