"""Unscented-Kalman variant of the LuGre velocity observer (filterpy).

State ``x = [zeta, omega]``, measurement ``y = sigma0 zeta + sigma1 omega``
([Costanzo] Eq. 9).  The external torque ``u`` is unknown, so ``omega`` is
modelled as a random walk (``J omega' = u - y`` is the unknown part) and
``zeta`` follows [Costanzo] Eq. 6 with ``omega`` held over the step, solved
exactly: ``zeta' = omega - beta zeta``, ``beta = sigma0 |omega| / g``, i.e.
``zeta_{k+1} = zeta_eq + (zeta_k - zeta_eq) exp(-beta dt)`` with
``zeta_eq = g sign(omega) / sigma0`` (``zeta + omega dt`` when ``beta dt`` ~ 0).
The process model is therefore not stiff, and the filter's gain comes from
the noise model instead of the high gain ``l`` of Eq. 11: it trades a slower
response to velocity changes for much less amplification of sensor noise
(the high-gain observer passes ``y`` noise to ``omega_hat`` roughly as
``noise / sigma1``).

Two implementations of the same filter:

- :class:`LuGreUKFObserver`, filterpy's ``UnscentedKalmanFilter`` with
  ``MerweScaledSigmaPoints`` (alpha 0.1, beta 2, kappa 1): the reference.  ~100 µs a
  step, almost all of it filterpy's per-call overhead (small-array allocations,
  ``scipy.linalg.cholesky``, ``np.linalg.inv`` of a 1x1, copies of the prior and the
  posterior), not arithmetic.
- :class:`ScalarLuGreUKFObserver`, the same algorithm written out for the fixed size
  (2 states, 1 measurement, 5 sigma points) in plain floats: precomputed weights and
  process noise, the 2x2 upper Cholesky factor in closed form, the same sigma points,
  unscented transforms, cross covariance, gain and covariance update in filterpy's
  order of operations.  It matches the reference to float rounding
  (``tests/test_control_observer.py`` asserts 1e-12 over slides and sticks) at a few
  µs a step, so :class:`SlipAvoidanceUKFController` (``affordance regulate
  --controller slip_avoidance_ukf``) runs it in the closed loop by default
  (``implementation="filterpy"`` selects the reference).
"""

from __future__ import annotations

import math

import numpy as np
from filterpy.kalman import MerweScaledSigmaPoints, UnscentedKalmanFilter

from affordance._validation import as_positive
from affordance.control.lugre import LuGreParams
from affordance.control.slip import (
    WRIST_NOISE_STD_TAU_NM,
    MaxFrictionTorque,
    MinGripForce,
    SlipAvoidanceConfig,
    SlipAvoidanceController,
)

__all__ = [
    "UKF_MEASUREMENT_STD_NM",
    "UKF_OMEGA_WALK_STD",
    "LuGreUKFObserver",
    "ScalarLuGreUKFObserver",
    "SlipAvoidanceUKFController",
]

#: Merwe scaled sigma points of both implementations (alpha, beta, kappa).
_ALPHA, _BETA, _KAPPA = 0.1, 2.0, 1.0

#: Torque noise at the grasp centre of the station's left hand (N m rms; the wrist's
#: datasheet number, :data:`~affordance.control.slip.WRIST_NOISE_STD_TAU_NM`).
UKF_MEASUREMENT_STD_NM = WRIST_NOISE_STD_TAU_NM

#: Random-walk intensity of omega in the closed loop (rad/s per sqrt(s)).  Chosen on the fast
#: quick lift (uniform box, seed 0; the same max slip 0.041-0.045 mm for all): mean grip over
#: the minimum 1.220 / 1.224 / 1.241 / 1.266 / 1.347 at 0.1 / 0.2 / 0.5 / 2 / 7 -- the larger
#: the walk the more sensor noise reaches omega_hat and the dynamic term.  0.5 keeps a
#: response to a slip onset (a torque imbalance of ~0.03 N m on J = 1e-3 kg m^2 moves omega by
#: ~1.5 rad/s in 50 ms) at 0.02 of grip more than the slowest.
UKF_OMEGA_WALK_STD = 0.5


def _settings(dt_s, params, measurement_std_Nm, omega_walk_std, zeta_process_std, floor_Nm):
    """The observers' validated settings: ``(dt_s, params, r, q_omega, q_zeta, floor)``."""
    return (
        float(as_positive("dt_s", dt_s)),
        LuGreParams() if params is None else params,
        float(as_positive("measurement_std_Nm", measurement_std_Nm)),
        float(as_positive("omega_walk_std", omega_walk_std)),
        float(as_positive("zeta_process_std", zeta_process_std)),
        float(as_positive("min_friction_torque_Nm", floor_Nm)),
    )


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
    >>> abs(w) < 2e-3, round(ukf.zeta_hat * 40, 3)  # stick at y = 0.01 N m
    (True, 0.01)

    (In stick the sigma points straddle omega = 0, where ``|omega|`` has its kink, and the
    estimate keeps a bias of about 1e-3 rad/s: 0.95-1.01e-3 here, so the bound is 2e-3.)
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
        self.dt_s, self.params, r, qw, qz, self._floor = _settings(
            dt_s, params, measurement_std_Nm, omega_walk_std, zeta_process_std,
            min_friction_torque_Nm,
        )  # fmt: skip
        s0 = self.params.sigma0_Nm_per_rad
        s1 = self.params.sigma1_Nms_per_rad
        self._h = np.array([s0, s1])
        points = MerweScaledSigmaPoints(2, alpha=_ALPHA, beta=_BETA, kappa=_KAPPA)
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


class ScalarLuGreUKFObserver:
    """:class:`LuGreUKFObserver` in plain floats (same filter, same arguments and state).

    One step is filterpy's ``predict`` then ``update`` for this fixed size: sigma points
    ``x``, ``x +- U_k`` from the rows of the upper Cholesky factor ``U`` of
    ``(lambda + n) P`` (``lambda = alpha^2 (n + kappa) - n``), the process model on each,
    their weighted mean and covariance plus ``Q``; sigma points again from that prior,
    the measurement ``h . s`` on each, its mean ``z_p``, variance ``S`` (plus ``R``) and
    cross covariance ``P_xz``; ``K = P_xz / S``, ``x += K (y - z_p)``,
    ``P -= K S K^T``.  Only ``P``'s upper triangle is kept (filterpy's Cholesky reads
    only that one too).

    >>> fast, ref = ScalarLuGreUKFObserver(), LuGreUKFObserver()
    >>> for k in range(650):
    ...     y = 0.01 + 0.03 * (k > 300)  # stick, then a slide
    ...     d = fast.step(y, 0.02) - ref.step(y, 0.02)
    >>> abs(d) < 1e-12, abs(fast.p_ww - ref.p_ww) < 1e-12
    (True, True)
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
        self.dt_s, self.params, r, qw, qz, self._floor = _settings(
            dt_s, params, measurement_std_Nm, omega_walk_std, zeta_process_std,
            min_friction_torque_Nm,
        )  # fmt: skip
        self._s0 = float(self.params.sigma0_Nm_per_rad)
        self._s1 = float(self.params.sigma1_Nms_per_rad)
        n = 2
        lambda_ = _ALPHA**2 * (n + _KAPPA) - n  # as MerweScaledSigmaPoints computes them
        self._scale = lambda_ + n
        c = 0.5 / (n + lambda_)
        self._wm0 = lambda_ / (n + lambda_)
        self._wc0 = lambda_ / (n + lambda_) + (1 - _ALPHA**2 + _BETA)
        self._w = c
        self._r = r * r
        self._q_zz = qz * qz * self.dt_s
        self._q_ww = qw * qw * self.dt_s
        self._p0 = ((0.05 / self._s0) ** 2, 0.0, 1.0)
        self.reset()

    def reset(self, zeta_hat: float = 0.0, omega_hat: float = 0.0) -> None:
        self.zeta_hat = float(zeta_hat)
        self.omega_hat = float(omega_hat)
        self.p_zz, self.p_zw, self.p_ww = self._p0

    def _sigma_points(self, z, w, p_zz, p_zw, p_ww):
        """The four off-centre sigma points (the centre one is ``(z, w)``)."""
        k = self._scale
        a = math.sqrt(k * p_zz)
        b = k * p_zw / a
        c = math.sqrt(k * p_ww - b * b)
        return (z + a, w + b), (z, w + c), (z - a, w - b), (z, w - c)

    def step(self, y_Nm: float, g_Nm: float, dt_s: float | None = None) -> float:
        """As :meth:`LuGreUKFObserver.step`."""
        dt = self.dt_s
        if dt_s is not None and abs(dt_s - dt) > 1e-12 * dt:
            raise ValueError(f"dt_s must be the filter's period {dt!r}, got {dt_s!r}")
        g = g_Nm if g_Nm > self._floor else self._floor
        s0, s1 = self._s0, self._s1
        wm0, wc0, w = self._wm0, self._wc0, self._w
        exp, copysign = math.exp, math.copysign
        z_eq = g / s0
        # predict: the process model on each sigma point
        z, om = self.zeta_hat, self.omega_hat
        pts = [(z, om), *self._sigma_points(z, om, self.p_zz, self.p_zw, self.p_ww)]
        fz = []
        for zi, wi in pts:
            beta_dt = s0 * abs(wi) / g * dt
            if beta_dt < 1e-9:
                fz.append(zi + wi * dt)
            else:
                ze = copysign(z_eq, wi)
                fz.append(ze + (zi - ze) * exp(-beta_dt))
        fw = [p[1] for p in pts]  # omega: a random walk (unchanged by the model)
        zm = wm0 * fz[0] + w * fz[1] + w * fz[2] + w * fz[3] + w * fz[4]
        wmn = wm0 * fw[0] + w * fw[1] + w * fw[2] + w * fw[3] + w * fw[4]
        p_zz = p_zw = p_ww = 0.0
        for i in range(5):
            dz, dw = fz[i] - zm, fw[i] - wmn
            wc = wc0 if i == 0 else w
            p_zz += dz * (wc * dz)
            p_zw += dz * (wc * dw)
            p_ww += dw * (wc * dw)
        p_zz += self._q_zz
        p_ww += self._q_ww
        # update: sigma points of the prior through h(x) = sigma0 zeta + sigma1 omega
        pts = [(zm, wmn), *self._sigma_points(zm, wmn, p_zz, p_zw, p_ww)]
        hs = [s0 * zi + s1 * wi for zi, wi in pts]
        zp = wm0 * hs[0] + w * hs[1] + w * hs[2] + w * hs[3] + w * hs[4]
        s = 0.0
        c_z = c_w = 0.0
        for i in range(5):
            dh = hs[i] - zp
            wc = wc0 if i == 0 else w
            s += dh * (wc * dh)
            c_z += wc * ((pts[i][0] - zm) * dh)
            c_w += wc * ((pts[i][1] - wmn) * dh)
        s += self._r
        si = 1.0 / s
        k_z, k_w = c_z * si, c_w * si
        innovation = y_Nm - zp
        self.zeta_hat = zm + k_z * innovation
        self.omega_hat = wmn + k_w * innovation
        self.p_zz = p_zz - k_z * (s * k_z)
        self.p_zw = p_zw - k_z * (s * k_w)
        self.p_ww = p_ww - k_w * (s * k_w)
        return self.omega_hat


class SlipAvoidanceUKFController(SlipAvoidanceController):
    """:class:`~affordance.control.slip.SlipAvoidanceController` with the UKF observer in
    place of [Costanzo]'s high-gain one (same static term, ``C_d``, gains and peak hold).

    The UKF reads the torque as it is (its measurement noise ``measurement_std_Nm`` takes
    the place of the published observer's input low-pass, so ``config.observer_filter``
    must be None); ``omega_walk_std`` sets how fast it lets omega change.  Its state (estimate
    and covariance) is part of the controller's flat state.  ``implementation`` picks the
    observer: ``"scalar"`` (:class:`ScalarLuGreUKFObserver`, the default) or ``"filterpy"``
    (:class:`LuGreUKFObserver`, the reference; the two agree to float rounding).  Step
    latency (medians of one ``benchmarks/bench_control.py`` run on a shared machine):
    5.7 us scalar, 105 us with filterpy (the published observer's controller 1.5 us; one
    Drake period of the wrapped scalar controller 29 us).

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
        implementation: str = "scalar",
    ) -> None:
        config = SlipAvoidanceConfig() if config is None else config
        if implementation not in _IMPLEMENTATIONS:
            raise ValueError(
                f"implementation must be one of {sorted(_IMPLEMENTATIONS)}, got {implementation!r}"
            )
        self._ukf_class = _IMPLEMENTATIONS[implementation]
        if config.observer_filter is not None:
            raise ValueError(
                "the UKF observer reads the raw torque: observer_filter_s must be off (no "
                f"ObserverFilter stage), got {config.observer_filter!r}"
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
        if not isinstance(getattr(self, "observer", None), self._ukf_class):
            self.observer = self._ukf_class(**self._ukf_args)
        super().reset(initial_force_N)


_IMPLEMENTATIONS = {"scalar": ScalarLuGreUKFObserver, "filterpy": LuGreUKFObserver}
