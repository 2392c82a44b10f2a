"""Where along the object a fitted model can be trusted: the numbers the report phrases.

``summary.json``'s ``trust`` block (:func:`trust_region`), computed once from the fitted
model so that the report page (:mod:`affordance.pipeline.page`) only words it:

* ``trusted_intervals_m``: the grasp poses ``^O x_H`` (m) at which the model answers at the
  training grip force without extrapolating (inside the training poses, latent std below
  ``max_std_ratio`` of the prior, both lower bounds above zero:
  :mod:`affordance.query.trust`), as maximal intervals of a dense grid;
* ``suspect_poses_m``: per procedure, the pose whose neighbours do not predict it (the
  leave-one-out part of the misfit flag, :func:`affordance.pipeline.gpfit.adequacy`);
* ``gaps_m``: per procedure, neighbouring poses too far apart to vouch for a narrow
  friction feature between them (only with ``FitConfig.min_feature_m``);
* ``adequate``: the misfit flag itself; an inadequate model answers no query safe.

Why a separate block: the page must not recompute numbers differently from the summary,
and a user's question is "where can I use it", which is a pose interval, not a statistic.
"""

from __future__ import annotations

import numpy as np

__all__ = ["intervals", "trust_region"]


def intervals(x, mask) -> list[list[float]]:
    """Maximal runs of ``mask`` over the sorted grid ``x`` as ``[[x_first, x_last], ...]``.

    >>> intervals([0.0, 0.1, 0.2, 0.3, 0.4], [True, True, False, True, True])
    [[0.0, 0.1], [0.3, 0.4]]
    >>> intervals([0.0, 0.1], [False, False])
    []
    """
    x = np.asarray(x, dtype=float).reshape(-1)
    m = np.asarray(mask, dtype=bool).reshape(-1)
    if x.shape != m.shape:
        raise ValueError(f"x and mask must have the same shape, got {x.shape} and {m.shape}")
    out, start = [], None
    for i, on in enumerate(m):
        if on and start is None:
            start = i
        if start is not None and (not on or i == m.size - 1):
            end = i if on else i - 1
            out.append([float(x[start]), float(x[end])])
            start = None
    return out


def trust_region(result, *, n_grid: int = 401) -> dict:
    """The ``trust`` block of ``summary.json`` for a :class:`~affordance.pipeline.fit.FitResult`
    (see the module doc); ``n_grid`` poses over the training range (default 401: 0.5 mm on
    a 0.2 m range)."""
    if int(n_grid) < 2:
        raise ValueError(f"n_grid must be >= 2, got {n_grid!r}")
    model = result.model
    X = np.vstack([gp.X_train_ for gp in (result.f_slip_gp, result.tau_slip_gp)])
    lo, hi = float(X[:, 0].min()), float(X[:, 0].max())
    x = np.linspace(lo, hi, int(n_grid))
    mf, sf, mt, st, extrap = model.slip_limits(x.reshape(-1, 1))
    k = model.k_sigma
    ok = ~np.asarray(extrap, bool) & (mf - k * sf > 0) & (mt - k * st > 0)
    suspect, gaps = {}, {}
    for proc, fit in sorted(result.fits.items()):
        a = fit.adequacy
        if a.suspect_pose_m is not None:
            suspect[proc] = float(a.suspect_pose_m)
        if a.gaps_m:
            gaps[proc] = [[float(g0), float(g1)] for g0, g1 in a.gaps_m]
    return {
        "pose_range_m": [lo, hi],
        "grip_force_N": float(model.training_grip_force_N),
        "trusted_intervals_m": intervals(x, ok),
        "trusted_share": float(np.mean(ok)),
        "n_grid": int(n_grid),
        "adequate": bool(model.model_adequate),
        "suspect_poses_m": suspect,
        "gaps_m": gaps,
        "tau_procedure": result.tau_procedure,
    }
