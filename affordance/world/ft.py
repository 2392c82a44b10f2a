"""The wrist F/T sensors as a step-loop observer: the true wrench read once per plant step,
the noise applied to the whole record at the end.

:class:`WristFTRecord` reads the same reaction the station's
:class:`~affordance.sim.ft_sensor.WristFTSensor` reads (the F/T weld's ``-F_CJc_Jc`` in the
sensor frame S, from the plant's sampled reaction forces) after every plant step, and
:meth:`WristFTRecord.wrench_S` applies the sensor's noise, bias walk and quantization to all
samples at once (:meth:`~affordance.sim.ft_sensor.FTSensorNoise.measure`): the same numbers
as that system logged at 650 Hz.  Why: an experiment that only records the reading (the
training procedures) then pays one port evaluation per step instead of the sensor systems'
Python callbacks inside Drake's step (two sensors, four evaluations of the reaction list).
A controller that needs the reading while it runs uses the station's sensor ports.
"""

from __future__ import annotations

import numpy as np

from affordance.sim.ft_sensor import FTSensorNoise

__all__ = ["WristFTRecord"]

_RATE_TOL = 1e-9  # |plant time step * rate - 1| below this: one sample per plant step


class WristFTRecord:
    """Observer: the true wrist wrench of each side at every plant step (one sample each).

    Parameters
    ----------
    plant
        The station's discrete ``MultibodyPlant``; its time step must be the sampling period
        (one sample per step, 1/650 s at 650 Hz).
    sensors
        ``{side: (weld_joint, rate_hz, noise, seed)}``: the F/T weld (parent = flange, child =
        hand), the sampling rate in Hz, the :class:`~affordance.sim.ft_sensor.FTSensorNoise`
        (``FTSensorNoise.noiseless()`` for none) and the noise seed of each sensor.

    Call :meth:`sample` at t = 0 (after the simulator's initialization) and pass the record
    to the step loop as an observer; it then holds samples ``k = 0, 1, ...``.
    """

    def __init__(self, plant, sensors: dict) -> None:
        self._plant = plant
        self._port = plant.get_reaction_forces_output_port()
        h = plant.time_step()
        self.sensors = {}
        for side, (joint, rate_hz, noise, seed) in sensors.items():
            if joint.type_name() != "weld":
                raise ValueError(f"the {side} F/T joint must be a WeldJoint, got a "
                                 f"{joint.type_name()!r} joint")  # fmt: skip
            if abs(h * float(rate_hz) - 1.0) > _RATE_TOL:
                raise ValueError(
                    f"the {side} F/T rate {rate_hz!r} Hz must equal the plant's step rate "
                    f"{1.0 / h!r} Hz (one sample per step); use the station's sensor ports"
                )
            if not isinstance(noise, FTSensorNoise):
                raise ValueError(f"the {side} F/T noise must be an FTSensorNoise, got {noise!r}")
            self.sensors[side] = (int(joint.index()), float(rate_hz), noise, int(seed))
        self._joints = [j for j, *_ in self.sensors.values()]
        self._rows: list[list[np.ndarray]] = []
        self._context = None

    def __len__(self) -> int:
        return len(self._rows)

    def sample(self, root) -> None:
        """Append the true wrench of every sensor now (``root``: the simulator's context)."""
        if self._context is None:
            self._context = self._plant.GetMyContextFromRoot(root)
        forces = self._port.Eval(self._context)
        row = []
        for j in self._joints:
            F = forces[j]
            row.append(-np.concatenate([F.translational(), F.rotational()]))
        self._rows.append(row)

    def __call__(self, step) -> None:
        self.sample(step.root)

    def wrench_S_true(self, side: str) -> np.ndarray:
        """The noiseless wrench ``[f, t]`` in S of ``side``'s sensor per sample, (n, 6)."""
        i = self._index(side)
        return np.array([row[i] for row in self._rows]).reshape(-1, 6)

    def wrench_S(self, side: str) -> np.ndarray:
        """The reading (noise, bias walk, quantization) of ``side``'s sensor per sample,
        (n, 6): what its :class:`~affordance.sim.ft_sensor.WristFTSensor` would log."""
        true = self.wrench_S_true(side)  # checks the side
        _, rate_hz, noise, seed = self.sensors[side]
        return noise.measure(true, seed, rate_hz)

    def _index(self, side: str) -> int:
        if side not in self.sensors:
            raise ValueError(f"no F/T sensor on side {side!r}; expected one of "
                             f"{sorted(self.sensors)}")  # fmt: skip
        return list(self.sensors).index(side)
