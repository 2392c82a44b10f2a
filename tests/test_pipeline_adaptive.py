"""Adaptive campaigns (affordance.pipeline.adaptive) on the dry-run station: the object suite's
calibration, flags and episode counts, determinism, resume after kill -9 between rounds."""

from __future__ import annotations

import dataclasses as dc
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from affordance.campaign import CampaignConfigError, default_campaign, run_campaign
from affordance.campaign.config import campaign_from_dict
from affordance.campaign.synthetic import synthetic_episode
from affordance.dataset import load
from affordance.pipeline import report
from affordance.pipeline.adaptive import run_adaptive_campaign
from affordance.pipeline.fit import FitConfig, fit_dataset

SUITE = ("uniform_box", "label_box", "strip_box", "sticker_ramp_box", "stair_box", "ramp_box",
         "twin_tape_box", "taper_box", "rubber_tape_box", "cereal_box")  # fmt: skip
#: Objects whose faces have no edge: round 0 resolves them (fewer than [Vina]'s 34).
PLAIN = ("uniform_box", "ramp_box", "taper_box", "cereal_box")
FIT = FitConfig(backend="sklearn")


def _config(obj: str, seed: int = 0):
    return dc.replace(default_campaign(), object=obj, seed=seed)


def _run(obj: str, out: Path, seed: int = 0):
    return run_adaptive_campaign(_config(obj, seed), out, fit=FIT, workers=2, progress=False,
                                 episode_fn=synthetic_episode)  # fmt: skip


@pytest.fixture(scope="module")
def suite(tmp_path_factory):
    root = tmp_path_factory.mktemp("suite")
    return {obj: (_run(obj, root / obj), root / obj) for obj in SUITE}


@pytest.mark.parametrize("obj", SUITE)
def test_every_object_is_learned_within_budget_and_calibrated(suite, obj):
    """The dry run of the default adaptive campaign on each object of the suite: budget,
    the band against the object's ground truth, the unsafe answers, the misfit flag.

    The coverage bar here (85 %) guards against a broken method ([Vina]'s fit of its own
    grid covers the strip box's f_slip at 24 %); the issue's 95 % goal is measured on the
    simulated station, docs/experiments/object_suite.md."""
    result, path = suite[obj]
    assert result.n_training <= 51
    if obj in PLAIN:
        assert result.n_training < 34 and result.stopped == "target"
    fit = fit_dataset(path, FIT)
    assert fit.model_adequate, fit.model.adequacy_notes
    events = load(path).to_pandas()
    spec = report.object_spec_for(events, load(path).manifest)
    gt = report.ground_truth_coverage(fit, spec)
    for key in ("f_slip", "tau_slip"):
        d = gt["detail"][key]
        floor = d.get("below_ceiling", {}).get("latent_band", gt[key])
        assert floor >= 0.85, (key, gt[key], d["rms_z_latent"])
        assert d["rms_z_latent"] < 2.5, d
        assert d["relative_band_width_to_mean"] < 0.4, d
    assert report.unsafe_answers(fit, spec)["fraction"] <= 0.025


def test_the_edge_search_finds_a_narrow_sticker(suite):
    """Round 0's grid misses the 15 mm sticker for sliding; the rounds put poses in it."""
    _, path = suite["strip_box"]
    ev = load(path).to_pandas()
    x = ev.loc[ev["procedure"] == "sliding", "pose_x_m"].to_numpy()
    assert np.sum((x > 0.02) & (x < 0.035)) >= 2


def test_the_rubber_patch_is_censored_and_bounds_the_fit(suite):
    """No slip up to the 60 N ceiling on the rubber: censored episodes, EP lower bounds."""
    _, path = suite["rubber_tape_box"]
    ev = load(path).to_pandas()
    cens = ev[ev["status"] == "censored"]
    assert len(cens) >= 1 and set(cens["procedure"]) == {"sliding"}
    assert np.all((cens["pose_x_m"] > 0.0) & (cens["pose_x_m"] < 0.06))
    fit = fit_dataset(path, FIT)
    gp = fit.f_slip_gp
    assert gp.censored_.sum() == len(cens)
    xc = cens["pose_x_m"].to_numpy()[:, None]
    assert np.all(gp.predict(xc) > cens["f_slip_N"].to_numpy())  # above the bound


def test_same_seed_same_dataset(suite, tmp_path):
    result, path = suite["label_box"]
    again = _run("label_box", tmp_path / "again")
    plan = lambda r: r.to_dict() | {"dataset_path": None, "campaign": None}  # noqa: E731
    assert plan(again) == plan(result)  # the rounds, picks and test pushes (not the timings)
    assert again.campaign.n_run == result.campaign.n_run == result.n_training + 8
    sha = lambda p: load(p).manifest["event_table"]["sha256"]  # noqa: E731
    assert sha(tmp_path / "again") == sha(path)


def test_an_adaptive_config_is_validated(tmp_path):
    base = {"object": "label_box", "adaptive": {}}
    with pytest.raises(CampaignConfigError, match="either"):
        campaign_from_dict({**base, "designs": [{"procedure": "sliding"}]})
    with pytest.raises(CampaignConfigError, match=r"adaptive\.initial\.juggling"):
        campaign_from_dict({**base, "adaptive": {"initial": {"juggling": 3}}})
    with pytest.raises(CampaignConfigError, match="target_band"):
        campaign_from_dict({**base, "adaptive": {"target_band": 2.0}})
    with pytest.raises(CampaignConfigError, match="below round 0"):
        campaign_from_dict({**base, "adaptive": {"max_training_episodes": 5}})
    with pytest.raises(CampaignConfigError, match=r"adaptive\.pose_x_m"):
        _run_cfg = campaign_from_dict({**base, "adaptive": {"pose_x_m": [-0.14, 0.0]}})
        run_adaptive_campaign(_run_cfg, tmp_path / "x", fit=FIT, episode_fn=synthetic_episode,
                              progress=False)  # fmt: skip
    with pytest.raises(CampaignConfigError, match="round by round"):
        run_campaign(default_campaign(), tmp_path / "y", episode_fn=synthetic_episode)


@pytest.mark.slow
def test_kill_9_between_rounds_resumes_to_the_same_dataset(tmp_path):
    """The campaign process killed after round 0 committed; the rerun recomputes the rounds
    from the committed episodes and ends with the uninterrupted run's dataset."""
    script = tmp_path / "go.py"
    script.write_text(textwrap.dedent("""
        import dataclasses as dc, sys
        from affordance.campaign import default_campaign
        from affordance.campaign.synthetic import SyntheticOptions, synthetic_episode
        from affordance.pipeline.adaptive import run_adaptive_campaign
        from affordance.pipeline.fit import FitConfig
        if __name__ == "__main__":
            cfg = dc.replace(default_campaign(), object="strip_box")
            run_adaptive_campaign(cfg, sys.argv[1], fit=FitConfig(backend="sklearn"),
                                  workers=1, progress=False, episode_fn=synthetic_episode,
                                  options=SyntheticOptions(min_wall_time_s=float(sys.argv[2])))
    """))  # fmt: skip
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])}
    clean, killed = tmp_path / "clean", tmp_path / "killed"
    subprocess.run([sys.executable, str(script), str(clean), "0"], check=True, env=env)
    proc = subprocess.Popen([sys.executable, str(script), str(killed), "0.05"], env=env,
                            start_new_session=True)  # fmt: skip
    deadline = time.time() + 120
    while time.time() < deadline:  # round 0 (20 episodes) committed, round 1 under way
        if len(list((killed / "episodes").glob("*.json"))) >= 22:
            break
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    n_before = len(list((killed / "episodes").glob("*.json")))
    assert 22 <= n_before < len(list((clean / "episodes").glob("*.json")))
    subprocess.run([sys.executable, str(script), str(killed), "0"], check=True, env=env)
    a, b = load(clean).manifest, load(killed).manifest
    assert a["event_table"]["sha256"] == b["event_table"]["sha256"]


#: Measured on the station with the smoke campaign's 12 training episodes: loads 2-50 %
#: beyond the true limit called safe, 10.0 % (sticker_ramp_box), 6.3 % (stair_box), 7.4 %
#: (rubber_tape_box). Its sparse poses miss the narrow features while the bands already read
#: below the target (it stops at "target", not "budget"); the full campaign's figures are 0 %
#: (docs/experiments/object_suite.md). The opt-in pose-gap check makes the model say it
#: cannot vouch there (test below); by default it does not yet (docs/LEARNING.md, sec. 3).
SMOKE_UNSAFE = {"sticker_ramp_box": 0.100, "stair_box": 0.063, "rubber_tape_box": 0.074}


def _station_params():
    for obj in SUITE:
        if obj in SMOKE_UNSAFE:
            why = (f"12 episodes call {SMOKE_UNSAFE[obj]:.1%} of loads beyond the limit safe "
                   "(narrow features between the poses)")  # fmt: skip
            yield pytest.param(
                obj, marks=pytest.mark.xfail(strict=True, raises=AssertionError, reason=why)
            )
        else:
            yield obj


@pytest.mark.slow
@pytest.mark.drake
@pytest.mark.parametrize("obj", list(_station_params()))
def test_every_object_runs_through_the_station(obj, tmp_path):
    """The adaptive smoke campaign (12 training episodes) on the simulated station, object
    by object: the whole job runs, the world's truth is found, no answer is wildly unsafe
    (the full campaign's figures: benchmarks/bench_object_suite.py)."""
    from affordance.pipeline.run import RunConfig, run_pipeline

    pytest.importorskip("affordance.procedures")
    cfg = tmp_path / "c.yaml"
    cfg.write_text(
        f"seed: 0\nobject: {obj}\ngrip_force_N: 25.0\nadaptive:\n"
        "  initial: {sliding: 3, pushing: 3, rotating: 2}\n"
        "  replicates: {sliding: 1, pushing: 1}\n"
        "  batch_size: 2\n  max_training_episodes: 12\n  test_pushes: 2\n"
    )  # the adaptive smoke campaign (affordance.campaign.SMOKE_ADAPTIVE)
    res = run_pipeline(RunConfig(out_dir=tmp_path / "r", config_path=cfg, progress=False,
                                 workers=2, fit=FIT, figures=False))  # fmt: skip
    s = res.summary
    ep = s["episodes"]
    assert ep["failed"] <= 2, ep["failures"]
    assert s["ground_truth_detail"]["truth"] in ("simulated", "analytic")
    assert s["campaign"]["adaptive"]["n_training"] <= 12
    assert s["unsafe_answers"]["fraction"] <= 0.05, s["unsafe_answers"]
    assert s["model_adequacy"]["adequate"] in (True, False)


_SMOKE_YAML = (
    "seed: 0\nobject: {obj}\ngrip_force_N: 25.0\nadaptive:\n"
    "  initial: {{sliding: 3, pushing: 3, rotating: 2}}\n"
    "  replicates: {{sliding: 1, pushing: 1}}\n"
    "  batch_size: 2\n  max_training_episodes: 12\n  test_pushes: 2\n"
)  # the adaptive smoke campaign (affordance.campaign.SMOKE_ADAPTIVE)


@pytest.mark.slow
@pytest.mark.drake
def test_with_the_gap_check_the_smoke_campaign_says_it_cannot_vouch(tmp_path):
    """FitConfig(min_feature_m=0.01) on the sticker-ramp box's smoke campaign: its poses
    stay 80 mm apart, the model says a tape could hide between them, and it calls no load
    beyond the limit safe (without the check: 10 %, the expected failure above)."""
    from affordance.pipeline.run import RunConfig, run_pipeline

    cfg = tmp_path / "c.yaml"
    cfg.write_text(_SMOKE_YAML.format(obj="sticker_ramp_box"))
    fit = FitConfig(backend="sklearn", min_feature_m=0.01)
    res = run_pipeline(RunConfig(out_dir=tmp_path / "r", config_path=cfg, progress=False,
                                 workers=2, fit=fit, figures=False))  # fmt: skip
    s = res.summary
    assert s["unsafe_answers"]["fraction"] == 0.0, s["unsafe_answers"]
    adequacy = s["model_adequacy"]
    assert not adequacy["adequate"]
    assert any("could lie between them unseen" in n for n in adequacy["notes"]), adequacy
