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


@pytest.fixture(scope="session")
def dry_report(tmp_path_factory):
    """A complete report folder of the dry-run smoke campaign (``affordance run --dry-run
    --smoke``, scikit-learn fit; ~20 s): summary, figures, dataset and ``index.html``."""
    from affordance.pipeline.fit import FitConfig
    from affordance.pipeline.run import RunConfig, run_pipeline

    out = tmp_path_factory.mktemp("dry_report") / "report"
    run = RunConfig(out_dir=out, smoke=True, dry_run=True, workers=1, progress=False,
                    fit=FitConfig(backend="sklearn"))  # fmt: skip
    run_pipeline(run)
    return out


@pytest.fixture(scope="session")
def flagged_report(dry_report, tmp_path_factory):
    """The same dataset refitted with the pose-gap check on (``min_feature_m`` = 10 mm): its
    12 smoke poses are too far apart for a 10 mm tape, so the model is flagged."""
    from affordance.pipeline.fit import FitConfig
    from affordance.pipeline.run import refit_report

    out = tmp_path_factory.mktemp("flagged_report") / "report"
    refit_report(dry_report / "dataset", out, FitConfig(backend="sklearn", min_feature_m=0.01))
    return out


@pytest.fixture(scope="session")
def sim_replays(tmp_path_factory):
    """A three-episode simulated campaign (one sliding, pushing, rotating episode at x = 0 on
    the label box, fast pad mesh; ~20 s) and its Meshcat replays (another ~20 s):
    ``(report_dir, replays.json content)``."""
    from affordance.campaign import run_campaign
    from affordance.campaign.config import campaign_from_dict
    from affordance.pipeline.replays import record_replays
    from affordance.procedures.options import EpisodeOptions

    designs = [{"procedure": p, "count": 1, "layout": "grid", "pose_x_m": [0.0, 0.0]}
               for p in ("sliding", "pushing", "rotating")]  # fmt: skip
    config = campaign_from_dict({"seed": 0, "object": "label_box", "grip_force_N": 25.0,
                                 "designs": designs})  # fmt: skip
    out = tmp_path_factory.mktemp("sim_replays")
    run_campaign(config, out / "dataset", workers=1, progress=False,
                 options=EpisodeOptions(fast_pad_mesh=True))  # fmt: skip
    return out, record_replays(out / "dataset", out)
