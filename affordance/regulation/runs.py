"""One regulation run as typed data: a scenario and its controller, from a YAML file.

A run file (``affordance regulate --config FILE``, :func:`load_run_config`) holds::

    scenario:                    # one of the four scenario configs, tagged by kind:
      kind: increasing_load      # increasing_load | quick_lift | pivoting | pouring
      variant: mass              # ... and any of that config's fields (the rest: defaults)
    controller:                  # a complete controller spec (ControllerSpec, kind: tag) ...
      kind: slip_avoidance
    # preset: slip_avoidance     # ... or the scenario's preset of a controller, by name

``controller`` is a full :data:`~affordance.regulation.controller_specs.ControllerSpec`,
used as written; ``preset`` is what ``--controller NAME`` runs (the quick lift's and the
pour's presets, :func:`~affordance.regulation.lift.lift_controller`,
:func:`~affordance.regulation.pour.pour_controller`; the published settings elsewhere).
In the pivoting scenario the controller is the one that holds before the release.  The
file is read by the one typed loader (:mod:`affordance._config`): a wrong key or value is
one line naming the file, the key and what was expected.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, Union

from affordance._config import load_config
from affordance.regulation.controller_specs import CONTROLLER_SPECS, ControllerSpec, controller_spec
from affordance.regulation.lift import LiftScenarioConfig, lift_controller, run_quick_lift
from affordance.regulation.pour import PourScenarioConfig, pour_controller, run_pouring
from affordance.regulation.scenarios import (
    LoadScenarioConfig,
    PivotScenarioConfig,
    run_increasing_load,
    run_pivoting,
)
from affordance.regulation.score import RegulationRun

__all__ = [
    "SCENARIO_CONFIGS",
    "RegulationRunConfig",
    "ScenarioConfig",
    "load_run_config",
    "preset_controller",
    "run_regulation",
]

ScenarioConfig = Union[  # noqa: UP007 - a runtime union the config loader reads
    LoadScenarioConfig, LiftScenarioConfig, PivotScenarioConfig, PourScenarioConfig
]
"""One regulation scenario's config; the tag is its ``KIND``."""

SCENARIO_CONFIGS: dict[str, type] = {c.KIND: c for c in ScenarioConfig.__args__}
"""Scenario config class by scenario name."""

_RUNNERS = {
    "increasing_load": run_increasing_load,
    "quick_lift": run_quick_lift,
    "pivoting": run_pivoting,
    "pouring": run_pouring,
}

ControllerName = Literal[tuple(CONTROLLER_SPECS)]


def preset_controller(scenario: ScenarioConfig, name: str) -> ControllerSpec:
    """The scenario's preset of controller ``name`` (``--controller NAME``)."""
    if isinstance(scenario, LiftScenarioConfig):
        return lift_controller(name, scenario)
    if isinstance(scenario, PourScenarioConfig):
        return pour_controller(name, scenario)
    return controller_spec(name)


@dataclass(frozen=True)
class RegulationRunConfig:
    """A run: ``scenario`` (a tagged scenario config) with ``controller`` (a complete spec)
    or ``preset`` (a controller's name: the scenario's preset of it); exactly one of the two.
    :attr:`spec` is the controller that runs."""

    scenario: ScenarioConfig
    controller: ControllerSpec | None = None
    preset: ControllerName | None = None

    def checked(self, raw, fail) -> RegulationRunConfig:
        """Exactly one of ``controller`` and ``preset`` (the loader's hook)."""
        if (self.controller is None) == (self.preset is None):
            fail(
                "controller" if self.controller is None else "preset",
                "give either controller: (a spec with kind:) or preset: (a controller name)"
                + ("" if self.controller is None else ", not both"),
            )
        return self

    @property
    def spec(self) -> ControllerSpec:
        if self.controller is not None:
            return self.controller
        return preset_controller(self.scenario, self.preset)


def load_run_config(path) -> RegulationRunConfig:
    """The :class:`RegulationRunConfig` of the YAML file ``path`` (module docstring)."""
    return load_config(path, RegulationRunConfig, what="regulation run")


def run_regulation(config: RegulationRunConfig, *, meshcat=None) -> RegulationRun:
    """Run ``config``'s scenario with its controller and score it."""
    runner = _RUNNERS[type(config.scenario).KIND]
    return runner(config.scenario, config.spec, meshcat=meshcat)
