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
