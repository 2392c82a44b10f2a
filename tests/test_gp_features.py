"""Many features: PCA and ARD selection ([Vina] Sec. III-B-2)."""

from __future__ import annotations

import numpy as np
import pytest

from affordance.gp import SlipBoundGP
from affordance.gp.features import ard_keep, fit_pca_map, selection_map


def _redundant(seed, n=40):
    """Five raw features that are noisy copies of two latent ones; y depends on those."""
    rng = np.random.default_rng(seed)
    t = rng.uniform(0.0, 3.0, (n, 2))
    W = np.array([[1.0, 0.0, 2.0, 1.0, 0.5], [0.0, 1.0, 1.0, -1.0, 0.5]])
    X = t @ W + 0.01 * rng.standard_normal((n, 5))
    return X, np.sin(t[:, 0]) + 0.5 * t[:, 1] + 0.05 * rng.standard_normal(n)


def test_pca_map_matches_sklearn_pipeline(rng):
    from sklearn.decomposition import PCA
    from sklearn.preprocessing import StandardScaler

    X, _ = _redundant(0)
    A, b = fit_pca_map(X, 2)
    ref = PCA(2, svd_solver="full").fit_transform(StandardScaler().fit_transform(X))
    np.testing.assert_allclose(X @ A + b, ref, atol=1e-10)
    A99, _ = fit_pca_map(X, 0.99)
    assert A99.shape == (5, 2)  # two latent directions carry > 99 % of the variance
    with pytest.raises(ValueError, match="n_components must be in"):
        fit_pca_map(X, 7)
    with pytest.raises(ValueError, match="variance fraction"):
        fit_pca_map(X, 1.5)


@pytest.mark.filterwarnings("ignore::affordance.gp.HyperparameterBoundWarning")
@pytest.mark.parametrize("backend", ["gpytorch", "sklearn"])
def test_pca_gp_uses_two_components_and_predicts(backend):
    X, y = _redundant(1)
    gp = SlipBoundGP(backend=backend, mean="constant", feature_selection="pca", n_restarts=1)
    gp.fit(X, y)
    assert gp.length_scale_.shape == (2,) and gp.n_features_in_ == 5
    Xt, yt = _redundant(2, 30)
    assert np.sqrt(np.mean((gp.predict(Xt) - yt) ** 2)) < 0.15


def test_ard_drops_irrelevant_features(rng):
    X = rng.uniform(0.0, 1.0, (40, 3))
    y = np.sin(4.0 * X[:, 1]) + 0.05 * rng.standard_normal(40)
    gp = SlipBoundGP(backend="sklearn", feature_selection="ard", n_restarts=1).fit(X, y)
    np.testing.assert_array_equal(gp.selected_features_, [1])
    assert gp.length_scale_.shape == (1,)
    Xq = rng.uniform(0.0, 1.0, (10, 3))
    Xq2 = Xq.copy()
    Xq2[:, [0, 2]] = rng.uniform(0.0, 1.0, (10, 2))  # dropped features do not matter
    np.testing.assert_array_equal(gp.predict(Xq), gp.predict(Xq2))


def test_ard_keeps_everything_relevant(rng):
    X = rng.uniform(0.0, 1.0, (30, 2))
    y = np.sin(3.0 * X[:, 0]) + np.cos(3.0 * X[:, 1]) + 0.05 * rng.standard_normal(30)
    gp = SlipBoundGP(backend="sklearn", feature_selection="ard", n_restarts=1).fit(X, y)
    np.testing.assert_array_equal(gp.selected_features_, [0, 1])


def test_ard_keep_and_selection_map():
    np.testing.assert_array_equal(ard_keep([0.1, 50.0, 2.0], [1.0, 1.0, 1.0], 10.0), [0, 2])
    np.testing.assert_array_equal(ard_keep([5.0, 1.0], [0.0, 1.0], 10.0), [1])  # constant dropped
    np.testing.assert_array_equal(ard_keep([500.0, 200.0], [1.0, 1.0], 10.0), [1])  # keep >= 1
    A, b = selection_map(4, [3, 1])
    np.testing.assert_array_equal(np.arange(4.0) @ A + b, [3.0, 1.0])
