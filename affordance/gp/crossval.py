"""Interleaved k-fold cross-validation of a fitted ``SlipBoundGP`` (closed form).

Leave-one-out (:mod:`affordance.gp.loo`) predicts each training pose from its neighbours,
which on a design that is dense where the data change tells little about the gaps: a
kernel too smooth for a friction edge looks calibrated at every sampled pose and is
overconfident between them.  Interleaved folds ask the question a grasp query asks, a
prediction *between* poses: sort the distinct poses, give pose ``j`` to fold ``j mod k``
(replicates of a pose stay together), and predict each fold from the others, which are
then ``k`` times sparser, so every held-out pose lies in a gap of that design.

With ``K_y`` the training covariance (noise included) and ``alpha = K_y^-1 (y - c)`` the
held-out fold ``S`` has, without refitting (the block form of GPML Eqs. 5.10-5.12),

.. math::

    \\mu_S = y_S - ([K_y^{-1}]_{SS})^{-1} \\alpha_S, \\qquad
    \\Sigma_S = ([K_y^{-1}]_{SS})^{-1}

(a new *observation*'s predictive, noise included).  The score is the sum over the exact
points of their marginal ``log N(y_i | mu_i, Sigma_ii)``: a proper scoring rule that
punishes a band too narrow in the gaps as much as one too wide.  Hyperparameters stay at
their ML-II values (as for LOO).  Censored points stay in every training fold as their EP
pseudo-observations and are not scored.
"""

from __future__ import annotations

import dataclasses as dc

import numpy as np
from scipy.linalg import cho_solve
from sklearn.utils.validation import check_is_fitted

__all__ = ["CVResult", "cv_predictions", "interleaved_folds"]

_LOG_2PI = np.log(2.0 * np.pi)


def interleaved_folds(X, k: int = 2) -> np.ndarray:
    """Fold index (0 .. k-1) of each row of ``X`` (n, d), interleaved along the first
    feature; rows with the same features (replicates) share a fold.

    >>> interleaved_folds([[0.3], [0.1], [0.2], [0.1]]).tolist()
    [0, 0, 1, 0]
    """
    Xa = np.atleast_2d(np.asarray(X, dtype=float))
    if Xa.shape[0] == 1 and Xa.shape[1] != 1:
        Xa = Xa.T
    if int(k) < 2:
        raise ValueError(f"k must be >= 2, got {k!r}")
    _, inverse = np.unique(np.round(Xa, 12), axis=0, return_inverse=True)
    return np.asarray(inverse).reshape(-1) % int(k)


@dc.dataclass(frozen=True)
class CVResult:
    """Per-point held-out predictions (target units); ``scored``: the exact points."""

    mean: np.ndarray
    std: np.ndarray
    z: np.ndarray
    log_predictive: np.ndarray
    folds: np.ndarray
    scored: np.ndarray

    @property
    def log_predictive_density(self) -> float:
        """Sum of ``log_predictive`` over the scored points, nats."""
        return float(np.sum(self.log_predictive[self.scored]))

    @property
    def rms_z(self) -> float:
        """RMS of ``z`` over the scored points (about 1 when calibrated in the gaps)."""
        z = self.z[self.scored]
        return float(np.sqrt(np.mean(z * z))) if z.size else float("nan")

    def to_pandas(self):
        import pandas as pd

        return pd.DataFrame({f.name: getattr(self, f.name) for f in dc.fields(self)})


def cv_predictions(gp, k: int = 2) -> CVResult:
    """Interleaved ``k``-fold held-out predictions of a fitted GP (see the module doc)."""
    check_is_fitted(gp, "predictor_")
    L, yn, _, alpha = gp._factor
    n = yn.size
    folds = interleaved_folds(gp.X_train_, k)
    Kinv = cho_solve((L, True), np.eye(n), check_finite=False)
    mu_n, var_n = np.empty(n), np.empty(n)
    for f in range(int(k)):
        S = np.flatnonzero(folds == f)
        if S.size == 0:
            continue
        cov = np.linalg.inv(Kinv[np.ix_(S, S)])
        mu_n[S] = yn[S] - cov @ alpha[S]
        var_n[S] = np.diag(cov)
    s_y = gp._y_scale
    mean = gp._y_offset + s_y * mu_n + gp._mean_values(gp.X_train_)
    std = s_y * np.sqrt(np.maximum(var_n, 0.0))
    z = (gp.y_train_ - mean) / np.where(std > 0, std, np.inf)
    logp = -0.5 * (_LOG_2PI + z * z) - np.log(np.where(std > 0, std, np.inf))
    scored = np.asarray(gp.censored_, dtype=int) == 0
    return CVResult(mean, std, z, logp, folds, scored)
