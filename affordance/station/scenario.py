"""Scenario files of the dual-arm station: typed dataclasses loaded with ``yaml_load_typed``.

A scenario (see ``drake_models/scenarios/station.scenarios.yaml``) holds Drake model
directives, the plant configuration, the two *sides* of the robot (arm, hand, their
drivers, the wrist F/T sensor, an optional initial grasp) and the object to place::

    scenario = load_scenario("package://affordance_models/scenarios/station.scenarios.yaml",
                             scenario_name="uniform_box")

Errors name the file and the key: YAML syntax errors, unknown keys, unknown model names in
the directives or the sides, unknown objects (:class:`ScenarioError`).
"""

import collections.abc
import dataclasses as dc
import os
import types
import typing
from pathlib import Path

from pydrake.common.schema import Transform
from pydrake.common.yaml import yaml_dump_typed, yaml_load_data, yaml_load_typed
from pydrake.multibody.parsing import FlattenModelDirectives, ModelDirective, ModelDirectives
from pydrake.multibody.plant import MultibodyPlantConfig

from affordance.station.models import package_map, resolve_url
from affordance.station.objects import list_objects, resolve_object_ref

__all__ = [
    "ArmDriver",
    "FtSensor",
    "Grasp",
    "GripperDriver",
    "ObjectPlacement",
    "Scenario",
    "ScenarioError",
    "Side",
    "dump_scenario",
    "load_scenario",
    "validate_scenario",
]

#: Default path of the station's scenarios.
SCENARIOS_URL = "package://affordance_models/scenarios/station.scenarios.yaml"


class ScenarioError(ValueError):
    """A scenario is malformed; the message names the file and the key."""


@dc.dataclass
class ArmDriver:
    """Joint impedance of an arm: Drake's implicit PD on every actuator (gains per joint,
    N m/rad and N m s/rad, honoured by the lagged/similar/SAP solvers) plus gravity
    compensation of the arm and its hand as feedforward torque."""

    kp: list[float] = dc.field(default_factory=lambda: [3000, 3000, 1500, 1500, 500, 300, 150])
    kd: list[float] = dc.field(default_factory=lambda: [120, 120, 60, 60, 20, 12, 6])
    gravity_compensation: bool = True
    gravity_period_s: float = 10.0 / 650.0  # the feedforward is refreshed at 65 Hz


@dc.dataclass
class GripperDriver:
    """Force-limited finger servo of a coupled two-finger hand.

    Each finger's actuator runs Drake's implicit velocity servo ``u = kd (v_d - v)`` with
    ``v_d = clip(position_gain (q_target - q), -f_max / kd, f_max / kd)``: far from the
    target it moves at ``f_max / kd``; stalled on an object it presses with exactly
    ``f_max`` (force mode = target width 0).
    """

    kd_N_s_per_m: float = 200.0
    position_gain_per_s: float = 40.0


@dc.dataclass
class FtSensor:
    """The 650 Hz wrist sensor of a side (:func:`affordance.sim.ft_sensor.add_wrist_ft_sensor`)."""

    enabled: bool = True
    rate_hz: float = 650.0
    noise: bool = True  # ATI Mini45-like noise, bias and quantization; False: noiseless
    seed: int = 0


@dc.dataclass
class Grasp:
    """An initial grasp: the arm is placed (by IK) with its hand frame H at ``X_WO X_OH``.

    ``width_m`` is the initial gap between the pads (default: the object's thickness at the
    grasp plus 2 mm).
    """

    X_OH: Transform = dc.field(default_factory=Transform)
    width_m: typing.Optional[float] = None  # noqa: UP045 (yaml_load_typed needs Optional)


@dc.dataclass
class Side:
    """One arm of the robot with its hand (both model instances in the directives)."""

    arm: str = ""
    hand: str = ""
    arm_driver: ArmDriver = dc.field(default_factory=ArmDriver)
    gripper_driver: GripperDriver = dc.field(default_factory=GripperDriver)
    ft_sensor: FtSensor = dc.field(default_factory=FtSensor)
    grasp: typing.Optional[Grasp] = None  # noqa: UP045


@dc.dataclass
class ObjectPlacement:
    """The object to add (an :mod:`affordance.station.objects` name; empty: none)."""

    name: str = ""
    X_WO: Transform = dc.field(default_factory=Transform)


def _default_plant_config() -> MultibodyPlantConfig:
    return MultibodyPlantConfig(
        time_step=1.0 / 650.0,
        contact_model="hydroelastic_with_fallback",
        discrete_contact_approximation="lagged",
    )


def _default_sides() -> dict[str, Side]:
    return {
        "left": Side(arm="iiwa_left", hand="hand_left"),
        "right": Side(arm="iiwa_right", hand="wsg_right"),
    }


@dc.dataclass
class Scenario:
    """A scene of the station: directives, plant config, sides and the object.

    ``source`` names where the scenario came from (set by :func:`load_scenario`); it is used
    in error messages only.
    """

    source: str = ""
    directives: list[ModelDirective] = dc.field(default_factory=list)
    plant_config: MultibodyPlantConfig = dc.field(default_factory=_default_plant_config)
    sides: dict[str, Side] = dc.field(default_factory=_default_sides)
    object: ObjectPlacement = dc.field(default_factory=ObjectPlacement)


def _is_filename(arg) -> bool:
    if isinstance(arg, os.PathLike):
        return True
    s = str(arg)
    return "\n" not in s and (s.startswith("package://") or s.endswith((".yaml", ".yml")))


#: Shipped objects with a scene of their own in :data:`SCENARIOS_URL`; every other box
#: (shipped or yours) is placed in the uniform box's scene.
OBJECT_SCENES = ("uniform_box", "label_box", "cereal_box")


def object_scenario(ref: str, *, fast_pad_mesh: bool = False) -> "tuple[Scenario, typing.Any]":
    """The station scene holding the object ``ref`` (a shipped name or your model's path)
    and the object's spec.

    The object's own scene when it has one (:data:`OBJECT_SCENES`), else the uniform box's
    with the object in its place (``scenario.object.name`` is then the resolved sidecar
    path of your model, or the shipped name).  ``fast_pad_mesh``: the left hand with the
    level-1 pad mesh (the ``label_box_fast`` scene's hand).
    """
    obj = resolve_object_ref(ref)
    shipped = obj.sidecar is None
    template = obj.name if shipped and obj.name in OBJECT_SCENES else "uniform_box"
    if fast_pad_mesh and template == "label_box":
        template = "label_box_fast"
    scenario = load_scenario(SCENARIOS_URL, scenario_name=template)
    if fast_pad_mesh and template != "label_box_fast":
        scenario.directives = load_scenario(
            SCENARIOS_URL, scenario_name="label_box_fast"
        ).directives
    scenario.object.name = obj.name if shipped else str(obj.sidecar)
    return scenario, obj.spec


def load_scenario(
    path_or_data: "str | os.PathLike", *, scenario_name: str | None = None
) -> Scenario:
    """Load a :class:`Scenario` from a YAML file (path or ``package://`` URL) or a YAML string.

    ``scenario_name`` picks a top-level key of the document.  The result is validated
    (:func:`validate_scenario`); every error is a :class:`ScenarioError` naming the file.
    """
    if _is_filename(path_or_data):
        url = str(path_or_data)
        try:
            filename = resolve_url(url)
        except ValueError as exc:
            raise ScenarioError(str(exc)) from None
        source, kwargs = url, {"filename": filename}
    else:
        source, kwargs = "<string>", {"data": str(path_or_data)}
    where = f"{source}[{scenario_name}]" if scenario_name else source
    try:
        raw = yaml_load_data(
            Path(kwargs["filename"]).read_text() if "filename" in kwargs else kwargs["data"]
        )
    except Exception as exc:  # yaml syntax errors carry line and column
        raise ScenarioError(f"{source}: YAML syntax error: {exc}") from None
    if scenario_name is not None and (not isinstance(raw, dict) or scenario_name not in raw):
        known = (
            ", ".join(sorted(k for k in raw if isinstance(raw, dict)))
            if isinstance(raw, dict)
            else ""
        )
        raise ScenarioError(f"{source}: no scenario named {scenario_name!r} (available: {known})")
    node = raw[scenario_name] if scenario_name is not None else raw
    try:
        scenario = yaml_load_typed(
            schema=Scenario, child_name=scenario_name, defaults=Scenario(), **kwargs
        )
    except Exception as exc:
        found = _locate_problem(node, Scenario)
        detail = f"{found[0]}: {found[1]}" if found else str(exc)
        raise ScenarioError(f"{where}: {detail} ({type(exc).__name__}: {exc})") from None
    if not scenario.source:
        scenario.source = where
    validate_scenario(scenario)
    return scenario


def dump_scenario(scenario: Scenario) -> str:
    """The YAML text of ``scenario`` (``load_scenario(dump_scenario(s))`` round-trips)."""
    return yaml_dump_typed(scenario, schema=Scenario)


def _fields(schema) -> dict | None:
    if dc.is_dataclass(schema):
        return {f.name: f.type for f in dc.fields(schema)}
    fields = getattr(schema, "__fields__", None)
    return {f.name: f.type for f in fields} if fields is not None else None


def _locate_problem(node, schema, path: str = "") -> tuple[str, str] | None:
    """``(dotted key, reason)`` of the first unknown key or non-numeric number in ``node``."""
    origin, args = typing.get_origin(schema), typing.get_args(schema)
    if origin in (typing.Union, types.UnionType):
        tag = node.get("_tag", "") if isinstance(node, dict) else ""
        for arg in args:
            if arg is not type(None) and (not tag or tag.endswith(getattr(arg, "__name__", ""))):
                return _locate_problem(node, arg, path)
        return None
    if origin is list and isinstance(node, list):
        for i, item in enumerate(node):
            found = _locate_problem(item, args[0], f"{path}[{i}]")
            if found:
                return found
        return None
    if origin in (dict, collections.abc.Mapping) and isinstance(node, dict):
        for k, v in node.items():
            found = _locate_problem(v, args[1], f"{path}.{k}" if path else str(k))
            if found:
                return found
        return None
    if schema in (float, int) and (isinstance(node, str | bool) or node is None):
        return path, f"expected a number, got {node!r}"
    fields = _fields(schema) if isinstance(schema, type) else None
    if fields is None or not isinstance(node, dict):
        return None
    for k, v in node.items():
        if k == "_tag":
            continue
        sub = f"{path}.{k}" if path else str(k)
        if k not in fields:
            return sub, f"unknown key (known: {', '.join(fields)})"
        found = _locate_problem(v, fields[k], sub)
        if found:
            return found
    return None


def validate_scenario(scenario: Scenario) -> Scenario:
    """Check model names, files and the object; raise :class:`ScenarioError` naming the key."""
    where = scenario.source or "<scenario>"
    try:
        flat = FlattenModelDirectives(
            ModelDirectives(directives=scenario.directives), package_map()
        )
    except Exception as exc:
        raise ScenarioError(f"{where}: directives: {exc}") from None
    models = ["world"]
    for i, d in enumerate(flat.directives):
        if d.add_model is not None:
            try:
                resolve_url(d.add_model.file)
            except ValueError as exc:
                raise ScenarioError(f"{where}: directives[{i}].add_model.file: {exc}") from None
            models.append(d.add_model.name)
        if d.add_weld is not None:
            for key in ("parent", "child"):
                name = getattr(d.add_weld, key)
                model = name.split("::")[0] if "::" in name else "world"
                if model not in models:
                    raise ScenarioError(
                        f"{where}: directives[{i}].add_weld.{key}: unknown model {model!r} in "
                        f"{name!r} (models so far: {', '.join(models)})"
                    )
    for side_name, side in scenario.sides.items():
        for key in ("arm", "hand"):
            name = getattr(side, key)
            if name not in models:
                raise ScenarioError(
                    f"{where}: sides.{side_name}.{key}: unknown model {name!r} "
                    f"(models: {', '.join(models[1:])})"
                )
        if len(side.arm_driver.kp) != 7 or len(side.arm_driver.kd) != 7:
            raise ScenarioError(f"{where}: sides.{side_name}.arm_driver: kp and kd need 7 gains")
        if side.grasp is not None and not scenario.object.name:
            raise ScenarioError(f"{where}: sides.{side_name}.grasp: the scenario has no object")
    name = scenario.object.name
    if name and name not in list_objects() and not _is_sidecar(name):
        raise ScenarioError(
            f"{where}: object.name: unknown object {name!r} "
            f"(known: {', '.join(list_objects())}, or the path of your model's sidecar .yaml)"
        )
    return scenario


def _is_sidecar(name: str) -> bool:
    """Does ``name`` point at an object sidecar (``.yaml``) or an SDF file with one?"""
    path = Path(name).expanduser()
    if path.suffix.lower() == ".sdf":
        path = path.with_suffix(".yaml")
    return path.suffix.lower() in (".yaml", ".yml") and path.is_file()
