"""PI grip controller on the vertical safety margin R_y ([Bogaard] Sec. III-H, Fig. 8).

``R_y = (M_max - M) / M_max`` is the torsional component of the generalized
safety margin ([Bogaard] Eq. 5).  The controller regulates the low-passed
``R_y`` to a set-point (40 %) by adjusting the grip force::

    r_f(k) = a r_f(k-1) + (1 - a) R_y(k),  a = exp(-dt / 0.02 s)     (input low-pass, exact ZOH)
    e(k)   = D(R_sp - r_f(k)),  D(x) = x - sign(x) 0.01, 0 if |x| < 0.01  (dead-band)
    I(k)   = clamp(I(k-1) + e(k) dt, -3.0, 3.0)                       (integrator clamp, R_y s)
    F(k)   = clamp(F_base + Kp e(k) + Ki I(k), F_min, F_max)

A positive error (the grasp is less safe than the set-point) raises the grip.
Inside the dead-band the P term is zero and the integrator holds, so the
command does not change.  The dead-band is the continuous dead-zone ``D``
(``deadband_mode="shifted"``, default): a band that merely zeroes the error
(``"zero"``) makes the P term jump by ``Kp * 0.01 = 0.058 N`` at the band's
edge, and in closed loop the margin then chatters across the edge
(``tests/test_control_closed_loop.py`` shows both).

Anti-windup: besides the clamp, the integrator is frozen (conditional
integration) whenever the command computed with the held integrator already
reaches a force limit and the error pushes further out; the output then
leaves saturation on the first sample after the error changes sign.

Gain rescaling (assumption, documented)
    [Bogaard] gives Kp = 2500, Ki = 1000 and an integrator clamp of 3.0 in the
    gripper's command (current) units; its grip ran from about 3 N (minimum
    grasp) to about 10 N (the current limit of the first experiment, Sec.
    IV-C).  The integrator clamp bounds the integral action to
    ``Ki * 3.0 = 3000`` raw units (3 A if the raw unit is mA); we assume that
    this authority spans exactly the gripper's 3 N to 10 N range, giving
    ``n_per_raw = 7 N / 3000 = 2.333e-3 N per raw unit`` and::

        Kp_N = 2500 n_per_raw = 5.83 N per unit R_y
        Ki_N = 1000 n_per_raw = 2.33 N per (unit R_y s)
        integral authority Ki_N * 3.0 = 7.0 N.

    Sanity check: with a Hertzian ``M_max ∝ F^(4/3)`` at the cup of Sec.
    IV-C (``F ~ 5 N``, ``M/M_max ~ 0.6``) ``k = dR_y/dF ~ 0.16 /N``, so the
    proportional loop gain ``Kp_N k`` is ~0.9 and the closed-loop integral
    pole ``Ki_N k / (1 + Kp_N k)`` is ~0.2 1/s (time constant ~5 s): slow and
    well damped, a heuristic tuning that lets R_y sag on a fast load increase
    (Fig. 12).  All gains are configurable;
    :meth:`GsmPIConfig.from_raw_gains` applies another conversion factor.

Log-grip form (``log_grip=True``)
    The same law on ``ln F``: ``ln F(k) = ln F_base + Kp e(k) + Ki I(k)``, clamped to
    ``[ln F_min, ln F_max]``, with ``kp_N`` / ``ki_N_per_s`` read as gains per unit R_y on
    ``ln F`` (dimensionless, and 1/s).  Why: the plant gain the PI sees is
    ``dR_y / dF = k (1 - R_y) / F`` for a limit torque ``~ F^k`` (``k`` = 1 for a pure force
    load, 1.24 for torsion on the station's pads), so a fixed gain in newtons gives a loop
    gain that falls with the grip -- [Bogaard]'s gains, sized for its ~5 N cup, are 3-5 times
    too slow at the station's 15-25 N grasps -- while ``dR_y / d ln F = k (1 - R_y)`` does
    not depend on the grip.  Converting [Bogaard]'s gains at its operating point (5.83 N and
    2.33 N/s per unit R_y at ~5 N) gives ``Kp = 1.17``, ``Ki = 0.47 /s`` on ``ln F``
    (:meth:`GsmPIConfig.log_grip_from_seed000`); ``affordance.regulation`` retunes them for
    the station's fast loads.

``R_y`` comes from an injected ``r_y(grip_force_N, f_t_N, tau_n_Nm)``
(the learned affordance bound or ``LimitSurface.safety_margins``), evaluated at
the measured grip force when one is given, else at the last command.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from affordance._validation import as_in_range, as_nonnegative
from affordance.control.base import GripController
from affordance.control.filters import lowpass_zoh_pole

__all__ = ["SEED000_N_PER_RAW", "GsmPIConfig", "GsmPIController"]

SEED000_N_PER_RAW = 7.0 / 3000.0
"""N per raw command unit of [Bogaard]'s gripper (assumed: 3000 raw units span 3 N to 10 N)."""

RyFunction = Callable[[float, float, float], float]


@dataclass(frozen=True)
class GsmPIConfig:
    """Gains and limits of :class:`GsmPIController` (SI units, R_y dimensionless).

    Attributes
    ----------
    setpoint : float
        R_y set-point ([Bogaard]: 0.40).
    kp_N : float
        Proportional gain, N per unit R_y (2500 raw x ``SEED000_N_PER_RAW``).
    ki_N_per_s : float
        Integral gain, N per (unit R_y s) (1000 raw x ``SEED000_N_PER_RAW``).
    deadband : float
        Error dead-band in R_y ([Bogaard]: 0.01).
    deadband_mode : str
        ``"shifted"`` (continuous dead-zone, default) or ``"zero"`` (error zeroed).
    integrator_clamp_s : float
        Bound on the integrator state ``|int e dt|``, unit R_y s ([Bogaard]: 3.0).
    filter_time_constant_s : float
        Input low-pass time constant, s ([Bogaard]: 0.02; 0 disables it).
    base_force_N, min_force_N, max_force_N : float
        Command offset and saturation limits, N ([Bogaard]: ~3 N and ~10 N).
    log_grip : bool
        Run the law on ``ln F`` (module docstring; ``kp_N``, ``ki_N_per_s`` then per unit
        R_y on ``ln F``).
    error_clamp : float or None
        Bound on ``|e|`` before the gains (None: none).  Far outside the surface R_y = 1 -
        lambda is unbounded below (-10 at ten times the load the grip holds); a clamp keeps
        one bad sample from commanding the limit.
    """

    setpoint: float = 0.40
    kp_N: float = 2500.0 * SEED000_N_PER_RAW
    ki_N_per_s: float = 1000.0 * SEED000_N_PER_RAW
    deadband: float = 0.01
    deadband_mode: str = "shifted"
    integrator_clamp_s: float = 3.0
    filter_time_constant_s: float = 0.02
    base_force_N: float = 3.0
    min_force_N: float = 1.0
    max_force_N: float = 10.0
    log_grip: bool = False
    error_clamp: float | None = None

    def __post_init__(self) -> None:
        as_in_range("setpoint", self.setpoint, -1.0, 1.0)
        for name in (
            "kp_N",
            "ki_N_per_s",
            "deadband",
            "integrator_clamp_s",
            "filter_time_constant_s",
            "base_force_N",
            "min_force_N",
        ):
            as_nonnegative(name, getattr(self, name))
        as_in_range("max_force_N", self.max_force_N, self.min_force_N, math.inf)
        if self.error_clamp is not None and not self.error_clamp > 0.0:
            raise ValueError(f"error_clamp must be > 0 or None, got {self.error_clamp!r}")
        if self.log_grip and not self.min_force_N > 0.0:
            raise ValueError(f"log_grip needs min_force_N > 0, got {self.min_force_N!r}")
        if self.deadband_mode not in ("shifted", "zero"):
            raise ValueError(
                f"deadband_mode must be 'shifted' or 'zero', got {self.deadband_mode!r}"
            )

    @classmethod
    def from_raw_gains(
        cls,
        kp_raw: float = 2500.0,
        ki_raw: float = 1000.0,
        n_per_raw: float = SEED000_N_PER_RAW,
        **kwargs,
    ) -> GsmPIConfig:
        """Config from [Bogaard]'s raw gains and a N-per-raw-unit factor.

        >>> c = GsmPIConfig.from_raw_gains()
        >>> round(c.kp_N, 4), round(c.ki_N_per_s, 4), round(c.ki_N_per_s * c.integrator_clamp_s, 4)
        (5.8333, 2.3333, 7.0)
        """
        return cls(kp_N=kp_raw * n_per_raw, ki_N_per_s=ki_raw * n_per_raw, **kwargs)

    @classmethod
    def log_grip_from_seed000(cls, operating_force_N: float = 5.0, **kwargs) -> GsmPIConfig:
        """Log-grip config with [Bogaard]'s gains converted at ``operating_force_N``
        (``Kp_log = Kp_N / F``: the same loop gain there).

        >>> c = GsmPIConfig.log_grip_from_seed000()
        >>> round(c.kp_N, 4), round(c.ki_N_per_s, 4)
        (1.1667, 0.4667)
        """
        f = float(operating_force_N)
        if not f > 0.0:
            raise ValueError(f"operating_force_N must be > 0, got {operating_force_N!r}")
        raw = cls.from_raw_gains()
        return cls(kp_N=raw.kp_N / f, ki_N_per_s=raw.ki_N_per_s / f, log_grip=True, **kwargs)


class GsmPIController(GripController):
    """PI on the low-passed R_y with dead-band, clamp and conditional integration.

    Parameters
    ----------
    r_y : callable
        ``r_y(grip_force_N, f_t_N, tau_n_Nm) -> R_y``.
    config : GsmPIConfig

    Examples
    --------
    R_y = 1 - |tau| / (0.004 m * F): with 0.012 N m at the base 3 N, R_y = 0, so
    the error is 0.4 and the grip rises.

    >>> pi = GsmPIController(lambda f, ft, tau: 1 - abs(tau) / (0.004 * f))
    >>> round(pi.step(1.0, 0.012, 1 / 650), 4)  # 3 + 5.8333*0.39 + 2.3333*0.39/650
    5.2764
    """

    _STATE = ("r_y_filtered", "primed", "integral_s")

    def __init__(self, r_y: RyFunction, config: GsmPIConfig | None = None) -> None:
        self.config = GsmPIConfig() if config is None else config
        self._r_y = r_y
        self._shifted = self.config.deadband_mode == "shifted"
        c = self.config
        self._log_min = math.log(c.min_force_N) if c.min_force_N > 0 else -math.inf
        self._log_max = math.log(c.max_force_N)
        self._dt = math.nan
        self._a = 0.0
        self.reset()

    def reset(self, initial_force_N: float | None = None) -> None:
        """Clear filter and integrator; the command starts at ``base_force_N``."""
        c = self.config
        f0 = c.base_force_N if initial_force_N is None else initial_force_N
        self._reset_common(min(max(f0, c.min_force_N), c.max_force_N))
        self.r_y_filtered = 0.0
        self.primed = False
        self.integral_s = 0.0
        self.error = 0.0

    def step(
        self, f_t_N: float, tau_n_Nm: float, dt_s: float, grip_force_N: float | None = None
    ) -> float:
        """One control period; returns the grip-force command in N."""
        if dt_s != self._dt:
            self._a = float(
                lowpass_zoh_pole(self._check_dt(dt_s), self.config.filter_time_constant_s)
            )
            self._dt = dt_s
        f_n = self.command_N if grip_force_N is None else grip_force_N
        isfinite = math.isfinite
        if not (isfinite(f_t_N) and isfinite(tau_n_Nm) and isfinite(f_n)):
            return self._hold()
        r = self._r_y(f_n, f_t_N, tau_n_Nm)
        if not isfinite(r):
            return self._hold()
        c = self.config
        if self.primed:
            a = self._a
            rf = a * self.r_y_filtered + (1.0 - a) * r
        else:
            rf = r
        e = c.setpoint - rf
        db = c.deadband
        if self._shifted:
            e = e - db if e > db else (e + db if e < -db else 0.0)
        elif -db < e < db:
            e = 0.0
        ec = c.error_clamp
        if ec is not None:
            e = ec if e > ec else (-ec if e < -ec else e)
        i_new = self.integral_s
        if c.log_grip:
            base, lo, hi = math.log(c.base_force_N), self._log_min, self._log_max
        else:
            base, lo, hi = c.base_force_N, c.min_force_N, c.max_force_N
        u_held = base + c.kp_N * e + c.ki_N_per_s * i_new
        # conditional integration: no further winding once saturated in the error's direction
        if not ((u_held >= hi and e > 0.0) or (u_held <= lo and e < 0.0)):
            lim = c.integrator_clamp_s
            i_new += e * dt_s
            i_new = lim if i_new > lim else (-lim if i_new < -lim else i_new)
        u = base + c.kp_N * e + c.ki_N_per_s * i_new
        u = hi if u > hi else (lo if u < lo else u)
        if c.log_grip:
            u = math.exp(u)
        self.r_y_filtered = rf
        self.primed = True
        self.integral_s = i_new
        self.error = e
        self.command_N = u
        self.fault = False
        return u

    def step_wrench(self, wrench_H, dt_s: float, grip_force_N: float | None = None) -> float:
        """:meth:`step` from a hand-frame wrench ``[fx, fy, fz, tx, ty, tz]``."""
        return self.step(math.hypot(wrench_H[1], wrench_H[2]), wrench_H[3], dt_s, grip_force_N)
