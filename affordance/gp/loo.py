"""Leave-one-out predictive calibration of a fitted ``SlipBoundGP`` (closed form).

A self-check that catches a wrong band (issue 15, item 7): predict each
training point from all the others and standardize its residual. With
``K_y`` the training covariance (noise included) and ``alpha = K_y^-1 (y - c)``,
GPML Eqs. 5.10-5.12 give, without refitting anything,

.. math::

    \\mu_{-i} = y_i - \\alpha_i / [K_y^{-1}]_{ii}, \\qquad
    \\sigma_{-i}^2 = 1 / [K_y^{-1}]_{ii}, \\qquad
    z_i = (y_i - \\mu_{-i}) / \\sigma_{-i}

(``sigma_-i`` is the standard deviation of a new *observation*, noise
included) and the LOO log predictive density
``sum_i log N(y_i | mu_-i, sigma_-i**2)``. For a calibrated model the
``z_i`` look standard normal: rms near 1, about 4.6 % beyond 2. A model that
calls structure noise has rms z well below 1 at the smooth points and large
``|z|`` at the step; an over-confident one has rms z above 1.

Hyperparameters stay at their ML-II values (they were fitted with point
``i`` included; GPML Sec. 5.4.2 uses the same approximation). With censored
points (EP fits) the formulas hold for the exact points of the EP pseudo-GP
with the other sites fixed; for a censored point the LOO predictive is its
EP cavity, and its entry is the log probability of the observed bound,
``log Phi(s (mu_-i - b) / sigma_-i)`` (its ``z`` is the standardized
distance to the bound, excluded from the summary statistics).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from scipy.linalg import cho_solve, solve_triangular
from scipy.special import log_ndtr
from sklearn.utils.validation import check_is_fitted

from affordance.gp.censored import TAU_MIN
from affordance.gp.kernel import ard_kernel, unpack_theta

__all__ = ["LOOResult", "LOOSummary", "loo_predictions"]

_LOG_2PI = np.log(2.0 * np.pi)


@dataclass(frozen=True)
class LOOSummary:
    """Calibration of the standardized LOO residuals over the exact training points."""

    n: int  # exact points summarized
    rms_z: float  # ~1 when calibrated
    max_abs_z: float
    frac_abs_z_gt_2: float  # ~0.046 when calibrated
    log_predictive_density: float  # sum over the exact points, nats (target units)
    mean_log_predictive_density: float  # per exact point, nats

    def to_pandas(self):
        import pandas as pd

        return pd.DataFrame([asdict(self)])


@dataclass(frozen=True)
class LOOResult:
    """Per-point LOO predictions (original units) and their :class:`LOOSummary`."""

    mean: np.ndarray  # (n,) LOO predictive mean, target units
    std: np.ndarray  # (n,) LOO predictive std of an observation, target units
    z: np.ndarray  # (n,) (y_i - mean_i) / std_i
    log_predictive: np.ndarray  # (n,) log density (exact) or log P(bound) (censored), nats
    censored: np.ndarray  # (n,) codes: 0 exact, +1 / -1 bound
    summary: LOOSummary

    def to_pandas(self):
        """One row per training point: mean, std, z, log_predictive, censored."""
        import pandas as pd

        return pd.DataFrame(
            {
                "mean": self.mean,
                "std": self.std,
                "z": self.z,
                "log_predictive": self.log_predictive,
                "censored": self.censored,
            }
        )


def _summary(z: np.ndarray, logp: np.ndarray, exact: np.ndarray) -> LOOSummary:
    ze, lp = z[exact], logp[exact]
    return LOOSummary(
        n=int(ze.size),
        rms_z=float(np.sqrt(np.mean(ze * ze))),
        max_abs_z=float(np.max(np.abs(ze))),
        frac_abs_z_gt_2=float(np.mean(np.abs(ze) > 2.0)),
        log_predictive_density=float(lp.sum()),
        mean_log_predictive_density=float(lp.mean()),
    )


def _censored_cavities(gp, idx, L, noise):
    """EP cavity mean and latent variance at the censored points (normalized units)."""
    sf, ell, _ = unpack_theta(gp._theta)
    Zn = (gp._features(gp.X_train_) - gp._z_offset) / gp._z_scale
    Kc = ard_kernel(Zn, Zn[idx], sf, ell, gp.kernel)  # (n, m)
    V = solve_triangular(L, Kc, lower=True, check_finite=False)
    var = np.maximum(sf**2 - np.einsum("ij,ij->j", V, V), 1e-300)  # posterior at the points
    mu = gp._c + Kc.T @ gp._factor[3]
    tau_site = 1.0 / noise[idx]
    nu_site = gp._factor[1][idx] * tau_site
    tau_cav = np.maximum(1.0 / var - tau_site, TAU_MIN)
    return (mu / var - nu_site) / tau_cav, 1.0 / tau_cav


def loo_predictions(gp) -> LOOResult:
    """Closed-form LOO predictions of a fitted :class:`~affordance.gp.SlipBoundGP`.

    Returns a :class:`LOOResult` in the model's target units; see the module
    docstring for the formulas (GPML Eqs. 5.10-5.12).
    """
    check_is_fitted(gp, "predictor_")
    L, yn, noise, alpha = gp._factor
    n = yn.size
    Kinv_diag = np.diag(cho_solve((L, True), np.eye(n), check_finite=False))
    mu_n = yn - alpha / Kinv_diag
    var_n = 1.0 / Kinv_diag
    codes = np.asarray(gp.censored_, dtype=int)
    idx = np.flatnonzero(codes)
    _, _, sn = unpack_theta(gp._theta)
    if idx.size:
        cav_mean, cav_var = _censored_cavities(gp, idx, L, noise)
        mu_n[idx], var_n[idx] = cav_mean, cav_var + sn**2
    s_y = gp._y_scale
    mean = gp._y_offset + s_y * mu_n + gp._mean_values(gp.X_train_)
    std = s_y * np.sqrt(var_n)
    z = (gp.y_train_ - mean) / std
    logp = -0.5 * (_LOG_2PI + z * z) - np.log(std)
    if idx.size:
        logp[idx] = log_ndtr(-codes[idx] * z[idx])  # P(s (y_new - b) > 0)
    return LOOResult(
        mean=mean,
        std=std,
        z=z,
        log_predictive=logp,
        censored=codes.copy(),
        summary=_summary(z, logp, codes == 0),
    )
