"""The simulation core: one grasp world under the procedures, regulation and the truth.

* :mod:`~affordance.world.scene` -- the one scenario builder (grasps, press-in, noise).
* :mod:`~affordance.world.world` -- :class:`GraspWorld`: the station diagram of a scenario,
  the experiment's systems around it, the simulator and the stick/slip law.
* :mod:`~affordance.world.loop` -- :func:`advance`, the one step loop (the only code that
  advances a plant) and its observer protocol.
* :mod:`~affordance.world.truth` -- the grasp load's GROUND TRUTH and typed per-step
  records (:class:`Trace`).

See ``docs/ARCHITECTURE.md`` for where this sits among the layers.
"""

from affordance.world.loop import Observer, SimulationFailed, SimulationStats, Step, advance
from affordance.world.scene import arrange_grasps, grasp_scenario, scale_arm_gains
from affordance.world.truth import GraspLoad, GraspTruth, Trace, grasp_load
from affordance.world.world import GRASP_SIDE, GraspWorld

__all__ = [
    "GRASP_SIDE",
    "GraspLoad",
    "GraspTruth",
    "GraspWorld",
    "Observer",
    "SimulationFailed",
    "SimulationStats",
    "Step",
    "Trace",
    "advance",
    "arrange_grasps",
    "grasp_load",
    "grasp_scenario",
    "scale_arm_gains",
]
