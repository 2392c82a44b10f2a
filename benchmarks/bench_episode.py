"""Speed and accuracy of one training episode in the dual-arm station.

Run: ``.venv/bin/python benchmarks/bench_episode.py`` (speed table and profile, written into
docs/PERFORMANCE.md between its table markers, stamped with the command and the commit;
``--docs PATH`` for another copy, ``--no-docs`` to print only), add
``--accuracy`` for the per-procedure accuracy table (several seeds and poses), ``--fast``
to include the level-1 pad mesh, ``--floor`` for the engine's ceiling (Drake stepping the
minimal rig with no Python per step).

Speed: the real-time factor (simulated s / wall s of the stepping loop) of a sliding
episode in the full dual-arm station (:func:`affordance.procedures.run_episode`) and of
the same slide (grip 10 N, 15 mm/s, the same simulated time, stick/slip law, 650 Hz F/T)
in the minimal two-pad rig (:mod:`affordance.world.rig`), side by side, medians of
``--repeats`` runs; CPU-time RTFs too (steadier when other jobs share the cores), and the
whole episode's wall time (build + simulate + extract).  The profile splits one station
episode into building, plant stepping, Python systems and post-processing.
"""

from __future__ import annotations

import argparse
import cProfile
import os
import pstats
import statistics
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np

DOCS = Path(__file__).resolve().parents[1] / "docs" / "PERFORMANCE.md"


def _spec(procedure="sliding", obj="box", x=0.0, f=10.0, seed=0):
    from affordance.campaign.design import EpisodeSpec

    return EpisodeSpec(f"{procedure}-bench", procedure, obj, x, 0.0, 0.0, f, seed)


def station_slide(fast: bool = False) -> dict:
    """One sliding episode in the station: RTFs and wall times."""
    from affordance.procedures import EpisodeOptions, run_episode

    c0 = time.process_time()
    out = run_episode(_spec(), options=EpisodeOptions(fast_pad_mesh=fast))
    cpu = time.process_time() - c0
    return {
        "rtf": out.real_time_factor,
        "rtf_cpu_loop": out.cpu_real_time_factor,
        "wall_episode_s": out.wall_time_s,
        "cpu_episode_s": cpu,
        "sim_s": out.sim_time_s,
        "f_slip_N": out.record.f_slip_N,
        "gt_f_slip_N": out.record.gt_f_slip_N,
    }


def rig_slide(sim_s: float) -> dict:
    """The same slide in the minimal two-pad rig (same grip, speed, simulated time)."""
    from affordance.sim.pads import SpherePad
    from affordance.world.rig import RigConfig, run_rig

    k = 2 * 10.0 / (0.02 * 0.3)
    config = RigConfig(
        motion="slide",
        grip_force_N=10.0,
        mu_static=0.8,
        mu_kinetic=0.6,
        pad=SpherePad(),
        slide_speed_m_s=0.015,
        bushing_stiffness_N_per_m=k,
        bushing_damping_N_s_per_m=2.8 * np.sqrt(k * 0.1),
        duration_s=max(sim_s - 0.12, 0.1),
        log_truth=True,
    )
    c0 = time.process_time()
    t0 = time.perf_counter()
    r = run_rig(config)
    return {
        "rtf": r.real_time_factor,
        "rtf_cpu_loop": r.sim_time_s / r.cpu_time_s,
        "wall_episode_s": time.perf_counter() - t0,
        "cpu_episode_s": time.process_time() - c0,
        "sim_s": r.sim_time_s,
    }


def station_drake_only(sim_s: float) -> tuple[float, float]:
    """The station's own diagram of the sliding episode (both arms, the slide plan, both
    hands closed at 10 N) stepped by Drake alone for ``sim_s``: one ``AdvanceTo``, no
    stick/slip law, no observers, no F/T or truth record.  Returns (RTF wall, RTF CPU): what
    the station's stepping loop would reach with no Python at all."""
    from affordance.procedures import EpisodeOptions
    from affordance.procedures._common import EpisodeWorld, make_scenario
    from affordance.station import plan_line
    from affordance.world import advance

    o = EpisodeOptions()
    scenario, spec = make_scenario("box", 0.0, 0.0, 0.0, noise=True, seed=0, fast_pad_mesh=False)

    def plans(station, probe):
        y_H = station.X_WH(probe, "left").rotation().matrix()[:, 1].copy()
        return {"left": plan_line(station, "left", probe, y_H, o.slide_speed_m_s, o.slide_max_s,
                                  start_time_s=o.act_start_s, ramp_s=o.ramp_s)}  # fmt: skip

    world = EpisodeWorld(scenario, spec, plans, options=o)
    for side, force in (("right", o.right_grip_force_N), ("left", 10.0)):
        world.station.grip(world.root, side, force)
    world.simulator.Initialize()
    c0, t0 = time.process_time(), time.perf_counter()
    stats = advance(world.simulator, None, sim_s, dt=world.plant.time_step())
    cpu, wall = time.process_time() - c0, time.perf_counter() - t0
    return stats.sim_time_s / wall, stats.sim_time_s / cpu


def rig_drake_only(pad=None, *, ft_sensor: bool = True) -> tuple[float, float]:
    """The engine's ceiling, once: the minimal two-pad rig (10 N slide, 1.8 s) stepped by
    one ``AdvanceTo`` (no stick/slip law, no ground-truth logging, no step loop) with ``pad``
    (default the level-2 ``SpherePad``).  ``ft_sensor``: with the rig's wrist F/T sensor
    systems, whose Python callbacks run in every step (the ceiling as docs/PERFORMANCE.md
    has defined it); False: Drake alone, no Python at all.  Returns (RTF wall, RTF CPU)."""
    from affordance.sim.pads import SpherePad
    from affordance.world.rig import RigConfig, run_rig

    k = 2 * 10.0 / (0.02 * 0.3)
    config = RigConfig(
        motion="slide", grip_force_N=10.0, mu_static=0.8, mu_kinetic=0.6,
        pad=SpherePad() if pad is None else pad, slide_speed_m_s=0.015,
        bushing_stiffness_N_per_m=k, bushing_damping_N_s_per_m=2.8 * np.sqrt(k * 0.1),
        duration_s=1.8, log_truth=False, stick_slip=False, ft_sensor=ft_sensor,
    )  # fmt: skip
    r = run_rig(config)
    return r.real_time_factor, r.sim_time_s / r.cpu_time_s


def floor_table(repeats: int, sim_s: float = 1.92) -> list[list]:
    """The engine's ceiling (:func:`rig_drake_only`) at the level-2 (default) and level-1
    pad mesh: no station episode can beat these RTFs.  The last row is the station's own
    diagram stepped the same way (:func:`station_drake_only`, ``sim_s`` simulated): the
    ceiling of the station's loop.  Medians of ``repeats``."""
    from affordance.sim.pads import SpherePad

    print(f"\nEngine ceiling: Drake stepping only, 10 N slide; medians of {repeats}")
    print(f"{'':24s} {'RTF wall':>9s} {'RTF cpu':>8s} {'ms/step':>8s}")
    cases = (
        ("level 2 (default)", lambda: rig_drake_only(SpherePad())),
        ("level 1 (fast)", lambda: rig_drake_only(SpherePad.fast())),
        ("level 2, no F/T systems (Drake alone)", lambda: rig_drake_only(ft_sensor=False)),
        ("station, level 2 (its own diagram)", lambda: station_drake_only(sim_s)),
    )
    table = []
    for name, run in cases:
        runs = [run() for _ in range(repeats)]
        rtf = statistics.median(x[0] for x in runs)
        cpu = statistics.median(x[1] for x in runs)
        print(f"{name[:24]:24s} {rtf:9.3f} {cpu:8.3f} {1e3 / (650 * cpu):8.3f}")
        table.append([name, f"{rtf:.2f}", f"{cpu:.2f}", f"{1e3 / (650 * cpu):.2f}"])
    return table


def ceiling_ratios(repeats: int) -> str:
    """The speed goal, side by side: per repeat one station sliding episode's stepping loop,
    the engine's ceiling (:func:`rig_drake_only`, with its F/T systems as defined so far,
    and without: Drake alone) and the station's own diagram stepped by Drake alone
    (:func:`station_drake_only`), run back to back so that a shared machine's load changes
    hit all four; the medians of the per-repeat ratios of the loop's RTF to each (wall and
    CPU) are printed and returned as a sentence."""
    ratios = []
    for _ in range(repeats):
        loop = station_slide()
        ceilings = (rig_drake_only(), rig_drake_only(ft_sensor=False),
                    station_drake_only(loop["sim_s"]))  # fmt: skip
        lw, lc = loop["rtf"], loop["rtf_cpu_loop"]
        ratios.append([x for c in ceilings for x in (lw / c[0], lc / c[1])])
    med = [statistics.median(r[i] for r in ratios) for i in range(6)]
    text = (
        f"Side by side ({repeats} back-to-back runs, medians of the ratios): the station's "
        f"stepping loop runs at {med[0]:.2f} of the engine's ceiling ({med[1]:.2f} in CPU "
        f"time), at {med[2]:.2f} ({med[3]:.2f} CPU) of the rig with no F/T systems (Drake "
        f"alone) and at {med[4]:.2f} ({med[5]:.2f} CPU) of its own diagram stepped by Drake "
        "alone."
    )
    print("\n" + text)
    return text


def speed_table(repeats: int, fast: bool) -> tuple[list[list], str]:
    """The speed table's rows (medians) and its one-line conclusion; printed too."""
    station_slide()  # warm the caches (object catalog, noise blocks, imports)
    kinds = [("station (level-2 pads)", False)]
    if fast:
        kinds.append(("station (level-1 pads)", True))
    rows = {}
    sim_s = None
    for name, flag in kinds:
        runs = [station_slide(flag) for _ in range(repeats)]
        sim_s = sim_s or statistics.median(r["sim_s"] for r in runs)
        rows[name] = runs
    rows["minimal rig"] = [rig_slide(sim_s) for _ in range(repeats)]
    print(f"\nSliding episode, 10 N, 15 mm/s, {sim_s:.2f} s simulated; medians of {repeats} runs")
    cols = ("RTF loop", "RTF loop cpu", "wall episode s", "cpu episode s", "RTF cpu")
    print(f"{'':24s} {cols[0]:>9s} {cols[1]:>12s} {cols[2]:>15s} {cols[3]:>14s} {cols[4]:>8s}")
    table = []
    for name, runs in rows.items():
        rtf = statistics.median(r["rtf"] for r in runs)
        loop_cpu = statistics.median(r["rtf_cpu_loop"] for r in runs)
        wall = statistics.median(r["wall_episode_s"] for r in runs)
        cpu = statistics.median(r["cpu_episode_s"] for r in runs)
        sim = statistics.median(r["sim_s"] for r in runs)
        print(f"{name:24s} {rtf:9.3f} {loop_cpu:12.3f} {wall:15.2f} {cpu:14.2f} {sim / cpu:8.3f}")
        table.append([name, f"{rtf:.2f}", f"{loop_cpu:.2f}", f"{wall:.2f}", f"{cpu:.2f}",
                      f"{sim / cpu:.2f}"])  # fmt: skip
    st = statistics.median(r["cpu_episode_s"] for r in rows["station (level-2 pads)"])
    rig = statistics.median(r["cpu_episode_s"] for r in rows["minimal rig"])
    print(f"station / rig CPU time per episode: {st / rig:.2f}x")
    note = (
        f"Sliding episode, 10 N, 15 mm/s, {sim_s:.2f} s simulated; medians of {repeats} "
        f"runs. The whole station costs {st / rig:.2f}x the rig's CPU time per episode."
    )
    return table, note


def profile() -> list[list]:
    """The profile's rows (group, own time, share); printed too."""
    from affordance.procedures import run_episode

    run_episode(_spec())
    pr = cProfile.Profile()
    pr.enable()
    out = run_episode(_spec())
    pr.disable()
    stats = pstats.Stats(pr)
    total = sum(v[2] for v in stats.stats.values())  # tottime
    groups = {
        "plant stepping (C++: contact, solver)": ("AdvanceTo",),
        "model parsing + IK (build)": ("ProcessModelDirectives", "AddModels", "Solve", "_track"),
        "F/T sensors (record + noise)": ("ft_sensor.py", "world/ft.py"),
        "stick/slip law": ("stick_slip.py",),
        "ground-truth recording": ("contact_truth.py", "record_truth"),
        "signals + extraction": ("_hand_motion", "_collect", "_detect.py", "kalman.py", "_fits"),
    }
    sums = dict.fromkeys(groups, 0.0)
    other = []
    for (file, line, func), v in stats.stats.items():
        for g, keys in groups.items():
            if any(k in file or k in func for k in keys):
                sums[g] += v[2]
                break
        else:
            other.append((v[2], f"{os.path.basename(file)}:{line}({func})"))
    print(f"\nProfile of one station sliding episode ({out.sim_time_s:.2f} s simulated, "
          f"{total:.2f} s profiled, own time per group):")  # fmt: skip
    for g, s in sums.items():
        print(f"  {g:42s} {s:6.2f} s  {100 * s / total:5.1f} %")
    print(f"  {'other Python':42s} {total - sum(sums.values()):6.2f} s, largest:")
    for t, name in sorted(other, reverse=True)[:6]:
        print(f"    {name[:60]:60s} {t:6.3f} s")
    steps = round(out.sim_time_s * 650)
    print(f"  plant stepping per step: {1e3 * sums[next(iter(groups))] / steps:.2f} ms")
    rows = [[g, f"{s:.2f}", f"{100 * s / total:.0f} %"] for g, s in sums.items()]
    rows[0][0] += f" ({1e3 * sums[next(iter(groups))] / steps:.2f} ms per step)"
    rest = total - sum(sums.values())
    return [
        *rows,
        ["other Python (pydrake ports, glue)", f"{rest:.2f}", f"{100 * rest / total:.0f} %"],
    ]


ACCURACY_CASES = [
    ("sliding", "box", 0.0, 10.0),
    ("sliding", "box", 0.06, 5.0),
    ("sliding", "box", -0.05, 20.0),
    ("pushing", "box", 0.0, 10.0),
    ("pushing", "box", 0.05, 20.0),
    ("rotating", "box", 0.0, 10.0),
    ("rotating", "box", -0.05, 20.0),
    ("sliding", "label_box", 0.03, 10.0),
    ("sliding", "label_box", -0.015, 10.0),
    ("test_push", "box", 0.0, 10.0),
    ("test_push", "box", 0.01, 20.0),
]


def accuracy(seeds: int) -> None:
    from affordance.procedures import EpisodeOptions, run_episode

    print("\nAccuracy (errors in %; F/T = extracted from the wrist signal, GT = simulator's")
    print("slip-onset load from contact results, theory = the ObjectSpec's analytic value)")
    hdr = f"{'case':36s} {'noise':>5s} {'F/T-theory':>11s} {'GT-theory':>10s} {'F/T-GT':>8s} ok"
    print(hdr)
    for proc, obj, x, f in ACCURACY_CASES:
        for noise in (False, True):
            errs = []
            n_ok = 0
            for seed in range(seeds if noise else 1):
                out = run_episode(_spec(proc, obj, x, f, seed), options=EpisodeOptions(noise=noise))
                r, g = out.record, out.record.gt_extra
                if r.status != "completed":
                    continue
                n_ok += 1
                if proc == "sliding":
                    v, gt, th = r.f_slip_N, r.gt_f_slip_N, g["gt_expected_f_slip_N"]
                elif proc == "test_push":  # compare tau_n*; f_t* in the next column pair
                    v, gt, th = abs(r.tau_n_star_Nm), abs(g["gt_tau_n_star_Nm"]), r.gt_tau_slip_Nm
                    errs.append((np.nan, np.nan, 100 * (v / gt - 1),
                                 100 * (r.f_t_star_N / g["gt_f_t_star_N"] - 1)))  # fmt: skip
                    continue
                else:
                    v, gt, th = r.tau_slip_Nm, r.gt_tau_slip_Nm, g["gt_expected_tau_slip_Nm"]
                errs.append((100 * (v / th - 1), 100 * (gt / th - 1), 100 * (v / gt - 1), np.nan))
            e = np.array(errs) if errs else np.full((1, 4), np.nan)
            med = np.nanmedian(e, axis=0) if errs else e[0]
            spread = np.nanmax(np.abs(e[:, 2])) if errs else np.nan
            name = f"{proc} {obj} x={x:+.3f} f={f:g}"
            extra = f"  f_t*: {med[3]:+.2f}" if proc == "test_push" else ""
            print(f"{name:36s} {noise!s:>5s} {med[0]:+11.2f} {med[1]:+10.2f} {med[2]:+8.2f} "
                  f"{n_ok}/{seeds if noise else 1}  max|F/T-GT| {spread:.2f}{extra}")  # fmt: skip


#: The tables of docs/PERFORMANCE.md this benchmark writes (between their markers).
DOC_TABLES = ("episode-speed", "episode-profile", "engine-floor")


def write_docs(path, speed, profile_rows, floor, *, command: str):
    """Write the measured tables into ``path`` (docs/PERFORMANCE.md or a copy; the blocks of
    :data:`DOC_TABLES` that were measured), stamped with ``command`` and the commit."""
    from affordance._doctable import markdown_table, write_tables

    tables = {}
    if speed is not None:
        rows, note = speed
        tables["episode-speed"] = (
            note
            + "\n\n"
            + markdown_table(
                [
                    "",
                    "RTF of the stepping loop",
                    "RTF of the loop (CPU)",
                    "whole episode, s",
                    "CPU per episode, s",
                    "RTF (CPU)",
                ],
                rows,
            )
        )
    if profile_rows is not None:
        tables["episode-profile"] = markdown_table(["group", "own time, s", "share"], profile_rows)
    if floor is not None:
        rows, note = floor
        table = markdown_table(["pad mesh", "RTF", "RTF (CPU)", "ms per step"], rows)
        tables["engine-floor"] = table if note is None else note + "\n\n" + table
    return write_tables(path, tables, command=command)


def main(argv=None) -> None:
    import sys

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--fast", action="store_true", help="also the level-1 pad mesh")
    parser.add_argument("--accuracy", action="store_true", help="the accuracy table")
    parser.add_argument("--seeds", type=int, default=3, help="seeds per noisy accuracy case")
    parser.add_argument("--no-speed", action="store_true")
    parser.add_argument("--floor", action="store_true", help="the engine's RTF ceiling")
    parser.add_argument(
        "--docs",
        type=Path,
        default=DOCS,
        help="document whose tables to rewrite (default docs/PERFORMANCE.md)",
    )
    parser.add_argument("--no-docs", action="store_true", help="print only")
    args = parser.parse_args(argv)
    speed = prof = floor = None
    if not args.no_speed:
        speed = speed_table(args.repeats, args.fast)
        prof = profile()
    if args.floor:
        floor = (floor_table(args.repeats), ceiling_ratios(args.repeats))
    if args.accuracy:
        accuracy(args.seeds)
    if not args.no_docs and (speed or floor):
        args_text = " ".join(sys.argv[1:] if argv is None else argv)
        command = f"python benchmarks/bench_episode.py {args_text}".strip()
        print(f"wrote {write_docs(args.docs, speed, prof, floor, command=command)}")


if __name__ == "__main__":
    main()
