"""One versioned file for an :class:`~affordance.query.model.AffordanceModel`.

Format (schema ``affordance.affordance_model``, version 1): an uncompressed numpy
``.npz`` read with ``allow_pickle=False`` holding ``metadata`` (a JSON object:
schema, version, library version, the model's settings, and each GP's metadata
in the layout of :mod:`affordance.gp.io` under ``"f_slip_gp"`` / ``"tau_slip_gp"``)
and the GPs' arrays prefixed ``f_slip.`` and ``tau_slip.``.  Written atomically
(temporary file in the same folder, then :func:`os.replace`).  A file of another
schema or version raises :class:`AffordanceModelFormatError` naming what was
found and what was expected.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

import numpy as np

from affordance import __version__
from affordance.gp.io import _gp_from_payload, _gp_payload

__all__ = [
    "SCHEMA",
    "SCHEMA_VERSION",
    "AffordanceModelFormatError",
    "load_affordance_model",
    "save_affordance_model",
]

SCHEMA = "affordance.affordance_model"
SCHEMA_VERSION = 1
_PREFIXES = {"f_slip_gp": "f_slip.", "tau_slip_gp": "tau_slip."}


class AffordanceModelFormatError(ValueError):
    """A file that is not an affordance model of the expected schema version."""


def save_affordance_model(model, path) -> None:
    """Write ``model`` to ``path`` atomically (see module doc)."""
    path = Path(path)
    meta = {
        "schema": SCHEMA,
        "version": SCHEMA_VERSION,
        "library_version": __version__,
        "settings": model.settings(),
    }
    arrays: dict[str, np.ndarray] = {}
    for name, prefix in _PREFIXES.items():
        gp_meta, gp_arrays = _gp_payload(getattr(model, name))
        meta[name] = gp_meta
        arrays.update({prefix + k: v for k, v in gp_arrays.items()})
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            np.savez(fh, metadata=np.array(json.dumps(meta, indent=1)), **arrays)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def load_affordance_model(path):
    """Read a model written by :func:`save_affordance_model`."""
    from affordance.query.model import AffordanceModel

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such affordance model file")
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files}
    except (ValueError, OSError, EOFError) as exc:
        raise AffordanceModelFormatError(f"{path}: not an affordance model file ({exc})") from exc
    if "metadata" not in arrays:
        raise AffordanceModelFormatError(f"{path}: not an affordance model file (no metadata)")
    try:
        meta = json.loads(str(arrays.pop("metadata")))
    except json.JSONDecodeError as exc:
        raise AffordanceModelFormatError(f"{path}: metadata is not valid JSON ({exc})") from exc
    found = (meta.get("schema"), meta.get("version"))
    if found != (SCHEMA, SCHEMA_VERSION):
        raise AffordanceModelFormatError(
            f"{path}: found schema {found[0]!r} version {found[1]!r}, expected schema "
            f"{SCHEMA!r} version {SCHEMA_VERSION}"
        )
    try:
        gps = {}
        for name, prefix in _PREFIXES.items():
            sub = {k[len(prefix) :]: v for k, v in arrays.items() if k.startswith(prefix)}
            gps[name] = _gp_from_payload(meta[name], sub)
        return AffordanceModel(gps["f_slip_gp"], gps["tau_slip_gp"], **meta["settings"])
    except (KeyError, TypeError) as exc:
        raise AffordanceModelFormatError(f"{path}: incomplete affordance model ({exc!r})") from exc
