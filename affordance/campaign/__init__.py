"""Campaigns: designs of episodes, run in parallel, resumable, into a slip-event dataset.

* :mod:`~affordance.campaign.config`: :class:`CampaignConfig` from a YAML file
  (:func:`load_campaign_config`), validated (:class:`CampaignConfigError`).
* :mod:`~affordance.campaign.design`: :func:`expand_design` -> :class:`EpisodeSpec` list,
  each with its own seed (:func:`derive_seed`).
* :mod:`~affordance.campaign.object_check`: the campaign's object, shipped or your own
  model, checked before anything runs (``docs/OBJECTS.md``).
* :mod:`~affordance.campaign.runner`: :func:`run_campaign` -> :class:`CampaignResult`.
* :mod:`~affordance.campaign.executor`: where episodes run, :class:`Executor`
  (:func:`open_executor`: local processes, or Ray tasks on a cluster,
  :mod:`~affordance.campaign.ray_executor`, ``docs/CLUSTER.md``).
* :mod:`~affordance.campaign.synthetic`: a dry-run episode without simulation.
* :func:`default_campaign`: the default campaign (``affordance/campaign/default.yaml``).
"""

from __future__ import annotations

import dataclasses as dc
from importlib import resources

import yaml

from affordance.campaign.config import (
    PROCEDURES,
    AdaptiveConfig,
    CampaignConfig,
    CampaignConfigError,
    DesignConfig,
    ExecutorConfig,
    campaign_from_dict,
    load_campaign_config,
)
from affordance.campaign.design import EpisodeSpec, derive_seed, expand_design
from affordance.campaign.executor import Executor, ExecutorError, WorkerStartError, open_executor
from affordance.campaign.runner import (
    CampaignLockedError,
    CampaignResult,
    plan_campaign,
    run_campaign,
)

__all__ = [
    "DESIGNS",
    "PROCEDURES",
    "SMOKE_EPISODES_PER_DESIGN",
    "AdaptiveConfig",
    "CampaignConfig",
    "CampaignConfigError",
    "CampaignLockedError",
    "CampaignResult",
    "DesignConfig",
    "EpisodeSpec",
    "Executor",
    "ExecutorConfig",
    "ExecutorError",
    "WorkerStartError",
    "campaign_text",
    "default_campaign",
    "default_campaign_text",
    "derive_seed",
    "expand_design",
    "load_campaign_config",
    "named_campaign",
    "open_executor",
    "paper_campaign",
    "plan_campaign",
    "run_campaign",
    "smoke_campaign",
]

#: Episodes per design of the smoke campaign (CI).
SMOKE_EPISODES_PER_DESIGN = 2


#: The packaged campaigns by name: ``adaptive`` (the default) and [Vina]'s ``paper``.
DESIGNS = {"adaptive": "default.yaml", "paper": "paper.yaml"}


def campaign_text(design: str = "adaptive") -> str:
    """The packaged campaign YAML of ``design`` (see :data:`DESIGNS`)."""
    if design not in DESIGNS:
        raise CampaignConfigError(f"design: expected one of {sorted(DESIGNS)}, got {design!r}")
    return resources.files(__name__).joinpath(DESIGNS[design]).read_text(encoding="utf-8")


def default_campaign_text() -> str:
    """The default campaign YAML (package data ``affordance/campaign/default.yaml``)."""
    return campaign_text("adaptive")


def named_campaign(design: str = "adaptive", smoke: bool = False) -> CampaignConfig:
    """The packaged campaign ``design`` (``smoke=True``: its small version for CI)."""
    config = campaign_from_dict(yaml.safe_load(campaign_text(design)),
                                source=f"<{design} campaign>")  # fmt: skip
    return smoke_campaign(config) if smoke else config


def default_campaign(smoke: bool = False) -> CampaignConfig:
    """The default campaign: adaptive (``default.yaml``, :class:`AdaptiveConfig`).

    >>> default_campaign().adaptive.max_training_episodes
    50
    """
    return named_campaign("adaptive", smoke)


def paper_campaign(smoke: bool = False) -> CampaignConfig:
    """[Vina]'s fixed design: 14 sliding, 10 pushing, 10 rotating, 10 test pushes.

    ``smoke=True``: the same designs with :data:`SMOKE_EPISODES_PER_DESIGN` episodes each.

    >>> [(d.procedure, d.count) for d in paper_campaign().designs]
    [('sliding', 14), ('pushing', 10), ('rotating', 10), ('test_push', 10)]
    >>> sum(d.count for d in paper_campaign(smoke=True).designs)
    8
    """
    return named_campaign("paper", smoke)


#: The adaptive smoke campaign (CI): round 0 of 3 / 3 / 2 poses and one replicate each of
#: sliding and pushing, batches of 2 up to 12 training episodes, 2 test pushes.
SMOKE_ADAPTIVE = AdaptiveConfig(
    initial=(("sliding", 3), ("pushing", 3), ("rotating", 2)),
    replicates=(("sliding", 1), ("pushing", 1)),
    batch_size=2,
    max_training_episodes=12,
    test_pushes=2,
)


def smoke_campaign(config: CampaignConfig) -> CampaignConfig:
    """``config`` with at most :data:`SMOKE_EPISODES_PER_DESIGN` episodes per design (an
    adaptive one: :data:`SMOKE_ADAPTIVE`, keeping its pose range and target)."""
    designs = tuple(
        dc.replace(d, count=min(d.count, SMOKE_EPISODES_PER_DESIGN)) for d in config.designs
    )
    adaptive = config.adaptive
    if adaptive is not None:
        adaptive = dc.replace(SMOKE_ADAPTIVE, pose_x_m=adaptive.pose_x_m,
                              target_band=adaptive.target_band)  # fmt: skip
    return dc.replace(config, designs=designs, adaptive=adaptive)
