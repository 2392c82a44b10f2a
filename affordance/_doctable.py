"""Measurement tables in ``docs/`` written by the benchmarks that measure them.

A document marks each generated table with a pair of HTML comments, invisible when rendered::

    <!-- table:episode-speed -->
    ...generated: a stamp line and a markdown table...
    <!-- /table:episode-speed -->

:func:`write_tables` replaces what lies between the markers (the rest of the document, its
prose, stays as written) and stamps each block with the command that measured it and the
commit it ran on (``git rev-parse --short HEAD``, ``+dirty`` with uncommitted changes), so a
reader knows which code the numbers belong to.  A benchmark's smoke option points it at a
copy in a temporary folder (the tests do), never at ``docs/`` itself.
"""

from __future__ import annotations

import re
import subprocess
from datetime import UTC, datetime
from pathlib import Path

__all__ = ["commit", "markdown_table", "replace_table", "stamp", "write_tables"]

_ROOT = Path(__file__).resolve().parents[1]


def commit(root=None) -> str:
    """The checkout's short commit, ``+dirty`` with uncommitted changes to tracked files;
    ``"unknown"`` outside a git checkout (an installed package)."""
    root = Path(root) if root is not None else _ROOT

    def git(*args) -> str:
        return subprocess.run(["git", *args], cwd=root, capture_output=True, text=True,
                              check=True, timeout=30).stdout.strip()  # fmt: skip

    try:
        head = git("rev-parse", "--short", "HEAD")
        dirty = git("status", "--porcelain", "--untracked-files=no")
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return head + ("+dirty" if dirty else "")


def stamp(command: str, *, root=None, when: datetime | None = None) -> str:
    """The line that heads a generated table: the command, the commit and the date (UTC)."""
    when = datetime.now(UTC) if when is None else when
    return (f"*Written by `{command}` at commit `{commit(root)}` on "
            f"{when:%Y-%m-%d} (do not edit by hand: rerun the command).*")  # fmt: skip


def markdown_table(header, rows) -> str:
    """A GitHub markdown table; cells are ``str()``-ed, ``|`` escaped.

    >>> print(markdown_table(["a", "b"], [[1, "x|y"]]))
    | a | b |
    |---|---|
    | 1 | x\\|y |
    """

    def cell(v) -> str:
        return str(v).replace("|", "\\|").replace("\n", " ")

    lines = ["| " + " | ".join(cell(h) for h in header) + " |",
             "|" + "---|" * len(header)]  # fmt: skip
    for row in rows:
        if len(row) != len(header):
            raise ValueError(f"row {list(row)!r} has {len(row)} cells, the header {len(header)}")
        lines.append("| " + " | ".join(cell(v) for v in row) + " |")
    return "\n".join(lines)


def _markers(name: str) -> tuple[str, str]:
    if not re.fullmatch(r"[a-z0-9][a-z0-9-]*", name):
        raise ValueError(f"table name must be lowercase letters, digits and '-', got {name!r}")
    return f"<!-- table:{name} -->", f"<!-- /table:{name} -->"


def replace_table(text: str, name: str, body: str) -> str:
    """``text`` with the block ``name`` replaced by ``body``; ``ValueError`` unless the
    document has exactly one pair of its markers, in order."""
    start, end = _markers(name)
    if text.count(start) != 1 or text.count(end) != 1 or text.index(start) > text.index(end):
        raise ValueError(f"expected one '{start}' ... '{end}' pair in the document")
    i, j = text.index(start) + len(start), text.index(end)
    return text[:i] + "\n" + body.strip("\n") + "\n" + text[j:]


def write_tables(path, tables: dict[str, str], *, command: str) -> Path:
    """Replace the blocks ``tables`` (name -> markdown) in the document ``path``, each with
    its :func:`stamp`; written atomically.  Every block must exist before anything is
    written (a missing marker leaves the document untouched)."""
    from affordance.dataset._io import atomic_write

    path = Path(path)
    text = path.read_text(encoding="utf-8")
    head = stamp(command)
    for name, body in tables.items():
        text = replace_table(text, name, f"{head}\n\n{body}")
    atomic_write(path, text.encode("utf-8"))
    return path
