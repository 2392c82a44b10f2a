"""The grip-regulation score matrix (issue 7): tables and time plots like seed 000 Figs. 12-13.

Run::

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_regulation.py --out bench_out/regulation

Writes ``load.csv`` (scenario (a): every controller, and ``gsm_pi`` also at the R_y set-point
0.20 as ``gsm_pi_R0.2``, x {mass, torque}), ``pivot.csv``
(scenario (c): every object x seeds 0-2 x {controlled_sliding, ramp}), ``lift.csv``
(scenario (b): the same controllers x {slow, fast}), ``lift_objects.csv`` (scenario (b) with
slipping avoidance: every liftable object x {slow, fast} x seeds 0-2), ``pour.csv``
(scenario (d): every controller, controlled sliding also at seed 002's published margin),
``summary.md`` and PNG plots of grip force (the pads' ground truth and the servo's
estimate), ground-truth minimum grip, load, predicted R_y and slip over time.  About 6 to 12
minutes on one core.  ``--quick`` runs one controller/object per scenario.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from affordance.dataset._io import atomic_write
from affordance.regulation import ScoreTable, controller_spec
from affordance.regulation.lift import LiftScenarioConfig, lift_controller, run_quick_lift
from affordance.regulation.matrix import LOAD_CONTROLLERS, POUR_CONTROLLERS
from affordance.regulation.pour import PourScenarioConfig, pour_controller, run_pouring
from affordance.regulation.scenarios import (
    PIVOT_GRASPS,
    LoadScenarioConfig,
    PivotScenarioConfig,
    run_increasing_load,
    run_pivoting,
)

#: The objects of the per-object quick-lift table (every station object the left hand lifts).
LIFT_OBJECTS = ("uniform_box", "cereal_box", "label_box")

#: The GSM PI's extra row in (a) and (b): seed 000's set-point 0.40 gives 1.4-1.5x the minimum
#: grip by construction (``tests/test_regulation.py::test_gsm_pi_grip_over_the_minimum_follows_
#: its_set_point``); 0.20 is the set-point of the issue's 1.25x goal.
GSM_GOAL_SETPOINT = 0.2
GSM_GOAL_TAG = "gsm_pi_R0.2"


def _plot(run, path: Path, title: str, t0: float) -> None:
    tr = run.trace
    t = tr["t"] - t0
    fig, ax = plt.subplots(4, 1, figsize=(7, 8), sharex=True)
    ax[0].plot(t, tr["gt_grip_N"], label="grip (pads, truth)")
    ax[0].plot(t, tr["grip_measured_N"], ":", lw=0.8, label="grip (servo estimate)")
    ax[0].plot(t, tr["gt_min_grip_N"], "--", label="min grip (truth)")
    ax[0].set_ylabel("N")
    ax[0].legend(loc="upper left")
    ax[1].plot(t, tr["f_t_N"], label="f_t (F/T)")
    ax[1].set_ylabel("N")
    twin = ax[1].twinx()
    twin.plot(t, 1e3 * tr["tau_n_Nm"].abs(), "C3", label="|tau_n| (F/T)")
    twin.set_ylabel("N mm")
    ax[1].legend(loc="upper left")
    twin.legend(loc="upper right")
    ax[2].plot(t, tr["R_y_pred"], label="R_y predicted")
    ax[2].plot(t, tr["gt_R_y"], "--", label="R_y truth")
    ax[2].set_ylim(-0.5, 1.0)
    ax[2].legend(loc="upper left")
    ax[3].plot(t, 1e3 * tr["gt_slip_m"], label="slip (mm)")
    ax[3].plot(t, tr["gt_rotation_rad"], label="rotation (rad)")
    ax[3].set_xlabel("t (s) since the take-over")
    ax[3].legend(loc="upper left")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def _save(table: ScoreTable, path: Path) -> None:
    atomic_write(path, table.to_pandas().to_csv(index=False).encode())


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("bench_out/regulation"))
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args(argv)
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    controllers = ("slip_avoidance", "constant") if args.quick else LOAD_CONTROLLERS

    specs = [(name, name, {}) for name in controllers]  # (tag, controller, settings)
    if not args.quick:  # the GSM PI also at the set-point the 1.25x goal implies
        specs.insert(3, (GSM_GOAL_TAG, "gsm_pi", {"setpoint": GSM_GOAL_SETPOINT}))

    load = ScoreTable()
    base = LoadScenarioConfig()
    for variant in ("mass", "torque"):
        for name, ctrl, settings in specs:
            spec = controller_spec(ctrl, **settings)
            run = run_increasing_load(replace(base, variant=variant), spec)
            load.append(replace(run.result, controller=name))
            _plot(run, out / f"load_{variant}_{name}.png", f"(a) {variant}: {name}", base.settle_s)
            print(f"(a) {variant:6s} {name:18s} held={run.result.held}", flush=True)
    _save(load, out / "load.csv")

    lift = ScoreTable()
    for speed in ("slow", "fast"):
        for name, ctrl, settings in specs:
            cfg = LiftScenarioConfig(speed=speed)
            run = run_quick_lift(cfg, replace(lift_controller(ctrl, cfg), **settings))
            lift.append(replace(run.result, controller=name))
            _plot(run, out / f"lift_{speed}_{name}.png", f"(b) {speed}: {name}", cfg.lift_start_s)
            print(f"(b) {speed:6s} {name:18s} held={run.result.held}", flush=True)
    _save(lift, out / "lift.csv")

    # slipping avoidance on every liftable object, both speeds, three noise seeds
    objects_lift = ScoreTable()
    for obj in () if args.quick else LIFT_OBJECTS:
        for speed in ("slow", "fast"):
            for seed in (0, 1, 2):
                r = run_quick_lift(
                    LiftScenarioConfig(object_name=obj, speed=speed, seed=seed), "slip_avoidance"
                ).result
                objects_lift.append(r)
                print(f"(b) {obj} {speed} seed {seed}: ratio {r.mean_grip_force_ratio:.3f}")
    if not args.quick:
        _save(objects_lift, out / "lift_objects.csv")

    pivot = ScoreTable()
    objects = ("uniform_box",) if args.quick else tuple(PIVOT_GRASPS)
    for release in ("controlled_sliding", "ramp"):
        for obj in objects:
            for seed in (0, 1, 2):
                cfg = PivotScenarioConfig(object_name=obj, release=release, seed=seed)
                run = run_pivoting(cfg)
                pivot.append(run.result)
                if seed == 0:
                    _plot(run, out / f"pivot_{release}_{obj}.png", f"(c) {release}: {obj}",
                          cfg.settle_s)  # fmt: skip
                print(f"(c) {release} {obj} {seed} R_y={run.result.R_y_at_pivot_onset:.3f}")
    _save(pivot, out / "pivot.csv")

    pour = ScoreTable()
    cfg = PourScenarioConfig()
    names = ("controlled_sliding",) if args.quick else POUR_CONTROLLERS
    specs = [(n, pour_controller(n, cfg)) for n in names]  # (tag, the pour's preset)
    specs.insert(1, ("controlled_sliding_m1", controller_spec("controlled_sliding", margin=1.0)))
    for tag, spec in specs:
        run = run_pouring(cfg, spec)
        pour.append(run.result)
        _plot(run, out / f"pour_{tag}.png", f"(d) pour: {tag}", cfg.lift_start_s)
        print(f"(d) pour {tag:22s} rot={run.result.final_rotation_x_rad:.3f}", flush=True)
    _save(pour, out / "pour.csv")

    lines = [f"# Grip regulation scores ({time.perf_counter() - start:.0f} s)", ""]
    for name, table, cols in (
        ("(a) increasing load", load, ["variant", "controller", "held", "dropped", "max_slip_m",
                                       "max_rotation_rad", "mean_grip_force_ratio",
                                       "peak_grip_force_N"]),
        ("(b) quick lift", lift, ["variant", "controller", "held", "dropped", "max_slip_m",
                                  "max_rotation_rad", "mean_grip_force_ratio"]),
        ("(b) quick lift, slip_avoidance by object and seed", objects_lift,
         ["object", "variant", "seed", "held", "dropped", "max_slip_m", "max_rotation_rad",
          "mean_grip_force_ratio"]),
        ("(c) pivoting", pivot, ["object", "variant", "seed", "grip_at_pivot_onset_N",
                                 "tau_n_at_pivot_onset_Nm", "R_y_at_pivot_onset",
                                 "gt_R_y_at_pivot_onset"]),
        ("(d) pouring", pour, ["controller", "variant", "dropped", "max_slip_m",
                               "max_rotation_rad", "final_rotation_x_rad", "on_rim_at_end",
                               "mean_grip_force_N"]),
    ):  # fmt: skip
        text = table.to_pandas()[cols].to_string(index=False, float_format=lambda v: f"{v:.4g}")
        lines += [f"## {name}", "", "```", text, "```", ""]
    atomic_write(out / "summary.md", "\n".join(lines).encode())
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
