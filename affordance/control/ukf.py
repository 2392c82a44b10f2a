"""Unscented-Kalman variant of the LuGre velocity observer (filterpy).

State ``x = [zeta, omega]``, measurement ``y = sigma0 zeta + sigma1 omega``
(seed 002 Eq. 9).  The external torque ``u`` is unknown, so ``omega`` is
modelled as a random walk (``J omega' = u - y`` is the unknown part) and
``zeta`` follows seed 002 Eq. 6 with ``omega`` held over the step, solved
exactly: ``zeta' = omega - beta zeta``, ``beta = sigma0 |omega| / g``, i.e.
``zeta_{k+1} = zeta_eq + (zeta_k - zeta_eq) exp(-beta dt)`` with
``zeta_eq = g sign(omega) / sigma0`` (``zeta + omega dt`` when ``beta dt`` ~ 0).
The process model is therefore not stiff, and the filter's gain comes from
the noise model instead of the high gain ``l`` of Eq. 11: it trades a slower
response to velocity changes for much less amplification of sensor noise
(the high-gain observer passes ``y`` noise to ``omega_hat`` roughly as
``noise / sigma1``).  Not for the 650 Hz hot path (~100 µs a step in numpy);
it is the comparison baseline of ``tests/test_control_observer.py`` and
``benchmarks/bench_control.py``, and :class:`SlipAvoidanceUKFController` runs it in
the closed loop (``affordance regulate --controller slip_avoidance_ukf``) to compare
with the published observer.
"""

from __future__ import annotations

import math

import numpy as np
from filterpy.kalman import MerweScaledSigmaPoints, UnscentedKalmanFilter

from affordance._validation import as_positive
from affordance.control.lugre import LuGreParams
from affordance.control.slip import (
    MaxFrictionTorque,
    MinGripForce,
    SlipAvoidanceConfig,
    SlipAvoidanceController,
)

__all__ = [
    "UKF_MEASUREMENT_STD_NM",
    "UKF_OMEGA_WALK_STD",
    "LuGreUKFObserver",
    "SlipAvoidanceUKFController",
]

#: Torque noise at the grasp centre of the station's left hand (N m rms): the Mini45's force
#: noise and 1/16 N quantization, ``sqrt(0.03^2 + 0.0625^2 / 12) = 0.035 N``, times the
#: 0.12 m from the sensor to the grasp centre, with the torque channel's own 0.6 mN m.
UKF_MEASUREMENT_STD_NM = 4.2e-3

#: Random-walk intensity of omega in the closed loop (rad/s per sqrt(s)).  Chosen on the fast
#: quick lift (uniform box, seed 0; the same max slip 0.041-0.045 mm for all): mean grip over
#: the minimum 1.220 / 1.224 / 1.241 / 1.266 / 1.347 at 0.1 / 0.2 / 0.5 / 2 / 7 -- the larger
#: the walk the more sensor noise reaches omega_hat and the dynamic term.  0.5 keeps a
#: response to a slip onset (a torque imbalance of ~0.03 N m on J = 1e-3 kg m^2 moves omega by
#: ~1.5 rad/s in 50 ms) at 0.02 of grip more than the slowest.
UKF_OMEGA_WALK_STD = 0.5


class LuGreUKFObserver:
    """UKF estimate of ``omega`` from the friction torque ``y``.

    Parameters
    ----------
    dt_s : float
        Sample period, s (650 Hz by default).
    params : LuGreParams
        sigma_0, sigma_1 (J enters only through the noise model).
    measurement_std_Nm : float
        Standard deviation of ``y``, N m.
    omega_walk_std : float
        Random-walk intensity of ``omega``, rad/s per sqrt(s).
    zeta_process_std : float
        Process noise on ``zeta`` per sqrt(s), rad.
    min_friction_torque_Nm : float
        Floor on ``g``.

    >>> ukf = LuGreUKFObserver()
    >>> for _ in range(650):
    ...     w = ukf.step(0.01, 0.02)
    >>> abs(w) < 1e-3, round(ukf.zeta_hat * 40, 3)  # stick at y = 0.01 N m
    (True, 0.01)
    """

    def __init__(
        self,
        dt_s: float = 1.0 / 650.0,
        params: LuGreParams | None = None,
        measurement_std_Nm: float = 1e-3,
        omega_walk_std: float = 0.1,
        zeta_process_std: float = 1e-5,
        min_friction_torque_Nm: float = 1e-6,
    ) -> None:
        self.dt_s = float(as_positive("dt_s", dt_s))
        self.params = LuGreParams() if params is None else params
        r = float(as_positive("measurement_std_Nm", measurement_std_Nm))
        qw = float(as_positive("omega_walk_std", omega_walk_std))
        qz = float(as_positive("zeta_process_std", zeta_process_std))
        self._floor = float(as_positive("min_friction_torque_Nm", min_friction_torque_Nm))
        s0 = self.params.sigma0_Nm_per_rad
        s1 = self.params.sigma1_Nms_per_rad
        self._h = np.array([s0, s1])
        points = MerweScaledSigmaPoints(2, alpha=0.1, beta=2.0, kappa=1.0)
        self._ukf = UnscentedKalmanFilter(
            dim_x=2, dim_z=1, dt=self.dt_s, hx=self._hx, fx=self._fx, points=points
        )
        self._ukf.R = np.array([[r * r]])
        self._ukf.Q = np.diag([qz * qz * self.dt_s, qw * qw * self.dt_s])
        self._p0 = np.diag([(0.05 / s0) ** 2, 1.0])
        self.reset()

    def reset(self, zeta_hat: float = 0.0, omega_hat: float = 0.0) -> None:
        self._ukf.x = np.array([float(zeta_hat), float(omega_hat)])
        self._ukf.P = self._p0.copy()

    @property
    def zeta_hat(self) -> float:
        return float(self._ukf.x[0])

    @zeta_hat.setter
    def zeta_hat(self, value: float) -> None:
        self._ukf.x[0] = float(value)

    @property
    def omega_hat(self) -> float:
        return float(self._ukf.x[1])

    @omega_hat.setter
    def omega_hat(self, value: float) -> None:
        self._ukf.x[1] = float(value)

    # the covariance's three entries, so that a controller's flat state holds the filter
    @property
    def p_zz(self) -> float:
        return float(self._ukf.P[0, 0])

    @p_zz.setter
    def p_zz(self, value: float) -> None:
        self._ukf.P[0, 0] = float(value)

    @property
    def p_zw(self) -> float:
        return float(self._ukf.P[0, 1])

    @p_zw.setter
    def p_zw(self, value: float) -> None:
        self._ukf.P[0, 1] = self._ukf.P[1, 0] = float(value)

    @property
    def p_ww(self) -> float:
        return float(self._ukf.P[1, 1])

    @p_ww.setter
    def p_ww(self, value: float) -> None:
        self._ukf.P[1, 1] = float(value)

    def _hx(self, x: np.ndarray) -> np.ndarray:
        return np.array([self._h @ x])

    def _fx(self, x: np.ndarray, dt: float, g_Nm: float = 1.0) -> np.ndarray:
        zeta, omega = float(x[0]), float(x[1])
        s0 = self.params.sigma0_Nm_per_rad
        beta = s0 * abs(omega) / g_Nm
        if beta * dt < 1e-9:
            zeta_next = zeta + omega * dt
        else:
            zeta_eq = math.copysign(g_Nm / s0, omega)
            zeta_next = zeta_eq + (zeta - zeta_eq) * math.exp(-beta * dt)
        return np.array([zeta_next, omega])

    def step(self, y_Nm: float, g_Nm: float, dt_s: float | None = None) -> float:
        """Predict over ``dt_s`` and update with ``y``; returns ``omega_hat`` (``dt_s``, if
        given, must be the filter's period: the noise model is discretized for it)."""
        if dt_s is not None and abs(dt_s - self.dt_s) > 1e-12 * self.dt_s:
            raise ValueError(f"dt_s must be the filter's period {self.dt_s!r}, got {dt_s!r}")
        g = g_Nm if g_Nm > self._floor else self._floor
        self._ukf.predict(g_Nm=g)
        self._ukf.update(np.array([y_Nm]))
        return self.omega_hat


class SlipAvoidanceUKFController(SlipAvoidanceController):
    """:class:`~affordance.control.slip.SlipAvoidanceController` with the UKF observer in
    place of seed 002's high-gain one (same static term, ``C_d``, gains and peak hold).

    The UKF reads the torque as it is (its measurement noise ``measurement_std_Nm`` takes
    the place of the published observer's input low-pass, so ``config.observer_filter_s``
    must be 0); ``omega_walk_std`` sets how fast it lets omega change.  Its state (estimate
    and covariance) is part of the controller's flat state.  ~106 us a step (filterpy,
    median, ``benchmarks/bench_control.py``; the published observer's controller 1.5 us):
    over the 100 us goal, a comparison, not the default.

    >>> c = SlipAvoidanceUKFController(lambda ft, tau: ft / 0.5, lambda f, ft, tau: 0.01 * f)
    >>> round(c.step(2.0, 0.0, 1 / 650), 6)  # a static load: 1.1 * 2 / 0.5
    4.4
    """

    _STATE = (
        *SlipAvoidanceController._STATE,
        "observer.p_zz",
        "observer.p_zw",
        "observer.p_ww",
    )

    def __init__(
        self,
        min_grip_force: MinGripForce,
        max_friction_torque: MaxFrictionTorque,
        config: SlipAvoidanceConfig | None = None,
        *,
        measurement_std_Nm: float = UKF_MEASUREMENT_STD_NM,
        omega_walk_std: float = UKF_OMEGA_WALK_STD,
        dt_s: float = 1.0 / 650.0,
    ) -> None:
        config = SlipAvoidanceConfig() if config is None else config
        if config.observer_filter_s != 0.0:
            raise ValueError(
                "the UKF observer reads the raw torque: observer_filter_s must be 0, got "
                f"{config.observer_filter_s!r}"
            )
        self._ukf_args = {
            "dt_s": dt_s,
            "params": config.lugre,
            "measurement_std_Nm": measurement_std_Nm,
            "omega_walk_std": omega_walk_std,
            "min_friction_torque_Nm": config.min_friction_torque_Nm,
        }
        super().__init__(min_grip_force, max_friction_torque, config)

    def reset(self, initial_force_N: float | None = None) -> None:
        if not isinstance(getattr(self, "observer", None), LuGreUKFObserver):
            self.observer = LuGreUKFObserver(**self._ukf_args)
        super().reset(initial_force_N)
