"""The grip-regulation score matrix (issue 7): tables and time plots like [Bogaard] Figs. 12-13.

Run::

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_regulation.py --out bench_out/regulation

Writes ``load.csv`` (scenario (a): every controller, and ``gsm_pi`` also at the R_y set-point
0.20 as ``gsm_pi_R0.2``, x {mass, torque}), ``pivot.csv``
(scenario (c): every object x seeds 0-2 x {controlled_sliding, ramp}), ``lift.csv``
(scenario (b): the same controllers x {slow, fast}), ``lift_objects.csv`` (scenario (b) with
slipping avoidance: every liftable object x {slow, fast} x seeds 0-2), ``pour.csv``
(scenario (d): every controller, controlled sliding also at [Costanzo]'s published margin),
``summary.md`` and PNG plots of grip force (the pads' ground truth and the servo's
estimate), ground-truth minimum grip, load, predicted R_y and slip over time.  About 6 to 12
minutes on one core.  ``--quick`` runs one controller/object per scenario.  The full matrix
rewrites docs/REGULATION.md's tables between their markers, stamped with the command and the
commit (``--docs PATH`` for another copy, also with ``--quick``; ``--no-docs``).
"""

from __future__ import annotations

import argparse
import sys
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

#: The GSM PI's extra row in (a) and (b): [Bogaard]'s set-point 0.40 gives 1.4-1.5x the minimum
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


#: docs/REGULATION.md's matrix, table by table (between their markers).
DOCS = Path(__file__).resolve().parents[1] / "docs" / "REGULATION.md"
DOC_TABLES = ("regulation-load", "regulation-lift", "regulation-lift-objects",
              "regulation-pivot", "regulation-pour")  # fmt: skip


def _cell(r) -> str:
    """A matrix cell: mean grip over the minimum, the rotation where it shows, a drop."""
    if r.dropped:
        return "drops"
    out = f"{r.mean_grip_force_ratio:.2f}x"
    if r.max_rotation_rad >= 0.005:
        out += f", {r.max_rotation_rad:.3f} rad"
    if r.max_slip_m >= 1e-3:
        out += f", slip {1e3 * r.max_slip_m:.1f} mm"
    return out


def _grid(df, columns) -> list[list]:
    names = list(dict.fromkeys(df["controller"]))
    rows = []
    for name in names:
        row = [name]
        for col in columns:
            hit = df[(df["controller"] == name) & (df["variant"] == col)]
            row.append(_cell(hit.iloc[0]) if len(hit) else "")
        rows.append(row)
    return rows


def _span(values, fmt: str) -> str:
    lo, hi = min(values), max(values)
    return format(lo, fmt) if format(lo, fmt) == format(hi, fmt) else f"{lo:{fmt}}-{hi:{fmt}}"


def matrix_tables(load, lift, objects_lift, pivot, pour) -> dict[str, str]:
    """The matrix's markdown tables from the five score tables (pandas; an empty one gives
    no table)."""
    from affordance._doctable import markdown_table

    out = {}
    if len(load):
        out["regulation-load"] = markdown_table(["controller", "mass", "torque"],
                                                _grid(load, ("mass", "torque")))  # fmt: skip
    if len(lift):
        out["regulation-lift"] = markdown_table(["controller", "slow", "fast"],
                                                _grid(lift, ("slow", "fast")))  # fmt: skip
    if len(objects_lift):
        rows = []
        for obj, g in objects_lift.groupby("object", sort=False):
            row = [obj]
            for speed in ("slow", "fast"):
                h = g[g["variant"] == speed]
                drops = int(h["dropped"].sum())
                cell = f"{_span(h['mean_grip_force_ratio'], '.2f')}x"
                if h["max_rotation_rad"].max() >= 0.005:
                    cell += f", up to {h['max_rotation_rad'].max():.3f} rad"
                row.append(cell + (f", {drops} drop(s)" if drops else ""))
            rows.append(row)
        out["regulation-lift-objects"] = markdown_table(["object", "slow", "fast"], rows)
    if len(pivot):
        rows = [[obj, rel, _span(g["R_y_at_pivot_onset"], "+.3f"),
                 _span(g["gt_R_y_at_pivot_onset"], "+.3f")]
                for (obj, rel), g in pivot.groupby(["object", "variant"], sort=False)]  # fmt: skip
        out["regulation-pivot"] = markdown_table(
            ["object", "release", "R_y at onset (seeds)", "R_y truth"], rows)  # fmt: skip
    if len(pour):
        rows = [[r.controller, "yes" if r.dropped else "no", f"{1e3 * r.max_slip_m:.2f}",
                 f"{r.final_rotation_x_rad:.3f}", r.on_rim_at_end]
                for r in pour.itertuples(index=False)]  # fmt: skip
        out["regulation-pour"] = markdown_table(
            ["controller", "dropped", "max slip, mm", "final rotation, rad", "on rim at end"], rows
        )  # fmt: skip
    return out


def _load_runs(specs, out: Path) -> ScoreTable:
    """(a): every controller spec x {mass, torque}."""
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
    return load


def _lift_runs(specs, out: Path) -> ScoreTable:
    """(b): every controller spec (the lift's presets) x {slow, fast}."""
    lift = ScoreTable()
    for speed in ("slow", "fast"):
        for name, ctrl, settings in specs:
            cfg = LiftScenarioConfig(speed=speed)
            run = run_quick_lift(cfg, replace(lift_controller(ctrl, cfg), **settings))
            lift.append(replace(run.result, controller=name))
            _plot(run, out / f"lift_{speed}_{name}.png", f"(b) {speed}: {name}", cfg.lift_start_s)
            print(f"(b) {speed:6s} {name:18s} held={run.result.held}", flush=True)
    _save(lift, out / "lift.csv")
    return lift


def _lift_object_runs(objects, out: Path) -> ScoreTable:
    """(b) with slipping avoidance on each of ``objects``, both speeds, three noise seeds."""
    table = ScoreTable()
    for obj in objects:
        for speed in ("slow", "fast"):
            for seed in (0, 1, 2):
                r = run_quick_lift(
                    LiftScenarioConfig(object_name=obj, speed=speed, seed=seed), "slip_avoidance"
                ).result
                table.append(r)
                print(f"(b) {obj} {speed} seed {seed}: ratio {r.mean_grip_force_ratio:.3f}")
    if objects:
        _save(table, out / "lift_objects.csv")
    return table


def _pivot_runs(objects, out: Path) -> ScoreTable:
    """(c): each object x seeds 0-2 x {controlled_sliding, ramp}."""
    pivot = ScoreTable()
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
    return pivot


def _pour_runs(names, out: Path) -> ScoreTable:
    """(d): the pour's preset of each controller, and controlled sliding at margin 1."""
    pour = ScoreTable()
    cfg = PourScenarioConfig()
    specs = [(n, pour_controller(n, cfg)) for n in names]  # (tag, the pour's preset)
    specs.insert(1, ("controlled_sliding_m1", controller_spec("controlled_sliding", margin=1.0)))
    for tag, spec in specs:
        run = run_pouring(cfg, spec)
        pour.append(run.result)
        pour.results[-1] = replace(run.result, controller=tag)  # the margin tells them apart
        _plot(run, out / f"pour_{tag}.png", f"(d) pour: {tag}", cfg.lift_start_s)
        print(f"(d) pour {tag:22s} rot={run.result.final_rotation_x_rad:.3f}", flush=True)
    _save(pour, out / "pour.csv")
    return pour


def _summary(path: Path, seconds: float, load, lift, objects_lift, pivot, pour) -> None:
    lines = [f"# Grip regulation scores ({seconds:.0f} s)", ""]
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
    atomic_write(path, "\n".join(lines).encode())


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("bench_out/regulation"))
    parser.add_argument("--quick", action="store_true")
    parser.add_argument(
        "--docs",
        type=Path,
        default=None,
        help="document whose matrix tables to rewrite (default: "
        "docs/REGULATION.md for the full matrix, none with --quick)",
    )
    parser.add_argument("--no-docs", action="store_true", help="do not write the tables")
    args = parser.parse_args(argv)
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    controllers = ("slip_avoidance", "constant") if args.quick else LOAD_CONTROLLERS
    specs = [(name, name, {}) for name in controllers]  # (tag, controller, settings)
    if not args.quick:  # the GSM PI also at the set-point the 1.25x goal implies
        specs.insert(3, (GSM_GOAL_TAG, "gsm_pi", {"setpoint": GSM_GOAL_SETPOINT}))
    tables = (
        _load_runs(specs, out),
        _lift_runs(specs, out),
        _lift_object_runs(() if args.quick else LIFT_OBJECTS, out),
        _pivot_runs(("uniform_box",) if args.quick else tuple(PIVOT_GRASPS), out),
        _pour_runs(("controlled_sliding",) if args.quick else POUR_CONTROLLERS, out),
    )
    _summary(out / "summary.md", time.perf_counter() - start, *tables)
    print(f"wrote {out}")
    docs = args.docs if args.docs is not None else (None if args.quick else DOCS)
    if docs is not None and not args.no_docs:
        from affordance._doctable import write_tables

        text = matrix_tables(*(t.to_pandas() for t in tables))
        argv_text = " ".join(sys.argv[1:] if argv is None else argv)
        command = f"python benchmarks/bench_regulation.py {argv_text}".strip()
        print(f"wrote {write_tables(docs, text, command=command)}")


if __name__ == "__main__":
    main()
