"""Is the band calibrated, or only lucky?  The default run on one object with several seeds.

The issue's coverage goal (the world's limit inside the latent 2-sigma band at 95-99.5 % of a
dense pose grid) is scored per campaign.  On an object whose slip limit barely varies along
``x_O`` the band's error is one number for the whole grid (the systematic floor is common
to every pose and the GP's error is smooth), so one campaign's coverage is nearly all or
nothing: a calibrated band reads 100 % on about 95 % of the campaigns and far less on the
rest; an upper goal of 99.5 % would fail it nearly always.  What calibration promises is the
average over campaigns, and an RMS standardized error near 1.  This study runs the default
``affordance run`` (:func:`affordance.pipeline.run.run_pipeline`) with ``--seeds`` campaign
seeds per object and tabulates each campaign and, per object, the mean coverage over the
seeds, the share of campaigns at 100 % and the RMS of the campaigns' RMS z.

Run (about 2 min per campaign on 2 cores; writes ``docs/experiments/coverage_seeds.md``)::

    .venv/bin/python benchmarks/study_coverage_seeds.py [--objects uniform_box] [--seeds 0 1 2 3 4]
"""

from __future__ import annotations

import argparse
import shlex
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from bench_object_suite import _config, _row

from affordance._doctable import commit
from affordance.pipeline.fit import FitConfig
from affordance.pipeline.run import RunConfig, run_pipeline

OUT = Path(__file__).resolve().parents[1] / "docs" / "experiments" / "coverage_seeds.md"


def run(obj: str, seed: int, workers: int, folder: Path) -> dict:
    """One default campaign and fit of ``obj`` under campaign seed ``seed``: its suite row."""
    t0 = time.perf_counter()
    res = run_pipeline(RunConfig(out_dir=folder / f"{obj}_seed{seed}", seed=seed, workers=workers,
                                 config_path=_config(obj, "adaptive", folder), progress=False,
                                 fit=FitConfig()))  # fmt: skip
    return {**_row(obj, res.summary, time.perf_counter() - t0), "seed": seed}


def aggregate(rows: list[dict]) -> dict:
    """Per object over its seeds: mean coverage, the share at 100 %, RMS of the RMS z."""
    out = {"object": rows[0]["object"], "seed": f"{len(rows)} seeds"}
    for key in ("f_slip", "tau_slip"):
        cov = np.array([r[f"{key}_coverage"] for r in rows], float)
        z = np.array([r[f"{key}_rms_z"] for r in rows], float)
        out[f"{key}_coverage"] = float(np.mean(cov))
        out[f"{key}_full"] = float(np.mean(cov >= 1.0))
        out[f"{key}_rms_z"] = float(np.sqrt(np.mean(z**2)))
    out["training_episodes"] = float(np.mean([r["training_episodes"] for r in rows]))
    return out


def write_table(rows: list[dict], aggs: list[dict], command: str) -> None:
    pct = lambda v: f"{100.0 * v:.1f} %"  # noqa: E731
    lines = [
        "# Coverage over campaign seeds",
        "",
        f"Written by `{command}` at commit `{commit()}` (module doc of "
        "`benchmarks/study_coverage_seeds.py`).  Each row: one default `affordance run` "
        "(adaptive campaign, shipped fit) scored on the simulated world's limits over a "
        "201-pose grid; `cov`: the share inside the latent 2-sigma band; `rms z`: RMS of "
        "(truth - mean) / sd.  Per object: the mean over the seeds, the share of campaigns "
        "at 100 % (`at 100 %`) and the RMS of the campaigns' rms z (1 for a calibrated band).",
        "",
        "| object | seed | training | f cov | f rms z | tau cov | tau rms z | f at 100 % "
        "| tau at 100 % |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in [*rows, *aggs]:
        agg = "f_slip_full" in r
        lines.append(
            f"| {r['object']} | {r['seed']} | {r['training_episodes']:g} | "
            f"{pct(r['f_slip_coverage'])} | {r['f_slip_rms_z']:.2f} | "
            f"{pct(r['tau_slip_coverage'])} | {r['tau_slip_rms_z']:.2f} | "
            f"{pct(r['f_slip_full']) if agg else ''} | {pct(r['tau_slip_full']) if agg else ''} |"
        )
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text("\n".join(lines) + "\n")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--objects", nargs="+", default=["uniform_box"])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--keep", type=Path, default=None, help="keep the reports in this folder")
    args = ap.parse_args(argv)
    command = "python benchmarks/study_coverage_seeds.py " + shlex.join(
        sys.argv[1:] if argv is None else argv)  # fmt: skip
    rows, aggs = [], []
    with tempfile.TemporaryDirectory() as tmp:
        folder = args.keep or Path(tmp)
        folder.mkdir(parents=True, exist_ok=True)
        for obj in args.objects:
            mine = [run(obj, s, args.workers, folder) for s in args.seeds]
            for r in mine:
                print(r, flush=True)
            rows += mine
            aggs.append(aggregate(mine))
            write_table(rows, aggs, command)
    print(OUT.read_text())
    return 0


if __name__ == "__main__":
    sys.exit(main())
