"""Fig. 12 of [Vina] as a test: are the test pushes consistent with each tau_slip GP?

:func:`affordance.gp.consistency_test` of each tau_slip GP (pushing-, rotating-trained) on the
test pushes' implied slip torques ``T_imp = |tau*| / M_max(f*/F_mean)`` on the ``projection``
surface (default the virtual surface of the pads' pressure, [Costanzo]), for torque-dominated
pushes (``f*/F_mean <= max_force_ratio``) where the projection is well conditioned.  Each
implied torque carries its own variance: the test push's reading error and the spread of
``T_imp`` over the plausible limit surfaces, so the test judges the GP, not the unknown
shape of the surface.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from affordance.gp import consistency_test
from affordance.query.shapes import unit_shape

__all__ = ["SHAPE_SPREAD", "TEST_PUSH_RANDOM_REL", "consistency", "implied_limits"]


def implied_limits(shape, f, tau, F_ref, T_ref):
    """Limits a slip event implies along a unit ``shape`` (nan where it implies none).

    ``F_imp = f / F_max(tau / T_ref)`` (the force limit, given the torque limit ``T_ref``) and
    ``T_imp = tau / M_max(f / F_ref)``; nan where the other component alone is at or beyond
    its reference (``tau >= T_ref`` for ``F_imp``).

    >>> from affordance.query.shapes import unit_shape
    >>> F, T = implied_limits(unit_shape("linear"), 2.0, 0.05, 4.0, 0.1)
    >>> float(F), float(T)
    (4.0, 0.1)
    """
    arrays = (np.asarray(v, dtype=float) for v in (f, tau, F_ref, T_ref))
    f, tau, F_ref, T_ref = np.broadcast_arrays(*arrays)
    y = np.divide(tau, T_ref, out=np.full(f.shape, np.inf), where=T_ref > 0)
    x = np.divide(f, F_ref, out=np.full(f.shape, np.inf), where=F_ref > 0)
    cap_f = np.asarray(shape.max_force_at_torque(np.clip(y, 0.0, 1.0)), float)
    cap_t = np.asarray(shape.max_torque_at_force(np.clip(x, 0.0, 1.0)), float)
    F_imp = np.where((y < 1.0) & (cap_f > 0), f / np.where(cap_f > 0, cap_f, 1.0), np.nan)
    T_imp = np.where((x < 1.0) & (cap_t > 0), tau / np.where(cap_t > 0, cap_t, 1.0), np.nan)
    return F_imp, T_imp


def consistency(
    result,
    events: pd.DataFrame,
    *,
    projection: str = "virtual",
    max_force_ratio: float = 0.5,
    alpha: float = 0.01,
) -> dict:
    """Fig. 12: are the test pushes consistent with each tau_slip GP? (see the module doc)."""
    x, f, t = result.push_loads(events)
    shape = unit_shape(projection, pressure=result.model.pressure)
    out: dict = {"projection_surface": projection, "max_force_ratio": max_force_ratio,
                 "alpha": alpha, "shapes_for_uncertainty": list(SHAPE_SPREAD),
                 "test_push_random_rel": TEST_PUSH_RANDOM_REL}  # fmt: skip
    X = x.reshape(-1, 1)
    mf = result.f_slip_gp.predict(X) if x.size else np.empty(0)
    keep = (f / np.where(mf > 0, mf, np.inf)) <= max_force_ratio if x.size else np.zeros(0, bool)
    _, T_imp = implied_limits(shape, f, t, mf, np.ones_like(mf)) if x.size else (None, np.empty(0))
    keep &= np.isfinite(T_imp)
    test_var = _implied_variance(result, f, t, mf, T_imp) if x.size else np.empty(0)
    for proc in ("pushing", "rotating"):
        gp = result.tau_gp(proc)
        if gp is None or not keep.any():
            why = "no GP (no completed episodes)" if gp is None else "no torque-dominated pushes"
            out[proc] = {"statistic": None, "flagged": None, "n": int(keep.sum()), "reason": why}
            continue
        r = consistency_test(gp, X[keep], T_imp[keep], alpha=alpha, test_var=test_var[keep])
        out[proc] = {
            "statistic": r.chi2_statistic,
            "dof": r.chi2_dof,
            "pvalue": r.pvalue,
            "mean_shift_z": r.mean_shift_z,
            "fraction_outside": r.fraction_outside,
            "flagged": bool(r.flagged),
            "n": r.n,
            "message": r.message,
        }
    return out


#: The limit-surface shapes a test push's implied slip torque is projected with to measure
#: how much the (unknown) shape matters ([Vina] Eq. 10, [Bogaard] Fig. 2, [Costanzo]).
SHAPE_SPREAD = ("linear", "elliptic", "virtual")
#: Relative error (RMS, random and bias) of a test push's onset torque against the
#: simulator's: torque pushes on the uniform box at 25 N (benchmarks/calibrate_extraction.py,
#: docs/experiments/extraction_noise.md).
TEST_PUSH_RANDOM_REL = 0.021


def _implied_variance(result, f, t, mf, T_imp) -> np.ndarray:
    """Each implied slip torque's own variance: the test push's reading error
    (:data:`TEST_PUSH_RANDOM_REL`) and the spread of ``T_imp`` over the plausible limit
    surfaces (:data:`SHAPE_SPREAD`: half the range, as a std), so the test sees the
    surface's uncertainty, not only the GP's."""
    vals = []
    for name in SHAPE_SPREAD:
        sh = unit_shape(name, pressure=result.model.pressure)
        vals.append(implied_limits(sh, f, t, mf, np.ones_like(mf))[1])
    V = np.vstack(vals)
    ok = np.isfinite(V)  # a shape may imply no torque limit for a push (NaN): skip it
    hi = np.where(ok, V, -np.inf).max(axis=0)
    lo = np.where(ok, V, np.inf).min(axis=0)
    spread = np.where(ok.any(axis=0), 0.5 * (hi - lo), 0.0)
    return spread**2 + (TEST_PUSH_RANDOM_REL * np.where(np.isfinite(T_imp), T_imp, 0.0)) ** 2
