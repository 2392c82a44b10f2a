"""Limit surfaces fitted to measured slip points ([Bogaard] Sec. III-D, IV-A, App. A).

[Bogaard] identifies slip points ``(F_xy, |M_z|)`` at eight grip-force levels and
builds the LS two ways: one ellipse per grip-force bin (its Fig. 4, 9), and the
quadratic surface ``z = c0 + c1 x^2 + c2 y^2`` (Eq. 6) over tangential force ``x``
and grip force ``y`` giving the slip torque ``z``, fitted by linear regression
(App. A, Fig. 14: MAE 1.84 N mm, RMSE 2.35 N mm, mean abs. relative error
11.81 %, P90 22.49 %).  :func:`fit_errors` computes those four figures.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from scipy.optimize import nnls

from affordance._validation import as_finite, as_nonnegative, as_positive
from affordance.limit_surface.base import LimitSurface
from affordance.limit_surface.elliptic import EllipticLimitSurface

__all__ = [
    "FitErrors",
    "FittedEllipticLimitSurface",
    "FittedLimitSurface",
    "QuadraticSurface",
    "fit_ellipse",
    "fit_ellipses_by_normal_force",
    "fit_errors",
    "fit_quadratic_surface",
]


def _points(force_N, torque_Nm):
    f = as_nonnegative("force_N", force_N, ndim=1)
    t = np.abs(as_finite("torque_Nm", torque_Nm, ndim=1))
    if f.shape != t.shape:
        raise ValueError(
            f"force_N and torque_Nm must have the same length, got {f.size} and {t.size}"
        )
    return f, t


class FittedEllipticLimitSurface(EllipticLimitSurface):
    """An :class:`EllipticLimitSurface` fitted to slip points, with its fit record.

    Attributes: ``n_points``, ``rms_residual`` (of ``(F/a)^2 + (M/b)^2 - 1`` over the
    points) and ``normal_force_N`` (the bin's mean grip force, or ``None``).
    """

    def __init__(
        self,
        max_force_N: float,
        max_torque_Nm: float,
        *,
        n_points: int,
        rms_residual: float,
        normal_force_N: float | None = None,
    ) -> None:
        super().__init__(max_force_N, max_torque_Nm)
        self.n_points = int(n_points)
        self.rms_residual = float(rms_residual)
        self.normal_force_N = None if normal_force_N is None else float(normal_force_N)

    def __repr__(self) -> str:
        fn = "" if self.normal_force_N is None else f", normal_force_N={self.normal_force_N:.6g}"
        return (
            f"FittedEllipticLimitSurface(max_force_N={self.max_force_N:.6g}, "
            f"max_torque_Nm={self.max_torque_Nm:.6g}, n_points={self.n_points}{fn})"
        )


def fit_ellipse(force_N, torque_Nm, *, weights=None) -> FittedEllipticLimitSurface:
    """Origin-centred, axis-aligned ellipse through slip points ([Bogaard] Sec. III-D).

    Linear least squares in ``(F^2, M^2)``: minimize ``sum w (alpha F^2 + beta M^2 - 1)^2``
    over ``alpha, beta >= 0`` (non-negative least squares), then ``F_max = alpha^-1/2``,
    ``M_max = beta^-1/2``.  Raises if the points do not bound both axes.

    >>> th = np.linspace(0.1, 1.4, 9)
    >>> ls = fit_ellipse(5 * np.cos(th), 0.02 * np.sin(th))
    >>> round(ls.max_force_N, 9), round(ls.max_torque_Nm, 9)
    (5.0, 0.02)
    """
    f, t = _points(force_N, torque_Nm)
    if f.size < 2:
        raise ValueError(f"force_N must hold at least 2 slip points, got {f.size}")
    w = np.ones_like(f) if weights is None else as_nonnegative("weights", weights, ndim=1)
    if w.shape != f.shape:
        raise ValueError(f"weights must have the length of force_N ({f.size}), got {w.size}")
    # scale columns to O(1) so that the solver's tolerances are meaningful
    sf, st = max(float(np.max(f)), 1e-300), max(float(np.max(t)), 1e-300)
    sw = np.sqrt(w)
    design = np.column_stack([(f / sf) ** 2, (t / st) ** 2]) * sw[:, None]
    (alpha, beta), _ = nnls(design, sw)
    if not (alpha > 1e-12 and beta > 1e-12):
        raise ValueError(
            "force_N, torque_Nm: the slip points do not bound an ellipse with both axes "
            f"(fitted 1/a^2 = {alpha:.3g}, 1/b^2 = {beta:.3g} in scaled units)"
        )
    resid = alpha * (f / sf) ** 2 + beta * (t / st) ** 2 - 1.0
    return FittedEllipticLimitSurface(
        sf / np.sqrt(alpha),
        st / np.sqrt(beta),
        n_points=f.size,
        rms_residual=float(np.sqrt(np.mean(resid**2))),
    )


def fit_ellipses_by_normal_force(
    force_N, torque_Nm, normal_force_N, bins=8, *, min_points: int = 2
) -> list[FittedEllipticLimitSurface]:
    """One ellipse per grip-force bin ([Bogaard] Sec. III-D: eight F_z levels).

    ``bins`` is a number of equal-width bins over the range of ``normal_force_N`` or an
    increasing array of edges.  Bins with fewer than ``min_points`` points are skipped;
    each ellipse records its bin's mean grip force.  Sorted by grip force.
    """
    f, t = _points(force_N, torque_Nm)
    fn = as_positive("normal_force_N", normal_force_N, ndim=1)
    if fn.shape != f.shape:
        raise ValueError(
            f"normal_force_N must have the length of force_N ({f.size}), got {fn.size}"
        )
    if isinstance(bins, int | np.integer) and not isinstance(bins, bool):
        if bins < 1:
            raise ValueError(f"bins must be >= 1, got {bins}")
        edges = np.histogram_bin_edges(fn, bins=int(bins))
    else:
        edges = as_finite("bins", bins, ndim=1)
        if edges.size < 2 or np.any(np.diff(edges) <= 0):
            raise ValueError(f"bins must be an int or increasing edges, got {edges}")
    which = np.clip(np.searchsorted(edges, fn, side="right") - 1, 0, edges.size - 2)
    inside = (fn >= edges[0]) & (fn <= edges[-1])
    out = []
    for b in range(edges.size - 1):
        sel = inside & (which == b)
        if np.count_nonzero(sel) < max(int(min_points), 2):
            continue
        ls = fit_ellipse(f[sel], t[sel])
        ls.normal_force_N = float(np.mean(fn[sel]))
        out.append(ls)
    return out


class QuadraticSurface:
    """``z = c0 + c1 x^2 + c2 y^2`` by linear regression ([Bogaard] Eq. 6, App. A).

    ``x`` tangential force [N], ``y`` grip force [N], ``z`` slip torque [N m]
    (magnitude).  scikit-learn style: ``fit`` returns self; fitted ``coef_ = (c0, c1,
    c2)``, ``n_points_``, ``rms_residual_``.

    >>> x = np.array([0.0, 1.0, 2.0, 0.0, 1.0, 2.0])
    >>> y = np.array([2.0, 2.0, 2.0, 4.0, 4.0, 4.0])
    >>> q = QuadraticSurface().fit(x, y, 0.01 - 0.001 * x**2 + 0.0005 * y**2)
    >>> np.round(q.coef_, 9).tolist()
    [0.01, -0.001, 0.0005]
    >>> round(float(q.predict(1.5, 3.0)), 9)
    0.01225
    """

    def fit(self, force_N, normal_force_N, torque_Nm) -> QuadraticSurface:
        x, z = _points(force_N, torque_Nm)
        y = as_nonnegative("normal_force_N", normal_force_N, ndim=1)
        if y.shape != x.shape:
            raise ValueError(
                f"normal_force_N must have the length of force_N ({x.size}), got {y.size}"
            )
        design = np.column_stack([np.ones_like(x), x**2, y**2])
        if x.size < 3 or np.linalg.matrix_rank(design) < 3:
            raise ValueError(
                "force_N, normal_force_N: need at least 3 points with varied tangential and "
                f"grip forces to fit Eq. 6, got {x.size}"
            )
        coef, *_ = np.linalg.lstsq(design, z, rcond=None)
        self.coef_ = coef
        self.n_points_ = int(x.size)
        self.rms_residual_ = float(np.sqrt(np.mean((design @ coef - z) ** 2)))
        return self

    def _check(self) -> np.ndarray:
        if not hasattr(self, "coef_"):
            raise ValueError("QuadraticSurface is not fitted yet: call fit(...) first")
        return self.coef_

    def predict(self, force_N, normal_force_N):
        """The model's slip torque ``c0 + c1 x^2 + c2 y^2`` (unclipped) [N m]."""
        c0, c1, c2 = self._check()
        x = as_nonnegative("force_N", force_N)
        y = as_nonnegative("normal_force_N", normal_force_N)
        z = c0 + c1 * x**2 + c2 * y**2
        return z[()] if z.ndim == 0 else z

    def limit_surface(self, normal_force_N: float) -> FittedLimitSurface:
        """The LS slice at one grip force (:class:`FittedLimitSurface`)."""
        return FittedLimitSurface(self._check(), normal_force_N)


def fit_quadratic_surface(force_N, normal_force_N, torque_Nm) -> QuadraticSurface:
    """``QuadraticSurface().fit(force_N, normal_force_N, torque_Nm)`` ([Bogaard] Eq. 6)."""
    return QuadraticSurface().fit(force_N, normal_force_N, torque_Nm)


class FittedLimitSurface(LimitSurface):
    """The slice of [Bogaard]'s quadratic surface at grip force ``f_n``:
    ``M_max(F) = max(m0 + c1 F^2, 0)`` with ``m0 = c0 + c2 f_n^2``, ``c1 < 0`` (a
    downward parabola, so the region is convex).

    >>> ls = FittedLimitSurface((0.01, -0.001, 0.0005), 2.0)
    >>> round(ls.max_torque_Nm, 9), round(ls.max_force_N, 6)
    (0.012, 3.464102)
    >>> round(float(ls.load_ratio(1.0, 0.011)), 9)  # on the parabola
    1.0
    """

    def __init__(self, coef, normal_force_N: float) -> None:
        c = as_finite("coef", coef, ndim=1)
        if c.size != 3:
            raise ValueError(f"coef must be (c0, c1, c2), got {c.size} values")
        self.coef = c
        self.normal_force_N = float(as_nonnegative("normal_force_N", normal_force_N, ndim=0))
        self._m0 = float(c[0] + c[2] * self.normal_force_N**2)
        self._c1 = float(c[1])
        if not self._c1 < 0:
            raise ValueError(f"coef: c1 must be < 0 for a bounded limit surface, got {self._c1!r}")
        if not self._m0 > 0:
            raise ValueError(
                f"normal_force_N: the surface has no torque capacity at {self.normal_force_N!r} N "
                f"(c0 + c2 f_n^2 = {self._m0!r})"
            )
        self.max_torque_Nm = self._m0
        self.max_force_N = float(np.sqrt(-self._m0 / self._c1))

    def _torque_at_force(self, f):
        return np.maximum(self._m0 + self._c1 * f**2, 0.0)

    def _force_at_torque(self, t):
        return np.sqrt(np.maximum((self._m0 - t) / -self._c1, 0.0))

    def _load_ratio(self, f, t):
        # (F, M) / s on the parabola: m0 s^2 - M s + c1 F^2 = 0, positive root
        return (t + np.sqrt(t * t - 4.0 * self._m0 * self._c1 * f * f)) / (2.0 * self._m0)

    def _gradient(self, f, t):
        n_f, n_m = -2.0 * self._c1 * f, np.ones_like(t)
        dot = n_f * f + n_m * t
        return n_f / dot, n_m / dot


@dataclass(frozen=True)
class FitErrors:
    """Error figures of predicted vs measured values ([Bogaard] Fig. 9, 14).

    Relative errors are fractions (0.1181 is 11.81 %); ``p90_relative_error`` is the
    90th percentile (linear interpolation) of ``|pred - meas| / |meas|``.
    """

    n: int
    mae: float
    rmse: float
    mean_abs_relative_error: float
    p90_relative_error: float

    def to_dict(self) -> dict:
        return asdict(self)

    def to_pandas(self):
        import pandas as pd

        return pd.DataFrame([self.to_dict()])


def fit_errors(measured, predicted) -> FitErrors:
    """MAE, RMSE, mean abs. relative error and its P90 ([Bogaard] App. A).

    >>> e = fit_errors([1.0, 2.0, 4.0, 5.0], [1.5, 2.0, 3.0, 5.0])
    >>> e.mae, e.rmse, e.mean_abs_relative_error, round(e.p90_relative_error, 6)
    (0.375, 0.5590169943749475, 0.1875, 0.425)
    """
    m = as_finite("measured", measured, ndim=1)
    p = as_finite("predicted", predicted, ndim=1)
    if m.shape != p.shape or m.size == 0:
        raise ValueError(
            "measured and predicted must be non-empty and equal in length, "
            f"got {m.size} and {p.size}"
        )
    if np.any(m == 0):
        raise ValueError(
            "measured must be nonzero for relative errors, "
            f"got 0 at index {int(np.flatnonzero(m == 0)[0])}"
        )
    err = p - m
    rel = np.abs(err) / np.abs(m)
    return FitErrors(
        n=int(m.size),
        mae=float(np.mean(np.abs(err))),
        rmse=float(np.sqrt(np.mean(err**2))),
        mean_abs_relative_error=float(np.mean(rel)),
        p90_relative_error=float(np.percentile(rel, 90)),
    )
