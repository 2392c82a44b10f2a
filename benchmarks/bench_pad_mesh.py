"""Pad mesh level vs torsion accuracy and contact-query cost (static, one pad on a plane).

Run: ``.venv/bin/python benchmarks/bench_pad_mesh.py [--docs PATH | --no-docs]`` (writes its
table into docs/PERFORMANCE.md between the ``pad-mesh`` markers, stamped).  For each
``resolution_hint`` of the compliant sphere pad (R = 10 mm, E = 1 MPa) the pad is pressed
into a rigid plane until the hydroelastic patch carries F (bisection on the depth); the
patch's torsional limit ``sum p |r| dA`` (mu = 1) is compared with the finite-depth sphere law
(:func:`affordance.friction.hydroelastic_sphere_slip_torque`, ``exact=True``), and one
``ComputeContactSurfaces`` query is timed (median of 200).  This is the accuracy side of
docs/PERFORMANCE.md: the cheaper level-1 mesh is off by up to 20 %.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from pathlib import Path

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


LEVELS = {0.01: "10 mm (level 1)", 0.005: "5 mm (level 2, the default)", 0.0039: "3.9 mm (level 3)"}
DOCS = Path(__file__).resolve().parents[1] / "docs" / "PERFORMANCE.md"


def _span(values, fmt: str, unit: str = "") -> str:
    lo, hi = min(values), max(values)
    return f"{lo:{fmt}}{unit}" if lo == hi else f"{lo:{fmt}}{unit} to {hi:{fmt}}{unit}"


def measure() -> list[list[str]]:
    """Per mesh level: patch faces, torsion vs the law (%) and one query (us) over FORCES_N."""
    from pydrake.geometry import HydroelasticContactRepresentation

    from affordance.friction import hydroelastic_sphere_slip_torque

    print("hint m   F N   faces  torsion vs exact law  query us")
    rows = []
    for hint, label in LEVELS.items():
        _diagram, plant, sg, context, pad = _pressed_pad(hint)  # keep the diagram alive
        faces_all, errors, queries = [], [], []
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
            us = 1e6 * statistics.median(times)
            faces_all.append(faces)
            errors.append(100 * (torque / exact - 1))
            queries.append(us)
            print(f"{hint:<8g} {force:5.1f} {faces:6d} {errors[-1]:+19.1f} % {us:9.0f}")
        rows.append([label, _span(faces_all, "d"), _span(errors, "+.1f", " %"),
                     _span(queries, ".0f", " us")])  # fmt: skip
    return rows


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--docs", type=Path, default=DOCS, help="document whose table to rewrite")
    ap.add_argument("--no-docs", action="store_true", help="print only")
    args = ap.parse_args(argv)
    rows = measure()
    if args.no_docs:
        return
    from affordance._doctable import markdown_table, write_tables

    header = ["`resolution_hint`", "patch faces", "torsion vs the law", "one contact query"]
    command = "python benchmarks/bench_pad_mesh.py" + (
        "" if args.docs == DOCS else f" --docs {args.docs}")  # fmt: skip
    print("wrote", write_tables(args.docs, {"pad-mesh": markdown_table(header, rows)},
                                command=command))  # fmt: skip


if __name__ == "__main__":
    main()
