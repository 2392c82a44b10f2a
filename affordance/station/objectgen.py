"""The objects shipped in ``drake_models/objects``: specs (sidecars) and SDF writers.

Each object is defined once here as an :class:`~affordance.station.objects.ObjectSpec`;
:mod:`affordance.station.modelgen` writes its SDF (and meshes) and its sidecar YAML.  The
friction coefficients of a spec are COMBINED pad/object values for the left hand's pads;
the SDF gets the object's own coefficient (``object_friction_for``).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.special import erf

from affordance.sim.stick_slip import object_friction_for
from affordance.station._sdf import (
    box_moments,
    collision,
    inertial,
    model,
    rigid,
    v,
    visual,
)
from affordance.station.hardware import LEFT_HAND
from affordance.station.objects import FrictionPatch, ObjectSpec

__all__ = ["OBJECTS", "graded_label_patches", "object_files"]

OBJECTS: dict[str, ObjectSpec] = {
    "uniform_box": ObjectSpec(
        name="uniform_box",
        sdf="uniform_box.sdf",
        mass_kg=0.3,
        size_m=[0.30, 0.05, 0.08],
        mu_static=0.8,
        mu_kinetic=0.6,
        description="Control case: one rigid box, uniform friction; f_slip does not depend "
        "on the grasp position.",
    ),
    "cereal_box": ObjectSpec(
        name="cereal_box",
        sdf="cereal_box.sdf",
        mass_kg=0.35,
        size_m=[0.20, 0.07, 0.28],
        mu_static=0.6,
        mu_kinetic=0.45,
        description="A cereal box (seed 001 Fig. 6): printed cardboard, uniform friction.",
    ),
    "label_box": ObjectSpec(
        name="label_box",
        sdf="label_box.sdf",
        mass_kg=0.1,
        size_m=[0.30, 0.05, 0.08],
        mu_static=0.8,
        mu_kinetic=0.6,
        collision="core",
        description="Cardboard box (mu_s 0.8) with a sprayed glossy varnish band across its "
        "grasp faces: the coat is thickest at x_O = 0.035 m and thins out like a spray "
        "deposit, mu_s(x) = 0.8 - 0.5 exp(-(x - 0.035)^2 / (2 (0.02 m)^2)), laid down as 13 "
        "strips of 7.7 mm over -0.015 <= x_O < 0.085 m, each with the profile's mean "
        "coefficient.  The pads' contact patch (radius 5-7 mm at 10-25 N) averages "
        "neighbouring strips, so f_slip and tau_slip dip smoothly and nonlinearly with the "
        "grasp position (seed 001 Figs. 10-11) on a scale (sd 20 mm) that 14 / 10 poses over "
        "[-0.045, 0.12] m resolve.  Each strip is an open surface mesh (both grasp faces); "
        "the core box is 5 mm recessed under them.",
    ),
    "table": ObjectSpec(
        name="table",
        sdf="table.sdf",
        mass_kg=20.0,
        size_m=[0.8, 1.2, 0.04],
        mu_static=0.5,
        mu_kinetic=0.4,
        collision="top",
        description="Table top; O at the centre of the top surface (not of the slab).",
    ),
    "bowl": ObjectSpec(
        name="bowl",
        sdf="bowl.sdf",
        mass_kg=0.4,
        size_m=[0.18, 0.18, 0.075],
        mu_static=0.5,
        mu_kinetic=0.4,
        collision="bottom",
        description="A flared bowl of 12 wall panels on a disk (seed 001 Fig. 6); O at the "
        "centre of its bottom face.  Panel geometries are wall_0 .. wall_11.",
    ),
}

#: The label box's varnish band: centre, spread (sd) and depth of the dip in mu_s, where it
#: is laid down (+-2.5 sd) and in how many strips, mu_k / mu_s of the varnish.
LABEL_CENTRE_M, LABEL_SD_M, LABEL_DEPTH = 0.035, 0.02, 0.5
LABEL_HALF_WIDTH_SD, LABEL_STRIPS, LABEL_KINETIC_RATIO = 2.5, 13, 0.75


def graded_label_patches(
    spec: ObjectSpec,
    centre_m: float = LABEL_CENTRE_M,
    sd_m: float = LABEL_SD_M,
    depth: float = LABEL_DEPTH,
    half_width_sd: float = LABEL_HALF_WIDTH_SD,
    n_strips: int = LABEL_STRIPS,
    kinetic_ratio: float = LABEL_KINETIC_RATIO,
) -> list[FrictionPatch]:
    """Strips ``strip_0 .. strip_{n+1}`` covering both grasp faces end to end.

    ``mu_s(x) = mu - depth exp(-(x - centre)^2 / (2 sd^2))`` (``mu`` = ``spec.mu_static``)
    over ``centre +- half_width_sd sd`` in ``n_strips`` equal strips, each with the mean
    of the profile over it (exact, by the error function), rounded to 1e-3; plain faces
    (``spec``'s coefficients) before and after.  ``mu_k = kinetic_ratio mu_s`` on the strips.

    >>> spec = ObjectSpec(name="b", mass_kg=1.0, size_m=[0.3, 0.05, 0.08], mu_static=0.8,
    ...                   mu_kinetic=0.6)
    >>> p = graded_label_patches(spec)
    >>> len(p), p[0].x_max_m, p[-1].x_min_m, min(q.mu_static for q in p)
    (15, -0.015, 0.085, 0.303)
    """
    half = spec.length_m / 2
    lo, hi = centre_m - half_width_sd * sd_m, centre_m + half_width_sd * sd_m
    edges = np.round(np.linspace(lo, hi, n_strips + 1), 6)
    u = (edges - centre_m) / (math.sqrt(2.0) * sd_m)
    # mean of exp(-(x - c)^2 / (2 sd^2)) over a strip: sqrt(pi / 2) sd (erf(u1) - erf(u0)) / w
    dip = depth * math.sqrt(math.pi / 2) * sd_m * np.diff(erf(u)) / np.diff(edges)
    out = [FrictionPatch("strip_0", -half, float(edges[0]), spec.mu_static, spec.mu_kinetic)]
    for i, mean_dip in enumerate(dip):
        mu = round(float(spec.mu_static - mean_dip), 3)
        out.append(
            FrictionPatch(
                f"strip_{i + 1}",
                float(edges[i]),
                float(edges[i + 1]),
                mu,
                round(kinetic_ratio * mu, 3),
            )
        )
    last = FrictionPatch(f"strip_{n_strips + 1}", float(edges[-1]), half, spec.mu_static,
                         spec.mu_kinetic)  # fmt: skip
    out.append(last)
    return out


# the label box's faces: plain, the graded varnish band, plain
OBJECTS["label_box"].patches = graded_label_patches(OBJECTS["label_box"])

_RECESS_M = 0.005  # label_box: core box below the strip meshes on the grasp faces


def _object_mu(spec_mu: float) -> float:
    return object_friction_for(spec_mu, LEFT_HAND.pad_mu_kinetic)


def box_object_sdf(spec: ObjectSpec, color) -> str:
    m, size = spec.mass_kg, spec.size_m
    props = rigid(_object_mu(spec.mu_static), _object_mu(spec.mu_kinetic))
    return model(
        spec.name,
        f'<link name="{spec.body}">{inertial(m, box_moments(m, size))}'
        f"{visual('visual', 'box', size, color)}"
        f"{collision(spec.collision, 'box', size, props)}</link>",
    )


def strip_obj(spec: ObjectSpec, patch: FrictionPatch) -> str:
    """Two outward-facing quads on the grasp faces y = +-t/2 over the patch's x range."""
    _, t, h = spec.size_m
    x0, x1, y, z = patch.x_min_m, patch.x_max_m, t / 2, h / 2
    verts = [(x0, y, -z), (x0, y, z), (x1, y, z), (x1, y, -z)]
    verts += [(x0, -y, -z), (x1, -y, -z), (x1, -y, z), (x0, -y, z)]
    lines = ["# Generated by affordance.station.modelgen: label strip (open surface)"]
    lines += [f"v {v(*vertex)}" for vertex in verts]
    lines += ["f 1 2 3", "f 1 3 4", "f 5 6 7", "f 5 7 8"]
    return "\n".join(lines) + "\n"


def label_box_sdf(spec: ObjectSpec) -> str:
    m, (length, t, h) = spec.mass_kg, spec.size_m
    core = (length, t - 2 * _RECESS_M, h)
    parts = [
        inertial(m, box_moments(m, spec.size_m)),
        visual("visual", "box", (length, t - 0.001, h), (0.75, 0.6, 0.4, 1)),
        collision(
            spec.collision,
            "box",
            core,
            rigid(_object_mu(spec.mu_static), _object_mu(spec.mu_kinetic)),
        ),
    ]
    for p in spec.patches:
        props = rigid(_object_mu(p.mu_static), _object_mu(p.mu_kinetic))
        parts.append(collision(p.geometry, "mesh", (f"{spec.name}_{p.geometry}.obj",), props))
        # 0 (plain) .. 1 (full varnish), for the colour
        gloss = (spec.mu_static - p.mu_static) / LABEL_DEPTH
        color = (0.75 + 0.2 * gloss, 0.6 + 0.35 * gloss, 0.4 + 0.55 * gloss, 1.0)
        width = p.x_max_m - p.x_min_m
        parts.append(
            visual(
                f"{p.geometry}_visual",
                "box",
                (width, t, h),
                color,
                ((p.x_min_m + p.x_max_m) / 2, 0, 0),
            )
        )
    return model(spec.name, f'<link name="{spec.body}">{"".join(parts)}</link>')


def table_sdf(spec: ObjectSpec) -> str:
    lx, ly, lz = spec.size_m
    height = 0.75
    parts = [
        inertial(spec.mass_kg, box_moments(spec.mass_kg, spec.size_m), (0, 0, -lz / 2)),
        visual("top_visual", "box", spec.size_m, (0.6, 0.45, 0.3, 1), (0, 0, -lz / 2)),
        collision(
            spec.collision,
            "box",
            spec.size_m,
            rigid(spec.mu_static, spec.mu_kinetic),
            (0, 0, -lz / 2),
        ),
    ]
    for i, (sx, sy) in enumerate(((1, 1), (1, -1), (-1, 1), (-1, -1))):
        xyz = (sx * (lx / 2 - 0.05), sy * (ly / 2 - 0.05), -(height + lz) / 2)
        parts.append(
            visual(f"leg{i}_visual", "box", (0.05, 0.05, height - lz), (0.4, 0.3, 0.2, 1), xyz)
        )
    return model(spec.name, f'<link name="{spec.body}">{"".join(parts)}</link>')


def bowl_sdf(spec: ObjectSpec, n_walls: int = 12) -> str:
    r0, slant, flare, wall_t = 0.05, 0.08, math.radians(25.0), 0.006
    m, blue = spec.mass_kg, (0.2, 0.4, 0.8, 1)
    props = rigid(spec.mu_static, spec.mu_kinetic, hint=0.01)
    r_rim = r0 + slant * math.sin(flare)
    moments = (m * (r_rim**2 / 2 + 0.075**2 / 12),) * 2 + (m * r_rim**2,)
    parts = [
        inertial(m, moments, (0, 0, 0.04)),
        visual("bottom_visual", "cylinder", (r0 + 0.003, 0.008), blue, (0, 0, 0.004)),
        collision(spec.collision, "cylinder", (r0 + 0.003, 0.008), props, (0, 0, 0.004)),
    ]
    width = 2 * math.pi * (r0 + slant * math.sin(flare) / 2) / n_walls * 1.15
    for k in range(n_walls):
        th = 2 * math.pi * k / n_walls
        rc = r0 + wall_t / 2 * math.cos(flare) + slant / 2 * math.sin(flare)
        xyz = (rc * math.cos(th), rc * math.sin(th), slant / 2 * math.cos(flare))
        dims = (wall_t, width, slant)
        parts.append(visual(f"wall_{k}_visual", "box", dims, blue, xyz, (0, flare, th)))
        parts.append(collision(f"wall_{k}", "box", dims, props, xyz, (0, flare, th)))
    return model(spec.name, f'<link name="{spec.body}">{"".join(parts)}</link>')


def object_files() -> dict[str, str]:
    """``relative path -> text`` of every object's SDF and meshes (not the sidecars)."""
    files = {}
    colors = {"uniform_box": (0.8, 0.3, 0.3, 1), "cereal_box": (0.9, 0.8, 0.2, 1)}
    for name, spec in OBJECTS.items():
        if name in colors:
            files[f"objects/{name}.sdf"] = box_object_sdf(spec, colors[name])
        elif name == "label_box":
            files[f"objects/{name}.sdf"] = label_box_sdf(spec)
            for p in spec.patches:
                files[f"objects/{name}_{p.geometry}.obj"] = strip_obj(spec, p)
        elif name == "table":
            files[f"objects/{name}.sdf"] = table_sdf(spec)
        else:
            files[f"objects/{name}.sdf"] = bowl_sdf(spec)
    return files
