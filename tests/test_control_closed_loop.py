"""Closed-loop smoke scenarios in pure Python (no Drake).

1. [Costanzo]: slipping avoidance with the true f_nLS on a 1-DOF rotational LuGre
   object whose load grows stepwise (mass x1, x2, x3) holds it; a constant grip
   sized for the initial mass is exceeded and the object pivots away ("drops").
2. [Bogaard] Sec. IV-C: the GSM PI keeps R_y at 40 % under a growing torque until
   the grip saturates at 10 N, after which R_y falls to about 20 % (Fig. 12).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from affordance.control import (
    GsmPIConfig,
    GsmPIController,
    LuGrePlant,
    SlipAvoidanceConfig,
    SlipAvoidanceController,
)

DT = 1.0 / 650.0
GRAV = 9.81
MU, RADIUS, ARM = 0.8, 0.01, 0.05  # friction, patch radius (m), CoG offset from the grasp (m)
K_T = 2.0 / 3.0 * MU * RADIUS  # uniform disk: max torsional friction = K_T * f_n
M0 = 0.1  # kg
GRIPPER_TAU = 0.02  # s, first-order low-level force loop


def _needed_grip(f_t: float, tau: float) -> float:
    """True f_nLS of an elliptical limit surface (f_t/(mu f_n))^2 + (tau/(K_T f_n))^2 = 1."""
    return math.hypot(f_t / MU, tau / K_T)


def _torque_capacity(f_n: float, f_t: float) -> float:
    """g: largest static friction torque at grip f_n while carrying f_t."""
    return K_T * math.sqrt(max(f_n * f_n - (f_t / MU) ** 2, 0.0))


def _mass(t: float) -> float:
    return M0 * (1.0 if t < 0.5 else (2.0 if t < 1.0 else 3.0))


def _run(policy: str, alpha_d: float = 13.0, seconds: float = 2.0):
    plant = LuGrePlant()
    plant.zeta = M0 * GRAV * ARM / plant.params.sigma0_Nm_per_rad  # at rest under the load
    ctrl = SlipAvoidanceController(
        lambda f_t, tau: _needed_grip(f_t, abs(tau)),
        lambda f_n, f_t, tau: _torque_capacity(f_n, f_t),
        SlipAvoidanceConfig(alpha_d_N_s_per_rad=alpha_d),
    )
    constant = 1.1 * _needed_grip(M0 * GRAV, M0 * GRAV * ARM)  # alpha_s x the initial need
    a = math.exp(-DT / GRIPPER_TAU)
    grip, y = constant, plant.y
    rows = []
    for k in range(int(seconds / DT)):
        t = k * DT
        f_t = _mass(t) * GRAV
        load = f_t * ARM
        cmd = ctrl.step(f_t, y, DT, grip_force_N=grip) if policy == "slip" else constant
        grip = a * grip + (1.0 - a) * cmd
        y = plant.step(load, _torque_capacity(grip, f_t), DT, substeps=20)
        rows.append((t, grip, _needed_grip(f_t, load), plant.theta))
    return np.array(rows).T


def test_slip_avoidance_holds_while_constant_grip_drops() -> None:
    t, grip, need, theta = _run("slip")
    after_step = ((t >= 0.5) & (t < 0.55)) | ((t >= 1.0) & (t < 1.05))
    assert np.all(grip[~after_step] >= need[~after_step])  # held except 50 ms per load step
    assert grip[-1] == pytest.approx(1.1 * need[-1], rel=0.02)  # dynamic term has faded
    assert abs(theta[-1]) < 0.05  # < 3 degrees of in-hand rotation in total

    t, grip, need, theta = _run("constant")
    assert np.all(grip[t >= 0.5] < need[t >= 0.5])  # exceeded from the first load step on
    assert abs(theta[-1]) > 1.0  # the object pivots out of the grasp


def test_dynamic_term_reduces_slip() -> None:
    """[Costanzo] Eq. 14: the observer-driven term counteracts slipping under load steps."""
    theta_static = abs(_run("slip", alpha_d=0.0)[3][-1])
    theta_dynamic = abs(_run("slip", alpha_d=13.0)[3][-1])
    assert theta_dynamic < 0.9 * theta_static


# --------------------------------------------------------------------------- GSM PI, [Bogaard] IV-C

KP_N = 2500 * 7 / 3000
_C_HERTZ = 25e-3 / 10.0 ** (4.0 / 3.0)  # M_max = C F^(4/3): 25 N mm at 10 N ([Bogaard] Eqs. 3-4)


def _r_y(grip_N: float, f_t_N: float, tau_Nm: float) -> float:
    """[Bogaard] Eq. 5, torsional part, for a Hertzian M_max(F)."""
    return 1.0 - abs(tau_Nm) / (_C_HERTZ * max(grip_N, 1e-6) ** (4.0 / 3.0))


def _grip_for_margin(torque_Nm: float, r_y: float) -> float:
    return (torque_Nm / ((1.0 - r_y) * _C_HERTZ)) ** 0.75


def _run_gsm_pi(mode: str = "shifted"):
    pi = GsmPIController(_r_y, GsmPIConfig(deadband_mode=mode))
    a = math.exp(-DT / 0.05)
    grip = 3.0
    rows = []
    for k in range(int(80.0 / DT)):
        t = k * DT
        torque = 2.5e-3 if t < 20.0 else (8e-3 if t < 60.0 else 20e-3)
        cmd = pi.step(0.5, torque, DT, grip_force_N=grip)
        grip = a * grip + (1.0 - a) * cmd
        rows.append((t, cmd, grip, _r_y(grip, 0.5, torque)))
    return np.array(rows).T


def test_gsm_pi_regulates_then_saturates_like_seed000_fig12() -> None:
    """Torque steps 2.5 -> 8 -> 20 N mm on a Hertzian contact, gripper lag 50 ms.

    With the rescaled gains the integral time constant at ~5 N is several
    seconds (slow, like the thesis' heuristic tuning), hence the long phases.
    """
    t, cmd, grip, r_y = _run_gsm_pi()
    for t_end, torque in ((20.0, 2.5e-3), (60.0, 8e-3)):
        i = np.searchsorted(t, t_end) - 1
        assert abs(r_y[i] - 0.40) < 0.012  # at the set-point up to the dead-band
        assert grip[i] == pytest.approx(_grip_for_margin(torque, 0.40), rel=0.03)
    settled = ((t > 10.0) & (t < 20.0)) | ((t > 40.0) & (t < 60.0))
    assert np.abs(np.diff(cmd)[settled[1:]]).max() < 2e-3  # smooth, no chatter
    assert cmd[-1] == 10.0  # saturated at the first experiment's maximum grip
    assert r_y[-1] == pytest.approx(0.20, abs=0.01)  # 1 - 20/25: below the set-point
    assert np.all(np.isfinite(cmd))


def test_zeroing_dead_band_chatters_at_its_edge() -> None:
    """Why the default dead-band is continuous: zeroing the error switches the
    P term by Kp * 0.01 = 0.058 N each time the margin crosses the band's edge."""
    t, cmd, _, _ = _run_gsm_pi("zero")
    settled = ((t > 10.0) & (t < 20.0)) | ((t > 40.0) & (t < 60.0))
    jumps = np.abs(np.diff(cmd)[settled[1:]])
    assert (jumps > 0.05).sum() > 100
    assert jumps.max() == pytest.approx(KP_N * 0.01, rel=0.05)
