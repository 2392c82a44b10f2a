"""Save and load fitted GPs: one ``.npz`` file, JSON metadata plus numpy arrays, no pickle.

File format (schema ``affordance.gp.model``, version 1): an uncompressed
numpy ``.npz`` archive read with ``allow_pickle=False``, holding

* ``metadata``: a 0-d unicode array with a JSON object
  ``{"schema": "affordance.gp.model", "version": 1, "kind": "SlipBoundGP" |
  "PhysicsInformedSlipGP", "library_version": ..., "settings": {...},
  "hyperparameters": {...}, "fitted": {...}}`` (a physics model nests its
  coefficient GP's metadata under ``"gp"``). ``settings`` are the
  constructor arguments; a callable prior mean is stored as
  ``{"callable": "module:qualname"}`` and re-imported on load (lambdas and
  local functions cannot be saved). ``hyperparameters`` (original units) are
  for reading; the model is rebuilt from the arrays below.
* float64 arrays ``X_train``, ``y_train``, ``theta`` (normalized
  log-hyperparameters, see :mod:`affordance.gp.kernel`), ``z_offset``,
  ``z_scale`` and, with feature selection, ``input_matrix``,
  ``input_offset`` (and int ``selected_features`` for ARD); with censored
  points int ``censored``, the EP sites ``site_mean_n``, ``site_var_n``
  (normalized) and ``ep_converged``. The kernel is a setting (``"kernel"``;
  a file without it is the squared exponential).

Loading refits nothing: the cached factorization is recomputed from the same
numbers, so predictions are identical to the saved model's. The write is
atomic (temporary file in the same folder, then :func:`os.replace`).
A file of another schema, version or kind raises :class:`GPFormatError`
saying what was found and what was expected.
"""

from __future__ import annotations

import importlib
import json
import os
import tempfile
from pathlib import Path

import numpy as np
from sklearn.utils.validation import check_is_fitted

from affordance import __version__
from affordance.gp import censored
from affordance.gp.exceptions import GPFormatError

__all__ = ["SCHEMA", "SCHEMA_VERSION", "load_model", "save_model"]

SCHEMA = "affordance.gp.model"
SCHEMA_VERSION = 1


def _jsonable(value):
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (tuple, list)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def _encode_mean(mean):
    if not callable(mean):
        return mean
    name = f"{getattr(mean, '__module__', '?')}:{getattr(mean, '__qualname__', '?')}"
    try:
        resolved = _decode_mean({"callable": name})
    except (ImportError, AttributeError, ValueError):
        resolved = None
    if resolved is not mean:
        raise ValueError(
            f"cannot save a model whose mean is {mean!r}: only a module-level function "
            f"importable by name can be saved (got {name!r})"
        )
    return {"callable": name}


def _decode_mean(spec):
    if not isinstance(spec, dict):
        return spec
    module, _, qualname = spec["callable"].partition(":")
    obj = importlib.import_module(module)
    for part in qualname.split("."):
        if part == "<locals>":
            raise ValueError(f"mean {spec['callable']!r} is a local function")
        obj = getattr(obj, part)
    return obj


def _gp_payload(gp) -> tuple[dict, dict[str, np.ndarray]]:
    check_is_fitted(gp, "predictor_")
    settings = {k: _jsonable(v) for k, v in gp.get_params(deep=False).items()}
    settings["mean"] = _encode_mean(gp.mean)
    hyper = {
        "sigma_f": gp.sigma_f_,
        "length_scale": gp.length_scale_.tolist(),
        "sigma_n": gp.sigma_n_,
    }
    if hasattr(gp, "mean_constant_"):
        hyper["mean_constant"] = gp.mean_constant_
    fitted = {
        "n_features_in": gp.n_features_in_,
        "log_marginal_likelihood": gp.log_marginal_likelihood_,
        "converged": bool(gp.converged_),
        "n_iter": gp.n_iter_,
        "y_offset": gp._y_offset,
        "y_scale": gp._y_scale,
        "mean_constant_normalized": gp._c,
        "jitter_normalized": gp._jitter_n,
    }
    arrays = {
        "X_train": gp.X_train_,
        "y_train": gp.y_train_,
        "theta": gp._theta,
        "z_offset": np.asarray(gp._z_offset, dtype=float),
        "z_scale": np.asarray(gp._z_scale, dtype=float),
    }
    if gp._input_matrix is not None:
        arrays["input_matrix"] = gp._input_matrix
        arrays["input_offset"] = gp._input_offset
    if hasattr(gp, "selected_features_"):
        arrays["selected_features"] = np.asarray(gp.selected_features_, dtype=np.int64)
    arrays.update(censored.state_arrays(gp))  # censored points: codes and EP sites
    meta = {"settings": settings, "hyperparameters": hyper, "fitted": fitted}
    return meta, arrays


def _tuples(value):
    """JSON lists back to the tuples a user writes for bounds: ``[1, 2] -> (1, 2)``."""
    return tuple(_tuples(v) for v in value) if isinstance(value, list) else value


def _gp_from_payload(meta: dict, arrays, prefix: str = ""):
    from affordance.gp.estimator import SlipBoundGP

    settings = {k: _tuples(v) for k, v in meta["settings"].items()}
    settings["mean"] = _decode_mean(settings["mean"])
    gp = SlipBoundGP(**settings)
    fitted = meta["fitted"]
    gp.X_train_ = np.array(arrays[prefix + "X_train"], dtype=float)
    gp.y_train_ = np.array(arrays[prefix + "y_train"], dtype=float)
    gp.n_features_in_ = int(fitted["n_features_in"])
    gp.log_marginal_likelihood_ = float(fitted["log_marginal_likelihood"])
    gp.converged_ = bool(fitted["converged"])
    gp.n_iter_ = int(fitted["n_iter"])
    gp._theta = np.array(arrays[prefix + "theta"], dtype=float)
    gp._z_offset = np.array(arrays[prefix + "z_offset"], dtype=float)
    gp._z_scale = np.array(arrays[prefix + "z_scale"], dtype=float)
    gp._y_offset = float(fitted["y_offset"])
    gp._y_scale = float(fitted["y_scale"])
    gp._c = float(fitted["mean_constant_normalized"])
    has_map = prefix + "input_matrix" in arrays
    gp._input_matrix = np.array(arrays[prefix + "input_matrix"]) if has_map else None
    gp._input_offset = np.array(arrays[prefix + "input_offset"]) if has_map else None
    if prefix + "selected_features" in arrays:
        gp.selected_features_ = np.array(arrays[prefix + "selected_features"], dtype=int)
    censored.restore_state(gp, arrays, prefix)
    gp._build(jitter_n=float(fitted["jitter_normalized"]))
    return gp


def _write_atomic(path: Path, metadata: dict, arrays: dict[str, np.ndarray]) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            np.savez(fh, metadata=np.array(json.dumps(metadata, indent=1)), **arrays)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def save_model(model, path) -> None:
    """Save a fitted ``SlipBoundGP`` or ``PhysicsInformedSlipGP`` to ``path`` (see module doc)."""
    kind = type(model).__name__
    header = {
        "schema": SCHEMA,
        "version": SCHEMA_VERSION,
        "kind": kind,
        "library_version": __version__,
    }
    if kind == "SlipBoundGP":
        meta, arrays = _gp_payload(model)
        _write_atomic(path, {**header, **meta}, arrays)
    elif kind == "PhysicsInformedSlipGP":
        check_is_fitted(model, "coefficient_gp_")
        meta, arrays = _gp_payload(model.coefficient_gp_)
        settings = {k: _jsonable(v) for k, v in model.get_params(deep=False).items()}
        settings["mean"] = _encode_mean(model.mean)
        _write_atomic(path, {**header, "settings": settings, "gp": meta}, arrays)
    else:
        raise TypeError(f"cannot save a {kind}; expected SlipBoundGP or PhysicsInformedSlipGP")


def load_model(path, expected):
    """Load a model of class ``expected`` from ``path``; raises :class:`GPFormatError`."""
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files}
    except FileNotFoundError:
        raise
    except (ValueError, OSError) as exc:
        raise GPFormatError(f"{path}: not a saved affordance GP model ({exc})") from exc
    if "metadata" not in arrays:
        raise GPFormatError(f"{path}: not a saved affordance GP model (no 'metadata' entry)")
    try:
        meta = json.loads(str(arrays.pop("metadata")))
    except json.JSONDecodeError as exc:
        raise GPFormatError(f"{path}: metadata is not valid JSON ({exc})") from exc
    found = (meta.get("schema"), meta.get("version"))
    if found != (SCHEMA, SCHEMA_VERSION):
        raise GPFormatError(
            f"{path}: found schema {found[0]!r} version {found[1]!r}, "
            f"expected schema {SCHEMA!r} version {SCHEMA_VERSION}"
        )
    if meta.get("kind") != expected.__name__:
        raise GPFormatError(
            f"{path}: found a saved {meta.get('kind')!r}, expected {expected.__name__!r} "
            f"(load it with {meta.get('kind')}.load)"
        )
    try:
        if expected.__name__ == "SlipBoundGP":
            return _gp_from_payload(meta, arrays)
        settings = dict(meta["settings"])
        settings["mean"] = _decode_mean(settings["mean"])
        if isinstance(settings.get("gp_params"), dict):
            settings["gp_params"] = {k: _tuples(v) for k, v in settings["gp_params"].items()}
        model = expected(**settings)
        model.coefficient_gp_ = _gp_from_payload(meta["gp"], arrays)
        model.n_features_in_ = model.coefficient_gp_.n_features_in_
        return model
    except (KeyError, TypeError) as exc:
        raise GPFormatError(f"{path}: incomplete or inconsistent model file ({exc!r})") from exc
