"""Physics-informed slip GP: learn the friction coefficient, predict at any grip force.

[Vina] Eqs. 2-3: ``f_slip = mu_s f_n`` and ``tau_slip = beta_s f_n**(4/3)``.
The plain GP of Sec. III-B is trained at one grip force; here a GP learns
the pose-dependent coefficient

.. math::

    c(\\mathbf x) = y / f_n^{k}, \\qquad k = 1 \\;(\\mu,\\ \\text{force}), \\quad
    k = 4/3 \\;(\\beta,\\ \\text{torque})

from slip thresholds measured at several grip forces, and predicts
``y(x, f_n) = c(x) f_n**k`` with standard deviation ``sd_c(x) f_n**k``: the
noise model is multiplicative (a scatter of the friction coefficient), which
is homoscedastic in ``c``. Beyond the paper; this is an extension.
:func:`compare_extrapolation` checks it against a plain GP that takes
``f_n`` as one more input feature, on held-out grip forces.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from sklearn.base import BaseEstimator
from sklearn.utils.validation import check_is_fitted

from affordance._validation import as_finite, as_nonnegative, as_positive
from affordance.gp import io
from affordance.gp.calibration import coverage
from affordance.gp.estimator import SlipBoundGP

__all__ = [
    "FORCE_EXPONENT",
    "TORQUE_EXPONENT",
    "ExtrapolationComparison",
    "PhysicsInformedSlipGP",
    "compare_extrapolation",
]

#: ``f_slip = mu_s f_n`` ([Vina] Eq. 2).
FORCE_EXPONENT = 1.0
#: ``tau_slip = beta_s f_n**(4/3)`` ([Vina] Eq. 3).
TORQUE_EXPONENT = 4.0 / 3.0


class PhysicsInformedSlipGP(BaseEstimator):
    """GP on ``mu(pose)`` (or ``beta(pose)``) that predicts slip bounds at any grip force.

    Parameters
    ----------
    exponent : float
        ``k`` in ``y = c(x) f_n**k``: :data:`FORCE_EXPONENT` (1) for ``f_slip``,
        :data:`TORQUE_EXPONENT` (4/3) for ``tau_slip``.
    backend, mean, n_restarts, random_state :
        Passed to the coefficient :class:`~affordance.gp.SlipBoundGP` (the
        mean is a prior on the coefficient, e.g. "constant" for a nominal mu).
    gp_params : dict or None
        Further :class:`~affordance.gp.SlipBoundGP` settings (bounds, feature selection).

    Attributes
    ----------
    coefficient_gp_ : the fitted :class:`~affordance.gp.SlipBoundGP` of ``c(x)``.

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(0)
    >>> x = np.linspace(0.0, 0.1, 12)[:, None]
    >>> f_n = np.tile([5.0, 10.0, 15.0], 4)
    >>> f_slip = (0.5 + x[:, 0] + 0.01 * rng.standard_normal(12)) * f_n
    >>> gp = PhysicsInformedSlipGP(backend="sklearn").fit(x, f_n, f_slip)
    >>> bool(abs(gp.predict([[0.05]], [40.0])[0] - 0.55 * 40.0) < 0.5)   # mu(0.05 m) * 40 N
    True
    """

    def __init__(
        self,
        exponent: float = FORCE_EXPONENT,
        backend: str = "gpytorch",
        mean="zero",
        n_restarts: int = 3,
        random_state: int | None = 0,
        gp_params: dict | None = None,
    ):
        self.exponent = exponent
        self.backend = backend
        self.mean = mean
        self.n_restarts = n_restarts
        self.random_state = random_state
        self.gp_params = gp_params

    def _load(self, X_pose, normal_force_N) -> tuple[np.ndarray, np.ndarray]:
        k = float(as_positive("exponent", self.exponent))
        f = as_positive("normal_force_N", normal_force_N).reshape(-1)
        X = as_finite("X_pose", X_pose)
        n = X.shape[0] if X.ndim >= 1 else 1
        if f.size == 1 and n > 1:
            f = np.full(n, f[0])
        if f.size != n:
            raise ValueError(
                f"normal_force_N must have one value or one per pose ({n}), got {f.size}"
            )
        return X, f**k

    def fit(self, X_pose, normal_force_N, y):
        """Fit ``c(x) = y / f_n**k`` on poses ``X_pose`` (n, d) and slip thresholds ``y`` (n,)."""
        X, load = self._load(X_pose, normal_force_N)
        y = as_finite("y", y).reshape(-1)
        if y.size != load.size:
            raise ValueError(f"y must have {load.size} values to match X_pose, got {y.size}")
        params = dict(self.gp_params or {})
        self.coefficient_gp_ = SlipBoundGP(
            backend=self.backend,
            mean=self.mean,
            n_restarts=self.n_restarts,
            random_state=self.random_state,
            **params,
        ).fit(X, y / load)
        self.n_features_in_ = self.coefficient_gp_.n_features_in_
        return self

    def predict(
        self,
        X_pose,
        normal_force_N,
        return_std: bool = False,
        return_cov: bool = False,
        kind: str = "latent",
    ):
        """Slip threshold ``c(x) f_n**k`` (and its std or covariance) at poses and grip forces."""
        check_is_fitted(self, "coefficient_gp_")
        X, load = self._load(X_pose, normal_force_N)
        out = self.coefficient_gp_.predict(
            X, return_std=return_std, return_cov=return_cov, kind=kind
        )
        if return_cov:
            return out[0] * load, out[1] * np.outer(load, load)
        if return_std:
            return out[0] * load, out[1] * load
        return out * load

    def lower_bound(self, X_pose, normal_force_N, k: float = 2.0, kind: str = "observation"):
        """``mean - k std`` at each pose and grip force (the stability boundary, Fig. 10)."""
        k = float(as_nonnegative("k", k))
        mean, std = self.predict(X_pose, normal_force_N, return_std=True, kind=kind)
        return mean - k * std

    def upper_bound(self, X_pose, normal_force_N, k: float = 2.0, kind: str = "observation"):
        """``mean + k std`` at each pose and grip force."""
        k = float(as_nonnegative("k", k))
        mean, std = self.predict(X_pose, normal_force_N, return_std=True, kind=kind)
        return mean + k * std

    def save(self, path) -> None:
        """Write the fitted model (same format as :meth:`SlipBoundGP.save`, kind differs)."""
        io.save_model(self, path)

    @classmethod
    def load(cls, path, *, mean=None) -> PhysicsInformedSlipGP:
        """Read a model written by :meth:`save` (``mean``: its custom prior-mean function,
        if it was fitted with one; see :meth:`SlipBoundGP.load`)."""
        return io.load_model(path, expected=cls, mean=mean, gp_class=SlipBoundGP)


@dataclass(frozen=True)
class ExtrapolationComparison:
    """Errors and band coverage of the physics-informed and the plain GP on held-out forces."""

    n_train: int
    n_test: int
    rmse_physics: float
    rmse_plain: float
    mae_physics: float
    mae_plain: float
    coverage_physics: float  # two-sided k-sigma observation band
    coverage_plain: float
    k: float

    def to_pandas(self):
        import pandas as pd

        return pd.DataFrame([asdict(self)])


def compare_extrapolation(
    X_pose,
    normal_force_N,
    y,
    test_mask,
    *,
    exponent: float = FORCE_EXPONENT,
    k: float = 2.0,
    backend: str = "gpytorch",
    n_restarts: int = 3,
    random_state: int | None = 0,
) -> ExtrapolationComparison:
    """Fit both models on ``~test_mask`` and score them on ``test_mask``.

    The plain model is a :class:`~affordance.gp.SlipBoundGP` (zero mean, as in
    the paper) on the features ``[X_pose, normal_force_N]``; the physics model
    is :class:`PhysicsInformedSlipGP`. Pass a ``test_mask`` that holds out
    whole grip forces to measure extrapolation in ``f_n``.
    """
    X = as_finite("X_pose", X_pose)
    X = X[:, None] if X.ndim == 1 else X
    f = as_positive("normal_force_N", normal_force_N).reshape(-1)
    y = as_finite("y", y).reshape(-1)
    mask = np.asarray(test_mask, dtype=bool).reshape(-1)
    if not (X.shape[0] == f.size == y.size == mask.size):
        raise ValueError(
            "X_pose, normal_force_N, y and test_mask must have the same length, got "
            f"{X.shape[0]}, {f.size}, {y.size}, {mask.size}"
        )
    if mask.all() or not mask.any():
        raise ValueError("test_mask must select some but not all points")
    tr, te = ~mask, mask
    settings = {"backend": backend, "n_restarts": n_restarts, "random_state": random_state}
    phys = PhysicsInformedSlipGP(exponent=exponent, **settings).fit(X[tr], f[tr], y[tr])
    m_p, s_p = phys.predict(X[te], f[te], return_std=True, kind="observation")
    XF = np.column_stack([X, f])
    plain = SlipBoundGP(**settings).fit(XF[tr], y[tr])
    m_q, s_q = plain.predict(XF[te], return_std=True, kind="observation")
    return ExtrapolationComparison(
        n_train=int(tr.sum()),
        n_test=int(te.sum()),
        rmse_physics=float(np.sqrt(np.mean((y[te] - m_p) ** 2))),
        rmse_plain=float(np.sqrt(np.mean((y[te] - m_q) ** 2))),
        mae_physics=float(np.mean(np.abs(y[te] - m_p))),
        mae_plain=float(np.mean(np.abs(y[te] - m_q))),
        coverage_physics=coverage(y[te], m_p, s_p, k, "two_sided"),
        coverage_plain=coverage(y[te], m_q, s_q, k, "two_sided"),
        k=float(k),
    )
