"""Campaign configuration and design expansion: validation, counts, seeds, held-out test poses."""

from __future__ import annotations

import numpy as np
import pytest

from affordance.campaign.config import CampaignConfigError, campaign_from_dict, load_campaign_config
from affordance.campaign.design import EDGE_MARGIN_M, derive_seed, expand_design

L, H = 0.20, 0.10  # object grasp face (m)


def _raw(**over):
    raw = {
        "seed": 3,
        "object": "box",
        "grip_force_N": 10.0,
        "designs": [
            {"procedure": "sliding", "count": 14, "pose_x_m": [-0.06, 0.06]},
            {"procedure": "pushing", "count": 10, "pose_x_m": [-0.06, 0.06]},
            {"procedure": "rotating", "count": 10, "pose_x_m": [-0.06, 0.06]},
            {
                "procedure": "test_push",
                "count": 10,
                "layout": "random",
                "pose_x_m": [-0.06, 0.06],
                "avoid_training": True,
            },
        ],
    }
    raw.update(over)
    return raw


def test_default_counts_and_ids():
    specs = expand_design(campaign_from_dict(_raw()), length_m=L, height_m=H)
    by = {}
    for s in specs:
        by.setdefault(s.procedure, []).append(s)
    assert {k: len(v) for k, v in by.items()} == {
        "sliding": 14,
        "pushing": 10,
        "rotating": 10,
        "test_push": 10,
    }
    assert len({s.episode_id for s in specs}) == len(specs)
    xs = [s.pose_x_m for s in by["sliding"]]
    assert xs == pytest.approx(np.linspace(-0.06, 0.06, 14).tolist())
    assert all(s.grip_force_N == 10.0 for s in specs)


def test_test_pushes_avoid_training_poses():
    specs = expand_design(campaign_from_dict(_raw()), length_m=L, height_m=H)
    train = np.array([s.pose_x_m for s in specs if s.procedure != "test_push"])
    test = np.array([s.pose_x_m for s in specs if s.procedure == "test_push"])
    gap = np.min(np.diff(np.unique(train))) / 3
    assert np.min(np.abs(test[:, None] - train[None, :])) >= gap - 1e-12
    assert test.min() >= -0.06 and test.max() <= 0.06


def test_same_seed_same_design_other_seed_other_test_poses():
    a = expand_design(campaign_from_dict(_raw()), length_m=L, height_m=H)
    b = expand_design(campaign_from_dict(_raw()), length_m=L, height_m=H)
    c = expand_design(campaign_from_dict(_raw(seed=4)), length_m=L, height_m=H)
    assert a == b
    ta = [s.pose_x_m for s in a if s.procedure == "test_push"]
    tc = [s.pose_x_m for s in c if s.procedure == "test_push"]
    assert ta != tc
    assert [s.seed for s in a] != [s.seed for s in c]


def test_episode_seed_independent_of_other_episodes():
    # Dropping a design does not change the seeds of the others.
    full = expand_design(campaign_from_dict(_raw()), length_m=L, height_m=H)
    raw = _raw()
    raw["designs"] = raw["designs"][:1]
    part = expand_design(campaign_from_dict(raw), length_m=L, height_m=H)
    assert [s.seed for s in part] == [s.seed for s in full if s.procedure == "sliding"]
    assert len({derive_seed(0, f"e{i}") for i in range(1000)}) == 1000


def test_nd_grid_and_random_designs():
    raw = _raw(
        designs=[
            {
                "procedure": "sliding",
                "count": 9,
                "pose_x_m": [-0.05, 0.05],
                "grip_force_N": [5.0, 15.0],
            },
            {
                "procedure": "pushing",
                "count": 7,
                "layout": "random",
                "pose_x_m": [-0.05, 0.05],
                "pose_y_m": [-0.02, 0.02],
            },
        ]
    )
    specs = expand_design(campaign_from_dict(raw), length_m=L, height_m=H)
    grid = [s for s in specs if s.procedure == "sliding"]
    assert len(grid) == 9
    assert sorted({s.grip_force_N for s in grid}) == [5.0, 10.0, 15.0]
    rnd = [s for s in specs if s.procedure == "pushing"]
    ys = np.array([s.pose_y_m for s in rnd])
    assert len(rnd) == 7 and ys.min() >= -0.02 and ys.max() <= 0.02 and np.ptp(ys) > 0.01


@pytest.mark.parametrize(
    ("change", "match"),
    [
        ({"designs": [{"procedure": "wiggle"}]}, r"designs\[0\]\.procedure: unknown procedure"),
        ({"grip_force_N": -1.0}, "grip_force_N: expected a positive"),
        ({"designs": [{"procedure": "sliding", "grip_force_N": [-2.0, 5.0]}]}, "grip_force_N"),
        ({"designs": [{"procedure": "sliding", "count": 0}]}, r"count: expected a positive"),
        ({"designs": [{"procedure": "sliding", "colour": 1}]}, r"colour: unknown field"),
        ({"speed": 3}, "speed: unknown field"),
        ({"designs": []}, "designs: expected a non-empty"),
        ({"seed": -1}, "seed"),
        ({"designs": [{"procedure": "sliding", "pose_x_m": [0.1, -0.1]}]}, "low must be <= high"),
    ],
)
def test_bad_config_names_the_field(change, match):
    with pytest.raises(CampaignConfigError, match=match):
        campaign_from_dict(_raw(**change), source="c.yaml")


def test_pose_outside_object_is_rejected_before_simulation():
    raw = _raw(designs=[{"procedure": "sliding", "pose_x_m": [-0.2, 0.0]}])
    cfg = campaign_from_dict(raw, source="c.yaml")
    with pytest.raises(CampaignConfigError, match=r"designs\[0\]\.pose_x_m: pose -0.2 is outside"):
        expand_design(cfg, length_m=L, height_m=H)
    edge = 0.5 * L - EDGE_MARGIN_M
    ok = campaign_from_dict(_raw(designs=[{"procedure": "sliding", "pose_x_m": [-edge, edge]}]))
    assert len(expand_design(ok, length_m=L, height_m=H)) == 10


def test_yaml_file_errors(tmp_path):
    with pytest.raises(CampaignConfigError, match="no such campaign file"):
        load_campaign_config(tmp_path / "missing.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("seed: [1, 2\n")
    with pytest.raises(CampaignConfigError, match=r"bad\.yaml: not valid YAML"):
        load_campaign_config(bad)
    good = tmp_path / "good.yaml"
    import yaml

    good.write_text(yaml.safe_dump(_raw()))
    cfg = load_campaign_config(good)
    assert cfg.seed == 3 and len(cfg.designs) == 4 and cfg.source == str(good)
