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
        None, "--config", help="Campaign YAML (default: the packaged campaign of --design)."
    ),
    design: str = typer.Option(
        "adaptive", "--design", help="Packaged campaign without --config: adaptive or paper."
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
        ExecutorError,
        load_campaign_config,
        named_campaign,
        smoke_campaign,
    )

    episode_fn = None
    if dry_run:
        from affordance.campaign.synthetic import synthetic_episode

        episode_fn = synthetic_episode
    check_output("--out", out, kind="folder")
    try:
        cfg = named_campaign(design) if config is None else load_campaign_config(config)
        if smoke:
            cfg = smoke_campaign(cfg)
        kw = {"workers": workers, "progress": not no_progress, "episode_fn": episode_fn,
              "executor": executor, "address": address}  # fmt: skip
        result, adaptive = _run(cfg, out, procedure, kw)
    except ExecutorError as exc:  # episodes lost on the cluster: the rest is committed
        fail(str(exc), 1)
    except KeyboardInterrupt:
        fail(f"interrupted; the committed episodes are kept: rerun to resume into {out}", 130)
    _print_result(result, adaptive, as_json)


def _run(cfg, out: Path, procedure, kw: dict) -> tuple:
    """``(campaign result, adaptive result or None)`` of the fixed or adaptive campaign."""
    from affordance.campaign import CampaignConfigError, run_campaign
    from affordance.pipeline.adaptive import run_adaptive_campaign

    if cfg.adaptive is None:
        return run_campaign(cfg, out, procedures=procedure or None, **kw), None
    if procedure:
        raise CampaignConfigError(
            "--procedure: an adaptive campaign plans every procedure together"
        )
    adaptive = run_adaptive_campaign(cfg, out, **kw)
    return adaptive.campaign, adaptive  # every round's episodes, on the executor they ran on


def _print_result(result, adaptive, as_json: bool) -> None:
    """The campaign's summary (and the adaptive rounds'), as text or JSON."""
    if as_json:
        doc = result.to_dict()
        if adaptive is not None:
            doc["adaptive"] = adaptive.to_dict()
        typer.echo(json.dumps(doc, indent=2))
    else:
        typer.echo(result.summary())
        if adaptive is not None:
            typer.echo(f"adaptive: {adaptive.n_training} training episodes in "
                       f"{len(adaptive.rounds)} rounds (stopped at the {adaptive.stopped}), "
                       f"{len(adaptive.test_push_poses_m)} test pushes")  # fmt: skip
