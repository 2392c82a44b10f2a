"""The regulation scenarios' tuning, measured: writes docs/experiments/regulation_tuning.md.

Each experiment varies one setting of a scenario preset (the lift's slipping-avoidance
stages, the lever filter, the arm's stiffness, the GSM PI's set-point and grip, the PID's
target, the pour's sliding margin) and tabulates the ground-truth score of every run
(held, mean grip over the minimum, max rotation, max slip).  The constants' docstrings in
:mod:`affordance.regulation.lift`, :mod:`affordance.regulation.pour` and
:mod:`affordance.regulation.controllers` point here instead of recording their histories.
Each experiment rewrites only its own section of the document, stamped with the command and
the commit that produced it, so a table cannot drift from the code it describes::

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_tuning.py --experiment pour_margin
    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_tuning.py --all   # about an hour

``--list`` names the experiments and their runs; ``--out`` writes elsewhere.
"""

from __future__ import annotations

import argparse
import dataclasses as dc
import math
import re
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path

from affordance._datafile import atomic_write_text

REPO = Path(__file__).resolve().parents[1]
DOC = REPO / "docs" / "experiments" / "regulation_tuning.md"
LIFT_OBJECTS = ("uniform_box", "cereal_box", "label_box")
SEEDS = (0, 1, 2)
ARCHIVE = "## Recorded before the benchmark"
"""The heading of the document's archived lab notes (kept last)."""


@dc.dataclass(frozen=True)
class Run:
    """One scenario run of an experiment: what it varies (``setting``) and how to run it."""

    setting: str
    case: str
    seed: int
    run: Callable[[], object]


def _lift(setting: str, controller: str, seeds=SEEDS, objects=LIFT_OBJECTS, **config):
    """Quick-lift runs of the preset of ``controller`` with ``config`` (LiftScenarioConfig
    fields; ``spec`` a function of the preset that varies it), both speeds."""
    from affordance.regulation.lift import LiftScenarioConfig, lift_controller, run_quick_lift

    vary = config.pop("spec", lambda s: s)
    for obj in objects:
        for speed in ("slow", "fast"):
            for seed in seeds:
                cfg = LiftScenarioConfig(object_name=obj, speed=speed, seed=seed, **config)
                spec = vary(lift_controller(controller, cfg))
                yield Run(
                    setting, f"lift {obj} {speed}", seed, lambda c=cfg, s=spec: run_quick_lift(c, s)
                )


def _replace(**kw):
    return lambda spec: dc.replace(spec, **kw)


def _lift_hold() -> Iterator[Run]:
    def hold(**kw):
        return lambda s: dc.replace(s, hold=dc.replace(s.hold, **kw))

    yield from _lift("the preset (10 ms, gated 3 std / 0.1 s)", "slip_avoidance")
    yield from _lift("unfiltered hold", "slip_avoidance", spec=hold(static_filter_s=0.0, gate=None))
    yield from _lift("hold noise allowance 5 std", "slip_avoidance", spec=hold(noise_sigmas=5.0))
    yield from _lift("no peak hold ([Costanzo])", "slip_avoidance", spec=_replace(hold=None))


def _lever_filter() -> Iterator[Run]:
    from affordance.regulation.lift import LIFT_STAGES
    from affordance.regulation.shaping import LeverFilter, with_stage

    for lp in (0.0, 0.003, 0.0075):
        stages = with_stage(LIFT_STAGES, LeverFilter, LeverFilter(lp) if lp > 0.0 else None)
        yield from _lift(f"lever filter {lp * 1e3:g} ms", "slip_avoidance", stages=stages)


def _arm_stiffness() -> Iterator[Run]:
    for scale in (1.0, 2.0, 4.0):
        yield from _lift(
            f"arm stiffness x{scale:g}", "slip_avoidance", objects=("cereal_box", "label_box"),
            arm_stiffness_scale=scale,
        )  # fmt: skip


def _inertia_compensation() -> Iterator[Run]:
    for on in (False, True):
        label = "hand inertia removed" if on else "hand inertia on the wrist (default)"
        yield from _lift(label, "slip_avoidance", inertia_compensation=on)


def _gsm_setpoint() -> Iterator[Run]:
    from affordance.regulation.controller_specs import GsmPISpec
    from affordance.regulation.scenarios import LoadScenarioConfig, run_increasing_load

    for r in (0.4, 0.2, 0.15):
        for variant in ("mass", "torque"):
            cfg = LoadScenarioConfig(variant=variant)
            spec = GsmPISpec(setpoint=r)
            yield Run(
                f"set-point {r:g}",
                f"load {variant}",
                0,
                lambda c=cfg, s=spec: run_increasing_load(c, s),
            )
    for r in (0.4, 0.3, 0.2):
        yield from _lift(
            f"set-point {r:g}",
            "gsm_pi",
            seeds=(0,),
            objects=("uniform_box",),
            spec=_replace(setpoint=r),
        )


def _gsm_grip() -> Iterator[Run]:
    for grip in ("command", "measured"):
        yield from _lift(
            f"R_y at the {grip} grip",
            "gsm_pi",
            seeds=(0,),
            objects=("uniform_box",),
            spec=_replace(grip=grip),
        )


def _pid_target() -> Iterator[Run]:
    from affordance.regulation.controller_specs import PIDSpec
    from affordance.regulation.scenarios import LoadScenarioConfig, run_increasing_load

    for factor in (1.1, 1.3):
        for variant in ("mass", "torque"):
            cfg, spec = LoadScenarioConfig(variant=variant), PIDSpec(target_factor=factor)
            yield Run(
                f"target {factor:g} f_nLS",
                f"load {variant}",
                0,
                lambda c=cfg, s=spec: run_increasing_load(c, s),
            )
        yield from _lift(
            f"target {factor:g} f_nLS",
            "pid",
            seeds=(0,),
            objects=("uniform_box",),
            spec=_replace(target_factor=factor),
        )


def _pour_margin() -> Iterator[Run]:
    from affordance.regulation.controller_specs import ControlledSlidingSpec
    from affordance.regulation.pour import PourScenarioConfig, run_pouring

    for margin in (1.0, 2.0, 3.0):
        cfg, spec = PourScenarioConfig(), ControlledSlidingSpec(margin=margin)
        yield Run(
            f"sliding margin {margin:g}",
            "pour cereal_box",
            0,
            lambda c=cfg, s=spec: run_pouring(c, s),
        )


def _pivot_filter() -> Iterator[Run]:
    """The pivoting runs' wrench filter (PIVOT_WRENCH_FILTER_S): the R_y read at the onset
    with a noiseless sensor (the filter's lag alone) and with noise, seeds 0-2."""
    from affordance.regulation.scenarios import PIVOT_GRASPS, PivotScenarioConfig, run_pivoting

    for tau in (0.01, 0.04, 0.08):
        for noise in (False, True):
            for obj in PIVOT_GRASPS:
                for seed in SEEDS if noise else (0,):
                    cfg = PivotScenarioConfig(
                        object_name=obj, seed=seed, noise=noise, wrench_filter_s=tau
                    )
                    label = f"wrench filter {tau * 1e3:g} ms" + ("" if noise else ", noiseless")
                    yield Run(label, f"pivot {obj}", seed, lambda c=cfg: run_pivoting(c))


#: The torsion noise at the grasp centre the onset fit reads, N m rms (the wrist's datasheet
#: number, affordance.control.slip.WRIST_NOISE_STD_TAU_NM), and the fit's window (samples).
_FIT_NOISE_NM, _FIT_WINDOW = 4.2e-3, 40


def _fit_scatter(tau_s: float, n_trials: int = 4000, seed: int = 0) -> dict:
    """Std of the intercept (at the window's end) of the onset's straight-line fit over
    first-order low-passed white noise (ZOH at 650 Hz), N m: the noise part of the pivoting
    score's error (affordance.regulation.score.pivot_onset)."""
    import numpy as np

    dt = 1.0 / 650.0
    rng = np.random.default_rng(seed)
    n_warm = 0 if tau_s <= 0.0 else int(10 * tau_s / dt)
    x = rng.normal(0.0, _FIT_NOISE_NM, size=(n_trials, n_warm + _FIT_WINDOW))
    if tau_s > 0.0:
        a = math.exp(-dt / tau_s)
        y = np.empty_like(x)
        y[:, 0] = x[:, 0]
        for k in range(1, x.shape[1]):
            y[:, k] = a * y[:, k - 1] + (1.0 - a) * x[:, k]
        x = y
    t = (np.arange(_FIT_WINDOW) - _FIT_WINDOW) * dt  # the onset sample is just after
    coef = np.polyfit(t, x[:, -_FIT_WINDOW:].T, 1)
    return {"intercept_std_mNm": float(coef[1].std() * 1e3)}


def _fit_noise() -> Iterator[Run]:
    for tau in (0.0, 0.01, 0.02, 0.04, 0.08):
        yield Run(f"low-pass {tau * 1e3:g} ms", "filtered white noise", 0,
                  lambda t=tau: _fit_scatter(t))  # fmt: skip


def _creep(tolerance_m_s: float, object_name: str = "uniform_box") -> dict:
    """Rotation rate of an object held at twice its ground-truth minimum grip (its torsional
    load at 50 % of the grasp's limit; noiseless sensor, constant grip) over the last 0.5 s
    of 1 s held, rad/s, with the plant's stiction tolerance ``tolerance_m_s``."""
    import numpy as np

    from affordance.regulation.closed_loop import Phase, Recorder, build_closed_loop
    from affordance.regulation.controller_specs import ConstantSpec
    from affordance.regulation.scenarios import (
        PIVOT_GRASPS,
        _initial_load,
        _models,
        grasp_scenario,
    )
    from affordance.station import object_spec_for

    x = PIVOT_GRASPS[object_name]
    obj = object_spec_for(object_name)
    model, truth = _models(obj, x, None)
    probe = grasp_scenario(object_name, x, 10.0, noise=False, seed=0)
    grip = 2.0 * truth.min_grip_force(*_initial_load(probe, obj.mass_kg))
    scenario = grasp_scenario(object_name, x, grip, noise=False, seed=0,
                              stiction_tolerance_m_s=tolerance_m_s)  # fmt: skip
    loop = build_closed_loop(scenario, [Phase(ConstantSpec(force_N=grip), 0.3)], model,
                             setup_force_N=grip)  # fmt: skip
    rec = Recorder(loop, truth)
    start = time.perf_counter()
    loop.advance(0.3, [rec])
    rec.set_reference()
    loop.advance(1.3, [rec])
    wall = time.perf_counter() - start
    tr = rec.to_pandas()
    late = tr[tr["t"] > 0.8]
    rate = float(np.polyfit(late["t"], late["gt_rotation_x_rad"], 1)[0])
    return {"creep_rad_s": abs(rate), "grip_N": grip, "wall_s": wall}


def _stiction() -> Iterator[Run]:
    for tol in (1e-4, 1e-5, 1e-6):
        yield Run(f"stiction tolerance {tol:g} m/s", "hold uniform_box, load 50 % of limit", 0,
                  lambda t=tol: _creep(t))  # fmt: skip


EXPERIMENTS: dict[str, tuple[str, Callable[[], Iterator[Run]]]] = {
    "lift_hold": ("slipping avoidance's hold stages, quick lift (SLIP_* constants)", _lift_hold),
    "lever_filter": ("the lever term's low-pass, quick lift (LEVER_FILTER_S)", _lever_filter),
    "arm_stiffness": ("the lifting arm's joint stiffness (ARM_STIFFNESS_SCALE)", _arm_stiffness),
    "inertia_compensation": (
        "the hand's inertia removed from the wrench (LiftScenarioConfig.inertia_compensation)",
        _inertia_compensation,
    ),
    "gsm_setpoint": ("the GSM PI's R_y set-point (GsmPISpec.setpoint)", _gsm_setpoint),
    "gsm_grip": ("the grip the GSM PI evaluates R_y at in the lift (LIFT_GSM_GRIP)", _gsm_grip),
    "pid_target": ("the PID baseline's target factor (PID_TARGET_FACTOR)", _pid_target),
    "pour_margin": ("controlled sliding's margin in the pour (POUR_SLIDING_MARGIN)", _pour_margin),
    "pivot_filter": ("the pivoting runs' wrench filter (PIVOT_WRENCH_FILTER_S)", _pivot_filter),
    "pivot_fit_noise": ("the onset fit's noise scatter by low-pass (PIVOT_WRENCH_FILTER_S)",
                        _fit_noise),
    "stiction": ("the plant's stiction tolerance (STICTION_TOLERANCE_M_S)", _stiction),
}  # fmt: skip

#: Experiments whose table is not the score table: ``(header cells, row cells of a run and
#: its result)``.
_COLUMNS: dict[str, tuple[list[str], Callable]] = {
    "pivot_filter": (
        ["setting", "scenario", "seed", "R_y at onset", "R_y truth", "error"],
        lambda run, r: [run.setting, run.case, str(run.seed), f"{r.R_y_at_pivot_onset:+.3f}",
                        f"{r.gt_R_y_at_pivot_onset:+.3f}",
                        f"{r.R_y_at_pivot_onset - r.gt_R_y_at_pivot_onset:+.3f}"],
    ),
    "pivot_fit_noise": (
        ["setting", "scenario", "intercept std, mN m"],
        lambda run, r: [run.setting, run.case, f"{r['intercept_std_mNm']:.2f}"],
    ),
    "stiction": (
        ["setting", "scenario", "grip N", "creep rad/s", "wall s"],
        lambda run, r: [run.setting, run.case, f"{r['grip_N']:.2f}", f"{r['creep_rad_s']:.2e}",
                        f"{r['wall_s']:.1f}"],
    ),
}  # fmt: skip


def _row(run: Run, result) -> str:
    r = result
    turned = "" if math.isnan(r.final_rotation_x_rad) else f"{r.final_rotation_x_rad:.3f}"
    return (
        f"| {run.setting} | {run.case} | {run.seed} | {'yes' if r.held else 'no'} | "
        f"{'yes' if r.dropped else 'no'} | {r.mean_grip_force_ratio:.3f} | "
        f"{r.max_rotation_rad:.3f} | {r.max_slip_m * 1e3:.3f} | {turned} |"
    )


def measure(name: str, *, progress: bool = True) -> str:
    """The section of experiment ``name``: its stamp and table (runs it)."""
    title, runs = EXPERIMENTS[name]
    commit = (
        subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], cwd=REPO, capture_output=True, text=True
        ).stdout.strip()
        or "unknown"
    )
    dirty = subprocess.run(["git", "status", "--porcelain", "--", "affordance"], cwd=REPO,
                           capture_output=True, text=True).stdout.strip()  # fmt: skip
    start = time.perf_counter()
    rows = []
    head_cells, cells = _COLUMNS.get(name, (None, None))
    for run in runs():
        out = run.run()
        result = getattr(out, "result", out)
        rows.append(
            _row(run, result) if cells is None else "| " + " | ".join(cells(run, result)) + " |"
        )
        if progress:
            print(rows[-1], flush=True)
    stamp = (
        f"Written by `python benchmarks/bench_tuning.py --experiment {name}` at commit "
        f"`{commit}`{' (with uncommitted changes to affordance/)' if dirty else ''}, "
        f"{len(rows)} runs in {time.perf_counter() - start:.0f} s."
    )
    head = (
        "| setting | scenario | seed | held | dropped | mean grip / min | max rotation rad "
        "| max slip mm | object turned rad |"
    )
    n_cols = 9
    if head_cells is not None:
        head, n_cols = "| " + " | ".join(head_cells) + " |", len(head_cells)
    return "\n".join([f"## {name}: {title}", "", stamp, "", head, "|---" * n_cols + "|", *rows])


def _markers(name: str) -> tuple[str, str]:
    return f"<!-- bench_tuning:{name} begin -->", f"<!-- bench_tuning:{name} end -->"


def write_section(doc: Path, name: str, section: str) -> None:
    """Replace (or append) experiment ``name``'s marked section of ``doc``, atomically."""
    begin, end = _markers(name)
    text = doc.read_text() if doc.exists() else ""
    block = f"{begin}\n{section}\n{end}"
    pattern = re.compile(re.escape(begin) + r".*?" + re.escape(end), re.S)
    if pattern.search(text):
        text = pattern.sub(lambda _: block, text)
    elif ARCHIVE in text:  # new sections go before the archived lab notes
        head, tail = text.split(ARCHIVE, 1)
        text = head.rstrip() + "\n\n" + block + "\n\n" + ARCHIVE + tail
    else:
        text = text.rstrip() + "\n\n" + block + "\n"
    atomic_write_text(doc, text)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--experiment", action="append", choices=sorted(EXPERIMENTS), default=[])
    parser.add_argument("--all", action="store_true", help="every experiment")
    parser.add_argument("--list", action="store_true", help="name the experiments and runs")
    parser.add_argument("--out", type=Path, default=DOC)
    args = parser.parse_args(argv)
    if args.list:
        for name, (title, runs) in EXPERIMENTS.items():
            print(f"{name}: {title}: {sum(1 for _ in runs())} runs")
        return 0
    names = sorted(EXPERIMENTS) if args.all else args.experiment
    if not names:
        parser.error("give --experiment NAME, --all or --list")
    for name in names:
        write_section(args.out, name, measure(name))
        print(f"wrote {name} into {args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
