"""Speed of the simulated world: real-time factor of the two-pad rig, where the time goes,
and the pad-mesh / time-step trade-off against the accuracy targets.

Run: ``.venv/bin/pytest benchmarks/bench_sim.py --benchmark-only -s`` (prints the tables), or
``.venv/bin/python benchmarks/bench_sim.py`` for the tables alone.

RTF = simulated seconds / seconds of the stepping loop (``RigResult.wall_time_s``); the CPU
RTF uses the process CPU time instead, which is steadier when other jobs share the cores.
"""

from __future__ import annotations

import cProfile
import os
import pstats
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np
import pytest

pytestmark = pytest.mark.drake

SLIDE_S = 1.0  # the sliding episode: 1 s of motion (plus 0.12 s of grasping before it)


def _slide_config(time_step_s, stick_slip=True, pad=None, log_truth=False, grip_force_N=10.0):
    from affordance.sim.pads import SpherePad
    from affordance.world.rig import RigConfig

    k = 2 * grip_force_N / (0.02 * 0.3)
    return RigConfig(
        motion="slide",
        grip_force_N=grip_force_N,
        time_step_s=time_step_s,
        stick_slip=stick_slip,
        pad=pad or SpherePad(),
        log_truth=log_truth,
        slide_speed_m_s=0.02,
        bushing_stiffness_N_per_m=k,
        bushing_damping_N_s_per_m=2.8 * np.sqrt(k * 0.1),
        duration_s=SLIDE_S,
    )


def rtf(config, repeats: int = 2) -> dict:
    """Best-of-``repeats`` real-time factors (wall and CPU) of one episode."""
    from affordance.world.rig import run_rig

    best = None
    for _ in range(repeats):
        r = run_rig(config)
        if best is None or r.wall_time_s < best.wall_time_s:
            best = r
    return {
        "rtf_wall": best.sim_time_s / best.wall_time_s,
        "rtf_cpu": best.sim_time_s / best.cpu_time_s,
        "result": best,
    }


def slide_accuracy(result) -> dict:
    """Peak and plateau of the tared, noiseless wrist force vs 2 mu_s f_n and 2 mu_d f_n."""
    c = result.config
    w = result.wrench_S_true_tared
    f_t = np.hypot(w[:, 0], w[:, 2])
    moving = result.time_s > c.motion_start_s + c.motion_ramp_s
    peak = f_t[moving].max() / (2 * c.mu_static * c.grip_force_N) - 1
    plateau = np.median(f_t[result.time_s > c.end_s - 0.1]) / (2 * c.mu_kinetic * c.grip_force_N)
    return {"peak_err": peak, "plateau_err": plateau - 1}


def torsion_accuracy(pad, time_step_s, forces=(2.0, 4.0, 8.0, 14.0, 20.0), mu=0.7) -> dict:
    """Fit tau_slip = beta f_n^k (ground truth, Coulomb only) and compare with the theory."""
    from affordance.sim.pads import sphere_pad_torsion_prefactor, sphere_pad_torsional_limit
    from affordance.world.rig import RigConfig, run_rig

    taus, theory = [], []
    for fn in forces:
        th = 2 * sphere_pad_torsional_limit(mu, fn, pad.radius_m, pad.modulus_Pa)
        cfg = RigConfig(
            motion="twist",
            grip_force_N=fn,
            mu_static=mu,
            mu_kinetic=mu,
            stick_slip=False,
            pad=pad,
            time_step_s=time_step_s,
            twist_rate_rad_s=0.6,
            bushing_torsion_stiffness_Nm_per_rad=th / (0.6 * 0.05),
            duration_s=0.2,
        )
        r = run_rig(cfg)
        m = np.abs(r.truth_vector("total_moment_Oo_W")[:, 1])
        taus.append(np.median(m[r.time_s > cfg.end_s - 0.05]))  # sliding: the Coulomb limit
        theory.append(th)
    k, log_beta = np.polyfit(np.log(forces), np.log(taus), 1)
    beta_theory = sphere_pad_torsion_prefactor(mu, pad.radius_m, pad.modulus_Pa)
    ratio = np.array(taus) / np.array(theory)
    return {
        "k": k,
        "beta_ratio": np.exp(log_beta) / beta_theory,
        "worst": ratio[np.argmax(abs(ratio - 1))],
    }


def profile_episode(config) -> dict:
    """Where one episode's time goes: Python callbacks vs Drake (C++), and inside Drake the
    hydroelastic contact surfaces vs the rest (contact solver, multibody, events)."""
    from pydrake.geometry import HydroelasticContactRepresentation
    from pydrake.systems.analysis import Simulator

    from affordance.world.rig import build_rig, run_rig

    rig = build_rig(config)
    prof = cProfile.Profile()
    prof.enable()
    run_rig(config, rig=rig)
    prof.disable()
    stats = pstats.Stats(prof)
    total = sum(v[2] for v in stats.stats.values())  # tottime over all functions
    cpp = sum(v[2] for k, v in stats.stats.items() if "AdvanceTo" in k[2])
    entries = {  # top-level Python callbacks; cumulative time, callees included
        ("ft_sensor", "_latch"): "F/T sensor (+ reaction)",
        ("ft_sensor", "_calc_measured"): "F/T sensor (+ reaction)",
        ("ft_sensor", "_calc_true"): "F/T sensor (+ reaction)",
        ("contact_truth", "_calc_truth"): "contact truth",
        ("stick_slip", "update"): "stick/slip law",
    }
    py = {}
    for (file, _, func), v in stats.stats.items():
        for (module, name), tag in entries.items():
            if module in file and func == name:
                py[tag] = py.get(tag, 0.0) + v[3]
    # contact surfaces alone, at the same state
    sim = Simulator(rig.diagram)
    sim.AdvanceTo(config.motion_start_s + 0.3)
    sg = rig.scene_graph
    query = sg.get_query_output_port().Eval(sg.GetMyContextFromRoot(sim.get_context()))
    n = 200
    t0 = time.perf_counter()
    for _ in range(n):
        query.ComputeContactSurfaces(HydroelasticContactRepresentation.kPolygon)
    surfaces_per_call = (time.perf_counter() - t0) / n
    steps = round(config.end_s / config.time_step_s)
    surfaces = surfaces_per_call * steps
    return {
        "total_s": total,
        "drake_s": cpp,
        "contact_surfaces_s": min(surfaces, cpp),
        "solver_and_rest_s": max(cpp - surfaces, 0.0),
        "python_s": total - cpp,
        "python_by_module_s": py,
    }


# --- pytest-benchmark entries --------------------------------------------------------------


@pytest.mark.parametrize("stick_slip", [True, False], ids=["stick_slip", "plain"])
@pytest.mark.parametrize("steps_per_s", [650, 1300])
def test_rtf_sliding_episode(benchmark, steps_per_s, stick_slip):
    from affordance.world.rig import run_rig

    cfg = _slide_config(1.0 / steps_per_s, stick_slip=stick_slip)
    result = benchmark.pedantic(run_rig, args=(cfg,), rounds=2, iterations=1)
    benchmark.extra_info["rtf_wall"] = result.sim_time_s / result.wall_time_s
    benchmark.extra_info["rtf_cpu"] = result.sim_time_s / result.cpu_time_s
    print(
        f"\nh=1/{steps_per_s} stick_slip={stick_slip}: RTF wall "
        f"{benchmark.extra_info['rtf_wall']:.2f}, cpu {benchmark.extra_info['rtf_cpu']:.2f}"
    )


def test_profile_one_run(benchmark):
    cfg = _slide_config(1.0 / 650)
    out = benchmark.pedantic(profile_episode, args=(cfg,), rounds=1, iterations=1)
    benchmark.extra_info.update({k: v for k, v in out.items() if k != "python_by_module_s"})
    print("\n" + format_profile(out))


def test_trade_off_table(benchmark):
    rows = benchmark.pedantic(trade_off_table, rounds=1, iterations=1)
    print("\n" + format_table(rows))


# --- tables ---------------------------------------------------------------------------------


def trade_off_table():
    """RTF and accuracy per pad mesh level and time step (see ``SpherePad``)."""
    from affordance.sim.pads import SpherePad

    rows = []
    for level, hint in ((1, 0.01), (2, 0.005), (3, 0.003)):
        pad = SpherePad(resolution_hint_m=hint)
        for steps in (650, 1300):
            h = 1.0 / steps
            with_law = rtf(_slide_config(h, pad=pad), repeats=1)
            plain = rtf(_slide_config(h, stick_slip=False, pad=pad), repeats=1)
            acc = slide_accuracy(with_law["result"])
            tor = torsion_accuracy(pad, h)
            rows.append(
                {
                    "level": level,
                    "hint_mm": hint * 1e3,
                    "h": f"1/{steps}",
                    "rtf_law_wall": with_law["rtf_wall"],
                    "rtf_law_cpu": with_law["rtf_cpu"],
                    "rtf_plain_cpu": plain["rtf_cpu"],
                    **acc,
                    **tor,
                }
            )
    return rows


def format_table(rows) -> str:
    head = (
        "level hint  h       RTF(law) wall/cpu  RTF(plain) cpu  peak err  plateau err"
        "  k      beta/theory  worst tau/theory"
    )
    lines = [head]
    for r in rows:
        lines.append(
            f"{r['level']:>5} {r['hint_mm']:>3.0f}mm {r['h']:>7} "
            f"{r['rtf_law_wall']:>8.2f}/{r['rtf_law_cpu']:<5.2f}    {r['rtf_plain_cpu']:>10.2f}"
            f"  {r['peak_err']:>+8.2%}  {r['plateau_err']:>+10.2%}  {r['k']:.3f}  "
            f"{r['beta_ratio']:>11.3f}  {r['worst']:>16.3f}"
        )
    return "\n".join(lines)


def format_profile(p) -> str:
    lines = [
        f"profile of one 1.12 s sliding episode (h = 1/650, stick/slip): {p['total_s']:.3f} s",
        f"  Drake (C++ inside AdvanceTo)   {p['drake_s']:.3f} s",
        f"    hydroelastic contact surfaces ~{p['contact_surfaces_s']:.3f} s",
        f"    contact solver, multibody, events ~{p['solver_and_rest_s']:.3f} s",
        f"  Python                          {p['python_s']:.3f} s",
    ]
    for k, v in sorted(p["python_by_module_s"].items()):
        lines.append(f"    {k:<28}{v:.3f} s (with callees)")
    return "\n".join(lines)


if __name__ == "__main__":
    for steps in (650, 1300):
        for law in (True, False):
            out = rtf(_slide_config(1.0 / steps, stick_slip=law))
            print(
                f"h=1/{steps} stick_slip={law}: RTF wall {out['rtf_wall']:.2f}, "
                f"cpu {out['rtf_cpu']:.2f}"
            )
    print(format_profile(profile_episode(_slide_config(1.0 / 650))))
    print(format_table(trade_off_table()))
