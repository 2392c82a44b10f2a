"""Arrow tables of the dataset: the event table and per-episode signal tables."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pyarrow as pa

from affordance.dataset.record import EVENT_COLUMNS, STRING_COLUMNS, EpisodeRecord
from affordance.signals.kalman import CHANNELS, SAMPLE_RATE_HZ

__all__ = [
    "SIGNAL_PREFIXES",
    "WRENCH_COLUMNS",
    "event_table",
    "records_from_table",
    "signal_table",
]

WRENCH_COLUMNS = tuple(f"{side}_{ch}" for side in ("left", "right") for ch in CHANNELS)
"""Both wrists' wrenches, ``left_fx`` .. ``right_tz`` (frame as documented in SCHEMA.md)."""
SIGNAL_PREFIXES = ("q_", "v_", "gripper_", "gt_")
"""Other per-episode columns: joint positions/velocities, gripper states, ground truth."""


def event_table(records: list[EpisodeRecord]) -> pa.Table:
    """Records (already sorted) -> the event table with a fixed column order and types."""
    pose_extra = sorted({k for r in records for k in r.pose_extra})
    gt_extra = sorted({k for r in records for k in r.gt_extra})
    names: list[str] = []
    for name in EVENT_COLUMNS:
        names.append(name)
        if name == "pose_x_m":
            names.extend(pose_extra)
    names.extend(gt_extra)
    rows = [r.to_dict() for r in records]
    arrays, schema = [], []
    for name in names:
        if name in STRING_COLUMNS:
            typ = pa.string()
        elif name == "seed":
            typ = pa.int64()
        else:
            typ = pa.float64()
        arrays.append(pa.array([row.get(name) for row in rows], type=typ))
        schema.append(pa.field(name, typ, nullable=True))
    return pa.Table.from_arrays(arrays, schema=pa.schema(schema))


def records_from_table(table: pa.Table) -> list[EpisodeRecord]:
    """Inverse of :func:`event_table` (nulls in extra columns mean 'absent')."""
    return [EpisodeRecord.from_dict(row) for row in table.to_pylist()]


def signal_table(signals: pd.DataFrame, sample_rate_hz: float = SAMPLE_RATE_HZ) -> pa.Table:
    """Validate an episode's signals and return them as an Arrow table in canonical order.

    Required: ``t`` (s, uniform at ``sample_rate_hz``, finite) and the 12 wrench columns
    (finite float).  Other columns must start with one of :data:`SIGNAL_PREFIXES` and be
    numeric or boolean; ``q_``/``v_``/``gripper_`` must be finite, ``gt_`` may hold NaN.
    Order: ``t``, wrenches, then the other columns as given.
    """
    if not isinstance(signals, pd.DataFrame):
        raise ValueError(f"signals must be a pandas DataFrame, got {type(signals).__name__}")
    cols = [str(c) for c in signals.columns]
    if len(set(cols)) != len(cols) or not all(isinstance(c, str) for c in signals.columns):
        raise ValueError(f"signals column names must be unique strings, got {cols}")
    missing = [c for c in ("t", *WRENCH_COLUMNS) if c not in cols]
    if missing:
        raise ValueError(f"signals is missing required column(s) {missing}")
    if len(signals) < 2:
        raise ValueError(f"signals must have at least 2 rows, got {len(signals)}")
    other = [c for c in cols if c != "t" and c not in WRENCH_COLUMNS]
    bad = [c for c in other if not c.startswith(SIGNAL_PREFIXES)]
    if bad:
        raise ValueError(
            f"signals column(s) {bad} must start with one of {SIGNAL_PREFIXES} "
            "(or be t / a wrench column)"
        )
    out: dict[str, np.ndarray] = {}
    for c in ("t", *WRENCH_COLUMNS, *other):
        a = signals[c].to_numpy()
        if a.dtype.kind not in "biuf":
            raise ValueError(f"signals column {c!r} must be numeric or boolean, got {a.dtype}")
        if c == "t" or c in WRENCH_COLUMNS:
            a = a.astype(np.float64)
        if a.dtype.kind == "f" and not c.startswith("gt_") and not np.isfinite(a).all():
            i = int(np.flatnonzero(~np.isfinite(a))[0])
            raise ValueError(f"signals column {c!r} must be finite, got {a[i]!r} at row {i}")
        out[c] = a
    t = out["t"]
    dt = np.diff(t)
    expected = 1.0 / sample_rate_hz
    if np.any(np.abs(dt - expected) > 1e-6 * expected):
        raise ValueError(
            f"signals column 't' must be uniformly sampled at {sample_rate_hz:g} Hz "
            f"(steps of {expected:.9g} s), got steps in [{dt.min():.9g}, {dt.max():.9g}] s"
        )
    return pa.table(out)
