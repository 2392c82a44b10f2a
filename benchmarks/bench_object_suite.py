"""The learned figures on every object of the suite (issue 15's goals), in one table.

Runs the main job (:func:`affordance.pipeline.run.run_pipeline`, what ``affordance run``
does) on each object, with the default adaptive campaign or [Vina]'s fixed design, on the
simulated station or its dry run, and tabulates per object: ground-truth coverage of the
latent 2-sigma band (f_slip, tau_slip) with the RMS standardized error and the band's width,
the unsafe-answer fraction, the training episodes and test pushes, why the design stopped,
the misfit flag, the consistency flags and the wall time.  Writes
``docs/experiments/object_suite[_<design>][_dry].md`` (and ``.csv``), stamped with the
command and the commit.

    .venv/bin/python benchmarks/bench_object_suite.py                  # Drake, ~5 min / object
    .venv/bin/python benchmarks/bench_object_suite.py --dry-run        # seconds / object
    .venv/bin/python benchmarks/bench_object_suite.py --design paper --objects strip_box
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
import tempfile
import time
from pathlib import Path

import pandas as pd

from affordance._doctable import commit as code_commit
from affordance.pipeline.fit import FitConfig
from affordance.pipeline.run import RunConfig, run_pipeline

SUITE = (
    "uniform_box",
    "label_box",
    "strip_box",
    "sticker_ramp_box",
    "stair_box",
    "ramp_box",
    "twin_tape_box",
    "taper_box",
    "rubber_tape_box",
    "cereal_box",
)
DOCS = Path(__file__).resolve().parents[1] / "docs" / "experiments"


def _config(obj: str, design: str, folder: Path) -> Path:
    from affordance.campaign import campaign_text

    text = campaign_text(design).replace("object: label_box", f"object: {obj}")
    path = folder / f"{obj}.yaml"
    path.write_text(text)
    return path


def _row(obj: str, s: dict, wall: float) -> dict:
    d = s.get("ground_truth_detail", {}).get("detail", {})
    ep, ad = s["episodes"], (s.get("campaign") or {}).get("adaptive") or {}
    per = ep.get("per_procedure", {})
    n_train = sum(per.get(p, {}).get(k, 0) for p in ("sliding", "pushing", "rotating")
                  for k in ("completed", "censored", "failed"))  # fmt: skip
    tp = per.get("test_push", {})
    row = {"object": obj, "training_episodes": n_train,
           "test_pushes": tp.get("completed", 0) + tp.get("failed", 0),
           "censored": ep.get("censored", 0), "failed": ep["failed"],
           "stopped": ad.get("stopped", "fixed"),
           "adequate": (s.get("model_adequacy") or {}).get("adequate"),
           "unsafe": (s.get("unsafe_answers") or {}).get("fraction"),
           "consistency_pushing": s["consistency"]["pushing"].get("flagged"),
           "consistency_rotating": s["consistency"]["rotating"].get("flagged"),
           "wall_time_s": wall}  # fmt: skip
    for key in ("f_slip", "tau_slip"):
        row[f"{key}_coverage"] = s["ground_truth_coverage"][key]
        row[f"{key}_rms_z"] = (d.get(key) or {}).get("rms_z_latent")
        row[f"{key}_band"] = (d.get(key) or {}).get("relative_band_width_to_mean")
        row[f"{key}_above_lower"] = (d.get(key) or {}).get("above_lower_bound")
    row["truth"] = s.get("ground_truth_detail", {}).get("truth")
    kernels = s.get("model", {}).get("hyperparameters", {})
    row["kernels"] = "/".join(
        f"{v.get('kernel', 'se')}{' warped' if v.get('warped') else ''}" for v in kernels.values()
    )
    return row


def _fmt(v, pct: bool = False) -> str:
    if v is None or (isinstance(v, float) and v != v):
        return "n/a"
    if isinstance(v, bool):
        return "yes" if v else "no"
    return f"{100 * v:.1f} %" if pct else (f"{v:.2f}" if isinstance(v, float) else str(v))


def write_table(rows: list[dict], path: Path, command: str, commit: str | None = None) -> None:
    commit = f"`{code_commit()}`" if commit is None else commit
    lines = [
        "# The learned figures on every object of the suite",
        "",
        f"Written by `{command}` at commit {commit}."
        "  Coverage: the share of a 201-pose grid over the training poses where the simulated "
        "world's slip limit lies inside the latent 2-sigma band (the issue's goal: 95-99.5 %); "
        "`rms z`: RMS of (truth - mean) / sd there (1 for a calibrated band); `band`: the "
        "band's mean full width over the mean signal; `>= lower`: the share where the truth is at "
        "or above the band's lower bound (a miss above the band is a conservative one); "
        "`truth`: the simulated world's limits (the pads' patch as Drake cuts it at each grid "
        "pose: `procedures.contact_patch.sweep_contact_patch`; measured every 20 mm where the "
        "thickness varies), or the analytic ones where no patch could be measured; `unsafe`: loads "
        "2-50 % beyond the true limit surface called safe (goal <= 2.5 %); `adequate`: the "
        "misfit flag's verdict; `consistency`: flagged procedures (pushing / rotating).",
        "",
        "| object | training | test pushes | stopped | f_slip cov | >= lower | rms z | band | "
        "tau_slip cov | >= lower | rms z | band | unsafe | adequate | consistency | truth | "
        "kernels | wall s |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        cons = f"{_fmt(r['consistency_pushing'])} / {_fmt(r['consistency_rotating'])}"
        censored = f" ({r['censored']} censored)" if r["censored"] else ""
        lines.append(
            f"| {r['object']} | {r['training_episodes']}{censored} | "
            f"{r['test_pushes']} | {r['stopped']} | {_fmt(r['f_slip_coverage'], True)} | "
            f"{_fmt(r['f_slip_above_lower'], True)} | "
            f"{_fmt(r['f_slip_rms_z'])} | {_fmt(r['f_slip_band'], True)} | "
            f"{_fmt(r['tau_slip_coverage'], True)} | {_fmt(r['tau_slip_above_lower'], True)} | "
            f"{_fmt(r['tau_slip_rms_z'])} | "
            f"{_fmt(r['tau_slip_band'], True)} | {_fmt(r['unsafe'], True)} | "
            f"{_fmt(r['adequate'])} | {cons} | {r['truth']} | {r['kernels']} | "
            f"{r['wall_time_s']:.0f} |"
        )
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n")
    pd.DataFrame(rows).to_csv(path.with_suffix(".csv"), index=False)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--objects", nargs="+", default=list(SUITE))
    ap.add_argument("--design", choices=("adaptive", "paper"), default="adaptive")
    ap.add_argument("--dry-run", action="store_true")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--backend", default="gpytorch")
    ap.add_argument("--keep", type=Path, default=None, help="keep the reports in this folder")
    ap.add_argument("--min-feature", type=float, default=None,
                    help="FitConfig.min_feature_m (m), the pose-gap check")  # fmt: skip
    args = ap.parse_args(argv)
    fit = (FitConfig.paper if args.design == "paper" else FitConfig)(
        backend=args.backend, min_feature_m=args.min_feature)  # fmt: skip
    rows = []
    suffix = ("" if args.design == "adaptive" else f"_{args.design}") + (
        "_dry" if args.dry_run else "") + ("" if args.min_feature is None else "_gaps") + (
        "" if args.seed == 0 else f"_seed{args.seed}")  # fmt: skip
    out_md = DOCS / f"object_suite{suffix}.md"
    command = "python benchmarks/bench_object_suite.py " + shlex.join(sys.argv[1:] if argv is None
                                                                      else argv)  # fmt: skip
    commit = f"`{code_commit()}`"  # the code that runs, whatever the checkout does meanwhile
    with tempfile.TemporaryDirectory() as tmp:
        base = args.keep or Path(tmp)
        for obj in args.objects:
            t0 = time.perf_counter()
            res = run_pipeline(RunConfig(
                out_dir=base / obj, seed=args.seed, dry_run=args.dry_run, workers=args.workers,
                config_path=_config(obj, args.design, Path(tmp)), progress=False, fit=fit,
            ))  # fmt: skip
            rows.append(_row(obj, res.summary, time.perf_counter() - t0))
            print(json.dumps(rows[-1]), flush=True)
            write_table(rows, out_md, command, commit)
    print(out_md.read_text())
    return 0


if __name__ == "__main__":
    sys.exit(main())
