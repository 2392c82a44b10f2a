"""The simulation core (affordance.world): the one step loop and its observers, the typed
truth records, the scenario builder."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("pydrake")

from pydrake.systems.analysis import Simulator

from affordance.world import GraspTruth, Trace, advance, grasp_scenario, scale_arm_gains
from affordance.world.rig import RigConfig, build_rig

pytestmark = pytest.mark.drake


def _rig_simulator(**kw):
    rig = build_rig(RigConfig(motion="slide", duration_s=0.3, log_truth=False, **kw))
    sim = Simulator(rig.diagram)
    sim.Initialize()
    return rig, sim


class _CountingLaw:
    """A law wrapper that counts contact parses (``pad_truth``) and updates."""

    def __init__(self, law) -> None:
        self.law, self.parses, self.fed = law, 0, 0

    def __getattr__(self, name):
        return getattr(self.law, name)

    def pad_truth(self, root):
        self.parses += 1
        return self.law.pad_truth(root)

    def update(self, root, truth=None):
        self.fed += truth is not None
        return self.law.update(root, truth)


@pytest.mark.parametrize("stop_at", [1, 7, 40])
def test_an_observer_stops_the_loop_after_its_step(stop_at: int) -> None:
    rig, sim = _rig_simulator()
    law = rig.make_law()
    seen = []

    def observer(step):
        seen.append((step.k, step.t))
        return step.k >= stop_at

    stats = advance(sim, law, 0.2, [observer], reset=True)
    h = rig.plant.time_step()
    assert stats.stopped and stats.steps == stop_at == len(seen)
    assert [k for k, _ in seen] == list(range(1, stop_at + 1))
    assert sim.get_context().get_time() == stop_at * h == seen[-1][1]


@pytest.mark.parametrize("feed_truth", [False, True])
def test_the_pad_truth_is_parsed_at_most_once_per_step(feed_truth: bool) -> None:
    """With ``feed_truth`` the law's parse is the observers' (one per step); without it the
    observers' first use parses and a second use reuses it."""
    rig, sim = _rig_simulator()
    law = _CountingLaw(rig.make_law())
    law.reset(sim.get_mutable_context())
    law.parses = 0
    reads = []

    def reader(step):
        a, b = step.pad_truth, step.pad_truth
        reads.append(a is b)

    stats = advance(sim, law, 0.05, [reader], feed_truth=feed_truth)
    assert all(reads) and len(reads) == stats.steps > 0
    if feed_truth:
        assert law.parses == stats.steps and law.fed == stats.steps
    else:  # one parse for the reader per step, plus the law's own at its cadence
        assert stats.steps <= law.parses <= 2 * stats.steps and law.fed == 0


def test_without_law_or_observers_the_loop_is_one_advance_and_needs_a_step() -> None:
    _, sim = _rig_simulator()
    stats = advance(sim, None, 0.1, dt=1.0 / 650.0)
    assert stats.steps == 65 and not stats.stopped and sim.get_context().get_time() == 0.1
    with pytest.raises(ValueError, match="dt is required"):
        advance(sim, None, 0.2)
    with pytest.raises(ValueError, match="t_final must be >="):
        advance(sim, None, 0.05, dt=1.0 / 650.0)


def test_trace_records_are_typed_columns() -> None:
    trace = Trace(GraspTruth)
    for k in range(3):
        trace.append(0.1 * k, GraspTruth(float(k), 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 0.0, -0.01))
    df = trace.to_pandas(prefix="gt_")
    assert list(df.columns) == ["t", *(f"gt_{n}" for n in trace.names)]
    assert df["gt_f_t_N"].tolist() == [0.0, 1.0, 2.0] and trace.last().pose_x_m == -0.01
    assert trace.array().shape == (3, 9) and len(trace) == 3


@pytest.mark.parametrize("right_x_m", [None, -0.05])
def test_grasp_scenario_arranges_both_hands(right_x_m) -> None:
    scenario, spec = grasp_scenario(
        "uniform_box", 0.02, noise=True, sensor_seeds=(3, 4), right_x_m=right_x_m,
        setup_force_N=10.0, left_angle_rad=0.1,
    )  # fmt: skip
    left, right = scenario.sides["left"], scenario.sides["right"]
    X = left.grasp.X_OH.GetDeterministicValue()
    assert X.translation()[0] == 0.02
    assert left.grasp.width_m < spec.thickness_at(0.02)  # pressed in by the set-up force
    assert (right.grasp is None) == (right_x_m is None)
    if right_x_m is not None:
        assert right.grasp.X_OH.GetDeterministicValue().translation()[0] == right_x_m
    assert [s.ft_sensor.seed for s in scenario.sides.values()] == [3, 4]
    assert all(s.ft_sensor.noise for s in scenario.sides.values())
    with pytest.raises(ValueError, match="one seed per side"):
        grasp_scenario("uniform_box", 0.0, noise=False, sensor_seeds=(1,))


def test_scale_arm_gains_keeps_the_damping_ratio() -> None:
    scenario, _ = grasp_scenario("uniform_box", 0.0, noise=False, sensor_seeds=(0, 0))
    kp = list(scenario.sides["left"].arm_driver.kp)
    kd = list(scenario.sides["left"].arm_driver.kd)
    kp_r = list(scenario.sides["right"].arm_driver.kp)
    scale_arm_gains(scenario, 4.0, ["left"])
    d = scenario.sides["left"].arm_driver
    ratio = [b / (2 * math.sqrt(a)) for a, b in zip(d.kp, d.kd, strict=True)]
    assert np.allclose(ratio, [b / (2 * math.sqrt(a)) for a, b in zip(kp, kd, strict=True)])
    assert d.kp == [4.0 * k for k in kp] and scenario.sides["right"].arm_driver.kp == kp_r
    with pytest.raises(ValueError, match="scale"):
        scale_arm_gains(scenario, -1.0)
