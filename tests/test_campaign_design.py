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
        ({"grip_force_N": -1.0}, r"grip_force_N: expected grip forces in \(0, 40\] N"),
        ({"designs": [{"procedure": "sliding", "grip_force_N": [-2.0, 5.0]}]}, "grip_force_N"),
        ({"designs": [{"procedure": "sliding", "count": 0}]}, r"count: expected an integer in"),
        # issue 16: caught up front, not at run time or by running out of memory
        (
            {
                "designs": [
                    {
                        "procedure": "sliding",
                        "layout": "list",
                        "pose_x_m": [0.0, 0.01],
                        "grip_force_N": [100, 200],
                    }
                ]
            },
            r"designs\[0\]\.grip_force_N: expected grip forces in \(0, 40\] N .* got 100",
        ),
        ({"grip_force_N": 41.0}, r"grip_force_N: expected grip forces in \(0, 40\] N"),
        (
            {"designs": [{"procedure": "sliding", "count": 100_000_000}]},
            r"count: expected an integer in \[1, 10000\], got 100000000",
        ),
        (
            {"designs": [{"procedure": "sliding", "count": 10_000}] * 11},
            r"designs: 110000 episodes in all, more than 100000",
        ),
        (
            {
                "designs": [
                    {"procedure": "sliding", "layout": "list", "count": 5, "pose_x_m": [0.0, 0.01]}
                ]
            },
            r"count: a list layout runs one episode per listed value: 2 value\(s\), but count is 5",
        ),
        (
            {
                "designs": [
                    {
                        "procedure": "sliding",
                        "layout": "list",
                        "pose_x_m": [0.0, 0.01],
                        "pose_y_m": [0.0, 0.01, 0.02],
                    }
                ]
            },
            r"a list layout needs lists of equal length, got \[2, 3\]",
        ),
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


def test_list_layout_counts_its_values():
    raw = _raw(designs=[{"procedure": "sliding", "layout": "list", "pose_x_m": [0.0, 0.01]}])
    assert campaign_from_dict(raw, source="c.yaml").designs[0].count == 2


@pytest.mark.parametrize(
    ("text", "match"),
    [
        (
            "seed: 0\ndesigns:\n  - procedure: sliding\ndesigns:\n  - procedure: pushing\n",
            r"c\.yaml: not valid YAML: duplicated key 'designs' \(first on line 2.*line 4, col",
        ),
        ("seed: 0\nseed: 1\ndesigns:\n  - procedure: sliding\n", "duplicated key 'seed'"),
        (
            "designs:\n  - procedure: sliding\n    count: 2\n    count: 3\n",
            "duplicated key 'count'",
        ),
        ("designs: [procedure: sliding\n", r"not valid YAML: .* at line 2, column 1"),
    ],
)
def test_yaml_duplicates_and_syntax_are_one_line_errors(tmp_path, text, match):
    path = tmp_path / "c.yaml"
    path.write_text(text)
    with pytest.raises(CampaignConfigError, match=match) as info:
        load_campaign_config(path)
    assert "\n" not in str(info.value)


def test_yaml_12_floats_are_numbers(tmp_path):
    """PyYAML (YAML 1.1) reads 1e1 as a string; the campaign loader reads YAML 1.2 floats."""
    path = tmp_path / "c.yaml"
    path.write_text(
        "grip_force_N: 2.5e1\ndesigns:\n  - procedure: sliding\n    count: 2\n"
        "    pose_x_m: [-1E-2, 1e-2]\n    grip_force_N: [1e1, 2.E1]\n"
    )
    cfg = load_campaign_config(path)
    assert cfg.grip_force_N == 25.0
    assert cfg.designs[0].pose_x_m == (-0.01, 0.01) and cfg.designs[0].grip_force_N == (10.0, 20.0)
    path.write_text("seed: 10\nworkers: 1_0\ndesigns:\n  - procedure: sliding\n")
    cfg = load_campaign_config(path)
    assert (cfg.seed, cfg.workers) == (10, 10) and isinstance(cfg.seed, int)
