"""What the study notebooks (``studies/``) compute, kept here so that they stay thin.

* :func:`setup`: the one setup cell of every notebook -- smoke mode from ``CI``, the report
  folder from ``AFFORDANCE_REPORT_DIR`` (default ``../report``, the main job's beside
  ``studies/``), the figures folder from ``AFFORDANCE_FIGURES_DIR``, matplotlib's inline
  backend in Jupyter (figures show in the notebook and are saved too), and the data;
* :func:`study_data`: the data a notebook works on -- the main job's report (``report/``,
  made by ``affordance run`` and run if missing or incomplete), or in smoke mode (CI) the
  default campaign as a dry run (:func:`affordance.campaign.synthetic.synthetic_episode`) in
  a temporary folder.
* :func:`limit_surface_errors`: linear, elliptic, virtual and fitted limit surfaces on the
  combined-load test pushes, with the error figures of [Bogaard] App. A.
* :func:`pouring_affordance`: [Vina] Fig. 6 -- which grasp poses let a box pivot against a
  bowl's edge (rotate about x_H) before it translates.
"""

from __future__ import annotations

import dataclasses as dc
import hashlib
import os
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

from affordance import __version__
from affordance.campaign import paper_campaign, run_campaign
from affordance.campaign.synthetic import synthetic_episode
from affordance.dataset import load
from affordance.limit_surface import fit_errors
from affordance.pipeline.fit import FitConfig, FitResult, fit_dataset
from affordance.pipeline.generation import report_status
from affordance.pipeline.run import RunConfig, run_pipeline  # resumes, then refits
from affordance.pipeline.truth import is_dry_run, object_spec_for, truth_patch
from affordance.query.shapes import fit_superellipse_exponent, unit_shape
from affordance.station.truth import simulated_slip_limits

__all__ = [
    "StudyData",
    "StudySetup",
    "limit_surface_errors",
    "pouring_affordance",
    "setup",
    "study_data",
]

REPORT_DIR_ENV = "AFFORDANCE_REPORT_DIR"
"""Environment variable naming the report folder a notebook reads (default ``../report``)."""
FIGURES_DIR_ENV = "AFFORDANCE_FIGURES_DIR"
"""Environment variable naming where a notebook saves its figures (default ``figures``)."""


@dc.dataclass(frozen=True)
class StudyData:
    """A campaign dataset, its event table, the fitted GPs and the object's ground truth."""

    dataset_path: Path
    events: pd.DataFrame
    fit: FitResult
    spec: object
    source: str
    patch: object = None
    """The station's contact patch (simulated-world ground truth); ``None``: analytic."""


@dc.dataclass(frozen=True)
class StudySetup:
    """What :func:`setup` gives a notebook: its data, where to save figures, smoke mode."""

    data: StudyData
    figures_dir: Path
    smoke: bool


def _inline_figures() -> None:
    """In a Jupyter kernel: matplotlib's inline backend (each cell shows its figures), even
    where ``MPLBACKEND=Agg`` is set; elsewhere Agg (files only)."""
    import matplotlib

    try:
        from IPython import get_ipython
    except ImportError:  # pragma: no cover - nbclient needs IPython
        get_ipython = None
    shell = get_ipython() if get_ipython is not None else None
    if shell is not None and hasattr(shell, "kernel"):
        shell.run_line_magic("matplotlib", "inline")
    else:
        matplotlib.use("Agg")


def setup(*, fit: FitConfig | None = None) -> StudySetup:
    """The shared setup of the study notebooks (see the module doc); prints the data's
    source, its number of episodes and the object."""
    smoke = "CI" in os.environ
    _inline_figures()
    figures_dir = Path(os.environ.get(FIGURES_DIR_ENV, "figures"))
    figures_dir.mkdir(parents=True, exist_ok=True)
    report_dir = os.environ.get(REPORT_DIR_ENV, "../report")
    data = study_data(smoke, report_dir=report_dir, fit=fit)
    name = data.spec.name if data.spec is not None else "unknown (no ground truth)"
    print(data.source, "|", len(data.events), "episodes | object", name)
    return StudySetup(data, figures_dir, smoke)


def study_data(smoke: bool, *, report_dir="report", fit: FitConfig | None = None) -> StudyData:
    """Load (or make) the data of a study notebook; see the module doc.

    Smoke mode fits with the scikit-learn backend (same answers, no torch start-up).
    """
    if smoke:
        # shared by the notebooks of one session: a rerun resumes (skips every episode);
        # keyed by the campaign so a changed default never meets an old folder
        config = paper_campaign()
        key = hashlib.sha256(repr(dc.asdict(config)).encode()).hexdigest()[:12]
        tag = f"affordance-study-smoke-{__version__}-{key}"
        path = Path(tempfile.gettempdir()) / tag / "dataset"
        run_campaign(config, path, workers=1, progress=False, episode_fn=synthetic_episode)
        source = "dry run of the default campaign (smoke mode)"
        fit = FitConfig(backend="sklearn") if fit is None else fit
    else:
        path = Path(report_dir) / "dataset"
        if not (path / "manifest.json").is_file() or not report_status(report_dir).complete:
            run_pipeline(RunConfig(out_dir=Path(report_dir)))
        source = f"simulated campaign in {path}"
    ds = load(path)
    if not smoke and is_dry_run(ds.manifest):
        source = f"dry-run campaign (synthetic signals) in {path}"
    events = ds.to_pandas()
    result = fit_dataset(path, fit)
    spec = object_spec_for(events, ds.manifest)
    patch = None
    if spec is not None:
        try:  # the simulated world's limits; the analytic ones for a dry run
            patch = truth_patch(result, spec, ds.manifest)
        except (RuntimeError, ValueError):
            patch = None
    return StudyData(path, events, result, spec, source, patch)


def _limits(data: StudyData, x: np.ndarray, which: str):
    if which == "gp_mean":
        mf, _, mt, _, _ = data.fit.model.slip_limits(x.reshape(-1, 1))
        return mf, mt
    g = data.fit.training_grip_force_N
    if data.patch is not None:
        f, t = simulated_slip_limits(data.spec, x, g, data.patch)
        return np.asarray(f, float), np.asarray(t, float)
    return (
        np.asarray(data.spec.ground_truth_f_slip_N(x, g), float),
        np.asarray(data.spec.ground_truth_tau_slip_Nm(x, g), float),
    )


def limit_surface_errors(data: StudyData, *, limits: str = "gp_mean") -> pd.DataFrame:
    """Error of each limit-surface shape on the test pushes ([Bogaard] App. A figures).

    Each test push ``(f*, |tau*|)`` slipped, so it lies on the true surface.  A shape scaled
    by the pure limits ``(F, T)`` at the push's pose (``limits="gp_mean"``: the GP means,
    ``"ground_truth"``: the object's analytic limits) predicts the slip load on the push's
    ray at ``(f*, tau*) / lambda``; the error is measured along the ray in the normalized
    plane ``(f/F, tau/T)``: measured radius ``r`` vs predicted ``r / lambda``.  The fitted
    superellipse's exponent is fitted leave-one-out (never on the push it predicts).
    One row per shape: ``n``, ``mae``, ``rmse``, ``mean_abs_relative_error``,
    ``p90_relative_error`` (fractions), ``exponent`` (fitted only).
    """
    x, f, t = data.fit.push_loads(data.events)
    if x.size < 3:
        raise ValueError(f"need >= 3 completed test pushes, got {x.size}")
    F, T = _limits(data, x, limits)
    u, v = f / F, t / T
    r = np.hypot(u, v)
    rows = []
    for name in ("linear", "elliptic", "virtual", "fitted"):
        exponent = None
        if name == "fitted":
            lam = np.empty_like(r)
            ps = []
            for i in range(r.size):
                keep = np.arange(r.size) != i
                p = fit_superellipse_exponent(u[keep], v[keep])
                ps.append(p)
                lam[i] = float(unit_shape("fitted", exponent=p).load_ratio(u[i], v[i]))
            exponent = float(np.median(ps))
        else:
            shape = unit_shape(name, pressure=data.fit.model.pressure)
            lam = np.asarray(shape.load_ratio(u, v), float)
        e = fit_errors(r, r / lam)
        rows.append({"surface": name, **e.to_dict(), "exponent": exponent, "limits": limits})
    return pd.DataFrame(rows)


def pouring_affordance(
    model, poses_m, *, edge_x_m: float, force_N: float = 1.0, grip_force_N=None
) -> pd.DataFrame:
    """[Vina] Fig. 6: does the grasp let the box pivot on the bowl's edge?

    The box rests with its end at ``x_O = edge_x_m`` on the bowl's rim; the rim pushes on it
    with a tangential force ``f`` (in the y_H-z_H plane), which at the grasp is ``f`` plus a
    torque ``f d`` about x_H with the lever arm ``d = |edge_x_m - x|``.  Growing ``f`` along
    that ray, the grasp either rotates about the fingertips first (``slip_mode ==
    "rotate"``: the box pivots, what pouring needs) or translates.  Returns per pose the lever
    arm, the slip mode, the largest rim force held (lower bound: ``max_force_N``) and
    ``pivots`` (rotates first and is not extrapolating).
    """
    x = np.asarray(poses_m, dtype=float).reshape(-1)
    d = np.abs(float(edge_x_m) - x)
    W = np.zeros((x.size, 6))
    W[:, 1] = force_N
    W[:, 3] = force_N * d
    rep = model.query(x, W, grip_force_N=grip_force_N)
    lam = np.asarray(rep.load_ratio, float)
    with np.errstate(divide="ignore"):
        max_force = np.where(lam > 0, force_N / lam, np.inf)
    mode = np.asarray(rep.slip_mode)
    extrap = np.asarray(rep.extrapolating, bool)
    return pd.DataFrame(
        {
            "pose_x_m": x,
            "lever_arm_m": d,
            "slip_mode": mode,
            "max_force_N": max_force,
            "slip_probability_at_force": np.asarray(rep.slip_probability, float),
            "extrapolating": extrap,
            "pivots": (mode == "rotate") & ~extrap,
        }
    )
