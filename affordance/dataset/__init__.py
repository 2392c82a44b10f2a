"""Schema-versioned slip-event dataset (see ``affordance/dataset/SCHEMA.md``).

* :class:`EpisodeRecord`: one episode's row (validated fields, ``to_dict``/``from_dict``).
* :class:`DatasetWriter`: atomic, resumable, deterministic writing of episodes,
  ``events.parquet`` and ``manifest.json``.
* :func:`load` -> :class:`Dataset`: verified reading (schema version, SHA-256).
"""

from affordance.dataset.reader import Dataset, load
from affordance.dataset.record import (
    EVENT_COLUMNS,
    PROCEDURES,
    REQUIRED_VALUES,
    SCHEMA_NAME,
    SCHEMA_VERSION,
    STATUSES,
    EpisodeRecord,
    software_versions,
)
from affordance.dataset.tables import SIGNAL_PREFIXES, WRENCH_COLUMNS
from affordance.dataset.writer import DatasetError, DatasetWarning, DatasetWriter

__all__ = [
    "EVENT_COLUMNS",
    "PROCEDURES",
    "REQUIRED_VALUES",
    "SCHEMA_NAME",
    "SCHEMA_VERSION",
    "SIGNAL_PREFIXES",
    "STATUSES",
    "WRENCH_COLUMNS",
    "Dataset",
    "DatasetError",
    "DatasetWarning",
    "DatasetWriter",
    "EpisodeRecord",
    "load",
    "software_versions",
]
