"""What each fit default does to the band: refits of kept campaigns against the world's truth.

Refits every kept campaign (no new episodes) with :class:`~affordance.pipeline.fit.FitConfig`
as shipped and with one default changed at a time, and scores each fit's latent 2-sigma
band against the simulated world's limits on the report's grid
(:func:`affordance.pipeline.report.truth_patch`, the pads' patch as Drake cuts it at each
pose).  The campaigns' poses were chosen by the shipped fit's acquisition, so a variant is
scored on poses it did not choose: the table isolates the fit, not the whole loop
(``bench_object_suite.py`` runs that).  Variants:

* ``shipped``: ``FitConfig()``;
* ``no bias correction``: ``correct_bias=False`` (the calibrated mean bias left in);
* ``no roughness floor``: the calibration without the world's pose-to-pose roughness;
* ``constant mean``: ``mean="constant"`` (ML-II's constant prior mean instead of zero);
* ``paper``: [Vina]'s fit (``FitConfig.paper()``: SE kernel, free noise, no floor).

Run (kept reports from ``bench_object_suite.py --keep DIR``; writes
``docs/experiments/refit_study.md``)::

    .venv/bin/python benchmarks/study_refit.py --reports DIR [--objects ramp_box label_box]
"""

from __future__ import annotations

import argparse
import dataclasses as dc
import shlex
import sys
from pathlib import Path

import numpy as np

from affordance._doctable import commit
from affordance.dataset import load
from affordance.pipeline import noise
from affordance.pipeline import truth as R
from affordance.pipeline.fit import FitConfig, fit_events
from affordance.station.truth import simulated_slip_limits

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "docs" / "experiments" / "refit_study.md"
VARIANTS = ("shipped", "no bias correction", "no roughness floor", "constant mean", "paper")


def _config(variant: str) -> FitConfig:
    if variant == "no bias correction":
        return FitConfig(correct_bias=False)
    if variant == "constant mean":
        return FitConfig(mean="constant")
    return FitConfig.paper() if variant == "paper" else FitConfig()


def score(fit, x: np.ndarray, truth: dict) -> dict:
    """Per GP: the share of ``x`` inside the latent band, at or above its lower edge, the
    RMS standardized error and the mean relative error of the mean."""
    row = {}
    for key, gp in (("f_slip", fit.f_slip_gp), ("tau_slip", fit.tau_slip_gp)):
        mean, sd = gp.predict(x.reshape(-1, 1), return_std=True, kind="latent")
        z = (truth[key] - mean) / sd
        k = fit.model.k_sigma
        row[f"{key}_cov"] = float(np.mean(np.abs(z) <= k))
        row[f"{key}_lower"] = float(np.mean(z >= -k))
        row[f"{key}_rmsz"] = float(np.sqrt(np.mean(z**2)))
        row[f"{key}_bias"] = float(np.mean(mean / truth[key] - 1.0))
    return row


def study(obj: str, report: Path) -> list[dict]:
    """Every variant's refit of one kept campaign, scored on the world's truth."""
    ds = load(report / "dataset")
    events = ds.to_pandas()
    base = fit_events(events, FitConfig())
    spec = R.object_spec_for(events, ds.manifest)
    patch = R.truth_patch(base, spec, ds.manifest)
    lo, hi = R.pose_range(base)
    x = np.linspace(lo, hi, R.TRUTH_GRID)
    f, tau = simulated_slip_limits(spec, x, base.training_grip_force_N, patch)
    truth = {"f_slip": np.asarray(f), "tau_slip": np.asarray(tau)}
    rows, saved = [], dict(noise.CALIBRATION)
    try:
        for variant in VARIANTS:
            if variant == "no roughness floor":
                noise.CALIBRATION.update(
                    {p: dc.replace(b, roughness_rel=None) for p, b in saved.items()}
                )
            fit = base if variant == "shipped" else fit_events(events, _config(variant))
            rows.append({"object": obj, "variant": variant, **score(fit, x, truth)})
            noise.CALIBRATION.update(saved)
    finally:
        noise.CALIBRATION.update(saved)
    return rows


def write_table(rows: list[dict], command: str) -> None:
    pct = lambda v: f"{100.0 * v:.1f} %"  # noqa: E731
    lines = [
        "# What each fit default does: refits of kept campaigns",
        "",
        f"Written by `{command}` at commit `{commit()}` (module doc of "
        "`benchmarks/study_refit.py`).  Scored on the simulated world's limits over the "
        f"training poses ({R.TRUTH_GRID} poses): `cov`: share inside the latent 2-sigma band "
        "(goal 95-99.5 %); `>= lower`: share at or above its lower edge (a miss above is a "
        "conservative one); `rms z`: RMS of (truth - mean) / sd (1 for a calibrated band); "
        "`bias`: mean of mean / truth - 1.",
        "",
        "| object | refit | f cov | f >= lower | f rms z | f bias | tau cov | tau >= lower "
        "| tau rms z | tau bias |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    lines += [f"| {r['object']} | {r['variant']} | {pct(r['f_slip_cov'])} | "
              f"{pct(r['f_slip_lower'])} | {r['f_slip_rmsz']:.2f} | "
              f"{100 * r['f_slip_bias']:+.2f} % | {pct(r['tau_slip_cov'])} | "
              f"{pct(r['tau_slip_lower'])} | {r['tau_slip_rmsz']:.2f} | "
              f"{100 * r['tau_slip_bias']:+.2f} % |" for r in rows]  # fmt: skip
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
        print(rows[-len(VARIANTS) :], flush=True)
    write_table(rows, "python benchmarks/study_refit.py " + shlex.join(
        sys.argv[1:] if argv is None else argv))  # fmt: skip
    print(OUT.read_text())
    return 0


if __name__ == "__main__":
    sys.exit(main())
