"""Where on an object the station's two hands grasp (the training procedures' layout).

The right gripper holds the object by one end while the left hand (the one with the wrist
sensor that measures the slip) grasps at ``^O x_H = pose_x_m`` ([Vina] Fig. 7-9).  The
constants here say how far from the edges and from each other the hands stay;
:func:`left_pose_range` is the range of grasp poses an object affords the left hand, which
campaigns sample (``affordance.campaign.design``).
"""

from __future__ import annotations

__all__ = [
    "EDGE_MARGIN_M",
    "FACE_MARGIN_M",
    "MIN_HAND_GAP_M",
    "RIGHT_GRASP_X_M",
    "grasp_heights",
    "left_pose_range",
    "right_grasp_x",
]

#: Keep the left pads this far from the object's ends and top/bottom edges (m).
EDGE_MARGIN_M = 0.015
#: The right gripper's default grasp position ^O x (the object's end), m.
RIGHT_GRASP_X_M = -0.10
#: The right gripper grasps this far behind the left hand when it can (m).
RIGHT_BEHIND_M = 0.11
#: Closest the two hands' H frames come along x_O (m): the fingers' widths and clearance.
MIN_HAND_GAP_M = 0.07
#: Pad centre at least this far inside the grasp face's edges (m).
FACE_MARGIN_M = 0.012


def grasp_heights(spec) -> tuple[float, float]:
    """Range of H's ``z_O`` that keeps the pads on the grasp face (top-down grasps), m."""
    h = float(spec.size_m[2]) / 2
    return -h + FACE_MARGIN_M, h - FACE_MARGIN_M


def right_grasp_x(spec, pose_x_m: float) -> float:
    """Where the right gripper holds (its side of the object, away from the left hand), m.

    >>> from affordance.station.objects import get_object
    >>> box = get_object("uniform_box")
    >>> right_grasp_x(box, 0.05), round(right_grasp_x(box, -0.05), 6)
    (-0.1, -0.138)
    """
    lo = -spec.length_m / 2 + FACE_MARGIN_M
    return max(lo, min(RIGHT_GRASP_X_M, pose_x_m - RIGHT_BEHIND_M))


def left_pose_range(spec) -> tuple[float, float]:
    """``(low, high)`` of ``^O x_H`` the object affords the left hand, m.

    High: ``EDGE_MARGIN_M`` from the far end.  Low: as close to the right gripper as
    ``MIN_HAND_GAP_M`` allows when that gripper has moved to the near end (and never
    closer than ``EDGE_MARGIN_M`` to the end).  For the 0.30 m boxes ``[-0.068, 0.135]``, for
    the 0.20 m cereal box ``[-0.018, 0.085]``.

    >>> from affordance.station.objects import get_object
    >>> tuple(round(v, 4) for v in left_pose_range(get_object("cereal_box")))
    (-0.018, 0.085)
    """
    half = spec.length_m / 2
    lo = max(-half + EDGE_MARGIN_M, -half + FACE_MARGIN_M + MIN_HAND_GAP_M)
    hi = half - EDGE_MARGIN_M
    if lo >= hi:
        raise ValueError(
            f"object {spec.name!r} ({spec.length_m:g} m long) is too short for the two-handed "
            f"procedures: the left hand needs {MIN_HAND_GAP_M:g} m beside the right gripper"
        )
    return lo, hi
