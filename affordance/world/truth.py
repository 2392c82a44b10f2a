"""GROUND TRUTH of a grasp, per step, as typed records (validation and scoring only).

:func:`grasp_load` is the one place the grasp load is computed from the plant's contact
results: the wrench the object exerts on the pads, moved to the hand frame H's origin and
expressed in H with the wrist sensor's sign (so it reads like the F/T, less the hand's own
weight and inertia).  :class:`Trace` holds one typed record per step (a dataclass such as
:class:`GraspTruth`) and turns them into columns (:meth:`Trace.to_pandas`), instead of
positional tuples.  A learner may not use any of it.
"""

from __future__ import annotations

import dataclasses as dc
from collections.abc import Sequence
from typing import Generic, TypeVar

import numpy as np
import pandas as pd

from affordance.sim.contact_truth import _cross

__all__ = ["GraspLoad", "GraspTruth", "Trace", "grasp_load"]

R = TypeVar("R")


@dc.dataclass(slots=True)
class GraspLoad:
    """The pads' contact load in H now (GROUND TRUTH).

    ``f_H`` (N) and ``m_H`` (N m, about H's origin): the object's wrench on the touching
    pads, negated into the wrist sensor's convention, in H.  ``normal_force_N``: each
    pad's normal force (0 when it does not touch); ``max_slip_speed_m_s``: the fastest
    touching pad's slip speed (0 when none touches).
    """

    f_H: np.ndarray
    m_H: np.ndarray
    normal_force_N: tuple[float, ...]
    max_slip_speed_m_s: float


def grasp_load(X_WH, pad_truth: Sequence) -> GraspLoad:
    """The grasp load of ``pad_truth`` (:class:`~affordance.sim.contact_truth.
    PadContactTruth` per pad) in the hand frame ``X_WH`` (a ``RigidTransform``)."""
    p_WH = X_WH.translation()
    f = np.zeros(3)
    m = np.zeros(3)
    for tr in pad_truth:
        if tr.in_contact:
            f += tr.force_W
            m += tr.moment_C_W + _cross(tr.p_WC - p_WH, tr.force_W)
    R_HW = X_WH.rotation().inverse()
    slip = max((tr.max_slip_speed_m_s for tr in pad_truth if tr.in_contact), default=0.0)
    normals = tuple(tr.normal_force_N if tr.in_contact else 0.0 for tr in pad_truth)
    return GraspLoad(-R_HW.multiply(f), -R_HW.multiply(m), normals, slip)


@dc.dataclass(slots=True)
class GraspTruth:
    """GROUND TRUTH of the left pads at one step (hand frame H, F/T sign convention).

    The dataset's ``gt_*`` signal columns (:data:`affordance.dataset.SIGNAL_PREFIXES`):
    tangential load ``f_t = hypot(f_y, f_z)`` (N), its parts, the torque about ``x_H``
    (N m), each pad's normal force (N), the fastest pad slip speed (m/s), the stick/slip
    law's state (1 slipping, else 0) and ``^O x_H`` of the left hand (m).
    """

    f_t_N: float
    f_y_N: float
    f_z_N: float
    tau_n_Nm: float
    normal_force_a_N: float
    normal_force_b_N: float
    max_slip_speed_m_s: float
    slipping: float
    pose_x_m: float


class Trace(Generic[R]):
    """Typed per-step records with their times: ``append(t, record)``, then columns.

    ``kind`` is the record's dataclass; :meth:`columns` / :meth:`to_pandas` name the
    columns after its fields (with ``prefix``), :meth:`last` reads the newest record.
    """

    def __init__(self, kind: type[R]) -> None:
        self.kind = kind
        self.names = tuple(f.name for f in dc.fields(kind))
        self.t: list[float] = []
        self.records: list[R] = []

    def __len__(self) -> int:
        return len(self.records)

    def append(self, t: float, record: R) -> None:
        self.t.append(t)
        self.records.append(record)

    def last(self) -> R:
        return self.records[-1]

    def array(self) -> np.ndarray:
        """The records as a float array, one row per step, one column per field."""
        names = self.names
        return np.array([[getattr(r, n) for n in names] for r in self.records], dtype=float)

    def columns(self, prefix: str = "") -> dict[str, list]:
        return {prefix + n: [getattr(r, n) for r in self.records] for n in self.names}

    def to_pandas(self, prefix: str = "", time_column: str = "t") -> pd.DataFrame:
        """One row per step: ``time_column`` then the record's fields (``prefix`` + name)."""
        return pd.DataFrame({time_column: self.t, **self.columns(prefix)})
