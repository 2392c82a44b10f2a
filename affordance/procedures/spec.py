"""What one episode is: :class:`EpisodeSpec`, the input of :func:`~affordance.procedures.
run_episode`.

It lives with the procedures that run it (a campaign expands its designs into these specs,
:mod:`affordance.campaign.design`, one layer up), so running an episode does not depend on
the campaign machinery.
"""

from __future__ import annotations

import dataclasses as dc

__all__ = ["EpisodeSpec"]


@dc.dataclass(frozen=True)
class EpisodeSpec:
    """One episode: a procedure at one grasp pose and grip force.

    ``pose_x_m`` is ^O x_H ([Vina] Eq. 7), ``pose_y_m`` the offset across the grasp face
    (along z_O), ``pose_angle_rad`` the hand's rotation about its grasp axis x_H.
    """

    episode_id: str
    procedure: str
    object: str
    pose_x_m: float
    pose_y_m: float
    pose_angle_rad: float
    grip_force_N: float
    seed: int

    def to_dict(self) -> dict:
        return dc.asdict(self)
