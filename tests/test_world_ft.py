"""The wrist F/T as a step-loop observer (affordance.world.ft): the same readings, bit for
bit, as the F/T sensor system logs at 650 Hz, and clear errors for what it cannot sample."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pydrake")

from pydrake.systems.analysis import Simulator

from affordance.sim.ft_sensor import FTSensorNoise
from affordance.world import advance
from affordance.world.ft import WristFTRecord
from affordance.world.rig import RigConfig, build_rig

pytestmark = pytest.mark.drake

NOISES = {
    "mini45": FTSensorNoise(),
    "noiseless": FTSensorNoise.noiseless(),
    "drift, force axes unquantized": FTSensorNoise(0.02, 0.001, 0.0, 1 / 752, 0.3, 0.002),
}


@pytest.mark.parametrize("noise", list(NOISES), ids=list(NOISES))
@pytest.mark.parametrize("motion", ["slide", "twist"])
def test_the_record_reads_what_the_sensor_system_logs(noise: str, motion: str) -> None:
    config = RigConfig(motion=motion, duration_s=0.35, ft_noise=NOISES[noise], seed=11,
                       log_truth=False)  # fmt: skip
    rig = build_rig(config)
    sim = Simulator(rig.diagram)
    sim.Initialize()
    record = WristFTRecord(rig.plant, {"left": (rig.wrist_joint, config.ft_rate_hz,
                                                NOISES[noise], config.seed)})  # fmt: skip
    record.sample(sim.get_context())
    law = rig.make_law()
    advance(sim, law, config.end_s, [record], reset=True)
    ctx = sim.get_context()
    logged = rig.loggers["wrench_S"].FindLog(ctx).data().T
    logged_true = rig.loggers["wrench_S_true"].FindLog(ctx).data().T
    assert len(record) == logged.shape[0] > 300
    assert np.array_equal(record.wrench_S_true("left"), logged_true)
    assert np.array_equal(record.wrench_S("left"), logged)
    assert np.abs(logged_true).max() > 1.0  # the grip loads the wrist: not a trivial match


def test_measure_of_no_samples_is_empty() -> None:
    assert FTSensorNoise().measure(np.zeros((0, 6)), seed=0).shape == (0, 6)


def test_the_record_names_what_it_cannot_sample() -> None:
    rig = build_rig(RigConfig(motion="hold", duration_s=0.1, log_truth=False))
    with pytest.raises(ValueError, match="must equal the plant's step rate"):
        WristFTRecord(rig.plant, {"left": (rig.wrist_joint, 1300.0, FTSensorNoise(), 0)})
    with pytest.raises(ValueError, match="must be an FTSensorNoise"):
        WristFTRecord(rig.plant, {"left": (rig.wrist_joint, 650.0, "mini45", 0)})
    with pytest.raises(ValueError, match="must be a WeldJoint, got a 'prismatic' joint"):
        WristFTRecord(rig.plant, {"left": (rig.plant.GetJointByName("slide"), 650.0,
                                           FTSensorNoise(), 0)})  # fmt: skip
    record = WristFTRecord(rig.plant, {"left": (rig.wrist_joint, 650.0, FTSensorNoise(), 0)})
    with pytest.raises(ValueError, match="no F/T sensor on side 'right'"):
        record.wrench_S("right")
