"""select_kernel: LOO and BIC choices on a step, a smooth ramp and a constant; the table."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from affordance.gp import KERNELS, KernelSelection, SlipBoundGP, select_kernel

SETTINGS = {"backend": "sklearn", "mean": "constant", "sigma_n_bounds": (0.08, 50.0)}


def _fit(x, y, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # sigma_n on its floor, length scales on a bound
        return select_kernel(x[:, None], y, **{**SETTINGS, **kw})


def _poses_and_noise(seed, n=20):
    rng = np.random.default_rng(seed)
    return np.linspace(-0.05, 0.05, n), 0.1 * rng.standard_normal(n)


@pytest.mark.parametrize("data_seed", [0, 1, 2])
def test_loo_prefers_matern_on_a_friction_step(data_seed):
    x, eps = _poses_and_noise(data_seed)
    y = 10.0 * (1.0 + 0.3 * 0.5 * (1.0 + np.tanh(x / 0.0005))) + eps
    gp, table = _fit(x, y)
    assert table.chosen != "se"
    rows = {c.kernel: c for c in table.candidates}
    assert rows[table.chosen].loo_log_predictive > rows["se"].loo_log_predictive + 0.3
    assert gp.kernel == table.chosen and rows[table.chosen].chosen
    assert sum(c.chosen for c in table.candidates) == 1
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        direct = SlipBoundGP(kernel=table.chosen, **SETTINGS).fit(x[:, None], y)
    assert direct.sigma_n_ == gp.sigma_n_ and direct.sigma_f_ == gp.sigma_f_


@pytest.mark.parametrize("criterion", ["loo", "bic"])
def test_smooth_ramp_keeps_the_squared_exponential(criterion):
    x, eps = _poses_and_noise(0, 14)
    _, table = _fit(x, 10.0 + 20.0 * x + eps, criterion=criterion)
    assert table.chosen == "se"


def test_bic_ranks_as_the_marginal_likelihood():
    """Same number of hyperparameters for every kernel: BIC = -2 lml + 4 log n, same order."""
    x, eps = _poses_and_noise(1)
    y = 10.0 * (1.0 + 0.3 * 0.5 * (1.0 + np.tanh(x / 0.0005))) + eps
    _, table = _fit(x, y, criterion="bic", tie_nats=0.0)
    for c in table.candidates:  # sigma_f, one length scale, sigma_n, the constant mean
        assert c.bic == pytest.approx(-2.0 * c.lml + 4 * np.log(20), rel=1e-12)
    assert table.chosen == max(table.candidates, key=lambda c: c.lml).kernel


def test_degenerate_tie_goes_to_the_smoothest():
    x, eps = _poses_and_noise(2, 14)
    _, table = _fit(x, 10.0 + eps)  # every kernel fits the constant
    scores = [c.loo_log_predictive for c in table.candidates]
    assert max(scores) - min(scores) < 0.1
    assert table.chosen == "se"


def test_table_and_errors():
    x, eps = _poses_and_noise(3, 10)
    _, table = _fit(x, 10.0 + 20.0 * x + eps, candidates=("matern32", "se"))
    assert isinstance(table, KernelSelection) and table.criterion == "loo"
    df = table.to_pandas()
    assert list(df["kernel"]) == ["matern32", "se"]
    for col in ("lml", "loo_log_predictive", "loo_rms_z", "sigma_n", "length_scale_0", "chosen"):
        assert col in df.columns
    with pytest.raises(ValueError, match=r"criterion must be one of .*, got 'aic'"):
        select_kernel(x, x, criterion="aic")
    with pytest.raises(ValueError, match="must not repeat"):
        select_kernel(x, x, candidates=("se", "se"))
    with pytest.raises(ValueError, match="kernel must be one of"):
        select_kernel(x, x, candidates=("se", "rbf"))
    with pytest.raises(ValueError, match=r"candidates=\.\.\., not kernel="):
        select_kernel(x, x, kernel="se")
    assert KERNELS == ("se", "matern52", "matern32", "matern12")


def test_censored_points_are_passed_through_and_scored():
    x, eps = _poses_and_noise(1)
    y = 10.0 + 10.0 * np.exp(-0.5 * (x / 0.012) ** 2) + eps
    codes = np.where(y > 15.0, 1, 0)
    y = np.where(codes == 1, 15.0, y)
    gp, table = _fit(x, y, censored=codes, candidates=("se", "matern32"))
    np.testing.assert_array_equal(gp.censored_, codes)
    row = next(c for c in table.candidates if c.chosen)
    assert row.loo_log_predictive == pytest.approx(float(np.sum(gp.loo().log_predictive)))
    assert row.lml == gp.log_marginal_likelihood_
