"""Where a fitted model can be trusted: the ``trust`` block of ``summary.json``."""

from __future__ import annotations

import json

import numpy as np
import pytest

from affordance.pipeline.trust import intervals


@pytest.mark.parametrize(
    ("mask", "expected"),
    [
        ([1, 1, 1, 1], [[0.0, 3.0]]),
        ([0, 1, 1, 0], [[1.0, 2.0]]),
        ([1, 0, 0, 1], [[0.0, 0.0], [3.0, 3.0]]),
        ([0, 0, 0, 0], []),
    ],
)
def test_intervals_are_the_maximal_runs(mask, expected):
    assert intervals(np.arange(4.0), np.asarray(mask, bool)) == expected


def test_intervals_refuse_mismatched_shapes():
    with pytest.raises(ValueError, match="same shape"):
        intervals([0.0, 1.0], [True])


@pytest.mark.slow
def test_the_summary_says_where_the_model_answers(dry_report, flagged_report):
    ok = json.loads((dry_report / "summary.json").read_text())["trust"]
    bad = json.loads((flagged_report / "summary.json").read_text())["trust"]
    lo, hi = ok["pose_range_m"]
    assert ok["adequate"] is True and ok["grip_force_N"] == 25.0
    iv = ok["trusted_intervals_m"]
    assert iv and lo <= iv[0][0] and iv[-1][1] <= hi
    assert all(a <= b for a, b in iv) and 0 < ok["trusted_share"] <= 1
    assert ok["gaps_m"] == {}
    # the pose-gap check flags the 12 smoke poses: gaps recorded per procedure
    assert bad["adequate"] is False
    assert bad["gaps_m"]["sliding"] and all(b - a > 0.025 for a, b in bad["gaps_m"]["sliding"])
