"""Resolve and validate a campaign's object: a station object name or your own model.

``object:`` in a campaign is either the name of a shipped object
(:func:`affordance.station.objects.list_objects`: ``label_box``, ``uniform_box``, ...) or a
path to your own model: its sidecar YAML, or its SDF file with the sidecar next to it
(same stem, ``.yaml``).  :func:`resolve_object` checks a user model **before any episode
runs** (requirements in ``docs/OBJECTS.md``) and raises
:class:`~affordance.campaign.config.CampaignConfigError` naming the file and the problem:

* the sidecar loads and validates (:class:`~affordance.station.objects.ObjectSpec`);
* the SDF parses with Drake, holds one model named like the sidecar's ``name`` with the
  body ``body``, whose mass matches ``mass_kg``;
* every collision geometry the sidecar names (``collision`` and each patch's
  ``geometry``) exists on that body, has hydroelastic properties (``compliance_type``,
  i.e. ``<drake:rigid_hydroelastic/>`` or ``<drake:compliant_hydroelastic/>``) and the
  friction that yields the sidecar's combined coefficients with pads of
  ``reference_pad_mu`` (Drake combines ``2 mu_1 mu_2 / (mu_1 + mu_2)``);
* frame convention: the bounding box of the body's collision geometry, in the body frame
  O, is centred at O and as large as ``size_m`` (length along x_O, grasp faces at
  ``y_O = +-size_m[1] / 2``, height along z_O).
"""

from __future__ import annotations

import math
from functools import cache
from pathlib import Path

import numpy as np
from pydrake.geometry import Box, Capsule, Convex, Cylinder, Ellipsoid, Mesh, Sphere
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.framework import DiagramBuilder

from affordance.campaign.config import CampaignConfigError
from affordance.sim.stick_slip import object_friction_for
from affordance.station.models import add_package, resolve_url
from affordance.station.objects import get_object, load_object_spec, resolve_object_ref

__all__ = ["check_object_model", "object_path", "object_ref", "resolve_object"]

#: Tolerances of the checks against the sidecar.
MASS_RTOL = 0.01
FRICTION_RTOL = 1e-3
BOX_ATOL_M = 1e-3


def object_ref(ref, base_dir=None):
    """:func:`~affordance.station.objects.resolve_object_ref` with a
    :class:`CampaignConfigError` (no Drake check of the model)."""
    try:
        return resolve_object_ref(ref, base_dir=base_dir)
    except ValueError as exc:
        msg = str(exc)
        raise CampaignConfigError(msg if msg.startswith("object") else f"object: {msg}") from None


def object_path(ref: str, base_dir=None) -> Path | None:
    """The absolute sidecar path of a user model ``ref`` (None for a shipped object name).

    A relative path is taken relative to ``base_dir`` (the campaign file's folder), or to
    the working directory.
    """
    return object_ref(ref, base_dir).sidecar


def resolve_object(ref: str, *, base_dir=None):
    """The :class:`~affordance.station.objects.ObjectSpec` of a campaign's ``object``.

    A name of a shipped object gives that object; anything else must be a path to a user
    model (sidecar ``.yaml`` or ``.sdf``; relative to ``base_dir`` if given), which is
    fully checked by :func:`check_object_model`.  Raises :class:`CampaignConfigError`
    naming the file.
    """
    resolved = object_ref(ref, base_dir)
    if resolved.sidecar is None:
        return _shipped(resolved.name)
    return _user(str(resolved.sidecar))


@cache
def _shipped(name: str):
    return get_object(name)


@cache
def _user(sidecar: str):
    try:
        spec = load_object_spec(sidecar)
    except ValueError as exc:
        raise CampaignConfigError(f"object: {exc}") from None
    check_object_model(spec, where=sidecar)
    return spec


def _shape_points(shape) -> np.ndarray | None:
    """Points whose bounding box is the shape's (in its geometry frame G), or None."""
    if isinstance(shape, Box):
        h = 0.5 * np.array([shape.width(), shape.depth(), shape.height()])
    elif isinstance(shape, Sphere):
        h = np.full(3, shape.radius())
    elif isinstance(shape, Ellipsoid):
        h = np.array([shape.a(), shape.b(), shape.c()])
    elif isinstance(shape, Cylinder):
        h = np.array([shape.radius(), shape.radius(), 0.5 * shape.length()])
    elif isinstance(shape, Capsule):
        h = np.array([shape.radius(), shape.radius(), 0.5 * shape.length() + shape.radius()])
    elif isinstance(shape, Mesh | Convex):
        hull = shape.GetConvexHull()
        return np.array([hull.vertex(i) for i in range(hull.num_vertices())])
    else:  # pragma: no cover - half spaces etc. cannot bound an object
        return None
    return np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * h


def check_object_model(spec, *, where: str) -> None:
    """Parse ``spec``'s SDF with Drake and check it against the sidecar (module docstring).

    Raises :class:`CampaignConfigError` starting with ``where`` (the sidecar path).
    """

    def fail(message: str):
        raise CampaignConfigError(f"object: {where}: {message}")

    try:
        sdf = resolve_url(spec.sdf)
    except ValueError as exc:
        fail(f"sdf: {exc}")
    plant, scene_graph, body = _parse(spec, sdf, fail)
    mass = body.default_mass()
    if not math.isclose(mass, spec.mass_kg, rel_tol=MASS_RTOL):
        fail(f"mass_kg: the sidecar says {spec.mass_kg!r} kg but the SDF body has {mass!r} kg")
    inspector = scene_graph.model_inspector()
    geoms = {}
    for gid in plant.GetCollisionGeometriesForBody(body):
        geoms[inspector.GetName(gid).split("::")[-1]] = gid
    if not geoms:
        fail(f"{sdf}: body {spec.body!r} has no collision geometry")
    for name, (mu_s, mu_k) in spec.geometry_friction().items():
        field = "collision" if name == spec.collision else f"patches (geometry {name!r})"
        if name not in geoms:
            fail(f"{field}: {sdf} has no collision geometry {name!r} (found {sorted(geoms)})")
        props = inspector.GetProximityProperties(geoms[name])
        _check_friction(spec, props, name, field, (mu_s, mu_k), fail)
    _check_box(spec, inspector, geoms, fail)


def _parse(spec, sdf: str, fail) -> tuple:
    """``(plant, scene_graph, body)`` of the one model in ``sdf``, named as the sidecar says."""
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.001)
    parser = Parser(plant)
    add_package(parser)
    try:
        instances = parser.AddModels(file_name=sdf)
    except Exception as exc:  # Drake raises RuntimeError with the parser's diagnostics
        fail(f"{sdf} does not parse with Drake: {str(exc).strip().splitlines()[0]}")
    if len(instances) != 1:
        fail(f"{sdf} must hold exactly one model, found {len(instances)}")
    (instance,) = instances
    model_name = plant.GetModelInstanceName(instance)
    if model_name != spec.name:
        fail(f"name: the sidecar says {spec.name!r} but {sdf} names its model {model_name!r}")
    if not plant.HasBodyNamed(spec.body, instance):
        bodies = [plant.get_body(i).name() for i in plant.GetBodyIndices(instance)]
        fail(f"body: {sdf} has no body {spec.body!r} (bodies: {bodies})")
    return plant, scene_graph, plant.GetBodyByName(spec.body, instance)


def _check_friction(spec, props, name: str, field: str, mus: tuple, fail) -> None:
    """The collision ``name`` is hydroelastic with the friction the sidecar's combined
    ``mus = (mu_static, mu_kinetic)`` needs against the reference pads."""
    if props is None or not props.HasProperty("hydroelastic", "compliance_type"):
        fail(
            f"{field}: collision {name!r} has no hydroelastic properties (add "
            "<drake:rigid_hydroelastic/> or <drake:compliant_hydroelastic/> with "
            "<drake:hydroelastic_modulus> to its <drake:proximity_properties>)"
        )
    if not props.HasProperty("material", "coulomb_friction"):
        fail(f"{field}: collision {name!r} has no <drake:mu_static>/<drake:mu_dynamic>")
    friction = props.GetProperty("material", "coulomb_friction")
    for label, combined, got in (
        ("mu_static", mus[0], friction.static_friction()),
        ("mu_kinetic", mus[1], friction.dynamic_friction()),
    ):
        try:
            want = float(object_friction_for(combined, spec.reference_pad_mu))
        except ValueError as exc:
            fail(f"{field}: {label}: {exc}")
        if not math.isclose(got, want, rel_tol=FRICTION_RTOL, abs_tol=1e-9):
            fail(
                f"{field}: collision {name!r} has friction {got:.6g} ({label}); the "
                f"sidecar's combined {combined!r} with pads of {spec.reference_pad_mu!r} "
                f"needs {want:.6g}"
            )


def _check_box(spec, inspector, geoms: dict, fail) -> None:
    """The collision geometry spans the sidecar's ``size_m`` box centred at the body origin."""
    points = []
    for gid in geoms.values():
        pts = _shape_points(inspector.GetShape(gid))
        if pts is not None:
            points.append(inspector.GetPoseInFrame(gid).multiply(pts.T).T)
    pts = np.vstack(points)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    centre, size = 0.5 * (lo + hi), hi - lo
    if np.any(np.abs(centre) > BOX_ATOL_M) or np.any(np.abs(size - spec.size_m) > BOX_ATOL_M):
        fail(
            f"size_m / frame: the collision geometry spans {np.round(size, 4).tolist()} m "
            f"centred at {np.round(centre, 4).tolist()} m in the body frame; the frame "
            f"convention needs a box of size_m = {list(spec.size_m)} centred at the body "
            "origin (x_O along the length, grasp faces at y_O = +-thickness / 2)"
        )
