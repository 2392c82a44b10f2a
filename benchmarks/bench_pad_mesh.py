"""Pad mesh level vs torsion accuracy and contact-query cost (static, one pad on a plane).

Run: ``.venv/bin/python benchmarks/bench_pad_mesh.py``.  For each ``resolution_hint`` of the
compliant sphere pad (R = 10 mm, E = 1 MPa) the pad is pressed into a rigid plane until the
hydroelastic patch carries F (bisection on the depth); the patch's torsional limit
``sum p |r| dA`` (mu = 1) is compared with the finite-depth sphere law
(:func:`affordance.friction.hydroelastic_sphere_slip_torque`, ``exact=True``), and one
``ComputeContactSurfaces`` query is timed (median of 200).  This is the accuracy side of
docs/PERFORMANCE.md: the cheaper level-1 mesh is off by up to 20 %.
"""

from __future__ import annotations

import os
import statistics
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np

R_M, E_PA = 0.01, 1.0e6
FORCES_N = (2.0, 5.0, 10.0, 20.0, 25.0)


def _pressed_pad(hint_m: float):
    from pydrake.geometry import (
        AddCompliantHydroelasticProperties,
        AddContactMaterial,
        AddRigidHydroelasticProperties,
        Box,
        ProximityProperties,
        Sphere,
    )
    from pydrake.math import RigidTransform
    from pydrake.multibody.plant import AddMultibodyPlant, CoulombFriction, MultibodyPlantConfig
    from pydrake.systems.framework import DiagramBuilder

    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=1 / 650, contact_model="hydroelastic_with_fallback"),
        builder,
    )
    rigid = ProximityProperties()
    AddRigidHydroelasticProperties(1.0, rigid)
    AddContactMaterial(friction=CoulombFriction(1.0, 1.0), properties=rigid)
    plant.RegisterCollisionGeometry(
        plant.world_body(), RigidTransform([0, 0, -0.05]), Box(0.2, 0.2, 0.1), "plane", rigid
    )
    pad = plant.AddRigidBody("pad")
    soft = ProximityProperties()
    AddContactMaterial(friction=CoulombFriction(1.0, 1.0), properties=soft)
    AddCompliantHydroelasticProperties(hint_m, E_PA, soft)
    plant.RegisterCollisionGeometry(pad, RigidTransform(), Sphere(R_M), "pad", soft)
    plant.Finalize()
    diagram = builder.Build()
    return diagram, plant, scene_graph, diagram.CreateDefaultContext(), pad


def _patch(plant, scene_graph, context, pad, depth_m):
    from pydrake.geometry import HydroelasticContactRepresentation
    from pydrake.math import RigidTransform

    plant.SetFreeBodyPose(
        plant.GetMyMutableContextFromRoot(context), pad, RigidTransform([0, 0, R_M - depth_m])
    )
    query = scene_graph.get_query_output_port().Eval(scene_graph.GetMyContextFromRoot(context))
    force = torque = 0.0
    faces = 0
    for s in query.ComputeContactSurfaces(HydroelasticContactRepresentation.kPolygon):
        mesh, field = s.poly_mesh_W(), s.poly_e_MN()
        for f in range(mesh.num_faces()):
            c = mesh.element_centroid(f)
            dF = field.EvaluateCartesian(f, c) * mesh.area(f)
            force += dF
            torque += dF * float(np.hypot(c[0], c[1]))
            faces += 1
    return force, torque, faces, query


def main() -> None:
    from pydrake.geometry import HydroelasticContactRepresentation

    from affordance.friction import hydroelastic_sphere_slip_torque

    print("hint m   F N   faces  torsion vs exact law  query us")
    for hint in (0.01, 0.005, 0.0039):
        _diagram, plant, sg, context, pad = _pressed_pad(hint)  # keep the diagram alive
        for target in FORCES_N:
            lo, hi = 1e-5, 6e-3
            for _ in range(40):
                mid = 0.5 * (lo + hi)
                if _patch(plant, sg, context, pad, mid)[0] < target:
                    lo = mid
                else:
                    hi = mid
            force, torque, faces, query = _patch(plant, sg, context, pad, 0.5 * (lo + hi))
            exact = float(hydroelastic_sphere_slip_torque(1.0, force, R_M, E_PA, exact=True))
            times = []
            for _ in range(200):
                t0 = time.perf_counter()
                query.ComputeContactSurfaces(HydroelasticContactRepresentation.kPolygon)
                times.append(time.perf_counter() - t0)
            print(f"{hint:<8g} {force:5.1f} {faces:6d} {100 * (torque / exact - 1):+19.1f} % "
                  f"{1e6 * statistics.median(times):9.0f}")  # fmt: skip


if __name__ == "__main__":
    main()
