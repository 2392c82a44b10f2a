"""Choosing the kernel of one slip GP by a principled criterion.

:func:`select_kernel` fits a :class:`~affordance.gp.SlipBoundGP` with each
candidate kernel (ML-II each) and keeps one by

* ``criterion="loo"`` (default): the leave-one-out predictive log density
  at the ML-II hyperparameters (GPML Eqs. 5.10-5.12, :mod:`affordance.gp.loo`).
  What the stability boundary needs is a calibrated prediction at poses the
  robot has not tried; LOO scores exactly that, point by point, and punishes
  both a band too narrow at a step and one too wide elsewhere.
* ``criterion="cv2"``: the interleaved two-fold predictive log density
  (:mod:`affordance.gp.crossval`): every other pose predicted from the rest, so each
  held-out pose lies in a gap of a design half as dense; it sees a kernel that is
  overconfident between the poses, which LOO on a dense design cannot.
* ``criterion="bic"``: ``BIC = -2 log p(y | X, theta*) + p log n`` (Schwarz
  1978), with ``p`` the number of hyperparameters. All the kernels here have
  the same ``p`` (``sigma_f``, one length scale per feature, ``sigma_n`` and a
  constant mean if any), so the penalty is the same for every candidate and
  BIC ranks them exactly as the marginal likelihood does; it is reported so
  that tables stay comparable with models of another size.

Ties (scores within ``tie_nats`` nats of the best; ``2 tie_nats`` in BIC
units) go to the smoothest kernel (order of :data:`~affordance.gp.kernel.KERNELS`:
SE, then Matérn 5/2, 3/2, 1/2), so [Vina]'s SE stays unless the data
argue against it. The default 0.1 nats only settles degenerate ties (every
kernel fitting a constant, length scales on their upper bound): a wider
tolerance would hand a step back to the smooth kernels, whose bands miss it.

LOO scores the training poses only. Between samples a feature narrower than
the spacing (a tape between two poses) is invisible to it, as to the marginal
likelihood; there the design has to add poses.
"""

from __future__ import annotations

import warnings
from dataclasses import asdict, dataclass, replace

import numpy as np

from affordance._validation import as_nonnegative
from affordance.gp.crossval import cv_predictions
from affordance.gp.estimator import SlipBoundGP
from affordance.gp.kernel import KERNELS, check_kernel

__all__ = ["CRITERIA", "KernelCandidate", "KernelSelection", "select_kernel"]

CRITERIA = ("loo", "cv2", "bic")


@dataclass(frozen=True)
class KernelCandidate:
    """One fitted candidate (hyperparameters in the targets' and features' units)."""

    kernel: str
    lml: float  # log marginal likelihood at ML-II (EP's log Z with censored points), nats
    bic: float  # -2 lml + p log n
    loo_log_predictive: float  # sum over all points, nats (a bound: log P of the bound)
    loo_rms_z: float  # over the exact points
    loo_max_abs_z: float
    cv2_log_predictive: float  # interleaved two-fold, summed over the exact points, nats
    cv2_rms_z: float
    sigma_f: float
    sigma_n: float
    length_scale: tuple[float, ...]
    converged: bool
    n_warnings: int  # warnings the fit raised (bound, convergence)
    chosen: bool


@dataclass(frozen=True)
class KernelSelection:
    """The table of :func:`select_kernel`: one :class:`KernelCandidate` per kernel."""

    criterion: str
    chosen: str
    candidates: tuple[KernelCandidate, ...]

    def to_pandas(self):
        """One row per candidate; ``length_scale`` as columns ``length_scale_0..``."""
        import pandas as pd

        rows = []
        for c in self.candidates:
            row = asdict(c)
            for j, value in enumerate(row.pop("length_scale")):
                row[f"length_scale_{j}"] = value
            rows.append(row)
        return pd.DataFrame(rows)


def _check_candidates(candidates) -> tuple[str, ...]:
    if isinstance(candidates, str):
        candidates = (candidates,)
    names = tuple(check_kernel(c) for c in candidates)
    if not names:
        raise ValueError("candidates must name at least one kernel, got none")
    if len(set(names)) != len(names):
        raise ValueError(f"candidates must not repeat a kernel, got {names!r}")
    return names


def _fit_one(X, y, censored, kernel: str, settings: dict):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        gp = SlipBoundGP(kernel=kernel, **settings).fit(X, y, censored=censored)
    loo = gp.loo()
    cv = cv_predictions(gp, 2)
    n = gp.X_train_.shape[0]
    p = gp.length_scale_.size + 2 + (gp.mean == "constant")
    row = KernelCandidate(
        kernel=kernel,
        lml=float(gp.log_marginal_likelihood_),
        bic=float(-2.0 * gp.log_marginal_likelihood_ + p * np.log(n)),
        loo_log_predictive=float(np.sum(loo.log_predictive)),
        loo_rms_z=loo.summary.rms_z,
        loo_max_abs_z=loo.summary.max_abs_z,
        cv2_log_predictive=cv.log_predictive_density,
        cv2_rms_z=cv.rms_z,
        sigma_f=float(gp.sigma_f_),
        sigma_n=float(gp.sigma_n_),
        length_scale=tuple(float(v) for v in gp.length_scale_),
        converged=bool(gp.converged_ and gp.ep_converged_),
        n_warnings=len(caught),
        chosen=False,
    )
    return gp, row, caught


def select_kernel(
    X,
    y,
    candidates=KERNELS,
    criterion: str = "loo",
    censored=None,
    tie_nats: float = 0.1,
    **gp_settings,
) -> tuple[SlipBoundGP, KernelSelection]:
    """Fit one GP per candidate kernel and keep the best by LOO or BIC (see module doc).

    Parameters
    ----------
    X : array (n, n_features)
        Grasp-pose features (feature units, e.g. m).
    y : array (n,)
        Slip thresholds (N or N m); at a censored point its bound.
    candidates : sequence of str
        Kernel names from :data:`~affordance.gp.kernel.KERNELS` (default: all four).
    criterion : {"loo", "cv2", "bic"}
        ``"loo"``: largest LOO log predictive (the default, see module doc);
        ``"bic"``: smallest BIC.
    censored : None or array (n,)
        As :meth:`SlipBoundGP.fit` (0 exact, +1 / -1 a bound).
    tie_nats : float
        Scores within this many nats of the best count as tied; the smoothest
        tied kernel wins. Default 0.1 (degenerate ties only, see module doc).
    **gp_settings
        Other :class:`SlipBoundGP` settings (backend, mean, bounds, ...), the same
        for every candidate.

    Returns
    -------
    (SlipBoundGP, KernelSelection)
        The chosen fitted model (its fit's warnings re-raised) and the table.
    """
    names = _check_candidates(candidates)
    if criterion not in CRITERIA:
        raise ValueError(f"criterion must be one of {CRITERIA}, got {criterion!r}")
    if "kernel" in gp_settings:
        raise ValueError("pass the kernels as candidates=..., not kernel=...")
    tie = float(as_nonnegative("tie_nats", tie_nats))
    fits = [_fit_one(X, y, censored, name, gp_settings) for name in names]
    if criterion == "loo":
        score = np.array([row.loo_log_predictive for _, row, _ in fits])
    elif criterion == "cv2":
        score = np.array([row.cv2_log_predictive for _, row, _ in fits])
    else:
        score = np.array([-0.5 * row.bic for _, row, _ in fits])  # nats, larger is better
    score = np.where(np.isfinite(score), score, -np.inf)
    tied = [i for i in range(len(fits)) if score[i] >= np.max(score) - tie]
    best = min(tied, key=lambda i: KERNELS.index(names[i]))
    rows = tuple(replace(row, chosen=i == best) for i, (_, row, _) in enumerate(fits))
    gp, _, caught = fits[best]
    for w in caught:
        warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    return gp, KernelSelection(criterion=criterion, chosen=names[best], candidates=rows)
