"""The numbers that make a fitted :class:`~affordance.gp.estimator.SlipBoundGP`: its state.

:meth:`SlipBoundGP.get_state` returns a :class:`GPState`; :meth:`SlipBoundGP.from_state`
rebuilds the same model from one (no refit: the Cholesky factor is recomputed from the same
numbers, so predictions are identical).  The state is what a model file holds
(:mod:`affordance.gp.io`): scalars under the file's ``"fitted"`` metadata, arrays as numpy
arrays.  It is the estimator's public serialization surface, so that no file code reads or
writes the estimator's private attributes: :func:`capture` and :func:`restore`, the
estimator's own companions, are the only code that does.
"""

from __future__ import annotations

import dataclasses as dc

import numpy as np
from sklearn.utils.validation import check_is_fitted

from affordance.gp import censored

__all__ = [
    "ARRAY_FIELDS",
    "FITTED_FIELDS",
    "GPState",
    "StateError",
    "capture",
    "check_mean_values",
    "restore",
]

FITTED_FIELDS = (
    "n_features_in",
    "log_marginal_likelihood",
    "converged",
    "n_iter",
    "y_offset",
    "y_scale",
    "mean_constant_normalized",
    "jitter_normalized",
)
"""The scalar fields, in the order a model file's ``"fitted"`` object lists them."""

ARRAY_FIELDS = (
    "X_train",
    "y_train",
    "theta",
    "z_offset",
    "z_scale",
    "input_matrix",
    "input_offset",
    "selected_features",
    "mean_at_train",
    "censored",
    "site_mean_n",
    "site_var_n",
    "ep_converged",
)
"""The array fields (the optional ones are ``None`` when the model has none)."""


class StateError(ValueError):
    """A state that does not make a model; ``field`` says which part: ``"settings"``,
    ``"censored"``, ``"mean"`` or ``"arrays"`` (the file reader names it in its message)."""

    def __init__(self, field: str, message: str) -> None:
        super().__init__(message)
        self.field = field


@dc.dataclass(frozen=True, eq=False)
class GPState:
    """A fitted GP's numbers; inputs and targets in original units, the rest normalized.

    ``theta``: packed log-hyperparameters of the normalized problem
    (:func:`affordance.gp.kernel.pack_theta`); ``z_offset`` / ``z_scale``: the feature
    normalization; ``y_offset`` / ``y_scale``: the target's; ``input_matrix`` /
    ``input_offset``: the feature map of a feature selection (``None``: the raw pose);
    ``selected_features``: ARD's kept features; ``mean_at_train``: a custom prior mean's
    values at ``X_train`` (checked when rebuilding: the function itself is code, not state);
    ``censored``, ``site_mean_n``, ``site_var_n``, ``ep_converged``: a censored fit's codes,
    EP sites (normalized) and EP status (:mod:`affordance.gp.censored`).
    """

    X_train: np.ndarray
    y_train: np.ndarray
    theta: np.ndarray
    z_offset: np.ndarray
    z_scale: np.ndarray
    n_features_in: int
    log_marginal_likelihood: float
    converged: bool
    n_iter: int
    y_offset: float
    y_scale: float
    mean_constant_normalized: float
    jitter_normalized: float
    input_matrix: np.ndarray | None = None
    input_offset: np.ndarray | None = None
    selected_features: np.ndarray | None = None
    mean_at_train: np.ndarray | None = None
    censored: np.ndarray | None = None
    site_mean_n: np.ndarray | None = None
    site_var_n: np.ndarray | None = None
    ep_converged: np.ndarray | None = None

    def fitted(self) -> dict:
        """The scalars as JSON values (a model file's ``"fitted"`` object)."""
        return {k: getattr(self, k) for k in FITTED_FIELDS}

    def arrays(self) -> dict[str, np.ndarray]:
        """The arrays that are present, by name."""
        return {k: getattr(self, k) for k in ARRAY_FIELDS if getattr(self, k) is not None}

    @classmethod
    def from_parts(cls, fitted: dict, arrays: dict[str, np.ndarray]) -> GPState:
        """The state from :meth:`fitted` and :meth:`arrays` (e.g. read from a file)."""
        return cls(**{k: fitted[k] for k in FITTED_FIELDS}, **arrays)


def check_mean_values(got: np.ndarray, want: np.ndarray) -> None:
    """Raise :class:`StateError` (``"mean"``) unless a custom prior mean's values ``got`` at
    the training inputs match the state's ``want`` (relative 1e-9: a function, not a copy)."""
    if not np.allclose(got, want, rtol=1e-9, atol=1e-12 * max(1.0, float(np.abs(want).max()))):
        i = int(np.argmax(np.abs(got - want)))
        raise StateError(
            "mean",
            f"the mean function is not the one the model was fitted with: it gives "
            f"{got[i]!r} at training point {i}, the state says {want[i]!r}",
        )


def capture(gp) -> GPState:
    """The state of a fitted ``SlipBoundGP`` (``SlipBoundGP.get_state``)."""
    check_is_fitted(gp, "predictor_")
    return GPState(
        X_train=gp.X_train_,
        y_train=gp.y_train_,
        theta=gp._theta,
        z_offset=np.asarray(gp._z_offset, dtype=float),
        z_scale=np.asarray(gp._z_scale, dtype=float),
        n_features_in=gp.n_features_in_,
        log_marginal_likelihood=gp.log_marginal_likelihood_,
        converged=bool(gp.converged_),
        n_iter=gp.n_iter_,
        y_offset=gp._y_offset,
        y_scale=gp._y_scale,
        mean_constant_normalized=gp._c,
        jitter_normalized=gp._jitter_n,
        input_matrix=gp._input_matrix,
        input_offset=gp._input_offset if gp._input_matrix is not None else None,
        selected_features=(
            np.asarray(gp.selected_features_, dtype=np.int64)
            if hasattr(gp, "selected_features_")
            else None
        ),
        mean_at_train=gp._mean_values(gp.X_train_) if callable(gp.mean) else None,
        **censored.state_arrays(gp),
    )


def restore(gp, state: GPState) -> None:
    """Make the unfitted ``gp`` (its settings checked) the fitted model of ``state``
    (:meth:`~affordance.gp.estimator.SlipBoundGP.from_state`); raises :class:`StateError`."""
    gp.X_train_, gp.y_train_ = state.X_train, state.y_train
    gp.n_features_in_ = state.n_features_in
    gp.log_marginal_likelihood_ = float(state.log_marginal_likelihood)
    gp.converged_, gp.n_iter_ = state.converged, state.n_iter
    gp._theta, gp._z_offset, gp._z_scale = state.theta, state.z_offset, state.z_scale
    gp._y_offset, gp._y_scale = float(state.y_offset), float(state.y_scale)
    gp._c = float(state.mean_constant_normalized)
    gp._input_matrix, gp._input_offset = state.input_matrix, state.input_offset
    if state.selected_features is not None:
        gp.selected_features_ = state.selected_features
    if callable(gp.mean) and state.mean_at_train is not None:
        try:
            got = gp._mean_values(gp.X_train_)
        except ValueError as exc:
            raise StateError("mean", f"the mean function fails: {exc}") from None
        check_mean_values(got, state.mean_at_train)
    try:
        censored.restore_state(gp, state.arrays())
    except (TypeError, ValueError) as exc:
        raise StateError("censored", str(exc)) from None
    _rebuild(gp, float(state.jitter_normalized))


def _rebuild(gp, jitter_n: float) -> None:
    """Factorize; the model must predict finite values at its training inputs."""
    try:
        with np.errstate(over="raise", invalid="raise", divide="raise"):
            gp._build(jitter_n=jitter_n)
            mean, std = gp.predictor_.predict_batch(gp.X_train_, return_std=True)
            hyper = np.concatenate([[gp.sigma_f_, gp.sigma_n_], np.ravel(gp.length_scale_)])
    except (ValueError, ArithmeticError, IndexError, np.linalg.LinAlgError) as exc:
        raise StateError("arrays", f"do not make a model ({exc})") from None
    finite = np.isfinite(mean).all() and np.isfinite(std).all() and np.isfinite(hyper).all()
    if not (finite and np.all(hyper > 0)):
        raise StateError("arrays", "give non-finite predictions")
