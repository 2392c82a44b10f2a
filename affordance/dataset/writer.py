"""Crash-safe, resumable, deterministic writer of a slip-event dataset (see ``SCHEMA.md``).

Commit protocol of one episode (``write_episode``):

1. ``episodes/<id>.parquet`` (signals) is written to a temporary file in the same
   folder, fsynced and ``os.replace``-d into place;
2. ``episodes/<id>.json`` (the row: the :class:`EpisodeRecord` plus the SHA-256 and
   size of the signals file) is written the same way.  **This rename is the commit.**

An episode counts as completed only if its row file parses, has this schema version,
a valid record, and a signals file with the recorded size and checksum.  A crash
leaves at most a temporary file or a signals file without a row: never listed,
deleted by :meth:`DatasetWriter.completed_episode_ids` (``repair=True``) for a redo.
:meth:`DatasetWriter.finalize` rebuilds ``events.parquet`` from the row files, sorted
by episode id, and writes ``manifest.json`` last (the dataset's commit).
"""

from __future__ import annotations

import json
import platform
import warnings
from pathlib import Path
from typing import Any

import pandas as pd
import pyarrow as pa

from affordance.dataset._io import TMP_SUFFIX, atomic_write, dumps_json, parquet_bytes, sha256_bytes
from affordance.dataset.record import (
    SCHEMA_NAME,
    SCHEMA_VERSION,
    STATUSES,
    EpisodeRecord,
    software_versions,
)
from affordance.dataset.tables import event_table, signal_table
from affordance.signals.kalman import SAMPLE_RATE_HZ

__all__ = ["DatasetError", "DatasetWarning", "DatasetWriter"]

CAMPAIGN = "campaign.json"
EVENTS = "events.parquet"
MANIFEST = "manifest.json"
EPISODES = "episodes"


class DatasetError(ValueError):
    """A dataset on disk is inconsistent (bad checksum, schema version, missing file)."""


class DatasetWarning(UserWarning):
    """A partial or corrupted episode was found (and removed for a redo)."""


def _meta(kind: str, **extra: str) -> dict[str, str]:
    return {"affordance.schema": SCHEMA_NAME, "affordance.schema_version": str(SCHEMA_VERSION),
            "affordance.table": kind, **extra}  # fmt: skip


def check_episode(directory: Path, row_path: Path) -> tuple[dict | None, str | None]:
    """Parse and verify one row file; return ``(row, None)`` or ``(None, reason)``."""
    try:
        row = json.loads(row_path.read_bytes())
    except (OSError, ValueError) as exc:
        return None, f"unreadable row file {row_path.name}: {exc}"
    if not isinstance(row, dict) or row.get("schema") != SCHEMA_NAME:
        return None, f"{row_path.name} is not a {SCHEMA_NAME} row file"
    if row.get("schema_version") != SCHEMA_VERSION:
        return None, (
            f"{row_path.name}: schema version found {row.get('schema_version')!r}, "
            f"expected {SCHEMA_VERSION}"
        )
    try:
        record = EpisodeRecord.from_dict(row["record"])
        sig = row["signals"]
        if sig is None:  # a failed episode that recorded no signals (it raised or crashed)
            if record.status != "failed":
                return None, f"{row_path.name}: a completed episode must have signals"
            if record.episode_id != row_path.stem:
                return None, f"{row_path.name} holds episode {record.episode_id!r}"
            row["record_obj"] = record
            return row, None
        if sig["path"] != f"{EPISODES}/{row_path.stem}.parquet":  # never a file elsewhere
            return None, f"{row_path.name}: signals path {sig['path']!r} is not its own"
        sig_path = directory / sig["path"]
        expected, size = str(sig["sha256"]), int(sig["n_bytes"])
    except (KeyError, TypeError, ValueError) as exc:
        return None, f"{row_path.name}: invalid row: {exc}"
    if record.episode_id != row_path.stem:
        return None, f"{row_path.name} holds episode {record.episode_id!r}"
    if not sig_path.is_file():
        return None, f"signals file {sig['path']} is missing"
    data = sig_path.read_bytes()
    if len(data) != size or sha256_bytes(data) != expected:
        return None, (
            f"signals file {sig['path']} is corrupted or partial: {len(data)} bytes, "
            f"SHA-256 {sha256_bytes(data)[:12]}..., expected {size} bytes, {expected[:12]}..."
        )
    row["record_obj"] = record
    return row, None


def _signals_entry(sig: dict | None) -> dict:
    if sig is None:  # failed before recording signals
        return {"path": None, "sha256": None, "n_bytes": 0, "n_samples": 0}
    return {k: sig[k] for k in ("path", "sha256", "n_bytes", "n_samples")}


class DatasetWriter:
    """Write episodes of one campaign into ``path`` (created if needed).

    Parameters
    ----------
    path : str or Path
        Dataset folder.  Re-opening an existing folder resumes it; the campaign seed,
        config and sample rate must then match the ones it was created with.
    campaign_seed : int
        Seed of the campaign (stored in the manifest).
    config : dict
        JSON-serializable campaign configuration (stored in the manifest).
    sample_rate_hz : float
        Sample rate the signal files must have (650 Hz, [Vina] Sec. V).
    object_info : dict, optional
        Where the campaign's object was found (``ObjectRef.to_dict()`` plus the campaign
        file's folder), stored as the manifest's ``campaign.object`` so that a report
        finds the object's ground truth again; not part of the campaign's identity (a
        moved project folder still resumes).

    Several processes may call :meth:`write_episode` for *different* episodes at once;
    run :meth:`completed_episode_ids` with ``repair=True`` and :meth:`finalize` from
    one process while no one writes.
    """

    def __init__(
        self,
        path,
        *,
        campaign_seed: int,
        config: dict,
        sample_rate_hz: float = SAMPLE_RATE_HZ,
        object_info: dict | None = None,
    ) -> None:
        if isinstance(campaign_seed, bool) or not isinstance(campaign_seed, int):
            raise ValueError(f"campaign_seed must be an integer, got {campaign_seed!r}")
        if not isinstance(config, dict):
            raise ValueError(f"config must be a dict, got {type(config).__name__}")
        try:
            config_json = json.loads(json.dumps(config, sort_keys=True, allow_nan=False))
        except (TypeError, ValueError) as exc:
            raise ValueError(f"config must be JSON-serializable (no NaN/inf): {exc}") from exc
        self.path = Path(path)
        self.campaign = {"seed": campaign_seed, "config": config_json,
                         "sample_rate_hz": float(sample_rate_hz)}  # fmt: skip
        if object_info is not None:  # where the object was found (not part of the identity)
            self.campaign["object"] = json.loads(json.dumps(object_info, allow_nan=False))
        self.problems: list[tuple[str, str]] = []
        (self.path / EPISODES).mkdir(parents=True, exist_ok=True)
        camp = self.path / CAMPAIGN
        if camp.exists():
            try:
                old = json.loads(camp.read_bytes())
            except (OSError, ValueError) as exc:
                raise DatasetError(f"{camp}: unreadable ({exc}); use another folder") from None
            if not isinstance(old, dict) or not isinstance(old.get("campaign", {}), dict):
                raise DatasetError(f"{camp}: not a campaign file; use another folder")
            for key in ("seed", "sample_rate_hz", "config"):
                if old.get("campaign", {}).get(key) != self.campaign[key]:
                    raise ValueError(
                        f"{camp} was created with a different campaign {key}: "
                        f"found {old.get('campaign', {}).get(key)!r}, got {self.campaign[key]!r}"
                    )
        else:
            doc = {"schema": SCHEMA_NAME, "schema_version": SCHEMA_VERSION,
                   "campaign": self.campaign}  # fmt: skip
            atomic_write(camp, dumps_json(doc))

    # -- episodes -------------------------------------------------------------------------------
    def _row_path(self, episode_id: str) -> Path:
        return self.path / EPISODES / f"{episode_id}.json"

    def write_episode(
        self, record: EpisodeRecord, signals: pd.DataFrame | None, *, overwrite: bool = False
    ) -> Path | None:
        """Atomically store one episode (signals, then its row = the commit).

        ``signals=None`` is allowed only for a *failed* record (an episode that raised or
        whose process died before it recorded anything): its row then has
        ``"signals": null``.  Raises ``ValueError`` if the episode exists (unless
        ``overwrite``) or the inputs are invalid (nothing is written then).  Returns the
        signals file's path (``None`` without signals).
        """
        if not isinstance(record, EpisodeRecord):
            raise ValueError(f"record must be an EpisodeRecord, got {type(record).__name__}")
        if signals is None and record.status != "failed":
            raise ValueError(
                f"episode {record.episode_id!r}: signals=None is only allowed for a failed "
                f"record, got status {record.status!r}"
            )
        table = None if signals is None else signal_table(signals, self.campaign["sample_rate_hz"])
        row_path = self._row_path(record.episode_id)
        if row_path.exists():
            if not overwrite:
                raise ValueError(
                    f"episode {record.episode_id!r} already exists in {self.path} "
                    "(pass overwrite=True to replace it)"
                )
            row_path.unlink()  # un-commit first
        (self.path / MANIFEST).unlink(missing_ok=True)  # the dataset is open again
        if table is None:
            (self.path / EPISODES / f"{record.episode_id}.parquet").unlink(missing_ok=True)
            row = {"schema": SCHEMA_NAME, "schema_version": SCHEMA_VERSION,
                   "record": record.to_dict(), "signals": None}  # fmt: skip
            atomic_write(row_path, dumps_json(row))
            return None
        data = parquet_bytes(
            table, _meta("signals", **{"affordance.episode_id": record.episode_id})
        )
        sig_rel = f"{EPISODES}/{record.episode_id}.parquet"
        atomic_write(self.path / sig_rel, data)
        row = {
            "schema": SCHEMA_NAME,
            "schema_version": SCHEMA_VERSION,
            "record": record.to_dict(),
            "signals": {"path": sig_rel, "sha256": sha256_bytes(data), "n_bytes": len(data),
                        "n_samples": table.num_rows, "columns": table.column_names},
        }  # fmt: skip
        atomic_write(row_path, dumps_json(row))
        return self.path / sig_rel

    def _scan(self, *, repair: bool) -> tuple[dict[str, dict], list[tuple[str, str]]]:
        ep_dir = self.path / EPISODES
        good: dict[str, dict] = {}
        problems: list[tuple[str, str]] = []
        for row_path in sorted(ep_dir.glob("*.json")):
            if row_path.name.startswith("."):
                continue
            row, why = check_episode(self.path, row_path)
            if row is None:
                problems.append((row_path.stem, why))
                if repair:
                    row_path.unlink(missing_ok=True)
                    (ep_dir / f"{row_path.stem}.parquet").unlink(missing_ok=True)
            else:
                good[row_path.stem] = row
        for sig in sorted(ep_dir.glob("*.parquet")):
            if not sig.name.startswith(".") and sig.stem not in good and repair:
                if not any(p[0] == sig.stem for p in problems):
                    problems.append((sig.stem, f"{sig.name} has no row file (interrupted write)"))
                sig.unlink(missing_ok=True)
        if repair:
            for tmp in ep_dir.glob(f".*{TMP_SUFFIX}"):
                tmp.unlink(missing_ok=True)
        return good, problems

    def completed_episode_ids(self, *, repair: bool = True) -> list[str]:
        """Sorted ids of verified, committed episodes (for resuming a campaign).

        Each row file and its signals checksum are verified.  A corrupted or partial
        episode is never listed: it is reported in :attr:`problems` and a
        :class:`DatasetWarning`, and with ``repair=True`` its files (and stray temporary
        files) are deleted so that it can be redone.
        """
        good, self.problems = self._scan(repair=repair)
        if self.problems:
            lines = "; ".join(f"{i}: {why}" for i, why in self.problems)
            action = "removed for a redo" if repair else "not removed (repair=False)"
            warnings.warn(f"{len(self.problems)} bad episode(s) {action}: {lines}",
                          DatasetWarning, stacklevel=2)  # fmt: skip
        return sorted(good)

    # -- finalize -------------------------------------------------------------------------------
    def finalize(self) -> dict[str, Any]:
        """Write ``events.parquet`` and ``manifest.json`` (atomically); return the manifest.

        Rows are sorted by episode id, so the files depend only on the content, not on
        the order episodes completed in.  Raises :class:`DatasetError` if any episode
        fails verification (run :meth:`completed_episode_ids` and redo it).
        """
        good, problems = self._scan(repair=False)
        if problems:
            lines = "; ".join(f"{i}: {why}" for i, why in problems)
            raise DatasetError(f"cannot finalize {self.path}: {lines}")
        ids = sorted(good)
        table = event_table([good[i]["record_obj"] for i in ids])
        events = parquet_bytes(table, _meta("events"))
        atomic_write(self.path / EVENTS, events)
        statuses = [good[i]["record"]["status"] for i in ids]
        manifest = {
            "schema": {"name": SCHEMA_NAME, "version": SCHEMA_VERSION},
            "created_by": {
                "writer": "affordance.dataset.DatasetWriter",
                **software_versions(),
                "pandas": pd.__version__,
                "pyarrow": pa.__version__,
                "python": platform.python_version(),
                "note": "no wall-clock timestamps: identical content gives identical files",
            },
            "campaign": self.campaign,
            "event_table": {"path": EVENTS, "sha256": sha256_bytes(events),
                            "n_bytes": len(events), "n_rows": table.num_rows},
            "counts": {s: statuses.count(s) for s in STATUSES},
            "episodes": [
                {"episode_id": i, "procedure": good[i]["record"]["procedure"],
                 "status": good[i]["record"]["status"], **_signals_entry(good[i]["signals"])}
                for i in ids
            ],
        }  # fmt: skip
        atomic_write(self.path / MANIFEST, dumps_json(manifest))
        return manifest
