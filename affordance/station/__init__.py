"""The simulated dual-arm station of [Vina] Sec. V (Fig. 1): arms, hands, objects, scenes.

* :mod:`~affordance.station.models` -- the model package ``affordance_models`` (``drake_models/``)
* :mod:`~affordance.station.hardware` -- arm, hands, pads, sensor parameters (the models' source)
* :mod:`~affordance.station.objects` -- objects and their ground-truth friction (sidecars)
* :mod:`~affordance.station.scenario` -- scenario YAML files (typed, ``yaml_load_typed``)
* :mod:`~affordance.station.station` -- :func:`build_station` and :class:`Station`
* :mod:`~affordance.station.control` -- drivers, IK, Cartesian lines and rotations of H
* :mod:`~affordance.station.meshcat` -- optional visualization, offline HTML export
"""

from affordance.station.control import JointPlan, plan_line, plan_rotation, solve_ik
from affordance.station.models import add_package, package_map, package_path
from affordance.station.objects import (
    FrictionPatch,
    ObjectSpec,
    get_object,
    list_objects,
    object_spec_for,
    resolve_object_ref,
)
from affordance.station.scenario import (
    SCENARIOS_URL,
    Scenario,
    ScenarioError,
    dump_scenario,
    load_scenario,
)
from affordance.station.station import Station, StationSide, build_station

__all__ = [
    "SCENARIOS_URL",
    "FrictionPatch",
    "JointPlan",
    "ObjectSpec",
    "Scenario",
    "ScenarioError",
    "Station",
    "StationSide",
    "add_package",
    "build_station",
    "dump_scenario",
    "get_object",
    "list_objects",
    "load_scenario",
    "object_spec_for",
    "package_map",
    "package_path",
    "plan_line",
    "plan_rotation",
    "resolve_object_ref",
    "solve_ik",
]
