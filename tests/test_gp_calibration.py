"""Coverage, calibration report and the procedure-consistency test ([Vina] Fig. 12)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from affordance.gp import (
    SlipBoundGP,
    calibration_report,
    consistency_test,
    coverage,
)
from affordance.gp.kernel import se_ard_kernel


def test_coverage_sides():
    y = np.array([-3.0, -1.0, 0.0, 1.0, 3.0])
    m, s = np.zeros(5), np.ones(5)
    assert coverage(y, m, s, k=2.0, side="lower") == pytest.approx(0.8)
    assert coverage(y, m, s, k=2.0, side="upper") == pytest.approx(0.8)
    assert coverage(y, m, s, k=2.0, side="two_sided") == pytest.approx(0.6)
    assert coverage(y, m, s, k=0.0, side="lower") == pytest.approx(0.6)


def test_coverage_of_gaussian_samples_matches_phi(rng):
    y = rng.standard_normal(200_000)
    zeros, ones = np.zeros_like(y), np.ones_like(y)
    assert coverage(y, zeros, ones, 2.0, "lower") == pytest.approx(stats.norm.cdf(2.0), abs=2e-3)
    assert coverage(y, zeros, ones, 2.0, "two_sided") == pytest.approx(0.9545, abs=2e-3)


def test_calibration_report_on_calibrated_and_biased_predictions(rng):
    mean = np.linspace(0.0, 10.0, 5000)
    std = np.full(5000, 0.5)
    y = mean + std * rng.standard_normal(5000)
    rep = calibration_report(y, mean, std)
    assert rep.coverage_two_sided == pytest.approx(rep.expected_two_sided, abs=0.01)
    assert rep.coverage_lower == pytest.approx(rep.expected_lower, abs=0.01)
    assert rep.mean_band_width == pytest.approx(2.0)  # 2 k sigma
    assert rep.relative_band_width == pytest.approx(2.0 / np.ptp(y))
    assert rep.mean_z == pytest.approx(0.0, abs=0.05) and rep.std_z == pytest.approx(1.0, abs=0.05)
    assert rep.rmse == pytest.approx(0.5, rel=0.05)
    biased = calibration_report(y + 1.5, mean, std)
    assert biased.coverage_lower == 1.0 and biased.coverage_two_sided < 0.6
    assert biased.nlpd > rep.nlpd
    assert rep.to_pandas().shape == (1, 13)


@pytest.mark.parametrize(
    "args, match",
    [
        (([1.0, np.nan], [0, 0], [1, 1]), "y_true must be finite"),
        (([1.0, 2.0], [0, 0], [1, -1]), "std must be >= 0"),
        (([1.0, 2.0], [0, 0, 0], [1, 1]), "same length"),
        (([], [], []), "at least 1 value"),
    ],
)
def test_coverage_bad_input(args, match):
    with pytest.raises(ValueError, match=match):
        coverage(*args)
    with pytest.raises(ValueError, match="side must be"):
        coverage([1.0], [0.0], [1.0], side="left")


@pytest.fixture(scope="module")
def fitted():
    rng = np.random.default_rng(11)
    x = np.sort(rng.uniform(0.0, 0.1, 14))[:, None]
    y = 8.0 + 20.0 * x[:, 0] + 0.2 * rng.standard_normal(14)
    return SlipBoundGP(backend="sklearn", mean="constant", n_restarts=2).fit(x, y)


def _posterior_draws(gp, X, n_draws, rng):
    mean, cov = gp.predict(X, return_cov=True, kind="observation")
    return rng.multivariate_normal(mean, cov, size=n_draws, method="cholesky")


def test_points_from_the_model_are_not_flagged_at_the_false_alarm_rate(fitted, seed):
    """300 test sets of 10 pushes drawn from the model itself: p-values ~ U(0, 1), ~1 % flagged."""
    rng = np.random.default_rng(seed)
    X = rng.uniform(-0.01, 0.11, (10, 1))
    results = [consistency_test(fitted, X, y) for y in _posterior_draws(fitted, X, 300, rng)]
    n_flagged = sum(r.flagged for r in results)
    # Binomial(300, <= 0.01): mean <= 3, P(>= 10) < 1e-3
    assert n_flagged <= 9
    chi2_p = [r.chi2_pvalue for r in results]
    assert stats.kstest(chi2_p, "uniform").pvalue > 1e-3
    assert np.mean([r.fraction_outside for r in results]) == pytest.approx(0.0455, abs=0.02)
    assert all(r.message.startswith("consistent") for r in results if not r.flagged)


def test_points_offset_by_three_sigma_are_flagged(fitted, seed):
    rng = np.random.default_rng(seed + 1)
    X = rng.uniform(-0.01, 0.11, (10, 1))
    _, std = fitted.predict(X, return_std=True, kind="observation")
    for y in _posterior_draws(fitted, X, 20, rng):
        res = consistency_test(fitted, X, y + 3.0 * std)
        assert res.flagged and res.mean_shift_z > 3.0
        assert "not proceeding according to the model" in res.message
        low = consistency_test(fitted, X, y - 3.0 * std)
        assert low.flagged and low.mean_shift_z < -3.0


def test_test_points_of_a_gp_fitted_to_the_same_process(seed):
    """Fit on 30 draws of a known GP, test 10 more from the same realization: rarely flagged."""
    flagged = 0
    for i in range(10):
        rng = np.random.default_rng(seed + i)
        X = rng.uniform(0.0, 10.0, (40, 1))
        K = se_ard_kernel(X, X, 1.0, [1.5]) + 0.15**2 * np.eye(40)
        y = 5.0 + np.linalg.cholesky(K) @ rng.standard_normal(40)
        gp = SlipBoundGP(backend="sklearn", mean="constant", n_restarts=1).fit(X[:30], y[:30])
        flagged += consistency_test(gp, X[30:], y[30:]).flagged
    assert flagged <= 2


def test_alpha_is_configurable_and_marginal_mode(fitted):
    X = np.linspace(0.0, 0.1, 8)[:, None]
    _, std = fitted.predict(X, return_std=True, kind="observation")
    y = fitted.predict(X) + 1.5 * std
    strict = consistency_test(fitted, X, y, alpha=1e-6)
    loose = consistency_test(fitted, X, y, alpha=0.5)
    assert strict.pvalue == loose.pvalue and loose.flagged and not strict.flagged
    marginal = consistency_test(fitted, X, y, joint=False)
    np.testing.assert_allclose(marginal.z, 1.5, rtol=1e-10)
    assert marginal.chi2_statistic == pytest.approx(np.sum(marginal.z**2))
    assert marginal.mean_shift_z == pytest.approx(np.mean(marginal.z) * np.sqrt(8))
    assert consistency_test(fitted, X, y).to_pandas().shape[0] == 1
    with pytest.raises(ValueError, match=r"alpha must be in \[0.0, 1.0\]"):
        consistency_test(fitted, X, y, alpha=2.0)
    with pytest.raises(ValueError, match="y_test must have 8 values"):
        consistency_test(fitted, X, y[:3])
