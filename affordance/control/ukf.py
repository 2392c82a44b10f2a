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
``benchmarks/bench_control.py``.
"""

from __future__ import annotations

import math

import numpy as np
from filterpy.kalman import MerweScaledSigmaPoints, UnscentedKalmanFilter

from affordance._validation import as_positive
from affordance.control.lugre import LuGreParams

__all__ = ["LuGreUKFObserver"]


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

    def reset(self) -> None:
        self._ukf.x = np.zeros(2)
        self._ukf.P = self._p0.copy()

    @property
    def zeta_hat(self) -> float:
        return float(self._ukf.x[0])

    @property
    def omega_hat(self) -> float:
        return float(self._ukf.x[1])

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

    def step(self, y_Nm: float, g_Nm: float) -> float:
        """Predict over ``dt_s`` and update with ``y``; returns ``omega_hat``."""
        g = g_Nm if g_Nm > self._floor else self._floor
        self._ukf.predict(g_Nm=g)
        self._ukf.update(np.array([y_Nm]))
        return self.omega_hat
