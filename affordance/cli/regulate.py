"""``affordance regulate``: run and score a closed-loop grip-regulation scenario in the station.

affordance regulate --scenario increasing_load --controller slip_avoidance [--variant torque]
affordance regulate --scenario pivoting --object cereal_box --seed 1 [--release ramp] --json
affordance regulate --scenario increasing_load --all        # every controller, both loads
affordance regulate --scenario pivoting --all                # every object, seeds 0, 1, 2
affordance regulate --scenario lift --controller slip_avoidance --speed fast --json
affordance regulate --scenario pour --controller controlled_sliding [--sliding-margin 1]
affordance regulate --scenario pour --all                    # every controller
affordance regulate --scenario lift --model model.json      # bounds from a learned model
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
    from affordance.regulation import controller_spec
    from affordance.regulation.lift import lift_controller
    from affordance.regulation.pour import pour_controller

    if which == "quick_lift":
        spec = lift_controller(name, config)
    elif which == "pouring":
        spec = pour_controller(name, config)
    else:
        spec = controller_spec(name)
    if set_point is not None:
        spec = replace(spec, setpoint=set_point)
    if sliding_margin is not None and spec.name == "controlled_sliding":
        spec = replace(spec, margin=sliding_margin)
    return spec


@app.command("regulate")
def regulate_command(
    scenario: str = typer.Option(
        ...,
        "--scenario",
        help="increasing_load (load), pivoting (pivot), quick_lift (lift) or pouring (pour).",
    ),
    controller: str = typer.Option(
        "slip_avoidance",
        "--controller",
        help="gsm_pi, slip_avoidance, slip_avoidance_ukf, controlled_sliding, pid or constant "
        "(pivoting: the controller that holds before the release).",
    ),
    object_name: str | None = typer.Option(None, "--object", help="Object (default: uniform_box)."),
    variant: str = typer.Option(
        "mass", "--variant", help="increasing_load: mass (stepwise to 3x) or torque (ramp)."
    ),
    speed: str = typer.Option("slow", "--speed", help="quick_lift: slow or fast arm speed."),
    release: str = typer.Option(
        "controlled_sliding", "--release", help="pivoting: controlled_sliding or ramp."
    ),
    grasp_x: float | None = typer.Option(None, "--grasp-x", help="Grasp position ^O x_H, m."),
    sliding_margin: float | None = typer.Option(
        None,
        "--sliding-margin",
        help="controlled_sliding: target margin over f_t / mu (1: [Costanzo] Eq. 15; default: "
        "the scenario's, 2 in pouring).",
    ),
    set_point: float | None = typer.Option(
        None,
        "--set-point",
        help="gsm_pi: the R_y set-point (default 0.40, [Bogaard]'s; the grip over the minimum "
        "is about (1 - R_y)^(-1/1.24) for a torsion load: 1.50x at 0.40, 1.20x at 0.20).",
    ),
    model: Path | None = typer.Option(
        None,
        "--model",
        help="Saved affordance model (affordance fit): the controllers' bounds come from its "
        "lower bound at the grasp pose instead of the object's true friction.",
    ),
    seed: int = typer.Option(0, "--seed", help="Sensor-noise (and pivot grasp jitter) seed."),
    noise: bool = typer.Option(True, "--noise/--no-noise", help="Wrist-sensor noise."),
    run_all: bool = typer.Option(
        False,
        "--all",
        help="The whole matrix (load, lift: controllers x variants; pivot: objects x 3 "
        "seeds; pour: controllers).",
    ),
    as_json: bool = typer.Option(False, "--json", help="Print JSON."),
    trace: Path | None = typer.Option(
        None, "--trace", parser=out_path, help="Write the 650 Hz trace of a single run as CSV."
    ),
    out: Path | None = typer.Option(
        None, "--out", parser=out_path, help="Write the score table as CSV."
    ),
    html: Path | None = typer.Option(
        None,
        "--html",
        parser=out_path,
        help="Write a meshcat replay of a single run (offline HTML).",
    ),
) -> None:
    """Run a grip-regulation scenario and score it on ground truth."""
    which = _scenario(scenario)
    try:
        from affordance.regulation import ScoreTable, controller_spec
        from affordance.regulation.lift import LiftScenarioConfig, run_quick_lift
        from affordance.regulation.matrix import lift_matrix, load_matrix, pivot_table, pour_matrix
        from affordance.regulation.pour import PourScenarioConfig, run_pouring
        from affordance.regulation.scenarios import (
            LoadScenarioConfig,
            PivotScenarioConfig,
            run_increasing_load,
            run_pivoting,
        )

        if seed < 0:
            raise ValueError(f"--seed must be >= 0, got {seed}")
        controller_spec(controller)  # an unknown name: one line before anything runs
        if set_point is not None:
            if controller != "gsm_pi":
                raise ValueError(f"--set-point is gsm_pi's, not {controller!r}'s")
            if run_all:
                raise ValueError("--set-point needs a single run (drop --all)")
        obj = {} if object_name is None else {"object_name": object_name}
        extra = {} if grasp_x is None else {"grasp_x_m": grasp_x}
        learned = {}
        if model is not None:
            if not Path(model).is_file():
                raise ValueError(f"--model: no affordance model file at {str(model)!r}")
            learned = {"learned_model": str(model)}
        if which == "increasing_load":
            config = LoadScenarioConfig(
                variant=variant, noise=noise, seed=seed, **obj, **extra, **learned
            )
        elif which == "quick_lift":
            config = LiftScenarioConfig(
                speed=speed, noise=noise, seed=seed, **obj, **extra, **learned
            )
        elif which == "pouring":
            if object_name not in (None, "cereal_box"):
                raise ValueError("pouring is set up for the cereal_box only")
            config = PourScenarioConfig(noise=noise, seed=seed, **extra, **learned)
        else:
            config = PivotScenarioConfig(
                release=release, noise=noise, seed=seed, grasp_x_m=grasp_x, **obj, **learned
            )
            if object_name is not None and grasp_x is None:
                config.grasp_x()  # a clear error for an object without a default grasp
        spec = _controller(which, controller, config, set_point, sliding_margin)
        if model is not None and run_all and which == "pivoting" and object_name is None:
            raise ValueError("--model with --all on pivoting needs --object (the model's object)")
        if (trace is not None or html is not None) and run_all:
            raise ValueError("--trace and --html need a single run (drop --all)")
        for option, path in (("--trace", trace), ("--out", out), ("--html", html)):
            check_output(option, path)
    except ValueError as exc:
        fail(str(exc))
    echo = (
        None
        if as_json
        else (
            lambda r: typer.echo(
                f"  done: {r.controller} {r.object} {r.variant} seed {r.seed}", err=True
            )
        )
    )
    try:
        if run_all and which == "increasing_load":
            table = load_matrix(replace(config, variant="mass"), progress=echo)
        elif run_all and which == "quick_lift":
            table = lift_matrix(config, progress=echo)
        elif run_all and which == "pouring":
            table = pour_matrix(config, progress=echo)
        elif run_all:
            objects = (object_name,) if object_name is not None else None
            kwargs = {} if objects is None else {"objects": objects}
            table = pivot_table(config, hold=spec.name, progress=echo, **kwargs)
        else:
            runner = {
                "increasing_load": run_increasing_load,
                "quick_lift": run_quick_lift,
                "pivoting": run_pivoting,
                "pouring": run_pouring,
            }[which]
            meshcat = None
            if html is not None:
                from pydrake.geometry import Meshcat

                meshcat = Meshcat()
                meshcat.StartRecording()
            run = runner(config, spec, meshcat=meshcat)
            if meshcat is not None:
                from affordance.station.meshcat import export_html

                meshcat.StopRecording()
                meshcat.PublishRecording()
                export_html(meshcat, html)
            table = ScoreTable([run.result])
            if trace is not None:
                _write_csv(trace, run.trace)
    except (ValueError, RuntimeError) as exc:
        fail(str(exc))
    if out is not None:
        _write_csv(out, table.to_pandas())
    if as_json:
        rows = table.to_dict()
        typer.echo(json.dumps(rows if run_all else rows[0], indent=2))
        return
    cols = list(
        _PIVOT_COLUMNS
        if which == "pivoting"
        else (_POUR_COLUMNS if which == "pouring" else _LOAD_COLUMNS)
    )
    frame = table.to_pandas()[cols]
    typer.echo(frame.to_string(index=False, float_format=lambda v: f"{v:.4g}"))


def _write_csv(path: Path, frame) -> None:
    from affordance.dataset._io import atomic_write

    atomic_write(Path(path), frame.to_csv(index=False).encode())
