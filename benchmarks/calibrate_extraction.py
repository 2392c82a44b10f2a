"""Calibrate the slip extraction's error budget on a reference object (the uniform box).

A lab characterizes its procedure once on an object of known friction: replicate episodes at a
few grasp poses give the *random* error of an extracted slip value (the spread of replicates:
sensor noise through the extraction, plus everything else that changes from episode to
episode), and their mean against the known limits gives the procedure's *systematic* error
(its bias).  Here the reference is ``uniform_box`` on the simulated station and the known
limits are the simulated world's own (:func:`affordance.station.truth.simulated_slip_limits`).
The numbers become the defaults of :data:`affordance.pipeline.noise.CALIBRATION`.

Run (about 6 min on 2 cores; writes ``docs/experiments/extraction_noise.md``)::

    .venv/bin/python benchmarks/calibrate_extraction.py [--replicates 4] [--workers 2]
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
from affordance.station.objects import get_object
from affordance.station.truth import measure_contact_patch, simulated_slip_limits

POSES_M = (-0.06, -0.02, 0.03, 0.08, 0.12)
PROCEDURES = {"sliding": "f_slip_N", "pushing": "tau_slip_Nm", "rotating": "tau_slip_Nm"}
OUT = Path(__file__).resolve().parents[1] / "docs" / "experiments" / "extraction_noise.md"


def campaign(replicates: int, grip_N: float, seed: int) -> CampaignConfig:
    poses = tuple(x for x in POSES_M for _ in range(replicates))
    designs = tuple(
        DesignConfig(procedure=p, count=len(poses), layout="list", pose_x_m=poses)
        for p in PROCEDURES
    )
    return CampaignConfig(
        object="uniform_box", seed=seed, grip_force_N=grip_N, designs=designs, source="<cal>"
    )


def measure(replicates: int, grip_N: float, workers: int, seed: int) -> list[dict]:
    """One row per procedure: replicate std, bias against the simulated world's limits."""
    with tempfile.TemporaryDirectory() as tmp:
        run_campaign(campaign(replicates, grip_N, seed), Path(tmp) / "d", workers=workers,
                     progress=False)  # fmt: skip
        events = load(Path(tmp) / "d").to_pandas()
    spec = get_object("uniform_box")
    patch = measure_contact_patch("uniform_box", grip_N, pad=LEFT_HAND.sphere_pad)
    rows = []
    for proc, col in PROCEDURES.items():
        ev = events[(events["procedure"] == proc) & (events["status"] == "completed")]
        x, y = ev["pose_x_m"].to_numpy(float), ev[col].to_numpy(float)
        f_true, t_true = simulated_slip_limits(spec, x, grip_N, patch)
        truth = np.asarray(f_true if col == "f_slip_N" else t_true, float)
        groups = [y[np.isclose(x, p)] for p in POSES_M]
        within = np.concatenate([g - g.mean() for g in groups if g.size > 1])
        dof = sum(g.size - 1 for g in groups if g.size > 1)
        rel = y / truth - 1.0
        pose_bias = [
            float(np.mean(rel[np.isclose(x, p)])) for p in POSES_M if np.isclose(x, p).any()
        ]
        rows.append({
            "procedure": proc, "grip_N": grip_N, "n": int(y.size),
            "n_failed": int(((events["procedure"] == proc) & (events["status"] != "completed"))
                            .sum()),
            "random_std": float(np.sqrt(np.sum(within**2) / dof)), "dof": int(dof),
            "random_rel": float(np.sqrt(np.sum(within**2) / dof) / np.mean(truth)),
            "bias_rel": float(np.mean(rel)), "max_abs_rel": float(np.max(np.abs(rel))),
            "bias_rms_rel": float(np.sqrt(np.mean(np.square(pose_bias)))),
            "rms_rel": float(np.sqrt(np.mean(rel**2))),
        })  # fmt: skip
    return rows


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


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--replicates", type=int, default=4)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--grip", type=float, nargs="+", default=[25.0, 10.0])
    ap.add_argument("--seed", type=int, default=101)
    ap.add_argument("--out", type=Path, default=OUT)
    args = ap.parse_args(argv)
    rows = [r for g in args.grip for r in measure(args.replicates, g, args.workers, args.seed)]
    rows += measure_pushes(args.replicates + 1, max(args.grip), args.workers, args.seed)
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                            text=True, cwd=Path(__file__).parent).stdout.strip()  # fmt: skip
    lines = [
        "# Extraction error budget on the reference object (uniform box)",
        "",
        f"Written by `python benchmarks/calibrate_extraction.py --replicates {args.replicates} "
        f"--grip {' '.join(f'{g:g}' for g in args.grip)} --seed {args.seed}` at commit "
        f"`{commit}`. Poses {list(POSES_M)} m, {args.replicates} replicate episodes each "
        "(different sensor-noise seeds); truth: the simulated world's limits from the pads' "
        "contact patch (`affordance.station.truth`).  `random_*`: pooled within-pose std of "
        "the replicates; `bias_rel`: mean of value / truth - 1; `max_abs_rel`: largest "
        "relative error of one episode; `pose bias rms`: RMS over the poses of the replicates' "
        "mean relative error (the systematic part, pose by pose); `rms rel`: RMS relative "
        "error of one episode.  Test pushes (torque pushes at -0.03, 0, 0.03 m): the onset "
        "wrench against the simulator's at its slip (`random std` is then relative).",
        "",
        "| procedure | grip N | n | failed | random std | dof | random rel | bias rel "
        "| pose bias rms | rms rel | max abs rel |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['procedure']} | {r['grip_N']:g} | {r['n']} | {r['n_failed']} | "
            f"{r['random_std']:.3g} | {r['dof']} | {100 * r['random_rel']:.3f} % | "
            f"{100 * r['bias_rel']:+.3f} % | {100 * r['bias_rms_rel']:.3f} % | "
            f"{100 * r['rms_rel']:.3f} % | {100 * r['max_abs_rel']:.3f} % |"
        )
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
