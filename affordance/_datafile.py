"""Model files as inert data: a checksummed ``.npz`` archive and the checks of what it holds.

The saved GPs (:mod:`affordance.gp.io`) and affordance models (:mod:`affordance.query.io`)
are numpy ``.npz`` archives (uncompressed zip, read with ``allow_pickle=False``) of

* ``metadata``: a 0-d unicode array holding a JSON object (strict JSON: no ``NaN`` or
  ``Infinity`` tokens) with at least ``schema`` and ``version``;
* numeric arrays (float64 or int64; no object arrays: nothing is unpickled);
* ``sha256``: the SHA-256 of the metadata text and every array's name, dtype, shape and
  bytes (:func:`content_sha256`), from schema versions that carry it.

Reading such a file never imports or calls anything it names: a file is parsed, checked
field by field and turned into numbers.  :func:`read_archive` fails with ``error`` (the
caller's ``ValueError`` subclass), in one line naming the file and the field, on a missing
or truncated file, a damaged zip (bit flips: the zip's CRC-32 and the SHA-256), an entry
that is not a plain numeric array, metadata that is not a JSON object, another schema, or
a version this reader does not know (older or newer).  :class:`Fields` checks the content
(structure, types, shapes, finiteness, ranges).  The SHA-256 detects accidental damage;
it is no signature: whoever can write a file can recompute it (docs/SECURITY.md).

:func:`atomic_write` is the project's one atomic file write (model files, the dataset,
object sidecars, generated models, reports): readers see the old file or the new one,
never a partial one.
"""

from __future__ import annotations

import hashlib
import io
import json
import math
import os
import secrets
import zipfile
from collections.abc import Iterable
from pathlib import Path

import numpy as np

__all__ = [
    "MAX_FILE_BYTES",
    "TMP_SUFFIX",
    "Fields",
    "atomic_write",
    "atomic_write_text",
    "content_sha256",
    "fsync_dir",
    "read_archive",
    "write_archive",
]

TMP_SUFFIX = ".tmp"
"""Suffix of the temporary files :func:`atomic_write` renames (``.<name>.<random>.tmp``)."""

MAX_FILE_BYTES = 1 << 30
"""Largest model file read (1 GiB; a 10^4-point GP with 10 features is about 1 MB)."""

_CHECKSUM = "sha256"
_MAX_ENTRIES = 256


def content_sha256(metadata_text: str, arrays: dict[str, np.ndarray]) -> str:
    """SHA-256 of the metadata text and each array (sorted by name: name, dtype, shape, bytes)."""
    h = hashlib.sha256()
    h.update(b"metadata\0" + metadata_text.encode("utf-8") + b"\0")
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        h.update(f"{name}\0{a.dtype.str}\0{a.shape}\0".encode())
        h.update(a.tobytes())
    return h.hexdigest()


def write_archive(path, metadata: dict, arrays: dict[str, np.ndarray]) -> None:
    """Write ``metadata`` and ``arrays`` with their SHA-256, atomically (:func:`atomic_write`).

    Raises ``ValueError`` for metadata that is not strict JSON (NaN, inf) or an array that
    is not numeric.
    """
    path = Path(path)
    text = json.dumps(metadata, indent=1, allow_nan=False)
    for name, a in arrays.items():
        if np.asarray(a).dtype.kind not in "fiu":
            raise ValueError(f"array {name!r} must be numeric, got dtype {np.asarray(a).dtype}")
    arrays = {k: np.ascontiguousarray(v) for k, v in arrays.items()}
    digest = content_sha256(text, arrays)
    buffer = io.BytesIO()
    np.savez(buffer, metadata=np.array(text), **arrays, **{_CHECKSUM: np.array(digest)})
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(path, buffer.getvalue())


def fsync_dir(path: Path) -> None:
    """fsync a folder (its entries: a rename in it survives a power cut); no-op where
    folders cannot be opened."""
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:  # pragma: no cover - e.g. platforms without directory fds
        return
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover
        pass
    finally:
        os.close(fd)


def atomic_write(path, data: bytes) -> None:
    """Write ``data`` to a temporary file in the same folder, fsync, ``os.replace``.

    Readers see the old file or the new one, never a partial one; on any error the
    temporary file is removed and the error re-raised.
    """
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{secrets.token_hex(6)}{TMP_SUFFIX}")
    try:
        with open(tmp, "xb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    fsync_dir(path.parent)


def atomic_write_text(path, text: str) -> None:
    """:func:`atomic_write` of ``text`` as UTF-8."""
    atomic_write(path, text.encode("utf-8"))


def _reject_constant(token: str):
    raise ValueError(f"non-finite number {token} (strict JSON has none)")


def _entries(path: Path, error: type[ValueError], what: str) -> None:
    """Zip-level checks before numpy reads any array: plain stored ``.npy`` entries whose
    headers declare a numeric (or text) dtype and exactly the bytes the entry holds."""
    try:
        with zipfile.ZipFile(path) as zf:
            infos = zf.infolist()
            names = [i.filename for i in infos]
            if len(infos) > _MAX_ENTRIES or len(set(names)) != len(names):
                raise error(f"{path}: not {what} ({len(infos)} entries, duplicated or too many)")
            for info in infos:
                _entry(zf, info, path, error, what)
    except error:
        raise
    except Exception as exc:  # untrusted bytes: zipfile, numpy's header parser (tokenize, ast)
        raise error(
            f"{path}: not {what} (damaged or truncated: {type(exc).__name__}: {exc})"
        ) from None


def _entry(zf: zipfile.ZipFile, info: zipfile.ZipInfo, path: Path, error, what: str) -> None:
    name = info.filename
    if info.compress_type != zipfile.ZIP_STORED or not name.endswith(".npy"):
        raise error(
            f"{path}: entry {name!r} is not a stored .npy array ({what} holds uncompressed "
            "numpy arrays only)"
        )
    with zf.open(info) as fh:
        version = np.lib.format.read_magic(fh)
        if version == (1, 0):
            shape, _, dtype = np.lib.format.read_array_header_1_0(fh)
        elif version == (2, 0):
            shape, _, dtype = np.lib.format.read_array_header_2_0(fh)
        else:
            raise error(f"{path}: entry {name!r}: unsupported .npy version {version}")
        header = fh.tell()
    if dtype.hasobject or dtype.kind not in "fiuU" or dtype.fields is not None:
        raise error(f"{path}: entry {name!r} has dtype {dtype}, expected plain numbers or text")
    n_bytes = math.prod(shape) * dtype.itemsize
    if n_bytes != info.file_size - header:
        raise error(
            f"{path}: entry {name!r} declares {n_bytes} bytes of data but holds "
            f"{info.file_size - header} (a damaged file)"
        )


def read_archive(
    path, *, error: type[ValueError], what: str, schema: str, versions: Iterable[int]
) -> tuple[dict, dict[str, np.ndarray], int]:
    """``(metadata, arrays, version)`` of a file written by :func:`write_archive` (module doc).

    ``what``: the file's kind with its article ("an affordance model"); ``versions``: the
    schema versions this reader knows; from version 2 on the SHA-256 is
    required and verified.  Raises ``FileNotFoundError`` for a missing file and ``error``
    for anything else wrong.
    """
    path = Path(path)
    known = tuple(versions)
    if not path.exists():
        raise FileNotFoundError(f"{path}: no such file (expected {what})")
    if not path.is_file():
        raise error(f"{path}: not a file ({what} is one file)")
    size = path.stat().st_size
    if size > MAX_FILE_BYTES:
        raise error(f"{path}: {size} bytes, more than the {MAX_FILE_BYTES} {what} may have")
    _entries(path, error, what)
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files}
    except Exception as exc:  # untrusted bytes: every failure to parse them is damage
        raise error(
            f"{path}: not {what} (damaged or truncated: {type(exc).__name__}: {exc})"
        ) from None
    meta = arrays.pop("metadata", None)
    if meta is None or meta.dtype.kind != "U" or meta.ndim != 0:
        raise error(f"{path}: not {what} (no 'metadata' entry)")
    text = str(meta)
    try:
        meta = json.loads(text, parse_constant=_reject_constant)
    except (ValueError, RecursionError) as exc:
        raise error(f"{path}: metadata is not valid strict JSON ({exc})") from None
    if not isinstance(meta, dict):
        raise error(f"{path}: metadata must be a JSON object, got {type(meta).__name__}")
    version = _version(path, meta, error, schema, known)
    digest = arrays.pop(_CHECKSUM, None)
    if version >= 2:
        if digest is None or digest.dtype.kind != "U" or digest.ndim != 0:
            raise error(f"{path}: no '{_CHECKSUM}' checksum entry (required from version 2)")
        got = content_sha256(text, arrays)
        if got != str(digest):
            raise error(
                f"{path}: checksum mismatch (a damaged or altered file): SHA-256 of the content "
                f"{got}, the file says {digest!s}"
            )
    for name, a in arrays.items():
        if a.dtype.kind not in "fiu" or a.dtype.byteorder == ">":
            raise error(f"{path}: entry {name!r} has dtype {a.dtype}, expected float or int")
    return meta, arrays, version


def _version(path: Path, meta: dict, error: type[ValueError], schema: str, known: tuple) -> int:
    """The metadata's schema version, one of ``known``; ``error`` naming what was found."""
    found, version = meta.get("schema"), meta.get("version")
    if found != schema:
        raise error(f"{path}: found schema {found!r} version {version!r}, expected {schema!r}")
    if isinstance(version, bool) or not isinstance(version, int) or version not in known:
        hint = ""
        if isinstance(version, int) and not isinstance(version, bool) and version > max(known):
            hint = " (written by a newer affordance: upgrade to read it)"
        raise error(
            f"{path}: found schema {schema!r} version {version!r}, expected schema {schema!r} "
            f"version {' or '.join(map(str, known))}{hint}"
        )
    return version


class Fields:
    """Checks of a loaded file's fields; each failure raises ``error`` naming file and field.

    ``error(f"{path}: field {name!r}: expected ..., got ...")``: one line that says what to
    fix (or that the file is damaged).
    """

    def __init__(self, path, error: type[ValueError]) -> None:
        self.path = Path(path)
        self.error = error

    def fail(self, field: str, message: str):
        raise self.error(f"{self.path}: field {field!r}: {message}")

    def mapping(self, field: str, value, *, allowed: Iterable[str] | None = None) -> dict:
        """A JSON object; with ``allowed``, no other keys."""
        if not isinstance(value, dict):
            self.fail(field, f"expected an object, got {_short(value)}")
        if allowed is not None:
            extra = sorted(set(value) - set(allowed))
            if extra:
                self.fail(
                    field,
                    f"unknown key(s) {extra} (expected some of {sorted(allowed)}; a file "
                    "written by a newer affordance?)",
                )
        return value

    def get(self, field: str, obj: dict, key: str):
        if key not in obj:
            self.fail(f"{field}.{key}" if field else key, "missing")
        return obj[key]

    def number(
        self,
        field: str,
        value,
        *,
        low: float | None = None,
        high: float | None = None,
        low_open: bool = False,
        integer: bool = False,
    ) -> float | int:
        """A finite JSON number (an integer with ``integer``) in ``[low, high]``."""
        kinds = (int,) if integer else (int, float)
        if isinstance(value, bool) or not isinstance(value, kinds):
            want = "an integer" if integer else "a number"
            self.fail(field, f"expected {want}, got {_short(value)}")
        if not math.isfinite(value):
            self.fail(field, f"expected a finite number, got {value!r}")
        below = low is not None and (value <= low if low_open else value < low)
        if below or (high is not None and value > high):
            lo = "-inf" if low is None else f"{low:g}"
            hi = "inf" if high is None else f"{high:g}"
            self.fail(
                field, f"expected a value in {'(' if low_open else '['}{lo}, {hi}], got {value!r}"
            )
        return value

    def boolean(self, field: str, value) -> bool:
        if not isinstance(value, bool):
            self.fail(field, f"expected true or false, got {_short(value)}")
        return value

    def choice(self, field: str, value, options: Iterable) -> object:
        options = tuple(options)
        if not isinstance(value, str) or value not in options:
            self.fail(field, f"expected one of {list(options)}, got {_short(value)}")
        return value

    def array(
        self,
        field: str,
        arrays: dict[str, np.ndarray],
        name: str,
        *,
        shape: tuple,
        kind: str = "f",
        positive: bool = False,
    ) -> np.ndarray:
        """The array ``name``: dtype kind ``kind`` ("f" float, "i" integer), ``shape`` (an
        entry ``None`` is any length), finite (and > 0 with ``positive``)."""
        if name not in arrays:
            self.fail(field, "missing array")
        a = arrays[name]
        ok_kind = a.dtype.kind == "f" if kind == "f" else a.dtype.kind in "iu"
        if not ok_kind:
            self.fail(
                field, f"expected a {'float' if kind == 'f' else 'integer'} array, got {a.dtype}"
            )
        if a.ndim != len(shape) or any(
            s is not None and s != n for s, n in zip(shape, a.shape, strict=False)
        ):
            want = "(" + ", ".join("n" if s is None else str(s) for s in shape) + ")"
            self.fail(field, f"expected shape {want}, got {a.shape}")
        if kind == "f":
            a = a.astype(float)
            bad = ~np.isfinite(a)
            if bad.any():
                i = int(np.flatnonzero(bad.ravel())[0])
                self.fail(
                    field, f"expected finite numbers, got {float(a.ravel()[i])!r} at index {i}"
                )
            if positive and (a <= 0).any():
                self.fail(field, f"expected values > 0, got {float(a[a <= 0].ravel()[0])!r}")
        return a


def _short(value) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."
