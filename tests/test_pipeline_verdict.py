"""The report's self-checks worded for a user: every statement comes from the summary."""

from __future__ import annotations

import copy

import pytest

from affordance.pipeline.verdict import Statement, headline, merged, statements

BASE = {
    "model_adequacy": {"adequate": True, "notes": []},
    "trust": {"pose_range_m": [-0.068, 0.135], "grip_force_N": 25.0,
              "trusted_intervals_m": [[-0.068, 0.135]], "trusted_share": 1.0,
              "adequate": True, "suspect_poses_m": {}, "gaps_m": {}},
    "consistency": {"pushing": {"flagged": False, "statistic": 3.2, "pvalue": 0.5},
                    "rotating": {"flagged": None, "reason": "no GP"}},
    "episodes": {"completed": 14, "censored": 0, "failed": 0},
}  # fmt: skip


def _texts(s):
    return [x.text for x in statements(s)]


def test_an_adequate_model_says_where_it_is_safe_to_use():
    found = statements(BASE)
    assert found[0] == Statement("ok", "misfit", found[0].text)
    region = [s for s in found if s.check == "region"]
    assert region[0].level == "ok"
    assert "Safe to use between x = -68.0 mm and 135.0 mm" in region[0].text
    assert "25 N" in region[0].text
    assert headline(BASE).level == "ok"


@pytest.mark.parametrize(
    ("patch", "level", "phrase"),
    [
        ({"trust": {"suspect_poses_m": {"sliding": 0.012}}}, "warn",
         "Not trustworthy near x = 12.0 mm"),
        ({"trust": {"gaps_m": {"pushing": [[0.0, 0.03], [0.03, 0.06]]}}}, "warn",
         "Not trustworthy between x = 0.0 mm and 60.0 mm"),
        ({"trust": {"trusted_intervals_m": [[-0.068, 0.0], [0.02, 0.135]]}}, "warn",
         "Not trustworthy between x = 0.0 mm and 20.0 mm"),
        ({"model_adequacy": {"adequate": False, "notes": ["sliding: structure"]}}, "bad",
         "Do not use this model"),
        ({"consistency": {"pushing": {"flagged": True, "statistic": 40.0, "pvalue": 1e-4,
                                      "message": "biased"}}}, "warn",
         "The test pushes disagree with the torque limit learned by pushing"),
        ({"ground_truth_detail": {"f_slip": 0.8, "tau_slip": 1.0, "truth": "simulated",
                                  "detail": {"f_slip": {"outside_band_m": [[0.01, 0.02]]}}}},
         "warn", "Not trustworthy near x = 10.0 mm to 20.0 mm"),
        ({"episodes": {"failed": 2}}, "warn", "2 episode(s) failed"),
    ],
)  # fmt: skip
def test_each_failed_check_gives_a_user_facing_flag(patch, level, phrase):
    s = copy.deepcopy(BASE)
    for key, value in patch.items():
        s[key] = {**s.get(key, {}), **value}
    hits = [x for x in statements(s) if phrase in x.text]
    assert hits, _texts(s)
    assert hits[0].level == level
    assert headline(s).level in ("warn", "bad")


def test_a_flagged_model_is_trusted_nowhere():
    s = copy.deepcopy(BASE)
    s["model_adequacy"] = {"adequate": False, "notes": ["x"]}
    s["trust"]["adequate"] = False
    texts = _texts(s)
    assert not any("Safe to use" in t for t in texts)
    assert any("Not trustworthy anywhere" in t for t in texts)
    assert headline(s).level == "bad"


def test_an_old_summary_gets_no_invented_statement():
    assert statements({}) == []
    assert statements({"error": "too few episodes"})[0].level == "bad"


def test_levels_are_checked():
    with pytest.raises(ValueError, match="level must be one of"):
        Statement("fine", "misfit", "x")


def test_merged_joins_touching_intervals():
    assert merged([[0.0, 0.01], [0.01, 0.02], [0.05, 0.06]]) == [[0.0, 0.02], [0.05, 0.06]]
