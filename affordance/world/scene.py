"""The one scenario builder: an object's station scenario with the grasps of an experiment.

Every experiment on the station (the training procedures, the grip-regulation scenarios,
the contact-patch measurement) starts from the object's packaged scenario
(:func:`~affordance.station.scenario.object_scenario`) and changes the same few things:
where the left hand grasps, whether the right hand holds the object (and where), how
deep the left pads start pressed in, the F/T sensors' noise and seeds, the arms' joint
impedance and the plant's stiction tolerance.  :func:`grasp_scenario` does all of them,
so an experiment only states its values.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from pydrake.common.schema import Transform
from pydrake.math import RigidTransform, RotationMatrix

from affordance._validation import as_positive
from affordance.sim.pads import sphere_pad_penetration
from affordance.station.hardware import LEFT_HAND
from affordance.station.scenario import object_scenario

__all__ = ["arrange_grasps", "grasp_scenario", "scale_arm_gains"]


def grasp_scenario(object_name: str, left_x_m: float, *, fast_pad_mesh: bool = False,
                   **grasps):  # fmt: skip
    """The station scenario of ``object_name`` for one experiment, its grasps arranged by
    :func:`arrange_grasps` (``left_x_m`` and ``grasps`` as there); returns ``(scenario,
    spec)`` (:class:`~affordance.station.objects.ObjectSpec`).  ``fast_pad_mesh``: the
    level-1 pad mesh (faster, coarser patch)."""
    scenario, spec = object_scenario(object_name, fast_pad_mesh=fast_pad_mesh)
    arrange_grasps(scenario, spec, left_x_m, **grasps)
    return scenario, spec


def arrange_grasps(
    scenario,
    spec,
    left_x_m: float,
    *,
    noise: bool,
    sensor_seeds: Sequence[int],
    left_z_m: float | None = None,
    left_angle_rad: float | None = None,
    right_x_m: float | None = None,
    right_z_m: float | None = None,
    setup_force_N: float | None = None,
    arm_gain_scale: float = 1.0,
    stiction_tolerance_m_s: float | None = None,
) -> None:
    """Arrange the grasps of one experiment in a loaded ``scenario`` of the object ``spec``
    (in place; the packaged scene, or one of its own such as the station's ``pouring``).

    * ``left_x_m`` / ``left_z_m``: the left grasp's ``^O x_H`` / ``^O z_H``, m (z None: the
      packaged height); ``left_angle_rad``: the left hand turned about its grasp axis
      ``x_H`` (None: the packaged orientation).
    * ``right_x_m`` None: the right side has no grasp (its arm stays in its ready pose);
      else the right hand holds the object at ``(right_x_m, right_z_m)`` (z None: packaged).
    * ``setup_force_N``: the left pads start pressed in by the depth that force makes
      (:func:`~affordance.sim.pads.sphere_pad_penetration`), so the object does not drop
      while the grip builds; None: the packaged opening.
    * ``noise`` / ``sensor_seeds``: the F/T sensors' noise and one seed per side, in the
      scenario's side order.
    * ``arm_gain_scale``: every arm's joint impedance (:func:`scale_arm_gains`), default 1.
    * ``stiction_tolerance_m_s``: the plant's friction regularization, m/s (None: packaged).
    """
    sides = scenario.sides
    if len(sensor_seeds) != len(sides):
        raise ValueError(
            f"sensor_seeds must give one seed per side {tuple(sides)}, got {sensor_seeds!r}"
        )
    left, right = sides["left"], sides["right"]
    if left.grasp is None:
        raise ValueError(f"scenario {scenario.object.name!r} has no left grasp to start from")
    left.grasp.X_OH = _moved(left.grasp.X_OH, left_x_m, left_z_m, left_angle_rad)
    if setup_force_N is not None:
        pad = LEFT_HAND.sphere_pad
        depth = sphere_pad_penetration(setup_force_N, pad.radius_m, pad.modulus_Pa)
        left.grasp.width_m = float(spec.thickness_at(left_x_m) - 2.0 * depth)
    if right_x_m is None:
        right.grasp = None
    else:
        right.grasp.X_OH = _moved(right.grasp.X_OH, right_x_m, right_z_m, None)
    if stiction_tolerance_m_s is not None:
        scenario.plant_config.stiction_tolerance = float(
            as_positive("stiction_tolerance_m_s", stiction_tolerance_m_s)
        )
    if arm_gain_scale != 1.0:
        scale_arm_gains(scenario, arm_gain_scale)
    for side, seed in zip(sides.values(), sensor_seeds, strict=True):
        side.ft_sensor.noise = bool(noise)
        side.ft_sensor.seed = int(seed)


def _moved(X_OH: Transform, x_m: float, z_m: float | None, angle_rad: float | None) -> Transform:
    """``X_OH`` with its origin at ``x_m`` (and ``z_m``) on the object, turned about its own
    ``x`` by ``angle_rad`` (None: the rotation kept as it is)."""
    X = X_OH.GetDeterministicValue()
    p = X.translation().copy()
    p[0] = float(x_m)
    if z_m is not None:
        p[2] = float(z_m)
    R = (
        X.rotation()
        if angle_rad is None
        else X.rotation() @ RotationMatrix.MakeXRotation(angle_rad)
    )
    return Transform(RigidTransform(R, p))


def scale_arm_gains(scenario, scale: float, sides: Sequence[str] | None = None) -> None:
    """Scale the arms' joint impedance in ``scenario`` (in place), every side or ``sides``:
    kp times ``scale``, kd times ``sqrt(scale)``, so each joint's natural frequency grows
    by ``sqrt(scale)`` and its damping ratio ``kd / (2 sqrt(kp I))`` stays."""
    s = float(as_positive("scale", scale))
    for name in scenario.sides if sides is None else sides:
        driver = scenario.sides[name].arm_driver
        driver.kp = [k * s for k in driver.kp]
        driver.kd = [k * math.sqrt(s) for k in driver.kd]
