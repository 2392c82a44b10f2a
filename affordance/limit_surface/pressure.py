"""Axisymmetric contact pressures and the exact friction wrench of a rotating patch.

A disk patch of radius ``a`` carries the pressure ``p(r)``, with total normal
force ``f_n``.  Pure rotation about a centre of rotation (CoR) at distance ``c``
from the patch centre makes every point slide perpendicular to the vector from
the CoR to it; Coulomb friction ``mu p`` then gives the net friction wrench
([Costanzo] Sec. II-A, its refs. [12], [13])

    f_t(c)   = mu * integral p(r) (c - x) / rho dA,
    tau_n(c) = mu * integral p(r) (r^2 - c x) / rho dA,        rho = |(x - c, y)|,

the torque being taken about the patch centre.  In polar coordinates the angle
integral is a complete elliptic integral: with ``G(c, r) = integral_0^2pi rho dtheta
= 4 (c + r) E(m)``, ``m = 4 c r / (c + r)^2``,

    f_t   = mu * integral_0^a p(r) r dG/dc dr,
    tau_n = mu * integral_0^a p(r) r (G - c dG/dc) dr,
    dG/dc = 4 E - 8 r (r - c) D / (c + r)^2,   G - c dG/dc = 4 r E + 8 c r (r - c) D / (c + r)^2,

``D = (K - E) / m``.  The remaining radial integral is done by tanh-sinh
quadrature split at ``r = c`` (where ``K`` has its log singularity), which is
accurate to ~1e-11 of ``mu f_n`` for uniform and Hertzian pressures.

Everything here is normalized: ``a = 1`` and ``mu f_n = 1``; shapes are given
as ``s(rho)`` for ``rho = r / a`` in [0, 1], at any scale.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy.special import ellipe, ellipkm1

__all__ = ["PressureShape", "normalized_wrench", "pressure_shape"]

ShapeFn = Callable[[np.ndarray], np.ndarray]


def _tanh_sinh(h: float = 1.0 / 6.0, t_max: float = 3.2):
    """Tanh-sinh nodes on [-1, 1] with exact complements ``1 + x`` and ``1 - x``."""
    t = np.arange(-t_max, t_max + 0.5 * h, h)
    s = 0.5 * np.pi * np.sinh(t)
    x = np.tanh(s)
    w = h * 0.5 * np.pi * np.cosh(t) / np.cosh(s) ** 2
    e = np.exp(-2.0 * np.abs(s))
    near = 2.0 * e / (1.0 + e)  # 1 - |x|, without cancellation
    one_plus = np.where(s < 0, near, 1.0 + x)
    one_minus = np.where(s > 0, near, 1.0 - x)
    return w, one_plus, one_minus


_W, _OP, _OM = _tanh_sinh()
# (k, kappa): 2/3 and 3/8 for a uniform disk, 3 pi / 16 ([Bogaard] Eq. 4) and 16 / (15 pi) Hertz
_EXACT = {
    "uniform": (2.0 / 3.0, 3.0 / 8.0),
    "hertz": (3.0 * math.pi / 16.0, 16.0 / (15.0 * math.pi)),
}
_CHUNK = 2048


def _uniform(rho: np.ndarray, one_minus: np.ndarray) -> np.ndarray:
    return np.ones_like(rho)


def _hertz(rho: np.ndarray, one_minus: np.ndarray) -> np.ndarray:
    return np.sqrt(np.maximum(one_minus * (1.0 + rho), 0.0))


@dataclass(frozen=True)
class PressureShape:
    """A normalized axisymmetric pressure shape and its moments.

    ``fn(rho, one_minus_rho)`` returns the (unnormalized) pressure at
    ``rho = r / a``.  ``torque_coefficient`` is ``k`` in
    ``tau_max = k mu f_n a`` (the c = 0 torque), ``tail_coefficient`` is
    ``kappa`` in ``tau~(c~) ~ kappa / c~`` for ``c~ -> inf``
    (``kappa = <y^2> / (k a^2)``).

    >>> u = pressure_shape("uniform")
    >>> u.torque_coefficient == 2 / 3, u.tail_coefficient
    (True, 0.375)
    >>> h = pressure_shape("hertz")
    >>> bool(abs(h.torque_coefficient - 3 * math.pi / 16) < 1e-10)
    True
    """

    name: str
    fn: Callable[[np.ndarray, np.ndarray], np.ndarray] = field(repr=False, compare=False)
    key: object = field(repr=False, default=None)
    norm: float = field(init=False, repr=False)
    torque_coefficient: float = field(init=False)
    tail_coefficient: float = field(init=False)

    def __post_init__(self) -> None:
        rho = 0.5 * _OP
        s = self.evaluate(rho, 0.5 * _OM)
        w = 0.5 * _W
        m1, m2, m3 = (float(np.sum(w * s * rho**k)) for k in (1, 2, 3))
        if not m1 > 0.0:
            raise ValueError(f"pressure must be positive somewhere on the patch, got {self.name}")
        k, kappa = _EXACT.get(self.key, (m2 / m1, 0.5 * m3 / m2))  # closed forms if known
        object.__setattr__(self, "norm", 2.0 * math.pi * m1)
        object.__setattr__(self, "torque_coefficient", k)
        object.__setattr__(self, "tail_coefficient", kappa)

    def evaluate(self, rho: np.ndarray, one_minus_rho: np.ndarray) -> np.ndarray:
        """The shape at ``rho`` (validated: finite, >= 0, right shape)."""
        out = np.asarray(self.fn(rho, one_minus_rho), dtype=float)
        out = np.broadcast_to(out, rho.shape)
        if not np.all(np.isfinite(out)) or np.any(out < 0):
            raise ValueError(
                f"pressure must return finite values >= 0 on [0, 1], got {self.name} "
                f"returning {out[~np.isfinite(out) | (out < 0)].ravel()[:3]}"
            )
        return out


def pressure_shape(pressure: str | ShapeFn | PressureShape) -> PressureShape:
    """The :class:`PressureShape` for ``"uniform"``, ``"hertz"`` or a callable ``s(rho)``.

    >>> pressure_shape("hertz").name
    'hertz'
    >>> pressure_shape("parabolic")
    Traceback (most recent call last):
    ...
    ValueError: pressure must be 'uniform', 'hertz' or a callable s(rho), got 'parabolic'
    """
    if isinstance(pressure, PressureShape):
        return pressure
    if isinstance(pressure, str):
        key = pressure.strip().lower()
        if key == "uniform":
            return _builtin("uniform")
        if key in ("hertz", "hertzian"):
            return _builtin("hertz")
        raise ValueError(
            f"pressure must be 'uniform', 'hertz' or a callable s(rho), got {pressure!r}"
        )
    if callable(pressure):
        name = getattr(pressure, "__name__", type(pressure).__name__)
        return PressureShape(name, lambda rho, _om: pressure(rho), key=pressure)
    raise ValueError(f"pressure must be 'uniform', 'hertz' or a callable s(rho), got {pressure!r}")


_BUILTIN: dict[str, PressureShape] = {}


def _builtin(name: str) -> PressureShape:
    if name not in _BUILTIN:
        _BUILTIN[name] = PressureShape(name, _uniform if name == "uniform" else _hertz, key=name)
    return _BUILTIN[name]


def _ellip_terms(c, r, dist):
    """``dG/dc`` and ``G - c dG/dc`` per unit ring (see module docstring); ``dist = |c - r|``."""
    s = c + r
    s = np.where(s > 0, s, 1.0)
    m1 = np.maximum((dist / s) ** 2, 1e-300)  # 1 - m, exact near r = c
    m = np.where(m1 < 0.5, 1.0 - m1, 4.0 * c * r / s**2)
    e = ellipe(m)
    big = m > 1e-2
    mb = np.where(big, m, 1.0)
    d_big = (ellipkm1(np.where(big, m1, 0.5)) - ellipe(mb)) / mb
    # series of D = (K - E) / m for small m: pi/2 sum a_n^2 2n/(2n-1) m^(n-1)
    ms = np.where(big, 0.0, m)
    acc = np.zeros_like(ms)
    a = 1.0
    power = np.ones_like(ms)
    for n in range(1, 9):
        a *= (2 * n - 1) / (2 * n)
        acc += a * a * 2 * n / (2 * n - 1) * power
        power = power * ms
    d = np.where(big, d_big, 0.5 * np.pi * acc)
    cross = 8.0 * r * (r - c) * d / s**2
    return 4.0 * e - cross, 4.0 * r * e + c * cross


def _wrench_chunk(shape: PressureShape, c: np.ndarray):
    c = c[:, None]
    ft = np.zeros(c.shape[0])
    tn = np.zeros(c.shape[0])
    # [0, min(c, 1)]: the CoR side of the split (or the whole patch when c >= 1)
    hi = np.minimum(c, 1.0)
    r = hi * 0.5 * _OP
    d_hi = hi * 0.5 * _OM
    dist = np.where(c < 1.0, d_hi, (c - 1.0) + d_hi)
    w = hi * 0.5 * _W
    dg, hg = _ellip_terms(c, r, dist)
    p = shape.evaluate(r, (1.0 - hi) + d_hi)
    ft += np.sum(w * p * r * dg, axis=1)
    tn += np.sum(w * p * r * hg, axis=1)
    # [c, 1] when the CoR lies inside the patch
    length = np.maximum(1.0 - c, 0.0)
    d_lo = length * 0.5 * _OP
    r = c + d_lo
    w = length * 0.5 * _W
    dg, hg = _ellip_terms(c, r, d_lo)
    p = shape.evaluate(np.minimum(r, 1.0), length * 0.5 * _OM)
    ft += np.sum(w * p * r * dg, axis=1)
    tn += np.sum(w * p * r * hg, axis=1)
    return ft / shape.norm, tn / shape.norm


def normalized_wrench(shape: PressureShape, c_tilde) -> tuple[np.ndarray, np.ndarray]:
    """Exact ``(f_t / (mu f_n), tau_n / (mu f_n a))`` for a CoR at ``c~ = c / a`` (>= 0).

    [Costanzo] Sec. II-A; closed forms at the ends: ``f_t(0) = 0``,
    ``tau_n(0) = k`` (2/3 uniform, 3 pi / 16 Hertz), ``f_t(inf) = 1``,
    ``tau_n(inf) = 0``.

    >>> f, t = normalized_wrench(pressure_shape("uniform"), [0.0, 1e6])
    >>> np.round(f, 6).tolist(), np.round(t, 6).tolist()
    ([0.0, 1.0], [0.666667, 0.0])
    """
    c = np.asarray(c_tilde, dtype=float)
    flat = c.ravel()
    ft = np.empty_like(flat)
    tn = np.empty_like(flat)
    for start in range(0, flat.size, _CHUNK):
        sl = slice(start, start + _CHUNK)
        ft[sl], tn[sl] = _wrench_chunk(shape, flat[sl])
    # both are integrals of non-negative integrands: clip the quadrature's rounding (numpy
    # 2.4 returns f_t(0) = -7e-17, which the load validators rightly reject as negative)
    np.maximum(ft, 0.0, out=ft)
    np.maximum(tn, 0.0, out=tn)
    return ft.reshape(c.shape), tn.reshape(c.shape)
