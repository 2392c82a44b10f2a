"""``affordance query``: ask a saved affordance model what a grasp affords under a wrench."""

from __future__ import annotations

import json
import math
from pathlib import Path

import typer
from rich.console import Console
from rich.table import Table

from affordance.cli import app
from affordance.cli._errors import fail

_FIELDS = (
    "safe",
    "slip_probability",
    "R_y",
    "R_x",
    "load_ratio",
    "slip_mode",
    "max_translation_force_N",
    "max_rotation_torque_Nm",
    "min_grip_force_N",
    "extrapolating",
    "extrapolation_reason",
    "model_adequate",
)


def _floats(name: str, text: str, n: int | None = None) -> list[float]:
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise ValueError(f"{name} must be comma-separated numbers, got {text!r}") from None
    if not values or (n is not None and len(values) != n):
        want = f"{n} comma-separated numbers" if n else "at least one number"
        raise ValueError(f"{name} must be {want}, got {text!r}")
    bad = [v for v in values if not math.isfinite(v)]
    if bad:
        raise ValueError(f"{name} must be finite, got {bad[0]!r} in {text!r}")
    return values


@app.command("query")
def query_command(
    model: Path = typer.Option(..., "--model", help="Saved affordance model (affordance fit/run)."),
    pose: str = typer.Option(..., "--pose", help="Grasp pose(s) ^O x_H in m: P1[,P2...]."),
    wrench: str = typer.Option(
        ..., "--wrench", help="Wrench in the hand frame H: FX,FY,FZ,TX,TY,TZ (N, N m)."
    ),
    grip_force: float | None = typer.Option(
        None, "--grip-force", help="Grip force in N (default: the training grip force)."
    ),
    margin: float = typer.Option(0.0, "--margin", help="Margin for the minimum grip force."),
    as_json: bool = typer.Option(False, "--json", help="Print JSON (one object per pose)."),
) -> None:
    """Is this wrench safe at these grasp poses, with what probability and margin?"""
    from affordance.query import AffordanceModel, AffordanceModelFormatError

    try:
        poses = _floats("--pose", pose)
        w = _floats("--wrench", wrench, 6)
        m = AffordanceModel.load(model)
        if m.n_features_in_ != 1:
            raise ValueError(
                f"--pose: this model takes {m.n_features_in_} pose features; the CLI takes "
                "1-D poses (use the Python API for more)"
            )
        report = m.query(poses, w, grip_force_N=grip_force, margin=margin)
    except (ValueError, FileNotFoundError, AffordanceModelFormatError) as exc:
        fail(exc)
    rows = [
        {"pose": p, **{k: r[k] for k in _FIELDS}}
        for p, r in zip(poses, report.records(), strict=True)
    ]
    if as_json:
        typer.echo(json.dumps(rows if len(rows) > 1 else rows[0], indent=2, allow_nan=False))
        return
    table = Table(title=f"affordance query: wrench H = {w}")
    table.add_column("", justify="left")
    for row in rows:
        table.add_column(f"pose {row['pose']:g} m", justify="right")
    for name in _FIELDS:
        table.add_row(name, *(_fmt(row[name]) for row in rows))
    Console().print(table)


def _fmt(value) -> str:
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.4g}"
    return "-" if value is None else str(value)
