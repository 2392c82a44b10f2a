"""Parameters of the dual-arm station's hardware: the single source of the model files.

The SDFormat files in ``drake_models/`` (package ``affordance_models``) are generated from
these dataclasses by :mod:`affordance.station.modelgen`; ``tests/test_models.py`` parses
the files back and compares them with these numbers.

* :data:`ARM` -- a 7-DOF arm with the kinematics of a KUKA LBR iiwa 14 R820 from its public
  data sheet (link lengths 0.36 / 0.42 / 0.40 / 0.126 m, axes z, y, z, -y, z, y, z, the
  data-sheet position, speed and torque limits), cylinder links, ~30 kg.
* :data:`LEFT_HAND` -- the hand we train for ([Vina] Sec. V, Fig. 5): two coupled fingers
  with compliant hydroelastic sphere pads (:class:`affordance.sim.pads.SpherePad`, the
  pad parameters shared with the rig of :mod:`affordance.sim`); :data:`LEFT_HAND_FAST` has
  the coarser pad mesh of ``SpherePad.fast()``.
* :data:`RIGHT_GRIPPER` -- a WSG-50-like parallel-jaw gripper (stroke 110 mm, 80 N) with
  compliant box pads, which holds the object firmly or pushes it ([Vina] Figs. 7-9).
* :data:`FT_SENSOR` -- an ATI Mini45-sized wrist sensor body between flange and hand.

Frames (monogram notation): the hand frame H sits at the fingertip centre between the pads,
``x_H`` along the grasp axis (pad normal, the axis of torsional slip), ``y_H``-``z_H`` the
plane of translational slip, ``z_H`` pointing away from the wrist ([Vina] Fig. 5).  The
sensor frame S is the hand's palm frame at the sensor's tool face, axes parallel to H.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from affordance.sim.pads import SpherePad

__all__ = [
    "ARM",
    "FT_SENSOR",
    "LEFT_HAND",
    "LEFT_HAND_FAST",
    "RIGHT_GRIPPER",
    "ArmParams",
    "BoxPad",
    "FtSensorParams",
    "GripperParams",
    "limits_rad",
]


@dataclass(frozen=True)
class ArmParams:
    """A 7-DOF serial arm, all link frames parallel to the base frame at q = 0.

    Joint i sits on the base's z axis at ``joint_z_m[i]`` in the zero configuration, the
    flange at ``flange_z_m``.  Link i (0 = base) spans ``[z_i, z_{i+1}]`` and is a solid
    cylinder of ``link_radii_m[i]`` and ``link_masses_kg[i]`` for its inertia.
    """

    name: str = "arm7"
    joint_z_m: tuple[float, ...] = (0.1575, 0.36, 0.5645, 0.78, 0.9645, 1.18, 1.261)
    flange_z_m: float = 1.306
    joint_axes: tuple[tuple[int, int, int], ...] = (
        (0, 0, 1),
        (0, 1, 0),
        (0, 0, 1),
        (0, -1, 0),
        (0, 0, 1),
        (0, 1, 0),
        (0, 0, 1),
    )
    link_masses_kg: tuple[float, ...] = (8.0, 4.6, 5.0, 3.0, 3.0, 2.7, 2.6, 0.6)
    link_radii_m: tuple[float, ...] = (0.09, 0.07, 0.07, 0.065, 0.065, 0.06, 0.06, 0.045)
    position_limits_deg: tuple[float, ...] = (170, 120, 170, 120, 170, 120, 175)
    velocity_limits_deg_s: tuple[float, ...] = (85, 85, 100, 75, 130, 135, 135)
    effort_limits_Nm: tuple[float, ...] = (320, 320, 176, 176, 110, 40, 40)
    joint_damping_N_m_s: float = 0.5

    @property
    def link_lengths_m(self) -> tuple[float, float, float, float]:
        """Base-shoulder, shoulder-elbow, elbow-wrist and wrist-flange distances.

        >>> tuple(round(x, 4) for x in ARM.link_lengths_m)
        (0.36, 0.42, 0.4, 0.126)
        """
        z = self.joint_z_m
        return (z[1], z[3] - z[1], z[5] - z[3], self.flange_z_m - z[5])

    @property
    def total_mass_kg(self) -> float:
        """Mass of all links including the base.

        >>> ARM.total_mass_kg
        29.5
        """
        return round(float(sum(self.link_masses_kg)), 9)

    def link_span_m(self, i: int) -> tuple[float, float]:
        """``(z_start, z_end)`` of link ``i`` in the zero configuration."""
        z = (0.0, *self.joint_z_m, self.flange_z_m)
        return z[i], z[i + 1]


@dataclass(frozen=True)
class FtSensorParams:
    """A cylindrical 6-axis F/T sensor body (ATI Mini45: 45 mm x 15.7 mm, 92 g)."""

    radius_m: float = 0.0225
    thickness_m: float = 0.0157
    mass_kg: float = 0.092


@dataclass(frozen=True)
class BoxPad:
    """A flat rubber pad (the WSG's fingertip): a box for looks, contact through a grid of
    compliant point contacts (spheres without hydroelastic properties) on its inner face.

    A grid of ``grid`` points spread over the face holds against forces and torques about
    the grasp axis alike, and costs far less per step than a hydroelastic box patch (about
    34 polygons per pad in Drake 1.51), which matters for the station's real-time factor.
    Each finger also carries a point-contact sphere at its tip (``finger_x_tip``, radius half
    the finger's thickness) so that the closed gripper can push an object ([Vina] Fig. 8).
    """

    size_m: tuple[float, float, float] = (0.006, 0.02, 0.03)
    grid: tuple[int, int] = (2, 2)  # points along y and z of the pad face
    sphere_radius_m: float = 0.003
    stiffness_N_per_m: float = 2.0e5
    dissipation_s_per_m: float = 10.0

    def points_m(self) -> list[tuple[float, float]]:
        """``(y, z)`` of the contact spheres' centres on the pad (pad frame)."""
        ny, nz = self.grid
        _, sy, sz = self.size_m
        r = self.sphere_radius_m
        ys = np.linspace(-(sy / 2 - r), sy / 2 - r, ny) if ny > 1 else np.zeros(1)
        zs = np.linspace(-(sz / 2 - r), sz / 2 - r, nz) if nz > 1 else np.zeros(1)
        return [(float(y), float(z)) for y in ys for z in zs]


@dataclass(frozen=True)
class GripperParams:
    """A two-finger gripper: palm, two prismatic fingers (coupled), pads, hand frame H.

    Finger joint coordinate q (each finger): half of the gap between the pad surfaces,
    ``0 <= q <= max_width_m / 2``; both fingers are coupled (``q_a = q_b``, a Drake coupler
    constraint from ``drake:mimic``), each driven by an actuator of ``max_force_N``.
    ``palm_size_m`` is (x, y, z) in the palm frame S (z toward the fingertips); H is
    ``palm_to_H_m`` along z from S.
    """

    name: str
    palm_size_m: tuple[float, float, float]
    palm_mass_kg: float
    finger_size_m: tuple[float, float, float]
    finger_mass_kg: float
    palm_to_H_m: float
    max_width_m: float
    max_force_N: float
    finger_damping_N_s_per_m: float
    pad_mu_static: float
    pad_mu_kinetic: float
    sphere_pad: SpherePad | None = None
    box_pad: BoxPad | None = None
    color: tuple[float, float, float, float] = (0.3, 0.3, 0.35, 1.0)

    @property
    def kind(self) -> str:
        return "sphere" if self.sphere_pad is not None else "box"

    @property
    def pad_offset_m(self) -> float:
        """Distance along x_H from the pad's inner surface to the finger body's origin.

        The finger body origin is the sphere centre (``R``) or the box pad centre (half its
        thickness): the finger origin sits at ``x_H = +-(q + pad_offset_m)``.
        """
        if self.sphere_pad is not None:
            return self.sphere_pad.radius_m
        return self.box_pad.size_m[0] / 2

    @property
    def max_q_m(self) -> float:
        return self.max_width_m / 2

    def mass_below_sensor_kg(self) -> float:
        """Mass carried by the F/T sensor's weld: palm and both fingers."""
        return self.palm_mass_kg + 2 * self.finger_mass_kg


FT_SENSOR = FtSensorParams()

ARM = ArmParams()

LEFT_HAND = GripperParams(
    name="two_finger_hand",
    palm_size_m=(0.09, 0.05, 0.06),
    palm_mass_kg=0.45,
    finger_size_m=(0.014, 0.02, 0.07),
    finger_mass_kg=0.05,
    palm_to_H_m=0.12,
    max_width_m=0.10,
    max_force_N=40.0,
    finger_damping_N_s_per_m=2.0,
    pad_mu_static=1.0,
    pad_mu_kinetic=1.0,
    sphere_pad=SpherePad(),
    color=(0.25, 0.35, 0.6, 1.0),
)

#: The left hand with level-1 pad meshes (``SpherePad.fast()``): about half the contact cost,
#: torsional limits right only on average over grip forces (see SpherePad).
LEFT_HAND_FAST = dataclasses.replace(
    LEFT_HAND, name="two_finger_hand_fast", sphere_pad=SpherePad.fast()
)

RIGHT_GRIPPER = GripperParams(
    name="wsg_gripper",
    palm_size_m=(0.146, 0.05, 0.072),
    palm_mass_kg=1.1,
    finger_size_m=(0.02, 0.02, 0.09),
    finger_mass_kg=0.08,
    palm_to_H_m=0.145,
    max_width_m=0.11,
    max_force_N=80.0,
    finger_damping_N_s_per_m=2.0,
    pad_mu_static=1.2,
    pad_mu_kinetic=1.2,
    box_pad=BoxPad(),
    color=(0.55, 0.55, 0.58, 1.0),
)


def limits_rad(params: ArmParams = ARM) -> np.ndarray:
    """Joint position limits in rad (symmetric), shape (7,).

    >>> np.round(np.rad2deg(limits_rad()), 6).tolist()
    [170.0, 120.0, 170.0, 120.0, 170.0, 120.0, 175.0]
    """
    return np.deg2rad(np.asarray(params.position_limits_deg, dtype=float))
