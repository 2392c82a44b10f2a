"""A regulation run as a YAML file (regulation.runs, ``affordance regulate --config``)."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest
from typer.testing import CliRunner

from affordance._config import ConfigError
from affordance.cli import app
from affordance.regulation import controller_spec
from affordance.regulation.controller_specs import ControlledSlidingSpec, SlipAvoidanceSpec
from affordance.regulation.lift import LIFT_STAGES, LiftScenarioConfig, lift_controller
from affordance.regulation.pour import PourScenarioConfig
from affordance.regulation.runs import load_run_config
from affordance.regulation.scenarios import LoadScenarioConfig, PivotScenarioConfig
from affordance.regulation.shaping import LagCompensation, LeverFilter, with_stage

EXAMPLE = Path(__file__).resolve().parents[1] / "docs" / "examples" / "regulate_load_mass.yaml"


def test_the_shipped_example_is_the_matrix_row_it_names() -> None:
    """docs/examples/regulate_load_mass.yaml is the row "slip_avoidance, mass" of the matrix:
    the scenario's defaults and the published controller (benchmarks/bench_regulation.py)."""
    run = load_run_config(EXAMPLE)
    assert run.scenario == LoadScenarioConfig(variant="mass")
    assert run.spec == controller_spec("slip_avoidance") == SlipAvoidanceSpec()


@pytest.mark.parametrize(
    ("text", "scenario", "spec"),
    [
        (
            "scenario: {kind: quick_lift, speed: fast}\npreset: slip_avoidance\n",
            LiftScenarioConfig(speed="fast"),
            lift_controller("slip_avoidance", LiftScenarioConfig(speed="fast")),
        ),
        (  # the loop's stages as tagged objects; without the lever filter the preset's hold
            # counts in the unfiltered torsion's noise
            "scenario:\n  kind: quick_lift\n  stages: [{kind: lag_compensation, "
            "time_constant_s: 0.004}]\npreset: slip_avoidance\n",
            LiftScenarioConfig(stages=with_stage(LIFT_STAGES, LeverFilter, None)),
            lift_controller("slip_avoidance", LiftScenarioConfig(stages=(LagCompensation(0.004),))),
        ),
        (
            "scenario: {kind: pivoting, object_name: label_box, seed: 2, release: ramp}\n"
            "controller: {kind: gsm_pi, setpoint: 0.2}\n",
            PivotScenarioConfig(object_name="label_box", seed=2, release="ramp"),
            controller_spec("gsm_pi", setpoint=0.2),
        ),
        (
            "scenario: {kind: pouring}\npreset: controlled_sliding\n",
            PourScenarioConfig(),
            ControlledSlidingSpec(margin=2.0),
        ),
    ],
)
def test_run_files_load_scenario_and_controller(tmp_path, text, scenario, spec) -> None:
    path = tmp_path / "run.yaml"
    path.write_text(text)
    run = load_run_config(path)
    assert run.scenario == scenario and run.spec == spec


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("scenario: {kind: lift}\npreset: pid\n", "scenario.kind: unknown kind 'lift'"),
        ("scenario: {kind: pouring}\n", "controller: give either controller:"),
        (
            "scenario: {kind: pouring}\npreset: pid\ncontroller: {kind: pid}\n",
            "preset: give either controller: .* not both",
        ),
        ("scenario: {kind: pouring}\npreset: magic\n", "preset: expected 'gsm_pi'"),
        (
            "scenario: {kind: increasing_load, variant: heat}\npreset: pid\n",
            "scenario: variant must be 'mass' or 'torque'",
        ),
        (
            "scenario: {kind: increasing_load}\ncontroller: {kind: pid, margin: 2}\n",
            r"controller\.margin: unknown field",
        ),
        (  # the old flat form of the loop's stages
            "scenario: {kind: quick_lift, lever_filter_s: 0.003}\npreset: pid\n",
            r"scenario\.lever_filter_s: unknown field",
        ),
        (
            "scenario:\n  kind: quick_lift\n  stages: [{kind: lever_filter, time_constant_s: 0}]\n"
            "preset: pid\n",
            "lever_filter_s must be",
        ),
        (
            "scenario:\n  kind: pouring\n  stages: [{kind: lever_filter, time_constant_s: 1},"
            " {kind: lever_filter, time_constant_s: 2}]\npreset: pid\n",
            "stages name lever_filter twice",
        ),
    ],
)
def test_a_bad_run_file_is_one_line_naming_file_and_key(tmp_path, text, message) -> None:
    path = tmp_path / "run.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=rf"^{path}: .*{message}"):
        load_run_config(path)
    result = CliRunner().invoke(app, ["regulate", "--config", str(path)])
    assert result.exit_code == 2 and "Traceback" not in result.output
    assert len(result.output.strip().splitlines()) == 1 and str(path) in result.output


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--seed", "3"], "--seed with --config"),
        (["--no-noise"], "--noise/--no-noise with --config"),
        (["--scenario", "load"], "--scenario with --config"),
        (["--object", "label_box"], "--object with --config"),
        (["--all"], "--all with --config"),
        ([], "no such regulation run file"),
    ],
)
def test_cli_config_refuses_the_options_it_replaces(tmp_path, extra, message) -> None:
    config = str(EXAMPLE) if extra else str(tmp_path / "missing.yaml")
    result = CliRunner().invoke(app, ["regulate", "--config", config, *extra])
    assert result.exit_code == 2 and message in result.output, result.output
    assert "Traceback" not in result.output


def test_cli_needs_a_scenario_or_a_file() -> None:
    result = CliRunner().invoke(app, ["regulate", "--controller", "pid"])
    assert result.exit_code == 2 and "give --scenario (or --config FILE)" in result.output


@pytest.mark.drake
@pytest.mark.slow
def test_cli_config_runs_the_example_as_the_options_do(tmp_path) -> None:
    """The example file and the equivalent options score the same run (the same seed, the
    same controller): every score but the wall time identical."""
    runner = CliRunner()
    a, b = tmp_path / "file.csv", tmp_path / "options.csv"
    res = runner.invoke(app, ["regulate", "--config", str(EXAMPLE), "--out", str(a)])
    assert res.exit_code == 0, res.output
    res = runner.invoke(app, ["regulate", "--scenario", "load", "--out", str(b)])
    assert res.exit_code == 0, res.output
    file, options = (pd.read_csv(p).drop(columns="wall_time_s") for p in (a, b))
    pd.testing.assert_frame_equal(file, options, check_exact=True)
    assert bool(file["held"].iloc[0])
