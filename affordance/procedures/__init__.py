"""Autonomous training procedures of [Vina] Sec. V-A/B as single episodes in the station.

* :func:`run_episode` -- one episode of an :class:`EpisodeSpec`
  -> :class:`EpisodeOutcome` (dataset row + 650 Hz signals + timing)
* :class:`EpisodeOptions` -- speeds, durations, noise, pad mesh
* procedures: :mod:`~affordance.procedures.sliding` (Fig. 7),
  :mod:`~affordance.procedures.pushing` (Fig. 8), :mod:`~affordance.procedures.rotating`
  (Fig. 9), :mod:`~affordance.procedures.test_push` (Sec. V-B)
"""

from affordance.procedures._common import OBJECT_ALIASES, graspable_object_ref
from affordance.procedures.episode import EpisodeOutcome, run_episode, validate_spec
from affordance.procedures.options import EpisodeOptions
from affordance.procedures.spec import EpisodeSpec

__all__ = [
    "OBJECT_ALIASES",
    "EpisodeOptions",
    "EpisodeOutcome",
    "EpisodeSpec",
    "graspable_object_ref",
    "run_episode",
    "validate_spec",
]
