"""The campaign runner: resumable after kill -9, deterministic, failures isolated, checked
configs and objects (issue 4, "The campaign").

The machinery runs the dry-run episode :func:`affordance.campaign.synthetic.synthetic_episode`
(ground-truth ramp-peak-drop signals + noise, extracted by the real slip detector) in real
worker processes; a drake-marked test runs real simulated episodes.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from affordance.campaign import (
    CampaignConfigError,
    CampaignLockedError,
    default_campaign,
    paper_campaign,
    plan_campaign,
    run_campaign,
    smoke_campaign,
)
from affordance.campaign.object_check import check_object_model, resolve_object
from affordance.campaign.runner import _locked
from affordance.campaign.synthetic import SyntheticOptions, synthetic_episode
from affordance.cli import app
from affordance.dataset import DatasetError, load

REPO = Path(__file__).resolve().parents[1]
SMOKE = paper_campaign(smoke=True)  # 2 episodes per procedure, 8 in all


def _sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _episodes(path: Path) -> list:
    return json.loads((path / "manifest.json").read_bytes())["episodes"]


def _descendants(pid: int) -> list[int]:
    """Pids of all descendants of ``pid`` (Linux /proc; empty elsewhere)."""
    if not sys.platform.startswith("linux"):
        return []
    parent = {}
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                parent[int(d.name)] = int((d / "stat").read_text().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
    out, frontier = [], [pid]
    while frontier:
        p = frontier.pop()
        kids = [c for c, pp in parent.items() if pp == p]
        out += kids
        frontier += kids
    return out


def _zombie(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] == "Z"
    except OSError:
        return True


# ------------------------------------------------------------------ episode functions
def raising_episode(spec, *, options=None):
    """The dry-run episode, except that sliding-001 raises and pushing-000 kills its process."""
    if spec.episode_id == "sliding-001":
        raise RuntimeError(f"simulated divergence at x = {spec.pose_x_m:.3f} m")
    if spec.episode_id == "pushing-000":
        os._exit(3)  # a crash in native code: the worker dies, no exception
    return synthetic_episode(spec, options=options)


def wrong_id_episode(spec, *, options=None):
    """Returns another episode's record: must be caught, not committed under this id."""
    out = synthetic_episode(spec, options=options)
    if spec.episode_id == "rotating-000":
        other = next(s for s in plan_campaign(SMOKE)[1] if s.episode_id == "rotating-001")
        return synthetic_episode(other, options=options)
    return out


# ------------------------------------------------------------------ fixtures
@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> Path:
    """An uninterrupted smoke dry run with one worker."""
    out = tmp_path_factory.mktemp("campaign") / "reference"
    result = run_campaign(SMOKE, out, workers=1, progress=False, episode_fn=synthetic_episode)
    assert (result.n_total, result.n_completed, result.n_failed) == (8, 8, 0)
    return out


# ------------------------------------------------------------------ default campaign
def test_default_campaign_yaml_is_the_packaged_one() -> None:
    assert not (REPO / "procedures" / "campaign.yaml").exists()  # one default file, no copy
    assert paper_campaign().object == default_campaign().object == "label_box"
    config = paper_campaign()
    assert [(d.procedure, d.count) for d in config.designs] == [
        ("sliding", 14), ("pushing", 10), ("rotating", 10), ("test_push", 10),
    ]  # fmt: skip
    assert config.object == "label_box"
    _, specs = plan_campaign(config)
    assert len(specs) == 44 and len({s.seed for s in specs}) == 44
    train = np.array([s.pose_x_m for s in specs if s.procedure != "test_push"])
    test = np.array([s.pose_x_m for s in specs if s.procedure == "test_push"])
    assert np.min(np.abs(test[:, None] - train[None, :])) >= 2e-3  # test poses off the grid
    assert [s.procedure for s in plan_campaign(SMOKE)[1]].count("sliding") == 2


# ------------------------------------------------------------------ determinism
def test_two_workers_give_the_same_dataset_as_one(reference: Path, tmp_path: Path) -> None:
    """Same seed -> identical event table and signals, whatever the worker count."""
    out = tmp_path / "two"
    result = run_campaign(SMOKE, out, workers=2, progress=False, episode_fn=synthetic_episode)
    assert result.workers == 2 and result.n_run == 8
    assert _sha(out / "events.parquet") == _sha(reference / "events.parquet")
    assert (out / "manifest.json").read_bytes() == (reference / "manifest.json").read_bytes()
    events = load(out).to_pandas()
    assert events["status"].eq("completed").all()


def test_another_seed_gives_other_episodes() -> None:
    other = plan_campaign(dc_replace_seed(SMOKE, 1))[1]
    mine = plan_campaign(SMOKE)[1]
    assert [s.episode_id for s in other] == [s.episode_id for s in mine]
    assert all(a.seed != b.seed for a, b in zip(other, mine, strict=True))
    a = synthetic_episode(mine[0]).record
    b = synthetic_episode(other[0]).record
    assert a.f_slip_N != b.f_slip_N  # other noise, other estimate
    assert synthetic_episode(mine[0]).record == a  # but the same seed repeats exactly


def dc_replace_seed(config, seed: int):
    import dataclasses as dc

    return dc.replace(config, seed=seed)


# ------------------------------------------------------------------ resume
def test_resume_after_sigkill_gives_the_uninterrupted_dataset(
    reference: Path, tmp_path: Path
) -> None:
    out = tmp_path / "killed"
    script = textwrap.dedent(
        f"""
        from affordance.campaign import paper_campaign, run_campaign
        from affordance.campaign.synthetic import SyntheticOptions, synthetic_episode
        run_campaign(paper_campaign(smoke=True), {str(out)!r}, workers=2, progress=False,
                     episode_fn=synthetic_episode, options=SyntheticOptions(min_wall_time_s=0.5))
        """
    )
    proc = subprocess.Popen([sys.executable, "-c", script], cwd=REPO)
    deadline = time.monotonic() + 120
    try:
        while len(list((out / "episodes").glob("*.json"))) < 3:
            assert proc.poll() is None, "the campaign ended before it could be killed"
            assert time.monotonic() < deadline
            time.sleep(0.02)
        children = _descendants(proc.pid)
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait(30)
    committed = len(list((out / "episodes").glob("*.json")))
    assert 3 <= committed < 8 and not (out / "manifest.json").exists()
    if sys.platform.startswith("linux"):  # its worker processes die with it
        assert len(children) >= 2
        deadline = time.monotonic() + 10
        while any(Path(f"/proc/{c}").exists() and not _zombie(c) for c in children):
            assert time.monotonic() < deadline, "worker processes outlived the campaign"
            time.sleep(0.05)
    assert len(list((out / "episodes").glob("*.json"))) == committed
    result = run_campaign(
        SMOKE, out, workers=2, progress=False, episode_fn=synthetic_episode,
        options=SyntheticOptions(min_wall_time_s=0.5),
    )  # fmt: skip
    assert result.n_skipped == committed and result.n_run == 8 - committed
    assert _sha(out / "events.parquet") == _sha(reference / "events.parquet")
    assert _episodes(out) == _episodes(reference)  # same signal files, byte for byte


def test_corrupted_and_partial_episodes_are_redone(reference: Path, tmp_path: Path) -> None:
    out = tmp_path / "damaged"
    shutil.copytree(reference, out)
    bad = out / "episodes" / "sliding-000.parquet"
    bad.write_bytes(bad.read_bytes()[:-100])  # truncated signals file
    (out / "episodes" / "pushing-001.json").unlink()  # signals written, row not: partial
    (out / "episodes" / ".rotating-000.json.0123abcd.tmp").write_bytes(b'{"half')  # stray temp
    result = run_campaign(SMOKE, out, workers=1, progress=False, episode_fn=synthetic_episode)
    assert sorted(r[0] for r in result.repaired) == ["pushing-001", "sliding-000"]
    assert "corrupted or partial" in dict(result.repaired)["sliding-000"]
    assert result.n_run == 2 and result.n_skipped == 6
    assert _sha(out / "events.parquet") == _sha(reference / "events.parquet")
    assert _episodes(out) == _episodes(reference)
    assert not list((out / "episodes").glob(".*.tmp"))


def test_a_finished_campaign_reruns_nothing(reference: Path, tmp_path: Path) -> None:
    out = tmp_path / "again"
    shutil.copytree(reference, out)
    result = run_campaign(SMOKE, out, workers=2, progress=False, episode_fn=synthetic_episode)
    assert (result.n_run, result.n_skipped) == (0, 8)
    assert (out / "manifest.json").read_bytes() == (reference / "manifest.json").read_bytes()


def test_a_folder_of_another_campaign_is_refused(reference: Path, tmp_path: Path) -> None:
    out = tmp_path / "other"
    shutil.copytree(reference, out)
    with pytest.raises(CampaignConfigError, match=r"different campaign .*seed: 0 there, 1 now"):
        run_campaign(dc_replace_seed(SMOKE, 1), out, progress=False, episode_fn=synthetic_episode)


def test_a_resume_at_another_pace_is_the_same_campaign(reference: Path, tmp_path: Path) -> None:
    """A pacing (``min_wall_time_s``) changes no signal: the folder is resumed; a noise level
    does change them: the folder is refused."""
    out = tmp_path / "paced"
    first = run_campaign(SMOKE, out, progress=False, episode_fn=synthetic_episode,
                         options=SyntheticOptions(min_wall_time_s=0.02))  # fmt: skip
    assert first.n_run == 8
    assert _sha(out / "events.parquet") == _sha(reference / "events.parquet")
    result = run_campaign(SMOKE, out, progress=False, episode_fn=synthetic_episode,
                          options=SyntheticOptions(min_wall_time_s=0.01))  # fmt: skip
    assert (result.n_run, result.n_skipped) == (0, 8)
    with pytest.raises(CampaignConfigError, match=r"different campaign .*noise_factor"):
        run_campaign(SMOKE, out, progress=False, episode_fn=synthetic_episode,
                     options=SyntheticOptions(noise_factor=2.0))  # fmt: skip


def test_a_running_campaign_locks_its_folder(tmp_path: Path) -> None:
    with _locked(tmp_path), pytest.raises(CampaignLockedError, match="another campaign"):
        run_campaign(SMOKE, tmp_path, progress=False, episode_fn=synthetic_episode)


# ------------------------------------------------------------------ failures
def test_a_raising_or_crashing_episode_is_isolated(reference: Path, tmp_path: Path) -> None:
    out = tmp_path / "failing"
    result = run_campaign(SMOKE, out, workers=2, progress=False, episode_fn=raising_episode)
    assert (result.n_completed, result.n_failed) == (6, 2)
    reasons = dict(result.failures)
    assert reasons["sliding-001"] == "RuntimeError: simulated divergence at x = 0.120 m"
    assert (
        "worker process died" in reasons["pushing-000"] and "exit code 3" in reasons["pushing-000"]
    )
    assert "sliding-001" in result.summary() and "exit code 3" in result.summary()
    events = load(out).to_pandas().set_index("episode_id")
    ref = load(reference).to_pandas().set_index("episode_id")
    ok = [i for i in ref.index if i not in reasons]
    assert events.loc[ok].equals(ref.loc[ok])  # the other episodes are untouched
    assert events.loc["sliding-001", "status"] == "failed"
    assert np.isnan(events.loc["sliding-001", "f_slip_N"])
    with pytest.raises(DatasetError, match="failed before it recorded any signals"):
        load(out).signals("sliding-001")


def test_an_outcome_for_the_wrong_episode_is_a_failure(tmp_path: Path) -> None:
    result = run_campaign(SMOKE, tmp_path, workers=1, progress=False, episode_fn=wrong_id_episode)
    assert result.failures == (
        ("rotating-000", "episode function returned episode_id 'rotating-001', expected "
                         "'rotating-000'"),
    )  # fmt: skip


# ------------------------------------------------------------------ config errors (CLI)
def _user_model(folder: Path, *, name="my_box", hydro=True, size=(0.2, 0.06, 0.1), mass=0.25,
                sdf_mass=None, collision="collision", sdf_text=None) -> Path:  # fmt: skip
    from affordance.sim.stick_slip import object_friction_for

    folder.mkdir(parents=True, exist_ok=True)
    mu_s, mu_k = object_friction_for(0.7, 1.0), object_friction_for(0.5, 1.0)
    hydro_tag = "<drake:rigid_hydroelastic/>" if hydro else ""
    sx, sy, sz = size
    sdf = (
        sdf_text
        or f"""<?xml version="1.0"?>
<sdf xmlns:drake="http://drake.mit.edu" version="1.9">
  <model name="{name}"><link name="body">
    <inertial><mass>{sdf_mass or mass}</mass>
      <inertia><ixx>1e-4</ixx><iyy>1e-4</iyy><izz>1e-4</izz><ixy>0</ixy><ixz>0</ixz><iyz>0</iyz>
      </inertia></inertial>
    <collision name="{collision}"><geometry><box><size>{sx} {sy} {sz}</size></box></geometry>
      <drake:proximity_properties>{hydro_tag}
        <drake:mu_static>{mu_s}</drake:mu_static><drake:mu_dynamic>{mu_k}</drake:mu_dynamic>
      </drake:proximity_properties></collision>
  </link></model>
</sdf>
"""
    )
    (folder / "my_box.sdf").write_text(sdf)
    (folder / "my_box.yaml").write_text(
        f"name: my_box\nsdf: my_box.sdf\nmass_kg: {mass}\nsize_m: [0.2, 0.06, 0.1]\n"
        "mu_static: 0.7\nmu_kinetic: 0.5\ncollision: collision\n"
    )
    return folder / "my_box.sdf"


BAD_CONFIGS = {
    "unknown procedure": ("designs: [{procedure: slidng}]", "designs[0].procedure: unknown"),
    "pose outside": (
        "designs: [{procedure: sliding, pose_x_m: [-0.2, 0.1]}]",
        "designs[0].pose_x_m: pose -0.2 is outside the object",
    ),
    "negative grip force": (
        "grip_force_N: -5\ndesigns: [{procedure: sliding}]",
        "grip_force_N: expected grip forces in (0, 40] N",
    ),
    "negative design grip force": (
        "designs: [{procedure: sliding, grip_force_N: [-1, 5]}]",
        "designs[0].grip_force_N[0]",
    ),
    "missing object file": (
        "object: models/missing.sdf\ndesigns: [{procedure: sliding}]",
        "models/missing.sdf: no such object model file",
    ),
    "unknown object": ("object: cardboard\ndesigns: [{procedure: sliding}]", "unknown object"),
}


@pytest.mark.parametrize("case", sorted(BAD_CONFIGS))
def test_bad_config_exits_2_with_one_line_before_anything_runs(case: str, tmp_path: Path) -> None:
    text, expected = BAD_CONFIGS[case]
    if "object" not in text:
        text = "object: label_box\n" + text
    config = tmp_path / "campaign.yaml"
    config.write_text(text + "\n")
    out = tmp_path / "out"
    result = CliRunner().invoke(app, ["campaign", "--config", str(config), "--out", str(out)])
    assert result.exit_code == 2, result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {config}: "), lines
    assert expected in lines[0]
    assert "Traceback" not in result.output
    assert not out.exists()  # nothing was created, let alone simulated


BAD_MODELS = {
    "no hydroelastic": ({"hydro": False}, "collision: collision 'collision' has no hydroelastic"),
    "wrong size": ({"size": (0.2, 0.05, 0.1)}, "size_m / frame: the collision geometry spans"),
    "wrong mass": ({"sdf_mass": 0.5}, "mass_kg: the sidecar says 0.25 kg but the SDF body"),
    "wrong model name": ({"name": "your_box"}, "names its model 'your_box'"),
    "missing geometry": ({"collision": "shell"}, "has no collision geometry 'collision'"),
    "not parseable": ({"sdf_text": "<sdf><model"}, "does not parse with Drake"),
}


@pytest.mark.parametrize("case", sorted(BAD_MODELS))
def test_a_malformed_user_object_is_refused_naming_file_and_problem(
    case: str, tmp_path: Path
) -> None:
    kwargs, expected = BAD_MODELS[case]
    sdf = _user_model(tmp_path / "models", **kwargs)
    config = tmp_path / "campaign.yaml"
    config.write_text("object: models/my_box.sdf\ndesigns: [{procedure: sliding, count: 2}]\n")
    result = CliRunner().invoke(
        app, ["campaign", "--config", str(config), "--out", str(tmp_path / "o"), "--dry-run"]
    )
    assert result.exit_code == 2, result.output
    (line,) = result.stderr.strip().splitlines()
    assert str(sdf.with_suffix(".yaml")) in line and expected in line, line
    assert not (tmp_path / "o").exists()


def test_a_user_object_runs_with_no_code_change(tmp_path: Path) -> None:
    """Bring your own object: the design is checked against its size and its episodes see its
    ground truth (a uniform face: f_slip = 2 mu_s f_n)."""
    _user_model(tmp_path / "models")
    config = tmp_path / "campaign.yaml"
    config.write_text(
        "object: models/my_box.sdf\ngrip_force_N: 8.0\n"
        "designs: [{procedure: sliding, count: 3, pose_x_m: [-0.08, 0.08]}]\n"
    )
    from affordance.campaign import load_campaign_config

    obj, specs = plan_campaign(load_campaign_config(config))
    assert obj.name == "my_box" and len(specs) == 3
    assert specs[0].object == str((tmp_path / "models" / "my_box.yaml").resolve())
    result = run_campaign(
        load_campaign_config(config), tmp_path / "out", workers=1, progress=False,
        episode_fn=synthetic_episode,
    )  # fmt: skip
    assert (result.n_completed, result.n_failed) == (3, 0)
    for record in load(tmp_path / "out").events:
        assert record.object == "my_box"
        assert record.f_slip_N == pytest.approx(2 * 0.7 * 8.0, rel=0.02)
    with pytest.raises(CampaignConfigError, match=r"pose_x_m: pose 0.09 is outside"):
        config.write_text("object: models/my_box.sdf\ndesigns: [{procedure: sliding, "
                          "pose_x_m: [0.0, 0.09]}]\n")  # fmt: skip
        plan_campaign(load_campaign_config(config))


@pytest.mark.parametrize("name", ["label_box", "uniform_box", "cereal_box"])
def test_the_shipped_objects_pass_the_model_check(name: str) -> None:
    check_object_model(resolve_object(name), where=name)


@pytest.mark.parametrize("name", ["uniform_box", "label_box"])
def test_dry_run_values_match_the_object_ground_truth(name: str) -> None:
    """The dry-run episode is the real slip extraction on ground-truth signals: within 2 %."""
    import dataclasses as dc

    _, specs = plan_campaign(dc.replace(paper_campaign(), object=name))
    for spec in specs[::3]:
        r = synthetic_episode(spec).record
        assert r.status == "completed", r.failure_reason
        if spec.procedure == "sliding":
            got, want = r.f_slip_N, r.gt_f_slip_N
        elif spec.procedure == "test_push":
            got, want = r.f_t_star_N, r.gt_extra["gt_f_t_star_N"]
        else:
            got, want = r.tau_slip_Nm, r.gt_tau_slip_Nm
        assert got == pytest.approx(want, rel=0.02), spec


def test_the_smoke_campaign_caps_each_design() -> None:
    assert [d.count for d in smoke_campaign(paper_campaign()).designs] == [2, 2, 2, 2]


def test_a_procedure_script_runs_its_procedure_only(tmp_path: Path) -> None:
    out = tmp_path / "pushes"
    done = subprocess.run(
        [sys.executable, str(REPO / "procedures" / "test_pushes.py"), "--out", str(out),
         "--dry-run", "--smoke", "--no-progress", "--workers", "1"],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    events = load(out).to_pandas()
    assert events["procedure"].tolist() == ["test_push", "test_push"]
    full = {s.episode_id: s for s in plan_campaign(SMOKE)[1]}  # same ids, seeds and poses
    assert events["seed"].tolist() == [full[i].seed for i in events["episode_id"]]
    assert events["pose_x_m"].tolist() == [full[i].pose_x_m for i in events["episode_id"]]


@pytest.mark.drake
@pytest.mark.slow
def test_a_tiny_real_campaign_on_the_uniform_box(tmp_path: Path) -> None:
    """Two simulated episodes through the runner's worker processes: the same records and
    signals as the episode run here, and sliding gives f_slip = 2 mu_s f_n within 2 %."""
    import dataclasses as dc

    from affordance.campaign import DesignConfig
    from affordance.procedures import run_episode

    config = dc.replace(
        paper_campaign(),
        object="uniform_box",
        designs=(
            DesignConfig("sliding", count=1, layout="list", pose_x_m=(0.03,)),
            DesignConfig("pushing", count=1, layout="list", pose_x_m=(0.03,)),
        ),
    )
    result = run_campaign(config, tmp_path / "real", workers=2, progress=False)
    assert (result.n_completed, result.n_failed) == (2, 0), result.failures
    data = load(tmp_path / "real")
    assert data.manifest["campaign"]["config"]["episode_fn"] == (
        "affordance.procedures.episode:run_episode"
    )
    slide = {r.episode_id: r for r in data.events}["sliding-000"]
    obj = resolve_object("uniform_box")
    assert slide.f_slip_N == pytest.approx(2 * obj.mu_static * config.grip_force_N, rel=0.02)
    here = run_episode(next(s for s in plan_campaign(config)[1] if s.procedure == "sliding"))
    assert here.record == slide  # deterministic across processes
    signals = data.signals("sliding-000")
    assert signals.columns.tolist() == here.signals.columns.tolist()
    assert np.array_equal(signals.to_numpy(), here.signals.to_numpy(), equal_nan=True)
