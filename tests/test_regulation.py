"""Closed-loop grip regulation in the station (issue 7), scored on ground truth.

* the two-pad grip model against the objects' ground-truth slip limits (second implementation);
* the tared hand-frame wrench reads zero with the empty hand;
* scenario (a): slipping avoidance holds a load growing to 3x where a constant grip sized for
  the initial load lets the object pivot away;
* scenario (c): at the ground-truth onset of pivoting the predicted R_y is ~0 (|R_y| <= 0.05,
  the issue's goal); the grip filter that keeps grip and load time-aligned is the wrench's;
* scenario (b): slipping avoidance lifts an object of unknown weight at slow and fast arm
  speed without letting it slip, where it drops the object at fast speed without the gripper
  driver's lag compensation; the compensator and the peak hold against hand-computed values;
* scenario (d): controlled sliding lets the box turn in the hand against the bowl's rim
  without translation; at [Costanzo]'s published target it slides down the pads instead;
* scoring and the CLI's input errors.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

pytest.importorskip("pydrake")

from affordance.regulation import TwoPadGripModel, controller_spec
from affordance.regulation.controllers import (
    ConstantGripController,
    RampDownController,
    make_controller,
)
from affordance.regulation.score import pivot_onset, score_trace
from affordance.station import get_object

DT = 1.0 / 650.0


@pytest.mark.parametrize("x_m", [-0.06, 0.0, 0.0235, 0.03, 0.035])
def test_truth_coefficient_is_the_patch_mean_of_a_graded_face(x_m) -> None:
    """The scoring truth reads mu_s under the pads (the patch integral), not the strip value
    at the patch centre: exact on the plain face, between the neighbouring strips' values on
    the band, and its two-pad model reproduces the object's ground-truth slip force."""
    from affordance.regulation.scenarios import TRUTH_REFERENCE_GRIP_N, truth_mu

    spec = get_object("label_box")
    mu = truth_mu(spec, x_m)
    if x_m < -0.02:
        assert mu == pytest.approx(spec.mu_static_at(x_m), rel=1e-9)
    else:
        near = [float(spec.mu_static_at(x_m + d)) for d in (-0.008, 0.0, 0.008)]
        assert min(near) - 1e-9 <= mu <= max(near) + 1e-9
    f_n = TRUTH_REFERENCE_GRIP_N
    assert TwoPadGripModel(mu).max_force_N(f_n) == pytest.approx(
        spec.ground_truth_f_slip_N(x_m, f_n), rel=1e-9
    )
    assert truth_mu(get_object("uniform_box"), x_m) == pytest.approx(
        get_object("uniform_box").mu_static, rel=1e-9
    )


@pytest.mark.parametrize(
    # label_box at -0.06 m: one coefficient under the patch (the varnish band is graded)
    ("name", "x_m"),
    [("uniform_box", 0.01), ("cereal_box", 0.02), ("label_box", -0.06)],
)
@pytest.mark.parametrize("grip_N", [3.0, 12.0, 30.0])
def test_two_pad_model_matches_the_objects_ground_truth(name, x_m, grip_N) -> None:
    spec = get_object(name)
    model = TwoPadGripModel(float(spec.mu_static_at(x_m)))
    assert model.max_force_N(grip_N) == pytest.approx(
        spec.ground_truth_f_slip_N(x_m, grip_N), rel=1e-9
    )
    # the model's power law vs the finite-depth sphere of the ground truth: within 0.9 %
    assert model.max_torque_Nm(grip_N) == pytest.approx(
        spec.ground_truth_tau_slip_Nm(x_m, grip_N), rel=9e-3
    )
    # Eq. 13 puts a boundary load back at its grip; inside the surface R_y is in (0, 1)
    assert model.min_grip_force(model.max_force_N(grip_N), 0.0) == pytest.approx(grip_N)
    assert model.min_grip_force(0.0, model.max_torque_Nm(grip_N)) == pytest.approx(grip_N, rel=1e-6)
    f_t, tau = 0.3 * model.max_force_N(grip_N), 0.3 * model.max_torque_Nm(grip_N)
    assert 0.0 < model.r_y(grip_N, f_t, tau) < 1.0
    assert model.r_y(model.min_grip_force(f_t, tau), f_t, tau) == pytest.approx(0.0, abs=1e-4)


def test_constant_and_ramp_controllers_step_and_hold_on_nan() -> None:
    c = ConstantGripController(4.0)
    assert c.step_wrench([0.0, 1.0, 2.0, 0.01, 0.0, 0.0], DT) == 4.0 and not c.fault
    assert c.step_wrench([math.nan] * 6, DT) == 4.0 and c.fault
    r = RampDownController(10.0, min_force_N=1.0)
    r.reset(2.0)
    assert r.step_wrench([0.0] * 6, 0.05) == pytest.approx(1.5)
    assert r.step_wrench([0.0, math.nan, 0, 0, 0, 0], 0.05) == pytest.approx(1.5) and r.fault
    assert r.step_wrench([0.0] * 6, 1.0) == 1.0  # floored


def test_pid_starts_bumpless_at_the_take_over_grip() -> None:
    model = TwoPadGripModel(0.8)
    pid = make_controller(controller_spec("pid"), model, 7.0)
    assert pid.step(7.0, 7.0, DT) == pytest.approx(7.0, rel=1e-6)  # no error: stays


def _trace(
    rot_end: float, slip_end: float, n: int = 100, rot_x_end: float = 0.0, slip_flag: bool = True
) -> pd.DataFrame:
    t = np.arange(n) * DT
    s = np.linspace(0.0, 1.0, n)
    return pd.DataFrame(
        {
            "t": t,
            "f_t_N": 3.0,
            "tau_n_Nm": -0.03 * (1 - s),
            "grip_measured_N": 10.0 - 5.0 * s,
            "grip_command_N": 10.0 - 5.0 * s,
            "R_y_pred": 0.5 - s,
            "fault": 0.0,
            "gt_f_t_N": 3.0,
            "gt_tau_n_Nm": -0.03,
            "gt_min_grip_N": 5.0,
            "gt_R_y": 0.5 - s,
            "gt_slip_m": slip_end * s,
            "gt_rotation_rad": rot_end * s,
            "gt_rotation_x_rad": rot_x_end * s,
            "gt_slipping": ((s > 0.5) & slip_flag).astype(float),
            "omega_hat_rad_s": 0.0,
        }
    )


def test_scores_from_a_trace() -> None:
    held = score_trace(_trace(0.01, 1e-4), t_ref_s=0.0)
    assert held["held"] and not held["dropped"]
    assert held["peak_grip_force_N"] < 10.0  # the reference sample itself is excluded
    assert held["mean_grip_force_ratio"] == pytest.approx(
        held["mean_grip_force_N"] / 5.0, rel=1e-12
    )
    assert score_trace(_trace(0.5, 1e-4), t_ref_s=0.0)["dropped"]  # pivoted away
    assert score_trace(_trace(0.0, 0.03), t_ref_s=0.0)["dropped"]  # slid out
    onset = pivot_onset(_trace(0.5, 1e-4), t_release_s=0.0)
    i = int(np.flatnonzero(np.linspace(0.0, 1.0, 100) > 0.5)[0])
    # the straight-line fit recovers the linear R_y at the onset sample exactly
    assert onset["R_y_at_pivot_onset"] == pytest.approx(0.5 - i / 99, abs=1e-9)
    assert math.isnan(pivot_onset(_trace(0.5, 1e-4), t_release_s=1.0)["R_y_at_pivot_onset"])
    # a slow pivot the friction law never calls slip: onset where it has turned by 0.01 rad
    slow = pivot_onset(_trace(0.5, 1e-4, rot_x_end=-0.05, slip_flag=False), t_release_s=0.0)
    j = int(np.flatnonzero(0.05 * np.linspace(0.0, 1.0, 100) > 0.01)[0])
    assert slow["pivot_onset_time_s"] == pytest.approx(j * DT)
    with pytest.raises(ValueError, match="no samples"):
        score_trace(_trace(0.0, 0.0), t_ref_s=5.0)


@pytest.mark.drake
def test_tared_hand_wrench_reads_zero_with_the_empty_hand() -> None:
    from pydrake.systems.analysis import Simulator

    from affordance.regulation.systems import HandWrenchSystem, hand_tare_S, sensor_to_hand
    from affordance.station import SCENARIOS_URL, build_station, load_scenario

    scenario = load_scenario(SCENARIOS_URL, scenario_name="empty")
    for side in scenario.sides.values():
        side.ft_sensor.noise = False
    station = build_station(scenario)
    simulator = Simulator(station.diagram)
    context = simulator.get_mutable_context()
    station.hold(context)
    simulator.AdvanceTo(0.2)
    pc = station.plant_context(context)
    R_HS, p_SH = sensor_to_hand(station, pc)
    raw = station.diagram.GetOutputPort("ft_left.wrench_S").Eval(context)
    w = HandWrenchSystem(R_HS, p_SH, hand_tare_S(station, pc)).transform(raw)
    assert np.abs(raw[:3]).max() > 5.0  # the hand's weight is there before the tare
    assert np.abs(w[:3]).max() < 0.02 and np.abs(w[3:]).max() < 2e-3


@pytest.mark.drake
@pytest.mark.parametrize("tau_s", [0.0, 0.04])
def test_grip_low_pass_is_the_wrench_filter_sample_for_sample(tau_s) -> None:
    """LowPassSystem against the closed form of a step, and equal to HandWrenchSystem's filter
    on the same signal (identity frames: time alignment); NaN: held state, NaN output."""
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import LogVectorOutput, Sine

    from affordance.regulation.systems import HandWrenchSystem, LowPassSystem

    builder = DiagramBuilder()
    src = builder.AddSystem(Sine(np.full(6, 2.0), np.full(6, 7.0), np.zeros(6)))
    wrench = builder.AddSystem(
        HandWrenchSystem(np.eye(3), np.zeros(3), np.zeros(6), filter_time_constant_s=tau_s)
    )
    grip = builder.AddSystem(LowPassSystem(6, tau_s))
    builder.Connect(src.get_output_port(0), wrench.get_input_port())
    builder.Connect(src.get_output_port(0), grip.get_input_port())
    logs = [LogVectorOutput(s.get_output_port(), builder, DT) for s in (wrench, grip)]
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(0.3)
    ctx = simulator.get_context()
    a, b = (log.FindLog(ctx).data() for log in logs)
    if tau_s > 0.0:  # the unfiltered wrench has no state (direct feed-through)
        np.testing.assert_allclose(a, b, atol=1e-12)
    # closed form: u_k = 2 sin(7 k dt); the output at sample k is the state after u_{k-1}
    k = np.arange(b.shape[1])
    u = 2.0 * np.sin(7.0 * k * DT)
    pole = math.exp(-DT / tau_s) if tau_s > 0 else 0.0
    y, want = u[0], [u[0]]
    for v in u[1:-1]:
        y = pole * y + (1.0 - pole) * v
        want.append(y)
    np.testing.assert_allclose(b[0, 1:], want, atol=1e-9)
    # a non-finite input: the output turns NaN for that sample, the state is kept
    lp = LowPassSystem(1, 0.04)
    c = lp.CreateDefaultContext()
    for value in (1.0, math.nan):
        lp.get_input_port().FixValue(c, [value])
        c.SetDiscreteState(lp.EvalUniquePeriodicDiscreteUpdate(c).get_vector().get_value())
    assert math.isnan(lp.get_output_port().Eval(c)[0])
    assert c.get_discrete_state_vector().GetAtIndex(0) == 1.0
    with pytest.raises(ValueError, match="size"):
        LowPassSystem(0, 0.01)


def _step_hand_wrench(system, readings) -> np.ndarray:
    """Outputs of ``system`` for ``readings`` (n, 6) fed one sample per period."""
    ctx = system.CreateDefaultContext()
    out = []
    for w in readings:
        system.get_input_port().FixValue(ctx, w)
        out.append(system.get_output_port().Eval(ctx).copy())
        if ctx.num_discrete_state_groups():
            ctx.SetDiscreteState(
                system.EvalUniquePeriodicDiscreteUpdate(ctx).get_vector().get_value()
            )
    return np.array(out)


@pytest.mark.drake
def test_lever_filter_delays_only_the_lever_term_of_the_torsion() -> None:
    """H 0.12 m below S: the torsion about x_H is the sensor's t_x plus ``p_z f_y``.  The lever
    filter passes the force and t_x at once and the lever term through its first-order
    low-pass, primed at the first reading (closed form ``-0.12 (1 - a^k)`` for a 1 N step);
    a NaN reading gives a NaN output and keeps the state; on white F/T noise the torsion's std
    is :func:`grasp_torsion_noise_std_Nm` (4.25 -> 2.2 mN m at 3 ms)."""
    from affordance.regulation.systems import HandWrenchSystem, grasp_torsion_noise_std_Nm

    p_SH = np.array([0.0, 0.0, -0.12])
    tau_s = 0.01
    filtered = HandWrenchSystem(np.eye(3), p_SH, np.zeros(6), lever_filter_s=tau_s)
    plain = HandWrenchSystem(np.eye(3), p_SH, np.zeros(6))
    steps = np.zeros((8, 6))
    steps[1:, 1] = 1.0  # f_y: 1 N from sample 1 on
    steps[3:, 3] = 0.05  # t_x: 0.05 N m from sample 3 on
    a = math.exp(-DT / tau_s)
    k = np.arange(8)
    lever = np.where(k >= 1, -0.12 * (1.0 - a ** np.maximum(k, 0)), 0.0)
    out = _step_hand_wrench(filtered, steps)
    np.testing.assert_allclose(out[:, :3], steps[:, :3], atol=1e-15)  # force undelayed
    np.testing.assert_allclose(out[:, 3], steps[:, 3] + lever, atol=1e-12)
    np.testing.assert_allclose(
        _step_hand_wrench(plain, steps)[:, 3], steps[:, 3] - 0.12 * steps[:, 1]
    )
    # a NaN reading: NaN out, state kept (the next reading continues the same low-pass)
    bad = steps.copy()
    bad[4, 1] = math.nan
    out_bad = _step_hand_wrench(filtered, bad)
    assert math.isnan(out_bad[4, 3]) and np.all(np.isfinite(np.delete(out_bad, 4, axis=0)))
    kept = a * (-0.12 * (1.0 - a**3)) + (1.0 - a) * -0.12  # sample 5 from sample 3's state
    assert out_bad[5, 3] - 0.05 == pytest.approx(kept, abs=1e-12)
    # white noise: the std the hold's gate counts in
    rng = np.random.default_rng(7)
    noise = np.zeros((20000, 6))
    noise[:, 1] = rng.normal(0.0, 0.035, 20000)
    noise[:, 3] = rng.normal(0.0, 6.3e-4, 20000)
    for lever_s in (0.0, 0.003):
        system = HandWrenchSystem(np.eye(3), p_SH, np.zeros(6), lever_filter_s=lever_s)
        std = _step_hand_wrench(system, noise)[100:, 3].std()
        assert std == pytest.approx(grasp_torsion_noise_std_Nm(lever_s), rel=0.03)
    with pytest.raises(ValueError, match="lever_filter_s"):
        HandWrenchSystem(np.eye(3), p_SH, np.zeros(6), lever_filter_s=-1.0)


@pytest.mark.drake
def test_slip_avoidance_holds_a_growing_load_where_a_constant_grip_lets_go() -> None:
    """Scenario (a), mass growing to 3x in two steps; F/T noise on."""
    from affordance.regulation.scenarios import LoadScenarioConfig, run_increasing_load

    config = LoadScenarioConfig(n_steps=2, step_period_s=0.4, hold_s=0.3, seed=3)
    runs = {name: run_increasing_load(config, name) for name in ("slip_avoidance", "constant")}
    safe, const = runs["slip_avoidance"].result, runs["constant"].result
    assert safe.held and not safe.dropped
    assert safe.max_slip_m < 1e-3 and safe.max_rotation_rad < 0.05
    assert safe.fault_samples == 0
    assert 1.0 < safe.mean_grip_force_ratio < 1.4  # alpha_s = 1.1 plus the dynamic term
    trace = runs["slip_avoidance"].trace
    assert np.all(np.isfinite(trace["grip_command_N"]))
    late = trace[trace["t"] > config.duration_s - 0.1]  # 3x: the grip followed the load
    assert late["grip_measured_N"].mean() > 1.05 * late["gt_min_grip_N"].mean()
    assert const.dropped and not const.held
    assert const.max_rotation_rad > 0.3 > 10 * safe.max_rotation_rad


@pytest.mark.drake
def test_gsm_pi_grip_over_the_minimum_follows_its_set_point() -> None:
    """Scenario (a) with the GSM PI ([Bogaard] Sec. III-H) at [Bogaard]'s R_y set-point 0.40 and
    at 0.20: both hold the growing load, and the mean grip over the ground-truth minimum is
    the one the set-point implies.  At a margin R the grip is the minimum over a fraction
    (1 - R) of the capacity; the capacity grows as f_n for a force load (Coulomb) and as
    f_n^(4/3) for a torsion load (the Hertz patch radius grows as f_n^(1/3)), so the ratio
    lies between (1 - R)^(-3/4) and (1 - R)^(-1), less the sensor noise's share: 1.47-1.67 at
    0.40, 1.18-1.25 at 0.20 (measured: 1.42 and 1.13).  The issue's 1.25x goal therefore
    needs a set-point of about 0.2, not [Bogaard]'s 0.40."""
    from affordance.regulation.scenarios import LoadScenarioConfig, run_increasing_load

    config = LoadScenarioConfig(n_steps=2, step_period_s=0.4, hold_s=0.3, seed=3)
    ratio = {}
    for set_point in (0.4, 0.2):
        r = run_increasing_load(config, controller_spec("gsm_pi", setpoint=set_point)).result
        assert r.held and not r.dropped, set_point
        assert r.max_slip_m < 1e-3 and r.max_rotation_rad < 0.05, set_point
        low, high = (1.0 - set_point) ** -0.75, 1.0 / (1.0 - set_point)
        assert low - 0.08 < r.mean_grip_force_ratio < high, (set_point, r.mean_grip_force_ratio)
        ratio[set_point] = r.mean_grip_force_ratio
    assert ratio[0.2] <= 1.25 < ratio[0.4]


@pytest.mark.drake
@pytest.mark.parametrize("object_name", ["uniform_box", "label_box"])
def test_predicted_margin_is_near_zero_at_the_onset_of_pivoting(object_name) -> None:
    """Scenario (c): hold with slipping avoidance, release with controlled sliding; [Bogaard]
    Table I's R_y at onset, issue goal |R_y| <= 0.05 (the label box grips its glossy label)."""
    from affordance.regulation.scenarios import PivotScenarioConfig, run_pivoting

    config = PivotScenarioConfig(object_name=object_name, seed=1)
    run = run_pivoting(config)
    r = run.result
    t_release = config.settle_s + config.hold_s
    assert r.held  # the hold phase kept it
    assert t_release < r.pivot_onset_time_s < t_release + config.max_release_s
    # the model's margin at the true onset (true mu): the finite-depth pad law is right
    assert abs(r.gt_R_y_at_pivot_onset) <= 0.02
    # from the F/T signal, grip and load through the same 40 ms low-pass (measured at seed 1:
    # uniform -0.008, label -0.028; the label box's torsion-dominated margin is the noisier)
    assert abs(r.R_y_at_pivot_onset) <= 0.05
    assert r.final_rotation_rad > 0.1  # it did pivot under gravity
    before = run.trace[run.trace["t"] < t_release]
    assert before["R_y_pred"].mean() > 0.1  # safely held: well inside the surface


@pytest.mark.drake
def test_quick_lift_carries_the_object_up_with_a_sufficient_grip() -> None:
    """Scenario (b) machinery: the arm lifts the resting object by the planned height; a
    constant grip 10 % above the static need holds it at slow speed (ground truth)."""
    from affordance.regulation.lift import LiftScenarioConfig, run_quick_lift

    config = LiftScenarioConfig(speed="slow", lift_height_m=0.04, hold_s=0.2, seed=2)
    run = run_quick_lift(config, "constant")
    r, trace = run.result, run.trace
    assert r.held and not r.dropped and r.max_slip_m < 1e-3
    before = trace[trace["t"] < config.lift_start_s]
    after = trace[trace["t"] > config.duration_s - 0.1]
    weight = get_object(config.object_name).mass_kg * 9.81
    assert before["gt_f_t_N"].mean() < 0.9 * weight  # the table carried part of it
    assert after["gt_f_t_N"].mean() == pytest.approx(weight, rel=0.05)  # now the hand does


@pytest.mark.drake
@pytest.mark.slow
def test_stiffer_arm_keeps_the_fast_lift_on_its_line() -> None:
    """The fast lift is a straight vertical line.  Holding the label box with a firm 30 N,
    the hand wanders 1.65 mm sideways with the station's default joint impedance and 0.58 mm
    with the lift's stiffness (x4 kp, x2 kd: natural frequencies x2, damping ratios kept);
    in the quick lift itself, 3.6 and 1.2 mm (:data:`ARM_STIFFNESS_SCALE`).
    ``scale_arm_gains`` by hand."""
    from affordance.regulation.lift import (
        LIFT_SPEEDS,
        LiftScenarioConfig,
        build_lift_loop,
    )
    from affordance.regulation.scenarios import _models, grasp_scenario
    from affordance.world import scale_arm_gains

    base = grasp_scenario("label_box", 0.03, 1.2, noise=False, seed=0)
    kp0, kd0 = list(base.sides["left"].arm_driver.kp), list(base.sides["left"].arm_driver.kd)
    scale_arm_gains(base, 4.0, ["left"])
    assert base.sides["left"].arm_driver.kp == [4.0 * k for k in kp0]
    assert base.sides["left"].arm_driver.kd == [2.0 * k for k in kd0]
    with pytest.raises(ValueError, match="scale"):
        scale_arm_gains(base, 0.0, ["left"])

    wander = {}
    for scale in (1.0, 4.0):
        config = LiftScenarioConfig(
            object_name="label_box",
            speed="fast",
            noise=False,
            hold_s=0.1,
            arm_stiffness_scale=scale,
        )
        scenario = grasp_scenario("label_box", config.grasp_x_m, 1.2, noise=False, seed=0)
        scale_arm_gains(scenario, scale, ["left"])
        model, _ = _models(get_object("label_box"), config.grasp_x_m, None)
        loop = build_lift_loop(
            scenario, controller_spec("constant", force_N=30.0), model, config,
            LIFT_SPEEDS["fast"], 30.0,
        )  # fmt: skip
        loop.advance(config.lift_start_s)
        p0 = loop.station.X_WH(loop.root_context, "left").translation().copy()
        path: list[np.ndarray] = []

        def log(step, loop=loop, path=path) -> None:
            path.append(loop.station.X_WH(step.root, "left").translation())

        loop.advance(config.duration_s, [log])
        p = np.array(path)
        wander[scale] = float(np.hypot(p[:, 0] - p0[0], p[:, 1] - p0[1]).max())
        rise = float(np.ptp(p[:, 2]))  # it did lift
        assert 0.9 * config.lift_height_m < rise < 1.1 * config.lift_height_m, scale
    assert wander[1.0] > 1e-3 and wander[4.0] < 0.5 * wander[1.0], wander


def test_hand_inertia_compensation_leaves_the_grasp_load() -> None:
    """Newton-Euler below the sensor: in the fast lift (noiseless sensor) the wrist reading
    carries the 0.6 kg hand's inertia, > 1 N over the pads' load; adding the hand's dL/dt
    (from joint states only) leaves the load the pads carry to within 0.03 N and 2 mN m."""
    from affordance.regulation.lift import LIFT_STAGES, LiftScenarioConfig, run_quick_lift
    from affordance.regulation.shaping import LeverFilter, with_stage

    errors = {}
    for on in (False, True):
        config = LiftScenarioConfig(  # no lever filter: its lag is not the hand's inertia
            object_name="label_box",
            speed="fast",
            noise=False,
            inertia_compensation=on,
            stages=with_stage(LIFT_STAGES, LeverFilter, None),
        )
        trace = run_quick_lift(config, "slip_avoidance").trace
        moving = trace[trace["t"] > config.lift_start_s]
        errors[on] = (
            float((moving["f_t_N"] - moving["gt_f_t_N"]).abs().max()),
            float((moving["tau_n_Nm"] - moving["gt_tau_n_Nm"]).abs().max()),
        )
    assert errors[False][0] > 1.0
    assert errors[True][0] < 0.03 and errors[True][1] < 2e-3


def test_cli_rejects_bad_input_without_a_traceback() -> None:
    from typer.testing import CliRunner

    from affordance.cli import app

    runner = CliRunner()
    for args, message in (
        (["--scenario", "pour", "--object", "bowl"], "cereal_box only"),
        (["--scenario", "juggling"], "--scenario must be"),
        (["--scenario", "load", "--controller", "magic"], "controller must be one of"),
        (["--scenario", "load", "--variant", "heat"], "variant must be"),
        (["--scenario", "pivot", "--object", "bowl"], "no default pivoting grasp"),
        (["--scenario", "lift", "--speed", "warp"], "speed must be one of"),
        (["--scenario", "lift", "--model", "/nonexistent/m.json"], "no affordance model file"),
        (["--scenario", "pivot", "--all", "--model", __file__], "needs --object"),
        (["--scenario", "load", "--set-point", "0.2"], "is gsm_pi's"),
        (["--scenario", "load", "--controller", "gsm_pi", "--set-point", "1.5"], "in (-1, 1)"),
        (["--scenario", "lift", "--controller", "gsm_pi", "--set-point", "0.2", "--all"], "single"),
    ):
        result = runner.invoke(app, ["regulate", *args])
        assert result.exit_code == 2, args
        assert message in result.output, (args, result.output)
        assert "Traceback" not in result.output


def test_controller_spec_names_a_bad_setting() -> None:
    assert controller_spec("gsm_pi", grip="command").grip == "command"
    with pytest.raises(ValueError, match="grip must be 'measured' or 'command', got 'servo'"):
        controller_spec("gsm_pi", grip="servo")
    with pytest.raises(ValueError, match="gsm_pi has no setting 'margin'"):
        controller_spec("gsm_pi", margin=2.0)  # another controller's setting
    with pytest.raises(ValueError, match="controller must be one of gsm_pi, slip_avoidance"):
        controller_spec("magic")


def test_a_controller_spec_is_a_tagged_union_in_yaml(tmp_path) -> None:
    """One config per controller; a file names it with ``kind:`` (the typed loader)."""
    from affordance._config import ConfigError, load_config
    from affordance.regulation.controller_specs import (
        ControllerSpec,
        HoldGate,
        PeakHold,
        SlipAvoidanceSpec,
    )

    path = tmp_path / "c.yaml"
    path.write_text("kind: slip_avoidance\nhold: {static_filter_s: 0.01, gate: {sigmas: 4}}\n")
    spec = load_config(path, ControllerSpec)
    hold = PeakHold(0.05, 0.01, gate=HoldGate(4.0, 0.1))
    assert spec == SlipAvoidanceSpec(hold=hold) and spec.hold.gate.sigmas == 4.0
    path.write_text("kind: slip_avoidance\nhold: {gate: {sigmas: 4}}\n")
    with pytest.raises(ConfigError, match=r"c\.yaml: hold: the hold's gate switches its low-pass"):
        load_config(path, ControllerSpec)  # a stage that needs another
    path.write_text("kind: pid\nsetpoint: 0.2\n")
    with pytest.raises(ConfigError, match=r"c\.yaml: setpoint: unknown field"):
        load_config(path, ControllerSpec)


def test_lag_compensator_by_hand_and_its_response_time() -> None:
    """First command by hand; with the compensator the modelled grip reaches 63 % of a step
    after T_d (not T_a); a saturated command is what the model is advanced with."""
    from affordance.control.actuator import GripperLagCompensator, GripperLagConfig

    t_a, t_d = 0.03, 0.005
    comp = GripperLagCompensator(lambda f: t_a, GripperLagConfig(t_d, 0.0, 40.0))
    comp.reset(2.0)
    a_a, a_d = -math.expm1(-DT / t_a), -math.expm1(-DT / t_d)
    u0 = comp.step(4.0, DT)
    assert u0 == pytest.approx(2.0 + a_d / a_a * 2.0, rel=1e-12)  # 12.6 N: a bigger step
    assert comp.force_hat_N == pytest.approx(2.0 + a_d * 2.0, rel=1e-12)
    n = round(t_d / DT)  # ~T_d later: 1 - 1/e of the way
    for _ in range(n - 1):
        comp.step(4.0, DT)
    assert (comp.force_hat_N - 2.0) / 2.0 == pytest.approx(-math.expm1(-n * DT / t_d), rel=1e-9)
    comp.reset(2.0)
    assert comp.step(100.0, DT) == 40.0  # clipped to the gripper's range ...
    assert comp.force_hat_N == pytest.approx(2.0 + a_a * 38.0, rel=1e-12)  # ... and modelled so


def test_slip_avoidance_peak_hold_by_hand() -> None:
    """The PeakHold stage: a rise of alpha_s f_nLS passes at once, a fall decays with
    exp(-dt/T) towards it ([Costanzo]'s controller, no hold: the fall passes at once)."""
    from affordance.control.slip import PeakHold, SlipAvoidanceConfig, SlipAvoidanceController

    def ctrl(hold):
        c = SlipAvoidanceController(
            lambda f_t, tau: f_t / 2.0,
            lambda f, f_t, tau: 1.0,
            SlipAvoidanceConfig(alpha_d_N_s_per_rad=0.0, hold=hold),
        )
        c.reset(1.2)
        return c

    held, plain = ctrl(PeakHold(0.05)), ctrl(None)
    assert held.step(20.0, 0.0, DT) == pytest.approx(11.0)  # rise: 1.1 * 20 / 2 at once
    a = math.exp(-DT / 0.05)
    assert held.step(10.0, 0.0, DT) == pytest.approx(a * 11.0 + (1 - a) * 5.5, rel=1e-12)
    plain.step(20.0, 0.0, DT)
    assert plain.step(10.0, 0.0, DT) == pytest.approx(5.5)
    assert "reference_N" in held.state_names() and "torque_filtered_Nm" in held.state_names()
    # static_filter_s: the hold acts on the static term low-passed (ZOH, primed by the first
    # sample); a rise of the unfiltered term still passes at once
    lp = SlipAvoidanceController(
        lambda f_t, tau: f_t / 2.0,
        lambda f, f_t, tau: 1.0,
        SlipAvoidanceConfig(alpha_d_N_s_per_rad=0.0, hold=PeakHold(0.05, static_filter_s=0.004)),
    )
    lp.reset(1.2)
    assert lp.step(20.0, 0.0, DT) == pytest.approx(11.0)
    b = math.exp(-DT / 0.004)
    sf = b * 11.0 + (1 - b) * 5.5  # the filtered static term after the fall to 5.5
    assert lp.step(10.0, 0.0, DT) == pytest.approx(a * 11.0 + (1 - a) * sf, rel=1e-12)
    assert lp.step(30.0, 0.0, DT) == pytest.approx(16.5)  # a rise: at once
    state = lp.get_state()
    assert lp.step(math.nan, 0.0, DT) == lp.command_N and lp.fault  # NaN: held, flagged
    assert lp.get_state()[:-1] == state[:-1]  # ... and the filters untouched
    # hold_noise_sigmas: the hold decays towards the static term less n alpha_s (f_nLS(f_t +
    # std) - f_nLS(f_t)) = 2 * 1.1 * 1 / 2 = 1.1 N, never below the term; a rise in full
    nz = SlipAvoidanceController(
        lambda f_t, tau: f_t / 2.0,
        lambda f, f_t, tau: 1.0,
        SlipAvoidanceConfig(
            alpha_d_N_s_per_rad=0.0,
            hold=PeakHold(
                0.05,
                noise_sigmas=2.0,
                noise_std_f_t_N=1.0,
                noise_std_tau_n_Nm=1e-3,  # f_nLS does not depend on tau here: no allowance
            ),
        ),
    )
    nz.reset(1.2)
    assert nz.step(20.0, 0.0, DT) == pytest.approx(11.0)
    assert nz.step(10.0, 0.0, DT) == pytest.approx(a * 11.0 + (1 - a) * 4.4, rel=1e-12)
    assert nz.step(30.0, 0.0, DT) == pytest.approx(16.5)
    n_fall = 0
    while nz.step(10.0, 0.0, DT) > 5.5:  # falls faster than to 5.5, and stops there
        n_fall += 1
    k = math.log((16.5 - 4.4) / (5.5 - 4.4)) / (DT / 0.05)  # samples to reach 5.5 from 16.5
    assert n_fall == math.floor(k) and nz.reference_N == 5.5


@pytest.mark.drake
@pytest.mark.slow
def test_quick_lift_slip_avoidance_holds_at_both_speeds() -> None:
    """Scenario (b), [Costanzo] Figs. 5-6: from a 1.2 N pre-grip the grip follows the load as
    the lift moves the unknown weight onto the hand; goals (ground truth): no drop,
    translational slip <= 1 mm, mean grip <= 1.25x the minimum.  The same controller with the
    finger servo's own 25-55 ms force lag (no compensation) lets the fast lift pivot away."""
    from dataclasses import replace

    from affordance.regulation.lift import LiftScenarioConfig, run_quick_lift
    from affordance.regulation.shaping import LagCompensation, with_stage

    slow = LiftScenarioConfig(speed="slow", lift_height_m=0.04, hold_s=0.3, seed=1)
    fast = LiftScenarioConfig(speed="fast", hold_s=0.3, seed=1)
    for config in (slow, fast):
        r = run_quick_lift(config, "slip_avoidance").result
        assert not r.dropped and r.held, config.speed
        assert r.max_slip_m <= 1e-3 and r.max_rotation_rad < 0.05, config.speed
        assert 1.0 < r.mean_grip_force_ratio <= 1.25, config.speed
        assert r.fault_samples == 0
    no_lag = with_stage(fast.stages, LagCompensation, None)
    lagging = run_quick_lift(replace(fast, stages=no_lag), "slip_avoidance").result
    assert lagging.dropped and lagging.max_rotation_rad > 0.3


@pytest.mark.drake
@pytest.mark.slow
def test_quick_lift_partial_slip_at_lift_off_is_not_a_grasp_failure(monkeypatch) -> None:
    """The cereal box's fast lift, seed 1: at lift-off the box tilts in the compliant pads and
    slides on ONE pad (at ~60 % of the grasp's capacity) while it sticks on the other.  With
    per-pad stick/slip states (the pad that sticks keeps mu_s) slipping avoidance holds it
    within the goals; the former global law (every pad kinetic once one slips) turns the
    local slip into the whole box spinning at the kinetic level, which alpha_s = 1.1 of the
    measured (kinetic) load cannot stop (measured: 0.034 rad, 1.23x with the per-pad law;
    0.14 rad, 1.33x with the global one).  Without the lever filter and at the station's
    default arm stiffness, where this was measured: with the filter the lift-off's torsion is
    less noisy and even the global law holds the box (0.005 rad)."""
    import functools

    from affordance.regulation.lift import LIFT_STAGES, LiftScenarioConfig, run_quick_lift
    from affordance.regulation.shaping import LeverFilter, with_stage
    from affordance.sim.stick_slip import StickSlipFriction
    from affordance.world import world as grasp_world

    config = LiftScenarioConfig(
        object_name="cereal_box",
        speed="fast",
        seed=1,
        stages=with_stage(LIFT_STAGES, LeverFilter, None),
        arm_stiffness_scale=1.0,
    )
    r = run_quick_lift(config, "slip_avoidance").result
    assert not r.dropped and r.max_slip_m <= 1e-3 and r.max_rotation_rad < 0.05
    assert r.mean_grip_force_ratio <= 1.25
    monkeypatch.setattr(
        grasp_world, "StickSlipFriction", functools.partial(StickSlipFriction, partial_slip=False)
    )
    old = run_quick_lift(config, "slip_avoidance").result
    assert old.max_rotation_rad > 0.1 and old.mean_grip_force_ratio > 1.25


@pytest.mark.drake
@pytest.mark.slow
def test_pouring_turns_the_box_in_the_hand_without_translation() -> None:
    """Scenario (d), [Vina] Fig. 6: resting on the bowl's rim, the box turns in the hand as
    the arm rises (controlled sliding, margin 2), sliding < 1 mm; at [Costanzo]'s published
    target (margin 1) the pads let it slide down instead of turning."""
    from affordance.regulation.pour import PourScenarioConfig, run_pouring

    config = PourScenarioConfig(hold_s=0.1)
    run = run_pouring(config, "controlled_sliding")
    r = run.result
    assert not r.dropped and r.max_slip_m < 1e-3
    assert abs(r.final_rotation_x_rad) > 0.1  # it turned in the hand ...
    assert r.on_rim_at_end  # ... still resting on the rim
    published = run_pouring(config, controller_spec("controlled_sliding", margin=1.0))
    assert published.result.max_slip_m > 5e-3  # slid down the pads
    assert abs(published.result.final_rotation_x_rad) < 0.05


def test_slip_avoidance_hold_gate_takes_the_unfiltered_term_only_while_the_load_moves() -> None:
    """The hold's gate (HoldGate): the hold takes the unfiltered static term while it differs
    from its low-pass by more than 3 noise std (here 3 x 1.1 x 1 N / 2 = 1.65 N) and for
    ``transient_hold_s`` after; once the load has been still that long, the low-passed one.
    So a fall right after a move is held like the unfiltered hold, while a one-sample rise
    within the noise passes at once but is not held."""
    from affordance.control import SlipAvoidanceConfig, SlipAvoidanceController
    from affordance.control.slip import HoldGate, PeakHold

    gate = HoldGate(sigmas=3.0, hold_s=0.1)
    hold = PeakHold(0.05, 0.004, gate, noise_std_f_t_N=1.0, noise_std_tau_n_Nm=0.0)
    ctrl = SlipAvoidanceController(
        lambda f_t, tau: f_t / 2.0,
        lambda f, f_t, tau: 1.0,
        SlipAvoidanceConfig(alpha_d_N_s_per_rad=0.0, hold=hold),
    )
    a, b = math.exp(-DT / 0.05), math.exp(-DT / 0.004)
    ctrl.reset(1.2)
    for _ in range(100):  # 0.15 s still at f_t = 20 N: static term 11 N
        assert ctrl.step(20.0, 0.0, DT) == pytest.approx(11.0)
    assert ctrl.since_transient_s > 0.1
    # within the noise: a one-sample rise to 11.55 N passes at once ...
    assert ctrl.step(21.0, 0.0, DT) == pytest.approx(11.55)
    sf1 = b * 11.0 + (1 - b) * 11.55
    assert ctrl.reference_N == pytest.approx(sf1, rel=1e-12)  # ... but the hold takes the LP
    sf2 = b * sf1 + (1 - b) * 11.0
    back = ctrl.step(20.0, 0.0, DT)
    assert back == pytest.approx(a * sf1 + (1 - a) * sf2, rel=1e-12)
    assert back < a * 11.55 + (1 - a) * 11.0 - 0.3  # the unfiltered hold would keep the spike
    # a move beyond the noise (a fall to 5.5 N): the hold takes the unfiltered term
    ref = ctrl.reference_N
    assert ctrl.step(10.0, 0.0, DT) == pytest.approx(a * ref + (1 - a) * 5.5, rel=1e-12)
    assert ctrl.since_transient_s == 0.0
    with pytest.raises(ValueError, match="static_filter_s > 0"):
        PeakHold(0.05, gate=gate)
    with pytest.raises(ValueError, match="noise_std_f_t_N or noise_std_tau_n_Nm"):
        PeakHold(0.05, 0.01, gate, noise_std_f_t_N=0.0, noise_std_tau_n_Nm=0.0)
    with pytest.raises(TypeError, match="hold must be a PeakHold"):
        SlipAvoidanceConfig(hold=gate)


def test_the_lift_presets_are_typed_yaml(tmp_path) -> None:
    """The quick lift's controller presets are a YAML file read by the typed loader; a wrong
    one is one line naming the file, the key and what was expected."""
    from affordance._config import ConfigError, load_config
    from affordance.regulation.controller_specs import ControllerSpec, SlipAvoidanceSpec
    from affordance.regulation.lift import PRESETS_PATH, SLIP_RELEASE_S, lift_presets

    presets = lift_presets()
    assert isinstance(presets["slip_avoidance"], SlipAvoidanceSpec)
    assert presets["slip_avoidance"].hold.release_time_constant_s == SLIP_RELEASE_S == 0.05
    assert presets["gsm_pi"].grip == "command" and "pid" not in presets
    bad = tmp_path / "quick_lift.yaml"
    bad.write_text(
        PRESETS_PATH.read_text().replace("static_filter_s: 0.01", "static_filter_s: x", 1)
    )
    with pytest.raises(ConfigError) as info:
        load_config(bad, dict[str, ControllerSpec])
    assert str(info.value).startswith(
        f"{bad}: slip_avoidance.hold.static_filter_s: expected a number"
    )


@pytest.mark.parametrize(
    ("module", "name", "text", "field", "value"),
    [
        ("scenarios", "LoadScenarioConfig", "variant: torque\nseed: 2\n", "variant", "torque"),
        ("lift", "LiftScenarioConfig", "speed: fast\nobject_name: label_box\n", "speed", "fast"),
        ("scenarios", "PivotScenarioConfig", "release: ramp\n", "release", "ramp"),
        ("pour", "PourScenarioConfig", "sliding_margin: 3\n", "sliding_margin", 3.0),
    ],
)
def test_scenario_configs_load_from_yaml(tmp_path, module, name, text, field, value) -> None:
    """Every regulation scenario config is typed data for the one loader: its checks too."""
    import importlib

    from affordance._config import ConfigError, load_config

    cls = getattr(importlib.import_module(f"affordance.regulation.{module}"), name)
    path = tmp_path / "s.yaml"
    path.write_text(text)
    assert getattr(load_config(path, cls), field) == value
    path.write_text("seed: x\n")
    with pytest.raises(ConfigError, match=r"s\.yaml: seed: expected an integer, got 'x'"):
        load_config(path, cls)
    path.write_text("settle_s: -1\n")
    with pytest.raises(ConfigError, match=r"s\.yaml: settle_s must be"):
        load_config(path, cls)  # the config's own range check, one line naming the file
