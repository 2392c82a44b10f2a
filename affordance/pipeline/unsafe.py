"""How often a fitted model calls a load safe that the simulated world does not hold.

Validation only (it needs the object's ground truth, :mod:`affordance.pipeline.report`): the
number behind issue 15's goal of at most 2.5 % unsafe answers on every object.
"""

from __future__ import annotations

import numpy as np

from affordance.pipeline.truth import ground_truth_curves
from affordance.query.shapes import unit_shape

__all__ = ["UNSAFE_DIRECTIONS_DEG", "UNSAFE_MAGNITUDES", "unsafe_answers"]

#: Load directions of :func:`unsafe_answers` in the normalized load plane (degrees from pure
#: force) and magnitudes along each ray as multiples of the true limit.
UNSAFE_DIRECTIONS_DEG = (0.0, 15.0, 30.0, 45.0, 60.0, 75.0, 90.0)
UNSAFE_MAGNITUDES = (1.02, 1.05, 1.1, 1.2, 1.35, 1.5)


def unsafe_answers(result, spec, *, patch=None, n_poses: int = 41) -> dict:
    """How often the model calls a load safe that the simulated world does not hold.

    Over ``n_poses`` poses spanning the training poses x every direction of
    :data:`UNSAFE_DIRECTIONS_DEG` x every magnitude of :data:`UNSAFE_MAGNITUDES`: a load
    ``m`` times beyond the true limit surface along its ray (the pads' integrated-pressure
    surface, [Costanzo] Sec. II-A, through the true ``f_slip`` and ``tau_slip`` of
    :func:`ground_truth_curves`), applied as ``f_y`` and ``t_x`` in H at the training grip
    force.  ``fraction``: the share of these loads the model's :meth:`query
    <affordance.query.AffordanceModel.query>` calls ``safe``; ``worst``: the pose, direction
    and magnitude of the largest unsafe load it accepted.
    """
    x, f_gt, t_gt = ground_truth_curves(result, spec, n_poses, patch=patch)
    true = unit_shape("virtual", pressure="hertz")
    th = np.deg2rad(np.asarray(UNSAFE_DIRECTIONS_DEG))
    u, v = np.cos(th), np.sin(th)
    on = np.asarray(true.load_ratio(u, v), float)  # boundary point along the ray: (u, v)/on
    X, T, M = np.meshgrid(np.arange(x.size), np.arange(th.size), UNSAFE_MAGNITUDES,
                          indexing="ij")  # fmt: skip
    X, T, M = X.ravel(), T.ravel(), M.ravel()
    f = M * f_gt[X] * u[T] / on[T]
    tau = M * t_gt[X] * v[T] / on[T]
    W = np.column_stack([np.zeros_like(f), f, np.zeros_like(f), tau, np.zeros((f.size, 2))])
    rep = result.model.query(x[X].reshape(-1, 1), W)
    safe = np.asarray(rep.safe, bool)
    out = {"fraction": float(np.mean(safe)), "n_loads": int(safe.size), "n_safe": int(safe.sum()),
           "n_poses": int(x.size), "directions_deg": list(UNSAFE_DIRECTIONS_DEG),
           "magnitudes": list(UNSAFE_MAGNITUDES), "truth": "analytic" if patch is None
           else "simulated", "worst": None}  # fmt: skip
    if safe.any():
        k = int(np.argmax(np.where(safe, M, -np.inf)))
        out["worst"] = {"pose_x_m": float(x[X[k]]), "direction_deg": float(np.rad2deg(th[T[k]])),
                        "magnitude": float(M[k])}  # fmt: skip
    return out
