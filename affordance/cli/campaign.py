"""``affordance campaign``: run (or resume) a campaign of training/test episodes."""

from __future__ import annotations

import json
from pathlib import Path

import typer

from affordance.cli import app
from affordance.cli._errors import check_output, fail, out_path


@app.command("campaign")
def campaign_command(
    out: Path = typer.Option(
        ..., "--out", parser=out_path, help="Dataset folder (rerun on it to resume)."
    ),
    config: Path | None = typer.Option(
        None, "--config", help="Campaign YAML (default: the built-in default campaign)."
    ),
    workers: int | None = typer.Option(
        None, "--workers", help="Worker processes (default: the config's; 0 = one per core)."
    ),
    procedure: list[str] | None = typer.Option(
        None, "--procedure", help="Run only this procedure's episodes (repeatable)."
    ),
    smoke: bool = typer.Option(
        False, "--smoke", help="At most 2 episodes per design (a quick check, e.g. for CI)."
    ),
    dry_run: bool = typer.Option(
        False,
        "--dry-run",
        help="No simulation: synthetic signals from the object's ground truth "
        "(affordance.campaign.synthetic).",
    ),
    no_progress: bool = typer.Option(False, "--no-progress", help="No progress bar."),
    as_json: bool = typer.Option(False, "--json", help="Print the result as JSON."),
) -> None:
    """Run every episode of a campaign in parallel into a resumable slip-event dataset."""
    from affordance.campaign import (
        default_campaign,
        load_campaign_config,
        run_campaign,
        smoke_campaign,
    )

    episode_fn = None
    if dry_run:
        from affordance.campaign.synthetic import synthetic_episode

        episode_fn = synthetic_episode
    check_output("--out", out, kind="folder")
    try:
        cfg = default_campaign() if config is None else load_campaign_config(config)
        if smoke:
            cfg = smoke_campaign(cfg)
        result = run_campaign(
            cfg,
            out,
            workers=workers,
            progress=not no_progress,
            episode_fn=episode_fn,
            procedures=procedure or None,
        )
    except KeyboardInterrupt:
        fail(f"interrupted; the committed episodes are kept: rerun to resume into {out}", 130)
    if as_json:
        typer.echo(json.dumps(result.to_dict(), indent=2))
    else:
        typer.echo(result.summary())
