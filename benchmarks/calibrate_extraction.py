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
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from affordance.campaign import CampaignConfig, DesignConfig, run_campaign
from affordance.dataset import load
from affordance.station.hardware import LEFT_HAND
from affordance.station.objects import object_spec_for
from affordance.station.profiles import load_profile, write_object
from affordance.station.truth import measure_contact_patch, simulated_slip_limits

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


def object_ref(name: str, tmp: Path) -> str:
    """A shipped object's name, or the sidecar of a calibration profile written to ``tmp``."""
    src = ROOT / "benchmarks" / "calibration_objects" / f"{name}.yaml"
    if not src.exists():
        return name
    write_object(load_profile(src), tmp / "objects")
    return str(tmp / "objects" / f"{name}.yaml")


def per_pose(obj: str, poses, replicates: int, grip_N: float, workers: int, seed: int):
    """Per procedure: ``([(pose, replicate values, their truths), ...], failed count)``."""
    designs = tuple(
        DesignConfig(procedure=p, count=len(poses) * replicates, layout="list",
                     pose_x_m=tuple(x for x in poses for _ in range(replicates)))
        for p in PROCEDURES
    )  # fmt: skip
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        ref = object_ref(obj, Path(tmp))
        cfg = CampaignConfig(object=ref, seed=seed, grip_force_N=grip_N, designs=designs,
                             source="<cal>")  # fmt: skip
        run_campaign(cfg, Path(tmp) / "d", workers=workers, progress=False)
        events = load(Path(tmp) / "d").to_pandas()
        spec = object_spec_for(ref)
        patch = measure_contact_patch(ref, grip_N, pad=LEFT_HAND.sphere_pad)
        for proc, col in PROCEDURES.items():
            sel = events["procedure"] == proc
            ev = events[sel & (events["status"] == "completed")]
            x, y = ev["pose_x_m"].to_numpy(float), ev[col].to_numpy(float)
            f_true, t_true = simulated_slip_limits(spec, x, grip_N, patch)
            truth = np.asarray(f_true if col == "f_slip_N" else t_true, float)
            groups = [(p, y[np.isclose(x, p)], truth[np.isclose(x, p)]) for p in poses]
            out[proc] = ([g for g in groups if g[1].size], int(sel.sum() - len(ev)))
    return out


def summarize(proc: str, grip_N: float, obj: str, groups, n_failed: int) -> dict:
    """Replicate std (value units and relative), the RMS over poses of the replicates' mean
    relative error (``bias_rms_rel``: the systematic part, with the random part's ``s / sqrt
    r`` still in it: an upper estimate) and that net of the random part (``sqrt(mean(m_p^2)
    - s_rel^2 / r)``), the RMS and largest relative error of one episode."""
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
        "random_rel": s / truth, "bias_rel": float(np.mean(rel)),
        "bias_rms_rel": float(np.sqrt(np.mean(means**2))), "reps": reps,
        "rms_rel": float(np.sqrt(np.mean(rel**2))),
        "max_abs_rel": float(np.max(np.abs(rel))), "_within": within, "_means": means,
    }  # fmt: skip


def _net(mean_sq: float, random_rel: float, reps: float) -> float:
    return float(np.sqrt(max(mean_sq - random_rel**2 / reps, 0.0)))


def pooled(rows: list[dict]) -> dict:
    """Every reference's poses together: the numbers :data:`CALIBRATION` takes."""
    within = np.concatenate([r["_within"] for r in rows])
    means = np.concatenate([r["_means"] for r in rows])
    dof = sum(r["dof"] for r in rows)
    random_rel = float(np.sqrt(np.mean([r["random_rel"] ** 2 for r in rows])))
    return {**rows[0], "object": "pooled", "n": sum(r["n"] for r in rows),
            "n_failed": sum(r["n_failed"] for r in rows), "n_poses": int(means.size),
            "random_std": float(np.sqrt(np.sum(within**2) / dof)), "dof": dof,
            "random_rel": random_rel,
            "bias_rel": float(np.mean([r["bias_rel"] for r in rows])),
            "bias_rms_rel": float(np.sqrt(np.mean(means**2))),
            "rms_rel": float(np.sqrt(np.mean([r["rms_rel"] ** 2 for r in rows]))),
            "max_abs_rel": max(r["max_abs_rel"] for r in rows), "_means": means}  # fmt: skip


def measure(replicates: int, grip_N: float, workers: int, seed: int) -> list[dict]:
    """One row per (reference, procedure) and a pooled row per procedure."""
    by_proc: dict[str, list[dict]] = {p: [] for p in PROCEDURES}
    for obj, poses in REFERENCES.items():
        for proc, (groups, n_failed) in per_pose(obj, poses, replicates, grip_N, workers,
                                                  seed).items():  # fmt: skip
            by_proc[proc].append(summarize(proc, grip_N, obj, groups, n_failed))
    return [r for rows in by_proc.values() for r in (*rows, pooled(rows))]


def measure_pushes(replicates: int, grip_N: float, workers: int, seed: int) -> list[dict]:
    """Test pushes (torque pushes, combined loads): the onset wrench against the simulator's
    (``gt_f_t_star_N``, ``gt_tau_n_star_Nm``): the random error of a test push's reading."""
    from affordance.procedures import EpisodeOptions

    poses = tuple(x for x in (-0.03, 0.0, 0.03) for _ in range(replicates))
    design = DesignConfig(procedure="test_push", count=len(poses), layout="list", pose_x_m=poses)
    cfg = CampaignConfig(object="uniform_box", seed=seed, grip_force_N=grip_N,
                         designs=(design,), source="<cal>")  # fmt: skip
    with tempfile.TemporaryDirectory() as tmp:
        run_campaign(cfg, Path(tmp) / "d", workers=workers, progress=False,
                     options=EpisodeOptions(test_push_force_share=0.0))  # fmt: skip
        ev = load(Path(tmp) / "d").to_pandas()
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
    net = _net(float(np.mean(r["_means"] ** 2)), r["random_rel"], r["reps"])
    return (
        f"| {r['object']} | {r['procedure']} | {r['grip_N']:g} | {r['n']} | {r['n_failed']} | "
        f"{r['random_std']:.3g} | {r['dof']} | {100 * r['random_rel']:.3f} % | "
        f"{100 * r['bias_rel']:+.3f} % | {100 * r['bias_rms_rel']:.3f} % | {100 * net:.3f} % | "
        f"{100 * r['rms_rel']:.3f} % | {100 * r['max_abs_rel']:.3f} % |"
    )


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--replicates", type=int, default=2)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--grip", type=float, nargs="+", default=[25.0, 10.0])
    ap.add_argument("--seed", type=int, default=101)
    ap.add_argument("--out", type=Path, default=OUT)
    args = ap.parse_args(argv)
    rows = [r for g in args.grip for r in measure(args.replicates, g, args.workers, args.seed)]
    pushes = measure_pushes(args.replicates + 2, max(args.grip), args.workers, args.seed)
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                            text=True, cwd=ROOT).stdout.strip()  # fmt: skip
    dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                           capture_output=True, text=True, cwd=ROOT).stdout.strip()  # fmt: skip
    refs = "; ".join(f"`{o}` at {list(p)} m" for o, p in REFERENCES.items())
    lines = [
        "# Extraction error budget on the reference objects",
        "",
        f"Written by `python benchmarks/calibrate_extraction.py --replicates {args.replicates} "
        f"--grip {' '.join(f'{g:g}' for g in args.grip)} --seed {args.seed}` at commit "
        f"`{commit}`{' (with uncommitted changes)' if dirty else ''}.  References: {refs} "
        f"({args.replicates} replicate episodes per pose, other sensor-noise seeds; the "
        "textured ones from `benchmarks/calibration_objects/`, not in the object suite); "
        "truth: the simulated world's limits from the pads' contact patch "
        "(`affordance.station.truth`).  `random_*`: pooled within-pose std of the "
        "replicates; `bias_rel`: mean of value / truth - 1; `pose bias rms`: RMS over the "
        "poses of the replicates' mean relative error (the systematic part, pose by pose, "
        "with the replicates' random part `s / sqrt r` still in it: `CALIBRATION`'s "
        "`bias_rel` is the pooled row's); `net`: the same less the random part; "
        "`rms rel`: RMS relative error of one episode; `max abs rel`: the largest.  Test "
        "pushes (torque pushes at -0.03, 0, 0.03 m on the uniform box): the onset wrench "
        "against the simulator's at its slip (`random std` is then relative).",
        "",
        "| object | procedure | grip N | n | failed | random std | dof | random rel | bias rel "
        "| pose bias rms | net | rms rel | max abs rel |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    lines += [_row(r) for r in rows]
    lines += [_row({**r, "object": "uniform_box", "_means": np.array([r["bias_rel"]]),
                    "reps": float(r["n"])}) for r in pushes]  # fmt: skip
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
