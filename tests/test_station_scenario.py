"""Scenario YAML: typed loading, round trip, defaults, and errors that name the file and key."""

from __future__ import annotations

import pytest

pytest.importorskip("pydrake")

from affordance.station import (
    SCENARIOS_URL,
    Scenario,
    ScenarioError,
    build_station,
    dump_scenario,
    load_scenario,
)

pytestmark = pytest.mark.drake

NAMES = ["empty", "uniform_box", "label_box", "label_box_fast", "cereal_box", "pouring"]
BASE = """
directives:
- add_directives:
    file: package://affordance_models/scenarios/dual_arm.dmd.yaml
- add_directives:
    file: package://affordance_models/scenarios/left_hand.dmd.yaml
"""


@pytest.mark.parametrize("name", NAMES)
def test_round_trip(name) -> None:
    scenario = load_scenario(SCENARIOS_URL, scenario_name=name)
    text = dump_scenario(scenario)
    again = load_scenario(text)
    assert dump_scenario(again) == text
    assert again.source == scenario.source == f"{SCENARIOS_URL}[{name}]"


def test_defaults_of_the_plant_and_the_sides() -> None:
    scenario = load_scenario(SCENARIOS_URL, scenario_name="empty")
    config = scenario.plant_config
    assert config.time_step == pytest.approx(1.0 / 650.0)
    assert config.contact_model == "hydroelastic_with_fallback"
    assert config.discrete_contact_approximation == "lagged"
    assert {k: (s.arm, s.hand) for k, s in scenario.sides.items()} == {
        "left": ("iiwa_left", "hand_left"),
        "right": ("iiwa_right", "wsg_right"),
    }
    assert all(s.ft_sensor.rate_hz == 650.0 for s in scenario.sides.values())
    assert Scenario().sides["left"].arm_driver.kp is not Scenario().sides["left"].arm_driver.kp


def test_yaml_keys_merge_into_the_default_sides() -> None:
    scenario = load_scenario(BASE + "sides: {left: {gripper_driver: {kd_N_s_per_m: 300.0}}}")
    assert scenario.sides["left"].gripper_driver.kd_N_s_per_m == 300.0
    assert scenario.sides["left"].arm == "iiwa_left"
    assert scenario.sides["right"].hand == "wsg_right"


def test_syntax_error_names_the_file_and_line(tmp_path) -> None:
    path = tmp_path / "broken.scenarios.yaml"
    path.write_text(BASE + "object: {name: uniform_box\n")
    with pytest.raises(ScenarioError, match=r"broken\.scenarios\.yaml: YAML syntax error") as err:
        load_scenario(path)
    assert "line" in str(err.value)


def test_unknown_object_names_the_file_and_key(tmp_path) -> None:
    path = tmp_path / "bad_object.yaml"
    path.write_text(BASE + "object: {name: teapot}\n")
    with pytest.raises(
        ScenarioError, match=r"bad_object\.yaml: object\.name: unknown object 'teapot'"
    ):
        load_scenario(path)


@pytest.mark.parametrize(
    ("yaml", "message"),
    [
        ("sides: {left: {arm: iiwa_lft}}", r"sides\.left\.arm: unknown model 'iiwa_lft'"),
        ("sides: {left: {arm_drivr: {}}}", r"sides\.left\.arm_drivr: unknown key"),
        ("plant_config: {time_stp: 0.001}", r"plant_config\.time_stp: unknown key"),
        ("plant_config: {time_step: fast}", r"plant_config\.time_step: expected a number"),
        ("sides: {right: {arm_driver: {kp: [1, a]}}}", r"arm_driver\.kp\[1\]: expected a"),
        (
            "sides: {left: {grasp: {X_OH: {translation: [0, 0, 0]}}}}",
            r"sides\.left\.grasp: the scenario has no object",
        ),
        ("sides: {left: {arm_driver: {kp: [1, 2]}}}", r"sides\.left\.arm_driver: kp and kd"),
    ],
)
def test_bad_keys_and_names(yaml, message) -> None:
    with pytest.raises(ScenarioError, match=message):
        load_scenario(BASE + yaml)


def test_unknown_weld_parent_names_the_directive() -> None:
    text = BASE + "- add_weld: {parent: iiwa_lft::flange, child: table::body}\n"
    with pytest.raises(ScenarioError, match=r"directives\[\d+\]\.add_weld\.parent: unknown model"):
        load_scenario(text)


def test_missing_files_and_scenarios() -> None:
    with pytest.raises(ScenarioError, match="no scenario named 'nope'"):
        load_scenario(SCENARIOS_URL, scenario_name="nope")
    with pytest.raises(ScenarioError, match="not found"):
        load_scenario("package://affordance_models/scenarios/missing.yaml")
    text = "directives:\n- add_model: {name: x, file: package://affordance_models/no.sdf}\n"
    with pytest.raises(ScenarioError, match=r"directives"):
        load_scenario(text)


def test_build_errors_name_the_scenario() -> None:
    text = BASE + "- add_frame: {name: f, X_PF: {base_frame: iiwa_left::no_such_link}}\n"
    scenario = load_scenario(text)
    with pytest.raises(ScenarioError, match=r"<string>: directives: .*no_such_link"):
        build_station(scenario)
