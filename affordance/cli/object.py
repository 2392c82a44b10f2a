"""``affordance object``: make an object model from a friction profile, check one, list them.

::

    affordance object make my_profile.yaml --out models/     # -> my_box.sdf, .yaml, meshes
    affordance object check models/my_box.sdf                # the campaign's object check
    affordance object list                                   # the shipped objects
"""

from __future__ import annotations

from pathlib import Path

import typer

from affordance.cli import app

object_app = typer.Typer(
    help="Make an object model from a friction profile (docs/OBJECTS.md), check, list.",
    no_args_is_help=True,
)
app.add_typer(object_app, name="object")


def _fail(message: str) -> None:
    typer.echo(f"error: {message}", err=True)
    raise typer.Exit(2)


@object_app.command("make")
def make_command(
    profile: Path = typer.Argument(..., help="Friction profile YAML (docs/OBJECTS.md)."),
    out: Path = typer.Option(..., "--out", help="Folder for the SDF, meshes and sidecar."),
    check: bool = typer.Option(True, "--check/--no-check", help="Parse the result with Drake."),
) -> None:
    """Write ``<name>.sdf``, its strip meshes and the ground-truth sidecar ``<name>.yaml``."""
    from affordance.campaign.config import CampaignConfigError
    from affordance.campaign.object_check import resolve_object
    from affordance.station.profiles import ProfileError, load_profile, write_object

    if not str(out).strip():
        _fail("--out: expected a folder, got an empty path")
    if out.exists() and not out.is_dir():
        _fail(f"--out {out}: exists and is not a folder")
    try:
        p = load_profile(profile)
        paths = write_object(p, out)
        if check:
            resolve_object(str(out.resolve() / f"{p.name}.sdf"))
    except (ProfileError, CampaignConfigError, OSError) as exc:
        _fail(str(exc))
    n_strips = sum(1 for q in paths if q.suffix == ".obj")
    typer.echo(
        f"wrote {out / (p.name + '.sdf')} ({n_strips} friction strips) and its sidecar "
        f"{out / (p.name + '.yaml')}" + ("; Drake check passed" if check else "")
    )


@object_app.command("check")
def check_command(
    model: str = typer.Argument(..., help="A shipped object name or your .sdf / sidecar .yaml."),
) -> None:
    """Run the campaign's object check (sidecar, SDF, friction, frame) on one object."""
    from affordance.campaign.config import CampaignConfigError
    from affordance.campaign.object_check import resolve_object

    try:
        spec = resolve_object(model)
    except CampaignConfigError as exc:
        _fail(str(exc))
    typer.echo(
        f"{spec.name}: ok ({spec.length_m:g} m long, {spec.mass_kg:g} kg, "
        f"{len(spec.patches)} friction patches)"
    )


@object_app.command("list")
def list_command() -> None:
    """The shipped objects and their descriptions."""
    from affordance.station.objects import get_object, list_objects

    for name in list_objects():
        typer.echo(f"{name}: {get_object(name).description}")
