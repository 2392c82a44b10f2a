"""Wrist force/torque signals -> slip events ([Vina] Sec. III-A, V-A, V-B; Figs. 3, 7-9).

* :mod:`~affordance.signals.kalman`: constant-velocity Kalman filter (causal) and RTS
  smoother (offline) of ``(n, 6)`` wrenches ``[fx, fy, fz, tx, ty, tz]``.
* :mod:`~affordance.signals.events`: ``f_slip``, ``tau_slip`` and test-push wrenches
  ``(f_t*, tau_n*)`` as :class:`SlipEvent` records (failures are records too).
* :mod:`~affordance.signals.online`: a causal drop detector with hysteresis.
* :mod:`~affordance.signals.synthetic`: ramp-peak-drop signals with a known answer.

All wrenches are expected in the hand frame H (x_H = grasp/rotation axis).
"""

from affordance.signals.events import (
    KINDS,
    SlipEvent,
    SlipSettings,
    events_to_pandas,
    extract_force_slip,
    extract_push_event,
    extract_torque_slip,
)
from affordance.signals.kalman import (
    CHANNELS,
    SAMPLE_RATE_HZ,
    KalmanResult,
    KalmanStream,
    SensorNoise,
    WrenchKalman,
)
from affordance.signals.online import OnlineSlipDetector

__all__ = [
    "CHANNELS",
    "KINDS",
    "SAMPLE_RATE_HZ",
    "KalmanResult",
    "KalmanStream",
    "OnlineSlipDetector",
    "SensorNoise",
    "SlipEvent",
    "SlipSettings",
    "WrenchKalman",
    "events_to_pandas",
    "extract_force_slip",
    "extract_push_event",
    "extract_torque_slip",
]
