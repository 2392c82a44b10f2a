"""Input maps for many features: PCA and ARD-based selection ([Vina] Sec. III-B-2).

The paper uses one input feature (``^O x_H``, Eq. 7) and notes that with more
features "a preprocessing stage with dimensionality reduction would be
necessary". Both options here reduce to an affine map ``Z = X @ A + b`` from
the raw inputs to the features the GP sees, so that saving, loading and the
fast predictor need no scikit-learn objects:

* ``"pca"``: standardize each raw feature (mean 0, std 1), then project onto
  the leading principal components (scikit-learn's :class:`~sklearn.decomposition.PCA`)
  that explain ``n_components`` of the variance (a float in (0, 1)) or on the
  first ``n_components`` components (an int).
* ``"ard"``: fit the GP on all features, drop each feature whose ARD length
  scale exceeds ``ard_threshold`` times that feature's training range
  ``max(x_j) - min(x_j)`` (over that range the SE kernel then varies by less
  than ``1 - exp(-1 / (2 * threshold**2))``, i.e. the feature barely matters),
  keep at least the most relevant one, and refit on the rest.
"""

from __future__ import annotations

import numpy as np
from sklearn.decomposition import PCA

__all__ = ["ard_keep", "fit_pca_map", "selection_map"]


def fit_pca_map(X: np.ndarray, n_components, random_state=None) -> tuple[np.ndarray, np.ndarray]:
    """``(A, b)`` with ``X @ A + b`` the principal-component scores of standardized ``X``.

    >>> X = np.column_stack([np.arange(5.0), 2 * np.arange(5.0)])
    >>> A, b = fit_pca_map(X, 0.99)
    >>> A.shape
    (2, 1)
    """
    mu = X.mean(axis=0)
    sd = X.std(axis=0)
    sd = np.where(sd > 0, sd, 1.0)
    n_max = min(X.shape)
    if isinstance(n_components, (int, np.integer)) and not isinstance(n_components, bool):
        if not 1 <= n_components <= n_max:
            raise ValueError(
                f"n_components must be in [1, {n_max}] (samples and features), got {n_components}"
            )
    elif not 0.0 < float(n_components) < 1.0:
        raise ValueError(
            f"n_components must be an int or a variance fraction in (0, 1), got {n_components!r}"
        )
    pca = PCA(n_components=n_components, svd_solver="full", random_state=random_state)
    pca.fit((X - mu) / sd)
    A = (pca.components_ / sd).T  # (d_in, d_gp)
    b = -(mu / sd) @ pca.components_.T - pca.mean_ @ pca.components_.T
    return A, b


def selection_map(n_features: int, keep) -> tuple[np.ndarray, np.ndarray]:
    """``(A, b)`` that keeps the columns ``keep`` of an ``n_features``-column input.

    >>> selection_map(3, [0, 2])[0]
    array([[1., 0.],
           [0., 0.],
           [0., 1.]])
    """
    keep = np.asarray(keep, dtype=int)
    A = np.zeros((n_features, keep.size))
    A[keep, np.arange(keep.size)] = 1.0
    return A, np.zeros(keep.size)


def ard_keep(length_scale, feature_range, threshold: float) -> np.ndarray:
    """Indices of the features with ``length_scale <= threshold * range`` (at least one).

    A feature that is constant in the training data (range 0) is dropped.

    >>> ard_keep([0.5, 900.0], [1.0, 1.0], threshold=10.0)
    array([0])
    >>> ard_keep([50.0, 900.0], [1.0, 1.0], threshold=10.0)
    array([0])
    """
    ell = np.asarray(length_scale, dtype=float)
    rng = np.asarray(feature_range, dtype=float)
    with np.errstate(divide="ignore"):
        ratio = np.where(rng > 0, ell / np.where(rng > 0, rng, 1.0), np.inf)
    keep = np.flatnonzero(ratio <= threshold)
    if keep.size == 0:
        keep = np.array([int(np.argmin(ratio))])
    return keep
