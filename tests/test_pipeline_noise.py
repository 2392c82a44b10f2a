"""The extraction's noise model (pipeline.noise), the GP fit that uses it (pipeline.gpfit),
the systematic floor (SlipBoundGP.systematic_rel) and a flagged model's answers."""

from __future__ import annotations

import dataclasses as dc
import math

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from affordance.gp import SlipBoundGP
from affordance.pipeline.fit import FitConfig
from affordance.pipeline.gpfit import fit_procedure
from affordance.pipeline.noise import CALIBRATION, ErrorBudget, estimate_noise, replicate_spread
from affordance.query import AffordanceModel


def _rows(x, grip=25.0):
    return pd.DataFrame({"pose_x_m": x, "pose_y_m": 0.0, "pose_angle_rad": 0.0,
                         "grip_force_N": grip, "status": "completed"})  # fmt: skip


def test_replicates_pool_with_the_calibration_as_a_prior():
    x = [0.0, 0.0, 0.0, 0.05, 0.05, 0.1]
    y = np.array([40.0, 40.06, 39.94, 30.0, 30.03, 20.0])
    s, dof = replicate_spread(_rows(x), y)
    assert dof == 3
    assert s == pytest.approx(math.sqrt((0.0036 + 0.0036 + 2 * 0.015**2) / 3))
    budget = ErrorBudget((10.0, 25.0), (0.02, 0.04), (0.001, 0.002))
    est = estimate_noise("sliding", _rows(x), y, grip_N=25.0, budget=budget, prior_dof=4.0)
    assert est.sigma == pytest.approx(math.sqrt((3 * s**2 + 4 * 0.04**2) / 7))
    assert est.dof == 7.0 and est.replicate_dof == 3
    assert est.systematic_rel == pytest.approx(0.002)
    lo, hi = est.bounds(0.01)  # the chi-square interval of a std with 7 dof
    assert lo == pytest.approx(est.sigma * math.sqrt(7 / stats.chi2.ppf(0.995, 7)))
    assert hi == pytest.approx(est.sigma * math.sqrt(7 / stats.chi2.ppf(0.005, 7)))
    # between and beyond the calibrated grips: linear, then held
    assert budget.random_at(17.5) == pytest.approx(0.03) and budget.random_at(40.0) == 0.04
    gained = ErrorBudget((25.0,), (0.04,), (0.002,), sensor_gain_rel=0.01)
    assert gained.systematic_at(25.0) == pytest.approx(math.hypot(0.002, 0.01))
    rough = ErrorBudget((25.0,), (0.04,), (0.002,), (-0.004,), (0.003,), sensor_gain_rel=0.01)
    assert rough.systematic_at(25.0) == pytest.approx(math.sqrt(0.002**2 + 0.003**2 + 0.01**2))
    assert rough.mean_bias_at(25.0) == -0.004 and budget.mean_bias_at(25.0) == 0.0
    with pytest.raises(ValueError, match="roughness_rel must have one value per grip"):
        ErrorBudget((10.0, 25.0), (0.02, 0.04), (0.001, 0.002), roughness_rel=(0.1,))


def test_the_fit_divides_the_calibrated_bias_out_of_exact_readings_only():
    """A procedure that reads 2 % low: its readings are divided by 0.98 before the fit; a
    censored bound (the largest load applied, not an extracted onset) is left as it is."""
    x = np.linspace(-0.06, 0.12, 8)
    y = np.full(8, 30.0) + 0.02 * np.sin(40 * x)
    cens = np.zeros(8, int)
    cens[-1] = 1
    budget = ErrorBudget((25.0,), (0.02,), (0.002,), (-0.02,))
    cfg = FitConfig(kernels=("se",), warps=(0.0,))
    fits = {c: fit_procedure("sliding", x[:, None], y, _rows(list(x)),
                             dc.replace(cfg, correct_bias=c), grip_N=25.0, censored=cens,
                             budget=budget, adequacy_check=False)
            for c in (True, False)}  # fmt: skip
    assert fits[True].noise.mean_bias_rel == -0.02 and fits[False].noise.mean_bias_rel == 0.0
    np.testing.assert_allclose(fits[True].gp.y_train_[:-1], y[:-1] / 0.98)
    assert fits[True].gp.y_train_[-1] == y[-1]
    np.testing.assert_allclose(fits[False].gp.y_train_, y)


def test_the_calibration_covers_every_training_procedure():
    for p in ("sliding", "pushing", "rotating"):
        b = CALIBRATION[p]
        assert all(v > 0 for v in (*b.random_std, *b.spread_rel, *b.roughness_rel))
        assert all(abs(v) < 0.02 for v in b.mean_bias_rel)  # a bias below 2 %


def _strip_data(n: int, seed: int = 0):
    """[Vina]'s grid on a 15 mm sticker that one pose happens to hit (N)."""
    rng = np.random.default_rng(seed)
    x = np.linspace(-0.06, 0.12, n)
    truth = np.where((x > 0.02) & (x < 0.035), 17.5, 40.0)
    return x, truth + 0.03 * rng.standard_normal(n)


def test_the_misfit_flag_fires_when_ml2_calls_an_edge_noise():
    """[Vina]'s fit of [Vina]'s grid on a sticker one pose hits: the free noise level
    explains the sticker as noise, far above what the sensor explains."""
    x, y = _strip_data(14)
    assert np.sum((x > 0.02) & (x < 0.035)) == 1
    fit = fit_procedure("sliding", x[:, None], y, _rows(x), FitConfig.paper(backend="sklearn"),
                        grip_N=25.0)  # fmt: skip
    assert not fit.adequacy.adequate
    assert fit.adequacy.free_sigma_n > 10 * fit.noise.sigma
    assert "explains part of the data as noise" in fit.adequacy.notes[0]


def test_the_default_fit_flags_a_pose_its_neighbours_do_not_predict():
    """The pipeline's fit (noise bounded, axis warped) follows the one sticker pose without
    calling it noise, but that pose's leave-one-out residual says the sticker's width is
    unknown: flagged, so no answer is called safe where the band cannot be vouched for."""
    x, y = _strip_data(14)
    fit = fit_procedure("sliding", x[:, None], y, _rows(x), FitConfig(backend="sklearn"),
                        grip_N=25.0)  # fmt: skip
    assert fit.adequacy.free_sigma_n < fit.adequacy.noise_upper  # no noise called structure
    assert not fit.adequacy.adequate
    assert any("not predicted by its neighbours" in n for n in fit.adequacy.notes)


def test_no_flag_on_a_uniform_face():
    rng = np.random.default_rng(3)
    x = np.linspace(-0.06, 0.12, 14)
    y = 40.0 + 0.03 * rng.standard_normal(14)
    for config in (FitConfig(backend="sklearn"), FitConfig.paper(backend="sklearn")):
        fit = fit_procedure("sliding", x[:, None], y, _rows(x), config, grip_N=25.0)
        assert fit.adequacy.adequate, fit.adequacy.notes


def test_the_systematic_floor_widens_every_band_and_is_fully_correlated(tmp_path):
    rng = np.random.default_rng(4)
    x = np.linspace(0.0, 0.1, 10)[:, None]
    y = 40.0 + 0.02 * rng.standard_normal(10)
    kw = {"sigma_f": 40.0, "length_scale": 0.05, "sigma_n": 0.02, "backend": "sklearn"}
    plain = SlipBoundGP.from_hyperparameters(x, y, **kw)
    floored = SlipBoundGP.from_hyperparameters(x, y, systematic_rel=0.002, **kw)
    q = np.linspace(0.0, 0.1, 7)[:, None]
    m0, s0 = plain.predict(q, return_std=True)
    m1, s1 = floored.predict(q, return_std=True)
    np.testing.assert_allclose(m1, m0)
    np.testing.assert_allclose(s1**2, s0**2 + (0.002 * m0) ** 2, rtol=1e-12)
    _, c0 = plain.predict(q, return_cov=True)
    _, c1 = floored.predict(q, return_cov=True)
    np.testing.assert_allclose(c1 - c0, 0.002**2 * np.outer(m0, m0), rtol=1e-9)
    _, fs = floored.predictor_.predict_batch(q, kind="latent")
    np.testing.assert_allclose(fs, s1, rtol=1e-8)
    assert floored.predictor_.predict_one(0.05, kind="latent")[1] == pytest.approx(
        floored.predict([[0.05]], return_std=True)[1][0], rel=1e-9
    )
    floored.save(tmp_path / "g")
    assert SlipBoundGP.load(tmp_path / "g").systematic_rel == 0.002
    with pytest.raises(ValueError, match="systematic_rel"):
        SlipBoundGP(systematic_rel=1.5).fit(x, y)


def test_a_flagged_model_answers_nothing_safe():
    rng = np.random.default_rng(5)
    x = np.linspace(0.0, 0.1, 8)[:, None]
    f = SlipBoundGP.from_hyperparameters(
        x,
        40 + 0.02 * rng.standard_normal(8),
        sigma_f=40.0,
        length_scale=0.05,
        sigma_n=0.02,
        backend="sklearn",
    )
    t = SlipBoundGP.from_hyperparameters(x, 0.15 + 1e-4 * rng.standard_normal(8),
                                         sigma_f=0.15, length_scale=0.05, sigma_n=1e-4,
                                         backend="sklearn")  # fmt: skip
    load = [0.0, 2.0, 0.0, 0.01, 0.0, 0.0]
    good = AffordanceModel(f, t, training_grip_force_N=25.0)
    bad = AffordanceModel(f, t, training_grip_force_N=25.0, adequacy_notes=("sliding: misfit",))
    assert good.query(0.05, load).safe[0] and good.query_one(0.05, load)["safe"]
    rep = bad.query(0.05, load)
    assert not rep.safe[0] and not rep.model_adequate[0]
    verdict = {"safe": True, "model_adequate": True}  # only the verdict changes
    assert bad.query_one(0.05, load) | verdict == good.query_one(0.05, load) | verdict
    assert not bad.query_one(0.05, load)["safe"]
    with pytest.raises(ValueError, match="adequacy_notes"):
        AffordanceModel(f, t, training_grip_force_N=25.0, adequacy_notes="bad")


@pytest.mark.parametrize("grip", [10.0, 25.0])
def test_poses_far_apart_cannot_vouch_for_a_narrow_feature(grip):
    """Six poses over 0.18 m (36 mm apart) leave room for a 10 mm tape no patch touched;
    the coupled procedure's poses in between close the gaps (the same friction map)."""
    from affordance.pipeline.gpfit import contact_radius_m, max_pose_gap_m

    limit = max_pose_gap_m(grip, 0.01)
    assert limit == pytest.approx(0.01 + 2 * contact_radius_m(grip))
    assert 0.02 < limit < 0.026  # 22 mm at 10 N, 25 mm at 25 N
    rng = np.random.default_rng(5)
    x = np.linspace(-0.06, 0.12, 6)
    y = 40.0 + 0.03 * rng.standard_normal(6)
    on = FitConfig(backend="sklearn", min_feature_m=0.01)
    fit = fit_procedure("sliding", x[:, None], y, _rows(x, grip), on, grip_N=grip)
    assert any("could lie between them unseen" in n for n in fit.adequacy.notes)
    shared = [(x[:-1] + 0.018, 0.15 + 0.0 * x[:-1])]
    fit = fit_procedure("sliding", x[:, None], y, _rows(x, grip), on, grip_N=grip, shared=shared)
    assert not any("could lie between them" in n for n in fit.adequacy.notes)
    from affordance.pipeline.fit import FitError

    with pytest.raises(FitError, match="min_feature_m"):
        FitConfig(min_feature_m=-0.01)
    off = FitConfig(backend="sklearn")  # the default: unchecked
    fit = fit_procedure("sliding", x[:, None], y, _rows(x, grip), off, grip_N=grip)
    assert not any("could lie between them" in n for n in fit.adequacy.notes)
