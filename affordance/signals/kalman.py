"""Constant-velocity Kalman filter and Rauch-Tung-Striebel smoother for wrenches.

Model (per channel, state ``[value, rate]``, white-noise acceleration)::

    x_k = F x_{k-1} + w_k,   F = [[1, dt], [0, 1]],   Q = q [[dt^3/3, dt^2/2], [dt^2/2, dt]]
    z_k = H x_k + v_k,       H = [1, 0],              R = sigma^2

with ``sigma`` the sensor's noise std (ATI Mini45-like default: 0.03 N, 5e-4 N m)
and ``q = R dt (2 pi f_c)^4``.  In steady state the causal filter has a Butterworth
pair of poles at ``f_c`` (damping ``1/sqrt(2)``) plus a zero that lets it follow a ramp
without lag (gain ~1.2 at ``f_c``), and the RTS smoother is the Wiener smoother
``H(f) = 1 / (1 + (f / f_c)^4)`` (zero phase, 1/2 at ``f_c``).  White noise variance is
therefore reduced by ``(f_s / 2) / (0.833 f_c)`` by the smoother (``0.833 =
int_0^inf (1 + x^4)^-2 dx = 3 pi / (8 sqrt 2)``): 19.5x at ``f_c`` = 20 Hz and
``f_s`` = 650 Hz (5.3x for the causal filter).  ``cutoff_hz`` is the one tuning knob:
because ``Q`` and the initial covariance scale with ``R``, the estimated *mean* does
not depend on the noise level, which sets the reported std and, in
:mod:`affordance.signals.events`, the detection thresholds.

Why constant velocity: the slip signals of [Vina] Fig. 3 are ramps that end
in a peak.  A local-level (random-walk) model lags a ramp by ``rate / gain``;
a constant-velocity model tracks a ramp without bias, so only the corner at the
peak is rounded.  The RTS smoother (:meth:`WrenchKalman.smooth`) is non-causal
(zero lag), which is fine offline for dataset extraction; :meth:`WrenchKalman.filter`
is the causal forward pass for online use.

The numpy backend runs the (data-independent) covariance recursion once for a
unit noise level and the mean recursion for the six channels at once; it equals
``filterpy.kalman.KalmanFilter.batch_filter`` + ``rts_smoother`` (the
``backend="filterpy"`` path, kept as the reference) to ~1e-12.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import pandas as pd

from affordance._validation import as_finite, as_positive

__all__ = [
    "CHANNELS",
    "SAMPLE_RATE_HZ",
    "KalmanResult",
    "KalmanStream",
    "SensorNoise",
    "WrenchKalman",
    "check_time",
    "cv_model",
]

SAMPLE_RATE_HZ = 650.0
"""Wrist F/T sample rate of [Vina] Sec. V (Hz)."""
CHANNELS = ("fx", "fy", "fz", "tx", "ty", "tz")
"""Wrench column order: force (N) first, then torque (N m)."""


@dataclass(frozen=True)
class SensorNoise:
    """White measurement noise of a 6-axis F/T sensor (ATI Mini45-like defaults).

    >>> SensorNoise().channel_std()
    array([0.03  , 0.03  , 0.03  , 0.0005, 0.0005, 0.0005])
    """

    force_std_N: float = 0.03
    torque_std_Nm: float = 5e-4

    def __post_init__(self) -> None:
        as_positive("force_std_N", self.force_std_N)
        as_positive("torque_std_Nm", self.torque_std_Nm)

    def channel_std(self) -> np.ndarray:
        """Noise std per channel in :data:`CHANNELS` order."""
        f, tq = float(self.force_std_N), float(self.torque_std_Nm)
        return np.array([f, f, f, tq, tq, tq])

    def scaled(self, factor: float) -> SensorNoise:
        """The same sensor with ``factor`` times the noise std."""
        factor = float(as_positive("factor", factor))
        return SensorNoise(self.force_std_N * factor, self.torque_std_Nm * factor)


def check_time(t, n: int | None = None, name: str = "t") -> tuple[np.ndarray, float]:
    """Validate a uniformly sampled, increasing time vector; return ``(t, dt)``.

    >>> check_time(np.arange(4) / 650.0)[1] == 1 / 650.0
    True
    """
    t = as_finite(name, t, ndim=1)
    if n is not None and t.shape[0] != n:
        raise ValueError(f"{name} must have {n} samples to match the wrench, got {t.shape[0]}")
    if t.shape[0] < 2:
        raise ValueError(f"{name} must have at least 2 samples, got {t.shape[0]}")
    d = np.diff(t)
    dt = float(np.median(d))
    if dt <= 0 or np.any(np.abs(d - dt) > 1e-6 * dt + 1e-12):
        raise ValueError(
            f"{name} must be increasing and uniformly sampled (e.g. k/650 s), "
            f"got steps in [{d.min()!r}, {d.max()!r}] s"
        )
    return t, dt


def check_wrench(wrench, name: str = "wrench") -> np.ndarray:
    """Validate an ``(n, 6)`` wrench array ``[fx, fy, fz, tx, ty, tz]``."""
    w = as_finite(name, wrench, ndim=2)
    if w.shape[1] != 6:
        raise ValueError(f"{name} must have shape (n, 6) [fx, fy, fz, tx, ty, tz], got {w.shape}")
    return w


def cv_model(dt_s: float, cutoff_hz: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(F, Q, P0)`` of the constant-velocity model for a *unit* measurement variance.

    Multiply ``Q`` and ``P0`` by ``sigma^2`` for a channel with noise std ``sigma``.
    ``q = dt (2 pi f_c)^4`` (steady-state natural frequency ``f_c``), and the
    initial state ``[z_0, 0]`` has std ``(sigma, 10 * 2 pi f_c * sigma)``.

    >>> F, Q, P0 = cv_model(1 / 650, 20.0)
    >>> F.tolist()
    [[1.0, 0.0015384615384615385], [0.0, 1.0]]
    """
    dt = float(as_positive("dt_s", dt_s))
    omega = 2.0 * np.pi * float(as_positive("cutoff_hz", cutoff_hz))
    q = dt * omega**4
    F = np.array([[1.0, dt], [0.0, 1.0]])
    Q = q * np.array([[dt**3 / 3.0, dt**2 / 2.0], [dt**2 / 2.0, dt]])
    P0 = np.diag([1.0, (10.0 * omega) ** 2])
    return F, Q, P0


def _covariance_step(p, q, dt: float):
    """One unit-variance step of the constant-velocity filter's covariance (predict, then
    Joseph update with measurement variance 1); 2x2 symmetric matrices as ``(p00, p01, p11)``.

    Returns the gain ``(k0, k1)``, the predicted and the filtered covariance.
    """
    a, b, c = p
    q00, q01, q11 = q
    a_ = a + dt * (2.0 * b + dt * c) + q00
    b_ = b + dt * c + q01
    c_ = c + q11
    s = a_ + 1.0
    k0, k1 = a_ / s, b_ / s
    m = 1.0 - k0
    filtered = (m * m * a_ + k0 * k0, m * (b_ - k1 * a_) + k0 * k1,
                k1 * (k1 * a_ - 2.0 * b_) + c_ + k1 * k1)  # fmt: skip
    return (k0, k1), (a_, b_, c_), filtered


def _covariances(n: int, dt: float, cutoff_hz: float):
    """Unit-variance covariance recursion (predict -> Joseph update), as filterpy.

    Returns gains ``K`` (n, 2), filtered ``P`` (n, 3) and predicted ``Pp`` (n, 3),
    the 2x2 symmetric matrices stored as ``[p00, p01, p11]``.
    """
    _, Q, P0 = cv_model(dt, cutoff_hz)
    q00, q01, q11 = float(Q[0, 0]), float(Q[0, 1]), float(Q[1, 1])
    a, b, c = float(P0[0, 0]), float(P0[0, 1]), float(P0[1, 1])
    K = np.empty((n, 2))
    P = np.empty((n, 3))
    Pp = np.empty((n, 3))
    kl, pl, ppl = [], [], []
    p, q = (a, b, c), (q00, q01, q11)
    for _ in range(n):
        k, pp, p = _covariance_step(p, q, dt)
        kl.append(k)
        pl.append(p)
        ppl.append(pp)
    K[:] = kl
    P[:] = pl
    Pp[:] = ppl
    return K, P, Pp


@lru_cache(maxsize=32)
def _cached_covariances(n: int, dt: float, cutoff_hz: float):
    out = _covariances(n, dt, cutoff_hz)
    for a in out:
        a.setflags(write=False)
    return out


@dataclass(frozen=True)
class KalmanResult:
    """Filtered or smoothed wrench: ``value``/``rate``/``value_std`` are ``(n, 6)``."""

    t: np.ndarray
    value: np.ndarray
    rate: np.ndarray
    value_std: np.ndarray
    smoothed: bool

    def to_pandas(self) -> pd.DataFrame:
        """Columns ``t``, ``fx``..``tz``, ``fx_rate``.., ``fx_std``.."""
        cols: dict[str, np.ndarray] = {"t": self.t}
        for suffix, arr in (("", self.value), ("_rate", self.rate), ("_std", self.value_std)):
            for i, ch in enumerate(CHANNELS):
                cols[ch + suffix] = arr[:, i]
        return pd.DataFrame(cols)


class WrenchKalman:
    """Per-channel constant-velocity Kalman filter / RTS smoother for ``(n, 6)`` wrenches.

    Parameters
    ----------
    noise : SensorNoise
        Measurement noise std per channel (sets ``R``; ``Q`` and ``P0`` scale with it).
    cutoff_hz : float
        Steady-state bandwidth ``f_c`` (``q = R dt (2 pi f_c)^4``); default 20 Hz.
    backend : {"numpy", "filterpy"}
        ``"filterpy"`` runs ``filterpy.kalman.KalmanFilter`` per channel (reference, slow).

    Examples
    --------
    >>> t = np.arange(650) / 650.0
    >>> w = np.zeros((650, 6)); w[:, 1] = 2.0 * t          # a 2 N/s ramp in f_y
    >>> res = WrenchKalman().smooth(t, w)
    >>> err = np.abs(res.value[:, 1] - 2.0 * t)   # no lag on a ramp (the prior acts at t=0)
    >>> bool(err[100:].max() < 1e-9), bool(err.max() < 1e-3), round(float(res.rate[300, 1]), 6)
    (True, True, 2.0)
    """

    def __init__(
        self, noise: SensorNoise | None = None, cutoff_hz: float = 20.0, backend: str = "numpy"
    ) -> None:
        self.noise = SensorNoise() if noise is None else noise
        self.cutoff_hz = float(as_positive("cutoff_hz", cutoff_hz))
        if backend not in ("numpy", "filterpy"):
            raise ValueError(f"backend must be 'numpy' or 'filterpy', got {backend!r}")
        self.backend = backend

    # -- public -----------------------------------------------------------------------------
    def filter(self, t, wrench) -> KalmanResult:
        """Causal forward pass: estimate at ``t_k`` from samples up to ``k``."""
        return self._run(t, wrench, smooth=False)

    def smooth(self, t, wrench) -> KalmanResult:
        """RTS smoother: estimate at ``t_k`` from the whole record (zero lag, offline)."""
        return self._run(t, wrench, smooth=True)

    def stream(self, dt_s: float = 1 / SAMPLE_RATE_HZ) -> KalmanStream:
        """A causal sample-by-sample filter, equal to :meth:`filter` on the same samples."""
        return KalmanStream(self.noise, self.cutoff_hz, dt_s)

    def noise_gain(self, dt_s: float = 1 / SAMPLE_RATE_HZ, smooth: bool = True) -> float:
        """Steady-state ratio ``var(estimate) / var(measurement)`` for white noise.

        Computed as ``sum_j w_j^2`` of the estimator's weights (its response to a unit
        impulse in the middle of a long record); ``1 / noise_gain`` is the variance
        reduction on a constant signal.
        """
        return _noise_gain(float(dt_s), self.cutoff_hz, bool(smooth))

    # -- internals --------------------------------------------------------------------------
    def _run(self, t, wrench, *, smooth: bool) -> KalmanResult:
        w = check_wrench(wrench)
        t, dt = check_time(t, w.shape[0])
        std = self.noise.channel_std()
        if self.backend == "filterpy":
            x, P = _filterpy_pass(w, dt, self.cutoff_hz, std, smooth)
            value, rate, p00 = x[:, :, 0], x[:, :, 1], P
        else:
            value, rate, p00 = _numpy_pass(w, dt, self.cutoff_hz, smooth)
            p00 = p00[:, None] * std**2
        return KalmanResult(t, value, rate, np.sqrt(p00), smooth)


class KalmanStream:
    """Online form of :meth:`WrenchKalman.filter`: ``update(sample) -> (value, rate)``.

    >>> ks = WrenchKalman().stream()
    >>> for _ in range(3):
    ...     value, rate = ks.update([0.0, 1.0, 0.0, 0.0, 0.0, 0.0])
    >>> float(value[1]), float(rate[1])
    (1.0, 0.0)
    """

    def __init__(self, noise: SensorNoise, cutoff_hz: float, dt_s: float) -> None:
        self.dt = float(as_positive("dt_s", dt_s))
        _, Q, P0 = cv_model(self.dt, cutoff_hz)
        self._q = (float(Q[0, 0]), float(Q[0, 1]), float(Q[1, 1]))
        self._p0 = (float(P0[0, 0]), float(P0[0, 1]), float(P0[1, 1]))
        self.std = noise.channel_std()
        self.reset()

    def reset(self) -> None:
        self._p = self._p0
        self.value: np.ndarray | None = None
        self.rate = np.zeros(6)
        self.n = 0

    @property
    def value_std(self) -> np.ndarray:
        """Posterior std of the value per channel after the last update."""
        return np.sqrt(self._p[0]) * self.std

    def update(self, sample) -> tuple[np.ndarray, np.ndarray]:
        z = check_wrench(np.reshape(np.asarray(sample, dtype=float), (1, -1)), "sample")[0]
        if self.value is None:
            self.value = z.copy()
        dt = self.dt
        (k0, k1), _, self._p = _covariance_step(self._p, self._q, dt)
        vp = self.value + dt * self.rate
        e = z - vp
        self.value = vp + k0 * e
        self.rate = self.rate + k1 * e
        self.n += 1
        return self.value, self.rate


def _numpy_pass(z: np.ndarray, dt: float, cutoff_hz: float, smooth: bool):
    """Mean recursion for all channels; returns value, rate (n, 6) and unit p00 (n,)."""
    n = z.shape[0]
    K, P, Pp = _cached_covariances(n, dt, cutoff_hz)
    xv = np.empty_like(z)
    xr = np.empty_like(z)
    v = z[0].copy()
    r = np.zeros_like(v)
    # x_k = F x_{k-1} + K_k (z_k - H F x_{k-1}) with F x = [v + dt r, r]
    for k in range(n):
        vp = v + dt * r
        e = z[k] - vp
        v = vp + K[k, 0] * e
        r = r + K[k, 1] * e
        xv[k] = v
        xr[k] = r
    if not smooth:
        return xv, xr, P[:, 0]
    # RTS: G_k = P_k F^T Pp_{k+1}^{-1};  x^s_k = x_k + G_k (x^s_{k+1} - F x_k)
    a, b, c = P[:-1, 0], P[:-1, 1], P[:-1, 2]
    pa, pb, pc = Pp[1:, 0], Pp[1:, 1], Pp[1:, 2]
    det = pa * pc - pb * pb
    # P F^T = [[a + dt b, b], [b + dt c, c]]
    m00, m01, m10, m11 = a + dt * b, b, b + dt * c, c
    g00 = (m00 * pc - m01 * pb) / det
    g01 = (m01 * pa - m00 * pb) / det
    g10 = (m10 * pc - m11 * pb) / det
    g11 = (m11 * pa - m10 * pb) / det
    # x^s_k = (x_k - G_k F x_k) + G_k x^s_{k+1}: precompute the data-only part
    fv = xv[:-1] + dt * xr[:-1]
    bv = xv[:-1] - (g00[:, None] * fv + g01[:, None] * xr[:-1])
    br = xr[:-1] - (g10[:, None] * fv + g11[:, None] * xr[:-1])
    sv = np.empty_like(z)
    sr = np.empty_like(z)
    v, r = xv[-1].copy(), xr[-1].copy()
    sv[-1], sr[-1] = v, r
    for k in range(n - 2, -1, -1):
        v, r = bv[k] + g00[k] * v + g01[k] * r, br[k] + g10[k] * v + g11[k] * r
        sv[k] = v
        sr[k] = r
    # P^s_k = P_k + G_k (P^s_{k+1} - Pp_{k+1}) G_k^T, only p00 is reported
    ps = np.empty(n)
    s00, s01, s11 = P[-1]
    ps[-1] = s00
    for k in range(n - 2, -1, -1):
        d00, d01, d11 = s00 - pa[k], s01 - pb[k], s11 - pc[k]
        h00, h01, h10, h11 = g00[k], g01[k], g10[k], g11[k]
        t00 = h00 * d00 + h01 * d01
        t01 = h00 * d01 + h01 * d11
        t10 = h10 * d00 + h11 * d01
        t11 = h10 * d01 + h11 * d11
        s00 = a[k] + t00 * h00 + t01 * h01
        s01 = b[k] + t00 * h10 + t01 * h11
        s11 = c[k] + t10 * h10 + t11 * h11
        ps[k] = s00
    return sv, sr, ps


def _filterpy_pass(z: np.ndarray, dt: float, cutoff_hz: float, std: np.ndarray, smooth: bool):
    """Reference: one ``filterpy.kalman.KalmanFilter`` per channel."""
    from filterpy.kalman import KalmanFilter

    F, Q, P0 = cv_model(dt, cutoff_hz)
    n, m = z.shape
    x_out = np.empty((n, m, 2))
    p_out = np.empty((n, m))
    for j in range(m):
        r = float(std[j]) ** 2
        kf = KalmanFilter(dim_x=2, dim_z=1)
        kf.x = np.array([[z[0, j]], [0.0]])
        kf.P = P0 * r
        kf.F = F.copy()
        kf.H = np.array([[1.0, 0.0]])
        kf.R = np.array([[r]])
        kf.Q = Q * r
        mu, cov, _, _ = kf.batch_filter(z[:, j : j + 1, None])
        if smooth:
            mu, cov, _, _ = kf.rts_smoother(mu, cov)
        x_out[:, j, :] = mu[:, :, 0]
        p_out[:, j] = cov[:, 0, 0]
    return x_out, p_out


@lru_cache(maxsize=32)
def _noise_gain(dt: float, cutoff_hz: float, smooth: bool) -> float:
    half = int(np.ceil(40.0 / (cutoff_hz * dt))) + 200  # >> settling time of the gains
    n = 2 * half + 1
    z = np.zeros((n, 1))
    z[half, 0] = 1.0
    value, _, _ = _numpy_pass(z, dt, cutoff_hz, smooth)
    return float(np.sum(value[:, 0] ** 2))
