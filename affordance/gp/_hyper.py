"""ML-II search shared by both backends: bounds, seeded restarts, L-BFGS-B.

Both backends minimize the negative log marginal likelihood over the same
vector ``theta = [log sigma_f**2, log l_1..l_N, log sigma_n**2]`` (in the
estimator's normalized units), within the same box, from the same starting
points, with the same :func:`scipy.optimize.minimize` call; they differ only
in how the objective and its exact gradient are computed (torch autograd for
gpytorch, scikit-learn's analytic kernel gradients). A backend with a
learnable constant mean appends one unbounded entry ``c``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import minimize

from affordance._validation import as_positive

__all__ = [
    "Optimum",
    "SearchSpace",
    "bound_notes",
    "optimize_restarts",
    "sampling_scale_start",
    "scale_or_fallback",
    "search_space",
]

#: Default search box in normalized units (inputs divided by their standard
#: deviation, targets by their RMS): (low, high) of sigma_f, l, sigma_n.
DEFAULT_SIGMA_F = (1e-2, 1e1)
DEFAULT_LENGTH_SCALE = (1e-2, 1e3)
DEFAULT_SIGMA_N = (1e-4, 1e1)
#: The deterministic first start: sigma_f = 1, l = 1, sigma_n = 0.1 (normalized).
FIRST_START = (1.0, 1.0, 0.1)
#: The sampling-scale start (the first restart, see :func:`sampling_scale_start`): sigma_f = 1,
#: l_j = SAMPLING_SCALE_FACTOR x the median gap between the distinct values of feature j,
#: sigma_n = 0.01 (normalized): the basin of an interpolating, nearly noise-free optimum,
#: which the first start (l ~ the data's spread) and log-uniform draws over a box of five
#: decades of length scale rarely reach on a dense design.
SAMPLING_SCALE_FACTOR = 2.0
SAMPLING_SCALE_START = (1.0, 0.01)
#: L-BFGS-B settings: tight enough that both backends land within ~1e-6 in theta.
LBFGSB_OPTIONS = {"maxiter": 2000, "ftol": 1e-12, "gtol": 1e-6}
#: A log-hyperparameter within this distance of a bound counts as on it.
BOUND_TOL = 1e-3
#: Relative projected-gradient tolerance accepted as converged (see ``_stationary``).
GRAD_RTOL = 1e-5


@dataclass(frozen=True)
class SearchSpace:
    """Box ``[lower, upper]`` on ``theta`` (log space, normalized units)."""

    lower: np.ndarray
    upper: np.ndarray

    @classmethod
    def from_sigma_bounds(cls, sigma_f, length_scale, sigma_n) -> SearchSpace:
        """From (low, high) pairs of sigma_f, of each length scale (array (N, 2)), of sigma_n."""
        ls = np.asarray(length_scale, dtype=float).reshape(-1, 2)
        lower = np.concatenate(
            [[2 * np.log(sigma_f[0])], np.log(ls[:, 0]), [2 * np.log(sigma_n[0])]]
        )
        upper = np.concatenate(
            [[2 * np.log(sigma_f[1])], np.log(ls[:, 1]), [2 * np.log(sigma_n[1])]]
        )
        return cls(lower=lower, upper=upper)

    @property
    def bounds(self) -> list[tuple[float, float]]:
        return list(zip(self.lower.tolist(), self.upper.tolist(), strict=True))

    def starts(self, n_restarts: int, random_state, scale_start=None) -> list[np.ndarray]:
        """The deterministic first start, then ``n_restarts`` restarts.

        With ``scale_start`` (a ``theta``, e.g. :func:`sampling_scale_start`) and
        ``n_restarts >= 1`` the first restart is ``scale_start`` (clipped to the box) and
        the other ``n_restarts - 1`` are log-uniform draws (seeded); without it all
        ``n_restarts`` are draws.
        """
        n_ls = self.lower.size - 2
        s_f, ell, s_n = FIRST_START
        first = np.concatenate([[2 * np.log(s_f)], np.full(n_ls, np.log(ell)), [2 * np.log(s_n)]])
        out = [np.clip(first, self.lower, self.upper)]
        n_draws = int(n_restarts)
        if scale_start is not None and n_draws >= 1:
            scale = np.asarray(scale_start, dtype=float)
            if scale.shape != self.lower.shape:
                raise ValueError(
                    f"scale_start must have shape {self.lower.shape}, got {scale.shape}"
                )
            out.append(np.clip(scale, self.lower, self.upper))
            n_draws -= 1
        rng = np.random.default_rng(random_state)
        out += [rng.uniform(self.lower, self.upper) for _ in range(n_draws)]
        return out

    def on_bound(self, theta) -> list[tuple[int, str]]:
        """Indices of ``theta`` that sit on a bound, with ``"lower"`` or ``"upper"``."""
        t = np.asarray(theta, dtype=float)[: self.lower.size]
        hits = []
        for i, (v, lo, hi) in enumerate(zip(t, self.lower, self.upper, strict=True)):
            if hi - lo <= BOUND_TOL:
                continue  # a fixed hyperparameter is not "on a bound"
            if v - lo < BOUND_TOL:
                hits.append((i, "lower"))
            elif hi - v < BOUND_TOL:
                hits.append((i, "upper"))
        return hits


@dataclass
class Optimum:
    """Best of the restarts (normalized units)."""

    theta: np.ndarray  # including a trailing mean constant if the backend has one
    neg_lml: float
    success: bool
    message: str
    n_iter: int
    all_neg_lml: list[float] = field(default_factory=list)


def _stationary(res, bounds) -> bool:
    """Projected gradient below ``GRAD_RTOL * max(1, |f|)``.

    L-BFGS-B reports ``ABNORMAL`` when its line search cannot improve the
    objective any further at rounding level, which with ``ftol = 1e-12``
    happens at a genuine optimum too; this test accepts those.
    """
    x, g = np.asarray(res.x, dtype=float), np.asarray(res.jac, dtype=float)
    lo = np.array([-np.inf if b[0] is None else b[0] for b in bounds])
    hi = np.array([np.inf if b[1] is None else b[1] for b in bounds])
    g = np.where((x <= lo + BOUND_TOL) & (g > 0), 0.0, g)
    g = np.where((x >= hi - BOUND_TOL) & (g < 0), 0.0, g)
    return bool(np.all(np.isfinite(g)) and np.max(np.abs(g)) <= GRAD_RTOL * max(1.0, abs(res.fun)))


def optimize_restarts(
    fun: Callable[[np.ndarray], tuple[float, np.ndarray]],
    starts: list[np.ndarray],
    space: SearchSpace,
    n_unbounded: int = 0,
    unbounded_start: float = 0.0,
) -> Optimum:
    """Minimize ``fun`` (value and gradient) with L-BFGS-B from every start; keep the best.

    ``n_unbounded`` extra entries (a constant mean) are appended to each start
    with value ``unbounded_start`` and bounds ``(None, None)``.
    """
    bounds = space.bounds + [(None, None)] * n_unbounded
    best: Optimum | None = None
    values: list[float] = []
    for theta0 in starts:
        x0 = np.concatenate([theta0, np.full(n_unbounded, unbounded_start)])
        res = minimize(fun, x0, jac=True, method="L-BFGS-B", bounds=bounds, options=LBFGSB_OPTIONS)
        value = float(res.fun)
        values.append(value)
        if not np.isfinite(value):
            continue
        if best is None or value < best.neg_lml:
            best = Optimum(
                theta=np.asarray(res.x, dtype=float),
                neg_lml=value,
                success=bool(res.success) or _stationary(res, bounds),
                message=str(res.message),
                n_iter=int(res.nit),
            )
    if best is None:
        raise np.linalg.LinAlgError(
            "the log marginal likelihood could not be evaluated from any starting point "
            "(covariance never positive definite); check the data or widen sigma_n_bounds"
        )
    best.all_neg_lml = values
    return best


def sampling_scale_start(Zn) -> np.ndarray:
    """``theta`` of the sampling-scale start for normalized inputs ``Zn`` (n, N).

    ``l_j = SAMPLING_SCALE_FACTOR * median gap`` between the sorted distinct values of
    feature ``j`` (1 for a feature with fewer than two distinct values), ``sigma_f = 1``,
    ``sigma_n = 0.01``.  A function that varies on the scale of the design's spacing (a
    friction step sampled densely) has an ML-II optimum near there that the default first
    start misses.

    >>> np.round(np.exp(sampling_scale_start(np.array([[0.0], [0.1], [0.2], [0.4]]))[1:-1]), 6)
    array([0.2])
    """
    Z = np.atleast_2d(np.asarray(Zn, dtype=float))
    ell = np.ones(Z.shape[1])
    for j in range(Z.shape[1]):
        gaps = np.diff(np.unique(Z[:, j]))
        gaps = gaps[gaps > 0]
        if gaps.size:
            ell[j] = SAMPLING_SCALE_FACTOR * float(np.median(gaps))
    s_f, s_n = SAMPLING_SCALE_START
    return np.concatenate([[2 * np.log(s_f)], np.log(ell), [2 * np.log(s_n)]])


def scale_or_fallback(scale, offset):
    """Positive scales: a zero spread falls back to ``|offset|``, then to 1.

    >>> scale_or_fallback(np.array([2.0, 0.0, 0.0]), np.array([5.0, 3.0, 0.0]))
    array([2., 3., 1.])
    """
    scale = np.asarray(scale, dtype=float)
    offset = np.broadcast_to(np.abs(np.asarray(offset, dtype=float)), scale.shape)
    out = np.where(scale > 0, scale, np.where(offset > 0, offset, 1.0))
    return out if out.ndim else float(out)


def _pair(name: str, value) -> np.ndarray:
    arr = as_positive(name, value)
    if arr.shape[-1:] != (2,) or (arr[..., 0] > arr[..., 1]).any():
        raise ValueError(f"{name} must be 'auto' or (low, high) with low <= high, got {value!r}")
    return arr


def _is_auto(value) -> bool:
    return isinstance(value, str) and value == "auto"


def search_space(sigma_f, length_scale, sigma_n, n_dims, rows, y_scale, z_scale) -> SearchSpace:
    """The normalized search box from user bounds in original units (or "auto").

    ``rows``: for an ARD refit, the kept raw features (selects rows of a
    per-feature ``length_scale`` array).
    """
    sf = np.asarray(DEFAULT_SIGMA_F) if _is_auto(sigma_f) else _pair("sigma_f_bounds", sigma_f)
    sn = np.asarray(DEFAULT_SIGMA_N) if _is_auto(sigma_n) else _pair("sigma_n_bounds", sigma_n)
    if not _is_auto(sigma_f):
        sf = sf / y_scale
    if not _is_auto(sigma_n):
        sn = sn / y_scale
    if _is_auto(length_scale):
        ls = np.tile(DEFAULT_LENGTH_SCALE, (n_dims, 1))
    else:
        raw = _pair("length_scale_bounds", length_scale)
        if raw.ndim == 1:
            raw = np.tile(raw, (n_dims, 1))
        elif rows is not None:
            raw = raw[rows]  # ARD refit: the bounds of the kept raw features
        if raw.shape != (n_dims, 2):
            raise ValueError(
                f"length_scale_bounds must be (low, high) or have shape ({n_dims}, 2), "
                f"got shape {raw.shape}"
            )
        ls = raw / np.asarray(z_scale, dtype=float)[:, None]
    return SearchSpace.from_sigma_bounds(sf, ls, sn)


def bound_notes(space: SearchSpace, theta, y_scale: float, z_scale) -> list[str]:
    """Notes "name = value is at its side bound b" for hyperparameters on a bound."""
    t = np.asarray(theta, dtype=float)
    n_ls = space.lower.size - 2
    notes = []
    for i, side in space.on_bound(t):
        edge = (space.lower if side == "lower" else space.upper)[i]
        if i == 0 or i == n_ls + 1:
            name = "sigma_f" if i == 0 else "sigma_n"
            value, bound = np.exp(0.5 * t[i]) * y_scale, np.exp(0.5 * edge) * y_scale
        else:
            name = f"length_scale[{i - 1}]"
            value, bound = np.exp(t[i]) * z_scale[i - 1], np.exp(edge) * z_scale[i - 1]
        notes.append(f"{name} = {value:.4g} is at its {side} bound {bound:.4g}")
    return notes
