"""The ``affordance`` command line (typer).

Each subcommand lives in its own module of this package and registers itself
on :data:`app` when imported; :data:`_COMMAND_MODULES` lists them.  Errors reach the user
as one line (:mod:`affordance.cli._errors`): exit code 2 for bad input, never a traceback.

The command modules import the library (and scipy, pydrake) inside the command functions,
when a command runs: importing it all would make every start, ``affordance --help``
included, take ~5 s instead of ~0.5 s (measured on the shared 2-core dev machine).  That is the
one reason for a function-local import here (``tests/test_architecture.py`` holds it).
"""

from __future__ import annotations

import importlib

import typer

from affordance import __version__
from affordance.cli._errors import OneLineErrorGroup

app = typer.Typer(
    name="affordance",
    cls=OneLineErrorGroup,
    help=(
        "Learn how hard a grasped object can be pushed, pulled or twisted before it "
        "slips, and query what a grasp affords."
    ),
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


def _version_callback(value: bool) -> None:
    if value:
        typer.echo(f"affordance {__version__}")
        raise typer.Exit()


@app.callback()
def _main(
    version: bool = typer.Option(
        False, "--version", callback=_version_callback, is_eager=True, help="Print the version."
    ),
) -> None:
    """affordance: slip bounds, limit surfaces and manipulation affordances."""


# Subcommand modules; each defines its commands with ``@app.command()``.
_COMMAND_MODULES: tuple[str, ...] = (
    "limit_surface",
    "query",
    "fit",
    "run",
    "campaign",
    "regulate",
    "episode",
    "object",
    "report",
)

for _name in _COMMAND_MODULES:
    importlib.import_module(f"{__name__}.{_name}")
