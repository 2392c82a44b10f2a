"""Calibration of GP bands and the procedure-consistency test ([Vina] Figs. 10-12).

Pure functions on arrays (``coverage``, ``calibration_report``) and one test
on a fitted model (``consistency_test``). [Vina] Fig. 12 shows test points
collected with one action (pushing) sitting clearly off a GP trained with
another (rotating): "the action is not proceeding according to the model".
:func:`consistency_test` turns that observation into a hypothesis test.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np
from scipy import stats
from scipy.linalg import solve_triangular

from affordance._validation import as_finite, as_in_range, as_nonnegative
from affordance.gp.kernel import cholesky_with_jitter

__all__ = [
    "CalibrationReport",
    "ConsistencyResult",
    "calibration_report",
    "consistency_test",
    "coverage",
]


def _triple(y_true, mean, std):
    y = as_finite("y_true", y_true).reshape(-1)
    m = as_finite("mean", mean).reshape(-1)
    s = as_nonnegative("std", std).reshape(-1)
    if not (y.shape == m.shape == s.shape):
        raise ValueError(
            f"y_true, mean and std must have the same length, got {y.size}, {m.size}, {s.size}"
        )
    if y.size == 0:
        raise ValueError("y_true must contain at least 1 value, got an empty array")
    return y, m, s


def coverage(y_true, mean, std, k: float = 2.0, side: str = "lower") -> float:
    """Fraction of ``y_true`` inside the ``k``-sigma band.

    ``side="lower"``: ``y >= mean - k std`` (the stability boundary of [Vina]
    Fig. 10; a calibrated Gaussian gives ``Phi(k)``, 0.977 for k = 2);
    ``"upper"``: ``y <= mean + k std``; ``"two_sided"``: ``|y - mean| <= k std``
    (``2 Phi(k) - 1``, 0.954 for k = 2).

    >>> coverage([0.0, 1.0, -3.0], [0.0, 0.0, 0.0], [1.0, 1.0, 1.0])
    0.6666666666666666
    """
    y, m, s = _triple(y_true, mean, std)
    k = float(as_nonnegative("k", k))
    if side == "lower":
        inside = y >= m - k * s
    elif side == "upper":
        inside = y <= m + k * s
    elif side == "two_sided":
        inside = np.abs(y - m) <= k * s
    else:
        raise ValueError(f"side must be 'lower', 'upper' or 'two_sided', got {side!r}")
    return float(inside.mean())


@dataclass(frozen=True)
class CalibrationReport:
    """How well a ``mean +- k std`` band describes held-out values."""

    n: int
    k: float
    coverage_lower: float
    expected_lower: float
    coverage_two_sided: float
    expected_two_sided: float
    mean_band_width: float  # 2 k mean(std), target units
    relative_band_width: float  # mean_band_width / range of y_true (inf for a constant signal)
    rmse: float
    mae: float
    mean_z: float  # mean standardized residual (bias; ~0 when calibrated)
    std_z: float  # spread of standardized residuals (~1 when calibrated)
    nlpd: float  # mean negative log predictive density, nats

    def to_pandas(self):
        import pandas as pd

        return pd.DataFrame([asdict(self)])


def calibration_report(y_true, mean, std, k: float = 2.0) -> CalibrationReport:
    """Coverage (lower and two-sided, observed vs Gaussian), band width, errors, NLPD.

    ``std`` must be the *observation* std when ``y_true`` are measurements.

    >>> r = calibration_report([0.0, 1.0, 2.0], [0.0, 1.0, 2.0], [0.5, 0.5, 0.5])
    >>> (r.coverage_two_sided, r.relative_band_width)
    (1.0, 1.0)
    """
    y, m, s = _triple(y_true, mean, std)
    k = float(as_nonnegative("k", k))
    if (s <= 0).any():
        raise ValueError("std must be > 0 for a calibration report (standardized residuals)")
    z = (y - m) / s
    width = 2.0 * k * float(s.mean())
    span = float(np.ptp(y))
    return CalibrationReport(
        n=int(y.size),
        k=k,
        coverage_lower=coverage(y, m, s, k, "lower"),
        expected_lower=float(stats.norm.cdf(k)),
        coverage_two_sided=coverage(y, m, s, k, "two_sided"),
        expected_two_sided=float(2.0 * stats.norm.cdf(k) - 1.0),
        mean_band_width=width,
        relative_band_width=width / span if span > 0 else float("inf"),
        rmse=float(np.sqrt(np.mean((y - m) ** 2))),
        mae=float(np.mean(np.abs(y - m))),
        mean_z=float(z.mean()),
        std_z=float(z.std()),
        nlpd=float(np.mean(0.5 * z**2 + np.log(s) + 0.5 * np.log(2.0 * np.pi))),
    )


@dataclass(frozen=True)
class ConsistencyResult:
    """Outcome of :func:`consistency_test`."""

    z: np.ndarray = field(repr=False)  # (y - mu) / sigma_obs per test point
    n: int
    fraction_outside: float  # |z| > k
    expected_outside: float  # 2 (1 - Phi(k)) under the model
    chi2_statistic: float
    chi2_dof: int
    chi2_pvalue: float
    mean_shift_z: float
    mean_shift_pvalue: float
    pvalue: float  # Bonferroni-combined: min(1, 2 min(chi2_pvalue, mean_shift_pvalue))
    alpha: float
    joint: bool
    flagged: bool
    message: str

    def to_pandas(self):
        import pandas as pd

        row = {k: v for k, v in asdict(self).items() if k != "z"}
        return pd.DataFrame([row])


def consistency_test(
    gp,
    X_test,
    y_test,
    *,
    normal_force_N=None,
    alpha: float = 0.01,
    k: float = 2.0,
    joint: bool = True,
    test_var=None,
) -> ConsistencyResult:
    """Do new slip measurements follow the model? ([Vina] Fig. 12).

    Residuals ``r = y - mu`` under the model's *observation* predictive
    distribution ``N(mu, Sigma)`` give two statistics:

    * ``chi2 = r^T Sigma^-1 r`` ~ chi-square with ``n`` degrees of freedom
      (upper-tail p-value): residuals too large in any pattern;
    * the mean shift ``z = 1^T Sigma^-1 r / sqrt(1^T Sigma^-1 1)`` ~ N(0, 1)
      (two-sided p-value): a common offset, as between the rotating-action
      GP and the pushing test points of Fig. 12.

    ``joint=True`` (default) whitens with the full covariance, which is exact:
    test points share the posterior uncertainty of the latent function, so
    their standardized residuals are correlated. ``joint=False`` uses
    ``sigma_obs`` per point (independent approximation, cheaper).

    ``flagged`` when the Bonferroni-combined p-value is below ``alpha``
    (default 0.01, the false-alarm rate when the data follow the model):
    "this action is not proceeding according to the model", the cue to
    replan. ``test_var`` (default none): each test value's own variance beyond the
    model's observation noise (another procedure's measurement error, the uncertainty of
    how a combined load maps to the tested quantity), added to the diagonal.
    ``normal_force_N`` is passed through to a
    :class:`~affordance.gp.PhysicsInformedSlipGP`.
    """
    alpha = float(as_in_range("alpha", alpha, 0.0, 1.0))
    k = float(as_nonnegative("k", k))
    y, mean, cov = _test_predictive(gp, X_test, y_test, normal_force_N, test_var)
    r = y - mean
    z = r / np.sqrt(np.diag(cov))
    n = y.size
    chi2, shift = _statistics(r, cov) if joint else (float(z @ z), float(z.mean() * np.sqrt(n)))
    p_chi2 = float(stats.chi2.sf(chi2, n))
    p_shift = float(2.0 * stats.norm.sf(abs(shift)))
    p = min(1.0, 2.0 * min(p_chi2, p_shift))
    flagged = p < alpha
    if flagged:
        message = (
            f"this action is not proceeding according to the model (p = {p:.2g} < {alpha:g}; "
            f"mean shift z = {shift:+.2f}, {np.mean(np.abs(z) > k):.0%} of points outside "
            f"the {k:g}-sigma band): replan"
        )
    else:
        message = f"consistent with the model (p = {p:.2g} >= {alpha:g})"
    return ConsistencyResult(
        z=z,
        n=n,
        fraction_outside=float(np.mean(np.abs(z) > k)),
        expected_outside=float(2.0 * stats.norm.sf(k)),
        chi2_statistic=chi2,
        chi2_dof=n,
        chi2_pvalue=p_chi2,
        mean_shift_z=shift,
        mean_shift_pvalue=p_shift,
        pvalue=p,
        alpha=alpha,
        joint=joint,
        flagged=flagged,
        message=message,
    )


def _test_predictive(gp, X_test, y_test, normal_force_N, test_var) -> tuple:
    """``(y, mean, cov)``: the test values and the model's observation predictive at
    ``X_test``, ``test_var`` added to its diagonal; ``ValueError`` for a mismatch or none."""
    y = as_finite("y_test", y_test).reshape(-1)
    extra = () if normal_force_N is None else (normal_force_N,)
    mean, cov = gp.predict(X_test, *extra, return_cov=True, kind="observation")
    if mean.shape != y.shape:
        raise ValueError(f"y_test must have {mean.size} values to match X_test, got {y.size}")
    if test_var is not None:
        tv = np.broadcast_to(as_nonnegative("test_var", test_var).reshape(-1), y.shape)
        cov = cov + np.diag(tv)
    if y.size == 0:
        raise ValueError("X_test and y_test must contain at least 1 point, got 0")
    return y, mean, cov


def _statistics(r: np.ndarray, cov: np.ndarray) -> tuple[float, float]:
    """``(chi2, mean-shift z)`` of the residuals ``r`` whitened with the full covariance."""
    n = r.size
    L, _ = cholesky_with_jitter(cov, scale=float(np.mean(np.diag(cov))))
    e = solve_triangular(L, r, lower=True)
    u = solve_triangular(L, np.ones(n), lower=True)
    return float(e @ e), float(u @ e / np.sqrt(u @ u))
