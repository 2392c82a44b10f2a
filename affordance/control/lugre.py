"""Rotational LuGre friction model and its velocity observer ([Costanzo] Sec. II-B).

Model ([Costanzo] Eqs. 6-9), ``zeta`` the bristle state (rad), ``omega`` the
object's angular velocity about the grasp axis (rad/s)::

    zeta'  = omega - sigma0 / g * zeta * |omega|                  (6)
    omega' = (-sigma0 zeta - sigma1 omega + u) / J                (7)
    y      = sigma0 zeta + sigma1 omega                           (9)

with ``g = g(f_n, c) = |tau_nLS| + |c f_tLS|`` the largest static friction
torque (Eq. 8, injected by the caller).  Observer (Eqs. 10-11)::

    zeta_hat'  = omega_hat - sigma0 / g * zeta_hat * |omega_hat|
    omega_hat' = (1 + l) / J * (-sigma0 zeta_hat - sigma1 omega_hat + y)

``y`` in practice
    [Costanzo] measures the torsional moment with tactile sensors; here ``y`` is
    the measured friction torque about the grasp axis, ``tau_n = t_x`` of the
    wrist F/T wrench in the hand frame (gravity and inertia of the hand
    compensated by the station).  The moment about an axis does not change
    along that axis, so ``t_x`` equals the torque at the grasp centre when the
    hand-frame origin lies on the grasp axis.  In stick ``y`` equals the load.

Discretization (why not explicit Euler)
    Both Eq. 7 (with ``a = 1/J``) and Eq. 11 (with ``a = (1+l)/J``) are
    ``x' = A x + b d`` with ``A = [[-beta, 1], [-a sigma0, -a sigma1]]``,
    ``beta = sigma0 |omega| / g`` and drive ``d = u`` or ``y``.  With [Costanzo]'s
    values the observer's poles are about -675 and -5.9e4 1/s, so at
    ``dt = 1/650`` explicit Euler's ``1 + lambda dt`` is about -90: unstable.
    Here ``beta`` is frozen at the start of each step and the resulting linear
    system is solved exactly under zero-order hold (an exponential integrator):
    ``x_{k+1} = x_eq + expm(A dt) (x_k - x_eq)`` with the closed-form
    equilibrium ``zeta_eq = d / (sigma0 + sigma1 beta)``, ``omega_eq = beta
    zeta_eq``.  ``trace A < 0`` and ``det A = a (sigma0 + sigma1 beta) > 0`` for
    every ``beta >= 0``, so ``A`` is Hurwitz and ``expm(A dt)`` has spectral
    radius < 1 for every ``dt``: unconditionally stable for the linear part.
    The fixed point of the step is the continuous equilibrium, so a constant
    sliding velocity is reproduced without bias.  The 2x2 exponential is in
    closed form (no numpy in the step).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from affordance._validation import as_nonnegative, as_positive

__all__ = [
    "LuGreObserver",
    "LuGreParams",
    "LuGrePlant",
    "expm2",
    "lugre_step",
]


@dataclass(frozen=True)
class LuGreParams:
    """Rotational LuGre parameters ([Costanzo] Sec. IV).

    Attributes
    ----------
    sigma0_Nm_per_rad : float
        Asperity (bristle) stiffness sigma_0, N m/rad ([Costanzo]: 40).
    sigma1_Nms_per_rad : float
        Viscous coefficient sigma_1, N m s/rad ([Costanzo]: 0.06).
    inertia_kgm2 : float
        Inertia J about the centre of rotation, kg m^2 ([Costanzo]: 1e-3).
    """

    sigma0_Nm_per_rad: float = 40.0
    sigma1_Nms_per_rad: float = 0.06
    inertia_kgm2: float = 1e-3

    def __post_init__(self) -> None:
        as_positive("sigma0_Nm_per_rad", self.sigma0_Nm_per_rad)
        as_positive("sigma1_Nms_per_rad", self.sigma1_Nms_per_rad)
        as_positive("inertia_kgm2", self.inertia_kgm2)


def expm2(
    a11: float, a12: float, a21: float, a22: float, t: float
) -> tuple[float, float, float, float]:
    """Closed-form ``expm(A t)`` of a real 2x2 matrix, row-major.

    ``expm(A t) = e^{s t} [C I + S (A - s I)]`` with ``s = tr(A)/2``,
    ``q^2 = s^2 - det A`` and ``C = cosh(q t)``, ``S = sinh(q t)/q`` (their
    trigonometric forms when ``q^2 < 0``, a series when ``q t`` ~ 0).  The
    real case is evaluated as ``(e^{(s+q)t} +- e^{(s-q)t})/2`` so stiff
    matrices do not overflow.

    >>> [round(v, 12) for v in expm2(0.0, 1.0, -1.0, 0.0, math.pi / 2)]  # rotation
    [0.0, 1.0, -1.0, 0.0]
    """
    s = 0.5 * (a11 + a22)
    det = a11 * a22 - a12 * a21
    disc = s * s - det
    x = disc * t * t
    if x > 1e-8:
        q = math.sqrt(disc)
        e1 = math.exp((s + q) * t)
        e2 = math.exp((s - q) * t)
        c = 0.5 * (e1 + e2)
        sh = 0.5 * (e1 - e2) / q
    elif x < -1e-8:
        w = math.sqrt(-disc)
        es = math.exp(s * t)
        c = es * math.cos(w * t)
        sh = es * math.sin(w * t) / w
    else:
        es = math.exp(s * t)
        c = es * (1.0 + 0.5 * x)
        sh = es * t * (1.0 + x / 6.0)
    return c + sh * (a11 - s), sh * a12, sh * a21, c + sh * (a22 - s)


def lugre_step(
    zeta: float,
    omega: float,
    drive: float,
    g_Nm: float,
    gain: float,
    sigma0: float,
    sigma1: float,
    dt_s: float,
) -> tuple[float, float]:
    """One exponential-integrator step of ``zeta' = omega - beta zeta``,
    ``omega' = gain (-sigma0 zeta - sigma1 omega + drive)``.

    ``beta = sigma0 |omega| / g`` is frozen over the step; the frozen linear
    system is solved exactly (see the module docstring).  ``gain = 1/J`` gives
    the plant (Eq. 7, ``drive = u``), ``gain = (1+l)/J`` the observer (Eq. 11,
    ``drive = y``).

    >>> z, w = 0.0, 0.0
    >>> for _ in range(1000):  # 1 s of the plant (gain 1/J) at 1 ms
    ...     z, w = lugre_step(z, w, 0.01, 0.02, 1e3, 40.0, 0.06, 1e-3)
    >>> round(z * 40.0, 9), abs(w) < 1e-9  # stick: y = sigma0 zeta = u
    (0.01, True)
    """
    beta = sigma0 * abs(omega) / g_Nm
    k = sigma0 + sigma1 * beta
    zeta_eq = drive / k
    omega_eq = beta * zeta_eq
    p11, p12, p21, p22 = expm2(-beta, 1.0, -gain * sigma0, -gain * sigma1, dt_s)
    dz = zeta - zeta_eq
    dw = omega - omega_eq
    return zeta_eq + p11 * dz + p12 * dw, omega_eq + p21 * dz + p22 * dw


class LuGreObserver:
    """Nonlinear angular-velocity observer, [Costanzo] Eqs. 10-11.

    Parameters
    ----------
    params : LuGreParams
        sigma_0, sigma_1, J.
    gain_l : float
        Observer gain ``l`` > 0 ([Costanzo]: 1e3).  Eq. 11's claim: ``omega_hat``
        converges to ``omega`` for any positive ``l``.
    min_friction_torque_Nm : float
        Floor on ``g`` (a zero grip force would give ``sigma0/g = inf``).

    Notes
    -----
    ``step(y, g, dt)`` takes the measured friction torque ``y`` (N m, the
    wrench's ``t_x``) and ``g`` (N m, Eq. 8) and returns ``omega_hat`` (rad/s).

    >>> obs = LuGreObserver()
    >>> for _ in range(650):
    ...     w = obs.step(0.01, 0.02, 1 / 650)
    >>> abs(w) < 1e-9, round(obs.zeta_hat * 40, 9)  # stick, y = 0.01 N m: no motion
    (True, 0.01)
    """

    __slots__ = ("_a", "_floor", "_s0", "_s1", "gain_l", "omega_hat", "params", "zeta_hat")

    def __init__(
        self,
        params: LuGreParams | None = None,
        gain_l: float = 1e3,
        min_friction_torque_Nm: float = 1e-6,
    ) -> None:
        self.params = LuGreParams() if params is None else params
        self.gain_l = float(as_positive("gain_l", gain_l))
        self._floor = float(as_positive("min_friction_torque_Nm", min_friction_torque_Nm))
        self._s0 = self.params.sigma0_Nm_per_rad
        self._s1 = self.params.sigma1_Nms_per_rad
        self._a = (1.0 + self.gain_l) / self.params.inertia_kgm2
        self.reset()

    def reset(self, zeta_hat: float = 0.0, omega_hat: float = 0.0) -> None:
        self.zeta_hat = float(zeta_hat)
        self.omega_hat = float(omega_hat)

    @property
    def y_hat(self) -> float:
        """Estimated output ``sigma0 zeta_hat + sigma1 omega_hat`` (N m)."""
        return self._s0 * self.zeta_hat + self._s1 * self.omega_hat

    def step(self, y_Nm: float, g_Nm: float, dt_s: float) -> float:
        g = g_Nm if g_Nm > self._floor else self._floor
        self.zeta_hat, self.omega_hat = lugre_step(
            self.zeta_hat, self.omega_hat, y_Nm, g, self._a, self._s0, self._s1, dt_s
        )
        return self.omega_hat


class LuGrePlant:
    """The true rotational LuGre object (Eqs. 6-7) for simulations and tests.

    ``step(u, g, dt, substeps)`` integrates with ``substeps`` exponential
    sub-steps (the frozen-``beta`` error vanishes as the sub-step shrinks) and
    returns ``y = sigma0 zeta + sigma1 omega``; ``theta`` accumulates the
    rotation (rad).

    >>> plant = LuGrePlant()
    >>> for _ in range(650):
    ...     y = plant.step(0.03, 0.02, 1 / 650, substeps=20)  # load above g: slides
    >>> round(plant.omega, 3)  # steady sliding (u - g) / sigma1
    0.167
    """

    __slots__ = ("omega", "params", "theta", "zeta")

    def __init__(self, params: LuGreParams | None = None) -> None:
        self.params = LuGreParams() if params is None else params
        self.reset()

    def reset(self) -> None:
        self.zeta = 0.0
        self.omega = 0.0
        self.theta = 0.0

    @property
    def y(self) -> float:
        p = self.params
        return p.sigma0_Nm_per_rad * self.zeta + p.sigma1_Nms_per_rad * self.omega

    def step(self, u_Nm: float, g_Nm: float, dt_s: float, substeps: int = 1) -> float:
        p = self.params
        h = float(as_positive("dt_s", dt_s)) / int(as_positive("substeps", substeps))
        g = float(as_nonnegative("g_Nm", g_Nm)) + 1e-12
        gain = 1.0 / p.inertia_kgm2
        for _ in range(int(substeps)):
            w0 = self.omega
            self.zeta, self.omega = lugre_step(
                self.zeta, w0, u_Nm, g, gain, p.sigma0_Nm_per_rad, p.sigma1_Nms_per_rad, h
            )
            self.theta += 0.5 * (w0 + self.omega) * h
        return self.y
