"""Load a finalized slip-event dataset, verifying its schema version, structure and checksums.

A dataset folder is data: loading it parses JSON and Parquet, verifies SHA-256 checksums
and validates every field -- the manifest's structure and types, file paths that stay
inside the folder, and every row of the event table through :class:`EpisodeRecord`'s
checks.  Anything wrong raises :class:`DatasetError` in one line naming the file and the
field (``docs/SECURITY.md``).
"""

from __future__ import annotations

import json
import re
from pathlib import Path, PurePosixPath
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa

from affordance.dataset._io import read_parquet_bytes, sha256_bytes
from affordance.dataset.record import SCHEMA_NAME, SCHEMA_VERSION, EpisodeRecord
from affordance.dataset.tables import records_from_table
from affordance.dataset.writer import MANIFEST, DatasetError

_SHA256 = re.compile(r"^[0-9a-f]{64}$")

__all__ = ["Dataset", "load"]


def _read_verified(path: Path, rel: str, sha256: str, n_bytes: int | None = None) -> bytes:
    f = path / rel
    if not f.is_file():
        raise DatasetError(f"{f}: file listed in the manifest is missing")
    if not f.resolve().is_relative_to(path.resolve()):
        raise DatasetError(f"{f}: a file outside the dataset folder {path}")
    data = f.read_bytes()
    got = sha256_bytes(data)
    if got != sha256 or (n_bytes is not None and len(data) != n_bytes):
        raise DatasetError(
            f"{f}: checksum mismatch (corrupted or partial file): SHA-256 {got}, "
            f"{len(data)} bytes; manifest says {sha256}, {n_bytes} bytes"
        )
    return data


def _reject_constant(token: str):
    raise ValueError(f"non-finite number {token} (strict JSON has none)")


def _bad(mf: Path, field: str, message: str):
    raise DatasetError(f"{mf}: field {field!r}: {message}")


def _rel_path(mf: Path, field: str, value) -> str:
    """A file path of the manifest: relative, inside the dataset folder, POSIX."""
    if not isinstance(value, str) or not value:
        _bad(mf, field, f"expected a relative file path, got {value!r}")
    pp = PurePosixPath(value)
    if pp.is_absolute() or ".." in pp.parts or "\\" in value or value.startswith("~"):
        _bad(mf, field, f"expected a path inside the dataset folder, got {value!r}")
    return value


def _file_entry(mf: Path, field: str, entry, *, optional: bool = False) -> None:
    """``{"path", "sha256", "n_bytes"}`` of one file (all ``None`` / 0 when ``optional``)."""
    if not isinstance(entry, dict):
        _bad(mf, field, f"expected an object, got {type(entry).__name__}")
    for key in ("path", "sha256", "n_bytes"):
        if key not in entry:
            _bad(mf, f"{field}.{key}", "missing")
    if optional and entry["path"] is None:
        return
    _rel_path(mf, f"{field}.path", entry["path"])
    if not isinstance(entry["sha256"], str) or not _SHA256.match(entry["sha256"]):
        _bad(mf, f"{field}.sha256", f"expected 64 hex digits, got {entry['sha256']!r}")
    n = entry["n_bytes"]
    if isinstance(n, bool) or not isinstance(n, int) or n < 0:
        _bad(mf, f"{field}.n_bytes", f"expected a byte count >= 0, got {n!r}")


def _check_manifest(mf: Path, manifest) -> None:
    """The manifest's structure: event table entry and the list of episodes."""
    if not isinstance(manifest, dict):
        raise DatasetError(f"{mf}: expected a JSON object, got {type(manifest).__name__}")
    for key in ("event_table", "episodes"):
        if key not in manifest:
            _bad(mf, key, "missing (not a finalized dataset manifest)")
    _file_entry(mf, "event_table", manifest["event_table"])
    episodes = manifest["episodes"]
    if not isinstance(episodes, list):
        _bad(mf, "episodes", f"expected a list of episode entries, got {episodes!r:.60}")
    seen = set()
    for i, e in enumerate(episodes):
        _file_entry(mf, f"episodes[{i}]", e, optional=True)
        eid = e.get("episode_id")
        if not isinstance(eid, str) or not eid or eid in seen:
            _bad(mf, f"episodes[{i}].episode_id", f"expected a new episode id, got {eid!r}")
        seen.add(eid)
    counts = manifest.get("counts", {})
    if not isinstance(counts, dict):
        _bad(mf, "counts", f"expected an object, got {counts!r:.60}")


#: Largest magnitudes an event-table column may hold (SI; a row beyond is no measurement of
#: a hand with a 40 N grip): poses 1 km (or rad), forces 1 MN, torques 100 kN m, times 1e6 s.
RANGES = {
    "pose_": 1e3,
    "grip_force_N": 1e4,
    "f_slip_N": 1e6,
    "f_t_star_N": 1e6,
    "gt_f_slip_N": 1e6,
    "tau_slip_Nm": 1e5,
    "tau_n_star_Nm": 1e5,
    "gt_tau_slip_Nm": 1e5,
    "onset_time_s": 1e6,
    "gt_mu_static": 1e3,
}


def _check_ranges(table: pa.Table, where: Path) -> None:
    for name in table.column_names:
        limit = RANGES.get(name) or (RANGES["pose_"] if name.startswith("pose_") else None)
        if limit is None or not pa.types.is_floating(table.schema.field(name).type):
            continue
        values = table.column(name).to_numpy(zero_copy_only=False).astype(float)
        with np.errstate(invalid="ignore"):
            bad = np.flatnonzero(np.abs(values) > limit)
        if bad.size:
            i = int(bad[0])
            eid = table.column("episode_id")[i].as_py()
            raise DatasetError(
                f"{where}: row {i} (episode {eid!r}): {name} must be within +-{limit:g}, "
                f"got {float(values[i])!r}"
            )


def _check_rows(table: pa.Table, where: Path) -> None:
    """Every row of the event table must be a valid :class:`EpisodeRecord` in :data:`RANGES`."""
    try:
        rows = table.to_pylist()
    except (pa.ArrowException, ValueError, TypeError) as exc:
        raise DatasetError(f"{where}: unreadable event table ({exc})") from None
    for i, row in enumerate(rows):
        try:
            EpisodeRecord.from_dict(row)
        except (ValueError, TypeError) as exc:
            eid = row.get("episode_id") if isinstance(row, dict) else None
            raise DatasetError(f"{where}: row {i} (episode {eid!r}): {exc}") from None
    _check_ranges(table, where)


def _check_table_meta(table: pa.Table, where: Path) -> None:
    meta = {k.decode(): v.decode() for k, v in (table.schema.metadata or {}).items()}
    name, version = meta.get("affordance.schema"), meta.get("affordance.schema_version")
    if name != SCHEMA_NAME or version != str(SCHEMA_VERSION):
        raise DatasetError(
            f"{where}: schema {name!r} version found {version!r}, "
            f"expected {SCHEMA_NAME!r} version {SCHEMA_VERSION}"
        )


class Dataset:
    """A loaded dataset: :attr:`manifest`, :attr:`events`, :meth:`to_pandas`, :meth:`signals`."""

    def __init__(self, path: Path, manifest: dict[str, Any], table: pa.Table) -> None:
        self.path = path
        self.manifest = manifest
        self._table = table
        self._episodes = {e["episode_id"]: e for e in manifest["episodes"]}
        self._events: list[EpisodeRecord] | None = None

    def __len__(self) -> int:
        return self._table.num_rows

    def __repr__(self) -> str:
        c = self.manifest.get("counts", {})
        return f"Dataset({str(self.path)!r}, {len(self)} episodes, counts={c})"

    @property
    def episode_ids(self) -> list[str]:
        return list(self._episodes)

    @property
    def events(self) -> list[EpisodeRecord]:
        """The event table as typed records, sorted by episode id."""
        if self._events is None:
            self._events = records_from_table(self._table)
        return self._events

    def to_pandas(self) -> pd.DataFrame:
        """The event table (``gt_*`` columns are validation-only ground truth)."""
        return self._table.to_pandas()

    def signals(self, episode_id: str) -> pd.DataFrame:
        """The 650 Hz signals of one episode (checksum verified on every read)."""
        if episode_id not in self._episodes:
            raise KeyError(f"no episode {episode_id!r} in {self.path}")
        e = self._episodes[episode_id]
        if e["path"] is None:
            raise DatasetError(
                f"episode {episode_id!r} in {self.path} failed before it recorded any signals "
                "(see its failure_reason in the event table)"
            )
        data = _read_verified(self.path, e["path"], e["sha256"], e["n_bytes"])
        try:
            table = read_parquet_bytes(data)
        except (pa.ArrowException, OSError, ValueError) as exc:
            raise DatasetError(f"{self.path / e['path']}: unreadable Parquet ({exc})") from None
        _check_table_meta(table, self.path / e["path"])
        return table.to_pandas()


def load(path, *, verify: bool = True) -> Dataset:
    """Open a finalized dataset folder.

    Checks the manifest's schema name and version (:class:`DatasetError` saying which
    version was found and which is expected), the event table's checksum and, with
    ``verify=True``, every episode file's checksum (the error names the bad file).
    """
    path = Path(path)
    mf = path / MANIFEST
    if not mf.is_file():
        raise DatasetError(
            f"{mf} not found: not a dataset, or not finalized (call DatasetWriter.finalize())"
        )
    try:
        manifest = json.loads(mf.read_bytes(), parse_constant=_reject_constant)
        schema = manifest["schema"]
        name, version = schema["name"], schema["version"]
    except (ValueError, KeyError, TypeError, RecursionError) as exc:
        raise DatasetError(f"{mf}: unreadable manifest: {type(exc).__name__}: {exc}") from None
    if name != SCHEMA_NAME:
        raise DatasetError(f"{mf}: schema {name!r} found, expected {SCHEMA_NAME!r}")
    if version != SCHEMA_VERSION:
        raise DatasetError(
            f"{mf}: schema version found {version!r}, expected {SCHEMA_VERSION} "
            f"(this is affordance's reader for {SCHEMA_NAME} v{SCHEMA_VERSION})"
        )
    _check_manifest(mf, manifest)
    et = manifest["event_table"]
    data = _read_verified(path, et["path"], et["sha256"], et["n_bytes"])
    try:
        table = read_parquet_bytes(data)
    except (pa.ArrowException, OSError, ValueError) as exc:
        raise DatasetError(f"{path / et['path']}: unreadable Parquet ({exc})") from None
    _check_table_meta(table, path / et["path"])
    if "episode_id" not in table.column_names:
        raise DatasetError(f"{path / et['path']}: no episode_id column")
    _check_rows(table, path / et["path"])
    ids = table.column("episode_id").to_pylist()
    listed = [e["episode_id"] for e in manifest["episodes"]]
    if ids != listed:
        raise DatasetError(f"{path / et['path']}: episode ids differ from {mf}'s episode list")
    if verify:
        for e in manifest["episodes"]:
            if e["path"] is None:  # a failed episode without signals
                continue
            _read_verified(path, e["path"], e["sha256"], e["n_bytes"])
    return Dataset(path, manifest, table)
