"""The executor interface (issue 18): the local pool behind it, reusable across batches, and
the ``executor:`` settings of the YAML, ``run_campaign`` and the CLI, checked before anything
runs.  The Ray executor on a real multi-node cluster is in ``test_campaign_ray.py``.
"""

from __future__ import annotations

import builtins
import dataclasses as dc
import hashlib
import os
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from affordance.campaign import (
    CampaignConfigError,
    Executor,
    ExecutorConfig,
    open_executor,
    paper_campaign,
    plan_campaign,
    run_campaign,
)
from affordance.campaign.config import campaign_from_dict
from affordance.campaign.executor import LocalExecutor
from affordance.campaign.synthetic import synthetic_episode
from affordance.cli import app

SMOKE = paper_campaign(smoke=True)


def _sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _pids_episode(spec, *, options=None):
    """The dry-run episode (module level: it is pickled to the workers)."""
    return synthetic_episode(spec, options=options)


# ------------------------------------------------------------------ the interface
def test_the_local_executor_runs_several_batches_on_the_same_workers() -> None:
    """Two batches (an adaptive campaign's rounds) through one executor: each result is the
    episode run in this process, and the second batch reuses the first one's processes."""
    specs = plan_campaign(SMOKE)[1]
    first, second = specs[:3], specs[3:]

    with open_executor("local", _pids_episode, workers=2) as ex:
        assert isinstance(ex, Executor) and isinstance(ex, LocalExecutor)
        assert (ex.kind, ex.slots, ex.describe()) == ("local", 2, "2 workers")
        got1 = dict(ex.map_unordered(first))
        pids1 = set(ex._pool._processes)
        got2 = dict(ex.map_unordered(second))
        pids2 = set(ex._pool._processes)
    assert pids1 and pids1 <= pids2 and os.getpid() not in pids2  # started once, kept
    got = {**got1, **got2}
    assert sorted(s.episode_id for s in got) == sorted(s.episode_id for s in specs)
    for spec, result in got.items():
        assert result[0] == "ok", result
        here = synthetic_episode(spec)
        assert result[1] == here.record
        assert np.array_equal(result[2].to_numpy(), here.signals.to_numpy())


def test_run_campaign_takes_an_opened_executor_and_leaves_it_open(tmp_path: Path) -> None:
    with open_executor("local", synthetic_episode, workers=2) as ex:
        a = run_campaign(SMOKE, tmp_path / "a", progress=False, executor=ex)
        assert ex._pool is not None  # still open: the caller owns it
        run_campaign(SMOKE, tmp_path / "b", workers=1, progress=False,
                     episode_fn=synthetic_episode)  # fmt: skip
    assert (a.executor, a.workers, a.n_completed) == ("local", 2, 8)
    assert _sha(tmp_path / "a" / "events.parquet") == _sha(tmp_path / "b" / "events.parquet")
    manifest_a = (tmp_path / "a" / "manifest.json").read_bytes()
    assert manifest_a == (tmp_path / "b" / "manifest.json").read_bytes()
    with (
        pytest.raises(CampaignConfigError, match="differs from the executor's"),
        open_executor("local", synthetic_episode, workers=1) as ex,
    ):
        run_campaign(SMOKE, tmp_path / "c", episode_fn=_pids_episode, executor=ex)


def test_the_executor_is_not_part_of_the_dataset_identity(tmp_path: Path) -> None:
    """A campaign file that names an executor gives the same dataset (and manifest), and a
    folder started with one executor setting resumes with another."""
    ray_cfg = dc.replace(SMOKE, executor=ExecutorConfig("ray", address="auto"))
    run_campaign(SMOKE, tmp_path / "x", workers=1, progress=False, episode_fn=synthetic_episode)
    # the config says ray, the caller says local: it resumes (nothing left to run)
    result = run_campaign(ray_cfg, tmp_path / "x", progress=False, episode_fn=synthetic_episode,
                          executor="local")  # fmt: skip
    assert (result.n_run, result.n_skipped) == (0, 8)


# ------------------------------------------------------------------ configuration errors
BAD_EXECUTORS = {
    "unknown kind": ({"kind": "slurm"}, "executor.kind: unknown executor 'slurm'"),
    "unknown field": ({"kind": "ray", "nodes": 3}, "executor.nodes: unknown field"),
    "address for local": ({"address": "auto"}, "executor.address: only the ray executor"),
    "empty address": ({"kind": "ray", "address": ""}, "executor.address: expected a Ray"),
    "negative retries": ({"kind": "ray", "max_retries": -1}, "executor.max_retries: expected"),
    "not a mapping": (["ray"], "executor: expected 'local', 'ray' or a mapping"),
}


@pytest.mark.parametrize("case", sorted(BAD_EXECUTORS))
def test_a_bad_executor_section_names_the_field(case: str) -> None:
    raw, expected = BAD_EXECUTORS[case]
    with pytest.raises(CampaignConfigError) as err:
        campaign_from_dict({"designs": [{"procedure": "sliding"}], "executor": raw},
                           source="c.yaml")  # fmt: skip
    assert str(err.value).startswith("c.yaml: ") and expected in str(err.value), err.value


@pytest.mark.parametrize(
    ("raw", "expected"),
    [
        (None, ExecutorConfig()),
        ("ray", ExecutorConfig("ray")),
        ({"kind": "ray", "address": "10.0.0.1:6379", "max_retries": 5},
         ExecutorConfig("ray", "10.0.0.1:6379", 5)),
    ],
)  # fmt: skip
def test_the_executor_section_is_read(raw, expected: ExecutorConfig) -> None:
    doc = {"designs": [{"procedure": "sliding"}]}
    if raw is not None:
        doc["executor"] = raw
    assert campaign_from_dict(doc).executor == expected


CLI_ERRORS = {
    "unknown executor": (["--executor", "dask"], "--executor: unknown executor 'dask'"),
    "address without ray": (["--address", "auto"], "--address: only the ray executor"),
}


@pytest.mark.parametrize("case", sorted(CLI_ERRORS))
def test_bad_executor_options_exit_2_with_one_line(case: str, tmp_path: Path) -> None:
    args, expected = CLI_ERRORS[case]
    out = tmp_path / "out"
    result = CliRunner().invoke(app, ["campaign", "--out", str(out), "--dry-run", *args])
    assert result.exit_code == 2, result.output
    (line,) = result.stderr.strip().splitlines()
    assert line.startswith("error: ") and expected in line, line
    assert not out.exists()  # checked before anything is created


def test_without_ray_the_ray_executor_says_how_to_install_it(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    real_import = builtins.__import__

    def no_ray(name, *args, **kwargs):
        if name == "ray" or name.startswith("ray."):
            raise ModuleNotFoundError("No module named 'ray'")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_ray)
    out = tmp_path / "out"
    result = CliRunner().invoke(
        app, ["campaign", "--out", str(out), "--dry-run", "--smoke", "--executor", "ray"]
    )
    assert result.exit_code == 2, result.output
    (line,) = result.stderr.strip().splitlines()
    assert line == (
        "error: executor ray: Ray is not installed; install it with pip install 'affordance[ray]'"
    )
    assert not out.exists()  # checked before anything is created


def test_a_cluster_address_nobody_answers_at_is_one_line_not_a_hang(tmp_path: Path) -> None:
    pytest.importorskip("ray")
    out = tmp_path / "out"
    result = CliRunner().invoke(app, [
        "campaign", "--out", str(out), "--dry-run", "--smoke", "--executor", "ray",
        "--address", "127.0.0.1:1",
    ])  # fmt: skip
    assert result.exit_code == 2, result.output
    (line,) = result.stderr.strip().splitlines()
    assert line.startswith("error: executor ray: cannot join 127.0.0.1:1: nothing answers"), line
    assert not list((out / "episodes").glob("*.json"))


def test_affordance_run_passes_the_executor_to_the_campaign(tmp_path: Path) -> None:
    from affordance.pipeline.run import RunConfig, run_pipeline

    seen = {}

    class Stop(Exception):
        pass

    def campaign_fn(config, out_dir, **kwargs):
        seen.update(kwargs)
        raise Stop

    run = RunConfig(out_dir=tmp_path, dry_run=True, smoke=True, progress=False,
                    executor="ray", address="10.0.0.1:6379")  # fmt: skip
    with pytest.raises(Stop):
        run_pipeline(run, campaign_fn=campaign_fn)
    assert (seen["executor"], seen["address"]) == ("ray", "10.0.0.1:6379")
    seen.clear()
    with pytest.raises(Stop):  # not given: the campaign_fn's own defaults (the config's)
        run_pipeline(dc.replace(run, executor=None, address=None), campaign_fn=campaign_fn)
    assert "executor" not in seen and "address" not in seen
