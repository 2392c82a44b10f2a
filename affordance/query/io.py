"""One versioned file for an :class:`~affordance.query.model.AffordanceModel`.

Format (schema ``affordance.affordance_model``, version 2; :mod:`affordance._datafile`): an
uncompressed numpy ``.npz`` read with ``allow_pickle=False`` holding ``metadata`` (a JSON
object: schema, version, library version, the model's settings, and each GP's metadata in
the layout of :mod:`affordance.gp.io` under ``"f_slip_gp"`` / ``"tau_slip_gp"``), the GPs'
arrays prefixed ``f_slip.`` and ``tau_slip.``, and the SHA-256 of all of it.  Written
atomically (:func:`affordance._datafile.atomic_write`).

Reading is inert: nothing the file names is imported or called.  A GP fitted with a custom
prior mean is loaded with that function passed in code
(``AffordanceModel.load(path, means={"f_slip": fn})``).  Every setting, number and array is
checked (types, shapes, finiteness, ranges; :data:`SETTINGS` for the model's own settings);
anything wrong -- a truncated or bit-flipped file, a NaN, a missing or mistyped field,
another schema or an unknown version -- raises :class:`AffordanceModelFormatError` in one
line naming the file and the field.  Version 1 files (no checksum) are read with the same
checks, without the checksum.
"""

from __future__ import annotations

import inspect
from pathlib import Path

from affordance import __version__
from affordance._datafile import Fields, read_archive, write_archive
from affordance.gp import SlipBoundGP
from affordance.gp.io import GP_ARRAYS, gp_from_payload, gp_payload

__all__ = [
    "SCHEMA",
    "SCHEMA_VERSION",
    "SETTINGS",
    "AffordanceModelFormatError",
    "load_affordance_model",
    "save_affordance_model",
]

SCHEMA = "affordance.affordance_model"
SCHEMA_VERSION = 2
READABLE_VERSIONS = (1, 2)
_PREFIXES = {"f_slip_gp": "f_slip.", "tau_slip_gp": "tau_slip."}

#: Ranges of the model's numeric settings a file may hold: name -> (low, high, kind), kind
#: "open" for ``(low, high]``, "closed" for ``[low, high]``, "int" for an integer in it.
#: The grip force is the hand's (0, 40 N] widened to 1 kN for other hands; the exponents
#: and widths are those a slip model can mean (a torsion exponent of 1-2: [Vina] Eq. 3).
SETTINGS = {
    "training_grip_force_N": (0.0, 1000.0, "open"),
    "torsion_exponent": (0.5, 3.0, "closed"),
    "k_sigma": (0.0, 10.0, "open"),
    "max_std_ratio": (0.0, 10.0, "open"),
    "pose_tolerance": (0.0, 10.0, "closed"),
    "fitted_exponent": (0.5, 50.0, "closed"),
    "n_nodes": (1, 1024, "int"),
    "grip_trust_factor": (1.0, 1000.0, "closed"),
}


class AffordanceModelFormatError(ValueError):
    """A file that is not a valid affordance model (the message names the file and field)."""


def save_affordance_model(model, path) -> None:
    """Write ``model`` to ``path`` atomically (see module doc)."""
    meta = {
        "schema": SCHEMA,
        "version": SCHEMA_VERSION,
        "library_version": __version__,
        "settings": model.settings(),
    }
    arrays = {}
    for name, prefix in _PREFIXES.items():
        gp_meta, gp_arrays = gp_payload(getattr(model, name))
        meta[name] = gp_meta
        arrays.update({prefix + k: v for k, v in gp_arrays.items()})
    write_archive(Path(path), meta, arrays)


def _settings(f: Fields, raw, cls) -> dict:
    allowed = [
        p
        for p in inspect.signature(cls.__init__).parameters
        if p not in ("self", "f_slip_gp", "tau_slip_gp")
    ]
    raw = f.mapping("settings", raw, allowed=allowed)
    out = dict(raw)
    f.get("settings", raw, "training_grip_force_N")
    for name, (low, high, kind) in SETTINGS.items():
        if name in raw:
            out[name] = f.number(
                f"settings.{name}",
                raw[name],
                low=low,
                high=high,
                low_open=kind == "open",
                integer=kind == "int",
            )
    for name in ("surface", "pressure"):
        if name in raw and not isinstance(raw[name], str):
            f.fail(f"settings.{name}", f"expected a name, got {raw[name]!r}")
    return out


def load_affordance_model(path, *, cls, means: dict | None = None):
    """Read a model written by :func:`save_affordance_model` (module doc).

    ``cls``: the ``AffordanceModel`` class to build (``AffordanceModel.load`` passes it:
    the model module imports this one). ``means``: ``{"f_slip": fn, "tau_slip": fn}``, the
    custom prior-mean functions of GPs fitted with one (a file holds no code); leave out the
    GPs with a built-in mean.
    """
    means = dict(means or {})
    unknown = sorted(set(means) - {"f_slip", "tau_slip"})
    if unknown:
        raise ValueError(f"means: unknown GP name(s) {unknown}, expected 'f_slip' or 'tau_slip'")
    meta, arrays, _ = read_archive(
        path,
        error=AffordanceModelFormatError,
        what="an affordance model",
        schema=SCHEMA,
        versions=READABLE_VERSIONS,
    )
    f = Fields(path, AffordanceModelFormatError)
    known = {p + n for p in _PREFIXES.values() for n in GP_ARRAYS}
    extra = sorted(set(arrays) - known)
    if extra:
        f.fail(extra[0], "unknown array (expected f_slip.* and tau_slip.* GP arrays)")
    settings = _settings(f, f.get("", meta, "settings"), cls)
    gps = {}
    for name, prefix in _PREFIXES.items():
        short = prefix[:-1]
        gps[name] = gp_from_payload(
            f.get("", meta, name),
            arrays,
            prefix,
            cls=SlipBoundGP,
            fields=f,
            field=name,
            mean=means.get(short),
            load_call=f'AffordanceModel.load(path, means={{"{short}": <function>}})',
        )
    try:
        return cls(gps["f_slip_gp"], gps["tau_slip_gp"], **settings)
    except (TypeError, ValueError) as exc:
        f.fail("settings", str(exc))
