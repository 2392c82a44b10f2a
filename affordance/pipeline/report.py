"""Calibration of a fitted campaign against its test pushes and the simulator's ground truth.

The numbers of the main job's ``summary.json`` ([Vina] Sec. V-B, Figs. 10-12):

* **Test-push coverage.**  A test push slips under a *combined* load ``(f_t*, |tau_n*|)``,
  so it is compared with the limit surface, not with one GP alone (its ``f_t*`` is far below
  ``f_slip``: compared with the f_slip boundary directly, every torque-dominated push would
  "fail").  For ``f_slip`` the push implies the force limit along the surface through it,
  ``F_imp = f* / F_max(tau*/T_mean)``, which is compared with the f_slip GP's **lower bound**
  exactly as a pure-force test point in Fig. 10 (equivalently ``lambda(f*/F_lo, tau*/T_mean)
  >= 1``); same for ``tau_slip`` with the roles swapped.  A push tells something about one
  bound only where the *other* component is a minor share of its limit: with ``y =
  tau*/T_mean`` the relative error of ``F_imp`` is ``y / (1 - y)`` times that of ``T_mean``
  on the linear surface (19x at ``y = 0.95``), so only pushes with ``y <= max_other_ratio``
  (default 0.5: at most 1x) are *informative* for ``f_slip`` (``f*/F_mean <=
  max_other_ratio`` for ``tau_slip``); the others are counted and their would-be fraction
  is reported under ``ill_conditioned``, but they are not the calibration.  With no
  informative push the fraction is ``None``.  ``joint``: the event lies on or outside the
  lower-bound surface of both GPs (the model would not have called it safe), every push.
  The surface is the model's.
* **Ground-truth coverage.**  The *simulated world's* slip limits on a dense grid over the
  training poses, at the training grip force: the pads' hydroelastic contact polygons of one
  settled static station grasp slid to each grid pose, as Drake cuts them there
  (:func:`affordance.procedures.contact_patch.sweep_contact_patch`; a varying thickness:
  grasps measured along the poses), integrated against the object's ``mu_s(x_O)``
  (:func:`affordance.station.truth.simulated_slip_limits`) -- the truth of the tetrahedral
  pad meshes, which on a striped object ripples from pose to pose (~0.3 % RMS on tau_slip:
  ``docs/experiments/truth_ripple.md``), whose slip torques are 1-2 % below the
  continuous finite-depth sphere (and ~6 % below its small-depth formula).  Reported: the
  fraction inside the model's two-sided ``k``-sigma *latent* band (the headline), the
  observation band's and the lower bound's coverage (the stability boundary ``mean - k
  sigma`` is the observation band's), the mean band width relative to the mean signal and
  to its range (latent; ``*_observation``: the observation band's); ``detail.analytic`` the
  same against the object's analytic limits
  (:meth:`affordance.station.objects.ObjectSpec.ground_truth_f_slip_N`).  A dry run
  (synthetic episodes made from the analytic limits) is compared with the analytic limits.
  Where censored episodes trained a GP (no slip up to the procedure's load ceiling),
  ``below_ceiling`` repeats the latent coverage on the poses whose truth is below the
  smallest censored bound (what the procedure could measure) and gives the share above it
  that lies above the lower bound (all a censored bound can vouch for there).
  Also ``rms_z_*`` / ``max_abs_z_*``: the RMS and largest standardized error
  ``(truth - mean) / sd`` per band (about 1 and 2-3 for a calibrated band; below 1 too wide,
  above too narrow), and the GP's ``sigma_n``.

  Which band: the truth is a noise-free function of the pose, so its band is the latent
  one (scikit-learn issue #22945: the observation band adds ``sigma_n**2`` for a *new
  measurement* and over-covers a noise-free truth by construction).  An earlier version
  headlined the observation band, arguing that where ML-II's ``sigma_n`` is far above the
  extraction noise it is unresolved structure of the truth (a nugget) that an unobserved
  pose shares.  The default campaign refutes that for the zero-mean fit: its ``sigma_n``
  (0.28 N on f_slip) is 5x the data's error against the truth (~0.06 N), yet the latent
  band is calibrated (RMS z 0.92-0.95) and the observation band 1.8x too wide (RMS z
  0.56-0.58): the excess is the interpolant's misfit at the data, not error at other poses.
* **Simulated truth.**  The simulator's slip-onset loads of the training episodes (their
  ``gt_`` values, from the contact results) inside the band, and their difference from the
  object's analytic values: where the two disagree, the analytic coverage above measures the
  simulator's deviation from its object model as much as the GP's calibration.
* **Extraction error.**  ``|value - gt| / gt`` of every completed sliding (``f_slip_N`` vs
  ``gt_f_slip_N``), pushing and rotating (``tau_slip_Nm`` vs ``gt_tau_slip_Nm``) episode.
* **Consistency** (Fig. 12).  :func:`affordance.gp.consistency_test` of each tau_slip GP
  (pushing-, rotating-trained) on the test pushes' implied slip torques
  ``T_imp = |tau*| / M_max(f*/F_mean)`` on the ``projection`` surface (default the virtual
  surface of the pads' pressure, [Costanzo]), for torque-dominated pushes
  (``f*/F_mean <= max_force_ratio``) where the projection is well conditioned.

``gt_*`` columns and the object's ground truth are used here only, never for fitting.
"""

from __future__ import annotations

import json
import math
import platform
from importlib import metadata
from pathlib import Path

import numpy as np
import pandas as pd

from affordance.dataset import software_versions
from affordance.dataset._io import atomic_write
from affordance.pipeline.consistency import consistency, implied_limits
from affordance.pipeline.fit import FitResult, training_poses
from affordance.pipeline.trust import intervals, trust_region
from affordance.pipeline.truth import (
    TRUTH_GRID,
    find_object_spec,
    ground_truth_curves,
    is_dry_run,
    object_spec_for,
    truth_patch,
)
from affordance.pipeline.unsafe import unsafe_answers

__all__ = [
    "build_summary",
    "consistency",
    "extraction_error",
    "find_object_spec",
    "ground_truth_coverage",
    "implied_limits",
    "informative_pushes",
    "is_dry_run",
    "object_spec_for",
    "push_coverage",
    "sanitize",
    "truth_patch",
    "unsafe_answers",
    "versions",
    "write_summary",
]

_KEYS = ("f_slip", "tau_slip")


def sanitize(obj):
    """JSON-ready copy: numpy scalars to Python, NaN / inf to ``None``, tuples to lists."""
    if isinstance(obj, dict):
        return {str(k): sanitize(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [sanitize(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return [sanitize(v) for v in obj.tolist()]
    if isinstance(obj, bool | np.bool_):
        return bool(obj)
    if isinstance(obj, int | np.integer):
        return int(obj)
    if isinstance(obj, float | np.floating):
        v = float(obj)
        return v if math.isfinite(v) else None
    return obj


def _frac(mask: np.ndarray) -> float | None:
    return float(np.mean(mask)) if mask.size else None


# ------------------------------------------------------------------------------ test pushes
def informative_pushes(f, tau, F_ref, T_ref, max_other_ratio: float = 0.5):
    """Masks ``(for_f, for_tau)`` of pushes whose implied limit is well conditioned.

    For ``f_slip``: ``tau / T_ref <= max_other_ratio``; for ``tau_slip``: ``f / F_ref <=
    max_other_ratio`` (see the module doc).

    >>> for_f, for_tau = informative_pushes([1.0, 8.0], [0.09, 0.01], 10.0, 0.1)
    >>> for_f.tolist(), for_tau.tolist()
    ([False, True], [True, False])
    """
    arrays = (np.asarray(v, dtype=float) for v in (f, tau, F_ref, T_ref))
    f, tau, F_ref, T_ref = np.broadcast_arrays(*arrays)
    y = np.divide(tau, T_ref, out=np.full(f.shape, np.inf), where=T_ref > 0)
    x = np.divide(f, F_ref, out=np.full(f.shape, np.inf), where=F_ref > 0)
    return y <= max_other_ratio, x <= max_other_ratio


def push_coverage(result: FitResult, events: pd.DataFrame, *, max_other_ratio: float = 0.5) -> dict:
    """Coverage of the test pushes by the lower-bound limit surface (see the module doc)."""
    x, f, t = result.push_loads(events)
    model = result.model
    out = {"n_events": int(x.size), "surface": model.surface, "k_sigma": model.k_sigma,
           "max_other_ratio": float(max_other_ratio)}  # fmt: skip
    if x.size == 0:
        return {**out, "f_slip": None, "tau_slip": None, "joint": None,
                "n_informative": {"f_slip": 0, "tau_slip": 0},
                "ill_conditioned": {}}  # fmt: skip
    mf, sf, mt, st, _ = model.slip_limits(x.reshape(-1, 1))
    k = model.k_sigma
    F_lo, T_lo = np.maximum(mf - k * sf, 0.0), np.maximum(mt - k * st, 0.0)
    F_imp, T_imp = implied_limits(model.shape_, f, t, mf, mt)
    ok_f, ok_t = informative_pushes(f, t, mf, mt, max_other_ratio)
    inf_f, inf_t = np.isfinite(F_imp) & ok_f, np.isfinite(T_imp) & ok_t
    bad_f, bad_t = np.isfinite(F_imp) & ~ok_f, np.isfinite(T_imp) & ~ok_t
    held = (F_lo > 0) & (T_lo > 0)
    lam = np.where(
        held,
        np.asarray(model.shape_.load_ratio(f / np.where(held, F_lo, 1.0),
                                           t / np.where(held, T_lo, 1.0)), float),
        np.inf,
    )  # fmt: skip
    return {
        **out,
        "f_slip": _frac(F_imp[inf_f] >= F_lo[inf_f]),
        "tau_slip": _frac(T_imp[inf_t] >= T_lo[inf_t]),
        "joint": _frac(lam >= 1.0 - 1e-9),
        "n_informative": {"f_slip": int(inf_f.sum()), "tau_slip": int(inf_t.sum())},
        "ill_conditioned": {
            "f_slip": _ill(F_imp, F_lo, t / mt, bad_f),
            "tau_slip": _ill(T_imp, T_lo, f / mf, bad_t),
        },
    }


def _ill(implied, lower, other_ratio, mask) -> dict:
    """Ill-conditioned pushes: count, would-be fraction above the bound, least other share."""
    return {
        "n": int(mask.sum()),
        "fraction_above": _frac(implied[mask] >= lower[mask]),
        "other_ratio_min": float(np.min(other_ratio[mask])) if mask.any() else None,
    }


# ------------------------------------------------------------------------------ ground truth
def simulated_truth(result: FitResult, events: pd.DataFrame) -> dict:
    """The simulator's own slip-onset loads (``gt_f_slip_N`` / ``gt_tau_slip_Nm`` of the
    training episodes) against the band, and against the object's analytic values
    (``gt_expected_*`` columns, where the procedures record them)."""
    k = result.model.k_sigma
    ok = events["status"] == "completed"
    out = {}
    for key, proc, col, gp in (
        ("f_slip", "sliding", "f_slip_N", result.f_slip_gp),
        ("tau_slip", result.tau_procedure, "tau_slip_Nm", result.tau_slip_gp),
    ):
        rows = events[ok & (events["procedure"] == proc)]
        gt = rows[f"gt_{col}"].to_numpy(float)
        x, _ = training_poses(rows, result.config.pose)
        keep = np.isfinite(gt) & np.isfinite(x)
        entry: dict = {"n": int(keep.sum()), "in_band": None, "vs_analytic_median": None,
                       "vs_analytic_max": None}  # fmt: skip
        if keep.any():
            m, sd = gp.predict(x[keep].reshape(-1, 1), return_std=True, kind="observation")
            entry["in_band"] = float(np.mean(np.abs(gt[keep] - m) <= k * sd))
        exp_col = f"gt_expected_{col}"
        if exp_col in rows:
            e = rows[exp_col].to_numpy(float)
            both = keep & np.isfinite(e) & (e > 0)
            if both.any():
                rel = np.abs(gt[both] - e[both]) / e[both]
                entry["vs_analytic_median"] = float(np.median(rel))
                entry["vs_analytic_max"] = float(np.max(rel))
        out[key] = entry
    return out


def _band_coverage(result: FitResult, x: np.ndarray, f_gt, t_gt) -> tuple[dict, dict]:
    k = result.model.k_sigma
    X = x.reshape(-1, 1)
    cover, detail = {}, {}
    for key, gp, gt in (("f_slip", result.f_slip_gp, f_gt), ("tau_slip", result.tau_slip_gp, t_gt)):
        mo, so = gp.predict(X, return_std=True, kind="observation")
        ml, sl = gp.predict(X, return_std=True, kind="latent")
        cover[key] = float(np.mean(np.abs(gt - ml) <= k * sl))
        width, width_obs = 2.0 * k * float(np.mean(sl)), 2.0 * k * float(np.mean(so))
        span, level = float(np.ptp(gt)), float(np.mean(np.abs(gt)))
        z_obs, z_lat = (gt - mo) / so, (gt - ml) / np.where(sl > 0, sl, np.inf)
        detail[key] = {
            "latent_band": cover[key],
            "observation_band": float(np.mean(np.abs(gt - mo) <= k * so)),
            "rms_z_observation": float(np.sqrt(np.mean(z_obs**2))),
            "rms_z_latent": float(np.sqrt(np.mean(z_lat**2))),
            "max_abs_z_observation": float(np.max(np.abs(z_obs))),
            "max_abs_z_latent": float(np.max(np.abs(z_lat))),
            "sigma_n": float(gp.sigma_n_),
            "above_lower_bound": float(np.mean(gt >= mo - k * so)),
            "mean_band_width": width,
            "relative_band_width_to_mean": width / level,
            "relative_band_width_to_range": width / span if span > 0 else None,
            "mean_band_width_observation": width_obs,
            "relative_band_width_to_mean_observation": width_obs / level,
            "rmse_of_mean": float(np.sqrt(np.mean((ml - gt) ** 2))),
            "max_abs_error_of_mean": float(np.max(np.abs(ml - gt))),
            # where the report says the model is wrong: the truth outside the latent band
            "outside_band_m": intervals(x, np.abs(gt - ml) > k * sl),
        }
        ceiling = _ceiling(gp)
        if ceiling is not None:  # the procedure could not load beyond: a bound, not a value
            seen = gt < ceiling
            detail[key]["below_ceiling"] = {
                "ceiling": ceiling,
                "share_of_grid": float(np.mean(seen)),
                "latent_band": float(np.mean(np.abs(gt - ml)[seen] <= k * sl[seen]))
                if seen.any() else None,
                "above_lower_bound_beyond": float(np.mean(gt[~seen] >= (ml - k * sl)[~seen]))
                if (~seen).any() else None,
            }  # fmt: skip
    return cover, detail


def _ceiling(gp) -> float | None:
    """The smallest censored bound a GP was trained with (None without): no episode could
    load the grasp beyond it, so above it the truth is known only as 'more'."""
    codes = np.asarray(getattr(gp, "censored_", np.zeros(0)), int)
    if not (codes > 0).any():
        return None
    return float(np.min(gp.y_train_[codes > 0]))


def ground_truth_coverage(result: FitResult, spec, *, n_grid: int = TRUTH_GRID,
                          patch=None) -> dict:  # fmt: skip
    """Coverage of the ground truth by the 2-sigma bands (see the module doc).

    ``patch`` (:func:`truth_patch`): the truth is the simulated world's, and
    ``detail["analytic"]`` the same numbers against the analytic limits; ``None``: the
    analytic limits are the truth.
    """
    x, f_gt, t_gt = ground_truth_curves(result, spec, n_grid, patch=patch)
    cover, detail = _band_coverage(result, x, f_gt, t_gt)
    out: dict = {**cover, "n_grid": int(x.size), "k_sigma": result.model.k_sigma,
                 "band": "latent", "pose_range_m": [float(x[0]), float(x[-1])],
                 "truth": "analytic" if patch is None else "simulated"}  # fmt: skip
    if patch is not None:
        _, fa, ta = ground_truth_curves(result, spec, n_grid)
        cover_a, detail_a = _band_coverage(result, x, fa, ta)
        detail["analytic"] = {**cover_a, "detail": detail_a,
                              "simulated_vs_analytic_median": {
                                  "f_slip": float(np.median(f_gt / fa - 1.0)),
                                  "tau_slip": float(np.median(t_gt / ta - 1.0))}}  # fmt: skip
        detail["patch"] = patch.summary()
    out["detail"] = detail
    return out


# ------------------------------------------------------------------------------ extraction
def extraction_error(events: pd.DataFrame) -> dict:
    """Relative error of the extracted slip values against the ``gt_`` columns."""
    ok = events["status"] == "completed"
    parts, per = [], {}
    for proc, col, gt_col in (
        ("sliding", "f_slip_N", "gt_f_slip_N"),
        ("pushing", "tau_slip_Nm", "gt_tau_slip_Nm"),
        ("rotating", "tau_slip_Nm", "gt_tau_slip_Nm"),
    ):
        rows = events[ok & (events["procedure"] == proc)]
        v, gt = rows[col].to_numpy(float), rows[gt_col].to_numpy(float)
        keep = np.isfinite(v) & np.isfinite(gt) & (gt > 0)
        rel = np.abs(v[keep] - gt[keep]) / gt[keep]
        parts.append(rel)
        per[proc] = {
            "n": int(rel.size),
            "median": float(np.median(rel)) if rel.size else None,
            "max": float(np.max(rel)) if rel.size else None,
            # in the value's units, to set against the GP's sigma_n
            "rms": float(np.sqrt(np.mean((v[keep] - gt[keep]) ** 2))) if rel.size else None,
        }
    rel = np.concatenate(parts)
    return {
        "median": float(np.median(rel)) if rel.size else None,
        "max": float(np.max(rel)) if rel.size else None,
        "n": int(rel.size),
        "per_procedure": per,
    }


# ------------------------------------------------------------------------------ summary
def versions() -> dict:
    """Versions of the software that made the summary."""
    out = dict(software_versions())
    out["python"] = platform.python_version()
    for pkg in ("torch", "gpytorch", "scikit-learn", "scipy", "pandas"):
        try:
            out[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:  # pragma: no cover
            out[pkg] = "not installed"
    return out


def episode_counts(events: pd.DataFrame) -> dict:
    """Completed / censored / failed episodes, per procedure and the failures' reasons."""
    counts = {
        "completed": int((events["status"] == "completed").sum()),
        "censored": int((events["status"] == "censored").sum()),
        "failed": int((events["status"] == "failed").sum()),
        "per_procedure": {},
        "failures": [],
    }
    for proc, rows in events.groupby("procedure", sort=True):
        counts["per_procedure"][str(proc)] = {
            s: int((rows["status"] == s).sum()) for s in ("completed", "censored", "failed")
        }
    bad = events[events["status"] == "failed"].sort_values("episode_id")
    counts["failures"] = [
        [str(e), str(r)] for e, r in zip(bad["episode_id"], bad["failure_reason"], strict=True)
    ]
    return counts


def build_summary(
    result: FitResult,
    events: pd.DataFrame,
    *,
    spec=None,
    seed: int | None = None,
    wall_time_s: float | None = None,
    extra: dict | None = None,
    manifest: dict | None = None,
) -> dict:
    """Every number of ``summary.json`` (JSON-ready; ``None`` where not computable).

    ``manifest`` (the dataset's): its campaign picks the ground truth -- the simulated
    world's (:func:`truth_patch`), or the analytic one for a dry run or without a manifest
    (then ``ground_truth_detail.truth`` says ``"analytic"``).
    """
    gt = _ground_truth(result, events, spec, manifest)
    push = push_coverage(result, events)
    unsafe = None if spec is None else _unsafe(result, spec, manifest)
    summary = {
        "seed": seed,
        "test_push_coverage": {k: push[k] for k in _KEYS},
        "test_push_detail": push,
        "ground_truth_coverage": {k: gt[k] for k in _KEYS},
        "ground_truth_detail": gt,
        "unsafe_answers": unsafe,
        "simulated_truth": simulated_truth(result, events),
        "extraction_error": extraction_error(events),
        "consistency": consistency(result, events),
        "episodes": episode_counts(events),
        "model": _model(result),
        "model_adequacy": {
            "adequate": result.model_adequate,
            "notes": list(result.model.adequacy_notes),
        },
        "trust": trust_region(result),
        "object": None if spec is None else spec.name,
        "versions": versions(),
        "wall_time_s": wall_time_s,
    }
    if extra:
        summary.update(extra)
    return sanitize(summary)


def _ground_truth(result: FitResult, events: pd.DataFrame, spec, manifest) -> dict:
    """``ground_truth_detail``: the coverage of the simulated world's truth where its patch
    can be measured, else of the analytic one (``truth_note`` says why), or why none."""
    if spec is None:
        why = find_object_spec(events, manifest)[1] if manifest is not None else None
        return {"f_slip": None, "tau_slip": None, "reason": why or "object ground truth not found"}
    note = None if manifest is not None else "no dataset manifest given"
    try:
        patch = truth_patch(result, spec, manifest) if manifest is not None else None
        gt = ground_truth_coverage(result, spec, patch=patch)
    except (RuntimeError, ValueError) as exc:  # e.g. pads that do not both touch
        note = f"simulated truth unavailable: {exc}"
        gt = ground_truth_coverage(result, spec)
    if note is not None:
        gt["truth_note"] = note
    return gt


def _unsafe(result: FitResult, spec, manifest) -> dict:
    """:func:`unsafe_answers`, or why it cannot be computed."""
    try:
        return unsafe_answers(result, spec, patch=_patch_or_none(result, spec, manifest))
    except (RuntimeError, ValueError) as exc:
        return {"fraction": None, "reason": str(exc)}


def _model(result: FitResult) -> dict:
    """The summary's ``model`` block: settings, fit, hyperparameters, per-procedure checks."""
    return {
        **result.model.settings(),
        "tau_procedure": result.tau_procedure,
        "fit": result.config.to_dict(),
        "n_training": result.n_training,
        "hyperparameters": result.hyperparameters(),
        "fit_warnings": list(result.fit_warnings),
        "procedures": result.adequacy(),
    }


def _patch_or_none(result: FitResult, spec, manifest):
    try:
        return truth_patch(result, spec, manifest) if manifest is not None else None
    except (RuntimeError, ValueError):  # e.g. pads that do not both touch: analytic
        return None


def write_summary(summary: dict, path) -> Path:
    """Write ``summary`` as strict, sorted JSON atomically."""
    path = Path(path)
    text = json.dumps(sanitize(summary), indent=2, sort_keys=True, allow_nan=False) + "\n"
    atomic_write(path, text.encode())
    return path
