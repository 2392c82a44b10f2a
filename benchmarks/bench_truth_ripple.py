"""How exact is the simulated-world truth, and how rough is the world's own torsional limit?

The report's ground truth (:func:`affordance.pipeline.report.truth_patch`) used to measure the
pads' contact patch in ONE static grasp and move it along ``x_O`` (re-cutting its polygons at
the friction edges).  Drake, however, puts one contact point on each polygon of the pad's
tetrahedra cut by the object's face triangles, and an object whose friction changes along
``x_O`` is made of strips, each its own geometry: where a strip edge crosses the patch, the
polygons, and with them the single-point quadrature of ``sum w_i |r_i - c|``, change with the
pose.  This script measures, per object:

* the world's limits from a patch measured AT each pose of a fine window (exact: no moving),
  their ripple about a parabola through the window (peak-to-peak and RMS, relative);
* the moved single patch against those exact values (the former truth's error), and the
  settled grasp slid to each pose (:func:`affordance.procedures.contact_patch.sweep_contact_patch`,
  the report's truth now);
* with ``--reports DIR`` (folders kept by ``bench_object_suite.py --keep``): the world's own
  slips in the training episodes (``gt_f_slip_N``, ``gt_tau_slip_Nm``) against both truths.

Run (about 1 s of simulation per patch; writes ``docs/experiments/truth_ripple.md``)::

    .venv/bin/python benchmarks/bench_truth_ripple.py [--objects ramp_box uniform_box]
        [--at 0.135] [--window-mm 10] [--step-mm 0.5] [--reports /tmp/suite]
"""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

import numpy as np

from affordance._doctable import commit
from affordance.procedures.contact_patch import measure_contact_patch, sweep_contact_patch
from affordance.station.hardware import LEFT_HAND
from affordance.station.objects import object_spec_for
from affordance.station.truth import simulated_slip_limits

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "docs" / "experiments" / "truth_ripple.md"
COLUMNS = {"sliding": ("gt_f_slip_N", 0), "pushing": ("gt_tau_slip_Nm", 1),
           "rotating": ("gt_tau_slip_Nm", 1)}  # fmt: skip


def _exact(obj: str, spec, x: float, grip_N: float) -> tuple[float, float]:
    """``(f_slip, tau_slip)`` from a patch measured at ``x`` itself."""
    patch = measure_contact_patch(obj, grip_N, pad=LEFT_HAND.sphere_pad, pose_x_m=float(x))
    f, tau = simulated_slip_limits(spec, np.array([x]), grip_N, patch)
    return float(f[0]), float(tau[0])


def _ripple(x: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """Peak-to-peak and RMS of ``y`` about its least-squares parabola, relative to its mean
    (a parabola: the window may sit on a smooth dip's curvature)."""
    resid = y - np.polyval(np.polyfit(x, y, 2), x)
    return float(np.ptp(resid) / np.mean(y)), float(np.sqrt(np.mean(resid**2)) / np.mean(y))


def window_row(obj: str, at: float, half_m: float, step_m: float, grip_N: float) -> dict:
    """The exact limits over ``at +- half_m`` and the moved single patch's error there."""
    spec = object_spec_for(obj)
    x = np.arange(at - half_m, at + half_m + 1e-12, step_m)
    exact = np.array([_exact(obj, spec, xi, grip_N) for xi in x])
    moved = np.column_stack(
        simulated_slip_limits(
            spec, x, grip_N, measure_contact_patch(obj, grip_N, pad=LEFT_HAND.sphere_pad)
        )
    )
    sweep = sweep_contact_patch(obj, grip_N, x, pad=LEFT_HAND.sphere_pad)
    swept = np.column_stack(simulated_slip_limits(spec, x, grip_N, sweep))
    row = {"object": obj, "at": at, "n": int(x.size)}
    for j, key in enumerate(("f", "tau")):
        row[f"{key}_ptp"], row[f"{key}_rms"] = _ripple(x, exact[:, j])
        for name, truth in (("moved", moved), ("swept", swept)):
            err = truth[:, j] / exact[:, j] - 1.0
            row[f"{key}_{name}_rms"] = float(np.sqrt(np.mean(err**2)))
            row[f"{key}_{name}_max"] = float(np.max(np.abs(err)))
    return row


def world_rows(obj: str, report: Path, grip_N: float) -> list[dict]:
    """The training episodes' own slips against the exact and the moved truth."""
    from affordance.dataset import load

    events = load(report / "dataset").to_pandas()
    spec = object_spec_for(obj)
    moved_patch = measure_contact_patch(obj, grip_N, pad=LEFT_HAND.sphere_pad)
    rows = []
    for proc, (col, j) in COLUMNS.items():
        done = events[(events.procedure == proc) & (events.status == "completed")]
        done = done[np.isfinite(done[col].to_numpy(float))]
        if done.empty:
            continue
        x = done.pose_x_m.to_numpy(float)
        world = done[col].to_numpy(float)
        exact = np.array([_exact(obj, spec, xi, grip_N)[j] for xi in x])
        moved = np.asarray(simulated_slip_limits(spec, x, grip_N, moved_patch)[j], float)
        e, m = world / exact - 1.0, world / moved - 1.0
        rows.append({"object": obj, "procedure": proc, "n": int(x.size),
                     "exact_rms": float(np.sqrt(np.mean(e**2))),
                     "exact_max": float(np.max(np.abs(e))),
                     "moved_rms": float(np.sqrt(np.mean(m**2))),
                     "moved_max": float(np.max(np.abs(m)))})  # fmt: skip
    return rows


def _pct(v: float) -> str:
    return f"{100.0 * v:.2f} %"


def write_table(windows: list[dict], worlds: list[dict], command: str) -> None:
    lines = [
        "# The simulated world's limits pose by pose, and the report's truth",
        "",
        f"Written by `{command}` at commit `{commit()}` (module doc of "
        "`benchmarks/bench_truth_ripple.py`).  `ptp` / `rms`: the exact limits' ripple about a "
        "parabola through the window (relative to the mean); `moved`: the single moved "
        "patch (the report's former truth) against the exact limits; `swept`: the settled grasp "
        "slid to each pose (`procedures.contact_patch.sweep_contact_patch`, the report's truth "
        "now).",
        "",
        "| object | window centre m | poses | f ptp | f rms | tau ptp | tau rms | f moved rms "
        "| f moved max | tau moved rms | tau moved max | tau swept max |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in windows:
        lines.append(
            f"| {r['object']} | {r['at']:+.4f} | {r['n']} | {_pct(r['f_ptp'])} | "
            f"{_pct(r['f_rms'])} | {_pct(r['tau_ptp'])} | {_pct(r['tau_rms'])} | "
            f"{_pct(r['f_moved_rms'])} | {_pct(r['f_moved_max'])} | "
            f"{_pct(r['tau_moved_rms'])} | {_pct(r['tau_moved_max'])} | "
            f"{_pct(r['tau_swept_max'])} |")  # fmt: skip
    if worlds:
        lines += ["", "The training episodes' own slips (the world's) against each truth at "
                  "their poses:", "",
                  "| object | procedure | episodes | vs exact rms | vs exact max | vs moved rms "
                  "| vs moved max |", "|---|---|---|---|---|---|---|"]  # fmt: skip
        lines += [f"| {r['object']} | {r['procedure']} | {r['n']} | {_pct(r['exact_rms'])} | "
                  f"{_pct(r['exact_max'])} | {_pct(r['moved_rms'])} | {_pct(r['moved_max'])} |"
                  for r in worlds]  # fmt: skip
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text("\n".join(lines) + "\n")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--objects", nargs="+", default=["ramp_box", "label_box", "uniform_box"])
    ap.add_argument("--at", type=float, default=0.035, help="window centre ^O x_H (m)")
    ap.add_argument("--window-mm", type=float, default=10.0)
    ap.add_argument("--step-mm", type=float, default=0.5)
    ap.add_argument("--grip", type=float, default=25.0, help="grip force (N)")
    ap.add_argument(
        "--reports",
        type=Path,
        default=None,
        help="folder of per-object reports (bench_object_suite.py --keep)",
    )
    args = ap.parse_args(argv)
    if args.window_mm <= 0 or args.step_mm <= 0:
        ap.error(f"--window-mm and --step-mm must be > 0, got {args.window_mm}, {args.step_mm}")
    windows, worlds = [], []
    for obj in args.objects:
        windows.append(window_row(obj, args.at, args.window_mm / 2000.0, args.step_mm / 1000.0,
                                  args.grip))  # fmt: skip
        print(windows[-1], flush=True)
        if args.reports is not None and (args.reports / obj / "dataset").exists():
            worlds += world_rows(obj, args.reports / obj, args.grip)
            print(worlds[-3:], flush=True)
    command = "python benchmarks/bench_truth_ripple.py " + shlex.join(
        sys.argv[1:] if argv is None else argv
    )
    write_table(windows, worlds, command)
    print(OUT.read_text())
    return 0


if __name__ == "__main__":
    sys.exit(main())
