"""The report folder as one generation: a reader sees a whole report or one marked incomplete."""

from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from affordance.cli import app
from affordance.pipeline import generation as gen_mod
from affordance.pipeline.generation import (
    MARKER,
    STAGING,
    ReportGeneration,
    ReportIncompleteError,
    report_status,
    require_complete,
)
from affordance.pipeline.run import TIMING_KEYS

runner = CliRunner()
ROOT = Path(__file__).resolve().parents[1]


def _write(gen: ReportGeneration, files: dict[str, str]) -> None:
    for name, text in files.items():
        path = gen.path(name)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)


def _generation(out: Path, files: dict[str, str]):
    gen = ReportGeneration(out)
    _write(gen, files)
    return gen.commit()


def test_a_committed_generation_is_complete_and_verified(tmp_path):
    out = tmp_path / "report"
    assert not report_status(out).complete
    status = _generation(out, {"model": "m1", "summary.json": "{}", "figures/a.png": "a"})
    assert status.complete and status.files == ("figures/a.png", "model", "summary.json")
    assert not (out / STAGING).exists()
    (out / "model").write_text("m2")  # changed after the fact: no longer this generation
    status = report_status(out)
    assert not status.complete and "model differs" in status.reason
    with pytest.raises(ReportIncompleteError, match="incomplete report: model differs"):
        require_complete(out)
    (out / "model").unlink()
    assert "model is missing" in report_status(out).reason


def test_a_new_generation_replaces_the_old_one_whole(tmp_path):
    out = tmp_path / "report"
    _generation(out, {"model": "m1", "gp": "g1", "figures/a.png": "a", "figures/b.png": "b"})
    status = _generation(out, {"model": "m2", "figures/a.png": "A"})
    assert status.complete
    assert (out / "model").read_text() == "m2" and not (out / "gp").exists()
    assert sorted(p.name for p in (out / "figures").iterdir()) == ["a.png"]


@pytest.mark.parametrize("fail_at", [0, 1, 2])
def test_a_crash_during_the_commit_reads_incomplete(tmp_path, monkeypatch, fail_at):
    """A kill between any two renames of the commit: never a mix that reads complete."""
    out = tmp_path / "report"
    _generation(out, {"model": "m1", "summary.json": "s1", "figures/a.png": "a1"})
    gen = ReportGeneration(out)
    _write(gen, {"model": "m2", "summary.json": "s2", "figures/a.png": "a2"})
    calls = {"n": 0}
    real = os.replace

    def dying_replace(src, dst):
        if calls["n"] == fail_at:
            raise KeyboardInterrupt  # stands for the kill
        calls["n"] += 1
        return real(src, dst)

    monkeypatch.setattr(gen_mod.os, "replace", dying_replace)
    with pytest.raises(KeyboardInterrupt):
        gen.commit()
    monkeypatch.setattr(gen_mod.os, "replace", real)
    status = report_status(out)
    assert not status.complete and "no REPORT.json" in status.reason
    # the rerun cleans the residue and writes a complete generation
    status = _generation(out, {"model": "m2", "summary.json": "s2", "figures/a.png": "a2"})
    assert status.complete and (out / "summary.json").read_text() == "s2"


def test_staged_but_uncommitted_leaves_the_old_report_complete(tmp_path):
    out = tmp_path / "report"
    _generation(out, {"model": "m1"})
    gen = ReportGeneration(out)
    _write(gen, {"model": "m2"})  # killed before the commit
    assert report_status(out).complete and (out / "model").read_text() == "m1"
    ReportGeneration(out)  # the next run starts by removing the stale staging folder
    assert not any((out / STAGING).iterdir())


def test_the_marker_checks_its_dataset(tmp_path):
    out = tmp_path / "report"
    (out / "dataset").mkdir(parents=True)
    manifest = {"event_table": {"sha256": "a" * 64}}
    (out / "dataset" / "manifest.json").write_text(json.dumps(manifest))
    gen = ReportGeneration(out)
    _write(gen, {"summary.json": "{}"})
    gen.record_dataset(out / "dataset", manifest)
    assert gen.commit().complete
    marker = json.loads((out / MARKER).read_text())
    assert marker["dataset"] == {"path": "dataset", "event_table_sha256": "a" * 64}
    manifest["event_table"]["sha256"] = "b" * 64  # the campaign went on: an older report
    (out / "dataset" / "manifest.json").write_text(json.dumps(manifest))
    assert "dataset dataset changed" in report_status(out).reason


def test_a_failed_fit_marks_the_report_incomplete(tmp_path):
    out = tmp_path / "r"
    cfg = tmp_path / "c.yaml"
    cfg.write_text(
        "seed: 1\nobject: label_box\ndesigns:\n"
        "  - {procedure: sliding, count: 3, pose_x_m: [-0.04, 0.1]}\n"
    )
    _generation(out, {"model": "an older model"})
    res = runner.invoke(app, ["run", "--out", str(out), "--dry-run", "--workers", "1",
                              "--quiet", "--backend", "sklearn", "--config", str(cfg)])  # fmt: skip
    assert res.exit_code == 2
    assert not report_status(out).complete  # summary.json of this run beside an old model


# --------------------------------------------------------------------------- kill -9 at random
def _strip(summary: dict) -> dict:
    return {k: v for k, v in summary.items() if k not in TIMING_KEYS}


_MAIN = "import sys; from affordance.cli import app; sys.argv[0] = 'affordance'; app()"


def _cmd(out: Path) -> list[str]:
    return [sys.executable, "-c", _MAIN, "run", "--out", str(out), "--dry-run", "--smoke",
            "--workers", "1", "--backend", "sklearn"]  # fmt: skip


def _run_until(out: Path, phase: str, delay_s: float) -> int | None:
    """Start ``affordance run``, kill -9 it ``delay_s`` after its ``phase`` line (or at exit)."""
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen(_cmd(out), stderr=subprocess.PIPE, stdout=subprocess.DEVNULL,
                            text=True, start_new_session=True, env=env, cwd=ROOT)  # fmt: skip
    for line in proc.stderr:
        if phase in line:
            time.sleep(delay_s)
            break
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    proc.stderr.close()
    return proc.returncode


@pytest.mark.slow
def test_kill_9_at_random_moments_then_rerun_equals_an_uninterrupted_run(tmp_path):
    """Kills in the campaign, the fit and the report; no intermediate state reads complete."""
    ref = tmp_path / "ref"
    assert subprocess.run(_cmd(ref), capture_output=True, cwd=ROOT).returncode == 0
    want = _strip(json.loads((ref / "summary.json").read_text()))
    assert report_status(ref).complete
    out = tmp_path / "killed"
    rnd = random.Random(16)
    phases = ("campaign: object", "campaign done", "fit done", "fit done")
    incomplete = 0
    for phase in phases:
        _run_until(out, phase, rnd.uniform(0.0, 1.5))
        if report_status(out).complete:  # only once a whole generation is in place
            assert _strip(json.loads((out / "summary.json").read_text())) == want
        else:
            incomplete += 1
    assert incomplete >= 2  # the kills did land inside runs (campaign, fit, report)
    assert subprocess.run(_cmd(out), capture_output=True, cwd=ROOT).returncode == 0
    assert report_status(out).complete
    assert _strip(json.loads((out / "summary.json").read_text())) == want
    with np.load(ref / "model") as a, np.load(out / "model") as b:
        assert sorted(a.files) == sorted(b.files)
        for name in a.files:
            np.testing.assert_array_equal(a[name], b[name], err_msg=name)
    assert sorted(p.name for p in (out / "figures").iterdir()) == sorted(
        p.name for p in (ref / "figures").iterdir()
    )
