"""Write the station's SDFormat models, meshes and object sidecars from their parameters.

The files in ``drake_models/`` are generated, then committed; regenerate after changing
:mod:`affordance.station.hardware` (robot) or :mod:`affordance.station.objectgen` (objects)::

    python -m affordance.station.modelgen            # writes into the installed package
    python -m affordance.station.modelgen --check    # exit 1 if a file is out of date

``tests/test_models.py`` fails when a committed file differs from :func:`generate`.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path

from pydrake.common.yaml import yaml_dump_typed

from affordance._datafile import atomic_write_text
from affordance.station._sdf import (
    box_moments,
    collision,
    compliant,
    cylinder_moments,
    f,
    inertial,
    join,
    model,
    point,
    pose,
    v,
    visual,
)
from affordance.station.hardware import (
    ARM,
    FT_SENSOR,
    LEFT_HAND,
    LEFT_HAND_FAST,
    RIGHT_GRIPPER,
    ArmParams,
    GripperParams,
)
from affordance.station.models import package_path
from affordance.station.objectgen import OBJECTS, object_files
from affordance.station.objects import ObjectSpec

__all__ = ["arm_sdf", "generate", "gripper_sdf", "main", "torso_sdf", "write"]


# ----------------------------------------------------------------------------- robot
def arm_sdf(p: ArmParams = ARM) -> str:
    """The 7-DOF arm: links ``link0`` (base) .. ``link7``, joints ``joint1`` .. ``joint7``,
    frame ``flange`` on link7 (z out of the flange)."""
    grey, orange = (0.85, 0.85, 0.85, 1.0), (0.95, 0.45, 0.1, 1.0)
    parts = []
    for i in range(8):
        z0, z1 = p.link_span_m(i)
        length, r, m = z1 - z0, p.link_radii_m[i], p.link_masses_kg[i]
        mid = (0.0, 0.0, length / 2)
        color = orange if i % 2 else grey
        parts.append(
            f'<link name="link{i}">{pose((0, 0, z0))}'
            f"{inertial(m, cylinder_moments(m, r, length), mid)}"
            f"{visual(f'link{i}_visual', 'cylinder', (r, length), color, mid)}</link>"
        )
    for i in range(7):
        lim = math.radians(p.position_limits_deg[i])
        parts.append(
            f'<joint name="joint{i + 1}" type="revolute"><parent>link{i}</parent>'
            f"<child>link{i + 1}</child><axis><xyz>{v(*p.joint_axes[i])}</xyz><limit>"
            f"<lower>{f(-lim)}</lower><upper>{f(lim)}</upper>"
            f"<effort>{f(p.effort_limits_Nm[i])}</effort>"
            f"<velocity>{f(math.radians(p.velocity_limits_deg_s[i]))}</velocity></limit>"
            f"<dynamics><damping>{f(p.joint_damping_N_m_s)}</damping></dynamics></axis></joint>"
        )
    flange = p.flange_z_m - p.joint_z_m[6]
    parts.append(f'<frame name="flange" attached_to="link7">{pose((0, 0, flange))}</frame>')
    return model(p.name, join(*parts))


def gripper_sdf(g: GripperParams) -> str:
    """A hand: ``ft_sensor_body`` -[``ft_sensor_weld``]-> ``palm`` (frame S) -[prismatic
    ``finger_a_joint`` / ``finger_b_joint``, coupled]-> ``finger_a`` (+x_H) / ``finger_b``.
    Frames ``ft_sensor`` (S, the weld's child frame) and ``H`` (fingertip centre)."""
    s = FT_SENSOR
    t = s.thickness_m
    pz = g.palm_size_m[2]
    z_h = t + g.palm_to_H_m
    parts = [
        join(
            '<link name="ft_sensor_body">',
            inertial(s.mass_kg, cylinder_moments(s.mass_kg, s.radius_m, t), (0, 0, t / 2)),
            visual(
                "ft_sensor_visual", "cylinder", (s.radius_m, t), (0.7, 0.7, 0.7, 1), (0, 0, t / 2)
            ),
            "</link>",
        ),
        f'<link name="palm">{pose((0, 0, t))}'
        f"{inertial(g.palm_mass_kg, box_moments(g.palm_mass_kg, g.palm_size_m), (0, 0, pz / 2))}"
        f"{visual('palm_visual', 'box', g.palm_size_m, g.color, (0, 0, pz / 2))}</link>",
        '<joint name="ft_sensor_weld" type="fixed"><parent>ft_sensor_body</parent>'
        "<child>palm</child></joint>",
        '<frame name="ft_sensor" attached_to="palm"/>',
        f'<frame name="H" attached_to="palm">{pose((0, 0, g.palm_to_H_m))}</frame>',
    ]
    # finger body origin = pad centre; the finger's box rises from the pad to the palm
    top = 0.005 if g.sphere_pad is not None else g.box_pad.size_m[2] / 2
    for name, sign in (("finger_a", 1.0), ("finger_b", -1.0)):
        parts.extend(_finger(g, name, sign, top, z_h))
    parts.append(
        '<drake:collision_filter_group name="pads"><drake:member>finger_a</drake:member>'
        "<drake:member>finger_b</drake:member>"
        "<drake:ignored_collision_filter_group>pads</drake:ignored_collision_filter_group>"
        "</drake:collision_filter_group>"
    )
    return model(g.name, join(*parts))


def _finger(g: GripperParams, name: str, sign: float, top: float, z_h: float) -> list[str]:
    """The finger link ``name`` (on the ``sign`` side of H, its pad at ``top`` m above the
    body origin, ``z_h`` m above the sensor) and its prismatic joint (``finger_b`` mimics)."""
    finger_z = top - g.finger_size_m[2] / 2
    pad_vis, pad_col, box_x = _pad(g, name, sign, top)
    m = g.finger_mass_kg
    link = (
        f'<link name="{name}">{pose((sign * g.pad_offset_m, 0, z_h))}'
        f"{inertial(m, box_moments(m, g.finger_size_m), (box_x, 0, finger_z))}"
        f"{visual(f'{name}_visual', 'box', g.finger_size_m, g.color, (box_x, 0, finger_z))}"
        f"{pad_vis}{pad_col}</link>"
    )
    mimic = (
        '<drake:mimic joint="finger_a_joint" multiplier="1" offset="0"/>'
        if name == "finger_b"
        else ""
    )
    joint = (
        f'<joint name="{name}_joint" type="prismatic"><parent>palm</parent>'
        f"<child>{name}</child><axis><xyz>{v(sign, 0, 0)}</xyz><limit><lower>0</lower>"
        f"<upper>{f(g.max_q_m)}</upper><effort>{f(g.max_force_N)}</effort>"
        "<velocity>0.5</velocity></limit><dynamics>"
        f"<damping>{f(g.finger_damping_N_s_per_m)}</damping></dynamics></axis>{mimic}</joint>"
    )
    return [link, joint]


def _pad(g: GripperParams, name: str, sign: float, top: float) -> tuple[str, str, float]:
    """``(visual, collisions, box x m)`` of a finger's pad: one compliant hydroelastic sphere,
    or a box of point-contact spheres with a fingertip sphere for pushing."""
    fx = g.finger_size_m[0]
    if g.sphere_pad is not None:
        pad = g.sphere_pad
        props = compliant(
            g.pad_mu_static,
            g.pad_mu_kinetic,
            pad.modulus_Pa,
            pad.resolution_hint_m,
            pad.dissipation_s_per_m,
        )
        pad_col = collision(f"{name}_pad", "sphere", (pad.radius_m,), props)
        pad_vis = visual(f"{name}_pad_visual", "sphere", (pad.radius_m,), (0.1, 0.1, 0.1, 1))
        return pad_vis, pad_col, sign * (fx / 2)
    pad = g.box_pad
    pad_col = "".join(
        collision(
            f"{name}_pad_{i}",
            "sphere",
            (pad.sphere_radius_m,),
            point(
                g.pad_mu_static,
                g.pad_mu_kinetic,
                pad.stiffness_N_per_m,
                pad.dissipation_s_per_m,
            ),
            (-sign * (pad.size_m[0] / 2 - pad.sphere_radius_m), y, z),
        )
        for i, (y, z) in enumerate(pad.points_m())
    )
    pad_vis = visual(f"{name}_pad_visual", "box", pad.size_m, (0.1, 0.1, 0.1, 1))
    box_x = sign * (pad.size_m[0] / 2 + fx / 2)
    # the fingertip, for pushing with the closed gripper ([Vina] Fig. 8)
    tip_props = point(
        g.pad_mu_static, g.pad_mu_kinetic, pad.stiffness_N_per_m, pad.dissipation_s_per_m
    )
    pad_col += collision(f"{name}_tip", "sphere", (fx / 2,), tip_props, (box_x, 0, top))
    return pad_vis, pad_col, box_x


def torso_sdf(mount_y_m: float = 0.26, mount_z_m: float = 0.8) -> str:
    """The upper body: a pedestal with frames ``left_mount`` (+y) and ``right_mount``."""
    size = (0.3, 2 * mount_y_m + 0.2, mount_z_m)
    grey = (0.3, 0.3, 0.3, 1)
    link = join(
        '<link name="torso">',
        inertial(40.0, box_moments(40.0, size), (0, 0, size[2] / 2)),
        visual("torso_visual", "box", size, grey, (0, 0, size[2] / 2)),
        visual("head_visual", "sphere", (0.1,), grey, (-0.05, 0, mount_z_m + 0.35)),
        visual("neck_visual", "cylinder", (0.04, 0.25), grey, (-0.05, 0, mount_z_m + 0.125)),
        "</link>",
    )
    mounts = [
        f'<frame name="{name}_mount" attached_to="torso">{pose((0, y, mount_z_m))}</frame>'
        for name, y in (("left", mount_y_m), ("right", -mount_y_m))
    ]
    return model("torso", join(link, *mounts))


# ----------------------------------------------------------------------------- files
def generate() -> dict[str, str]:
    """``relative path -> file text`` of every generated file."""
    files = {
        "arm/arm7.sdf": arm_sdf(),
        "torso/torso.sdf": torso_sdf(),
        f"hands/{LEFT_HAND.name}.sdf": gripper_sdf(LEFT_HAND),
        f"hands/{LEFT_HAND_FAST.name}.sdf": gripper_sdf(LEFT_HAND_FAST),
        f"hands/{RIGHT_GRIPPER.name}.sdf": gripper_sdf(RIGHT_GRIPPER),
    }
    files.update(object_files())
    for name, spec in OBJECTS.items():
        files[f"objects/{name}.yaml"] = (
            "# Generated by affordance.station.modelgen: ground truth of the object (see\n"
            "# affordance.station.objects.ObjectSpec and drake_models/README.md).\n"
            + yaml_dump_typed(spec, schema=ObjectSpec)
        )
    return files


def write(root: str | os.PathLike, *, check: bool = False) -> list[str]:
    """Write (or with ``check`` only compare) the generated files under ``root``.

    Returns the relative paths that were (or would be) changed.  Writes are atomic.
    """
    root = Path(root)
    changed = []
    for rel, text in generate().items():
        path = root / rel
        if path.is_file() and path.read_text() == text:
            continue
        changed.append(rel)
        if not check:
            path.parent.mkdir(parents=True, exist_ok=True)
            atomic_write_text(path, text)
    return changed


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--root", default=None, help="package folder (default: drake_models)")
    ap.add_argument("--check", action="store_true", help="only report out-of-date files")
    args = ap.parse_args(argv)
    changed = write(args.root or package_path(), check=args.check)
    for rel in changed:
        print(("out of date: " if args.check else "wrote: ") + rel)
    return 1 if (args.check and changed) else 0


if __name__ == "__main__":
    sys.exit(main())
