"""Input validation shared by every module.

Each helper raises :class:`ValueError` that names the argument and the bad
value, so that a caller learns what to fix.  Arrays are converted to float64.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "as_finite",
    "as_in_range",
    "as_nonnegative",
    "as_positive",
]


def _describe(x: np.ndarray) -> str:
    if x.size == 1:
        return repr(float(x.ravel()[0]))
    return np.array2string(x.ravel()[:6], precision=6, threshold=6) + (" ..." if x.size > 6 else "")


def as_finite(name: str, value, *, ndim: int | None = None) -> np.ndarray:
    """Return ``value`` as a float64 array, raising if it holds NaN or inf.

    >>> as_finite("force_N", [1.0, 2.0])
    array([1., 2.])
    >>> as_finite("force_N", [1.0, float("nan")])
    Traceback (most recent call last):
    ...
    ValueError: force_N must be finite, got nan at index 1 (in [ 1. nan])
    """
    try:
        x = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a number or an array of numbers, got {value!r}") from exc
    if ndim is not None and x.ndim != ndim:
        raise ValueError(f"{name} must have {ndim} dimension(s), got shape {x.shape}")
    bad = ~np.isfinite(x)
    if bad.any():
        idx = np.flatnonzero(bad.ravel())[0]
        where = "" if x.ndim == 0 else f" at index {idx}"
        raise ValueError(
            f"{name} must be finite, got {float(x.ravel()[idx])!r}{where} (in {_describe(x)})"
        )
    return x


def as_nonnegative(name: str, value, *, ndim: int | None = None) -> np.ndarray:
    """Finite and >= 0.

    >>> as_nonnegative("normal_force_N", -1.0)
    Traceback (most recent call last):
    ...
    ValueError: normal_force_N must be >= 0, got -1.0
    """
    x = as_finite(name, value, ndim=ndim)
    if (x < 0).any():
        raise ValueError(f"{name} must be >= 0, got {_describe(x[x < 0])}")
    return x


def as_positive(name: str, value, *, ndim: int | None = None) -> np.ndarray:
    """Finite and > 0.

    >>> as_positive("contact_radius_m", 0.0)
    Traceback (most recent call last):
    ...
    ValueError: contact_radius_m must be > 0, got 0.0
    """
    x = as_finite(name, value, ndim=ndim)
    if (x <= 0).any():
        raise ValueError(f"{name} must be > 0, got {_describe(x[x <= 0])}")
    return x


def as_in_range(name: str, value, low: float, high: float) -> np.ndarray:
    """Finite and within the closed interval [low, high].

    >>> as_in_range("poisson_ratio", 0.7, -1.0, 0.5)
    Traceback (most recent call last):
    ...
    ValueError: poisson_ratio must be in [-1.0, 0.5], got 0.7
    """
    x = as_finite(name, value)
    bad = (x < low) | (x > high)
    if bad.any():
        raise ValueError(f"{name} must be in [{low}, {high}], got {_describe(x[bad])}")
    return x
