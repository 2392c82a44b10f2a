"""Wall time of the default campaign with 1 and 2 workers, and the speed-up (issue 4:
goal <= 5 min on the 2-core machine, speed-up >= 1.8x), measured in one run.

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
    args = parser.parse_args()

    from affordance.campaign import default_campaign, run_campaign

    if args.dry_run:
        from affordance.campaign.synthetic import synthetic_episode as episode_fn
    else:
        from affordance.procedures import run_episode as episode_fn
    config = default_campaign(smoke=args.smoke)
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


if __name__ == "__main__":
    main()
