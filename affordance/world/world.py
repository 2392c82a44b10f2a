"""The grasp world: the station diagram of a scenario, its simulator and the stick/slip law.

:class:`GraspWorld` builds ``build_station(scenario)``, lets the experiment add its own
systems around it (arm plans, loggers, controllers: the ``wire`` hook), builds the
simulator and the stick/slip friction law of the left pads on the object, and steps it
with the one loop (:func:`affordance.world.loop.advance`).  The training procedures, the
grip-regulation scenarios and the contact-patch measurement are experiments on it.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from affordance.sim.stick_slip import SlipThresholds, StickSlipFriction
from affordance.station import build_station
from affordance.world.loop import Observer, SimulationStats, advance
from affordance.world.truth import GraspLoad, grasp_load

__all__ = ["GRASP_SIDE", "GraspWorld"]

#: The side whose pads the stick/slip law and the ground truth follow (the learning hand).
GRASP_SIDE = "left"


class GraspWorld:
    """One station scene, ready to step.

    Parameters
    ----------
    scenario
        A station scenario (:func:`affordance.world.scene.grasp_scenario`).
    wire
        Optional ``wire(builder, system, station) -> anything``: add and connect the
        experiment's systems around the station's diagram ``system`` in ``builder``; its
        result is kept as :attr:`wiring`.
    spec
        The object's :class:`~affordance.station.objects.ObjectSpec` (default: the
        station's), whose ``mu_static`` / ``mu_kinetic`` the law uses off the friction
        geometries.
    thresholds
        The law's :class:`~affordance.sim.stick_slip.SlipThresholds` (None: its default).
    meshcat
        Optional ``pydrake.geometry.Meshcat`` to draw in.

    Raises ``ValueError`` when the station cannot place the arms (IK of the grasp).
    """

    def __init__(self, scenario, wire: Callable | None = None, *, spec=None,
                 thresholds: SlipThresholds | None = None, meshcat=None) -> None:  # fmt: skip
        self.station = st = build_station(scenario, meshcat=meshcat)
        builder = DiagramBuilder()
        self.system = builder.AddSystem(st.diagram)
        self.wiring = wire(builder, self.system, st) if wire is not None else None
        self.diagram = builder.Build()
        self.simulator = Simulator(self.diagram)
        self.root = self.simulator.get_mutable_context()
        self.spec = st.object_spec if spec is None else spec
        self.pads = st.side(GRASP_SIDE).pad_bodies
        self.law = StickSlipFriction(
            st.plant,
            st.scene_graph,
            st.object_body,
            self.pads,
            self.spec.mu_static,
            self.spec.mu_kinetic,
            thresholds=thresholds,
            geometry_friction=st.geometry_friction(),
        )

    @property
    def plant(self):
        return self.station.plant

    def plant_context(self):
        return self.station.plant_context(self.root)

    def grasp_load(self, pad_truth: Sequence, root=None) -> GraspLoad:
        """GROUND-TRUTH load of the left pads (:func:`~affordance.world.truth.grasp_load`)
        in the left hand's frame H now (or in ``root``, a root context)."""
        return grasp_load(self.station.X_WH(self.root if root is None else root, GRASP_SIDE),
                          pad_truth)  # fmt: skip

    def run(self, t_final: float, observers: Sequence[Observer] = (), *,
            feed_truth: bool = False, reset: bool = False) -> SimulationStats:  # fmt: skip
        """Step to ``t_final`` with the law and ``observers`` (:func:`~affordance.world.
        loop.advance`: ``feed_truth`` shares one contact parse per step with the law)."""
        return advance(self.simulator, self.law, t_final, observers,
                       feed_truth=feed_truth, reset=reset)  # fmt: skip
