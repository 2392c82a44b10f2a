"""``affordance episode``: run one slip experiment in the dual-arm station.

Prints the F/T-derived slip value beside the simulator's ground truth and the object
model's expectation::

    affordance episode --procedure sliding --object box --pose 0.0 --grip-force 10 --json
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import typer
from rich.console import Console
from rich.table import Table

from affordance.cli import app
from affordance.cli._errors import check_output, fail, out_path

_PROCEDURE_ALIASES = {"slide": "sliding", "push": "pushing", "rotate": "rotating",
                      "test": "test_push", "test-push": "test_push"}  # fmt: skip


def _summary(out) -> dict:
    """The JSON of one episode: F/T values, ground truth, expectation, timing."""
    r = out.record
    g = r.gt_extra
    d = {
        "procedure": r.procedure,
        "object": r.object,
        "pose_x_m": r.pose_x_m,
        "grip_force_N": r.grip_force_N,
        "seed": r.seed,
        "status": r.status,
        "failure_reason": r.failure_reason,
        "onset_time_s": r.onset_time_s,
    }
    if r.procedure == "sliding":
        d.update(
            f_slip_N=r.f_slip_N,
            ground_truth_f_slip_N=r.gt_f_slip_N,
            expected_f_slip_N=g.get("gt_expected_f_slip_N", math.nan),
        )
    elif r.procedure in ("pushing", "rotating"):
        d.update(
            tau_slip_Nm=r.tau_slip_Nm,
            ground_truth_tau_slip_Nm=r.gt_tau_slip_Nm,
            expected_tau_slip_Nm=g.get("gt_expected_tau_slip_Nm", math.nan),
        )
    else:
        d.update(
            f_t_star_N=r.f_t_star_N,
            tau_n_star_Nm=r.tau_n_star_Nm,
            ground_truth_f_t_star_N=g.get("gt_f_t_star_N", math.nan),
            ground_truth_tau_n_star_Nm=g.get("gt_tau_n_star_Nm", math.nan),
            expected_f_slip_N=r.gt_f_slip_N,
            expected_tau_slip_Nm=r.gt_tau_slip_Nm,
        )
    d.update(
        real_time_factor=out.real_time_factor,
        sim_time_s=out.sim_time_s,
        wall_time_s=out.wall_time_s,
    )
    return {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in d.items()}


@app.command("episode")
def episode_command(
    procedure: str = typer.Option(
        "sliding", "--procedure", help="sliding | pushing | rotating | test_push (or slide, ...)."
    ),
    obj: str = typer.Option("box", "--object", help="Object: box, uniform_box, label_box, ..."),
    pose: float = typer.Option(0.0, "--pose", help="Grasp position ^O x_H along the object, m."),
    pose_y: float = typer.Option(0.0, "--pose-y", help="Offset of H along z_O, m."),
    angle: float = typer.Option(0.0, "--angle", help="Hand rotation about x_H, rad."),
    grip_force: float = typer.Option(10.0, "--grip-force", help="Grip force of the left hand, N."),
    seed: int = typer.Option(0, "--seed", help="Seed (sensor noise, test-push point)."),
    noise: bool = typer.Option(True, "--noise/--no-noise", help="F/T sensor noise."),
    as_json: bool = typer.Option(False, "--json", help="Print JSON."),
    html: Path | None = typer.Option(
        None, "--html", parser=out_path, help="Write an offline Meshcat replay."
    ),
) -> None:
    """Run one slip experiment and compare the F/T result with the ground truth."""
    from affordance.campaign.design import EpisodeSpec
    from affordance.procedures import EpisodeOptions, run_episode

    proc = _PROCEDURE_ALIASES.get(procedure, procedure)
    if seed < 0:
        fail(f"--seed must be >= 0, got {seed}")
    check_output("--html", html)
    spec = EpisodeSpec(
        episode_id=f"{proc}-cli",
        procedure=proc,
        object=obj,
        pose_x_m=pose,
        pose_y_m=pose_y,
        pose_angle_rad=angle,
        grip_force_N=grip_force,
        seed=seed,
    )
    meshcat = None
    if html is not None:
        from pydrake.geometry import Meshcat

        meshcat = Meshcat()
    out = run_episode(spec, options=EpisodeOptions(noise=noise), meshcat=meshcat)
    if html is not None:
        from affordance.station.meshcat import export_html

        export_html(meshcat, html)
    summary = _summary(out)
    if html is not None:
        summary["html"] = str(html)
    if as_json:
        typer.echo(json.dumps(summary, indent=2))
    else:
        _print_table(summary)
    if out.record.status != "completed":
        raise typer.Exit(1)


def _print_table(summary: dict) -> None:
    table = Table(title=f"affordance episode: {summary['procedure']} on {summary['object']}")
    table.add_column("", justify="left")
    table.add_column("value", justify="right")
    for k, v in summary.items():
        text = f"{v:.5g}" if isinstance(v, float) else ("-" if v is None else str(v))
        table.add_row(k, text)
    Console().print(table)
