"""``affordance fit``: fit the slip-bound GPs of a dataset and save the affordance model."""

from __future__ import annotations

from pathlib import Path

import typer

from affordance.cli import app
from affordance.cli._errors import check_output, out_path


@app.command("fit")
def fit_command(
    data: Path = typer.Option(..., "--data", help="Slip-event dataset folder (affordance run)."),
    out: Path = typer.Option(
        ..., "--out", parser=out_path, help="Where to write the affordance model file."
    ),
    surface: str = typer.Option(
        "linear", "--surface", help="Limit surface: linear, elliptic, virtual or fitted."
    ),
    backend: str = typer.Option("gpytorch", "--backend", help="GP backend: gpytorch or sklearn."),
    tau_procedure: str = typer.Option(
        "auto",
        "--tau-procedure",
        help="Procedure that trains tau_slip: pushing, rotating or auto (pushing if present).",
    ),
    seed: int = typer.Option(0, "--seed", help="Seed of the GP hyperparameter restarts."),
    pose: str = typer.Option(
        "onset",
        "--pose",
        help="GP input: onset (the grasp pose at slip onset, where recorded) or nominal.",
    ),
) -> None:
    """Fit f_slip (sliding) and tau_slip (pushing) GPs and save the affordance model."""
    from affordance.pipeline.fit import FitConfig, FitError, fit_dataset

    check_output("--out", out, parents=True)
    config = FitConfig(
        surface=surface,
        backend=backend,
        tau_procedure=tau_procedure,
        random_state=seed,
        pose=pose,
    )
    if not data.is_dir():
        raise FitError(f"--data {data}: no such dataset folder")
    result = fit_dataset(data, config)
    result.model.save(out)
    n, tau_proc = result.n_training, result.tau_procedure
    typer.echo(
        f"fitted f_slip on {n['sliding']} sliding and tau_slip on {n[tau_proc]} "
        f"{tau_proc} episodes (grip {result.training_grip_force_N:g} N, surface "
        f"{surface}); model written to {out}"
    )
    for name, hp in result.hyperparameters().items():
        typer.echo(
            f"  {name}: sigma_f={hp['sigma_f']:.4g} length_scale={hp['length_scale_m'][0]:.4g} m "
            f"sigma_n={hp['sigma_n']:.4g} (n={hp['n_train']})"
        )
    for w in result.fit_warnings:
        typer.echo(f"  warning: {w}", err=True)
