"""Offline Meshcat replays of one episode per procedure (``report/replays/``)."""

from __future__ import annotations

import json
import re

import pandas as pd
import pytest

from affordance.pipeline.replays import PROCEDURES, episode_options, replay_specs
from affordance.procedures.options import EpisodeOptions

MANIFEST = {"campaign": {"object": {"ref": "label_box", "sidecar": None}, "config": {}}}


def _events(rows):
    cols = ["episode_id", "procedure", "status", "object", "pose_x_m", "pose_y_m",
            "pose_angle_rad", "grip_force_N", "seed"]  # fmt: skip
    return pd.DataFrame(rows, columns=cols)


def test_one_episode_per_procedure_the_first_completed():
    ev = _events([
        ["sliding-001", "sliding", "completed", "label_box", 0.02, 0.0, 0.0, 25.0, 7],
        ["sliding-000", "sliding", "failed", "label_box", 0.01, 0.0, 0.0, 25.0, 6],
        ["pushing-000", "pushing", "failed", "label_box", 0.03, float("nan"), 0.0, 25.0, 5],
        ["test_push-000", "test_push", "completed", "label_box", 0.0, 0.0, 0.0, 25.0, 4],
    ])  # fmt: skip
    specs = replay_specs(ev, MANIFEST)
    assert [s.procedure for s, _ in specs] == ["sliding", "pushing"]  # no rotating episode
    sliding, pushing = specs[0][0], specs[1][0]
    assert (sliding.episode_id, sliding.pose_x_m, sliding.seed) == ("sliding-001", 0.02, 7)
    assert pushing.episode_id == "pushing-000" and pushing.pose_y_m == 0.0  # only a failed one
    with pytest.raises(ValueError, match="procedure must be one of"):
        replay_specs(ev, MANIFEST, procedures=("juggling",))


@pytest.mark.parametrize(
    "options",
    [EpisodeOptions(), EpisodeOptions(fast_pad_mesh=True, noise=False, slide_max_s=3.0)],
)
def test_the_campaign_options_are_rebuilt_from_the_manifest(options):
    recorded = {"type": "EpisodeOptions", **options.to_dict()}
    manifest = {"campaign": {"config": {"options": json.loads(json.dumps(recorded))}}}
    assert episode_options(manifest) == options
    assert episode_options({"campaign": {"config": {"options": None}}}) == EpisodeOptions()


@pytest.mark.slow
def test_a_dry_run_has_no_scene_to_replay(dry_report, tmp_path):
    from affordance.pipeline.replays import record_replays

    with pytest.raises(ValueError, match="no Drake scene"):
        record_replays(dry_report / "dataset", tmp_path)


@pytest.mark.drake
@pytest.mark.slow
def test_replays_are_the_datasets_episodes_and_standalone(sim_replays):
    out, index = sim_replays
    assert [r["procedure"] for r in index["replays"]] == list(PROCEDURES)
    for r in index["replays"]:
        assert r["reproduced"] is True, r  # the rerun is the dataset's episode
        text = (out / "replays" / r["file"]).read_text()
        assert len(text) > 100_000  # the viewer's script and the recorded animation inline
        # nothing fetched on load: no external script, stylesheet or image
        assert not re.findall(r'<(?:script|link|img)[^>]+(?:src|href)="https?://', text)
    assert json.loads((out / "replays" / "replays.json").read_text()) == json.loads(
        json.dumps(index)
    )


def test_run_refuses_replays_of_a_dry_run(tmp_path):
    from typer.testing import CliRunner

    from affordance.cli import app

    res = CliRunner().invoke(app, ["run", "--dry-run", "--replays", "--out", str(tmp_path)])
    assert res.exit_code == 2
    assert res.output.strip() == (
        "error: --replays needs the simulation: a dry run has no Drake scene to record"
    )
    assert not (tmp_path / "dataset").exists()  # refused before any work
