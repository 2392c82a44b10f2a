"""Grip controllers step by step: hand-computed steps, anti-windup, dead-band, faults."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest
from scipy.linalg import expm

from affordance.control import (
    ControlledSlidingConfig,
    ControlledSlidingController,
    DeadZonePIDConfig,
    DeadZonePIDController,
    GripController,
    GsmPIConfig,
    GsmPIController,
    SlipAvoidanceConfig,
    SlipAvoidanceController,
    wrench_loads,
)

DT = 1.0 / 650.0
KP, KI = 2500 * 7 / 3000, 1000 * 7 / 3000  # [Bogaard] gains rescaled, N per unit R_y (and /s)
A_LP = math.exp(-DT / 0.02)  # [Bogaard] input low-pass, ZOH at 650 Hz


class _Sequence:
    """An injected model that replays values and records its arguments."""

    def __init__(self, values):
        self.values = list(values)
        self.calls: list[tuple] = []

    def __call__(self, *args):
        self.calls.append(args)
        return self.values[len(self.calls) - 1]


# --------------------------------------------------------------------------- GSM PI


def test_gsm_pi_first_steps_by_hand() -> None:
    r_y = _Sequence([0.1, 0.2, 0.395])
    pi = GsmPIController(r_y)
    u1 = pi.step(1.0, 0.01, DT)
    # filter primed with 0.1; error 0.3 -> 0.29 after the (continuous) dead-band; I = 0.29 dt
    assert u1 == pytest.approx(3.0 + KP * 0.29 + KI * 0.29 * DT, rel=1e-12)
    assert r_y.calls[0] == (3.0, 1.0, 0.01)  # evaluated at the last command (base 3 N)
    u2 = pi.step(1.0, 0.01, DT)
    rf2 = A_LP * 0.1 + (1 - A_LP) * 0.2
    e2 = 0.4 - rf2 - 0.01
    i2 = 0.29 * DT + e2 * DT
    assert u2 == pytest.approx(3.0 + KP * e2 + KI * i2, rel=1e-12)
    assert r_y.calls[1][0] == u1
    u3 = pi.step(1.0, 0.01, DT, grip_force_N=4.2)
    rf3 = A_LP * rf2 + (1 - A_LP) * 0.395
    e3 = 0.4 - rf3 - 0.01
    assert e3 > 0.0  # still outside the dead-band
    assert u3 == pytest.approx(3.0 + KP * e3 + KI * (i2 + e3 * DT), rel=1e-12)
    assert r_y.calls[2][0] == 4.2  # measured grip used when given
    assert not pi.fault


def test_gsm_pi_numbers_for_the_default_gains() -> None:
    """Hand numbers: R_y = 0 at the base force: 3 + 5.8333 * 0.39 + 2.3333 * 0.39 / 650 N."""
    pi = GsmPIController(lambda f, ft, tau: 0.0)
    assert pi.step(0.0, 0.0, DT) == pytest.approx(5.276400, abs=1e-6)
    zero = GsmPIController(lambda f, ft, tau: 0.0, GsmPIConfig(deadband_mode="zero"))
    assert zero.step(0.0, 0.0, DT) == pytest.approx(5.334769, abs=1e-6)  # error not shifted


@pytest.mark.parametrize("offset", [-0.0099, -0.005, 0.0, 0.005, 0.0099])
def test_gsm_pi_dead_band_freezes_the_command(offset: float) -> None:
    cfg = GsmPIConfig(filter_time_constant_s=0.0)
    values = [0.2] * 50 + [0.4 + offset] * 100
    pi = GsmPIController(_Sequence(values), cfg)
    for _ in range(50):
        pi.step(0.0, 0.0, DT)
    integral = pi.integral_s
    held = [pi.step(0.0, 0.0, DT) for _ in range(100)]
    assert pi.integral_s == integral
    assert max(held) == min(held) == pytest.approx(cfg.base_force_N + KI * integral)


@pytest.mark.parametrize(("mode", "effective"), [("shifted", 0.0001), ("zero", 0.0101)])
def test_gsm_pi_dead_band_edge(mode: str, effective: float) -> None:
    cfg = GsmPIConfig(filter_time_constant_s=0.0, deadband_mode=mode)
    pi = GsmPIController(lambda f, ft, tau: 0.4 - 0.0101, cfg)
    u = pi.step(0.0, 0.0, DT)
    assert u == pytest.approx(3.0 + KP * effective + KI * effective * DT, rel=1e-9)


def test_gsm_pi_integrator_stops_at_the_clamp() -> None:
    cfg = GsmPIConfig(filter_time_constant_s=0.0, max_force_N=1e6)
    pi = GsmPIController(lambda f, ft, tau: -0.6, cfg)  # e = 1.0
    n_clamp = math.ceil(3.0 / DT)
    for _ in range(n_clamp + 500):
        u = pi.step(0.0, 0.0, DT)
    assert pi.integral_s == 3.0
    assert u == pytest.approx(3.0 + KP * 0.99 + KI * 3.0)  # integral authority 7 N


def test_gsm_pi_anti_windup_recovers_on_the_first_sign_flip() -> None:
    cfg = GsmPIConfig(filter_time_constant_s=0.0)
    r = {"value": 0.0}
    pi = GsmPIController(lambda f, ft, tau: r["value"], cfg)
    for _ in range(int(10.0 / DT)):  # e = +0.39 (after the dead-band) for 10 s: saturated
        u = pi.step(0.0, 0.0, DT)
    assert u == cfg.max_force_N
    held = pi.integral_s
    # conditional integration stopped where the unsaturated output reached the limit
    assert cfg.max_force_N <= 3.0 + KP * 0.39 + KI * held < cfg.max_force_N + KI * 0.39 * DT
    assert held < 3.0  # well inside the clamp: no windup
    r["value"] = 0.8  # e = -0.39
    u = pi.step(0.0, 0.0, DT)
    assert u == pytest.approx(3.0 - KP * 0.39 + KI * (held - 0.39 * DT))
    assert u < cfg.max_force_N - 4.0


def test_gsm_pi_lower_saturation_and_wrench_entry() -> None:
    cfg = GsmPIConfig(filter_time_constant_s=0.0, min_force_N=2.0)
    pi = GsmPIController(lambda f, ft, tau: 1.0 if tau == 0.02 and ft == 5.0 else math.nan, cfg)
    for _ in range(2000):
        u = pi.step_wrench([9.0, 3.0, 4.0, 0.02, 0.0, 0.0], DT)
    assert u == 2.0 and not pi.fault
    assert 3.0 - KP * 0.6 + KI * pi.integral_s <= 2.0 + KI * 0.6 * DT


# --------------------------------------------------------------------------- slipping avoidance


def test_slip_avoidance_static_part_and_limits() -> None:
    ctrl = SlipAvoidanceController(lambda ft, tau: ft / 0.5, lambda f, ft, tau: 0.01 * f)
    assert ctrl.step(2.0, 0.0, DT) == pytest.approx(1.1 * 4.0)  # y = 0: no motion, no f_nd
    assert ctrl.dynamic_force_N == 0.0
    assert ctrl.step(0.1, 0.0, DT) == 1.2  # min force ([Costanzo]'s contact force)
    assert ctrl.step(100.0, 0.0, DT) == 80.0  # WSG-50 max


def test_slip_avoidance_first_steps_by_hand() -> None:
    """Observer via scipy's expm, C_d via the pre-warped Tustin formulas, then Eq. 12+14."""
    s0, s1, j, l_gain, g = 40.0, 0.06, 1e-3, 1e3, 0.02
    a_gain = (1 + l_gain) / j
    w0 = math.sqrt(5.3 * 1.5)
    k = w0 / math.tan(w0 * DT / 2)
    b0, b1, a1 = (k + 5.3) / (k + 1.5), (5.3 - k) / (k + 1.5), (1.5 - k) / (k + 1.5)
    ys = [0.01, 0.015, 0.03]  # measured friction torque tau_n, N m
    f_ls = 3.0  # injected f_nLS, N

    ctrl = SlipAvoidanceController(lambda ft, tau: f_ls, lambda f, ft, tau: g)
    x = np.zeros(2)
    x_prev_in, v = 0.0, 0.0
    for y in ys:
        beta = s0 * abs(x[1]) / g
        a = np.array([[-beta, 1.0], [-a_gain * s0, -a_gain * s1]])
        x_eq = np.array([y / (s0 + s1 * beta), beta * y / (s0 + s1 * beta)])
        x = x_eq + expm(a * DT) @ (x - x_eq)
        v = b0 * x[1] + b1 * x_prev_in - a1 * v
        x_prev_in = x[1]
        u = ctrl.step(1.0, y, DT)
        assert ctrl.omega_hat == pytest.approx(x[1], rel=1e-7, abs=1e-12)
        assert u == pytest.approx(1.1 * f_ls + 13.0 * abs(v), rel=1e-7)
    assert ctrl.dynamic_force_N > 0.0


# --------------------------------------------------------------------------- controlled sliding


def test_controlled_sliding_first_steps_by_hand() -> None:
    a = 1.0 - math.exp(-DT / 0.5)
    cs = ControlledSlidingController(ControlledSlidingConfig(mu=0.8))
    cs.reset(12.0)
    f1 = (1 - a) * 12.0 + a * 4.0 / 0.8
    f2 = (1 - a) * f1 + a * 4.4 / 0.8
    f3 = (1 - a) * f2 + a * 4.0 / 0.8
    assert [cs.step(4.0, 0, DT), cs.step(4.4, 0, DT), cs.step(-4.0, 0, DT)] == pytest.approx(
        [f1, f2, f3], rel=1e-14
    )


@pytest.mark.parametrize("rate_hz", [500.0, 650.0])
def test_controlled_sliding_time_constant_is_half_a_second(rate_hz: float) -> None:
    dt = 1.0 / rate_hz
    cs = ControlledSlidingController(ControlledSlidingConfig(mu=0.5))
    cs.reset(20.0)
    target = 3.0 / 0.5
    n = round(0.5 / dt)
    for _ in range(n):
        f = cs.step_wrench([0.0, 3.0, 0.0, 0.0, 0.0, 0.0], dt)
    assert (f - target) / (20.0 - target) == pytest.approx(math.exp(-1.0), rel=1e-10)


# --------------------------------------------------------------------------- PID baseline


def test_pid_first_steps_by_hand() -> None:
    dt = 0.02  # [USDConvNet]'s 50 Hz
    ad = math.exp(-dt / 0.02)
    pid = DeadZonePIDController()
    assert pid.step(5.0, 0.0, dt) == pytest.approx(0.4 * 5 + 2.0 * (5 * dt))  # no derivative yet
    d2 = (1 - ad) * (1.0 - 0.0) / dt
    i2 = 5 * dt + 4 * dt
    assert pid.step(5.0, 1.0, dt) == pytest.approx(0.4 * 4 + 2.0 * i2 - 0.01 * d2)
    d3 = ad * d2 + (1 - ad) * (4.95 - 1.0) / dt
    e3 = 0.01 * 0.05  # |e_r| = 50 mN < 150 mN: [USDConvNet] scales it by 0.01
    u3 = 0.4 * e3 + 2.0 * (i2 + e3 * dt) - 0.01 * d3
    assert u3 < 0.0
    assert pid.step(5.0, 4.95, dt) == 0.0  # saturated at min_force_N
    assert pid.integral_Ns == pytest.approx(i2 + e3 * dt)  # pushing up: still integrates


@pytest.mark.parametrize("gain", [0.0, 0.01])
def test_pid_dead_zone_and_integrator_hold(gain: float) -> None:
    pid = DeadZonePIDController(DeadZonePIDConfig(dead_zone_gain=gain, feedforward=True))
    for measured in (4.0, 4.5, 4.9):
        pid.step(5.0, measured, DT)
    integral = pid.integral_Ns
    for _ in range(100):
        pid.step(5.0, 4.9, DT)  # e_r = 0.1 N inside the zone
    assert pid.error_N == pytest.approx(gain * 0.1)
    assert pid.integral_Ns == pytest.approx(integral + 100 * gain * 0.1 * DT, abs=1e-15)
    assert pid.dead_zone(-0.2) == -0.2


def test_pid_derivative_on_measurement_has_no_target_kick() -> None:
    pid = DeadZonePIDController(DeadZonePIDConfig(feedforward=True))
    for _ in range(10):
        pid.step(5.0, 5.0, DT)
    before = pid.command_N
    after = pid.step(8.0, 5.0, DT)  # target step, measurement constant
    assert after - before == pytest.approx(3.0 + 0.4 * 3.0 + 2.0 * 3.0 * DT)


def test_pid_closed_loop_tracks_a_lossy_gripper() -> None:
    """Absolute ([USDConvNet]) form on a plant that delivers 80 % of the command with lag."""
    pid = DeadZonePIDController(DeadZonePIDConfig(dead_zone_gain=0.0))
    a = math.exp(-DT / 0.03)
    f = 0.0
    for _ in range(int(6.0 / DT)):
        u = pid.step(6.0, f, DT)
        f = a * f + (1 - a) * 0.8 * u
    assert abs(6.0 - f) < 0.150 + 1e-9  # settles inside the dead zone


# --------------------------------------------------------------------------- configs and faults


@pytest.mark.parametrize(
    ("factory", "match"),
    [
        (lambda: GsmPIConfig(kp_N=-1.0), "kp_N"),
        (lambda: GsmPIConfig(min_force_N=5.0, max_force_N=4.0), "max_force_N"),
        (lambda: SlipAvoidanceConfig(observer_gain_l=0.0), "observer_gain_l"),
        (lambda: ControlledSlidingConfig(mu=math.nan), "mu"),
        (lambda: DeadZonePIDConfig(dead_zone_gain=2.0), "dead_zone_gain"),
    ],
)
def test_bad_configs_raise_naming_the_argument(factory: Callable, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        factory()


def test_bad_dt_raises() -> None:
    with pytest.raises(ValueError, match="dt_s"):
        GsmPIController(lambda f, ft, tau: 0.4).step(0.0, 0.0, 0.0)


def _make(name: str) -> tuple[GripController, Callable[[GripController, tuple], float]]:
    if name == "gsm_pi":
        ctrl = GsmPIController(lambda f, ft, tau: 1.0 - abs(tau) / (0.004 * f))
    elif name == "slip":
        ctrl = SlipAvoidanceController(
            lambda ft, tau: math.hypot(ft / 0.8, tau / 0.005), lambda f, ft, tau: 0.005 * f
        )
    elif name == "sliding":
        ctrl = ControlledSlidingController()
        ctrl.reset(10.0)
    else:
        ctrl = DeadZonePIDController()
    if name == "pid":
        return ctrl, lambda c, m: c.step(m[0], m[1], DT)
    return ctrl, lambda c, m: c.step(m[0], m[1], DT, m[2])


_GOOD = [(1.0 + 0.1 * k, 0.01 + 0.002 * k, 4.0 + 0.05 * k) for k in range(12)]


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize("where", [0, 1, 2])
@pytest.mark.parametrize("name", ["gsm_pi", "slip", "sliding", "pid"])
def test_non_finite_input_holds_the_command_and_recovers(name: str, where: int, bad: float) -> None:
    ctrl, step = _make(name)
    twin, _ = _make(name)
    for m in _GOOD[:6]:
        u = step(ctrl, m)
        step(twin, m)
    state = ctrl.get_state()
    bad_m = list(_GOOD[6])
    bad_m[where] = bad
    n_inputs = 2 if name in ("pid", "sliding") else 3
    for _ in range(3):
        held = step(ctrl, tuple(bad_m))
        if where < n_inputs:
            assert held == u and ctrl.fault and math.isfinite(held)
            assert ctrl.get_state()[:-1] == state[:-1]  # nothing moved but the flag
    if where < n_inputs:
        assert ctrl.fault_count == 3
    else:  # the measured grip is not an input of this controller
        assert not ctrl.fault
        return
    for m in _GOOD[6:]:  # recovery: as if the bad samples never happened
        assert step(ctrl, m) == step(twin, m)
        assert not ctrl.fault


def test_non_finite_model_output_is_a_fault() -> None:
    values = [0.2, math.nan, 0.2]
    pi = GsmPIController(_Sequence(values))
    u = pi.step(1.0, 0.0, DT)
    assert pi.step(1.0, 0.0, DT) == u and pi.fault
    pi.step(1.0, 0.0, DT)
    assert not pi.fault
    slip = SlipAvoidanceController(lambda ft, tau: math.inf, lambda f, ft, tau: 0.01)
    assert slip.step(1.0, 0.0, DT) == 1.2 and slip.fault  # initial safe command


def test_state_vector_round_trip() -> None:
    ctrl, step = _make("slip")
    for m in _GOOD:
        step(ctrl, m)
    x = ctrl.get_state()
    assert len(x) == len(ctrl.state_names())
    other, _ = _make("slip")
    other.set_state(x)
    assert other.get_state() == x
    assert step(other, _GOOD[0]) == step(ctrl, _GOOD[0])
    with pytest.raises(ValueError, match="state must have"):
        other.set_state(x[:-1])


def test_wrench_loads_uses_the_grasp_axis_convention() -> None:
    assert wrench_loads(np.array([7.0, -3.0, 4.0, -0.05, 1.0, 2.0])) == (5.0, -0.05)


def test_gsm_pi_log_grip_by_hand() -> None:
    """The log-grip form: ln F = ln F_base + Kp e + Ki I, the error clamp, the limits."""
    cfg = GsmPIConfig(log_grip=True, kp_N=3.0, ki_N_per_s=10.0, base_force_N=5.0, max_force_N=40.0)
    pi = GsmPIController(lambda f, ft, tau: 0.0, cfg)  # R_y = 0: e = 0.4 - 0.01 (dead-band)
    assert pi.step(1.0, 0.01, DT) == pytest.approx(5.0 * math.exp(3.0 * 0.39 + 10.0 * 0.39 * DT))
    clamped = GsmPIController(
        lambda f, ft, tau: -20.0,
        GsmPIConfig(**{**cfg.__dict__, "error_clamp": 1.0, "base_force_N": 1.0}),
    )
    assert clamped.step(1.0, 0.01, DT) == pytest.approx(math.exp(3.0 + 10.0 * DT))
    unclamped = GsmPIController(lambda f, ft, tau: -20.0, cfg)
    assert unclamped.step(1.0, 0.01, DT) == 40.0  # the upper limit, in newtons
    assert unclamped.integral_s == 0.0  # saturated: no winding
    c = GsmPIConfig.log_grip_from_seed000()
    assert c.kp_N * 5.0 == pytest.approx(GsmPIConfig().kp_N)  # the same loop gain at 5 N
    with pytest.raises(ValueError, match="error_clamp"):
        GsmPIConfig(error_clamp=0.0)


@pytest.mark.parametrize(
    ("text", "stages"),
    [
        ("alpha_s: 1.2\n", (None, None)),
        ("observer_filter: {time_constant_s: 0.02}\n", ("observer_filter", None)),
        (
            "hold: {release_time_constant_s: 0.05, static_filter_s: 0.01, gate: {sigmas: 3}}\n",
            (None, "hold"),
        ),
    ],
)
def test_slip_avoidance_config_is_a_core_with_stages_loaded_from_yaml(
    tmp_path, text: str, stages: tuple
) -> None:
    """The published core plus optional stage objects (ObserverFilter, PeakHold with its
    HoldGate), read by the typed loader; the loaded controller steps like one built by hand."""
    from affordance._config import ConfigError, load_config
    from affordance.control.slip import HoldGate, ObserverFilter, PeakHold

    path = tmp_path / "slip.yaml"
    path.write_text(text)
    config = load_config(path, SlipAvoidanceConfig)
    assert (config.observer_filter is not None) == (stages[0] is not None)
    assert (config.hold is not None) == (stages[1] is not None)
    by_hand = {
        "alpha_s: 1.2\n": SlipAvoidanceConfig(alpha_s=1.2),
        "observer_filter: {time_constant_s: 0.02}\n": SlipAvoidanceConfig(
            observer_filter=ObserverFilter(0.02)
        ),
    }.get(text, SlipAvoidanceConfig(hold=PeakHold(0.05, 0.01, HoldGate(3.0, 0.1))))
    assert config == by_hand
    a, b = (SlipAvoidanceController(lambda ft, tau: ft / 0.5, lambda f, ft, tau: 0.01 * f, c)
            for c in (config, by_hand))  # fmt: skip
    loads = [2.0, 3.0, 1.0, 1.0, 4.0]
    assert [a.step(f, 1e-3 * f, DT) for f in loads] == [b.step(f, 1e-3 * f, DT) for f in loads]
    path.write_text("hold: {gate: {sigmas: 3}}\n")
    with pytest.raises(ConfigError, match=r"slip\.yaml: hold: the hold's gate switches"):
        load_config(path, SlipAvoidanceConfig)
    path.write_text("release_time_constant_s: 0.05\n")  # the old flat form: a clear error
    with pytest.raises(ConfigError, match=r"release_time_constant_s: unknown field"):
        load_config(path, SlipAvoidanceConfig)
