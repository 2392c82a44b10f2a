"""Save and load fitted GPs: one ``.npz`` file, JSON metadata plus numpy arrays, inert data.

File format (schema ``affordance.gp.model``, version 2; :mod:`affordance._datafile`): an
uncompressed numpy ``.npz`` archive read with ``allow_pickle=False``, holding

* ``metadata``: a 0-d unicode array with a JSON object
  ``{"schema": "affordance.gp.model", "version": 2, "kind": "SlipBoundGP" |
  "PhysicsInformedSlipGP", "library_version": ..., "settings": {...},
  "hyperparameters": {...}, "fitted": {...}}`` (a physics model nests its
  coefficient GP's metadata under ``"gp"``). ``settings`` are the constructor arguments.
  The prior mean is ``"zero"`` or ``"constant"`` (:data:`BUILTIN_MEANS`, the project's
  own means), or a custom function, stored as a *label* ``{"callable": "module:qualname"}``
  with its values at the training inputs (array ``mean_at_train``): the file never holds
  code, and loading never imports or calls anything the file names.  The function is
  passed again at load time, ``SlipBoundGP.load(path, mean=fn)``, and checked against
  ``mean_at_train``.  ``hyperparameters`` (original units) are for reading; the model is
  rebuilt from the arrays below.
* float64 arrays ``X_train``, ``y_train``, ``theta`` (normalized
  log-hyperparameters, see :mod:`affordance.gp.kernel`), ``z_offset``,
  ``z_scale`` and, with feature selection, ``input_matrix``,
  ``input_offset`` (and int ``selected_features`` for ARD); with censored
  points int ``censored``, the EP sites ``site_mean_n``, ``site_var_n``
  (normalized) and ``ep_converged``. The kernel, the systematic floor and an input warp
  are settings (``"kernel"``, ``"systematic_rel"``, ``"input_warp"``; a file without them
  is the squared exponential on the raw pose with no floor).
* ``sha256``: the SHA-256 of all the above (damage detection).

Loading refits nothing: the cached factorization is recomputed from the same numbers, so
predictions are identical to the saved model's.  Every field is checked (type, shape,
finiteness, range) and the rebuilt model must predict finite values at its training
inputs; anything wrong raises :class:`GPFormatError` in one line naming the file and the
field.  Version 1 files (no checksum; a callable mean was re-imported by name) are still
read, with the same checks and without the checksum.  The write is atomic
(:func:`affordance._datafile.atomic_write`).  The numbers are the estimator's public state
(:meth:`SlipBoundGP.get_state` / :meth:`SlipBoundGP.from_state`, :mod:`affordance.gp.state`).
"""

from __future__ import annotations

import inspect

import numpy as np
from sklearn.utils.validation import check_is_fitted

from affordance import __version__
from affordance._datafile import Fields, read_archive, write_archive
from affordance.gp.exceptions import GPFormatError
from affordance.gp.state import ARRAY_FIELDS, GPState, StateError

__all__ = [
    "BUILTIN_MEANS",
    "GP_ARRAYS",
    "SCHEMA",
    "SCHEMA_VERSION",
    "gp_from_payload",
    "gp_payload",
    "load_model",
    "save_model",
]

SCHEMA = "affordance.gp.model"
SCHEMA_VERSION = 2
READABLE_VERSIONS = (1, 2)
BUILTIN_MEANS = ("zero", "constant")
"""Prior means a file may select by name (the estimator's own); any other mean is code,
which a file cannot carry: pass it at load time."""

GP_ARRAYS = ARRAY_FIELDS
"""The arrays of one GP in a file (:data:`affordance.gp.state.ARRAY_FIELDS`)."""
_MAX_THETA = 1000
_CENSORING = ("censored", "site_mean_n", "site_var_n", "ep_converged")


def _jsonable(value):
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (tuple, list)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def _encode_mean(mean):
    """A built-in mean's name, or a label naming a custom function (never imported)."""
    if not callable(mean):
        return mean
    name = f"{getattr(mean, '__module__', '?')}:{getattr(mean, '__qualname__', '?')}"
    return {"callable": name}


def gp_payload(gp) -> tuple[dict, dict[str, np.ndarray]]:
    """A fitted ``SlipBoundGP`` as ``(metadata, arrays)`` of the file format (module doc)."""
    check_is_fitted(gp, "predictor_")
    state = gp.get_state()
    settings = {k: _jsonable(v) for k, v in gp.get_params(deep=False).items()}
    settings["mean"] = _encode_mean(gp.mean)
    hyper = {
        "sigma_f": gp.sigma_f_,
        "length_scale": gp.length_scale_.tolist(),
        "sigma_n": gp.sigma_n_,
    }
    if hasattr(gp, "mean_constant_"):
        hyper["mean_constant"] = gp.mean_constant_
    meta = {"settings": settings, "hyperparameters": hyper, "fitted": state.fitted()}
    return meta, state.arrays()


def _tuples(value):
    """JSON lists back to the tuples a user writes for bounds: ``[1, 2] -> (1, 2)``."""
    return tuple(_tuples(v) for v in value) if isinstance(value, list) else value


def _mean_setting(f: Fields, field: str, value, mean, load_call: str):
    """The prior mean of a loaded model: a built-in by name, or the caller's function."""
    if isinstance(value, dict):
        f.mapping(field, value, allowed=("callable",))
        label = f.get(field, value, "callable")
        if not isinstance(label, str):
            f.fail(f"{field}.callable", f"expected a text label, got {label!r}")
        if mean is None:
            f.fail(
                field,
                f"the model was fitted with the custom prior mean {label[:80]!r}; a model file "
                f"holds no code, so pass the function at load time: {load_call}",
            )
        if not callable(mean):
            raise ValueError(f"mean must be a callable, got {mean!r}")
        return mean
    f.choice(field, value, BUILTIN_MEANS)
    if mean is not None:
        raise ValueError(
            f"{f.path}: mean= was given, but the model's prior mean is the built-in {value!r}"
        )
    return value


def _settings(f: Fields, field: str, raw, mean, load_call: str, cls) -> dict:
    allowed = tuple(inspect.signature(cls.__init__).parameters)[1:]
    raw = f.mapping(field, raw, allowed=allowed)
    settings = {k: _tuples(v) for k, v in raw.items()}
    settings["mean"] = _mean_setting(f, f"{field}.mean", f.get(field, raw, "mean"), mean, load_call)
    return settings


def _fitted(f: Fields, field: str, raw) -> dict:
    raw = f.mapping(field, raw)
    num = {
        k: f.number(f"{field}.{k}", f.get(field, raw, k))
        for k in ("log_marginal_likelihood", "y_offset", "mean_constant_normalized")
    }
    return {
        **num,
        "n_features_in": f.number(
            f"{field}.n_features_in",
            f.get(field, raw, "n_features_in"),
            low=1,
            high=10_000,
            integer=True,
        ),
        "converged": f.boolean(f"{field}.converged", f.get(field, raw, "converged")),
        "n_iter": f.number(f"{field}.n_iter", f.get(field, raw, "n_iter"), low=0, integer=True),
        "y_scale": f.number(
            f"{field}.y_scale", f.get(field, raw, "y_scale"), low=0.0, low_open=True
        ),
        "jitter_normalized": f.number(
            f"{field}.jitter_normalized", f.get(field, raw, "jitter_normalized"), low=0.0
        ),
    }


def _gp_arrays(f: Fields, arrays, prefix: str, d: int) -> dict[str, np.ndarray]:
    """The GP's arrays, checked: types, shapes, finiteness, and how they fit together."""
    names = {k[len(prefix) :] for k in arrays if k.startswith(prefix)}
    extra = sorted(names - set(GP_ARRAYS))
    if extra:
        f.fail(f"{prefix}{extra[0]}", f"unknown array (expected some of {list(GP_ARRAYS)})")
    a = {}
    a["X_train"] = f.array(prefix + "X_train", arrays, prefix + "X_train", shape=(None, d))
    n = a["X_train"].shape[0]
    if n < 1:
        f.fail(prefix + "X_train", "expected at least one training point, got 0")
    a["y_train"] = f.array(prefix + "y_train", arrays, prefix + "y_train", shape=(n,))
    a["theta"] = f.array(prefix + "theta", arrays, prefix + "theta", shape=(None,))
    if not 3 <= a["theta"].size <= _MAX_THETA:
        f.fail(prefix + "theta", f"expected 3 to {_MAX_THETA} values, got {a['theta'].size}")
    a["z_offset"] = f.array(prefix + "z_offset", arrays, prefix + "z_offset", shape=(None,))
    k = a["z_offset"].size
    a["z_scale"] = f.array(
        prefix + "z_scale", arrays, prefix + "z_scale", shape=(k,), positive=True
    )
    has_map = (prefix + "input_matrix") in arrays or (prefix + "input_offset") in arrays
    if has_map:
        a["input_matrix"] = f.array(
            prefix + "input_matrix", arrays, prefix + "input_matrix", shape=(d, k)
        )
        a["input_offset"] = f.array(
            prefix + "input_offset", arrays, prefix + "input_offset", shape=(k,)
        )
    elif k != d:
        f.fail(prefix + "z_offset", f"expected {d} values (one per feature), got {k}")
    if prefix + "selected_features" in arrays:
        sel = f.array(
            prefix + "selected_features",
            arrays,
            prefix + "selected_features",
            shape=(None,),
            kind="i",
        )
        if sel.size == 0 or np.unique(sel).size != sel.size or sel.min() < 0 or sel.max() >= d:
            f.fail(prefix + "selected_features", f"expected distinct indices in [0, {d})")
        a["selected_features"] = sel.astype(int)
    if prefix + "mean_at_train" in arrays:
        a["mean_at_train"] = f.array(
            prefix + "mean_at_train", arrays, prefix + "mean_at_train", shape=(n,)
        )
    return a


def gp_from_payload(
    meta: dict,
    arrays,
    prefix: str = "",
    *,
    cls,
    fields: Fields | None = None,
    field: str = "",
    mean=None,
    load_call: str = "SlipBoundGP.load(path, mean=<function>)",
):
    """A fitted ``cls`` (the ``SlipBoundGP`` class, passed in because the estimator module
    imports this one) from checked metadata and arrays (``fields`` names the file)."""
    f = fields if fields is not None else Fields("<model>", GPFormatError)
    where = f"{field}." if field else ""
    meta = f.mapping(field or "metadata", meta)
    settings = _settings(
        f, where + "settings", f.get(field, meta, "settings"), mean, load_call, cls
    )
    fitted = _fitted(f, where + "fitted", f.get(field, meta, "fitted"))
    a = _gp_arrays(f, arrays, prefix, fitted["n_features_in"])
    a.update({k: arrays[prefix + k] for k in _CENSORING if prefix + k in arrays})
    try:
        return cls.from_state(GPState.from_parts(fitted, a), **settings)
    except StateError as exc:
        if exc.field == "mean":
            raise ValueError(f"{f.path}: {exc} (the mean passed at load time)") from None
        if exc.field == "censored":
            f.fail(prefix + "censored", str(exc))
        f.fail(where + exc.field, f"the saved numbers {exc}" if exc.field == "arrays" else str(exc))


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
        meta, arrays = gp_payload(model)
        write_archive(path, {**header, **meta}, arrays)
    elif kind == "PhysicsInformedSlipGP":
        check_is_fitted(model, "coefficient_gp_")
        meta, arrays = gp_payload(model.coefficient_gp_)
        settings = {k: _jsonable(v) for k, v in model.get_params(deep=False).items()}
        settings["mean"] = _encode_mean(model.mean)
        write_archive(path, {**header, "settings": settings, "gp": meta}, arrays)
    else:
        raise TypeError(f"cannot save a {kind}; expected SlipBoundGP or PhysicsInformedSlipGP")


def load_model(path, expected, *, mean=None, gp_class=None):
    """Load a model of class ``expected`` from ``path``; raises :class:`GPFormatError`.

    ``gp_class``: the ``SlipBoundGP`` class inside a ``PhysicsInformedSlipGP`` (required
    for one; the estimator modules pass their classes, so this one imports neither).

    ``mean``: the custom prior-mean function of a model fitted with one (the file holds only
    its name); ``None`` for the built-in means.
    """
    meta, arrays, _ = read_archive(
        path,
        error=GPFormatError,
        what="a saved affordance GP model",
        schema=SCHEMA,
        versions=READABLE_VERSIONS,
    )
    f = Fields(path, GPFormatError)
    kind = meta.get("kind")
    if kind != expected.__name__:
        raise GPFormatError(
            f"{path}: found a saved {kind!r}, expected {expected.__name__!r} "
            f"(load it with {kind}.load)"
        )
    call = f"{expected.__name__}.load(path, mean=<function>)"
    if expected.__name__ == "SlipBoundGP":
        return gp_from_payload(meta, arrays, cls=expected, fields=f, mean=mean, load_call=call)
    if gp_class is None:
        raise TypeError(f"load_model: a {expected.__name__} needs gp_class (its GP's class)")
    allowed = tuple(inspect.signature(expected.__init__).parameters)[1:]
    raw = f.mapping("settings", f.get("", meta, "settings"), allowed=allowed)
    settings = dict(raw)
    settings["mean"] = _mean_setting(f, "settings.mean", f.get("settings", raw, "mean"), mean, call)
    f.number("settings.exponent", f.get("settings", raw, "exponent"), low=0.0, low_open=True)
    if isinstance(settings.get("gp_params"), dict):
        settings["gp_params"] = {k: _tuples(v) for k, v in settings["gp_params"].items()}
    elif settings.get("gp_params") is not None:
        f.fail("settings.gp_params", f"expected an object or null, got {settings['gp_params']!r}")
    try:
        model = expected(**settings)
    except (TypeError, ValueError) as exc:
        f.fail("settings", str(exc))
    model.coefficient_gp_ = gp_from_payload(
        f.get("", meta, "gp"),
        arrays,
        cls=gp_class,
        fields=f,
        field="gp",
        mean=mean,
        load_call=call,
    )
    model.n_features_in_ = model.coefficient_gp_.n_features_in_
    return model
