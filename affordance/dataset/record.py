"""One row of the slip-event table: :class:`EpisodeRecord` (schema in ``SCHEMA.md``)."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field, fields
from functools import cache
from importlib import metadata
from typing import Any

import numpy as np

import affordance
from affordance._validation import as_finite, as_nonnegative

__all__ = [
    "CENSORED_VALUES",
    "EVENT_COLUMNS",
    "PROCEDURES",
    "REQUIRED_VALUES",
    "SCHEMA_NAME",
    "SCHEMA_VERSION",
    "STATUSES",
    "EpisodeRecord",
    "software_versions",
]

SCHEMA_NAME = "affordance.slip_events"
SCHEMA_VERSION = 1
PROCEDURES = ("sliding", "pushing", "rotating", "test_push")
STATUSES = ("completed", "censored", "failed")
#: The column that holds a censored episode's bound (the value is above it): a training
#: procedure whose load reached its ceiling without a slip.
CENSORED_VALUES = {"sliding": "f_slip_N", "pushing": "tau_slip_Nm", "rotating": "tau_slip_Nm"}
REQUIRED_VALUES = {
    "sliding": ("f_slip_N",),
    "pushing": ("tau_slip_Nm",),
    "rotating": ("tau_slip_Nm",),
    "test_push": ("f_t_star_N", "tau_n_star_Nm"),
}
"""Slip values a *completed* episode of each procedure must have (finite)."""

_ID_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,127}$")
_EXTRA_RE = re.compile(r"^(pose|gt)_[A-Za-z0-9_]+$")
_STR = ("episode_id", "object", "procedure", "status")
_NONNEG = ("f_slip_N", "tau_slip_Nm", "f_t_star_N", "gt_f_slip_N", "gt_tau_slip_Nm", "gt_mu_static")
_OPTIONAL = (*_NONNEG, "tau_n_star_Nm", "onset_time_s")
_VERSIONS = ("affordance_version", "drake_version", "numpy_version")


@cache
def software_versions() -> dict[str, str]:
    """Versions of affordance, drake (without importing pydrake) and numpy."""
    try:
        drake = metadata.version("drake")
    except metadata.PackageNotFoundError:  # pragma: no cover - drake is a dependency
        drake = "not installed"
    return {"affordance": affordance.__version__, "drake": drake, "numpy": np.__version__}


def _nan_or_float(name: str, value, *, nonneg: bool) -> float:
    if value is None or value == "NaN":  # None / "NaN": not applicable (JSON rows store "NaN")
        return math.nan
    if isinstance(value, str | bytes | bool):
        raise ValueError(f"{name} must be a number or NaN, got {value!r}")
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a number or NaN, got {value!r}") from exc
    if math.isnan(v):
        return v
    return float(as_nonnegative(name, v) if nonneg else as_finite(name, v))


@dataclass(frozen=True, kw_only=True, eq=False)
class EpisodeRecord:
    """One episode of a training/test campaign (a row of ``events.parquet``).

    Slip values are NaN where not applicable; ``gt_*`` fields are simulator ground
    truth, **for validation only** (never a learning input).  Extra grasp-pose columns
    go in ``pose_extra`` (keys ``pose_*``), extra ground truth in ``gt_extra``
    (keys ``gt_*``).  Two records are equal when all fields are (NaN equals NaN).

    >>> r = EpisodeRecord(episode_id="slide-000", object="box", procedure="sliding",
    ...                   pose_x_m=0.02, grip_force_N=10.0, f_slip_N=7.9,
    ...                   onset_time_s=1.5, seed=3)
    >>> EpisodeRecord.from_dict(r.to_dict()) == r
    True
    >>> EpisodeRecord(episode_id="x", object="box", procedure="sliding", pose_x_m=0.0,
    ...               grip_force_N=-1.0, seed=0)
    Traceback (most recent call last):
    ...
    ValueError: EpisodeRecord.grip_force_N must be >= 0, got -1.0
    """

    episode_id: str
    object: str
    procedure: str
    pose_x_m: float
    grip_force_N: float
    seed: int
    status: str = "completed"
    failure_reason: str | None = None
    f_slip_N: float = math.nan
    tau_slip_Nm: float = math.nan
    f_t_star_N: float = math.nan
    tau_n_star_Nm: float = math.nan
    onset_time_s: float = math.nan
    gt_f_slip_N: float = math.nan
    gt_tau_slip_Nm: float = math.nan
    gt_mu_static: float = math.nan
    pose_extra: dict[str, float] = field(default_factory=dict)
    gt_extra: dict[str, float] = field(default_factory=dict)
    affordance_version: str = field(default_factory=lambda: software_versions()["affordance"])
    drake_version: str = field(default_factory=lambda: software_versions()["drake"])
    numpy_version: str = field(default_factory=lambda: software_versions()["numpy"])

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        for name in (*_STR, *_VERSIONS):
            v = getattr(self, name)
            if not isinstance(v, str) or not v.strip():
                raise ValueError(f"EpisodeRecord.{name} must be a non-empty string, got {v!r}")
        if not _ID_RE.match(self.episode_id):
            raise ValueError(
                "EpisodeRecord.episode_id must be 1-128 characters [A-Za-z0-9_.-] starting "
                f"with a letter or digit (it names files), got {self.episode_id!r}"
            )
        if self.procedure not in PROCEDURES:
            raise ValueError(
                f"EpisodeRecord.procedure must be one of {PROCEDURES}, got {self.procedure!r}"
            )
        if self.status not in STATUSES:
            raise ValueError(f"EpisodeRecord.status must be one of {STATUSES}, got {self.status!r}")
        set_(self, "pose_x_m", float(as_finite("EpisodeRecord.pose_x_m", self.pose_x_m)))
        g = float(as_nonnegative("EpisodeRecord.grip_force_N", self.grip_force_N))
        set_(self, "grip_force_N", g)
        if isinstance(self.seed, bool) or not isinstance(self.seed, int | np.integer):
            raise ValueError(f"EpisodeRecord.seed must be an integer, got {self.seed!r}")
        if self.seed < 0:
            raise ValueError(f"EpisodeRecord.seed must be >= 0, got {self.seed!r}")
        set_(self, "seed", int(self.seed))
        for name in _OPTIONAL:
            v = _nan_or_float(f"EpisodeRecord.{name}", getattr(self, name), nonneg=name in _NONNEG)
            set_(self, name, v)
        set_(self, "pose_extra", self._extras("pose_extra", "pose_", finite=True))
        set_(self, "gt_extra", self._extras("gt_extra", "gt_", finite=False))
        self._check_status()

    def _extras(self, attr: str, prefix: str, *, finite: bool) -> dict[str, float]:
        src = getattr(self, attr)
        if not isinstance(src, dict):
            raise ValueError(f"EpisodeRecord.{attr} must be a dict, got {type(src).__name__}")
        reserved = {f.name for f in fields(self)}
        out = {}
        for key in sorted(src):
            if not isinstance(key, str) or not key.startswith(prefix) or not _EXTRA_RE.match(key):
                raise ValueError(
                    f"EpisodeRecord.{attr} keys must look like '{prefix}<name>' "
                    f"([A-Za-z0-9_]), got {key!r}"
                )
            if key in reserved:
                raise ValueError(f"EpisodeRecord.{attr} key {key!r} is a fixed field; set it")
            name = f"EpisodeRecord.{attr}[{key!r}]"
            out[key] = (
                float(as_finite(name, src[key]))
                if finite
                else _nan_or_float(name, src[key], nonneg=False)
            )
        return out

    def _check_status(self) -> None:
        reason = self.failure_reason
        if self.status == "completed":
            if reason is not None:
                raise ValueError(
                    "EpisodeRecord.failure_reason must be None when status is 'completed', "
                    f"got {reason!r}"
                )
            for name in (*REQUIRED_VALUES[self.procedure], "onset_time_s"):
                if math.isnan(getattr(self, name)):
                    raise ValueError(
                        f"EpisodeRecord.{name} must be finite for a completed "
                        f"{self.procedure!r} episode, got nan"
                    )
        elif not isinstance(reason, str) or not reason.strip():
            raise ValueError(
                "EpisodeRecord.failure_reason must be a non-empty string when status is "
                f"{self.status!r}, got {reason!r}"
            )
        elif self.status == "censored":
            value = CENSORED_VALUES.get(self.procedure)
            if value is None or math.isnan(getattr(self, value)):
                raise ValueError(
                    f"EpisodeRecord: a censored {self.procedure!r} episode needs its bound in "
                    f"{value or 'a training value'}, got nan"
                )

    # -- conversion ---------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """Flat dict in event-table column order (extras expanded, NaN kept)."""
        d: dict[str, Any] = {}
        for name in EVENT_COLUMNS:
            d[name] = getattr(self, name)
            if name == "pose_x_m":
                d.update(self.pose_extra)
        d.update(self.gt_extra)
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> EpisodeRecord:
        """Inverse of :meth:`to_dict`; ``None`` is NaN, a ``None`` extra is absent."""
        known = {f.name for f in fields(cls)} - {"pose_extra", "gt_extra"}
        kw: dict[str, Any] = {"pose_extra": {}, "gt_extra": {}}
        unknown = []
        for key, value in d.items():
            if key in known:
                kw[key] = value
            elif isinstance(key, str) and key.startswith(("pose_", "gt_")):
                if value is not None:
                    kw["pose_extra" if key.startswith("pose_") else "gt_extra"][key] = value
            else:
                unknown.append(key)
        if unknown:
            raise ValueError(
                f"EpisodeRecord.from_dict: unknown field(s) {sorted(map(str, unknown))}"
            )
        missing = [n for n in ("episode_id", "object", "procedure", "pose_x_m",
                               "grip_force_N", "seed") if n not in kw]  # fmt: skip
        if missing:
            raise ValueError(f"EpisodeRecord.from_dict: missing field(s) {missing}")
        if isinstance(kw.get("seed"), float) and float(kw["seed"]).is_integer():
            kw["seed"] = int(kw["seed"])
        return cls(**kw)

    @classmethod
    def from_slip_event(cls, event, **fields_: Any) -> EpisodeRecord:
        """Record from a :class:`~affordance.signals.SlipEvent` plus the episode fields.

        ``force`` -> ``f_slip_N``; ``torque`` -> ``tau_slip_Nm``; ``push`` ->
        ``f_t_star_N``, ``tau_n_star_Nm``; not detected -> ``status='failed'`` with
        the event's reason.
        """
        kw = dict(fields_)
        if event.detected:
            kw["onset_time_s"] = event.onset_time_s
            if event.kind == "force":
                kw["f_slip_N"] = event.value
            elif event.kind == "torque":
                kw["tau_slip_Nm"] = event.value
            else:
                kw["f_t_star_N"], kw["tau_n_star_Nm"] = event.f_t_N, event.tau_n_Nm
        else:
            kw.update(status="failed", failure_reason=event.reason)
        return cls(**kw)

    # -- equality with NaN == NaN ---------------------------------------------------------------
    def _key(self) -> tuple:
        def norm(v):
            if isinstance(v, float) and math.isnan(v):
                return "nan"
            if isinstance(v, dict):
                return tuple((k, norm(x)) for k, x in v.items())
            return v

        return tuple(norm(getattr(self, f.name)) for f in fields(self))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, EpisodeRecord):
            return NotImplemented
        return self._key() == other._key()

    def __hash__(self) -> int:
        return hash(self._key())


EVENT_COLUMNS = (
    "episode_id", "object", "procedure", "status", "failure_reason", "pose_x_m",
    "grip_force_N", "f_slip_N", "tau_slip_Nm", "f_t_star_N", "tau_n_star_Nm",
    "onset_time_s", "seed", "affordance_version", "drake_version", "numpy_version",
    "gt_f_slip_N", "gt_tau_slip_Nm", "gt_mu_static",
)  # fmt: skip
"""Fixed event-table columns in order; ``pose_*`` extras follow ``pose_x_m`` and ``gt_*``
extras come last (each sorted by name)."""
STRING_COLUMNS = ("episode_id", "object", "procedure", "status", "failure_reason", *_VERSIONS)
