"""Figures of the main job's report (matplotlib, Agg; PNG files).

* ``fig10_f_slip.png``, ``fig11_tau_slip_pushing.png``, ``fig12_tau_slip_rotating.png``:
  [Vina] Figs. 10-12 -- GP mean, ``k``-sigma observation band (the stability boundary is
  its lower edge), training points, test pushes (the raw component and the limit the push
  implies along the model's limit surface), and the object's ground-truth curve.
* ``limit_surface.png``: the test pushes in the normalized plane ``(f*/F, |tau*|/T)`` with
  the linear, elliptic, virtual (and fitted) shapes, normalized by the GP means and by the
  lower bounds.
* ``affordance_map.png``: slip probability over grasp pose x load, for a pure tangential force
  and a pure torque, with the lower-bound ("safe") boundary.
"""

from __future__ import annotations

import io
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from affordance._datafile import atomic_write
from affordance.pipeline.consistency import implied_limits
from affordance.pipeline.fit import FitResult
from affordance.pipeline.report import informative_pushes
from affordance.pipeline.truth import ground_truth_curves
from affordance.query.shapes import fit_superellipse_exponent, unit_shape

__all__ = ["affordance_map", "gp_figure", "limit_surface_figure", "write_figures"]


def _plt():
    """pyplot; Agg (files, no display) unless pyplot was set up before, e.g. by a notebook's
    inline backend (whose figures must stay in the notebook)."""
    import matplotlib

    if "matplotlib.pyplot" not in sys.modules:
        matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def _grid(result: FitResult, n: int = 200) -> np.ndarray:
    X = np.vstack([result.f_slip_gp.X_train_, result.tau_slip_gp.X_train_])
    lo, hi = float(X.min()), float(X.max())
    pad = 0.05 * (hi - lo)
    return np.linspace(lo - pad, hi + pad, n)


def gp_figure(
    result: FitResult, events: pd.DataFrame, which: str, *, spec=None, patch=None, ax=None
):
    """One of [Vina] Figs. 10-12: ``which`` in ("f_slip", "tau_pushing", "tau_rotating")."""
    plt = _plt()
    if ax is None:
        _, ax = plt.subplots(figsize=(6.4, 4.0))
    proc = {"f_slip": "sliding", "tau_pushing": "pushing", "tau_rotating": "rotating"}[which]
    gp = result.f_slip_gp if which == "f_slip" else result.tau_gp(proc)
    scale, unit = (1.0, "N") if which == "f_slip" else (1e3, "mN m")
    x = _grid(result)
    k = result.model.k_sigma
    if gp is not None:
        m, s = gp.predict(x.reshape(-1, 1), return_std=True, kind="observation")
        ax.fill_between(x * 1e3, (m - k * s) * scale, (m + k * s) * scale, color="C0",
                        alpha=0.2, label=f"{k:g}-sigma band")  # fmt: skip
        ax.plot(x * 1e3, m * scale, "C0-", label="GP mean")
        ax.plot(x * 1e3, (m - k * s) * scale, "C0--", lw=0.8, label="lower bound")
        Xt, yt = gp.X_train_, gp.y_train_
        ax.plot(Xt[:, 0] * 1e3, yt * scale, "ko", ms=4, label=f"training ({proc})")
        ax.set_ylim(0.0, 1.5 * float(np.max(m + k * s)) * scale)  # implied limits may be huge
    xp, f, t = result.push_loads(events)
    if xp.size:
        mf, _, mt, _, _ = result.model.slip_limits(xp.reshape(-1, 1))
        F_imp, T_imp = implied_limits(result.model.shape_, f, t, mf, mt)
        ok_f, ok_t = informative_pushes(f, t, mf, mt)
        raw, imp, ok = (f, F_imp, ok_f) if which == "f_slip" else (t, T_imp, ok_t)
        ax.plot(xp * 1e3, raw * scale, "rx", label="test pushes (raw component)")
        if ok.any():
            ax.plot(xp[ok] * 1e3, imp[ok] * scale, "r^", mfc="none",
                    label="test pushes (implied limit)")  # fmt: skip
        if (~ok).any():
            ax.plot(xp[~ok] * 1e3, imp[~ok] * scale, "^", color="0.6", mfc="none",
                    label="implied limit, ill-conditioned (not scored)")  # fmt: skip
    if spec is not None:
        xg, f_gt, t_gt = ground_truth_curves(result, spec, 301, patch=patch)
        ax.plot(xg * 1e3, (f_gt if which == "f_slip" else t_gt) * scale, "g-", lw=1.2,
                label="ground truth")  # fmt: skip
    title = {"f_slip": "f_slip (Fig. 10)", "tau_pushing": "tau_slip, pushing (Fig. 11)",
             "tau_rotating": "tau_slip, rotating (Fig. 12)"}[which]  # fmt: skip
    ax.set_title(title)
    ax.set_xlabel("grasp pose ^O x_H [mm]")
    ax.set_ylabel(f"{'f_slip' if which == 'f_slip' else 'tau_slip'} [{unit}]")
    ax.legend(fontsize=7, loc="best")
    return ax


def limit_surface_figure(result: FitResult, events: pd.DataFrame, *, ax=None):
    """Test pushes in the normalized load plane with the candidate limit-surface shapes."""
    plt = _plt()
    if ax is None:
        _, ax = plt.subplots(figsize=(5.0, 5.0))
    xp, f, t = result.push_loads(events)
    shapes = {name: unit_shape(name, pressure=result.model.pressure)
              for name in ("linear", "elliptic", "virtual")}  # fmt: skip
    if xp.size:
        mf, sf, mt, st, _ = result.model.slip_limits(xp.reshape(-1, 1))
        k = result.model.k_sigma
        ax.plot(f / mf, t / mt, "ko", ms=5, label="test pushes / GP mean")
        lo_f, lo_t = np.maximum(mf - k * sf, 1e-12), np.maximum(mt - k * st, 1e-12)
        ax.plot(f / lo_f, t / lo_t, "rx", ms=5, label="test pushes / lower bound")
        if xp.size >= 2:
            p = fit_superellipse_exponent(f / mf, t / mt)
            shapes[f"fitted (p = {p:.2f})"] = unit_shape("fitted", exponent=p)
    for i, (name, shape) in enumerate(shapes.items()):
        fx, ty = shape.boundary(200)
        ax.plot(fx, ty, f"C{i}-", label=name)
    ax.set_xlabel("f_t* / F")
    ax.set_ylabel("|tau_n*| / T")
    ax.set_xlim(0, None)
    ax.set_ylim(0, None)
    ax.set_title(f"limit surface (model: {result.model.surface})")
    ax.legend(fontsize=7)
    return ax


def affordance_map(result: FitResult, *, n_pose: int = 80, n_load: int = 60, axes=None):
    """Slip probability over pose x load for a pure force and a pure torque."""
    plt = _plt()
    if axes is None:
        _, axes = plt.subplots(1, 2, figsize=(10.0, 4.0))
    model = result.model
    x = _grid(result, n_pose)
    mf, _, mt, _, _ = model.slip_limits(x.reshape(-1, 1))
    for ax, (col, limit, label, scale) in zip(
        axes,
        ((1, mf, "tangential force f_y [N]", 1.0), (3, mt, "torque t_x [mN m]", 1e3)),
        strict=True,
    ):
        loads = np.linspace(0.0, 1.3 * float(np.max(limit)), n_load)
        P, Xg = np.meshgrid(x, loads)
        W = np.zeros((P.size, 6))
        W[:, col] = Xg.ravel()
        rep = model.query(P.ravel(), W)
        prob = np.asarray(rep.slip_probability).reshape(P.shape)
        mesh = ax.pcolormesh(P * 1e3, Xg * scale, prob, shading="auto", cmap="RdYlGn_r",
                             vmin=0.0, vmax=1.0)  # fmt: skip
        bound = rep.f_slip_lower_N if col == 1 else rep.tau_slip_lower_Nm
        bound = np.asarray(bound).reshape(P.shape)[0]
        ax.plot(x * 1e3, bound * scale, "k--", lw=1.2, label="safe limit (lower bound)")
        ax.set_xlabel("grasp pose ^O x_H [mm]")
        ax.set_ylabel(label)
        ax.legend(fontsize=7, loc="upper right")
        plt.colorbar(mesh, ax=ax, label="slip probability")
    axes[0].set_title("translation in y_H-z_H")
    axes[1].set_title("rotation about x_H")
    return axes


def write_figures(
    result: FitResult, events: pd.DataFrame, out_dir, *, spec=None, patch=None
) -> list[Path]:
    """Write the report's figures into ``out_dir``; return their paths.

    ``patch``: the station's contact patch for the simulated-world ground truth
    (:func:`affordance.pipeline.truth.truth_patch`); ``None`` plots the analytic one.
    """
    plt = _plt()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []

    def save(fig, name):
        p = out_dir / name
        buffer = io.BytesIO()
        fig.tight_layout()
        fig.savefig(buffer, format="png", dpi=110, metadata={"Software": None})
        plt.close(fig)
        atomic_write(p, buffer.getvalue())
        paths.append(p)

    for which, name in (
        ("f_slip", "fig10_f_slip.png"),
        ("tau_pushing", "fig11_tau_slip_pushing.png"),
        ("tau_rotating", "fig12_tau_slip_rotating.png"),
    ):
        fig, ax = plt.subplots(figsize=(6.4, 4.0))
        gp_figure(result, events, which, spec=spec, patch=patch, ax=ax)
        save(fig, name)
    fig, ax = plt.subplots(figsize=(5.2, 5.0))
    limit_surface_figure(result, events, ax=ax)
    save(fig, "limit_surface.png")
    fig, axes = plt.subplots(1, 2, figsize=(10.0, 4.0))
    affordance_map(result, axes=axes)
    save(fig, "affordance_map.png")
    return paths
