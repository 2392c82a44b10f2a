"""Load a finalized slip-event dataset, verifying its schema version and checksums."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pandas as pd
import pyarrow as pa

from affordance.dataset._io import read_parquet_bytes, sha256_bytes
from affordance.dataset.record import SCHEMA_NAME, SCHEMA_VERSION, EpisodeRecord
from affordance.dataset.tables import records_from_table
from affordance.dataset.writer import MANIFEST, DatasetError

__all__ = ["Dataset", "load"]


def _read_verified(path: Path, rel: str, sha256: str, n_bytes: int | None = None) -> bytes:
    f = path / rel
    if not f.is_file():
        raise DatasetError(f"{f}: file listed in the manifest is missing")
    data = f.read_bytes()
    got = sha256_bytes(data)
    if got != sha256 or (n_bytes is not None and len(data) != n_bytes):
        raise DatasetError(
            f"{f}: checksum mismatch (corrupted or partial file): SHA-256 {got}, "
            f"{len(data)} bytes; manifest says {sha256}, {n_bytes} bytes"
        )
    return data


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
        table = read_parquet_bytes(data)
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
        manifest = json.loads(mf.read_bytes())
        schema = manifest["schema"]
        name, version = schema["name"], schema["version"]
    except (ValueError, KeyError, TypeError) as exc:
        raise DatasetError(f"{mf}: unreadable manifest: {exc}") from exc
    if name != SCHEMA_NAME:
        raise DatasetError(f"{mf}: schema {name!r} found, expected {SCHEMA_NAME!r}")
    if version != SCHEMA_VERSION:
        raise DatasetError(
            f"{mf}: schema version found {version!r}, expected {SCHEMA_VERSION} "
            f"(this is affordance's reader for {SCHEMA_NAME} v{SCHEMA_VERSION})"
        )
    et = manifest["event_table"]
    table = read_parquet_bytes(_read_verified(path, et["path"], et["sha256"], et["n_bytes"]))
    _check_table_meta(table, path / et["path"])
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
