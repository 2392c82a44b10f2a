"""``affordance campaign``: run (or resume) a campaign of training/test episodes."""

from __future__ import annotations

import json
from pathlib import Path

import typer

from affordance.cli import app


def _fail(message: str, code: int = 2) -> None:
    typer.echo(f"error: {message}", err=True)
    raise typer.Exit(code)


@app.command("campaign")
def campaign_command(
    out: Path = typer.Option(..., "--out", help="Dataset folder (rerun on it to resume)."),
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
    executor: str | None = typer.Option(
        None,
        "--executor",
        help="Where episodes run: local (processes here) or ray (Ray tasks on a cluster, "
        "docs/CLUSTER.md). Default: the config's executor section, else local.",
    ),
    address: str | None = typer.Option(
        None,
        "--address",
        help="Ray cluster to join with --executor ray: auto, HOST:PORT of the head, or "
        "ray://HOST:10001 (default: RAY_ADDRESS, else a private Ray on this machine).",
    ),
    no_progress: bool = typer.Option(False, "--no-progress", help="No progress bar."),
    as_json: bool = typer.Option(False, "--json", help="Print the result as JSON."),
) -> None:
    """Run every episode of a campaign in parallel into a resumable slip-event dataset."""
    from affordance.campaign import (
        CampaignConfigError,
        CampaignLockedError,
        ExecutorError,
        WorkerStartError,
        default_campaign,
        load_campaign_config,
        run_campaign,
        smoke_campaign,
    )

    episode_fn = None
    if dry_run:
        from affordance.campaign.synthetic import synthetic_episode

        episode_fn = synthetic_episode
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
            executor=executor,
            address=address,
        )
    except (CampaignConfigError, CampaignLockedError, WorkerStartError) as exc:
        _fail(str(exc))
    except ExecutorError as exc:  # episodes lost on the cluster: the rest is committed
        _fail(str(exc), 1)
    except KeyboardInterrupt:
        _fail(f"interrupted; the committed episodes are kept: rerun to resume into {out}", 130)
    if as_json:
        typer.echo(json.dumps(result.to_dict(), indent=2))
    else:
        typer.echo(result.summary())
