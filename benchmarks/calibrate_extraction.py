"""Calibrate the slip extraction's error budget on reference objects of known friction.

A lab characterizes its procedure once on objects of known friction: replicate episodes at a
few grasp poses give the *random* error of an extracted slip value (the spread of replicates:
sensor noise through the extraction, plus everything else that changes from episode to
episode), and their mean against the known limits gives the procedure's *systematic* error
(its bias).  The references are the uniform box and two textured boxes that are not in the
object suite (``benchmarks/calibration_objects/``: a worn dip and a sticky bump, a friction
slope): the extraction's bias on a plain face (0.3 %) understates its bias where the friction
changes under the pads (about 1 % for the torque procedures), so a floor measured on the
uniform box alone would claim too much on a textured object.  The known limits are the
simulated world's own (:func:`affordance.station.truth.simulated_slip_limits`).  The pooled
numbers become the defaults of :data:`affordance.pipeline.noise.CALIBRATION`.

Run (about 15 min on 2 cores; writes ``docs/experiments/extraction_noise.md``)::

    .venv/bin/python benchmarks/calibrate_extraction.py [--replicates 2] [--workers 2]
"""

from __future__ import annotations

import argparse
import shlex
import sys
import tempfile
from pathlib import Path

import numpy as np
from scipy.signal import savgol_filter

from affordance._doctable import commit
from affordance.campaign import CampaignConfig, DesignConfig, run_campaign
from affordance.dataset import load
from affordance.pipeline.gpfit import contact_radius_m
from affordance.procedures.contact_patch import sweep_contact_patch
from affordance.station.hardware import LEFT_HAND
from affordance.station.objects import object_spec_for
from affordance.station.profiles import load_profile, write_object
from affordance.station.truth import simulated_slip_limits

ROOT = Path(__file__).resolve().parents[1]
#: The reference objects and the poses measured on each (the textured ones where the
#: friction changes under the pads).
REFERENCES = {
    "uniform_box": (-0.06, -0.02, 0.03, 0.08, 0.12),
    "cal_wave_box": (-0.06, -0.04, -0.02, 0.01, 0.05, 0.08, 0.11),
    "cal_slope_box": (-0.06, -0.03, 0.0, 0.03, 0.06, 0.09, 0.12),
}
PROCEDURES = {"sliding": "f_slip_N", "pushing": "tau_slip_Nm", "rotating": "tau_slip_Nm"}
OUT = ROOT / "docs" / "experiments" / "extraction_noise.md"


def object_ref(name: str, folder: Path) -> str:
    """A shipped object's name, or the sidecar of a calibration profile written to ``folder``."""
    src = ROOT / "benchmarks" / "calibration_objects" / f"{name}.yaml"
    if not src.exists():
        return name
    write_object(load_profile(src), folder / "objects")
    return str(folder / "objects" / f"{name}.yaml")


def world_truth(ref: str, poses, grip_N: float):
    """The simulated world's limits at ``poses`` (sorted, distinct): the settled grasp slid
    to each (:func:`~affordance.procedures.contact_patch.sweep_contact_patch`, Drake's own
    polygons there, as the report's truth)."""
    x = np.unique(np.asarray(poses, float))
    patches = sweep_contact_patch(ref, grip_N, x, pad=LEFT_HAND.sphere_pad)
    f, tau = simulated_slip_limits(object_spec_for(ref), x, grip_N, patches)
    return x, np.asarray(f, float), np.asarray(tau, float)


def roughness(ref: str, poses, grip_N: float, step_m: float = 0.0005) -> dict:
    """The world's limits' pose-to-pose roughness over ``poses``' range (relative RMS).

    The truth swept every ``step_m`` and its residual about a local parabola over the pads'
    contact diameter ``2a`` (Savitzky-Golay): a friction feature shapes the limit over at
    least the patch it lies under, so what varies faster is the quadrature of the pads'
    polygons re-cut by strip edges (``docs/experiments/truth_ripple.md``), which no GP
    resolves from poses millimetres apart: the latent band has to carry it.
    """
    lo, hi = float(np.min(poses)), float(np.max(poses))
    _, f, tau = world_truth(ref, np.arange(lo, hi + 0.5 * step_m, step_m), grip_N)
    win = 2 * (round(contact_radius_m(grip_N) / step_m)) + 1
    out = {}
    for col, y in (("f_slip_N", f), ("tau_slip_Nm", tau)):
        smooth = savgol_filter(y, min(win, y.size - (1 - y.size % 2)), 2, mode="interp")
        out[col] = float(np.sqrt(np.mean((y / smooth - 1.0) ** 2)))
    return out


def per_pose(obj: str, poses, replicates: int, grip_N: float, workers: int, seed: int,
             keep: Path):  # fmt: skip
    """Per procedure: ``([(pose, replicate values, their truths), ...], failed count)`` and
    the object's roughness (:func:`roughness`).  The campaign runs into ``keep`` (rerun on
    it to resume: a kept folder re-analyses without simulating)."""
    designs = tuple(
        DesignConfig(procedure=p, count=len(poses) * replicates, layout="list",
                     pose_x_m=tuple(x for x in poses for _ in range(replicates)))
        for p in PROCEDURES
    )  # fmt: skip
    out = {}
    ref = object_ref(obj, keep)
    cfg = CampaignConfig(object=ref, seed=seed, grip_force_N=grip_N, designs=designs,
                         source="<cal>")  # fmt: skip
    folder = keep / f"{obj}_{grip_N:g}N_seed{seed}_r{replicates}"
    run_campaign(cfg, folder, workers=workers, progress=False)
    events = load(folder).to_pandas()
    xs, f_true, t_true = world_truth(ref, poses, grip_N)
    rough = roughness(ref, poses, grip_N)
    for proc, col in PROCEDURES.items():
        sel = events["procedure"] == proc
        ev = events[sel & (events["status"] == "completed")]
        x, y = ev["pose_x_m"].to_numpy(float), ev[col].to_numpy(float)
        truth = f_true if col == "f_slip_N" else t_true
        groups = [(p, y[np.isclose(x, p)], np.full(int(np.isclose(x, p).sum()),
                   truth[np.isclose(xs, p)][0])) for p in poses]  # fmt: skip
        out[proc] = ([g for g in groups if g[1].size], int(sel.sum() - len(ev)), rough[col])
    return out


def summarize(proc: str, grip_N: float, obj: str, groups, n_failed: int, rough: float) -> dict:
    """One reference's numbers: the replicate std (value units and relative), the mean
    relative error ``bias_rel`` (signed), the replicates' mean relative error per pose
    (``_means``, for the pooled spread), the RMS and largest relative error of one episode
    and the world's roughness there (:func:`roughness`)."""
    within = np.concatenate([y - y.mean() for _, y, _ in groups if y.size > 1])
    dof = sum(y.size - 1 for _, y, _ in groups if y.size > 1)
    rel = np.concatenate([y / t - 1.0 for _, y, t in groups])
    means = np.array([np.mean(y / t - 1.0) for _, y, t in groups])
    reps = float(np.mean([y.size for _, y, _ in groups]))
    truth = np.mean(np.concatenate([t for _, _, t in groups]))
    s = float(np.sqrt(np.sum(within**2) / dof)) if dof else float("nan")
    return {
        "object": obj, "procedure": proc, "grip_N": grip_N, "n": int(rel.size),
        "n_failed": n_failed, "n_poses": len(groups), "random_std": s, "dof": int(dof),
        "random_rel": s / truth, "bias_rel": float(np.mean(means)), "reps": reps,
        "rms_rel": float(np.sqrt(np.mean(rel**2))), "roughness_rel": rough,
        "max_abs_rel": float(np.max(np.abs(rel))), "_within": within, "_means": means,
    }  # fmt: skip


def spread_about(means: np.ndarray, bias: float, random_rel: float, reps: float) -> float:
    """The RMS over poses of ``m_p - bias`` net of the replicates' random part
    (``sqrt(mean((m_p - b)^2) - s_rel^2 / r)``), with the bias estimate's own standard
    error added in quadrature: what is left of the systematic error once ``bias`` is
    corrected."""
    ms = float(np.mean((means - bias) ** 2))
    net = max(ms - random_rel**2 / reps, 0.0)
    return float(np.sqrt(net + (net + random_rel**2 / reps) / means.size))


def pooled(rows: list[dict]) -> dict:
    """Every reference's poses together: the numbers :data:`CALIBRATION` takes.

    ``bias_rel``: the mean over all poses of the replicates' mean relative error (the
    correction, signed); ``spread_rel``: :func:`spread_about` that bias; ``roughness_rel``:
    the roughest reference's (a plain face has none and would dilute it); ``floor_rel``:
    ``hypot(spread_rel, roughness_rel)``, the latent band's floor."""
    within = np.concatenate([r["_within"] for r in rows])
    means = np.concatenate([r["_means"] for r in rows])
    dof = sum(r["dof"] for r in rows)
    random_rel = float(np.sqrt(np.mean([r["random_rel"] ** 2 for r in rows])))
    reps = float(np.mean([r["reps"] for r in rows]))
    bias = float(np.mean(means))
    spread = spread_about(means, bias, random_rel, reps)
    rough = max(r["roughness_rel"] for r in rows)
    return {**rows[0], "object": "pooled", "n": sum(r["n"] for r in rows),
            "n_failed": sum(r["n_failed"] for r in rows), "n_poses": int(means.size),
            "random_std": float(np.sqrt(np.sum(within**2) / dof)), "dof": dof,
            "random_rel": random_rel, "bias_rel": bias, "spread_rel": spread,
            "roughness_rel": rough, "floor_rel": float(np.hypot(spread, rough)),
            "rms_rel": float(np.sqrt(np.mean([r["rms_rel"] ** 2 for r in rows]))),
            "max_abs_rel": max(r["max_abs_rel"] for r in rows), "_means": means}  # fmt: skip


def measure(replicates: int, grip_N: float, workers: int, seed: int, keep: Path) -> list[dict]:
    """One row per (reference, procedure) and a pooled row per procedure."""
    by_proc: dict[str, list[dict]] = {p: [] for p in PROCEDURES}
    for obj, poses in REFERENCES.items():
        found = per_pose(obj, poses, replicates, grip_N, workers, seed, keep)
        for proc, (groups, n_failed, rough) in found.items():
            by_proc[proc].append(summarize(proc, grip_N, obj, groups, n_failed, rough))
    return [r for rows in by_proc.values() for r in (*rows, pooled(rows))]


def measure_pushes(replicates: int, grip_N: float, workers: int, seed: int,
                   keep: Path) -> list[dict]:  # fmt: skip
    """Test pushes (torque pushes, combined loads): the onset wrench against the simulator's
    (``gt_f_t_star_N``, ``gt_tau_n_star_Nm``): the random error of a test push's reading."""
    from affordance.procedures import EpisodeOptions

    poses = tuple(x for x in (-0.03, 0.0, 0.03) for _ in range(replicates))
    design = DesignConfig(procedure="test_push", count=len(poses), layout="list", pose_x_m=poses)
    cfg = CampaignConfig(object="uniform_box", seed=seed, grip_force_N=grip_N,
                         designs=(design,), source="<cal>")  # fmt: skip
    folder = keep / f"test_push_{grip_N:g}N_seed{seed}_r{replicates}"
    run_campaign(cfg, folder, workers=workers, progress=False,
                 options=EpisodeOptions(test_push_force_share=0.0))  # fmt: skip
    ev = load(folder).to_pandas()
    ok = ev[ev["status"] == "completed"]
    rows = []
    for col, gt in (("tau_n_star_Nm", "gt_tau_n_star_Nm"), ("f_t_star_N", "gt_f_t_star_N")):
        rel = np.abs(ok[col].to_numpy(float)) / np.abs(ok[gt].to_numpy(float)) - 1.0
        rows.append({"procedure": f"test_push {col}", "grip_N": grip_N, "n": int(rel.size),
                     "n_failed": int(len(ev) - len(ok)), "random_std": float(np.std(rel)),
                     "dof": int(rel.size - 1), "random_rel": float(np.std(rel, ddof=1)),
                     "bias_rel": float(np.mean(rel)), "bias_rms_rel": float(abs(np.mean(rel))),
                     "rms_rel": float(np.sqrt(np.mean(rel**2))),
                     "max_abs_rel": float(np.max(np.abs(rel)))})  # fmt: skip
    return rows


def _row(r: dict) -> str:
    pct = lambda v: "" if v is None else f"{100 * v:.3f} %"  # noqa: E731
    spread = r.get("spread_rel")
    if spread is None and "_means" in r:  # one reference: the spread about its own bias
        spread = spread_about(r["_means"], r["bias_rel"], r["random_rel"], r["reps"])
    return (
        f"| {r['object']} | {r['procedure']} | {r['grip_N']:g} | {r['n']} | {r['n_failed']} | "
        f"{r['random_std']:.3g} | {r['dof']} | {pct(r['random_rel'])} | "
        f"{100 * r['bias_rel']:+.3f} % | {pct(spread)} | {pct(r.get('roughness_rel'))} | "
        f"{pct(r.get('floor_rel'))} | {pct(r['rms_rel'])} | {pct(r['max_abs_rel'])} |"
    )


def write_table(rows: list[dict], pushes: list[dict], command: str, out: Path) -> None:
    refs = "; ".join(f"`{o}` at {list(p)} m" for o, p in REFERENCES.items())
    lines = [
        "# Extraction error budget on the reference objects",
        "",
        f"Written by `{command}` at commit `{commit()}`.  References: {refs} (replicate "
        "episodes per pose, other sensor-noise seeds; the textured ones from "
        "`benchmarks/calibration_objects/`, not in the object suite).  Truth: the simulated "
        "world's limits at each pose, the settled grasp slid there "
        "(`procedures.contact_patch.sweep_contact_patch`, as the report's).  `random`: "
        "pooled within-pose std of the replicates; `bias`: mean over the poses of the "
        "replicates' mean of value / truth - 1 (signed: the fit divides it out); "
        "`spread`: the RMS about that bias of the poses' means, net of the random part, "
        "plus the bias estimate's standard error; `rough`: the world's own pose-to-pose "
        "roughness, the RMS residual of the truth swept every 0.5 mm about a parabola over "
        "the pads' contact diameter (the pooled row: the roughest reference's); `floor`: "
        "`hypot(spread, rough)`, the latent band's systematic floor (`CALIBRATION`); `rms "
        "rel` / `max abs rel`: one episode's relative error.  Test pushes (torque pushes at "
        "-0.03, 0, 0.03 m on the uniform box): the onset wrench against the simulator's at "
        "its slip (`random std` is then relative).",
        "",
        "| object | procedure | grip N | n | failed | random std | dof | random rel | bias "
        "| spread | rough | floor | rms rel | max abs rel |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    lines += [_row(r) for r in rows]
    lines += [_row({**r, "object": "uniform_box"}) for r in pushes]
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(lines) + "\n")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--replicates", type=int, default=2)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--grip", type=float, nargs="+", default=[25.0, 10.0])
    ap.add_argument("--seed", type=int, default=101)
    ap.add_argument(
        "--keep",
        type=Path,
        default=None,
        help="keep the campaigns here (rerun on it: no simulation)",
    )
    ap.add_argument("--out", type=Path, default=OUT)
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        keep = args.keep if args.keep is not None else Path(tmp)
        rows = [
            r for g in args.grip for r in measure(args.replicates, g, args.workers, args.seed, keep)
        ]
        pushes = measure_pushes(args.replicates + 2, max(args.grip), args.workers, args.seed, keep)
    command = ("python benchmarks/calibrate_extraction.py " + shlex.join(
        sys.argv[1:] if argv is None else argv)).strip()  # fmt: skip
    write_table(rows, pushes, command, args.out)
    print(args.out.read_text())
    for r in rows:
        if r["object"] == "pooled":
            print(f"{r['procedure']} {r['grip_N']:g} N: random_std {r['random_std']:.4g}, "
                  f"mean_bias_rel {r['bias_rel']:+.5f}, spread_rel {r['spread_rel']:.5f}, "
                  f"roughness_rel {r['roughness_rel']:.5f}")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
