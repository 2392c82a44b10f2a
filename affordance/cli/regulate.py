"""``affordance regulate``: run and score a closed-loop grip-regulation scenario in the station.

affordance regulate --scenario increasing_load --controller slip_avoidance [--variant torque]
affordance regulate --scenario pivoting --object cereal_box --seed 1 [--release ramp] --json
affordance regulate --scenario increasing_load --all        # every controller, both loads
affordance regulate --scenario pivoting --all                # every object, seeds 0, 1, 2
affordance regulate --scenario lift --controller slip_avoidance --speed fast --json
affordance regulate --scenario pour --controller controlled_sliding [--sliding-margin 1]
affordance regulate --scenario pour --all                    # every controller
affordance regulate --scenario lift --model model.json      # bounds from a learned model
affordance regulate --config docs/examples/regulate_load_mass.yaml   # a run file (YAML)
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import typer

from affordance.cli import app
from affordance.cli._errors import check_output, fail, out_path

_SCENARIOS = {
    "increasing_load": "increasing_load",
    "load": "increasing_load",
    "pivoting": "pivoting",
    "pivot": "pivoting",
    "quick_lift": "quick_lift",
    "lift": "quick_lift",
    "pouring": "pouring",
    "pour": "pouring",
}
_NOT_YET: set[str] = set()

_LOAD_COLUMNS = (
    "variant",
    "controller",
    "held",
    "dropped",
    "max_slip_m",
    "max_rotation_rad",
    "mean_grip_force_N",
    "peak_grip_force_N",
    "mean_grip_force_ratio",
    "peak_grip_force_ratio",
)
_POUR_COLUMNS = (
    "controller",
    "variant",
    "dropped",
    "max_slip_m",
    "max_rotation_rad",
    "final_rotation_x_rad",
    "on_rim_at_end",
    "mean_grip_force_N",
    "mean_grip_force_ratio",
)
_PIVOT_COLUMNS = (
    "object",
    "variant",
    "seed",
    "held",
    "grip_at_pivot_onset_N",
    "tau_n_at_pivot_onset_Nm",
    "R_y_at_pivot_onset",
    "gt_R_y_at_pivot_onset",
    "pivot_onset_time_s",
    "final_rotation_rad",
)


def _scenario(name: str) -> str:
    key = name.strip().lower()
    if key in _NOT_YET:
        fail(
            f"--scenario {name!r} is not implemented yet; available: increasing_load (load), "
            "pivoting (pivot), quick_lift (lift), pouring (pour)"
        )
    if key not in _SCENARIOS:
        fail(
            "--scenario must be increasing_load (load), pivoting (pivot), quick_lift (lift) or "
            f"pouring (pour), got {name!r}"
        )
    return _SCENARIOS[key]


def _controller(which: str, name: str, config, set_point, sliding_margin):
    """The scenario's preset of controller ``name`` with the command line's settings."""
    from affordance.regulation.runs import preset_controller

    spec = preset_controller(config, name)
    if set_point is not None:
        spec = replace(spec, setpoint=set_point)
    if sliding_margin is not None and spec.name == "controlled_sliding":
        spec = replace(spec, margin=sliding_margin)
    return spec


#: The options a run file replaces (``--config``): its scenario and controller.
_SCENARIO_OPTIONS = ("scenario", "controller", "object_name", "variant", "speed", "release",
                     "grasp_x", "sliding_margin", "set_point", "model", "seed", "noise",
                     "run_all")  # fmt: skip


def _from_options(o: dict):
    """``(scenario name, scenario config, controller spec)`` from the command line."""
    from affordance.regulation import controller_spec
    from affordance.regulation.runs import SCENARIO_CONFIGS

    if o["scenario"] is None:
        raise ValueError("give --scenario (or --config FILE)")
    which = _scenario(o["scenario"])
    if o["seed"] < 0:
        raise ValueError(f"--seed must be >= 0, got {o['seed']}")
    controller_spec(o["controller"])  # an unknown name: one line before anything runs
    if o["set_point"] is not None:
        if o["controller"] != "gsm_pi":
            raise ValueError(f"--set-point is gsm_pi's, not {o['controller']!r}'s")
        if o["run_all"]:
            raise ValueError("--set-point needs a single run (drop --all)")
    fields = {"noise": o["noise"], "seed": o["seed"]}
    if o["model"] is not None:
        if not Path(o["model"]).is_file():
            raise ValueError(f"--model: no affordance model file at {str(o['model'])!r}")
        fields["learned_model"] = str(o["model"])
    if o["grasp_x"] is not None or which == "pivoting":
        fields["grasp_x_m"] = o["grasp_x"]
    if which == "pouring":
        if o["object_name"] not in (None, "cereal_box"):
            raise ValueError("pouring is set up for the cereal_box only")
    elif o["object_name"] is not None:
        fields["object_name"] = o["object_name"]
    own = {"increasing_load": "variant", "quick_lift": "speed", "pivoting": "release"}
    if which in own:
        fields[own[which]] = o[own[which]]
    config = SCENARIO_CONFIGS[which](**fields)
    if which == "pivoting" and o["object_name"] is not None and o["grasp_x"] is None:
        config.grasp_x()  # a clear error for an object without a default grasp
    spec = _controller(which, o["controller"], config, o["set_point"], o["sliding_margin"])
    if o["model"] is not None and o["run_all"] and which == "pivoting" and not o["object_name"]:
        raise ValueError("--model with --all on pivoting needs --object (the model's object)")
    return which, config, spec


def _from_file(path: Path, given: list[str]):
    """``(scenario name, scenario config, controller spec)`` from the run file ``path``."""
    from affordance.regulation.runs import load_run_config

    if given:
        option = "--" + given[0].replace("_", "-").replace("run-all", "all")
        option = {"--object-name": "--object", "--noise": "--noise/--no-noise"}.get(option, option)
        raise ValueError(f"{option} with --config: the file sets the scenario and controller")
    run = load_run_config(path)
    return type(run.scenario).KIND, run.scenario, run.spec


def _progress(as_json: bool):
    if as_json:
        return None
    return lambda r: typer.echo(
        f"  done: {r.controller} {r.object} {r.variant} seed {r.seed}", err=True
    )


def _matrix(which: str, config, spec, object_name, progress):
    """``--all``: the scenario's score matrix around ``config``."""
    from affordance.regulation.matrix import lift_matrix, load_matrix, pivot_table, pour_matrix

    if which == "increasing_load":
        return load_matrix(replace(config, variant="mass"), progress=progress)
    if which == "quick_lift":
        return lift_matrix(config, progress=progress)
    if which == "pouring":
        return pour_matrix(config, progress=progress)
    kwargs = {} if object_name is None else {"objects": (object_name,)}
    return pivot_table(config, hold=spec.name, progress=progress, **kwargs)


def _single(config, spec, trace: Path | None, html: Path | None):
    """One run of ``config`` with ``spec`` (a meshcat replay to ``html``, its trace to
    ``trace``); returns its score table."""
    from affordance.regulation import ScoreTable
    from affordance.regulation.runs import RegulationRunConfig, run_regulation

    meshcat = None
    if html is not None:
        from pydrake.geometry import Meshcat

        meshcat = Meshcat()
        meshcat.StartRecording()
    run = run_regulation(RegulationRunConfig(config, controller=spec), meshcat=meshcat)
    if meshcat is not None:
        from affordance.station.meshcat import export_html

        meshcat.StopRecording()
        meshcat.PublishRecording()
        export_html(meshcat, html)
    if trace is not None:
        _write_csv(trace, run.trace)
    return ScoreTable([run.result])


def _print(table, which: str, run_all: bool, as_json: bool) -> None:
    if as_json:
        rows = table.to_dict()
        typer.echo(json.dumps(rows if run_all else rows[0], indent=2))
        return
    cols = {"pivoting": _PIVOT_COLUMNS, "pouring": _POUR_COLUMNS}.get(which, _LOAD_COLUMNS)
    frame = table.to_pandas()[list(cols)]
    typer.echo(frame.to_string(index=False, float_format=lambda v: f"{v:.4g}"))


_OPT_SCENARIO = typer.Option(
    None,
    "--scenario",
    help="increasing_load (load), pivoting (pivot), quick_lift (lift) or pouring (pour).",
)
_OPT_CONFIG_FILE = typer.Option(
    None,
    "--config",
    help="A run file (YAML: scenario: with kind:, and controller: or preset:; "
    "docs/REGULATION.md) instead of the scenario and controller options.",
)
_OPT_CONTROLLER = typer.Option(
    "slip_avoidance",
    "--controller",
    help="gsm_pi, slip_avoidance, slip_avoidance_ukf, controlled_sliding, pid or constant "
    "(pivoting: the controller that holds before the release).",
)
_OPT_OBJECT_NAME = typer.Option(None, "--object", help="Object (default: uniform_box).")
_OPT_VARIANT = typer.Option(
    "mass", "--variant", help="increasing_load: mass (stepwise to 3x) or torque (ramp)."
)
_OPT_SPEED = typer.Option("slow", "--speed", help="quick_lift: slow or fast arm speed.")
_OPT_RELEASE = typer.Option(
    "controlled_sliding", "--release", help="pivoting: controlled_sliding or ramp."
)
_OPT_GRASP_X = typer.Option(None, "--grasp-x", help="Grasp position ^O x_H, m.")
_OPT_SLIDING_MARGIN = typer.Option(
    None,
    "--sliding-margin",
    help="controlled_sliding: target margin over f_t / mu (1: [Costanzo] Eq. 15; default: "
    "the scenario's, 2 in pouring).",
)
_OPT_SET_POINT = typer.Option(
    None,
    "--set-point",
    help="gsm_pi: the R_y set-point (default 0.40, [Bogaard]'s; the grip over the minimum "
    "is about (1 - R_y)^(-1/1.24) for a torsion load: 1.50x at 0.40, 1.20x at 0.20).",
)
_OPT_MODEL = typer.Option(
    None,
    "--model",
    help="Saved affordance model (affordance fit): the controllers' bounds come from its "
    "lower bound at the grasp pose instead of the object's true friction.",
)
_OPT_SEED = typer.Option(0, "--seed", help="Sensor-noise (and pivot grasp jitter) seed.")
_OPT_NOISE = typer.Option(True, "--noise/--no-noise", help="Wrist-sensor noise.")
_OPT_RUN_ALL = typer.Option(
    False,
    "--all",
    help="The whole matrix (load, lift: controllers x variants; pivot: objects x 3 "
    "seeds; pour: controllers).",
)
_OPT_AS_JSON = typer.Option(False, "--json", help="Print JSON.")
_OPT_TRACE = typer.Option(
    None, "--trace", parser=out_path, help="Write the 650 Hz trace of a single run as CSV."
)
_OPT_OUT = typer.Option(None, "--out", parser=out_path, help="Write the score table as CSV.")
_OPT_HTML = typer.Option(
    None,
    "--html",
    parser=out_path,
    help="Write a meshcat replay of a single run (offline HTML).",
)


@app.command("regulate")
def regulate_command(
    ctx: typer.Context,
    scenario: str | None = _OPT_SCENARIO,
    config_file: Path | None = _OPT_CONFIG_FILE,
    controller: str = _OPT_CONTROLLER,
    object_name: str | None = _OPT_OBJECT_NAME,
    variant: str = _OPT_VARIANT,
    speed: str = _OPT_SPEED,
    release: str = _OPT_RELEASE,
    grasp_x: float | None = _OPT_GRASP_X,
    sliding_margin: float | None = _OPT_SLIDING_MARGIN,
    set_point: float | None = _OPT_SET_POINT,
    model: Path | None = _OPT_MODEL,
    seed: int = _OPT_SEED,
    noise: bool = _OPT_NOISE,
    run_all: bool = _OPT_RUN_ALL,
    as_json: bool = _OPT_AS_JSON,
    trace: Path | None = _OPT_TRACE,
    out: Path | None = _OPT_OUT,
    html: Path | None = _OPT_HTML,
) -> None:
    """Run a grip-regulation scenario and score it on ground truth."""
    options = {k: v for k, v in locals().items() if k in _SCENARIO_OPTIONS}
    try:
        if config_file is None:
            which, config, spec = _from_options(options)
        else:
            given = [k for k in _SCENARIO_OPTIONS if _given(ctx, k)]
            which, config, spec = _from_file(config_file, given)
        if (trace is not None or html is not None) and run_all:
            raise ValueError("--trace and --html need a single run (drop --all)")
        for option, path in (("--trace", trace), ("--out", out), ("--html", html)):
            check_output(option, path)
    except ValueError as exc:
        fail(str(exc))
    try:
        if run_all:
            table = _matrix(which, config, spec, object_name, _progress(as_json))
        else:
            table = _single(config, spec, trace, html)
    except (ValueError, RuntimeError) as exc:
        fail(str(exc))
    if out is not None:
        _write_csv(out, table.to_pandas())
    _print(table, which, run_all, as_json)


def _given(ctx, name: str) -> bool:
    """Whether option ``name`` came from the command line (not its default)."""
    source = ctx.get_parameter_source(name)
    return source is not None and source.name not in ("DEFAULT", "DEFAULT_MAP")


def _write_csv(path: Path, frame) -> None:
    from affordance.dataset._io import atomic_write

    atomic_write(Path(path), frame.to_csv(index=False).encode())
