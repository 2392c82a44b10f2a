"""Affordance-query speed: fast path, batch, and scikit-learn ``predict`` per query.

Run: ``.venv/bin/python -m pytest benchmarks/bench_query.py --benchmark-only``.
All three answer the same question (safe? margins, from the lower-bound linear surface) on
the same model; the scikit-learn baseline calls ``GaussianProcessRegressor.predict`` once
per query and GP, with the fitted hyperparameters, as a user without the fast path would.
"""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel

from affordance.gp import SlipBoundGP
from affordance.query import AffordanceModel

G0 = 10.0


@pytest.fixture(scope="module")
def model():
    rng = np.random.default_rng(0)
    x = np.linspace(-0.1, 0.1, 14)[:, None]
    xt = np.linspace(-0.1, 0.1, 10)[:, None]
    f = 8 + 30 * x[:, 0] ** 2 + 10 * x[:, 0] + 0.15 * rng.standard_normal(14)
    t = 0.05 + 0.1 * xt[:, 0] + 0.002 * rng.standard_normal(10)
    kw = dict(backend="sklearn", mean="zero", n_restarts=2, random_state=0)
    return AffordanceModel(
        SlipBoundGP(**kw).fit(x, f), SlipBoundGP(**kw).fit(xt, t), training_grip_force_N=G0
    )


def _sklearn_twin(gp: SlipBoundGP) -> GaussianProcessRegressor:
    kernel = ConstantKernel(gp.sigma_f_**2, "fixed") * RBF(gp.length_scale_, "fixed") + WhiteKernel(
        gp.sigma_n_**2, "fixed"
    )
    return GaussianProcessRegressor(kernel, optimizer=None, alpha=1e-12).fit(
        gp.X_train_, gp.y_train_
    )


def _sklearn_query(gpr_f, gpr_t, x, w, k=2.0):
    mf, sf = gpr_f.predict(np.array([[x]]), return_std=True)
    mt, st = gpr_t.predict(np.array([[x]]), return_std=True)
    f_lo, t_lo = mf[0] - k * sf[0], mt[0] - k * st[0]
    f, tau = np.hypot(w[1], w[2]), abs(w[3])
    lam = f / f_lo + tau / t_lo
    return lam <= 1.0, 1.0 - tau / (t_lo * (1 - f / f_lo)), 1.0 - f / (f_lo * (1 - tau / t_lo))


WRENCH = [0.0, 2.0, 1.0, 0.01, 0.0, 0.0]


def test_answers_agree(model):
    gf, gt = _sklearn_twin(model.f_slip_gp), _sklearn_twin(model.tau_slip_gp)
    for x in np.linspace(-0.09, 0.09, 7):
        safe, r_y, r_x = _sklearn_query(gf, gt, x, WRENCH)
        one = model.query_one(float(x), WRENCH)
        assert one["safe"] == bool(safe)
        assert one["R_y"] == pytest.approx(r_y, rel=1e-6)
        assert one["R_x"] == pytest.approx(r_x, rel=1e-6)


def test_fast_path_one_query(benchmark, model):
    benchmark.group = "one query"
    benchmark(model.query_one, 0.013, WRENCH)


def test_sklearn_predict_one_query(benchmark, model):
    benchmark.group = "one query"
    gf, gt = _sklearn_twin(model.f_slip_gp), _sklearn_twin(model.tau_slip_gp)
    benchmark(_sklearn_query, gf, gt, 0.013, WRENCH)


def test_vectorized_query_one_row(benchmark, model):
    benchmark.group = "one query"
    benchmark(model.query, 0.013, WRENCH)


@pytest.mark.parametrize("surface", ["linear", "elliptic", "virtual"])
def test_batch_1e5(benchmark, model, surface):
    """1e5 queries in one call (goal: >= 1e6 queries/s, i.e. a median <= 100 ms)."""
    benchmark.group = "batch 1e5"
    m = AffordanceModel(
        model.f_slip_gp, model.tau_slip_gp, training_grip_force_N=G0, surface=surface
    )
    rng = np.random.default_rng(1)
    n = 100_000
    poses = rng.uniform(-0.1, 0.1, n)
    W = np.zeros((n, 6))
    W[:, 1:3] = rng.uniform(-3, 3, (n, 2))
    W[:, 3] = rng.uniform(-0.03, 0.03, n)
    rep = benchmark.pedantic(m.query, args=(poses, W), rounds=7, iterations=1, warmup_rounds=1)
    benchmark.extra_info["queries_per_s_at_median"] = n / benchmark.stats.stats.median
    assert len(rep) == n
