"""Settings of the autonomous training procedures (:class:`EpisodeOptions`)."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

from affordance._validation import as_nonnegative, as_positive
from affordance.signals import SlipSettings
from affordance.sim.stick_slip import SlipThresholds

__all__ = ["EpisodeOptions"]


@dataclass(frozen=True)
class EpisodeOptions:
    """How an episode runs (SI units).  The defaults are what the default campaign uses.

    Timeline of every episode (simulated seconds from the scenario's pre-grasp
    configuration, where the left hand is open 1 mm from the object's faces and the right
    gripper around its end): the right gripper closes at once (it holds the object in
    sliding / rotating and until the release in pushing / test pushes); the left wrist
    sensor is tared over ``[tare_start_s, tare_end_s)`` (left hand empty and at rest, as a
    real robot does before grasping; 0.595 s = 387 samples, so the tare's own error, the
    force noise averaged over the window times the 12 cm lever to H, is 1.8e-4 N m in the
    torque about ``x_H``: with 20 samples it was 8e-4 N m, 1.5 % of the smallest torsional
    limit of the default campaign and its largest error term); the left hand closes at
    ``tare_end_s`` with the
    episode's grip force; the action starts at ``act_start_s``; the episode ends
    ``post_slip_s`` after the simulated world first slips (the stick/slip law of
    :mod:`affordance.sim.stick_slip`), or at the action's end.

    Attributes
    ----------
    noise : bool
        ATI Mini45 noise and quantization on both wrist sensors (seeded by the episode).
    fast_pad_mesh : bool
        Use the left hand with the level-1 pad mesh (``SpherePad.fast()``): about half the
        contact cost; translational limits are as accurate, torsional ones are right only on
        average over grip forces (see :class:`affordance.sim.pads.SpherePad`).
    right_grip_force_N : float
        Grip force of the right (holding) gripper.
    slide_speed_m_s, slide_max_s : float
        Sliding ([Vina] Fig. 7): speed of the left hand along ``y_H`` and the longest
        motion (5 s: the arms' impedance raises the load by ~17 N/s at 15 mm/s, so the
        load reaches the ceiling below within it).
    slide_max_force_N : float
        Sliding's load ceiling: the hand stops pulling at this tangential load and a grasp
        that still holds is a censored observation (``f_slip`` above the load).  60 N: below
        what the right gripper's 40 N grip holds on the boxes' cardboard (its pads' mu 1.2
        against the faces' own 0.67 combine to 0.86: 2 x 0.86 x 40 N = 69 N) and the wrist
        sensor's torque range at the 12 cm lever (10 N m: 83 N).
    ramp_s : float
        Velocity ramp of every arm motion (smooth start and stop,
        :func:`~affordance.station.control.time_scaling`).
    torsion_ramp_s : float
        Velocity ramp-up of the twists of rotating and pushing (their ramp-down is
        ``ramp_s``).  A twist slips when its rate has risen to ~0.55 rad/s (the patch rim
        passes the 4 mm/s stick/slip switch); before that the grasp creeps at its limit.  A
        slow ramp-up keeps the torque at that plateau for ~0.35 s (230 samples at 650 Hz)
        instead of ~0.1 s, so the peak's line fit averages 2x less noise: the torque about
        ``x_H`` carries the sensor's force noise times the 12 cm lever (0.004 N m per
        sample, a fourteenth of the smallest limit of the default campaign).
    rotate_rate_rad_s, rotate_max_s : float
        Rotating (Fig. 9): rate of the left hand about its ``x_H``, the longest motion.
    push_rate_rad_s, push_max_s : float
        Pushing (Fig. 8): rate at which the right gripper pushes the object's end around
        the left fingertips' ``x_H`` axis, the longest push.
    release_s : float
        Test pushes: the right gripper lets go by ramping its grip force to zero over this
        time (so the object's weight passes smoothly to the left hand), then opens.
    test_push_rate_N_s, test_push_max_s : float
        Test pushes: rate of the external force ramp for a 10 N grasp (scaled with the
        episode's grip force, which the robot knows) and its longest duration.
    test_push_force_share, test_push_force_rate_N_s : float
        Test pushes: the probability (seeded per episode) that a push is a *force* push
        through the grasp (:mod:`affordance.procedures.test_push`), and its ramp rate for a
        10 N grasp: 16 N/s reaches a plain face's slip force (2 x 0.8 x f_n) in 1 s.
    post_slip_s : float
        How long to keep simulating after the slip (the extraction needs the drop).
    thresholds : SlipThresholds
        Stick/slip hysteresis of the simulated world: stick -> slip at a slip speed of
        4 mm/s (anywhere in a pad's patch), back at 0.5 mm/s.  Measured in the station
        (uniform box, 10 N): with 2 mm/s the switch came at 97.8 % of ``2 mu_s f_n`` when
        sliding at 30 mm/s and at 70-95 % of the torsional limit (regularized friction is
        not yet saturated over the patch); 4 mm/s with 15 mm/s slides gives 100.0 %.  The
        rotation rates must keep the rim of the patch above it (``rate * a > 4 mm/s``,
        ``a`` ~ 5-8 mm).
    divergence_m : float
        An object that moves farther than this from its start before the first slip marks
        the episode failed (after the slip it may fall out of the hand).
    arm_gain_scale : float
        Scales both arms' joint stiffness (``kp``; ``kd`` by its square root) over the
        station's defaults: stiffer arms track a motion with less lag, so a rotation loads
        the grasp with less stray force.
    force_settings, torque_settings : SlipSettings
        Slip extraction (:func:`affordance.signals.extract_force_slip`, ...) of sliding and
        of the torsional procedures and test pushes.  The torque about ``x_H`` carries the
        sensor's force noise times the 12 cm from S to H (0.004-0.005 N m, about a tenth of
        a 10 N grasp's limit), so the torque extraction accepts a smaller rise and drop
        (5 sigma), smooths more (10 Hz) and fits over 0.1 s: the torque peaks within
        ~0.1 s of the twist's start.  The force's peak is bend-aware (``bend_gamma = 1``):
        the pre-slip creep bends the sliding ramp into a plateau over its last 10-30 ms,
        and the long line over the ramp overshot it (+0.3 % median, +1.1 % max on two
        label-box campaigns' sliding events; bend-aware: +0.09 % / 0.29 %).  At the
        force's 0.2-0.4 % noise per sample a short window is precise enough; at the
        torque's ~7 % it is not (1-in-20 outliers on the long-creep test), so the torque
        keeps the long fit.
    """

    noise: bool = True
    fast_pad_mesh: bool = False
    right_grip_force_N: float = 40.0
    tare_start_s: float = 0.005
    tare_end_s: float = 0.6
    act_start_s: float = 0.715
    slide_speed_m_s: float = 0.015
    slide_max_s: float = 5.0
    slide_max_force_N: float = 60.0
    rotate_rate_rad_s: float = 1.0
    rotate_max_s: float = 1.4
    ramp_s: float = 0.4
    torsion_ramp_s: float = 1.0
    push_rate_rad_s: float = 1.0
    push_max_s: float = 1.4
    release_s: float = 0.25
    test_push_rate_N_s: float = 4.0
    test_push_max_s: float = 3.0
    test_push_force_share: float = 0.5
    test_push_force_rate_N_s: float = 16.0
    post_slip_s: float = 0.1
    thresholds: SlipThresholds = field(default_factory=lambda: SlipThresholds(4e-3, 5e-4))
    divergence_m: float = 0.1
    arm_gain_scale: float = 1.0
    force_settings: SlipSettings = field(default_factory=lambda: SlipSettings(bend_gamma=1.0))
    torque_settings: SlipSettings = field(
        default_factory=lambda: SlipSettings(
            min_rise_sigma=5.0,
            drop_sigma=5.0,
            cutoff_hz=10.0,
            fit_window_s=0.1,
        )
    )

    def __post_init__(self) -> None:
        for name in (
            "right_grip_force_N",
            "tare_end_s",
            "act_start_s",
            "slide_speed_m_s",
            "slide_max_s",
            "slide_max_force_N",
            "rotate_rate_rad_s",
            "rotate_max_s",
            "ramp_s",
            "torsion_ramp_s",
            "push_rate_rad_s",
            "push_max_s",
            "release_s",
            "test_push_rate_N_s",
            "test_push_max_s",
            "test_push_force_rate_N_s",
            "post_slip_s",
            "divergence_m",
            "arm_gain_scale",
        ):
            as_positive(name, getattr(self, name))
        as_nonnegative("tare_start_s", self.tare_start_s)
        if not 0.0 <= self.test_push_force_share <= 1.0:
            raise ValueError(
                f"test_push_force_share must be in [0, 1], got {self.test_push_force_share!r}"
            )
        if not self.tare_start_s < self.tare_end_s < self.act_start_s:
            raise ValueError(
                "need tare_start_s < tare_end_s < act_start_s, got "
                f"{self.tare_start_s!r}, {self.tare_end_s!r}, {self.act_start_s!r}"
            )

    def to_dict(self) -> dict:
        return asdict(self)
