"""FastGPPredictor against the full backend predictions (1e-10)."""

from __future__ import annotations

import numpy as np
import pytest

from affordance.gp import FastGPPredictor, SlipBoundGP


def _physics_mean(X):
    return 0.5 * np.asarray(X)[:, 0]


def _data(seed, n, d):
    rng = np.random.default_rng(seed)
    X = rng.uniform(0.0, 3.0, (n, d))
    return X, 6.0 + np.sin(2.0 * X[:, 0]) + X[:, min(1, d - 1)] + 0.1 * rng.standard_normal(n)


CASES = [
    ("gpytorch", "zero", 1, None),
    ("sklearn", "zero", 1, None),
    ("gpytorch", "constant", 2, None),
    ("sklearn", "constant", 3, None),
    ("sklearn", _physics_mean, 1, None),
    ("sklearn", "constant", 3, "pca"),
    ("gpytorch", "constant", 3, "ard"),
]


@pytest.mark.filterwarnings("ignore::affordance.gp.HyperparameterBoundWarning")
@pytest.mark.parametrize("backend, mean, d, selection", CASES)
def test_fast_path_matches_full_predict(backend, mean, d, selection):
    X, y = _data(d, 20, d)
    gp = SlipBoundGP(
        backend=backend, mean=mean, n_restarts=1, feature_selection=selection, n_components=2
    ).fit(X, y)
    if selection == "ard":  # feature 2 does not enter y
        np.testing.assert_array_equal(gp.selected_features_, [0, 1])
    Xq = np.random.default_rng(7).uniform(-1.0, 4.0, (40, d))
    fast = gp.predictor_
    assert isinstance(fast, FastGPPredictor)
    for kind in ("latent", "observation"):
        m, s = gp.predict(Xq, return_std=True, kind=kind)
        mb, sb = fast.predict_batch(Xq, kind=kind)
        np.testing.assert_allclose(mb, m, rtol=1e-10, atol=1e-10 * np.abs(m).max())
        np.testing.assert_allclose(sb, s, rtol=1e-10, atol=1e-10 * s.max())
        for i in range(0, 40, 7):
            q = float(Xq[i, 0]) if d == 1 else Xq[i]
            mo, so = fast.predict_one(q, kind=kind)
            assert mo == pytest.approx(m[i], rel=1e-10)
            assert so == pytest.approx(s[i], rel=1e-10)
    np.testing.assert_allclose(fast.predict_batch(Xq, return_std=False), gp.predict(Xq), rtol=1e-10)
    assert fast.lower_bound_one(Xq[0] if d > 1 else float(Xq[0, 0])) == pytest.approx(
        gp.lower_bound(Xq[:1])[0], rel=1e-10
    )


def test_predict_batch_chunks_agree(rng):
    X, y = _data(0, 30, 2)
    gp = SlipBoundGP(backend="sklearn", n_restarts=0).fit(X, y)
    Xq = rng.uniform(0.0, 3.0, (1001, 2))
    whole = gp.predictor_.predict_batch(Xq)
    chunked = gp.predictor_.predict_batch(Xq, chunk_size=64)
    np.testing.assert_allclose(chunked[0], whole[0], rtol=1e-13)
    np.testing.assert_allclose(chunked[1], whole[1], rtol=1e-13)


def test_fast_path_input_errors():
    X, y = _data(0, 10, 2)
    fast = SlipBoundGP(backend="sklearn", n_restarts=0).fit(X, y).predictor_
    with pytest.raises(ValueError, match="x must have 2 feature"):
        fast.predict_one([1.0])
    with pytest.raises(ValueError, match="x must be finite"):
        fast.predict_one([1.0, np.nan])
    with pytest.raises(ValueError, match=r"X must have shape \(m, 2\)"):
        fast.predict_batch(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="X must be finite"):
        fast.predict_batch([[np.inf, 0.0]])
    with pytest.raises(ValueError, match="kind must be"):
        fast.predict_one([1.0, 1.0], kind="both")
    fast1 = SlipBoundGP(backend="sklearn", n_restarts=0).fit(X[:, :1], y).predictor_
    for bad in (float("inf"), float("nan")):
        with pytest.raises(ValueError, match="x must be finite"):
            fast1.predict_one(bad)
    assert fast1.predict_one(1.0) == pytest.approx(fast1.predict_one(np.array([1.0])), rel=1e-14)
