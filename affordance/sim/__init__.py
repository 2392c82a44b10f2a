"""Simulation physics: wrist F/T sensor, stick/slip friction, contact ground truth, pads.

Modules (import them directly; this package imports pydrake):

* :mod:`affordance.sim.ft_sensor` -- 650 Hz wrist F/T sensor from a weld joint's reaction,
  ATI Mini45 noise and quantization, taring.
* :mod:`affordance.sim.stick_slip` -- static/kinetic Coulomb friction for Drake's discrete
  solvers by switching coefficients in the SceneGraph context.
* :mod:`affordance.sim.contact_truth` -- GROUND TRUTH pad/object contact forces, torsion and
  slip (validation only).
* :mod:`affordance.sim.pads` -- compliant hydroelastic sphere pads and their torsional limit.

The step loop that applies the law, and the minimal two-pad rig, are in the simulation
core :mod:`affordance.world` (one layer up: it builds the station).
"""
