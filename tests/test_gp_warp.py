"""Arc-length input warping (affordance.gp.warp) and interleaved cross-validation
(affordance.gp.crossval)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from affordance.gp import SlipBoundGP
from affordance.gp.crossval import cv_predictions, interleaved_folds
from affordance.gp.warp import arc_length_warp, check_warp, warp_inputs


def _strip(x):
    """A 15 mm sticker on a plain face, blurred over a 6 mm patch (N)."""
    return 40.0 - 22.0 * 0.25 * (
        (1 + np.tanh((x - 0.02) / 0.003)) * (1 - np.tanh((x - 0.035) / 0.003))
    )


def test_warp_is_the_arc_length_of_the_normalized_profile():
    x = np.array([0.0, 0.01, 0.03, 0.05])
    y = np.array([10.0, 10.0, 5.0, 5.0])
    xk, uk = arc_length_warp([(x, y)], kappa_m=0.2)
    level = np.mean(np.abs(y))
    expected = np.cumsum([0.0, 0.01, 0.02 * np.hypot(1.0, 0.2 * 5.0 / 0.02 / level), 0.02])
    np.testing.assert_allclose(uk, expected, rtol=1e-12)
    assert xk == tuple(x)
    assert arc_length_warp([(x, y)], 0.0)[1] == pytest.approx(tuple(x))  # kappa 0: identity
    # a second profile's edge stretches the axis too (the largest slope wins)
    _, both = arc_length_warp([(x, np.full(4, 7.0)), (x, y)], 0.2)
    np.testing.assert_allclose(both, uk, rtol=1e-12)


def test_warp_outside_the_knots_has_slope_one():
    w = check_warp(((0.0, 0.01), (0.0, 0.05)))
    u = warp_inputs(np.array([[-0.01], [0.005], [0.02]]), w)[:, 0]
    np.testing.assert_allclose(u, [-0.01, 0.025, 0.06])
    for bad in (((0.0, 0.0), (0.0, 1.0)), ((0.0, 1.0), (1.0, 0.0)), ((0.0,), (0.0, 1.0))):
        with pytest.raises(ValueError, match="input_warp"):
            check_warp(bad)


def test_a_warped_gp_predicts_alike_on_every_path_and_round_trips(tmp_path):
    rng = np.random.default_rng(0)
    x = np.sort(rng.uniform(-0.06, 0.12, 24))
    y = _strip(x) + 0.03 * rng.standard_normal(x.size)
    gp = SlipBoundGP(backend="sklearn", kernel="matern32", sigma_n_bounds=(0.02, 0.1),
                     input_warp=arc_length_warp([(x, y)], 0.1)).fit(x[:, None], y)  # fmt: skip
    q = np.linspace(-0.08, 0.14, 41)
    m, s = gp.predict(q[:, None], return_std=True, kind="observation")
    mb, sb = gp.predictor_.predict_batch(q[:, None])
    np.testing.assert_allclose(mb, m, rtol=1e-10)
    np.testing.assert_allclose(sb, s, rtol=1e-7)  # variance differences of 1e-17 N^2
    one = np.array([gp.predictor_.predict_one(float(v)) for v in q])
    np.testing.assert_allclose(one[:, 0], m, rtol=1e-10)
    gp.save(tmp_path / "g")
    np.testing.assert_allclose(SlipBoundGP.load(tmp_path / "g").predict(q[:, None]), m, rtol=0)


def test_the_warp_narrows_the_band_on_the_plain_face_and_keeps_the_edges_covered():
    """A stationary Matern 1/2 that follows the sticker is unsure on the whole face; warped,
    the face's band is several times narrower and the sticker's edges stay inside it."""
    rng = np.random.default_rng(1)
    x = np.concatenate([np.linspace(-0.06, 0.12, 10), np.linspace(0.012, 0.045, 9)])
    y = _strip(x) + 0.03 * rng.standard_normal(x.size)
    q = np.linspace(-0.06, 0.12, 721)
    bands = {}
    for kappa in (0.0, 0.3):
        warp = arc_length_warp([(x, y)], kappa) if kappa else None
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            gp = SlipBoundGP(backend="sklearn", kernel="matern12", sigma_n_bounds=(0.02, 0.1),
                             input_warp=warp).fit(x[:, None], y)  # fmt: skip
        m, s = gp.predict(q[:, None], return_std=True)
        face = (q < -0.01) | (q > 0.07)
        bands[kappa] = float(np.mean(s[face]))
        edges = (q > 0.01) & (q < 0.045)
        assert np.mean(np.abs(_strip(q) - m)[edges] <= 2.0 * s[edges]) >= 0.95, kappa
    assert bands[0.3] < 0.3 * bands[0.0]


def test_interleaved_folds_keep_replicates_together():
    folds = interleaved_folds([[0.3], [0.1], [0.2], [0.1], [0.4]], k=2)
    assert folds.tolist() == [0, 0, 1, 0, 1]
    with pytest.raises(ValueError, match="k must be"):
        interleaved_folds([[0.0]], k=1)


def test_cv_predictions_equal_conditioning_on_the_other_fold():
    """The block formula is the GP conditioned on the other fold at fixed hyperparameters."""
    rng = np.random.default_rng(2)
    x = np.sort(rng.uniform(0.0, 0.1, 12))
    y = 30.0 + 5.0 * np.sin(60 * x) + 0.05 * rng.standard_normal(12)
    kw = {"sigma_f": 20.0, "length_scale": 0.03, "sigma_n": 0.05, "backend": "sklearn",
          "kernel": "matern32"}  # fmt: skip
    gp = SlipBoundGP.from_hyperparameters(x[:, None], y, **kw)
    cv = cv_predictions(gp, 2)
    for f in (0, 1):
        held, rest = cv.folds == f, cv.folds != f
        sub = SlipBoundGP.from_hyperparameters(x[rest, None], y[rest], **kw)
        m, s = sub.predict(x[held, None], return_std=True, kind="observation")
        np.testing.assert_allclose(cv.mean[held], m, rtol=1e-9)
        np.testing.assert_allclose(cv.std[held], s, rtol=1e-8)
    assert np.isfinite(cv.log_predictive_density) and cv.rms_z > 0
