"""Campaigns on a Ray cluster (issue 18): the same dataset as the local pool, across two
nodes, after a node dies mid-episode, and after a ``kill -9`` of the campaign process.

The cluster is real: a head and a second node started by ``ray start --block`` on this
machine (:class:`~affordance.campaign.ray_cluster.LocalRayCluster`, short temporary folders
under /tmp, no dashboard, no usage statistics, no token file), stopped by process id at the
end whatever happens, and checked to leave no process behind.  The episodes are the dry-run
episode (real slip extraction on ground-truth signals) made to last 0.5 s, so that a node or
the campaign can be killed mid-campaign; one drake test runs real simulated episodes.  The
node-kill test comes last: it leaves the cluster with one node.
"""

from __future__ import annotations

import dataclasses as dc
import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import numpy as np
import pytest

# The test clusters are loopback-only and run without token authentication, whatever
# ~/.ray/auth_token holds (Ray >= 2.61 fixes a client's mode when ray is imported).
os.environ.setdefault("RAY_AUTH_MODE", "disabled")
ray = pytest.importorskip("ray")

from typer.testing import CliRunner  # noqa: E402

from affordance.campaign import (  # noqa: E402
    ExecutorConfig,
    WorkerStartError,
    paper_campaign,
    plan_campaign,
    ray_executor,
    run_campaign,
)
from affordance.campaign.ray_cluster import LocalRayCluster  # noqa: E402
from affordance.campaign.ray_executor import RayExecutor  # noqa: E402
from affordance.campaign.synthetic import SyntheticOptions, synthetic_episode  # noqa: E402
from affordance.cli import app  # noqa: E402
from affordance.dataset import load  # noqa: E402

pytestmark = pytest.mark.slow  # a two-node cluster takes ~10 s to start

REPO = Path(__file__).resolve().parents[1]
SMOKE = paper_campaign(smoke=True)  # 8 episodes
OPTS = SyntheticOptions(min_wall_time_s=0.5)
# The head declares a node dead after ~4 missed 1 s health checks (Ray's default: ~15 s).
FAST_NODE_DEATH = {
    "RAY_health_check_initial_delay_ms": "1000",
    "RAY_health_check_period_ms": "1000",
    "RAY_health_check_timeout_ms": "1000",
    "RAY_health_check_failure_threshold": "4",
}


def _sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _episodes(path: Path) -> list:
    return json.loads((path / "manifest.json").read_bytes())["episodes"]


def _rows(path: Path) -> list[str]:
    return sorted(p.stem for p in (path / "episodes").glob("*.json") if not p.name.startswith("."))


# ------------------------------------------------------------------ episode functions
# Pickled by value to the Ray workers (the tests folder is not installed there).
@dc.dataclass(frozen=True)
class MarkedOptions:
    """Options of :func:`marked_episode`: where to leave marks, how long an episode lasts."""

    marks: str
    min_wall_time_s: float = 0.5


def marked_episode(spec, *, options: MarkedOptions):
    """The dry-run episode, leaving ``<episode>.<node id>.<pid>`` in ``options.marks`` first."""
    node = ray.get_runtime_context().get_node_id()
    Path(options.marks, f"{spec.episode_id}.{node}.{os.getpid()}").touch()
    return synthetic_episode(
        spec, options=SyntheticOptions(min_wall_time_s=options.min_wall_time_s)
    )


def raising_episode(spec, *, options=None):
    """The dry-run episode, except that sliding-001 raises and pushing-000 kills its process."""
    if spec.episode_id == "sliding-001":
        raise RuntimeError(f"simulated divergence at x = {spec.pose_x_m:.3f} m")
    if spec.episode_id == "pushing-000":
        os._exit(3)  # a crash in native code: the worker dies, no exception
    return synthetic_episode(spec, options=options)


# ------------------------------------------------------------------ fixtures
@pytest.fixture(scope="module")
def cluster():
    """A head (1 CPU) and a second node (1 CPU) on this machine, stopped whatever happens."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("RAY_AUTH_MODE", "disabled")  # loopback test cluster: no ~/.ray token file
        mp.setenv("RAY_USAGE_STATS_ENABLED", "0")
        mp.delenv("RAY_ADDRESS", raising=False)
        ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])
        c = LocalRayCluster((1, 1), env=FAST_NODE_DEATH)
        try:
            c.start()
            yield c
        finally:
            ray.cloudpickle.unregister_pickle_by_value(sys.modules[__name__])
            if ray.is_initialized():
                ray.shutdown()
            c.stop()
            assert c.alive_pids() == [], "Ray processes outlived the test cluster"


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> Path:
    """The smoke dry run (0.5 s episodes) with the local pool."""
    out = tmp_path_factory.mktemp("ray") / "local"
    result = run_campaign(SMOKE, out, workers=2, progress=False, episode_fn=synthetic_episode,
                          options=OPTS)  # fmt: skip
    assert (result.n_completed, result.n_failed, result.executor) == (8, 0, "local")
    return out


# ------------------------------------------------------------------ same dataset
def test_a_campaign_across_two_nodes_gives_the_local_dataset(
    cluster: LocalRayCluster, reference: Path, tmp_path: Path
) -> None:
    out = tmp_path / "ray"
    with RayExecutor(synthetic_episode, OPTS, address=cluster.address) as ex:
        assert (ex.describe(), ex.slots) == ("ray: 2 CPUs on 2 node(s)", 2)
        result = run_campaign(SMOKE, out, progress=False, executor=ex)
        # a second batch over the same connection, as an adaptive campaign's next round
        specs = plan_campaign(SMOKE)[1][:2]
        again = dict(ex.map_unordered(specs))
    assert (result.executor, result.workers, result.n_completed, result.n_failed) == (
        "ray", 2, 8, 0,
    )  # fmt: skip
    assert len(ex.node_counts) == 2 and sum(ex.node_counts.values()) == 10, ex.node_counts
    assert _sha(out / "events.parquet") == _sha(reference / "events.parquet")
    assert (out / "manifest.json").read_bytes() == (reference / "manifest.json").read_bytes()
    records = {r.episode_id: r for r in load(out).events}
    for spec, res in again.items():
        assert res[0] == "ok" and res[1] == records[spec.episode_id]
        assert np.array_equal(res[2].to_numpy(), load(out).signals(spec.episode_id).to_numpy())


def test_the_cli_runs_a_campaign_on_the_cluster(
    cluster: LocalRayCluster, reference: Path, tmp_path: Path
) -> None:
    out = tmp_path / "cli"
    result = CliRunner().invoke(app, [
        "campaign", "--out", str(out), "--design", "paper", "--smoke", "--dry-run",
        "--no-progress", "--json", "--executor", "ray", "--address", cluster.address,
    ])  # fmt: skip
    assert result.exit_code == 0, result.output
    summary = json.loads(result.stdout)
    assert (summary["executor"], summary["n_completed"], summary["workers"]) == ("ray", 8, 2)
    assert _sha(out / "events.parquet") == _sha(reference / "events.parquet")


# ------------------------------------------------------------------ failures
def test_a_raising_or_crashing_episode_is_recorded_as_failed(
    cluster: LocalRayCluster, reference: Path, tmp_path: Path
) -> None:
    out = tmp_path / "failing"
    result = run_campaign(
        SMOKE, out, progress=False, episode_fn=raising_episode, options=OPTS,
        executor=ExecutorConfig("ray", cluster.address, max_retries=1),
    )  # fmt: skip
    reasons = dict(result.failures)
    assert sorted(reasons) == ["pushing-000", "sliding-001"] and result.n_completed == 6
    assert reasons["sliding-001"] == "RuntimeError: simulated divergence at x = 0.120 m"
    assert reasons["pushing-000"].startswith("worker process died while running this episode")
    assert "WorkerCrashedError on each of 2 tries" in reasons["pushing-000"]
    events = load(out).to_pandas().set_index("episode_id")
    ref = load(reference).to_pandas().set_index("episode_id")
    ok = [i for i in ref.index if i not in reasons]
    assert events.loc[ok].equals(ref.loc[ok])  # the other episodes are untouched


def test_workers_that_cannot_import_the_episode_function_stop_before_anything_runs(
    cluster: LocalRayCluster, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    (tmp_path / "mods").mkdir()
    (tmp_path / "mods" / "my_local_episodes.py").write_text(
        "from affordance.campaign.synthetic import synthetic_episode\n\n"
        "def my_episode(spec, *, options=None):\n"
        "    return synthetic_episode(spec)\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path / "mods"))
    import my_local_episodes

    out = tmp_path / "out"
    with pytest.raises(WorkerStartError, match=r"cannot load the episode function .*"
                       r"ModuleNotFoundError.*'my_local_episodes' installed"):  # fmt: skip
        run_campaign(SMOKE, out, progress=False, episode_fn=my_local_episodes.my_episode,
                     executor="ray", address=cluster.address)  # fmt: skip
    assert _rows(out) == []


def test_workers_with_other_software_versions_stop_the_campaign(
    cluster: LocalRayCluster, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Identical datasets need identical code: the driver pretends to be another version."""
    mine = ray_executor._identity()
    monkeypatch.setattr(ray_executor, "_IDENTITY", {**mine, "drake": "0.0.1"})
    with pytest.raises(WorkerStartError, match=r"other software .*drake '.*' there, '0.0.1' here"):
        run_campaign(SMOKE, tmp_path / "out", progress=False, episode_fn=synthetic_episode,
                     executor="ray", address=cluster.address)  # fmt: skip
    assert _rows(tmp_path / "out") == []


def test_without_an_address_a_private_ray_starts_and_stops_with_the_executor(
    reference: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import tempfile

    from affordance.campaign.ray_cluster import _pids_of

    monkeypatch.setenv("RAY_AUTH_MODE", "disabled")
    monkeypatch.delenv("RAY_ADDRESS", raising=False)
    temp = Path(tempfile.mkdtemp(prefix="ray_", dir="/tmp"))  # short: socket paths
    try:
        with RayExecutor(synthetic_episode, OPTS, workers=2,
                         init_kwargs={"_temp_dir": str(temp)}) as ex:  # fmt: skip
            assert ex.describe() == "ray: 2 CPUs on 1 node(s), at most 2 at once"
            result = run_campaign(SMOKE, tmp_path / "private", progress=False, executor=ex)
            assert _pids_of(temp)  # its raylet, GCS, workers
        assert not ray.is_initialized()
        deadline = time.monotonic() + 10
        while _pids_of(temp):
            assert time.monotonic() < deadline, "the private Ray outlived its executor"
            time.sleep(0.1)
    finally:
        for pid in _pids_of(temp):
            os.kill(pid, signal.SIGKILL)
        shutil.rmtree(temp, ignore_errors=True)
    assert result.n_completed == 8
    assert _sha(tmp_path / "private" / "events.parquet") == _sha(reference / "events.parquet")


# ------------------------------------------------------------------ resume
def test_a_killed_campaign_process_resumes_to_the_same_dataset(
    cluster: LocalRayCluster, reference: Path, tmp_path: Path
) -> None:
    out = tmp_path / "killed"
    script = textwrap.dedent(
        f"""
        from affordance.campaign import paper_campaign, run_campaign
        from affordance.campaign.synthetic import SyntheticOptions, synthetic_episode
        run_campaign(paper_campaign(smoke=True), {str(out)!r}, progress=False,
                     episode_fn=synthetic_episode, options=SyntheticOptions(min_wall_time_s=0.5),
                     executor="ray", address={cluster.address!r})
        """
    )
    proc = subprocess.Popen([sys.executable, "-c", script], cwd=REPO,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # fmt: skip
    deadline = time.monotonic() + 120
    try:
        while len(_rows(out)) < 3:
            assert proc.poll() is None, "the campaign ended before it could be killed"
            assert time.monotonic() < deadline
            time.sleep(0.02)
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait(30)
    committed = len(_rows(out))
    assert 3 <= committed < 8 and not (out / "manifest.json").exists()
    result = run_campaign(SMOKE, out, progress=False, episode_fn=synthetic_episode, options=OPTS,
                          executor="ray", address=cluster.address)  # fmt: skip
    assert result.n_skipped == committed and result.n_run == 8 - committed
    assert _sha(out / "events.parquet") == _sha(reference / "events.parquet")
    assert (out / "manifest.json").read_bytes() == (reference / "manifest.json").read_bytes()


@pytest.mark.drake
def test_real_simulated_episodes_over_ray_match_this_process(
    cluster: LocalRayCluster, tmp_path: Path
) -> None:
    """Two Drake episodes, each worker building its own diagram: the record and signals of
    the one rerun here are identical (deterministic across processes and nodes)."""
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
    result = run_campaign(config, tmp_path / "real", progress=False, executor="ray",
                          address=cluster.address)  # fmt: skip
    assert (result.n_completed, result.n_failed) == (2, 0), result.failures
    data = load(tmp_path / "real")
    here = run_episode(next(s for s in plan_campaign(config)[1] if s.procedure == "sliding"))
    assert here.record == {r.episode_id: r for r in data.events}["sliding-000"]
    signals = data.signals("sliding-000")
    assert signals.columns.tolist() == here.signals.columns.tolist()
    assert np.array_equal(signals.to_numpy(), here.signals.to_numpy(), equal_nan=True)


def test_an_adaptive_campaign_spreads_each_round_over_the_cluster(
    cluster: LocalRayCluster, tmp_path: Path
) -> None:
    """Each round's batch runs on both nodes; the dataset is the local pool's.

    The episodes last 0.2 s each: instant ones could all finish on the first node before the
    second one's worker has started."""
    from affordance.pipeline.adaptive import run_adaptive_campaign
    from affordance.pipeline.fit import FitConfig

    cfg = dc.replace(named_adaptive(), object="strip_box")
    fit, opts = FitConfig(backend="sklearn"), SyntheticOptions(min_wall_time_s=0.2)
    local = run_adaptive_campaign(cfg, tmp_path / "local", fit=fit, workers=2, progress=False,
                                  episode_fn=synthetic_episode, options=opts)  # fmt: skip
    with RayExecutor(synthetic_episode, opts, address=cluster.address) as ex:
        remote = run_adaptive_campaign(cfg, tmp_path / "ray", fit=fit, progress=False,
                                       executor=ex)  # fmt: skip
        assert len(ex.node_counts) == 2, ex.node_counts
    assert len(remote.rounds) == len(local.rounds) >= 2
    ran = remote.campaign
    assert (ran.executor, ran.workers, ran.n_run) == ("ray", 2, local.campaign.n_run)
    assert ran.n_run == ran.n_completed + ran.n_failed == local.n_training + 2
    assert _sha(tmp_path / "ray" / "events.parquet") == _sha(tmp_path / "local" / "events.parquet")


# ------------------------------------------------------------------ node failure (last)
def test_a_node_killed_mid_episode_costs_only_that_episode_s_retry(
    cluster: LocalRayCluster, reference: Path, tmp_path: Path
) -> None:
    """The second node's raylet is SIGKILLed while it runs an episode: Ray reruns that
    episode on the head, nothing is lost or committed twice, the dataset is the same."""
    out, marks = tmp_path / "node", tmp_path / "marks"
    marks.mkdir()
    options = MarkedOptions(str(marks), min_wall_time_s=1.0)
    killed: dict = {}

    def kill_the_second_node_mid_episode() -> None:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and "episode" not in killed:
            if ray.is_initialized():
                head = ray.get_runtime_context().get_node_id()  # the driver's node
                for mark in sorted(marks.iterdir()):
                    eid, node, _ = mark.name.split(".")
                    if node != head and eid not in _rows(out):  # running on node 2 now
                        killed.update(episode=eid, raylet=cluster.kill_node(1))
                        return
            time.sleep(0.02)

    killer = threading.Thread(target=kill_the_second_node_mid_episode, daemon=True)
    killer.start()
    result = run_campaign(SMOKE, out, progress=False, episode_fn=marked_episode,
                          options=options, executor="ray", address=cluster.address)  # fmt: skip
    killer.join(10)
    assert "episode" in killed, "no episode ran on the second node"
    assert (result.n_completed, result.n_failed, result.n_run) == (8, 0, 8)
    runs = [m for m in marks.iterdir() if m.name.startswith(killed["episode"] + ".")]
    assert len(runs) >= 2  # the killed try and its retry
    assert _rows(out) == _rows(reference)  # each episode committed once
    assert _sha(out / "events.parquet") == _sha(reference / "events.parquet")
    assert _episodes(out) == _episodes(reference)  # the same signal files, byte for byte


def named_adaptive():
    """The adaptive smoke campaign (12 training episodes, 2 test pushes)."""
    from affordance.campaign import default_campaign

    return default_campaign(smoke=True)
