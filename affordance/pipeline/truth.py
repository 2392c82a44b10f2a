"""The ground truth a report compares its GPs to: the dataset's object and its slip limits.

The object is found from the dataset's manifest (:func:`find_object_spec`); its limits are
the analytic ones of the object spec, or the simulated world's over the contact patch Drake
computes at the training grip (:func:`truth_patch`, :func:`ground_truth_curves`), so the
report judges the GPs against the world that produced the data.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from affordance.pipeline.fit import FitResult
from affordance.procedures.contact_patch import measure_contact_patches, sweep_contact_patch
from affordance.station.hardware import LEFT_HAND, LEFT_HAND_FAST
from affordance.station.objects import resolve_object_ref
from affordance.station.truth import simulated_slip_limits

__all__ = [
    "TRUTH_GRID",
    "TRUTH_KNOT_SPACING_M",
    "find_object_spec",
    "ground_truth_curves",
    "is_dry_run",
    "object_spec_for",
    "pose_range",
    "truth_patch",
]


def object_spec_for(events: pd.DataFrame, manifest: dict | None = None):
    """The :class:`ObjectSpec` of the dataset's object, or ``None`` if it cannot be found.

    :func:`find_object_spec` without the reason.
    """
    return find_object_spec(events, manifest)[0]


def find_object_spec(events: pd.DataFrame, manifest: dict | None = None):
    """``(spec or None, reason or None)``: the dataset's object's ground truth.

    Tried in order: the object the campaign resolved (the manifest's ``campaign.object``:
    your model's sidecar by its absolute path, or a shipped name), the campaign's
    ``object`` relative to the campaign file's folder recorded there, then the events'
    object name as a shipped object.  ``reason`` says every path tried and why it failed.
    """
    names = sorted(set(events["object"].astype(str)))
    if len(names) != 1:
        return None, f"the dataset holds {len(names)} objects ({names}), not one"
    camp = (manifest or {}).get("campaign") or {}
    found = camp.get("object") or {}
    ref = ((camp.get("config") or {}).get("campaign") or {}).get("object")
    candidates = [(found.get("sidecar"), None), (ref, found.get("campaign_dir")), (names[0], None)]
    tried = []
    for candidate, base in candidates:
        if not isinstance(candidate, str) or not candidate:
            continue
        try:
            return resolve_object_ref(candidate, base_dir=base).spec, None
        except ValueError as exc:
            tried.append(str(exc))
    return None, "object ground truth not found: " + "; ".join(tried or ["no object recorded"])


#: Knot spacing of the patches measured along an object of varying thickness (m).
TRUTH_KNOT_SPACING_M = 0.02
#: Poses of the dense truth grid (that of :func:`ground_truth_curves`).
TRUTH_GRID = 201


def pose_range(result: FitResult) -> tuple[float, float]:
    """The span of both GPs' training poses (m or rad, the pose's unit)."""
    X = np.vstack([gp.X_train_ for gp in (result.f_slip_gp, result.tau_slip_gp)])
    return float(X[:, 0].min()), float(X[:, 0].max())


def ground_truth_curves(result: FitResult, spec, n_grid: int = TRUTH_GRID, *, patch=None):
    """``(x, f_gt, tau_gt)`` on a dense grid over the training poses at the training grip.

    ``patch``: a :class:`affordance.station.truth.ContactPatch` for the simulated world's
    limits; ``None`` for the object's analytic ones.
    """
    lo, hi = pose_range(result)
    x = np.linspace(lo, hi, int(n_grid))
    g = result.training_grip_force_N
    if patch is not None:
        f_gt, t_gt = simulated_slip_limits(spec, x, g, patch)
        return x, np.asarray(f_gt, float), np.asarray(t_gt, float)
    f_gt = np.asarray(spec.ground_truth_f_slip_N(x, g), float)
    t_gt = np.asarray(spec.ground_truth_tau_slip_Nm(x, g), float)
    return x, f_gt, t_gt


def is_dry_run(manifest: dict | None) -> bool:
    """Whether a dataset's episodes are synthetic (its manifest names the dry-run episode)."""
    config = ((manifest or {}).get("campaign") or {}).get("config") or {}
    return "synthetic" in str(config.get("episode_fn") or "")


def truth_patch(result: FitResult, spec, manifest: dict | None):
    """The station's contact patch at the training grip force for the simulated-world truth,
    with the campaign's pad mesh (``options.fast_pad_mesh``); ``None`` for a dry run.

    A face of uniform thickness: the settled grasp slid to each of the :data:`TRUTH_GRID`
    grid poses (:func:`affordance.procedures.contact_patch.sweep_contact_patch`, Drake's own
    polygons at each; ~10 s in all).  An object of varying thickness has a patch (and a squeeze)
    that depends on the pose: then patches at knots at most :data:`TRUTH_KNOT_SPACING_M`
    apart over the training poses (:class:`affordance.station.truth.PatchesAlong`; ~1 s
    each).
    """
    if is_dry_run(manifest):
        return None
    config = ((manifest or {}).get("campaign") or {}).get("config") or {}
    options = config.get("options") or {}
    hand = LEFT_HAND_FAST if options.get("fast_pad_mesh") else LEFT_HAND
    found = ((manifest or {}).get("campaign") or {}).get("object") or {}
    ref = found.get("sidecar") or spec.name  # your model by its resolved path
    g = result.training_grip_force_N
    lo, hi = pose_range(result)
    if spec.thickness_m and np.ptp(spec.thickness_m) > 0:
        n = max(2, int(np.ceil((hi - lo) / TRUTH_KNOT_SPACING_M - 1e-9)) + 1)
        return measure_contact_patches(ref, g, np.linspace(lo, hi, n), pad=hand.sphere_pad)
    # Drake's own polygons at every grid pose: one patch moved along would keep those of
    # the pose it was measured at (docs/experiments/truth_ripple.md)
    return sweep_contact_patch(ref, g, np.linspace(lo, hi, TRUTH_GRID), pad=hand.sphere_pad)
