"""Benchmarks of affordance.gp (pytest-benchmark).

Run: ``.venv/bin/pytest benchmarks/bench_gp.py --benchmark-only``
(add ``--benchmark-group-by=group`` to see the groups side by side).

Everything runs single-threaded: torch's intra-op threads and the BLAS
thread pool are limited to 1 for the whole module (autouse fixture,
restored afterwards). On the project's shared 2-core machines thread pools
mostly add contention, and single-threaded numbers are the stable ones.

Goals ([Vina] Sec. V-B sizes): fit on 14 points with restarts <= 0.5 s
for both backends; one fast prediction <= 20 us.

Scaling: full ML-II fits for n = 10, 100, 1000 (one start; 1000: one
round). At n = 5000 one objective evaluation (log-likelihood and gradient)
is timed instead: it is O(n^3) and takes about 10-20 s here, and a fit needs
some 30-50 of them, so a 5000-point fit is 10-20 minutes. Set
``AFFORDANCE_BENCH_LARGE=1`` to run it anyway (one round). Predictions at
every n use :meth:`SlipBoundGP.from_hyperparameters` (no optimization).
"""

from __future__ import annotations

import os
import warnings

import numpy as np
import pytest
import torch
from threadpoolctl import threadpool_limits

from affordance.gp import GPConvergenceWarning, SlipBoundGP
from affordance.gp import _gpytorch as gpytorch_backend
from affordance.gp import _sklearn as sklearn_backend
from affordance.gp._hyper import SearchSpace

BACKENDS = ["gpytorch", "sklearn"]
SIZES = [10, 100, 1000, 5000]
LARGE = os.environ.get("AFFORDANCE_BENCH_LARGE") == "1"


@pytest.fixture(autouse=True, scope="module")
def _single_thread():
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    with threadpool_limits(limits=1), warnings.catch_warnings():
        warnings.simplefilter("ignore", GPConvergenceWarning)
        yield
    torch.set_num_threads(threads)


def _slip_data(n: int, seed: int = 0):
    """Synthetic f_slip against ^O x_H ([Vina] Fig. 10 scale: ~8 N over 10 cm)."""
    rng = np.random.default_rng(seed)
    x = rng.uniform(0.0, 0.1, (n, 1))
    y = 8.0 + 20.0 * x[:, 0] + np.sin(60.0 * x[:, 0]) + 0.1 * rng.standard_normal(n)
    return x, y


def _given(backend: str, n: int) -> SlipBoundGP:
    x, y = _slip_data(n)
    return SlipBoundGP.from_hyperparameters(
        x, y, sigma_f=1.0, length_scale=0.02, sigma_n=0.1, mean_constant=8.9,
        backend=backend, mean="constant",
    )  # fmt: skip


@pytest.mark.benchmark(group="fit-14-points")
@pytest.mark.parametrize("backend", BACKENDS)
def test_fit_14_points_with_restarts(benchmark, backend):
    """The paper's 14 f_slip points, 1 + 3 starts (goal <= 0.5 s)."""
    x, y = _slip_data(14)
    gp = benchmark(lambda: SlipBoundGP(backend=backend, mean="constant", n_restarts=3).fit(x, y))
    assert np.isfinite(gp.log_marginal_likelihood_)


@pytest.mark.benchmark(group="predict-one-point")
@pytest.mark.parametrize("how", ["fast-float", "fast-array", "fast-lower-bound"])
def test_predict_one_fast(benchmark, how):
    """FastGPPredictor.predict_one on the 14-point model (goal <= 20 us)."""
    x, y = _slip_data(14)
    fast = SlipBoundGP(backend="sklearn", mean="constant").fit(x, y).predictor_
    q = {"fast-float": 0.05, "fast-array": np.array([0.05]), "fast-lower-bound": 0.05}[how]
    fn = fast.lower_bound_one if how == "fast-lower-bound" else fast.predict_one
    out = benchmark(fn, q)
    assert np.all(np.isfinite(out))


@pytest.mark.benchmark(group="predict-one-point")
@pytest.mark.parametrize("backend", BACKENDS)
def test_predict_one_backend(benchmark, backend):
    """SlipBoundGP.predict(return_std=True) of one point through the backend."""
    x, y = _slip_data(14)
    gp = SlipBoundGP(backend=backend, mean="constant").fit(x, y)
    q = np.array([[0.05]])
    mean, std = benchmark(gp.predict, q, return_std=True, kind="observation")
    assert mean.shape == std.shape == (1,)


@pytest.mark.benchmark(group="predict-batch-1e5")
@pytest.mark.parametrize("how", ["fast", *BACKENDS])
def test_predict_batch_1e5(benchmark, how):
    """Mean and std at 1e5 points from the 14-point model."""
    x, y = _slip_data(14)
    gp = SlipBoundGP(backend="sklearn" if how == "fast" else how, mean="constant").fit(x, y)
    xq = np.linspace(-0.02, 0.12, 100_000)[:, None]
    if how == "fast":
        mean, std = benchmark(gp.predictor_.predict_batch, xq)
    else:
        mean, std = benchmark.pedantic(
            gp.predict, args=(xq,), kwargs={"return_std": True}, rounds=3, iterations=1
        )
    assert mean.shape == std.shape == (100_000,)


@pytest.mark.benchmark(group="fit-scaling")
@pytest.mark.parametrize("n", SIZES)
@pytest.mark.parametrize("backend", BACKENDS)
def test_fit_scaling(benchmark, backend, n):
    """Full ML-II fit, one start (n = 5000 only with AFFORDANCE_BENCH_LARGE=1)."""
    if n >= 5000 and not LARGE:
        pytest.skip("a 5000-point fit takes 10-20 min here; set AFFORDANCE_BENCH_LARGE=1")
    x, y = _slip_data(n)

    def fit():
        return SlipBoundGP(backend=backend, mean="constant", n_restarts=0).fit(x, y)

    gp = benchmark.pedantic(fit, rounds=1 if n >= 1000 else 3, iterations=1)
    assert np.isfinite(gp.log_marginal_likelihood_)


@pytest.mark.benchmark(group="objective-scaling")
@pytest.mark.parametrize("n", SIZES)
@pytest.mark.parametrize("backend", BACKENDS)
def test_objective_scaling(benchmark, backend, n):
    """One log-likelihood + gradient evaluation (what each L-BFGS-B step costs)."""
    x, y = _slip_data(n)
    xn = (x - x.mean()) / x.std()
    yn = (y - y.mean()) / y.std()
    space = SearchSpace.from_sigma_bounds((1e-2, 1e1), [(1e-2, 1e3)], (1e-4, 1e1))
    if backend == "gpytorch":
        fun = gpytorch_backend.make_objective(xn, yn, constant_mean=False)
    else:
        fun = sklearn_backend.make_objective(xn, yn, space, constant_mean=False)
    theta = np.array([0.0, -2.0, -4.0])
    value, grad = benchmark.pedantic(fun, args=(theta,), rounds=1 if n >= 1000 else 5)
    assert np.isfinite(value) and np.all(np.isfinite(grad))


@pytest.mark.benchmark(group="predict-scaling")
@pytest.mark.parametrize("n", SIZES)
@pytest.mark.parametrize("how", ["fast", *BACKENDS])
def test_predict_scaling(benchmark, how, n):
    """Mean and std at 1000 query points from an n-point model (fixed hyperparameters)."""
    gp = _given("sklearn" if how == "fast" else how, n)
    xq = np.linspace(0.0, 0.1, 1000)[:, None]
    if how == "fast":
        fn, kwargs = gp.predictor_.predict_batch, {}
    else:
        fn, kwargs = gp.predict, {"return_std": True}
    rounds = 1 if n >= 1000 else 5
    mean, std = benchmark.pedantic(fn, args=(xq,), kwargs=kwargs, rounds=rounds, warmup_rounds=1)
    assert np.all(np.isfinite(mean)) and np.all(std > 0)


def _step_data(seed: int = 0):
    """20 poses over 100 mm across a 30 % friction step (10 N -> 13 N), 0.1 N noise."""
    rng = np.random.default_rng(seed)
    x = np.linspace(-0.05, 0.05, 20)[:, None]
    y = 10.0 * (1.0 + 0.15 * (1.0 + np.tanh(x[:, 0] / 0.0005))) + 0.1 * rng.standard_normal(20)
    return x, y


@pytest.mark.benchmark(group="fit-kernels-20-points")
@pytest.mark.parametrize("censored", [False, True], ids=["exact", "censored"])
@pytest.mark.parametrize("kernel", ["se", "matern52", "matern32", "matern12"])
@pytest.mark.parametrize("backend", BACKENDS)
def test_fit_kernel(benchmark, backend, kernel, censored):
    """ML-II on the step data, 1 + 3 starts; "censored": the 5 highest points as bounds
    (no slip up to 12.9 N; EP's log Z, one EP per likelihood evaluation)."""
    x, y = _step_data()
    codes = None
    if censored:
        codes = np.zeros(20, int)
        codes[-5:] = 1
        y = np.where(codes == 1, 12.9, y)

    def fit():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return SlipBoundGP(backend=backend, mean="constant", kernel=kernel).fit(
                x, y, censored=codes
            )

    gp = benchmark.pedantic(fit, rounds=3, iterations=1, warmup_rounds=1)
    assert np.isfinite(gp.log_marginal_likelihood_)


@pytest.mark.benchmark(group="predict-one-kernel")
@pytest.mark.parametrize("kernel", ["se", "matern52", "matern32", "matern12"])
def test_predict_one_kernel(benchmark, kernel):
    """FastGPPredictor.predict_one (float query) on the 14-point model, per kernel."""
    x, y = _slip_data(14)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fast = SlipBoundGP(backend="sklearn", mean="constant", kernel=kernel).fit(x, y).predictor_
    out = benchmark(fast.predict_one, 0.05)
    assert np.all(np.isfinite(out))
