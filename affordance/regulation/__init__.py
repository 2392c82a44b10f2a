"""Closed-loop grip regulation in the dual-arm station, scored on ground truth.

* :mod:`~affordance.regulation.grip_model` -- the two sphere pads' virtual limit surface
  (:class:`TwoPadGripModel`): the controllers' bounds and the scoring truth;
* :mod:`~affordance.regulation.learned` -- the controllers' bounds from a learned affordance
  model's lower bound instead (:class:`~affordance.regulation.learned.LearnedGripModel`,
  the scenario configs' ``learned_model``, ``affordance regulate --model``);
* :mod:`~affordance.regulation.systems` -- Drake glue (tared wrench in H, force-mode command,
  servo grip force, the PID's target, the gripper driver's lag compensation);
* :mod:`~affordance.regulation.controller_specs` -- one config per controller, the tagged
  union :data:`ControllerSpec` (:func:`controller_spec` by name);
* :mod:`~affordance.regulation.controllers` -- the controllers (:func:`make_controller`);
* :mod:`~affordance.regulation.closed_loop` -- :func:`build_closed_loop` and the
  ground-truth :class:`Recorder`; :mod:`~affordance.regulation.shaping` -- the loop's
  optional stages (lever filter, lag compensation) as objects;
* :mod:`~affordance.regulation.scenarios` -- (a) :func:`run_increasing_load`, (c)
  :func:`run_pivoting` with their configs; :mod:`~affordance.regulation.lift` -- (b)
  :func:`run_quick_lift`; :mod:`~affordance.regulation.pour` -- (d) :func:`run_pouring`;
* :mod:`~affordance.regulation.score` -- :class:`RegulationResult`, :class:`ScoreTable`;
* :mod:`~affordance.regulation.matrix` -- the score matrices of ``affordance regulate --all``;
* :mod:`~affordance.regulation.runs` -- one run (scenario + controller) as a YAML file
  (``affordance regulate --config``).

Needs pydrake (imported on first use of the scenario functions).
"""

from __future__ import annotations

from affordance.regulation.controller_specs import ControllerSpec, controller_spec
from affordance.regulation.controllers import CONTROLLERS, make_controller
from affordance.regulation.grip_model import TwoPadGripModel
from affordance.regulation.score import RegulationResult, RegulationRun, ScoreTable

__all__ = [
    "CONTROLLERS",
    "ControllerSpec",
    "LiftScenarioConfig",
    "LoadScenarioConfig",
    "PivotScenarioConfig",
    "PourScenarioConfig",
    "RegulationResult",
    "RegulationRun",
    "ScoreTable",
    "TwoPadGripModel",
    "controller_spec",
    "lift_matrix",
    "load_matrix",
    "make_controller",
    "pivot_table",
    "pour_matrix",
    "run_increasing_load",
    "run_pivoting",
    "run_pouring",
    "run_quick_lift",
]

_LAZY = {
    "LoadScenarioConfig": "scenarios",
    "PivotScenarioConfig": "scenarios",
    "run_increasing_load": "scenarios",
    "run_pivoting": "scenarios",
    "LiftScenarioConfig": "lift",
    "run_quick_lift": "lift",
    "lift_matrix": "matrix",
    "load_matrix": "matrix",
    "pivot_table": "matrix",
    "pour_matrix": "matrix",
    "PourScenarioConfig": "pour",
    "run_pouring": "pour",
}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(f"{__name__}.{_LAZY[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
