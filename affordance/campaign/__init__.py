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
* :func:`default_campaign`: the default campaign (``procedures/campaign.yaml``).
"""

from __future__ import annotations

import dataclasses as dc
from importlib import resources

import yaml

from affordance.campaign.config import (
    PROCEDURES,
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
    "PROCEDURES",
    "SMOKE_EPISODES_PER_DESIGN",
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
    "default_campaign",
    "default_campaign_text",
    "derive_seed",
    "expand_design",
    "load_campaign_config",
    "open_executor",
    "plan_campaign",
    "run_campaign",
    "smoke_campaign",
]

#: Episodes per design of the smoke campaign (CI).
SMOKE_EPISODES_PER_DESIGN = 2


def default_campaign_text() -> str:
    """The default campaign YAML (package data, identical to ``procedures/campaign.yaml``)."""
    return resources.files(__name__).joinpath("default.yaml").read_text(encoding="utf-8")


def default_campaign(smoke: bool = False) -> CampaignConfig:
    """The default campaign: 14 sliding, 10 pushing, 10 rotating, 10 test pushes.

    ``smoke=True``: the same designs with :data:`SMOKE_EPISODES_PER_DESIGN` episodes each.

    >>> [(d.procedure, d.count) for d in default_campaign().designs]
    [('sliding', 14), ('pushing', 10), ('rotating', 10), ('test_push', 10)]
    >>> sum(d.count for d in default_campaign(smoke=True).designs)
    8
    """
    config = campaign_from_dict(
        yaml.safe_load(default_campaign_text()), source="<default campaign>"
    )
    return smoke_campaign(config) if smoke else config


def smoke_campaign(config: CampaignConfig) -> CampaignConfig:
    """``config`` with at most :data:`SMOKE_EPISODES_PER_DESIGN` episodes per design."""
    designs = tuple(
        dc.replace(d, count=min(d.count, SMOKE_EPISODES_PER_DESIGN)) for d in config.designs
    )
    return dc.replace(config, designs=designs)
