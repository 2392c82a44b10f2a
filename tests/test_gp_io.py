"""Save / load: versioned JSON + npz, identical predictions, clear errors."""

from __future__ import annotations

import json

import numpy as np
import pytest

from affordance.gp import GPFormatError, PhysicsInformedSlipGP, SlipBoundGP
from affordance.gp import io as gp_io


def physics_mean(X):
    """A custom prior mean (passed again at load time: a file holds no code)."""
    return 2.0 + 0.5 * np.asarray(X)[:, 0]


def _data(seed=0, n=16, d=2):
    rng = np.random.default_rng(seed)
    X = rng.uniform(0.0, 3.0, (n, d))
    return X, 5.0 + np.sin(X[:, 0]) + 0.3 * X[:, -1] + 0.05 * rng.standard_normal(n)


@pytest.mark.filterwarnings("ignore::affordance.gp.HyperparameterBoundWarning")
@pytest.mark.parametrize(
    "settings",
    [
        {"backend": "gpytorch", "mean": "zero"},
        {"backend": "sklearn", "mean": "constant", "sigma_n_bounds": (1e-3, 1.0)},
        {"backend": "sklearn", "mean": physics_mean},
        {"backend": "gpytorch", "mean": "constant", "feature_selection": "pca", "n_components": 1},
        {"backend": "sklearn", "feature_selection": "ard"},
    ],
)
def test_round_trip_gives_identical_predictions(tmp_path, settings):
    X, y = _data()
    gp = SlipBoundGP(n_restarts=1, **settings).fit(X, y)
    path = tmp_path / "f_slip.npz"
    gp.save(path)
    custom = settings["mean"] if callable(settings.get("mean")) else None
    back = SlipBoundGP.load(path, mean=custom)  # a custom mean is passed in code
    Xq = np.random.default_rng(1).uniform(-1.0, 4.0, (20, 2))
    for kind in ("latent", "observation"):
        a, b = (
            gp.predict(Xq, return_std=True, kind=kind),
            back.predict(Xq, return_std=True, kind=kind),
        )
        np.testing.assert_array_equal(a[0], b[0])
        np.testing.assert_array_equal(a[1], b[1])
    np.testing.assert_array_equal(
        gp.predictor_.predict_batch(Xq)[0], back.predictor_.predict_batch(Xq)[0]
    )
    assert back.get_params() == gp.get_params()
    assert (
        back.sigma_f_ == gp.sigma_f_
        and back.log_marginal_likelihood_ == gp.log_marginal_likelihood_
    )
    assert not list(tmp_path.glob(".*.tmp"))  # atomic write left no temporary file


def test_file_is_documented_json_plus_arrays_without_pickle(tmp_path):
    X, y = _data()
    gp = SlipBoundGP(backend="sklearn", mean="constant", n_restarts=0).fit(X, y)
    gp.save(tmp_path / "m.npz")
    with np.load(tmp_path / "m.npz", allow_pickle=False) as data:
        meta = json.loads(str(data["metadata"]))
        assert {"X_train", "y_train", "theta", "z_offset", "z_scale"} <= set(data.files)
    assert meta["schema"] == gp_io.SCHEMA and meta["version"] == gp_io.SCHEMA_VERSION
    assert meta["kind"] == "SlipBoundGP" and meta["settings"]["backend"] == "sklearn"
    assert meta["hyperparameters"]["sigma_f"] == pytest.approx(gp.sigma_f_)
    assert meta["hyperparameters"]["mean_constant"] == pytest.approx(gp.mean_constant_)


def _rewrite(path, **changes):
    with np.load(path, allow_pickle=False) as data:
        arrays = {k: data[k] for k in data.files}
    meta = json.loads(str(arrays.pop("metadata")))
    meta.update(changes)
    np.savez(path, metadata=np.array(json.dumps(meta)), **arrays)


def test_wrong_version_schema_or_kind_is_a_clear_error(tmp_path):
    X, y = _data()
    path = tmp_path / "m.npz"
    SlipBoundGP(backend="sklearn", n_restarts=0).fit(X, y).save(path)
    _rewrite(path, version=99)
    with pytest.raises(
        GPFormatError,
        match=r"found schema 'affordance.gp.model' version 99, "
        r"expected schema 'affordance.gp.model' version 1",
    ):
        SlipBoundGP.load(path)
    _rewrite(path, version=1, schema="something.else")
    with pytest.raises(GPFormatError, match=r"found schema 'something\.else'"):
        SlipBoundGP.load(path)
    _rewrite(path, schema=gp_io.SCHEMA)
    with pytest.raises(
        GPFormatError, match="found a saved 'SlipBoundGP', expected 'PhysicsInformedSlipGP'"
    ):
        PhysicsInformedSlipGP.load(path)
    (tmp_path / "junk.npz").write_bytes(b"not a zip file")
    with pytest.raises(GPFormatError, match="not a saved affordance GP model"):
        SlipBoundGP.load(tmp_path / "junk.npz")
    np.savez(tmp_path / "plain.npz", a=np.zeros(3))
    with pytest.raises(GPFormatError, match="no 'metadata' entry"):
        SlipBoundGP.load(tmp_path / "plain.npz")
    with pytest.raises(FileNotFoundError):
        SlipBoundGP.load(tmp_path / "missing.npz")


def test_unsavable_models(tmp_path):
    from sklearn.exceptions import NotFittedError

    with pytest.raises(NotFittedError):
        SlipBoundGP().save(tmp_path / "m.npz")
    assert not list(tmp_path.iterdir())


def test_physics_model_round_trip(tmp_path):
    rng = np.random.default_rng(3)
    x = rng.uniform(0.0, 0.1, (18, 1))
    f_n = rng.choice([5.0, 10.0, 15.0], 18)
    y = (0.6 + 2.0 * x[:, 0]) * f_n * (1 + 0.02 * rng.standard_normal(18))
    gp = PhysicsInformedSlipGP(backend="sklearn", n_restarts=1).fit(x, f_n, y)
    gp.save(tmp_path / "mu.npz")
    back = PhysicsInformedSlipGP.load(tmp_path / "mu.npz")
    xq, fq = np.linspace(0, 0.1, 5)[:, None], np.full(5, 30.0)
    np.testing.assert_array_equal(gp.lower_bound(xq, fq), back.lower_bound(xq, fq))
    assert back.exponent == gp.exponent
    with pytest.raises(GPFormatError, match="expected 'SlipBoundGP'"):
        SlipBoundGP.load(tmp_path / "mu.npz")


# ----------------------------------------------------------------- issue 16: files are only data
def _resave(path, meta, arrays, *, checksum=True):
    """Write ``meta`` and ``arrays`` as a model file, with a valid SHA-256 by default."""
    from affordance._datafile import content_sha256

    text = json.dumps(meta)
    extra = {"sha256": np.array(content_sha256(text, arrays))} if checksum else {}
    with open(path, "wb") as fh:
        np.savez(fh, metadata=np.array(text), **arrays, **extra)


def _contents(path):
    with np.load(path, allow_pickle=False) as data:
        arrays = {k: data[k] for k in data.files}
    arrays.pop("sha256", None)
    return json.loads(str(arrays.pop("metadata"))), arrays


@pytest.mark.parametrize(
    "target", ["os:system", "builtins:exec", "this:s", "test_gp_io:physics_mean"]
)
def test_a_file_naming_a_callable_imports_and_calls_nothing(tmp_path, monkeypatch, target):
    X, y = _data()
    path = tmp_path / "m.npz"
    SlipBoundGP(backend="sklearn", n_restarts=0).fit(X, y).save(path)
    meta, arrays = _contents(path)
    meta["settings"]["mean"] = {"callable": target}
    _resave(path, meta, arrays)
    import importlib

    def no_import(name, *args, **kwargs):
        raise AssertionError(f"loading a model imported {name!r}")

    monkeypatch.setattr(importlib, "import_module", no_import)
    with pytest.raises(GPFormatError, match=r"custom prior mean .* pass the function at load"):
        SlipBoundGP.load(path)


def test_a_custom_mean_is_passed_in_code_and_checked(tmp_path):
    X, y = _data()
    path = tmp_path / "m.npz"
    gp = SlipBoundGP(backend="sklearn", mean=lambda Z: 2.0 + 0.5 * Z[:, 0], n_restarts=0)
    gp.fit(X, y).save(path)  # a lambda saves: the file keeps a label and mean(X_train)
    meta, arrays = _contents(path)
    assert meta["settings"]["mean"] == {"callable": "test_gp_io:test_a_custom_mean_is_passed_"
                                        "in_code_and_checked.<locals>.<lambda>"}  # fmt: skip
    assert "mean_at_train" in arrays
    with pytest.raises(GPFormatError, match=r"SlipBoundGP\.load\(path, mean=<function>\)"):
        SlipBoundGP.load(path)
    back = SlipBoundGP.load(path, mean=physics_mean)  # the same function, another name
    np.testing.assert_array_equal(back.predict(X), gp.predict(X))
    with pytest.raises(ValueError, match="not the one the model was fitted with"):
        SlipBoundGP.load(path, mean=lambda Z: 0.0 * Z[:, 0])
    plain = tmp_path / "plain.npz"
    SlipBoundGP(backend="sklearn", n_restarts=0).fit(X, y).save(plain)
    with pytest.raises(ValueError, match="prior mean is the built-in 'zero'"):
        SlipBoundGP.load(plain, mean=physics_mean)


def test_damaged_files_are_one_line_errors(tmp_path):
    X, y = _data()
    path = tmp_path / "m.npz"
    SlipBoundGP(backend="sklearn", n_restarts=0).fit(X, y).save(path)
    raw = path.read_bytes()
    cases = {"trunc_half": raw[: len(raw) // 2], "trunc_tail": raw[:-10], "empty": b""}
    for off in (0, 30, len(raw) // 3, len(raw) // 2, len(raw) - 30):
        b = bytearray(raw)
        b[off] ^= 0x10
        cases[f"flip_{off}"] = bytes(b)
    for name, data in cases.items():
        bad = tmp_path / name
        bad.write_bytes(data)
        with pytest.raises(GPFormatError) as info:
            SlipBoundGP.load(bad)
        assert str(bad) in str(info.value) and "\n" not in str(info.value), name


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (lambda m, a: a["y_train"].__setitem__(0, np.nan), r"'y_train': expected finite"),
        (lambda m, a: a["theta"].__setitem__(0, np.inf), r"'theta': expected finite"),
        (lambda m, a: a["z_scale"].__setitem__(0, -1.0), r"'z_scale': expected values > 0"),
        (lambda m, a: a.__setitem__("X_train", a["X_train"][:, :1]), r"'X_train': expected shape"),
        (lambda m, a: a.__setitem__("y_train", a["y_train"][:-1]), r"'y_train': expected shape"),
        (lambda m, a: a.__setitem__("extra", np.zeros(2)), r"'extra': unknown array"),
        (lambda m, a: a.__setitem__("y_train", a["y_train"].astype(np.int64)), "float array"),
        (lambda m, a: m["fitted"].__setitem__("y_scale", 0.0), r"'fitted.y_scale': expected"),
        (lambda m, a: m["fitted"].pop("n_iter"), r"'fitted.n_iter': missing"),
        (lambda m, a: m["fitted"].__setitem__("n_features_in", "2"), "expected an integer"),
        (lambda m, a: m["settings"].__setitem__("mean", "linear"), r"'settings.mean': expected"),
        (lambda m, a: m["settings"].__setitem__("kernel_code", "x"), r"unknown key\(s\)"),
        (lambda m, a: m["settings"].__setitem__("backend", "jax"), r"'settings': backend must"),
        (lambda m, a: m.__setitem__("settings", [1]), r"'settings': expected an object"),
        (lambda m, a: a["theta"].__setitem__(0, 1e4), r"'arrays': the saved numbers"),
    ],
)
def test_bad_content_names_the_field(tmp_path, edit, match):
    X, y = _data()
    path = tmp_path / "m.npz"
    SlipBoundGP(backend="sklearn", n_restarts=0).fit(X, y).save(path)
    meta, arrays = _contents(path)
    edit(meta, arrays)
    _resave(path, meta, arrays)  # a consistent checksum: only the field checks can tell
    with pytest.raises(GPFormatError, match=match) as info:
        SlipBoundGP.load(path)
    assert str(path) in str(info.value) and "\n" not in str(info.value)


def test_checksum_and_versions(tmp_path):
    X, y = _data()
    path = tmp_path / "m.npz"
    gp = SlipBoundGP(backend="sklearn", n_restarts=0).fit(X, y)
    gp.save(path)
    meta, arrays = _contents(path)
    arrays["y_train"] = arrays["y_train"] + 1e-9  # a change the zip cannot see
    _resave(path, meta, arrays, checksum=False)
    with pytest.raises(GPFormatError, match="no 'sha256' checksum entry"):
        SlipBoundGP.load(path)
    with open(path, "wb") as fh:
        np.savez(fh, metadata=np.array(json.dumps(meta)), sha256=np.array("0" * 64), **arrays)
    with pytest.raises(GPFormatError, match="checksum mismatch"):
        SlipBoundGP.load(path)
    _resave(path, {**meta, "version": 3}, arrays)
    with pytest.raises(GPFormatError, match="written by a newer affordance"):
        SlipBoundGP.load(path)
    # a version-1 file (no checksum; this is what affordance wrote before) still loads
    gp.save(path)
    meta, arrays = _contents(path)
    _resave(path, {**meta, "version": 1}, arrays, checksum=False)
    np.testing.assert_array_equal(SlipBoundGP.load(path).predict(X), gp.predict(X))
    # not a stored numpy archive: refused before numpy parses anything
    np.savez_compressed(tmp_path / "z.npz", metadata=np.array(json.dumps(meta)), **arrays)
    with pytest.raises(GPFormatError, match=r"is not a stored \.npy array"):
        SlipBoundGP.load(tmp_path / "z.npz")
    import io
    import zipfile

    with zipfile.ZipFile(path, "w") as zf:  # a header that claims more data than it holds
        for name, a in {"metadata": np.array(json.dumps(meta)), **arrays}.items():
            buf = io.BytesIO()
            np.lib.format.write_array(buf, np.asarray(a))
            data = buf.getvalue()
            if name == "y_train":
                data = data.replace(b"'shape': (16,)", b"'shape': (99,)")
            zf.writestr(name + ".npy", data)
    with pytest.raises(GPFormatError, match=r"'y_train.npy' declares 792 bytes of data but"):
        SlipBoundGP.load(path)


@pytest.mark.parametrize(
    "settings",
    [
        {"mean": "constant"},
        {"mean": "zero", "kernel": "matern32"},
        {"mean": "zero", "feature_selection": "pca", "n_components": 1},
    ],
)
def test_the_public_state_rebuilds_the_same_model(settings):
    """``from_state(get_state())`` refits nothing: identical predictions (issue 17, one store)."""
    from affordance.gp.state import GPState

    X, y = _data()
    gp = SlipBoundGP(backend="sklearn", n_restarts=0, **settings).fit(X, y)
    state = gp.get_state()
    assert isinstance(state, GPState) and set(state.fitted()) >= {"y_scale", "n_iter"}
    again = SlipBoundGP.from_state(state, **gp.get_params(deep=False))
    Xq = X + 0.003
    np.testing.assert_array_equal(
        gp.predict(Xq, return_std=True), again.predict(Xq, return_std=True)
    )


def test_a_bad_state_names_its_part():
    from affordance.gp.state import GPState, StateError

    X, y = _data()
    gp = SlipBoundGP(backend="sklearn", n_restarts=0).fit(X, y)
    fitted, arrays = gp.get_state().fitted(), gp.get_state().arrays()
    with pytest.raises(StateError, match="backend") as info:
        SlipBoundGP.from_state(gp.get_state(), backend="jax")
    assert info.value.field == "settings"
    arrays["theta"] = arrays["theta"] + 1e4
    with pytest.raises(StateError) as info:
        SlipBoundGP.from_state(GPState.from_parts(fitted, arrays), backend="sklearn")
    assert info.value.field == "arrays"
