"""``affordance run``: the main job (campaign -> GPs -> affordance model -> report)."""

from __future__ import annotations

import os
from pathlib import Path

import typer

from affordance.cli import app
from affordance.cli._errors import check_output, fail, out_path


def _fmt(v, pct: bool = True) -> str:
    if v is None:
        return "n/a"
    return f"{100 * v:.1f} %" if pct else f"{v:.4g}"


@app.command("run")
def run_command(
    out: Path = typer.Option(Path("report"), "--out", parser=out_path, help="Report folder."),
    seed: int | None = typer.Option(None, "--seed", help="Campaign seed (default: the config's)."),
    smoke: bool = typer.Option(
        False, "--smoke", help="A small campaign (also when the CI environment variable is set)."
    ),
    workers: int | None = typer.Option(
        None, "--workers", help="Campaign processes (default: one per core)."
    ),
    config: Path | None = typer.Option(
        None, "--config", help="Campaign YAML (default: the embedded default campaign)."
    ),
    surface: str = typer.Option(
        "linear", "--surface", help="Limit surface: linear, elliptic, virtual or fitted."
    ),
    backend: str = typer.Option("gpytorch", "--backend", help="GP backend: gpytorch or sklearn."),
    dry_run: bool = typer.Option(
        False, "--dry-run", help="Synthetic ideal-station episodes instead of the simulation."
    ),
    executor: str | None = typer.Option(
        None, "--executor", help="Where episodes run: local or ray (docs/CLUSTER.md)."
    ),
    address: str | None = typer.Option(
        None, "--address", help="Ray cluster to join with --executor ray (auto, HOST:PORT)."
    ),
    design: str = typer.Option(
        "adaptive",
        "--design",
        help="Packaged campaign without --config: adaptive (the robot chooses its grasp "
        "poses) or paper ([Vina]'s fixed 14/10/10/10 design).",
    ),
    replays: bool | None = typer.Option(
        None,
        "--replays/--no-replays",
        help="Record one episode per procedure as an offline Meshcat page in replays/ "
        "(default: on for the full run, off with --smoke; a dry run has no scene).",
    ),
    studies: bool = typer.Option(
        False,
        "--studies",
        help="Then run the study notebooks on the report into DIR/studies/*.html (smoke "
        "mode with --smoke; needs the studies extra).",
    ),
    quiet: bool = typer.Option(False, "--quiet", help="No progress output."),
) -> None:
    """Run the default campaign, fit the GPs, build the affordance model, write the report."""
    from affordance.campaign.executor import ExecutorError
    from affordance.pipeline.fit import FitConfig
    from affordance.pipeline.run import RunConfig, run_pipeline

    _check_options(out, seed, workers, config, replays, dry_run)
    smoke = smoke or "CI" in os.environ
    run = RunConfig(
        out_dir=out,
        seed=seed,
        smoke=smoke,
        dry_run=dry_run,
        workers=workers,
        config_path=config,
        progress=not quiet,
        # [Vina]'s design comes with [Vina]'s fit (its figures); the default with ours
        fit=(FitConfig.paper if design == "paper" and config is None else FitConfig)(
            surface=surface, backend=backend
        ),
        executor=executor,
        address=address,
        design=design,
        replays=(not smoke and not dry_run) if replays is None else replays,
        studies=studies,
    )
    try:
        result = run_pipeline(run)
    except ExecutorError as exc:  # episodes lost on the cluster: the rest is committed
        fail(str(exc))
    except RuntimeError as exc:  # a study notebook failed: the report itself is complete
        if not str(exc).startswith("study notebooks failed"):
            raise
        fail(str(exc), code=1)
    _print_result(result, studies)


def _check_options(out: Path, seed, workers, config, replays, dry_run: bool) -> None:
    """``ValueError`` naming the option for a bad value (the CLI prints it as one line)."""
    if workers is not None and workers < 0:
        raise ValueError(f"--workers must be >= 0, got {workers}")
    if seed is not None and seed < 0:
        raise ValueError(f"--seed must be >= 0, got {seed}")
    if config is not None and not config.is_file():
        raise ValueError(f"--config {config}: no such campaign file")
    check_output("--out", out, kind="folder")
    if replays and dry_run:
        raise ValueError("--replays needs the simulation: a dry run has no Drake scene to record")


def _print_result(result, studies: bool) -> None:
    """Where the report is, what it holds and how good the model is (the summary's lines)."""
    s = result.summary
    ep = s["episodes"]
    typer.echo(f"report: {result.out_dir}  (model: {result.model_path})")
    typer.echo(f"report page: {result.out_dir / 'index.html'}")
    gtd = s.get("ground_truth_detail") or {}
    truth = gtd.get("truth") or gtd.get("reason", "none")
    typer.echo(f"object: {s.get('object') or 'unknown'} (ground truth: {truth})")
    typer.echo(
        f"episodes: {ep['completed']} completed, {ep.get('censored', 0)} censored (no slip up "
        f"to the load ceiling), {ep['failed']} failed"
    )
    ad = (s.get("campaign") or {}).get("adaptive")
    if ad:
        typer.echo(f"adaptive design: {ad['n_training']} training episodes in "
                   f"{len(ad['rounds'])} rounds, stopped at the {ad['stopped']}")  # fmt: skip
    _print_quality(s)
    rep_s = (s.get("timing") or {}).get("replays_s")
    if rep_s is not None:
        typer.echo(f"replays: {result.out_dir / 'replays'} ({rep_s:.1f} s of the wall time)")
    if studies:
        typer.echo(f"studies: {result.out_dir / 'studies'}")
    typer.echo(f"wall time: {s['wall_time_s']:.1f} s")


def _print_quality(s: dict) -> None:
    """The summary's model adequacy, coverages, extraction error, consistency and unsafe
    answers, one line each."""
    tp, gt, ex = s["test_push_coverage"], s["ground_truth_coverage"], s["extraction_error"]
    fit = s.get("model_adequacy") or {}
    if fit.get("adequate") is False:
        typer.echo("MODEL CANNOT VOUCH FOR ITS BOUNDS (every query answers not safe):")
        for note in fit.get("notes", []):
            typer.echo(f"  {note}")
    elif fit:
        typer.echo("model adequacy: the GPs' noise and leave-one-out residuals are what the "
                   "sensor explains")  # fmt: skip
    typer.echo(f"test-push coverage: f_slip {_fmt(tp['f_slip'])}, tau_slip {_fmt(tp['tau_slip'])}")
    detail = s.get("ground_truth_detail", {}).get("detail", {})
    obs = {k: detail.get(k, {}).get("observation_band") for k in ("f_slip", "tau_slip")}
    typer.echo(
        f"ground truth in the latent / observation band: f_slip {_fmt(gt['f_slip'])} / "
        f"{_fmt(obs['f_slip'])}, tau_slip {_fmt(gt['tau_slip'])} / {_fmt(obs['tau_slip'])}"
    )
    typer.echo(f"extraction error: median {_fmt(ex['median'])}, max {_fmt(ex['max'])}")
    for proc in ("pushing", "rotating"):
        c = s["consistency"][proc]
        flag = {True: "FLAGGED", False: "consistent", None: "n/a"}[c["flagged"]]
        typer.echo(f"consistency of tau_slip[{proc}] with the test pushes: {flag} "
                   f"(statistic {_fmt(c['statistic'], pct=False)})")  # fmt: skip
    un = s.get("unsafe_answers") or {}
    if un.get("fraction") is not None:
        typer.echo(f"unsafe answers (loads 2-50 % beyond the true limit called safe): "
                   f"{_fmt(un['fraction'])}")  # fmt: skip
