"""Slipping avoidance from the LuGre velocity observer ([Costanzo] Sec. II-C, Eqs. 12-14).

The grip-force reference is a static part plus a dynamic part::

    f_n = alpha_s f_nLS + alpha_d |C_d(s) omega_hat|          (Eqs. 12, 14)
    f_nLS = f_t / (mu f~_tLS(c~))                              (Eq. 13)

``f_nLS`` (the smallest grip that puts the measured wrench on the virtual
limit surface) comes from an injected ``min_grip_force(f_t_N, tau_n_Nm)``,
e.g. ``VirtualLimitSurface.min_grip_force_N``.  ``omega_hat`` is the LuGre
observer's angular-velocity estimate (Eqs. 10-11, :mod:`.lugre`) driven by the
measured friction torque ``y = tau_n`` and by ``g = |tau_nLS| + |c f_tLS|``
(Eq. 8) from an injected ``max_friction_torque(grip_force_N, f_t_N,
tau_n_Nm)``, evaluated at the measured grip (or the last command).  The dynamic
term vanishes once the object stops moving.

Published values ([Costanzo] Sec. IV): ``alpha_s = 1.1``, ``alpha_d = 13`` (N per
rad/s), ``C_d = (s + 5.3)/(s + 1.5)``, ``l = 1e3``, ``sigma_0 = 40 N m/rad``,
``sigma_1 = 0.06 N m s/rad``, ``J = 1e-3 kg m^2``.  Discretization: the
observer uses the exact frozen-coefficient exponential step of
:func:`.lugre.lugre_step` (stable at any ``dt``); ``C_d`` is Tustin with
pre-warping at ``sqrt(5.3 * 1.5) = 2.82 rad/s`` (:mod:`.filters`), DC gain
``5.3/1.5`` kept exactly.  The absolute value makes the dynamic action
independent of the sign convention of ``tau_n``.  Force limits: 1.2 N (the
contact force of [Costanzo]'s Task 1) and 80 N (the WSG-50's maximum).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

from affordance._validation import as_in_range, as_nonnegative, as_positive
from affordance.control.base import GripController
from affordance.control.filters import LeadLag
from affordance.control.lugre import LuGreObserver, LuGreParams

__all__ = [
    "WRIST_NOISE_STD_F_T_N",
    "WRIST_NOISE_STD_TAU_NM",
    "HoldGate",
    "ObserverFilter",
    "PeakHold",
    "SlipAvoidanceConfig",
    "SlipAvoidanceController",
]

MinGripForce = Callable[[float, float], float]
MaxFrictionTorque = Callable[[float, float, float], float]


#: The station wrist sensor's noise std at the grasp centre (no wrench filter): force
#: ``sqrt(0.03^2 + 0.0625^2 / 12) = 0.035 N`` (the Mini45's noise and 1/16 N quantization),
#: N; the default of :class:`PeakHold`'s noise-aware parts.  Why: a datasheet number, known
#: before any run.
WRIST_NOISE_STD_F_T_N = 0.035

#: Its torsion noise std at the grasp centre, N m (4.2e-3: the force noise over the 0.12 m
#: from the sensor, with the torque channel's own 0.6 mN m; datasheet).
WRIST_NOISE_STD_TAU_NM = 4.2e-3


@dataclass(frozen=True)
class ObserverFilter:
    """A stage of :class:`SlipAvoidanceConfig`: the LuGre observer reads the measured torque
    through a first-order low-pass (exact ZOH pole).

    ``time_constant_s``: s (default 0.01).  Why: in stick the observer returns
    ``omega_hat ~ d tau_n/dt / sigma_0``, the derivative of its input, so the wrist's torque
    noise becomes dynamic grip (~0.7 N on a 16 N grip; 10 ms cut it to 0.27 N; the static
    term does not see the filter).  Without the stage: [Costanzo] as published.
    """

    time_constant_s: float = 0.01

    def __post_init__(self) -> None:
        as_positive("observer_filter_s", self.time_constant_s)


@dataclass(frozen=True)
class HoldGate:
    """The :class:`PeakHold`'s gate: while the static term differs from its low-pass by more
    than ``sigmas`` noise std (default 3), and for ``hold_s`` (s, default 0.1) after, the
    hold takes the UNFILTERED term.  Why: a hold of the low-passed term lags a moving load,
    and a grasp that starts to slide (at lift-off) then loses its grip with the load it
    measures; a hold of the unfiltered term keeps the noise's envelope while the load is
    steady.  The gate gives each case its hold."""

    sigmas: float = 3.0
    hold_s: float = 0.1

    def __post_init__(self) -> None:
        as_positive("transient_sigmas", self.sigmas)
        as_nonnegative("transient_hold_s", self.hold_s)


@dataclass(frozen=True)
class PeakHold:
    """A reference-shaping stage of :class:`SlipAvoidanceConfig`: a peak hold of the grip
    reference.

    ``release_time_constant_s``: a rise of ``alpha_s f_nLS + f_nd`` passes at once, a fall
    decays with this time constant, s (default 0.05).  ``static_filter_s``: the held path
    sees the static term through a first-order low-pass (exact ZOH pole) of this time
    constant, s (default 0: off; the unfiltered sum stays in the maximum, so a rise is not
    delayed).  ``gate``: the :class:`HoldGate` (None: off; needs ``static_filter_s`` > 0).
    ``noise_sigmas``: the hold decays towards the static term less this many noise std and
    stops at the term (default 0: off).  ``noise_std_f_t_N``, ``noise_std_tau_n_Nm``: the
    inputs' noise std the gate and the allowance count in, N and N m (default the station
    wrist's, :data:`WRIST_NOISE_STD_F_T_N`, :data:`WRIST_NOISE_STD_TAU_NM`); the static
    term's std is ``alpha_s`` times the change of ``f_nLS`` over one std of each input.

    Why: the measured load drops when a grasp starts to slide (the contact then carries only
    the kinetic friction, ``mu_k / mu_s`` of its static capacity), so ``alpha_s f_nLS`` of
    the measured load lets go of a grasp that has begun to slip; the hold keeps the grip
    while the load recovers.  A hold of a noisy signal keeps its upper envelope: the static
    filter and the noise allowance remove that extra grip.  Measurements:
    docs/experiments/regulation_tuning.md (``lift_hold``).
    """

    release_time_constant_s: float = 0.05
    static_filter_s: float = 0.0
    gate: HoldGate | None = None
    noise_sigmas: float = 0.0
    noise_std_f_t_N: float = WRIST_NOISE_STD_F_T_N
    noise_std_tau_n_Nm: float = WRIST_NOISE_STD_TAU_NM

    def __post_init__(self) -> None:
        as_positive("release_time_constant_s", self.release_time_constant_s)
        as_nonnegative("static_filter_s", self.static_filter_s)
        as_nonnegative("noise_sigmas", self.noise_sigmas)
        as_nonnegative("noise_std_f_t_N", self.noise_std_f_t_N)
        as_nonnegative("noise_std_tau_n_Nm", self.noise_std_tau_n_Nm)
        if self.gate is not None:
            if self.static_filter_s <= 0.0:
                raise ValueError(
                    "the hold's gate switches its low-pass: it needs static_filter_s > 0"
                )
            if not (self.noise_std_f_t_N > 0.0 or self.noise_std_tau_n_Nm > 0.0):
                raise ValueError(
                    "the hold's gate counts noise std: set noise_std_f_t_N or "
                    "noise_std_tau_n_Nm > 0 (both are 0)"
                )


@dataclass(frozen=True)
class SlipAvoidanceConfig:
    """Gains of :class:`SlipAvoidanceController` ([Costanzo] Sec. IV) and its optional stages.

    The core is [Costanzo]'s controller; the stages are objects, each None (off, the
    published controller) by default.  A YAML file holds one as a mapping
    (:func:`affordance._config.load_config`).

    Attributes
    ----------
    alpha_s : float
        Static safety gain (1.1).
    alpha_d_N_s_per_rad : float
        Dynamic gain alpha_d, N per rad/s (13).
    cd_zero_rad_s, cd_pole_rad_s : float
        ``C_d = (s + z)/(s + p)`` corners, rad/s (5.3, 1.5).
    cd_prewarp_rad_s : float or None
        Tustin pre-warping frequency (default ``sqrt(z p)``; None: plain Tustin).
    observer_gain_l : float
        Observer gain l (1e3).
    lugre : LuGreParams
        sigma_0, sigma_1, J.
    min_force_N, max_force_N : float
        Command limits, N (1.2: [Costanzo]'s Task 1 contact force; 80: the WSG-50's maximum).
    min_friction_torque_Nm : float
        Floor on g (N m, 1e-6), guards ``sigma0 / g`` at a vanishing grip.
    observer_filter : ObserverFilter or None
        The observer's input low-pass (None: off).
    hold : PeakHold or None
        The reference's peak hold (None: off; the reference is the current sample's).
    """

    alpha_s: float = 1.1
    alpha_d_N_s_per_rad: float = 13.0
    cd_zero_rad_s: float = 5.3
    cd_pole_rad_s: float = 1.5
    cd_prewarp_rad_s: float | None = math.sqrt(5.3 * 1.5)
    observer_gain_l: float = 1e3
    lugre: LuGreParams = field(default_factory=LuGreParams)
    min_force_N: float = 1.2
    max_force_N: float = 80.0
    min_friction_torque_Nm: float = 1e-6
    observer_filter: ObserverFilter | None = None
    hold: PeakHold | None = None

    def __post_init__(self) -> None:
        as_positive("alpha_s", self.alpha_s)
        as_nonnegative("alpha_d_N_s_per_rad", self.alpha_d_N_s_per_rad)
        as_positive("cd_zero_rad_s", self.cd_zero_rad_s)
        as_positive("cd_pole_rad_s", self.cd_pole_rad_s)
        if self.cd_prewarp_rad_s is not None:
            as_positive("cd_prewarp_rad_s", self.cd_prewarp_rad_s)
        as_positive("observer_gain_l", self.observer_gain_l)
        as_nonnegative("min_force_N", self.min_force_N)
        as_in_range("max_force_N", self.max_force_N, self.min_force_N, math.inf)
        as_positive("min_friction_torque_Nm", self.min_friction_torque_Nm)
        for name, cls in (("observer_filter", ObserverFilter), ("hold", PeakHold)):
            stage = getattr(self, name)
            if stage is not None and not isinstance(stage, cls):
                raise TypeError(f"{name} must be a {cls.__name__} or None, got {stage!r}")


class SlipAvoidanceController(GripController):
    """``f_n = alpha_s f_nLS + alpha_d |C_d omega_hat|``, saturated.

    Parameters
    ----------
    min_grip_force : callable
        ``min_grip_force(f_t_N, tau_n_Nm) -> f_nLS`` in N ([Costanzo] Eq. 13).
    max_friction_torque : callable
        ``g(grip_force_N, f_t_N, tau_n_Nm) -> N m`` ([Costanzo] Eq. 8).
    config : SlipAvoidanceConfig

    Attributes
    ----------
    omega_hat : float
        Latest angular-velocity estimate, rad/s.
    static_force_N, dynamic_force_N : float
        The two terms of the latest command (before saturation).

    Examples
    --------
    Coulomb-only surface (mu = 0.5) and a static load: the observer sees no
    motion, so the command is ``1.1 * 2 / 0.5``.

    >>> ctrl = SlipAvoidanceController(lambda ft, tau: ft / 0.5, lambda f, ft, tau: 0.01 * f)
    >>> round(ctrl.step(2.0, 0.0, 1 / 650), 6)
    4.4
    """

    _STATE = (
        "observer.zeta_hat",
        "observer.omega_hat",
        "cd.x1",
        "cd.y",
        "reference_N",
        "torque_filtered_Nm",
        "static_filtered_N",
        "since_transient_s",
    )

    def __init__(
        self,
        min_grip_force: MinGripForce,
        max_friction_torque: MaxFrictionTorque,
        config: SlipAvoidanceConfig | None = None,
    ) -> None:
        self.config = SlipAvoidanceConfig() if config is None else config
        c = self.config
        self._f_ls = min_grip_force
        self._g = max_friction_torque
        self.observer = LuGreObserver(c.lugre, c.observer_gain_l, c.min_friction_torque_Nm)
        self.cd = LeadLag(c.cd_zero_rad_s, c.cd_pole_rad_s, c.cd_prewarp_rad_s)
        self._dt = math.nan
        self._decay = 0.0
        self._obs_a = 0.0
        self._static_a = 0.0
        self.reset()

    def reset(self, initial_force_N: float | None = None) -> None:
        """Observer and C_d at rest; the command starts at ``min_force_N``."""
        c = self.config
        f0 = c.min_force_N if initial_force_N is None else initial_force_N
        self._reset_common(min(max(f0, c.min_force_N), c.max_force_N))
        self.observer.reset()
        self.cd.reset()
        self.static_force_N = 0.0
        self.dynamic_force_N = 0.0
        self.reference_N = self.command_N
        self.torque_filtered_Nm = math.nan  # NaN: not primed (the first sample starts it)
        self.static_filtered_N = math.nan
        self.since_transient_s = 0.0  # time since the load last moved (the HoldGate)

    @property
    def omega_hat(self) -> float:
        return self.observer.omega_hat

    def step(
        self, f_t_N: float, tau_n_Nm: float, dt_s: float, grip_force_N: float | None = None
    ) -> float:
        """One control period; returns the grip-force command in N."""
        if dt_s != self._dt:
            self._set_dt(dt_s)
        f_n = self.command_N if grip_force_N is None else grip_force_N
        isfinite = math.isfinite
        if not (isfinite(f_t_N) and isfinite(tau_n_Nm) and isfinite(f_n)):
            return self._hold()
        f_ls = self._f_ls(f_t_N, tau_n_Nm)
        g = self._g(f_n, f_t_N, tau_n_Nm)
        if not (isfinite(f_ls) and isfinite(g)):
            return self._hold()
        y = tau_n_Nm
        if self._obs_a > 0.0:
            yf = self.torque_filtered_Nm
            y = y if yf != yf else self._obs_a * yf + (1.0 - self._obs_a) * y  # NaN: prime
            self.torque_filtered_Nm = y
        omega = self.observer.step(y, g, dt_s)
        v = self.cd.step(omega, dt_s)
        c = self.config
        fs = c.alpha_s * (f_ls if f_ls > 0.0 else 0.0)
        fd = c.alpha_d_N_s_per_rad * abs(v)
        r = fs + fd
        lo, hi = c.min_force_N, c.max_force_N
        if self._decay > 0.0:  # the PeakHold stage: rise at once, fall with its time constant
            held = self._held(r, fs, fd, f_t_N, tau_n_Nm, f_ls, dt_s)
            r = r if r > held else held
        r = hi if r > hi else (lo if r < lo else r)
        if self._decay <= 0.0:
            self.reference_N = r
        self.static_force_N = fs
        self.dynamic_force_N = fd
        self.command_N = r
        self.fault = False
        return r

    def _set_dt(self, dt_s: float) -> None:
        """The stages' ZOH poles at the period ``dt_s`` (0: a stage that is off)."""
        self._check_dt(dt_s)
        self._dt = dt_s
        hold, obs = self.config.hold, self.config.observer_filter
        self._decay = 0.0 if hold is None else math.exp(-dt_s / hold.release_time_constant_s)
        self._obs_a = 0.0 if obs is None else math.exp(-dt_s / obs.time_constant_s)
        t_s = 0.0 if hold is None else hold.static_filter_s
        self._static_a = math.exp(-dt_s / t_s) if t_s > 0.0 else 0.0

    def _held(self, r, fs, fd, f_t_N, tau_n_Nm, f_ls, dt_s) -> float:
        """The :class:`PeakHold` stage: the held reference (before the caller's maximum with
        the sum ``r = fs + fd``); updates :attr:`reference_N` (clipped to the limits)."""
        c = self.config
        hold = c.hold
        rh = r
        sigma = -1.0  # the static term's noise std, computed once if a setting needs it
        if self._static_a > 0.0:  # the held path sees the static term low-passed
            sf = self.static_filtered_N
            sf = fs if sf != sf else self._static_a * sf + (1.0 - self._static_a) * fs
            self.static_filtered_N = sf
            rh = sf + fd
            gate = hold.gate
            if gate is not None:  # ... except while the load moves beyond its noise
                sigma = self._static_noise(f_t_N, tau_n_Nm, f_ls)
                moving = abs(fs - sf) > gate.sigmas * sigma
                self.since_transient_s = 0.0 if moving else self.since_transient_s + dt_s
                if self.since_transient_s < gate.hold_s:
                    rh = r
        n_sig = hold.noise_sigmas
        low = rh
        if n_sig > 0.0:  # decay towards the load less the noise allowance
            if sigma < 0.0:
                sigma = self._static_noise(f_t_N, tau_n_Nm, f_ls)
            allowance = n_sig * sigma
            low = rh - allowance if rh - allowance > fd else fd
        held = self._decay * self.reference_N + (1.0 - self._decay) * low
        held = rh if rh > held else held
        lo, hi = c.min_force_N, c.max_force_N
        self.reference_N = hi if held > hi else (lo if held < lo else held)
        return held

    def _static_noise(self, f_t_N: float, tau_n_Nm: float, f_ls: float) -> float:
        """Noise std of the static term ``alpha_s f_nLS`` from the inputs' (0 if not finite)."""
        c = self.config
        s_f, s_t = c.hold.noise_std_f_t_N, c.hold.noise_std_tau_n_Nm
        t_abs = abs(tau_n_Nm)
        d_f = self._f_ls(f_t_N + s_f, t_abs) - f_ls if s_f > 0.0 else 0.0
        d_t = self._f_ls(f_t_N, t_abs + s_t) - f_ls if s_t > 0.0 else 0.0
        sigma = c.alpha_s * math.hypot(d_f, d_t)
        return sigma if math.isfinite(sigma) else 0.0

    def step_wrench(self, wrench_H, dt_s: float, grip_force_N: float | None = None) -> float:
        """:meth:`step` from a hand-frame wrench ``[fx, fy, fz, tx, ty, tz]``."""
        return self.step(math.hypot(wrench_H[1], wrench_H[2]), wrench_H[3], dt_s, grip_force_N)
