"""The report folder as one generation: a reader sees a whole report or one marked incomplete.

``affordance run`` writes several files into ``report/`` (model, GP, figures, summary); a
crash between two of them would leave a new model beside an old summary.  So a report is
written as a *generation*:

1. every file of the new report is written into the staging folder ``report/.next/``
   (fsynced; a kill here leaves the previous report untouched and complete);
2. the completion marker ``report/REPORT.json`` is removed: from now on the folder reads
   incomplete;
3. the staged files are renamed into place (each rename is atomic; the ``figures/`` folder
   is swapped whole), files of the previous generation that the new one lacks are removed;
4. the marker is written last (atomically), listing every file of the generation with its
   SHA-256 and the dataset's event-table SHA-256.

:func:`report_status` is what a reader checks: complete only if the marker parses and every
file it lists (and the dataset's event table) still has the recorded checksum.  A folder
without a valid marker -- a run in progress, a killed one, a hand-edited one, a fit that
failed (``summary.json`` with an ``error``) -- is incomplete and says why.  The dataset in
``report/dataset/`` is not part of a generation: the campaign keeps resuming into it.
"""

from __future__ import annotations

import dataclasses as dc
import json
import os
import shutil
from pathlib import Path

from affordance._datafile import atomic_write
from affordance._datafile import fsync_dir as _fsync_dir
from affordance.dataset._io import dumps_json, sha256_file

__all__ = [
    "MARKER",
    "STAGING",
    "ReportGeneration",
    "ReportIncompleteError",
    "ReportStatus",
    "mark_incomplete",
    "report_status",
    "require_complete",
]

MARKER = "REPORT.json"
"""The completion marker, written last."""
STAGING = ".next"
"""The staging folder of the generation being written."""
SCHEMA = "affordance.report"
SCHEMA_VERSION = 1
_OLD = ".previous"


class ReportIncompleteError(ValueError):
    """A report folder without a valid completion marker (the message says why)."""


@dc.dataclass(frozen=True)
class ReportStatus:
    """Whether ``path`` holds a complete report; ``reason`` says why not (``""`` if it does)."""

    path: Path
    complete: bool
    reason: str
    files: tuple[str, ...] = ()


def _fsync_tree(root: Path) -> None:
    for dirpath, _, names in os.walk(root):
        for name in names:
            with open(Path(dirpath) / name, "rb+") as fh:
                os.fsync(fh.fileno())
        _fsync_dir(Path(dirpath))


def _files(root: Path) -> list[str]:
    """Relative POSIX paths of every file under ``root``, sorted."""
    return sorted(p.relative_to(root).as_posix() for p in root.rglob("*") if p.is_file())


def mark_incomplete(out) -> None:
    """Remove the completion marker of ``out`` (before anything of a report changes)."""
    out = Path(out)
    if (out / MARKER).exists():
        (out / MARKER).unlink()
        _fsync_dir(out)


class ReportGeneration:
    """Stage a report's files, then :meth:`commit` them into ``out`` as one generation.

    >>> import tempfile
    >>> out = Path(tempfile.mkdtemp())
    >>> gen = ReportGeneration(out)
    >>> _ = (gen.stage / "summary.json").write_text("{}")
    >>> report_status(out).complete, gen.commit().complete
    (False, True)
    """

    def __init__(self, out) -> None:
        self.out = Path(out)
        self.out.mkdir(parents=True, exist_ok=True)
        self.dataset: tuple[Path, str] | None = None
        self.stage = self.out / STAGING
        for leftover in (self.stage, self.out / _OLD):  # residue of a killed run
            if leftover.exists():
                shutil.rmtree(leftover)
        self.stage.mkdir()

    def record_dataset(self, dataset_dir, manifest: dict) -> None:
        """The dataset the report was made from (checked by :func:`report_status`)."""
        self.dataset = (Path(dataset_dir), manifest["event_table"]["sha256"])

    def path(self, name: str) -> Path:
        """Where to write the report's file ``name`` (inside the staging folder)."""
        return self.stage / name

    def final(self, name: str) -> Path:
        """Where ``name`` will be once committed."""
        return self.out / name

    def commit(self) -> ReportStatus:
        """Move the staged files into place and write the marker (module doc, steps 2-4)."""
        out, stage = self.out, self.stage
        _fsync_tree(stage)
        new = _files(stage)
        old = report_status(out).files or _marker_files(out)
        mark_incomplete(out)
        top = sorted({name.split("/", 1)[0] for name in new})
        for name in top:
            src, dst = stage / name, out / name
            if src.is_dir():
                if dst.exists():
                    dst.rename(out / _OLD)
                src.rename(dst)
                shutil.rmtree(out / _OLD, ignore_errors=True)
            else:
                if dst.is_dir():
                    shutil.rmtree(dst)
                os.replace(src, dst)
        for name in old:  # files of the previous generation the new one does not have
            if name not in new and name.split("/", 1)[0] not in top:
                (out / name).unlink(missing_ok=True)
        _fsync_dir(out)
        shutil.rmtree(stage, ignore_errors=True)
        dataset = None
        if self.dataset is not None:
            where, digest = self.dataset
            inside = where.resolve().is_relative_to(out.resolve())
            rel = where.resolve().relative_to(out.resolve()).as_posix() if inside else None
            dataset = {"path": rel or str(where.resolve()), "event_table_sha256": digest}
        marker = {
            "schema": SCHEMA,
            "version": SCHEMA_VERSION,
            "dataset": dataset,
            "files": {name: sha256_file(out / name) for name in new},
        }
        atomic_write(out / MARKER, dumps_json(marker))
        _fsync_dir(out)
        return report_status(out)


def _marker_files(out: Path) -> tuple[str, ...]:
    try:
        files = json.loads((out / MARKER).read_bytes()).get("files", {})
    except (OSError, ValueError, AttributeError):
        return ()
    return tuple(f for f in files if isinstance(f, str)) if isinstance(files, dict) else ()


def _dataset_sha256(folder: Path) -> str | None:
    try:
        manifest = json.loads((folder / "manifest.json").read_bytes())
        return manifest["event_table"]["sha256"]
    except (OSError, ValueError, KeyError, TypeError):
        return None


def report_status(out) -> ReportStatus:
    """Is ``out`` a complete report (module doc)?  Never raises for a bad folder."""
    out = Path(out)

    def no(reason: str) -> ReportStatus:
        return ReportStatus(out, False, f"{out}: incomplete report: {reason}")

    if not (out / MARKER).is_file():
        if (out / STAGING).exists():
            return no(f"a run was writing it (no {MARKER}; {STAGING}/ is the staged next one)")
        return no(f"no {MARKER} (never finished, or being rewritten)")
    try:
        marker = json.loads((out / MARKER).read_bytes())
    except (OSError, ValueError) as exc:
        return no(f"{MARKER} is unreadable ({exc})")
    if not isinstance(marker, dict) or (marker.get("schema"), marker.get("version")) != (
        SCHEMA,
        SCHEMA_VERSION,
    ):
        return no(f"{MARKER} is not a {SCHEMA} v{SCHEMA_VERSION} marker")
    files = marker.get("files")
    if not isinstance(files, dict) or not files:
        return no(f"{MARKER} lists no files")
    for name, digest in sorted(files.items()):
        path = out / name
        if ".." in Path(name).parts or Path(name).is_absolute() or not path.is_file():
            return no(f"{name} is missing")
        if sha256_file(path) != digest:
            return no(f"{name} differs from its generation (SHA-256)")
    dataset = marker.get("dataset")
    if dataset is not None:
        if not isinstance(dataset, dict) or not isinstance(dataset.get("path"), str):
            return no(f"{MARKER}: unreadable dataset entry")
        if _dataset_sha256(out / dataset["path"]) != dataset.get("event_table_sha256"):
            return no(f"the dataset {dataset['path']} changed since the report was written")
    return ReportStatus(out, True, "", tuple(sorted(files)))


def require_complete(out) -> ReportStatus:
    """:func:`report_status`, raising :class:`ReportIncompleteError` if incomplete."""
    status = report_status(out)
    if not status.complete:
        raise ReportIncompleteError(status.reason)
    return status
