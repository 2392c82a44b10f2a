"""Wall time of the paper campaign ([Vina]'s fixed design: the same episodes every run)
with 1 and 2 workers, and the speed-up (issue 4: goal <= 5 min on the 2-core machine,
speed-up >= 1.8x), measured in one run; with ``--ray``, the local pool against Ray clusters
on this machine (issue 18).

Run: ``.venv/bin/python benchmarks/bench_campaign.py`` (real simulated episodes, several
minutes), ``--smoke`` (2 episodes per procedure), ``--dry-run`` (synthetic episodes: the
runner's own overhead), ``--repeats N`` (runs alternate 1, 2, 1, 2, ... workers; medians
reported), ``--json FILE``.  ``idle_estimate_s`` (an estimate, not a measurement):
the episodes' CPU seconds over the workers plus the campaign process's CPU seconds and the
pool start-up, i.e. the wall time an otherwise idle machine would give.  Also prints how
long a pool of 2 workers takes to become ready with each start method (forkserver, used by
the runner, and spawn).

Every run writes a fresh dataset; the event tables of all runs must be byte-identical (the
campaign is deterministic whatever the worker count), which the script checks.  The load
average before and after each run is printed: other jobs on the cores lower the speed-up.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import statistics
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")


def _pool_ready_s(method: str, episode_fn) -> float:
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    from affordance.campaign._workers import PRELOAD, ping, worker_init

    ctx = mp.get_context(method)
    if method == "forkserver":
        ctx.set_forkserver_preload(list(PRELOAD))
    t = time.perf_counter()
    with ProcessPoolExecutor(2, mp_context=ctx, initializer=worker_init) as pool:
        for f in [pool.submit(ping, episode_fn) for _ in range(2)]:
            f.result()
        return time.perf_counter() - t


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--smoke", action="store_true", help="2 episodes per procedure")
    parser.add_argument("--dry-run", action="store_true", help="synthetic episodes")
    parser.add_argument("--repeats", type=int, default=1, help="runs per worker count")
    parser.add_argument("--workers", default="1,2", help="worker counts, e.g. 1,2")
    parser.add_argument("--json", type=Path, default=None, help="write the results here")
    parser.add_argument("--ray", action="store_true", help="local pool vs Ray clusters")
    parser.add_argument("--overhead-tasks", type=int, default=100, help="--ray: tasks timed")
    parser.add_argument("--no-doc", action="store_true", help="--ray: leave docs/ alone")
    args = parser.parse_args()
    if args.ray:
        ray_main(args)
        return

    from affordance.campaign import paper_campaign, run_campaign

    if args.dry_run:
        from affordance.campaign.synthetic import synthetic_episode as episode_fn
    else:
        from affordance.procedures import run_episode as episode_fn
    config = paper_campaign(smoke=args.smoke)
    counts = [int(w) for w in args.workers.split(",")]
    startup = {
        "spawn": _pool_ready_s("spawn", episode_fn),
        "forkserver_first": _pool_ready_s("forkserver", episode_fn),  # starts the server
        "forkserver": _pool_ready_s("forkserver", episode_fn),
    }
    print("pool of 2 workers ready (s):", {k: round(v, 2) for k, v in startup.items()})
    runs, digests = [], set()
    with tempfile.TemporaryDirectory() as tmp:
        for rep in range(args.repeats):
            for w in counts:
                out = Path(tmp) / f"w{w}-r{rep}"
                load0 = os.getloadavg()[0]
                cpu0 = time.process_time()
                result = run_campaign(config, out, workers=w, progress=False, episode_fn=episode_fn)
                parent_cpu = time.process_time() - cpu0
                digests.add(hashlib.sha256((out / "events.parquet").read_bytes()).hexdigest())
                row = {"workers": w, "repeat": rep, "wall_time_s": result.wall_time_s,
                       "episode_wall_time_s": result.episode_wall_time_s,
                       "episode_cpu_time_s": result.episode_cpu_time_s,
                       "campaign_process_cpu_s": parent_cpu,
                       "n_total": result.n_total, "n_failed": result.n_failed,
                       "load_before": load0, "load_after": os.getloadavg()[0]}  # fmt: skip
                runs.append(row)
                if rep == 0 and w == counts[0]:
                    for eid, why in result.failures:
                        print(f"  failed {eid}: {why[:110]}")
                print(f"workers={w} repeat={rep}: {result.wall_time_s:7.1f} s for "
                      f"{result.n_total} episodes ({result.n_failed} failed), sum of episode "
                      f"times {result.episode_wall_time_s:.1f} s (CPU "
                      f"{result.episode_cpu_time_s:.1f} s), campaign process CPU "
                      f"{parent_cpu:.1f} s, load {load0:.1f} -> "
                      f"{row['load_after']:.1f}", flush=True)  # fmt: skip
    med = {w: statistics.median(r["wall_time_s"] for r in runs if r["workers"] == w)
           for w in counts}  # fmt: skip
    summary = {"episodes": runs[0]["n_total"], "median_wall_time_s": med,
               "identical_event_tables": len(digests) == 1, "pool_ready_s": startup,
               "cpu_count": os.cpu_count(), "runs": runs}  # fmt: skip
    if 1 in med and 2 in med:
        summary["speedup_2_over_1"] = med[1] / med[2]
    # What an idle machine would allow: the episodes' CPU work split over the workers plus
    # the campaign process's own (serial) CPU time and the pool start-up (an estimate).
    one = [r for r in runs if r["workers"] == 1]
    if one:
        work = statistics.median(r["episode_cpu_time_s"] for r in one)
        serial = statistics.median(r["campaign_process_cpu_s"] for r in one)
        summary["idle_estimate_s"] = {
            str(w): work / w + serial + startup["forkserver"] for w in counts
        }
    print(json.dumps({k: v for k, v in summary.items() if k != "runs"}, indent=2))
    if len(digests) != 1:
        raise SystemExit("event tables differ between runs: the campaign is not deterministic")
    if args.json:
        args.json.write_text(json.dumps(summary, indent=2))


# ------------------------------------------------------------------ --ray (issue 18)
RAY_CONFIGS = {  # name: None (local pool of 2 workers) or the CPUs of each Ray node
    "local pool, 2 workers": None,
    "ray, 1 node x 2 CPUs": (2,),
    "ray, 2 nodes x 1 CPU": (1, 1),
    "ray, 1 node x 1 CPU": (1,),
}
DOC = Path(__file__).resolve().parents[1] / "docs" / "CLUSTER.md"
MARK_BEGIN, MARK_END = "<!-- bench_campaign --ray: begin -->", "<!-- bench_campaign --ray: end -->"


def _noop() -> int:
    return 0


def _ray_run(name: str, config, episode_fn, out: Path) -> dict:
    """One campaign of configuration ``name`` into ``out`` (a fresh cluster for Ray)."""
    from affordance.campaign import run_campaign
    from affordance.campaign.ray_cluster import LocalRayCluster

    nodes = RAY_CONFIGS[name]
    load0, cluster_s = os.getloadavg()[0], 0.0
    if nodes is None:
        cpu0 = time.process_time()
        result = run_campaign(config, out, workers=2, progress=False, episode_fn=episode_fn)
    else:
        t = time.perf_counter()
        with LocalRayCluster(nodes) as cluster:
            cluster_s = time.perf_counter() - t
            cpu0 = time.process_time()
            result = run_campaign(config, out, progress=False, episode_fn=episode_fn,
                                  executor="ray", address=cluster.address)  # fmt: skip
    driver_cpu = time.process_time() - cpu0
    row = {"config": name, "wall_time_s": result.wall_time_s, "cluster_start_s": cluster_s,
           "episode_wall_time_s": result.episode_wall_time_s, "n_total": result.n_total,
           "n_failed": result.n_failed, "slots": result.workers, "load_before": load0,
           "campaign_process_cpu_s": driver_cpu,
           "load_after": os.getloadavg()[0],
           "sha256": hashlib.sha256((out / "events.parquet").read_bytes()).hexdigest()}  # fmt: skip
    print(f"{name:24s} {result.wall_time_s:7.1f} s for {result.n_total} episodes "
          f"({result.n_failed} failed; cluster start {cluster_s:.1f} s), load "
          f"{load0:.1f} -> {row['load_after']:.1f}", flush=True)  # fmt: skip
    return row


def _result_bytes(dataset: Path) -> list[int]:
    """Pickled size (protocol 5) of each episode's result, as a Ray task returns it."""
    import pickle

    from affordance.campaign.ray_executor import _identity
    from affordance.dataset import load

    data = load(dataset)
    out = []
    for record in data.events:
        signals = data.signals(record.episode_id) if record.status == "completed" else None
        result = (_identity(), ("node", "host"), ("ok", record, signals, 0.0, 0.0))
        out.append(len(pickle.dumps(result, protocol=5)))
    return out


def _ray_overhead(n: int) -> dict:
    """Per-task cost of Ray on a fresh 1-CPU node: no-op and dry-run round trips."""
    import ray

    from affordance.campaign import paper_campaign, plan_campaign
    from affordance.campaign.ray_cluster import LocalRayCluster
    from affordance.campaign.ray_executor import RayExecutor
    from affordance.campaign.synthetic import synthetic_episode

    specs = plan_campaign(paper_campaign(smoke=True))[1]
    with (
        LocalRayCluster((1,)) as cluster,
        RayExecutor(synthetic_episode, address=cluster.address) as ex,
    ):
        noop = ray.remote(num_cpus=1)(_noop)
        ray.get([noop.remote() for _ in range(5)])  # warm: the worker is up
        noop_s, episode_s, extra_s = [], [], []
        for _ in range(n):
            t = time.perf_counter()
            ray.get(noop.remote())
            noop_s.append(time.perf_counter() - t)
        for i in range(n):
            spec = specs[i % len(specs)]
            t = time.perf_counter()
            _, _, result = ray.get(ex._task.remote(synthetic_episode, spec, None))
            total = time.perf_counter() - t
            episode_s.append(total)
            extra_s.append(total - result[3])  # minus the episode's own time in the worker
    med = statistics.median
    return {"tasks": n, "noop_round_trip_ms": 1e3 * med(noop_s),
            "dry_run_round_trip_ms": 1e3 * med(episode_s),
            "dry_run_overhead_ms": 1e3 * med(extra_s)}  # fmt: skip


def _git_commit() -> str:
    import subprocess

    try:
        done = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                              text=True, cwd=DOC.parent, check=True)  # fmt: skip
        status = ["git", "status", "--porcelain", "--untracked-files=no"]
        dirty = subprocess.run(status, capture_output=True, text=True, cwd=DOC.parent).stdout
        return done.stdout.strip() + (" (with uncommitted changes)" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def _ray_table(summary: dict, command: str) -> str:
    med = summary["median_wall_time_s"]
    lines = [
        f"Measured by `{command}` at commit {_git_commit()}, {summary['episodes']} episodes "
        f"({summary['campaign']}), {summary['repeats']} repeat(s), medians, "
        f"{summary['cpu_count']} cores, load average {summary['load']:.1f} at the start.",
        "",
        "| configuration | campaign wall time (s) | vs local pool | campaign process CPU "
        "per episode (ms) | cluster start (s) | load average before -> after each run |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    base = med["local pool, 2 workers"]
    for name in RAY_CONFIGS:
        start = summary["median_cluster_start_s"][name]
        cpu = 1e3 * summary["median_campaign_process_cpu_s"][name] / summary["episodes"]
        loads = ", ".join(f"{r['load_before']:.1f} -> {r['load_after']:.1f}"
                          for r in summary["runs"] if r["config"] == name)  # fmt: skip
        start = f"{start:.1f}" if RAY_CONFIGS[name] else "-"
        lines.append(f"| {name} | {med[name]:.1f} | {med[name] / base:.3f}x | {cpu:.0f} | "
                     f"{start} | {loads} |")  # fmt: skip
    o, b = summary["overhead"], summary["result_bytes"]
    lines += [
        "",
        f"- Ray / local pool (2 CPUs each): {summary['ray_over_local']:.3f} (goal <= 1.10).",
        f"- Two 1-CPU nodes vs one: {summary['two_nodes_speedup']:.2f}x (goal >= 1.8x).",
        f"- Ray per task ({o['tasks']} tasks, 1-CPU node): no-op round trip "
        f"{o['noop_round_trip_ms']:.1f} ms; a dry-run episode's round trip minus its time in "
        f"the worker (scheduling, arguments, result transfer) {o['dry_run_overhead_ms']:.1f} ms.",
        f"- Bytes moved per episode (its result: record + 650 Hz signals): median "
        f"{b['median'] / 1e3:.0f} kB (min {b['min'] / 1e3:.0f}, max {b['max'] / 1e3:.0f} kB).",
        f"- Event tables identical across all runs: {summary['identical_event_tables']}.",
    ]
    return "\n".join(lines)


def _write_doc(table: str) -> None:
    text = DOC.read_text()
    head, rest = text.split(MARK_BEGIN, 1)
    _, tail = rest.split(MARK_END, 1)
    from affordance.dataset._io import atomic_write

    atomic_write(DOC, (head + MARK_BEGIN + "\n" + table + "\n" + MARK_END + tail).encode())


def ray_main(args) -> None:
    """``--ray``: the side-by-side comparison of the module docstring."""
    import shlex
    import sys

    os.environ.setdefault("RAY_AUTH_MODE", "disabled")  # loopback clusters: no token file
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    from affordance.campaign import paper_campaign

    if args.dry_run:
        from affordance.campaign.synthetic import synthetic_episode as episode_fn
    else:
        from affordance.procedures import run_episode as episode_fn
    config = paper_campaign(smoke=args.smoke)
    load = os.getloadavg()[0]
    runs = []
    with tempfile.TemporaryDirectory() as tmp:
        for rep in range(args.repeats):
            for i, name in enumerate(RAY_CONFIGS):
                runs.append(_ray_run(name, config, episode_fn, Path(tmp) / f"c{i}-r{rep}"))
        sizes = _result_bytes(Path(tmp) / "c0-r0")
    overhead = _ray_overhead(args.overhead_tasks)
    med = {n: statistics.median(r["wall_time_s"] for r in runs if r["config"] == n)
           for n in RAY_CONFIGS}  # fmt: skip
    starts = {n: statistics.median(r["cluster_start_s"] for r in runs if r["config"] == n)
              for n in RAY_CONFIGS}  # fmt: skip
    driver = {n: statistics.median(r["campaign_process_cpu_s"] for r in runs if r["config"] == n)
              for n in RAY_CONFIGS}  # fmt: skip
    summary = {
        "episodes": runs[0]["n_total"], "repeats": args.repeats, "cpu_count": os.cpu_count(),
        "campaign": ("smoke " if args.smoke else "") + "paper design ([Vina], fixed episodes), "
        + ("synthetic dry-run" if args.dry_run else "simulated Drake") + " episodes",
        "load": load, "median_wall_time_s": med, "median_cluster_start_s": starts,
        "median_campaign_process_cpu_s": driver,
        "ray_over_local": med["ray, 1 node x 2 CPUs"] / med["local pool, 2 workers"],
        "two_nodes_speedup": med["ray, 1 node x 1 CPU"] / med["ray, 2 nodes x 1 CPU"],
        "overhead": overhead,
        "result_bytes": {"median": statistics.median(sizes), "min": min(sizes),
                         "max": max(sizes)},
        "identical_event_tables": len({r["sha256"] for r in runs}) == 1, "runs": runs,
    }  # fmt: skip
    print(json.dumps({k: v for k, v in summary.items() if k != "runs"}, indent=2))
    command = "python benchmarks/bench_campaign.py " + shlex.join(sys.argv[1:])
    table = _ray_table(summary, command)
    print(table)
    if not args.no_doc:
        _write_doc(table)
    if args.json:
        args.json.write_text(json.dumps(summary, indent=2))
    if not summary["identical_event_tables"]:
        raise SystemExit("event tables differ between runs: the campaign is not deterministic")


if __name__ == "__main__":
    main()
