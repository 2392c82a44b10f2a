"""Speed of the limit-surface hot paths (pytest-benchmark).

Run: ``.venv/bin/pytest benchmarks/bench_limit_surface.py --benchmark-only``.
Goals: GSM of 1e6 loads on the elliptic surface at >= 2e7 loads/s; one virtual-LS
minimum-grip-force query <= 10 us (plain-Python scalar path); a 1e5 batch.
"""

from __future__ import annotations

import numpy as np
import pytest

from affordance.limit_surface import EllipticLimitSurface, VirtualLimitSurface

N_GSM = 1_000_000
N_BATCH = 100_000


@pytest.fixture(scope="module")
def loads():
    rng = np.random.default_rng(0)
    return rng.uniform(0.0, 6.0, N_GSM), rng.uniform(-0.025, 0.025, N_GSM)


def test_gsm_elliptic_1e6(benchmark, loads):
    ls = EllipticLimitSurface(5.0, 0.02)
    r_y, r_x = benchmark(ls.safety_margins, *loads)
    assert r_y.shape == r_x.shape == (N_GSM,) and np.all(r_y <= 1)
    benchmark.extra_info["loads_per_s"] = N_GSM / benchmark.stats.stats.median


@pytest.mark.parametrize("gamma", [0.0, 1.0 / 3.0])
def test_virtual_min_grip_scalar(benchmark, gamma):
    ls = VirtualLimitSurface(0.5, 10.0, 0.005, "hertz", radius_exponent=gamma)
    fn = benchmark(ls.min_grip_force_N, 2.0, 0.01)
    assert 0 < fn < 20


@pytest.mark.parametrize("gamma", [0.0, 1.0 / 3.0])
def test_virtual_min_grip_batch_1e5(benchmark, loads, gamma):
    ls = VirtualLimitSurface(0.5, 10.0, 0.005, "hertz", radius_exponent=gamma)
    f, t = loads[0][:N_BATCH], loads[1][:N_BATCH]
    fn = benchmark(ls.min_grip_force_N, f, t)
    assert fn.shape == (N_BATCH,)
    benchmark.extra_info["queries_per_s"] = N_BATCH / benchmark.stats.stats.median


def test_virtual_gsm_batch_1e5(benchmark, loads):
    ls = VirtualLimitSurface(0.5, 10.0, 0.005, "hertz")
    f, t = loads[0][:N_BATCH], loads[1][:N_BATCH]
    r_y, _ = benchmark(ls.safety_margins, f, t)
    assert r_y.shape == (N_BATCH,)
