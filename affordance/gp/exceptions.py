"""Warnings and errors of the Gaussian-process package.

:class:`GPConvergenceWarning` subclasses scikit-learn's
:class:`~sklearn.exceptions.ConvergenceWarning`, so a filter written for
scikit-learn's warnings also catches ours.
"""

from __future__ import annotations

from sklearn.exceptions import ConvergenceWarning, NotFittedError

__all__ = [
    "GPConvergenceWarning",
    "GPFormatError",
    "HyperparameterBoundWarning",
    "NotFittedError",
]


class GPConvergenceWarning(ConvergenceWarning):
    """The ML-II optimizer stopped without meeting its convergence test."""


class HyperparameterBoundWarning(GPConvergenceWarning):
    """An ML-II optimum lies on (or within 1e-4 in log space of) a search bound.

    The likelihood would rise further past the bound: widen the bound, or read
    the message (a length scale on its upper bound means that feature barely
    matters; a noise level on its lower bound means nearly noise-free data).
    """


class GPFormatError(ValueError):
    """A saved model file is not of the expected schema, version or kind."""
