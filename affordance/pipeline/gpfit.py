"""One procedure's slip-bound GP, fitted the pipeline's way, and whether it can vouch for it.

:func:`fit_procedure` turns one training procedure's events into a
:class:`~affordance.gp.SlipBoundGP`:

1. **noise**: the extraction noise of the procedure (its replicates pooled with the lab
   calibration, :func:`affordance.pipeline.noise.estimate_noise`); with ``noise="measured"``
   ML-II's ``sigma_n`` is kept inside its 99 % confidence interval, so an unresolved edge
   cannot be explained as noise; ``"free"`` is [Vina]'s ML-II (with the
   ``min_noise_fraction`` floor);
2. **kernel and warp**: the candidates of ``kernels`` (squared exponential, [Vina]'s, and
   the Matérn family, which can follow a label's edge) on the pose itself and on the
   pose warped by the arc length of the measured profiles for each ``warps`` strength
   (:mod:`affordance.gp.warp`: a length scale that is short at the edges and long on a
   plain face; an edge stretches the axis over the pads' patch radius around it, the width
   over which one friction edge shapes the slip limit), fitted by ML-II and chosen by the
   interleaved two-fold predictive density
   (:func:`affordance.gp.select_kernel`, ``criterion="cv2"``: predictions between poses,
   where a kernel too smooth for an edge is overconfident);
3. **bias and systematic floor**: the procedure's calibrated mean bias divided out of its
   readings (``FitConfig.correct_bias``), and what the calibration cannot correct (the
   spread about that bias, the world's pose-to-pose roughness) with the sensor's gain
   accuracy added to every band (``systematic_rel``);
4. **adequacy** (the misfit flag): the model cannot vouch for its band when an ML-II fit
   with a free noise level puts ``sigma_n`` above the measured noise's interval (it would
   call structure noise), when its leave-one-out residuals are too large for that noise
   (``sum z^2`` beyond the chi-square ``1 - misfit_alpha`` quantile), or when one pose is
   not predicted by its neighbours (``|z|`` beyond the Bonferroni ``misfit_alpha``
   quantile over the poses: one pose inside a sticker), or (with ``config.min_feature_m``
   set) when two neighbouring poses are so far apart that a friction feature that wide
   could lie between them untouched (:func:`max_pose_gap_m`).  A model flagged for
   the first reason keeps the free fit (its nugget widens the band everywhere, the
   conservative reading of structure it cannot place), and the affordance model built
   from it answers no query safe (:attr:`affordance.query.AffordanceModel.adequacy_notes`).
"""

from __future__ import annotations

import dataclasses as dc
import itertools
import warnings

import numpy as np
import pandas as pd
from scipy import stats

from affordance.gp import SlipBoundGP, select_kernel
from affordance.gp.warp import arc_length_warp
from affordance.pipeline.noise import CALIBRATION, ErrorBudget, NoiseEstimate, estimate_noise
from affordance.soft_contact import hydroelastic_sphere_contact_radius
from affordance.station.hardware import LEFT_HAND

__all__ = ["Adequacy", "ProcedureFit", "fit_procedure", "max_pose_gap_m", "pose_gaps"]


@dc.dataclass(frozen=True)
class Adequacy:
    """Whether a GP can vouch for its band, and why not.

    ``free_sigma_n``: ML-II's ``sigma_n`` with the noise level free; ``noise_upper``: the
    measured noise's 99 % upper bound; ``loo_chi2`` / ``loo_chi2_limit``: ``sum z_i^2`` of
    the standardized leave-one-out residuals and its chi-square limit.  ``suspect_pose_m``:
    the pose its neighbours do not predict (None when every pose is predicted);
    ``gaps_m``: the pairs of neighbouring poses too far apart to vouch for a feature between
    them (empty: none, or unchecked).  Both are where the report says the
    model is not trustworthy.
    """

    adequate: bool
    notes: tuple[str, ...]
    free_sigma_n: float
    noise_upper: float
    loo_rms_z: float
    loo_max_abs_z: float
    loo_chi2: float
    loo_chi2_limit: float
    suspect_pose_m: float | None = None
    gaps_m: tuple[tuple[float, float], ...] = ()

    def to_dict(self) -> dict:
        d = dc.asdict(self)
        d["notes"] = list(self.notes)
        d["gaps_m"] = [list(g) for g in self.gaps_m]
        return d


@dc.dataclass(frozen=True)
class ProcedureFit:
    """A procedure's fitted GP with its noise estimate, kernel choice and adequacy."""

    procedure: str
    gp: SlipBoundGP
    noise: NoiseEstimate
    adequacy: Adequacy
    kernel_table: pd.DataFrame | None
    warnings: tuple[str, ...]

    def to_dict(self) -> dict:
        return {
            "procedure": self.procedure,
            "kernel": self.gp.kernel,
            "noise": self.noise.to_dict(),
            "adequacy": self.adequacy.to_dict(),
            "kernel_selection": None if self.kernel_table is None
            else self.kernel_table.to_dict(orient="records"),
        }  # fmt: skip


def _settings(config, y: np.ndarray, noise: NoiseEstimate) -> dict:
    if config.noise == "measured":
        bounds = noise.bounds(config.misfit_alpha)
    else:
        floor = config.min_noise_fraction * float(np.mean(np.abs(y)))
        bounds = (floor, 10.0 * float(np.sqrt(np.mean(y * y)))) if floor > 0.0 else "auto"
    return {"backend": config.backend, "mean": config.mean, "n_restarts": config.n_restarts,
            "random_state": config.random_state, "sigma_n_bounds": bounds,
            "systematic_rel": noise.systematic_rel if config.systematic else 0.0}  # fmt: skip


_SCORE = {"loo": "loo_log_predictive", "cv2": "cv2_log_predictive", "bic": "bic"}


def contact_radius_m(grip_N: float) -> float:
    """The left pads' contact patch radius at ``grip_N`` (m): the width over which one
    friction edge shapes the slip limit (6.0 mm at 10 N, 7.5 mm at 25 N;
    :func:`affordance.soft_contact.hydroelastic_sphere_contact_radius`)."""

    pad = LEFT_HAND.sphere_pad
    return float(hydroelastic_sphere_contact_radius(grip_N, pad.radius_m, pad.modulus_Pa))


def max_pose_gap_m(grip_N: float, min_feature_m: float) -> float:
    """The widest spacing of neighbouring poses at which every friction feature at least
    ``min_feature_m`` wide is brushed by some pose's patch (m): ``min_feature_m + 2 a``, the
    pads' contact radius ``a`` on either side (25 mm for 10 mm at 25 N).  Why: the edge
    search and the misfit flag only see what some pose's patch touched."""
    return float(min_feature_m) + 2.0 * contact_radius_m(grip_N)


def pose_gaps(x, limit_m: float) -> list[tuple[float, float]]:
    """The intervals between neighbouring distinct poses ``x`` (m) wider than ``limit_m``.

    >>> pose_gaps([0.0, 0.01, 0.05, 0.05, 0.06], 0.025)
    [(0.01, 0.05)]
    """
    xs = np.unique(np.round(np.asarray(x, dtype=float).reshape(-1), 9))
    return [(float(a), float(b)) for a, b in itertools.pairwise(xs) if b - a > limit_m]


def _fit(X, y, censored, config, settings: dict, caught: list[str], profiles, dilate_m):
    """Every (warp, kernel) candidate; the best by ``config.kernel_criterion`` (ties, within
    0.1 nats, to the weaker warp and the smoother kernel)."""
    best, tables = None, []
    for kappa in config.warps:
        warp = arc_length_warp(profiles, kappa, dilate_m) if kappa > 0 else None
        with warnings.catch_warnings(record=True) as ws:
            warnings.simplefilter("always")
            gp, sel = select_kernel(X, y, candidates=config.kernels, censored=censored,
                                    criterion=config.kernel_criterion, input_warp=warp,
                                    **settings)  # fmt: skip
        table = sel.to_pandas().assign(warp_kappa_m=kappa)
        tables.append(table)
        row = table[table["chosen"]].iloc[0]
        score = -0.5 * row["bic"] if config.kernel_criterion == "bic" else row[
            _SCORE[config.kernel_criterion]]  # fmt: skip
        if best is None or score > best[0] + 0.1:
            best = (score, gp, [f"{w.category.__name__}: {w.message}" for w in ws], kappa)
    _, gp, msgs, kappa = best
    caught += msgs
    table = pd.concat(tables, ignore_index=True)
    table["chosen"] = table["chosen"] & (table["warp_kappa_m"] == kappa)
    return gp, table


def adequacy(gp: SlipBoundGP, free_sigma_n: float, noise: NoiseEstimate, alpha: float,
             gap_limit_m: float | None = None, poses=None) -> Adequacy:  # fmt: skip
    """The misfit flag of ``gp`` (see the module doc); ``gap_limit_m``: the widest spacing
    of ``poses`` (default its training poses; with those of the procedures that see the same
    friction map, whose edges its acquisition follows) that vouches for every feature
    (:func:`max_pose_gap_m`; None: unchecked)."""
    upper = noise.bounds(alpha)[1]
    loo_all = gp.loo()
    loo = loo_all.summary
    chi2 = float(loo.n * loo.rms_z**2)
    limit = float(stats.chi2.ppf(1.0 - alpha, max(loo.n, 1)))
    z_crit = float(stats.norm.isf(alpha / (2.0 * max(loo.n, 1))))  # Bonferroni over the poses
    notes, suspect = [], None
    if free_sigma_n > upper:
        notes.append(
            f"ML-II explains part of the data as noise: sigma_n = {free_sigma_n:.3g} with the "
            f"noise level free, but the extraction's noise is at most {upper:.3g} (99 %): "
            "unresolved structure, more poses are needed where the data change"
        )
    if chi2 > limit:
        notes.append(
            f"leave-one-out residuals too large for the measured noise (rms z = "
            f"{loo.rms_z:.2f}, max |z| = {loo.max_abs_z:.1f}; sum z^2 = {chi2:.3g} > {limit:.3g})"
        )
    exact = loo_all.censored == 0
    worst = int(np.argmax(np.where(exact, np.abs(loo_all.z), -np.inf)))
    if exact.any() and abs(loo_all.z[worst]) > z_crit:
        suspect = float(gp.X_train_[worst, 0])
        notes.append(
            f"the pose x = {gp.X_train_[worst, 0]:.4g} m is not predicted by its neighbours "
            f"(leave-one-out z = {loo_all.z[worst]:+.1f}, beyond {z_crit:.2f}): structure "
            "between the poses that the model cannot place"
        )
    poses = gp.X_train_[:, 0] if poses is None else poses
    gaps = [] if gap_limit_m is None else pose_gaps(poses, gap_limit_m)
    if gaps:
        a, b = max(gaps, key=lambda g: g[1] - g[0])
        notes.append(
            f"poses up to {1e3 * (b - a):.0f} mm apart (between x = {a:.4g} and {b:.4g} m): "
            f"a friction feature (a tape, a label) could lie between them unseen; poses at "
            f"most {1e3 * gap_limit_m:.0f} mm apart vouch for the band there"
        )
    return Adequacy(not notes, tuple(notes), float(free_sigma_n), float(upper),
                    float(loo.rms_z), float(loo.max_abs_z), chi2, limit, suspect,
                    tuple(gaps))  # fmt: skip


def fit_procedure(
    procedure: str,
    X: np.ndarray,
    y: np.ndarray,
    rows: pd.DataFrame,
    config,
    *,
    grip_N: float,
    censored=None,
    budget: ErrorBudget | None = None,
    shared=(),
    adequacy_check: bool = True,
) -> ProcedureFit:
    """Fit ``procedure``'s GP on ``X`` (n, 1), ``y`` (n,) (see the module doc).

    ``rows``: the episodes behind ``X, y`` (for their replicates); ``config``: a
    :class:`~affordance.pipeline.fit.FitConfig`; ``grip_N``: the reference grip force the
    values were moved to; ``censored``: per-point codes (0 exact, +1 a lower bound);
    ``shared``: ``(x, y)`` profiles of procedures that measure the same friction map (their
    edges stretch the warp too); ``adequacy_check=False`` skips the free-noise fit (an
    adaptive round's acquisition does not need the flag).
    """
    budget = CALIBRATION[procedure] if budget is None else budget
    if config.sensor_gain_rel:
        budget = dc.replace(budget, sensor_gain_rel=config.sensor_gain_rel)
    exact = np.ones(len(y), bool) if censored is None else np.asarray(censored) == 0
    if not config.correct_bias:
        budget = dc.replace(budget, mean_bias_rel=None)
    # the procedure's calibrated mean bias divided out of its readings (not out of a censored
    # bound: that is the largest load applied, not an extracted onset)
    y = np.where(exact, np.asarray(y, dtype=float) / (1.0 + budget.mean_bias_at(grip_N)), y)
    noise = estimate_noise(procedure, rows[exact], y[exact], grip_N=grip_N, budget=budget)
    caught: list[str] = []
    settings = _settings(config, y, noise)
    # the warp follows every value, a censored bound too: the rise to it is an edge
    gp, table = _fit(X, y, censored, config, settings, caught, [(X[:, 0], y), *shared],
                     contact_radius_m(grip_N))  # fmt: skip
    free = None
    if adequacy_check and config.noise == "measured":
        free = SlipBoundGP(**{**gp.get_params(), "sigma_n_bounds": "auto"})
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            free.fit(X, y, censored=censored)
    free_sigma = float(gp.sigma_n_ if free is None else free.sigma_n_)
    limit = None if config.min_feature_m is None else max_pose_gap_m(grip_N, config.min_feature_m)
    poses = np.concatenate([X[:, 0], *(np.asarray(x, float) for x, _ in shared)])
    ok = adequacy(gp, free_sigma, noise, config.misfit_alpha, limit, poses)
    if free is not None and not ok.adequate and free_sigma > ok.noise_upper:
        # the data hold structure the model cannot resolve: keep ML-II's own nugget, whose
        # band spreads that misfit over every pose (conservative), and the flag
        caught.append(f"{procedure}: not adequate, the free-noise fit's band is kept")
        gp = free
    return ProcedureFit(procedure, gp, noise, ok, table, tuple(caught))
