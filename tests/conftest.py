"""Shared fixtures: a seeded RNG for every test, Agg backend, no stray threads."""

from __future__ import annotations

import os

os.environ.setdefault("MPLBACKEND", "Agg")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np
import pytest


@pytest.fixture
def seed() -> int:
    """The seed every randomized test uses (override with AFFORDANCE_TEST_SEED)."""
    return int(os.environ.get("AFFORDANCE_TEST_SEED", "20261212"))


@pytest.fixture
def rng(seed: int) -> np.random.Generator:
    """A NumPy generator seeded from :func:`seed`."""
    return np.random.default_rng(seed)


@pytest.fixture(autouse=True)
def _seed_everything(seed: int) -> None:
    try:
        import torch
    except ImportError:  # pragma: no cover
        return
    torch.manual_seed(seed)
