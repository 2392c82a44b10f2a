"""Deterministic file contents and checksums for the dataset; the atomic write is the
project's one (:func:`affordance._datafile.atomic_write`, re-exported here)."""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

from affordance._datafile import TMP_SUFFIX, atomic_write

__all__ = [
    "TMP_SUFFIX",
    "atomic_write",
    "dumps_json",
    "parquet_bytes",
    "read_parquet_bytes",
    "sha256_bytes",
    "sha256_file",
]

_PARQUET = {
    "compression": "zstd",
    "compression_level": 3,
    "row_group_size": 1 << 16,
    "use_dictionary": False,
    "write_statistics": True,
    "version": "2.6",
    "data_page_version": "1.0",
}
"""Fixed Parquet settings: same table -> same bytes (no timestamps are written)."""


def sha256_bytes(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def sha256_file(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def _encode_nan(obj: Any) -> Any:
    if isinstance(obj, float) and not math.isfinite(obj):
        if math.isnan(obj):
            return "NaN"
        raise ValueError(f"cannot store {obj!r} in JSON")
    if isinstance(obj, dict):
        return {str(k): _encode_nan(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_encode_nan(v) for v in obj]
    return obj


def dumps_json(obj: Any) -> bytes:
    """Canonical JSON: sorted keys, NaN as the string "NaN" (strict JSON), no inf."""
    text = json.dumps(_encode_nan(obj), sort_keys=True, indent=2, allow_nan=False)
    return (text + "\n").encode("utf-8")


def parquet_bytes(table: pa.Table, metadata: dict[str, str]) -> bytes:
    """Serialize ``table`` with fixed settings and only ``metadata`` as schema metadata."""
    table = table.replace_schema_metadata({k.encode(): v.encode() for k, v in metadata.items()})
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink, **_PARQUET)
    return sink.getvalue().to_pybytes()


def read_parquet_bytes(data: bytes) -> pa.Table:
    """Parquet bytes -> table, read from a copy in Arrow-owned memory.

    Not from ``pa.BufferReader(data)`` on the Python bytes: such a buffer must take the GIL
    when it is released, and Arrow's reader may drop its last reference on one of its worker
    threads after the read returns.  At interpreter exit that thread is then ended by
    Python inside a C++ destructor: ``terminate called without an active exception`` and
    exit code -6, about 1 run in 30 of a script that reads Parquet bytes and exits
    (pyarrow 26, measured; apache/arrow#34314).  An Arrow-owned copy is released without
    Python.
    """
    sink = pa.BufferOutputStream()
    sink.write(data)
    return pq.read_table(pa.BufferReader(sink.getvalue()))
