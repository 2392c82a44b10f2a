"""``SlipBoundGP``: the slip-threshold Gaussian process of [Vina] Sec. III-B.

One GP per slip quantity (``f_slip`` or ``tau_slip``, [Vina] Eq. 8) against
grasp-pose features (Eq. 7), squared-exponential ARD kernel with Gaussian
noise (Eq. 6, see :mod:`affordance.gp.kernel`; Matérn kernels that can follow
a friction step are an option, :mod:`affordance.gp.matern`), hyperparameters
by ML-II (maximum log marginal likelihood, as with the GPML toolbox in
Sec. V-B), lower ``k``-sigma bound as the stability boundary (Fig. 10).
Censored points (a bound instead of a value, "no slip up to F_max") enter
through a Tobit likelihood approximated by EP (:mod:`affordance.gp.censored`).

Normalization: the GP works internally on inputs ``(z - mean) / std`` (per
feature) and targets divided by their RMS (zero or callable mean: scale
only, so a zero prior mean stays zero) or standardized (constant mean, which
is learned anyway). All reported hyperparameters, bands and the log marginal
likelihood are in the original units.

Threads: a fit with at most 1000 points runs with one BLAS thread (and the
gpytorch backend with one torch thread); thread pools only add overhead on
such small matrices. Both limits are restored when the fit returns.

Bands: ``kind="latent"`` is the posterior of the noise-free slip threshold
``f(x)``; ``kind="observation"`` is that of a new measurement ``y = f(x) + eps``
(variance plus ``sigma_n**2``). ``predict`` defaults to the latent band;
``lower_bound`` defaults to the observation band, because the paper's
stability boundary ("95 % of the points of the process will lie above",
Fig. 10) is about new, noisy slip measurements: a latent band would be too
narrow and too many measured slips would fall below it. (A one-sided 2-sigma
bound has 97.7 % of a Gaussian above it; the two-sided band holds 95.4 %.)
"""

from __future__ import annotations

import functools
import warnings

import numpy as np
from scipy.linalg import cho_solve
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.utils.validation import check_is_fitted
from threadpoolctl import threadpool_limits

from affordance._validation import as_finite, as_nonnegative, as_positive
from affordance.gp import _checks, _hyper, censored, features, io, state
from affordance.gp.exceptions import GPConvergenceWarning, HyperparameterBoundWarning
from affordance.gp.fast import FastGPPredictor, _check_kind
from affordance.gp.kernel import (
    ard_kernel,
    cholesky_with_jitter,
    log_marginal_likelihood,
    pack_theta,
    unpack_theta,
)
from affordance.gp.loo import loo_predictions
from affordance.gp.state import GPState, StateError
from affordance.gp.warp import check_warp, warp_inputs

__all__ = ["SlipBoundGP"]

_SINGLE_THREAD_MAX_N = 1000
_backend_module = _checks.backend_module


class SlipBoundGP(RegressorMixin, BaseEstimator):
    """Gaussian-process regressor of a slip threshold with ML-II hyperparameters.

    Kernel ([Vina] Eq. 6, one length scale per feature):
    ``k(x, x') = sigma_f**2 exp(-sum_j (x_j - x'_j)**2 / (2 l_j**2)) + sigma_n**2 delta(x, x')``
    (``kernel="se"``; the Matérn kernels replace the exponential by a Matérn
    function of the same scaled distance, see :mod:`affordance.gp.matern`).

    Parameters
    ----------
    backend : {"gpytorch", "sklearn"}
        Who evaluates the likelihood and the posterior. Both optimize the same
        objective from the same seeded starts and agree to ~1e-6.
    mean : "zero", "constant" or callable
        Prior mean: zero (the paper's), a constant learned by ML-II, or a
        fixed physics mean ``m(X) -> (n,)`` in target units (the GP models
        the residual ``y - m(X)``; must be importable by name to be saved).
    n_restarts : int
        Restarts of L-BFGS-B after the deterministic first start (length scale ~ the
        inputs' spread). The first restart is deterministic too, at the design's sampling
        scale (length scale twice the median gap between input values, ``sigma_n`` 1 %
        of the targets: the basin of a resolving, nearly noise-free optimum on a dense
        design); the others are drawn log-uniformly within the bounds (seeded by
        ``random_state``).
    random_state : int or None
    sigma_f_bounds, sigma_n_bounds : "auto" or (low, high)
        In target units. "auto": [1e-2, 1e1] and [1e-4, 1e1] times the target
        RMS (std for a constant mean): a box in which ``K_y`` stays well
        conditioned (condition number below ~1e10 n), so no backend ever
        needs jitter during the search and both see the same landscape.
    length_scale_bounds : "auto", (low, high) or array (n_features, 2)
        In feature units (principal-component units with PCA). "auto":
        [1e-2, 1e3] times each feature's standard deviation.
    feature_selection : None, "pca" or "ard"
        See :mod:`affordance.gp.features`.
    n_components : int or float
        PCA components (int) or explained-variance fraction (float in (0, 1)).
    ard_threshold : float
        ARD selection drops features with ``l_j > ard_threshold * range_j``.
    kernel : {"se", "matern52", "matern32", "matern12"}
        Covariance function. Default ``"se"``, [Vina]'s squared exponential (the
        reference). Matérn ``nu`` = 5/2, 3/2, 1/2 have rougher sample paths and can
        follow a friction step (a label edge, a tape) instead of calling it noise;
        :func:`affordance.gp.select_kernel` chooses one per GP by leave-one-out.
    systematic_rel : float in [0, 1)
        A systematic error common to every measurement, relative to the value (a sensor's
        calibration accuracy, the procedure's known bias; :mod:`affordance.pipeline.noise`).
        Default 0 ([Vina]'s model).  ML-II cannot see it (it scales all targets alike);
        every predictive std gets ``(systematic_rel * mean)**2`` added, so no band claims a
        precision the sensor cannot vouch for.
    input_warp : None or (x_knots, u_knots)
        A monotone piecewise-linear map of the first feature applied before everything
        else (:mod:`affordance.gp.warp`: the arc length of a profile with sharp edges makes
        the length scale vary along the object).  Default None.  Length scales are then in
        the warped units.

    Attributes
    ----------
    sigma_f_, length_scale_, sigma_n_ : fitted hyperparameters (original units).
    mean_constant_ : fitted constant mean (``mean="constant"`` only).
    log_marginal_likelihood_ : float, nats, at the fitted hyperparameters
        (the GPML toolbox reports its negative).
    X_train_, y_train_, n_features_in_ : the training data.
    converged_ : bool, whether L-BFGS-B met its convergence test.
    n_iter_ : L-BFGS-B iterations of the best start.
    jitter_ : diagonal jitter added to factorize ``K_y`` (target units squared, usually 0).
    selected_features_ : kept raw-feature indices (``feature_selection="ard"``).
    predictor_ : :class:`~affordance.gp.fast.FastGPPredictor` for control loops.
    censored_ : (n,) int codes of the training points (0 exact, +1 / -1 bound).
    site_mean_, site_var_ : (n_censored,) EP sites of the censored points (target
        units and units squared): the Gaussian pseudo-observations that replace them.
    ep_converged_ : bool, whether EP met its tolerance (True without censored points).

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(0)
    >>> x = np.linspace(0.0, 0.1, 14)[:, None]             # ^O x_H in m
    >>> f_slip = 8.0 + 20.0 * x[:, 0] + 0.1 * rng.standard_normal(14)
    >>> gp = SlipBoundGP(backend="sklearn", mean="constant").fit(x, f_slip)
    >>> bool(np.all(gp.lower_bound(x) < gp.predict(x)))
    True
    """

    def __init__(
        self,
        backend: str = "gpytorch",
        mean="zero",
        n_restarts: int = 3,
        random_state: int | None = 0,
        sigma_f_bounds="auto",
        length_scale_bounds="auto",
        sigma_n_bounds="auto",
        feature_selection: str | None = None,
        n_components: int | float = 0.99,
        ard_threshold: float = 10.0,
        kernel: str = "se",
        systematic_rel: float = 0.0,
        input_warp=None,
    ):
        self.backend = backend
        self.mean = mean
        self.n_restarts = n_restarts
        self.random_state = random_state
        self.sigma_f_bounds = sigma_f_bounds
        self.length_scale_bounds = length_scale_bounds
        self.sigma_n_bounds = sigma_n_bounds
        self.feature_selection = feature_selection
        self.n_components = n_components
        self.ard_threshold = ard_threshold
        self.kernel = kernel
        self.systematic_rel = systematic_rel
        self.input_warp = input_warp

    def _mean_values(self, X: np.ndarray) -> np.ndarray:
        if not callable(self.mean):
            return np.zeros(X.shape[0])
        m = as_finite("mean(X)", self.mean(X)).reshape(-1)
        if m.shape != (X.shape[0],):
            raise ValueError(
                f"mean(X) must return shape ({X.shape[0]},), got {np.shape(self.mean(X))}"
            )
        return m

    # ------------------------------------------------------------------ fitting
    def fit(self, X, y, censored=None):
        """Fit hyperparameters by ML-II and cache the posterior; returns ``self``.

        ``X``: (n, n_features) grasp-pose features (a 1-D array is one
        feature); ``y``: (n,) slip thresholds. ``censored``: None or (n,) codes,
        0 = exact observation, +1 = the true value is above ``y`` (no slip up to
        the largest load ``y``), -1 = below ``y`` (slipped under a load ``y``);
        censored points enter through a Tobit likelihood and EP, ML-II then
        maximizes EP's ``log Z`` (:mod:`affordance.gp.censored`). With no
        censored point the fit is the plain Gaussian one. Warns
        :class:`HyperparameterBoundWarning` for an optimum on a bound and
        :class:`GPConvergenceWarning` when L-BFGS-B (or EP) did not converge.
        """
        Xa = self._prepare(X, y, censored)
        d = Xa.shape[1]
        if self.feature_selection != "ard":
            self._fit_core()
            return self
        # ARD: the first pass's warnings (irrelevant features on their upper length-scale
        # bound are the point) are only re-raised when no feature is dropped
        with warnings.catch_warnings(record=True) as first_pass:
            warnings.simplefilter("always", GPConvergenceWarning)
            self._fit_core()
        keep = features.ard_keep(self.length_scale_, np.ptp(Xa, axis=0), self.ard_threshold)
        self.selected_features_ = keep
        refit = keep.size < d
        for w in first_pass:
            if not (refit and issubclass(w.category, GPConvergenceWarning)):
                warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
        if refit:
            self._input_matrix, self._input_offset = features.selection_map(d, keep)
            self._fit_core(length_scale_rows=keep)
        return self

    def _prepare(self, X, y, censored_codes=None) -> np.ndarray:
        """Check settings and data, store the training set and the PCA map; return X."""
        _checks.check_settings(self)
        Xa, ya = _checks.check_xy(X, y)
        self._censored = censored.check_censored(censored_codes, ya.size)
        self._sites_n = None
        self.ep_converged_ = True
        self.X_train_, self.y_train_ = Xa.copy(), ya.copy()
        self.censored_ = np.zeros(ya.size, int) if self._censored is None else self._censored
        self.n_features_in_ = Xa.shape[1]
        self._warp = check_warp(self.input_warp)
        A = b = None
        if self.feature_selection == "pca":
            A, b = features.fit_pca_map(
                warp_inputs(Xa, self._warp), self.n_components, self.random_state
            )
        self._input_matrix, self._input_offset = A, b
        return Xa

    @classmethod
    def from_hyperparameters(
        cls, X, y, *, sigma_f, length_scale, sigma_n, mean_constant=None, censored=None, **settings
    ) -> SlipBoundGP:
        """A fitted model conditioned on ``(X, y)`` at given hyperparameters, without ML-II.

        For hyperparameters learned elsewhere (another dataset, a paper) or
        large ``n`` where the optimization is too slow. ``settings`` are
        constructor arguments (not ``feature_selection="ard"``, which needs a
        fit); ``mean_constant`` is required for ``mean="constant"``;
        ``censored`` as in :meth:`fit` (EP runs at the given hyperparameters).
        """
        gp = cls(**settings)
        if gp.feature_selection == "ard":
            raise ValueError("from_hyperparameters cannot select features by ARD; fit instead")
        gp._prepare(X, y, censored)
        Zn, yn = gp._normalize()
        ell = as_positive("length_scale", length_scale).reshape(-1)
        if ell.size == 1:
            ell = np.full(np.size(gp._z_scale), ell[0])
        if ell.shape != np.shape(gp._z_scale):
            raise ValueError(
                f"length_scale must have {np.size(gp._z_scale)} value(s), got {ell.size}"
            )
        s_y = gp._y_scale
        sf = float(as_positive("sigma_f", sigma_f)) / s_y
        sn = float(as_positive("sigma_n", sigma_n)) / s_y
        gp._theta = pack_theta(sf, ell / gp._z_scale, sn)
        gp._c = 0.0
        if gp.mean == "constant":
            if mean_constant is None:
                raise ValueError("mean_constant is required with mean='constant'")
            gp._c = (float(as_finite("mean_constant", mean_constant)) - gp._y_offset) / s_y
        if gp._censored is not None:
            gp._run_ep(Zn, yn)
        gp._build()
        gp.log_marginal_likelihood_ = gp.log_marginal_likelihood()
        gp.converged_, gp.n_iter_ = True, 0
        return gp

    def _features(self, X: np.ndarray) -> np.ndarray:
        if getattr(self, "_warp", None) is None and self.input_warp is not None:
            self._warp = check_warp(self.input_warp)  # a model read from a file
        X = warp_inputs(X, getattr(self, "_warp", None))
        if self._input_matrix is None:
            return X
        return X @ self._input_matrix + self._input_offset

    def _normalize(self) -> tuple[np.ndarray, np.ndarray]:
        """Set the input / target offsets and scales; return normalized ``(Zn, yn)``."""
        X, y = self.X_train_, self.y_train_
        constant = self.mean == "constant"
        Z = self._features(X)
        r = y - self._mean_values(X)
        self._z_offset = Z.mean(axis=0)
        self._z_scale = _hyper.scale_or_fallback(Z.std(axis=0), self._z_offset)
        if constant:
            self._y_offset = float(r.mean())
            self._y_scale = _hyper.scale_or_fallback(r.std(), self._y_offset)
        else:
            self._y_offset = 0.0
            self._y_scale = _hyper.scale_or_fallback(np.sqrt(np.mean(r * r)), 0.0)
        Zn = (Z - self._z_offset) / self._z_scale
        return Zn, (r - self._y_offset) / self._y_scale

    def _fit_core(self, length_scale_rows=None) -> None:
        Zn, yn = self._normalize()
        constant = self.mean == "constant"
        space = _hyper.search_space(
            self.sigma_f_bounds,
            self.length_scale_bounds,
            self.sigma_n_bounds,
            Zn.shape[1],
            length_scale_rows,
            self._y_scale,
            self._z_scale,
        )
        starts = space.starts(
            self.n_restarts, self.random_state, scale_start=_hyper.sampling_scale_start(Zn)
        )
        backend = _backend_module(self.backend)
        # one BLAS thread for small problems: threads only add overhead there (and on a
        # busy machine make each L-BFGS-B step ~10x slower); restored on exit
        limit = 1 if Zn.shape[0] <= _SINGLE_THREAD_MAX_N else None
        with threadpool_limits(limits=limit):
            if self._censored is None:
                opt, theta, c = backend.optimize(
                    Zn, yn, starts, space, constant, kernel=self.kernel
                )
            else:
                terms = functools.partial(backend.kernel_terms, kernel=self.kernel)
                opt, theta, c = censored.optimize(
                    Zn, yn, self._censored, starts, space, constant, terms
                )
        self._theta, self._c = np.asarray(theta, dtype=float), float(c)
        n_exact = yn.size if self._censored is None else int(np.sum(self._censored == 0))
        self.log_marginal_likelihood_ = -opt.neg_lml - n_exact * np.log(self._y_scale)
        self.converged_ = opt.success
        self.n_iter_ = opt.n_iter
        if self._censored is not None:
            self._run_ep(Zn, yn)
        self._build()
        self._warn(opt, space)

    def _run_ep(self, Zn, yn) -> None:
        """EP at the fitted hyperparameters (numpy kernel): the sites that ``_build`` uses."""
        sf, ell, sn = unpack_theta(self._theta)
        Kf = ard_kernel(Zn, Zn, sf, ell, self.kernel)
        ep = censored.run_ep(Kf, yn, sn**2, self._censored, self._c)
        idx = np.flatnonzero(self._censored)
        self._sites_n = (idx, ep.site_mean, ep.site_var)
        self.ep_converged_ = ep.converged
        if not ep.converged:
            warnings.warn(
                f"EP did not converge in {ep.n_sweeps} sweeps at the fitted hyperparameters",
                GPConvergenceWarning,
                stacklevel=4,
            )

    def _pseudo_data(self, yn: np.ndarray, sn: float):
        """Targets and noise of the (pseudo-)GP: ``(yn, None)`` without censored points."""
        if getattr(self, "_sites_n", None) is None:
            return yn, None
        idx, mean, var = self._sites_n
        y_eff = yn.copy()
        y_eff[idx] = mean
        noise = np.full(yn.size, sn**2)
        noise[idx] = var
        return y_eff, noise

    def _build(self, jitter_n: float | None = None) -> None:
        """Hyperparameters in original units, Cholesky factor, backend posterior, fast path.

        ``jitter_n``: a known jitter (normalized units, from a saved file) to use
        instead of escalating from zero.
        """
        sf, ell, sn = unpack_theta(self._theta)
        s_y = self._y_scale
        self.sigma_f_ = sf * s_y
        self.length_scale_ = ell * self._z_scale
        self.sigma_n_ = sn * s_y
        if self.mean == "constant":
            self.mean_constant_ = self._y_offset + s_y * self._c
        Zn = (self._features(self.X_train_) - self._z_offset) / self._z_scale
        yn = (self.y_train_ - self._mean_values(self.X_train_) - self._y_offset) / s_y
        yn, noise = self._pseudo_data(yn, sn)
        Kf = ard_kernel(Zn, Zn, sf, ell, self.kernel)
        Ky = Kf + (sn**2 * np.eye(Zn.shape[0]) if noise is None else np.diag(noise))
        if jitter_n is None:
            L, jitter = cholesky_with_jitter(Ky, scale=sf**2)
        else:
            L, extra = cholesky_with_jitter(Ky + jitter_n * np.eye(Ky.shape[0]), scale=sf**2)
            jitter = jitter_n + extra
        self._jitter_n = jitter
        self.jitter_ = jitter * s_y**2
        alpha = cho_solve((L, True), yn - self._c, check_finite=False)
        self._factor = (L, yn, noise, alpha)  # normalized: for loo()
        self._posterior = _backend_module(self.backend).Posterior(
            Zn, yn, self._theta, self._c, jitter, kernel=self.kernel, noise=noise
        )
        d_in = self.n_features_in_
        A = np.eye(d_in) if self._input_matrix is None else self._input_matrix
        b = np.zeros(A.shape[1]) if self._input_offset is None else self._input_offset
        kscale = self._z_scale * ell
        self.predictor_ = FastGPPredictor(
            U_train=Zn / ell,
            L=L,
            alpha=alpha,
            signal_var=sf**2,
            input_matrix=A / kscale,
            input_offset=(b - self._z_offset) / kscale,
            mean_offset=self._y_offset + s_y * self._c,
            output_scale=s_y,
            noise_var=self.sigma_n_**2,
            mean_function=self.mean if callable(self.mean) else None,
            kernel=self.kernel,
            systematic_rel=float(self.systematic_rel),
            input_warp=getattr(self, "_warp", None),
        )
        if getattr(self, "_sites_n", None) is not None:
            idx = self._sites_n[0]
            m_x = self._mean_values(self.X_train_)[idx]
            self.site_mean_ = self._y_offset + s_y * self._sites_n[1] + m_x
            self.site_var_ = s_y**2 * self._sites_n[2]

    def _warn(self, opt: _hyper.Optimum, space: _hyper.SearchSpace) -> None:
        notes = _hyper.bound_notes(space, self._theta, self._y_scale, self._z_scale)
        if notes:
            warnings.warn(
                "ML-II optimum on a search bound: "
                + "; ".join(notes)
                + " (a length scale at its upper bound means the feature barely matters, a "
                "noise level at its lower bound means nearly noise-free data; widen the "
                "bounds if that is unexpected)",
                HyperparameterBoundWarning,
                stacklevel=4,
            )
        if not opt.success:
            warnings.warn(
                f"L-BFGS-B did not converge on the best of {len(opt.all_neg_lml)} start(s): "
                f"{opt.message}",
                GPConvergenceWarning,
                stacklevel=4,
            )

    # --------------------------------------------------------------- prediction
    def predict(self, X, return_std: bool = False, return_cov: bool = False, kind: str = "latent"):
        """Posterior mean at ``X`` and, on request, its std or covariance (original units).

        ``kind="latent"`` (default): the noise-free slip threshold ``f``;
        ``"observation"``: a new measurement ``y = f + eps`` (adds ``sigma_n**2``).  Both add
        the systematic floor ``(systematic_rel * mean)**2`` (fully correlated between
        points in the covariance).
        """
        check_is_fitted(self, "predictor_")
        _check_kind(kind)
        if return_std and return_cov:
            raise ValueError("at most one of return_std and return_cov can be requested")
        Xq = _checks.check_X(X, n_features=self.n_features_in_)
        Zn = (self._features(Xq) - self._z_offset) / self._z_scale
        s_y = self._y_scale
        noise = self.sigma_n_**2 if kind == "observation" else 0.0
        if return_cov:
            mean_n, cov_n = self._posterior.predict(Zn, return_cov=True)
            cov = s_y**2 * cov_n + noise * np.eye(Zn.shape[0])
        else:
            step = self._posterior.chunk_size
            parts = [
                self._posterior.predict(Zn[i : i + step], return_var=return_std)
                for i in range(0, Zn.shape[0], step)
            ]
            mean_n = np.concatenate([p[0] for p in parts]) if parts else np.empty(0)
        mean = self._y_offset + s_y * mean_n + self._mean_values(Xq)
        r = float(self.systematic_rel)  # a common relative error: fully correlated
        if return_cov:
            return mean, cov + r * r * np.outer(mean, mean)
        if return_std:
            var_n = np.concatenate([p[1] for p in parts]) if parts else np.empty(0)
            return mean, np.sqrt(np.maximum(s_y**2 * var_n, 0.0) + noise + (r * mean) ** 2)
        return mean

    def lower_bound(self, X, k: float = 2.0, kind: str = "observation") -> np.ndarray:
        """``mean - k * std``: the stability boundary of [Vina] Fig. 10.

        Default ``kind="observation"``: the boundary is about new noisy slip
        measurements (see the module docstring).
        """
        k = float(as_nonnegative("k", k))
        mean, std = self.predict(X, return_std=True, kind=kind)
        return mean - k * std

    def upper_bound(self, X, k: float = 2.0, kind: str = "observation") -> np.ndarray:
        """``mean + k * std`` (default ``kind="observation"``, as :meth:`lower_bound`)."""
        k = float(as_nonnegative("k", k))
        mean, std = self.predict(X, return_std=True, kind=kind)
        return mean + k * std

    def loo(self):
        """Leave-one-out predictions and calibration in closed form (GPML Eqs. 5.10-5.12).

        At the fitted hyperparameters, without refitting; returns a
        :class:`~affordance.gp.loo.LOOResult` (``.summary``: rms and max of the
        standardized residuals, fraction beyond 2, LOO log predictive density).
        """
        return loo_predictions(self)

    def log_marginal_likelihood(
        self, sigma_f=None, length_scale=None, sigma_n=None, mean_constant=None
    ):
        """Log marginal likelihood (nats) of the training data at given hyperparameters.

        Each argument defaults to the fitted value (original units); evaluated
        by the numpy reference :func:`affordance.gp.kernel.log_marginal_likelihood`
        (with censored points: EP's ``log Z``, :func:`affordance.gp.censored.run_ep`).
        """
        check_is_fitted(self, "predictor_")
        sf = self.sigma_f_ if sigma_f is None else float(as_positive("sigma_f", sigma_f))
        ell = (
            self.length_scale_
            if length_scale is None
            else as_positive("length_scale", length_scale)
        )
        sn = self.sigma_n_ if sigma_n is None else float(as_positive("sigma_n", sigma_n))
        c = getattr(self, "mean_constant_", 0.0) if mean_constant is None else float(mean_constant)
        Z = self._features(self.X_train_)
        r = self.y_train_ - self._mean_values(self.X_train_)
        theta = pack_theta(sf, ell, sn)
        if getattr(self, "_censored", None) is not None:
            Kf = ard_kernel(Z, Z, sf, ell, self.kernel)
            return censored.run_ep(Kf, r, sn**2, self._censored, c).log_z
        return log_marginal_likelihood(theta, Z, r, mean_constant=c, kernel=self.kernel)

    # ------------------------------------------------------------- state
    def get_state(self) -> GPState:
        """The numbers that make this fitted model (:mod:`affordance.gp.state`)."""
        return state.capture(self)

    @classmethod
    def from_state(cls, gp_state: GPState, **settings) -> SlipBoundGP:
        """The fitted model of :meth:`get_state`'s ``gp_state`` with constructor ``settings``.

        Refits nothing (identical predictions).  Raises :class:`~affordance.gp.state.StateError`
        naming the part that is wrong: settings, censoring, a prior mean that does not give
        ``gp_state.mean_at_train``, or numbers that do not make a finite model.
        """
        try:
            gp = cls(**settings)
            _checks.check_settings(gp)
        except (TypeError, ValueError) as exc:
            raise StateError("settings", str(exc)) from None
        state.restore(gp, gp_state)
        return gp

    # ------------------------------------------------------------- persistence
    def save(self, path) -> None:
        """Write the fitted model to ``path``: versioned JSON + npz, atomic (see ``gp.io``)."""
        io.save_model(self, path)

    @classmethod
    def load(cls, path, *, mean=None) -> SlipBoundGP:
        """Read a model written by :meth:`save` (raises ``GPFormatError`` on a wrong file).

        ``mean``: the custom prior-mean function of a model fitted with one (a file holds no
        code, only the function's name; see :mod:`affordance.gp.io`).
        """
        return io.load_model(path, expected=cls, mean=mean)
