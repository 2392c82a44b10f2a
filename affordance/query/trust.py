"""Where an affordance model's answers can be trusted, and which inputs mean nothing at all.

Two tiers for every input of a query ([Vina] Sec. IV's model is learned at one grip
force over a range of grasp poses):

* **Meaningless magnitudes are refused** (``ValueError`` naming the input and the valid
  range): a grip force outside :data:`GRIP_FORCE_LIMITS_N`, a wrench component beyond
  :data:`MAX_FORCE_N` / :data:`MAX_TORQUE_NM`, a pose feature beyond :data:`MAX_POSE`.
  No grasp of this station's kind (a 40 N hand) comes near them, and beyond them the
  arithmetic itself degrades (``1e300`` N overflows, ``1e-300`` N underflows).
* **Inputs the model was not trained on are answered, flagged and conservative**
  (``extrapolating`` true, never ``safe``, with the reason in ``extrapolation_reason``):
  a pose outside the training poses (:attr:`AffordanceModel.pose_low_` ..
  ``pose_high_``), a GP whose posterior std there exceeds ``max_std_ratio`` of its prior
  std, a grip force outside the **trusted grip range**, or a pose and grip at which a lower
  bound is 0 (the model vouches for no load: some numbers are unbounded there).

The trusted grip range is ``[g0 / c, min(g0 c, max(40 N, g0))]`` with ``g0`` the training
grip force and ``c = grip_trust_factor`` (default :data:`DEFAULT_GRIP_TRUST_FACTOR` = 2):
within a factor 2 the friction laws that move the limits to another grip (Coulomb
``f ~ g``, torsion ``tau ~ g^k``, [Vina] Eqs. 2-3) hold on the pads to a few percent
(the contact patch grows as ``g^(1/3)`` to ``g^(1/4)``, which ``k`` absorbs), and 40 N is
the hand's largest grip (:data:`affordance.station.hardware.LEFT_HAND` ``.max_force_N``).
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "DEFAULT_GRIP_TRUST_FACTOR",
    "FLAGS",
    "GRIP_FORCE_LIMITS_N",
    "HAND_MAX_GRIP_N",
    "MAX_FORCE_N",
    "MAX_POSE",
    "MAX_TORQUE_NM",
    "MIN_LOAD",
    "check_magnitudes",
    "explain",
    "trusted_grip_range",
]

GRIP_FORCE_LIMITS_N = (1e-3, 1e4)
"""Grip forces a query accepts at all, N (1 mN to 10 kN)."""
MAX_FORCE_N = 1e4
"""Largest |force component| of a queried wrench, N."""
MAX_TORQUE_NM = 1e3
"""Largest |torque component| of a queried wrench, N m."""
MIN_LOAD = 1e-100
"""Smallest nonzero |wrench component| (N or N m): far below any sensor's resolution, and
below ~1e-250 the minimum-grip solve underflows (``g^k`` of a 1e-313 N load is 0)."""
MAX_POSE = 1e3
"""Largest |pose feature| (m, or rad for angles) a query accepts."""
HAND_MAX_GRIP_N = 40.0
"""The left hand's largest grip force (``LEFT_HAND.max_force_N``; a test keeps them equal;
not imported, which would load pydrake)."""
DEFAULT_GRIP_TRUST_FACTOR = 2.0
"""Factor around the training grip force within which the grip scaling is trusted."""

POSE, STD_F, STD_TAU, GRIP_LOW, GRIP_HIGH, NO_BOUND = 1, 2, 4, 8, 16, 32
FLAGS = {
    POSE: "pose outside the training poses",
    STD_F: "f_slip GP too uncertain here",
    STD_TAU: "tau_slip GP too uncertain here",
    GRIP_LOW: "grip force below the trusted range",
    GRIP_HIGH: "grip force above the trusted range",
    NO_BOUND: "a lower bound is 0 here (the model vouches for no load; unbounded numbers are null)",
}
"""Bit -> reason of an extrapolating answer."""


def trusted_grip_range(g0: float, factor: float) -> tuple[float, float]:
    """``(low, high)`` grip forces (N) around the training grip ``g0`` (module doc).

    >>> trusted_grip_range(25.0, 2.0)
    (12.5, 40.0)
    """
    return g0 / factor, min(g0 * factor, max(HAND_MAX_GRIP_N, g0))


def check_magnitudes(X: np.ndarray, W: np.ndarray | None, g: np.ndarray | None) -> None:
    """Refuse meaningless magnitudes of poses ``X``, wrenches ``W`` (n, 6), grips ``g``."""
    if np.any(np.abs(X) > MAX_POSE):
        bad = float(X[np.abs(X) > MAX_POSE].ravel()[0])
        raise ValueError(f"grasp_pose must be within +-{MAX_POSE:g} (m or rad), got {bad!r}")
    if W is not None:
        for cols, limit, what in (((0, 1, 2), MAX_FORCE_N, "N"), ((3, 4, 5), MAX_TORQUE_NM, "N m")):
            part = np.abs(W[..., list(cols)])
            out = (part > limit) | ((part > 0) & (part < MIN_LOAD))
            if np.any(out):
                bad = float(W[..., list(cols)][out].ravel()[0])
                raise ValueError(
                    f"wrench_H {'forces' if what == 'N' else 'torques'} must be 0 or within "
                    f"{MIN_LOAD:g} .. {limit:g} {what} in magnitude, got {bad!r}"
                )
    if g is not None:
        lo, hi = GRIP_FORCE_LIMITS_N
        out = (g < lo) | (g > hi)
        if np.any(out):
            raise ValueError(
                f"grip_force_N must be in [{lo:g}, {hi:g}] N (the hand's range is up to "
                f"{HAND_MAX_GRIP_N:g} N), got {float(g[out].ravel()[0])!r}"
            )


def explain(code: int, model) -> str:
    """The reason text of an extrapolation ``code`` (bits of :data:`FLAGS`) for ``model``."""
    parts = []
    for bit, text in FLAGS.items():
        if not code & bit:
            continue
        if bit == POSE:
            lo, hi = model.pose_low_, model.pose_high_
            if lo.size == 1:
                text += f" [{lo[0]:.4g}, {hi[0]:.4g}] m"
        elif bit in (GRIP_LOW, GRIP_HIGH):
            lo, hi = model.trusted_grip_range_N
            text += (
                f" [{lo:.4g}, {hi:.4g}] N (training {model.training_grip_force_N:.4g} N, "
                f"factor {model.grip_trust_factor:g}, hand max {HAND_MAX_GRIP_N:g} N)"
            )
        parts.append(text)
    return "; ".join(parts)


def explain_all(codes: np.ndarray, model) -> np.ndarray:
    """:func:`explain` of every code (an object array of text; ``""`` where none)."""
    codes = np.asarray(codes, dtype=np.int64)
    if not codes.any():  # the common case: nothing flagged
        return np.full(codes.shape, "", dtype=object)
    uniq, inv = np.unique(codes, return_inverse=True)
    texts = np.array([explain(int(c), model) for c in uniq], dtype=object)
    return texts[inv.reshape(codes.shape)]
