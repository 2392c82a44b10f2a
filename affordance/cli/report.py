"""``affordance report DIR``: (re)build the report page ``DIR/index.html``."""

from __future__ import annotations

from pathlib import Path

import typer

from affordance.cli import app
from affordance.cli._errors import check_output


@app.command("report")
def report_command(
    report_dir: Path = typer.Argument(..., help="Report folder (affordance run --out)."),
    data: Path | None = typer.Option(
        None,
        "--data",
        help="Fit this slip-event dataset first (one from elsewhere, or after a change of fit "
        "settings) and write the report's model, figures and summary.json into DIR.",
    ),
    surface: str = typer.Option(
        "linear",
        "--surface",
        help="With --data: limit surface (linear, elliptic, virtual or fitted).",
    ),
    backend: str = typer.Option("gpytorch", "--backend", help="With --data: gpytorch or sklearn."),
) -> None:
    """Rebuild DIR/index.html from DIR/summary.json and the figures beside it (no refit)."""
    from affordance.pipeline.page import load_summary, write_index
    from affordance.pipeline.verdict import headline

    check_output("DIR", report_dir, kind="folder")
    if data is not None:
        from affordance.pipeline.fit import FitConfig
        from affordance.pipeline.run import refit_report

        if not (data / "manifest.json").is_file():
            raise ValueError(f"--data {data}: not a slip-event dataset folder (no manifest.json)")
        refit_report(data, report_dir, FitConfig(surface=surface, backend=backend))
    elif not report_dir.is_dir():
        raise ValueError(f"{report_dir}: no such report folder")
    summary = load_summary(report_dir)
    path = write_index(report_dir, summary)
    top = headline(summary)
    typer.echo(f"report page: {path}")
    typer.echo(f"{top.level.upper()}: {top.text}")
