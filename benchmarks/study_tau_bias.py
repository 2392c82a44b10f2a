"""Why the torque band misses on striped objects: three refits of kept campaigns.

On objects whose friction is made of strips (the ramp, the label's staircase dip) the
tau_slip band covers the simulated world's limit
(``procedures.contact_patch.sweep_contact_patch``) at fewer than 95 % of the grid poses.
Three causes add up (``docs/experiments/truth_ripple.md``): the procedure reads low
by its calibrated mean bias, the world's limit ripples pose by pose by ~0.3 % RMS (the pads'
polygons re-cut by the strip edges), and the GP interpolates that ripple between its few
poses.  This script refits each kept campaign (no new episodes) in three ways and scores
each against the swept truth:

* ``as is``: the pipeline's fit (:class:`~affordance.pipeline.fit.FitConfig` defaults);
* ``bias removed``: each value divided by ``1 + b`` with ``b`` the calibration's signed mean
  bias of its procedure (``docs/experiments/extraction_noise.md``, pooled ``bias rel``),
  the floor unchanged;
* ``bias removed, floor net``: also the floor reduced to the spread about that bias,
  ``sqrt(floor^2 - b^2)``.

Run (kept reports from ``bench_object_suite.py --keep DIR``; writes
``docs/experiments/tau_bias_study.md``)::

    .venv/bin/python benchmarks/study_tau_bias.py --reports DIR [--objects ramp_box label_box]
"""

from __future__ import annotations

import argparse
import dataclasses as dc
import shlex
import subprocess
import sys
from pathlib import Path

import numpy as np

from affordance.dataset import load
from affordance.pipeline import noise
from affordance.pipeline import report as R
from affordance.pipeline.fit import VALUE_COLUMNS, FitConfig, fit_events
from affordance.station.truth import simulated_slip_limits

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "docs" / "experiments" / "tau_bias_study.md"
#: The calibration's pooled signed mean bias (value / truth - 1) at 10 and 25 N.
MEAN_BIAS = {"sliding": (0.00064, -0.00023), "pushing": (-0.00338, -0.00436),
             "rotating": (-0.00137, -0.00196)}  # fmt: skip
VARIANTS = ("as is", "bias removed", "bias removed, floor net")


def _corrected(events):
    out = events.copy()
    for proc, col in VALUE_COLUMNS.items():
        sel = out["procedure"] == proc
        b = np.interp(out.loc[sel, "grip_force_N"], noise.CALIBRATION[proc].grip_N, MEAN_BIAS[proc])
        out.loc[sel, col] = out.loc[sel, col] / (1.0 + b)
    return out


def _net_budgets() -> dict:
    return {p: dc.replace(b, bias_rel=tuple(np.sqrt(np.maximum(
        np.square(b.bias_rel) - np.square(MEAN_BIAS[p]), 0.0))))
        for p, b in noise.CALIBRATION.items()}  # fmt: skip


def _score(fit, x, truth: dict) -> dict:
    row = {}
    for key, gp in (("f_slip", fit.f_slip_gp), ("tau_slip", fit.tau_slip_gp)):
        mean, sd = gp.predict(x.reshape(-1, 1), return_std=True, kind="latent")
        z = (truth[key] - mean) / sd
        row[f"{key}_cov"] = float(np.mean(np.abs(z) <= fit.model.k_sigma))
        row[f"{key}_lower"] = float(np.mean(z >= -fit.model.k_sigma))
        row[f"{key}_rmsz"] = float(np.sqrt(np.mean(z**2)))
        row[f"{key}_bias"] = float(np.mean(mean / truth[key] - 1.0))
    return row


def study(obj: str, report: Path) -> list[dict]:
    """The three refits of one kept campaign, scored on the swept truth."""
    ds = load(report / "dataset")
    events = ds.to_pandas()
    base = fit_events(events, FitConfig())
    spec = R.object_spec_for(events, ds.manifest)
    patch = R.truth_patch(base, spec, ds.manifest)
    lo, hi = R._pose_range(base)
    x = np.linspace(lo, hi, R.TRUTH_GRID)
    f, tau = simulated_slip_limits(spec, x, base.training_grip_force_N, patch)
    truth = {"f_slip": np.asarray(f), "tau_slip": np.asarray(tau)}
    rows, saved = [], dict(noise.CALIBRATION)
    try:
        for variant in VARIANTS:
            if variant.endswith("net"):
                noise.CALIBRATION.update(_net_budgets())
            fit = base if variant == "as is" else fit_events(_corrected(events), FitConfig())
            rows.append({"object": obj, "variant": variant, **_score(fit, x, truth)})
            noise.CALIBRATION.update(saved)
    finally:
        noise.CALIBRATION.update(saved)
    return rows


def write_table(rows: list[dict], command: str) -> None:
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                            text=True, cwd=ROOT).stdout.strip() or "unknown"  # fmt: skip
    pct = lambda v: f"{100.0 * v:.1f} %"  # noqa: E731
    lines = [
        "# The torque band on striped objects: three refits",
        "",
        f"Written by `{command}` at commit `{commit}` (module doc of "
        "`benchmarks/study_tau_bias.py`).  Scored on the swept truth over the training poses "
        f"({R.TRUTH_GRID} poses): `cov`: share inside the latent 2-sigma band (goal 95-99.5 %); "
        "`>= lower`: share at or above its lower edge; `rms z`; `bias`: mean of mean / truth - 1.",
        "",
        "| object | refit | f cov | tau cov | tau >= lower | tau rms z | tau bias |",
        "|---|---|---|---|---|---|---|",
    ]
    lines += [f"| {r['object']} | {r['variant']} | {pct(r['f_slip_cov'])} | "
              f"{pct(r['tau_slip_cov'])} | {pct(r['tau_slip_lower'])} | "
              f"{r['tau_slip_rmsz']:.2f} | {100 * r['tau_slip_bias']:+.2f} % |"
              for r in rows]  # fmt: skip
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text("\n".join(lines) + "\n")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reports", type=Path, required=True)
    ap.add_argument("--objects", nargs="+", default=["ramp_box", "label_box", "uniform_box"])
    args = ap.parse_args(argv)
    rows = []
    for obj in args.objects:
        if not (args.reports / obj / "dataset").exists():
            ap.error(f"no kept campaign for {obj!r} in {args.reports}")
        rows += study(obj, args.reports / obj)
        print(rows[-3:], flush=True)
    write_table(rows, "python benchmarks/study_tau_bias.py " + shlex.join(
        sys.argv[1:] if argv is None else argv))  # fmt: skip
    print(OUT.read_text())
    return 0


if __name__ == "__main__":
    sys.exit(main())
