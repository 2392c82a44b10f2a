"""Input and settings validation for the GP estimators (raises ``ValueError`` naming the value)."""

from __future__ import annotations

import importlib
from numbers import Integral, Real

import numpy as np

from affordance._validation import as_finite, as_positive
from affordance.gp.kernel import check_kernel
from affordance.gp.warp import check_warp

__all__ = ["backend_module", "check_X", "check_settings", "check_xy"]

BACKENDS = ("gpytorch", "sklearn")


def backend_module(name: str):
    """The backend module ``affordance.gp._gpytorch`` or ``affordance.gp._sklearn``."""
    if name not in BACKENDS:
        raise ValueError(f"backend must be 'gpytorch' or 'sklearn', got {name!r}")
    return importlib.import_module(f"affordance.gp._{name}")


def check_settings(est) -> None:
    """Validate the constructor settings of a ``SlipBoundGP`` (at fit, as scikit-learn does)."""
    backend_module(est.backend)
    if not (callable(est.mean) or est.mean in ("zero", "constant")):
        raise ValueError(f"mean must be 'zero', 'constant' or a callable, got {est.mean!r}")
    if not isinstance(est.n_restarts, Integral) or est.n_restarts < 0:
        raise ValueError(f"n_restarts must be an integer >= 0, got {est.n_restarts!r}")
    if est.random_state is not None and not isinstance(est.random_state, Integral):
        raise ValueError(f"random_state must be an int or None, got {est.random_state!r}")
    if est.feature_selection not in (None, "pca", "ard"):
        raise ValueError(
            f"feature_selection must be None, 'pca' or 'ard', got {est.feature_selection!r}"
        )
    if not isinstance(est.ard_threshold, Real):
        raise ValueError(f"ard_threshold must be a number, got {est.ard_threshold!r}")
    as_positive("ard_threshold", est.ard_threshold)
    check_kernel(getattr(est, "kernel", "se"))
    check_warp(getattr(est, "input_warp", None))
    r = getattr(est, "systematic_rel", 0.0)
    if isinstance(r, bool) or not isinstance(r, Real) or not 0.0 <= float(r) < 1.0:
        raise ValueError(f"systematic_rel must be a fraction in [0, 1), got {r!r}")


def check_X(X, name: str = "X", n_features: int | None = None) -> np.ndarray:
    """Finite float array of shape (n, n_features); a 1-D array is one feature.

    >>> check_X([1.0, 2.0]).shape
    (2, 1)
    """
    Xa = as_finite(name, X)
    if Xa.ndim == 0 and n_features == 1:
        Xa = Xa.reshape(1, 1)
    if Xa.ndim == 1 and (n_features is None or n_features == 1):
        Xa = Xa[:, None]
    if Xa.ndim != 2:
        raise ValueError(f"{name} must have shape (n_samples, n_features), got {Xa.shape}")
    if n_features is not None and Xa.shape[1] != n_features:
        raise ValueError(
            f"{name} has {Xa.shape[1]} feature(s), but the model was fitted with {n_features}"
        )
    return Xa


def check_xy(X, y) -> tuple[np.ndarray, np.ndarray]:
    """Training data: ``X`` (n, d) with n >= 1 and d >= 1, ``y`` (n,) (or (n, 1)), all finite."""
    Xa = check_X(X)
    ya = as_finite("y", y)
    if ya.ndim == 2 and ya.shape[1] == 1:
        ya = ya.reshape(-1)
    if ya.ndim != 1 or ya.shape[0] != Xa.shape[0]:
        raise ValueError(f"y must have shape ({Xa.shape[0]},) to match X, got {np.shape(y)}")
    if Xa.shape[0] == 0:
        raise ValueError("X and y must contain at least 1 sample, got an empty dataset")
    if Xa.shape[1] == 0:
        raise ValueError("X must have at least 1 feature, got 0 columns")
    return Xa, ya
