"""How the ``affordance`` command line reports errors: one line on stderr, never a traceback.

Every command runs inside :class:`OneLineErrorGroup` (the typer app's group class), which
turns what escapes a command into one line ``error: <message>`` on stderr:

* bad input -- :func:`user_errors`: ``ValueError`` (every validation error of the library
  derives from it: ``CampaignConfigError``, ``DatasetError``, ``FitError``,
  ``GPFormatError``, ``AffordanceModelFormatError``, ...), ``OSError`` (a missing or
  unwritable file, a full disk), a locked campaign folder, workers that cannot start, and
  typer's own usage errors (an unknown option, ``--grip-force abc``): exit code 2;
* Ctrl-C: exit code 130;
* anything else is a bug: ``error: internal error (<type>: <message>)``, exit code 1, and
  the traceback only with ``AFFORDANCE_DEBUG=1`` in the environment.

Commands call :func:`fail` for an error they find themselves, and :func:`check_output`
on every output path before any work starts (an empty path, a folder where a file is
expected, a parent folder that does not exist).
"""

from __future__ import annotations

import os
import sys
import traceback
from pathlib import Path

import typer
from typer.core import TyperGroup

__all__ = ["OneLineErrorGroup", "check_output", "fail", "one_line", "out_path", "user_errors"]

#: typer's usage-error base class (click's, vendored by typer >= 0.25 as ``typer._click``).
_CLICK_EXCEPTION = next(c for c in typer.BadParameter.__mro__ if c.__name__ == "ClickException")

DEBUG_ENV = "AFFORDANCE_DEBUG"
"""Set to 1 to see the traceback of an internal error."""


def user_errors() -> tuple[type[BaseException], ...]:
    """The exceptions that mean bad input or environment (exit code 2, module doc).

    Imported when needed: the campaign runner imports pandas and pyarrow.
    """
    from affordance.campaign.runner import CampaignLockedError, WorkerStartError

    return (ValueError, OSError, CampaignLockedError, WorkerStartError)


def one_line(message) -> str:
    """``message`` with its whitespace (newlines included) collapsed to single spaces."""
    return " ".join(str(message).split()) or "(no message)"


def fail(message, code: int = 2):
    """Print ``error: <message>`` (one line) on stderr and exit with ``code`` (default 2)."""
    typer.echo(f"error: {one_line(message)}", err=True)
    raise typer.Exit(code)


def out_path(text: str) -> Path:
    """Typer ``parser`` of an output path option: refuse the empty string.

    ``Path("")`` is ``Path(".")``: without this, ``--out ""`` would write into the current
    folder.  (Write ``--out .`` to mean the current folder.)
    """
    if not str(text).strip():
        raise typer.BadParameter("an empty path; give a file or folder name (. is this folder)")
    return Path(text)


def check_output(option: str, path: Path | None, *, kind: str = "file", parents: bool = False):
    """Refuse an output path that cannot be written, before any work starts.

    ``kind="file"``: ``path`` must not be a folder (a command writes one file there);
    ``kind="folder"``: ``path`` must not be a file (a command fills a folder; it is created
    when missing, with its parents).  A file's parent folder must exist unless ``parents``
    (the command creates it).  A folder to be created must have a writable folder as its
    nearest existing ancestor.  Raises ``ValueError`` naming the option and the path.
    """
    if path is None:
        return
    path = Path(path)
    if not str(path).strip():
        raise ValueError(f"{option}: an empty path")
    if kind == "file" and path.is_dir():
        raise ValueError(f"{option} {path}: is a folder; give a file name")
    if kind == "folder" and path.exists() and not path.is_dir():
        raise ValueError(f"{option} {path}: exists and is not a folder")
    folder = path.parent if kind == "file" else path
    if kind == "file" and not parents and not folder.is_dir():
        raise ValueError(f"{option} {path}: the folder {folder} does not exist")
    anchor = folder
    while not anchor.exists() and anchor != anchor.parent:
        anchor = anchor.parent
    if not anchor.is_dir():
        raise ValueError(f"{option} {path}: {anchor} is a file, not a folder")
    if not os.access(anchor, os.W_OK | os.X_OK):
        raise ValueError(f"{option} {path}: {anchor} is not writable")


def _command_hint(ctx) -> str:
    if ctx is None or ctx.command is None or ctx.command_path is None:
        return ""
    return f" (see '{ctx.command_path} --help')"


class OneLineErrorGroup(TyperGroup):
    """The app's click group: whatever a command raises ends as one line (module doc)."""

    def main(self, args=None, prog_name=None, complete_var=None, standalone_mode=True, **extra):
        if not standalone_mode:
            return super().main(args, prog_name, complete_var, standalone_mode=False, **extra)
        try:
            rv = super().main(args, prog_name, complete_var, standalone_mode=False, **extra)
        except typer.Exit as exc:  # pragma: no cover - returned, not raised
            sys.exit(exc.exit_code)
        except _CLICK_EXCEPTION as exc:  # usage errors: unknown option, bad number, ...
            if not exc.format_message().strip():  # no arguments: the help was printed
                sys.exit(exc.exit_code)
            hint = _command_hint(getattr(exc, "ctx", None))
            typer.echo(f"error: {one_line(exc.format_message())}{hint}", err=True)
            sys.exit(exc.exit_code)
        except typer.Abort:
            typer.echo("error: aborted", err=True)
            sys.exit(1)
        except user_errors() as exc:
            typer.echo(f"error: {one_line(exc)}", err=True)
            sys.exit(2)
        except Exception as exc:
            if os.environ.get(DEBUG_ENV, "") not in ("", "0"):
                traceback.print_exc()
            typer.echo(
                f"error: internal error ({type(exc).__name__}: {one_line(exc)}); please report "
                f"it (docs/SECURITY.md), with {DEBUG_ENV}=1 for the traceback",
                err=True,
            )
            sys.exit(1)
        sys.exit(rv if isinstance(rv, int) else 0)
