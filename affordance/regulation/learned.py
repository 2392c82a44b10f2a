"""The controllers' grip model from a learned affordance model (the GPs' lower bound).

:class:`LearnedGripModel` gives the controllers of :mod:`affordance.regulation.controllers`
what :class:`~affordance.regulation.grip_model.TwoPadGripModel` gives them -- ``r_y``,
``min_grip_force``, ``max_friction_torque``, ``virtual_mu`` -- from a fitted
:class:`~affordance.query.AffordanceModel` at one grasp pose instead of the object's true
friction coefficient: the limit surface is the model's shape (linear, elliptic or fitted
superellipse) on the GPs' LOWER bounds ``mean - k_sigma std`` at the pose, moved to the grip
``g`` as the model moves them (``f_lo ~ g``, ``tau_lo ~ g^k``).

The pose is fixed during a grasp, so the GP predictions are made once (``__init__``) and every
call is a few float operations (the same formulas as :func:`affordance.query.fast.query_one`,
which the tests hold it to): no GP in the 650 Hz loop.

``max_friction_torque`` ([Costanzo] Eq. 8's ``g``, the observer's largest static friction
torque at the load's centre of rotation) is the model's largest torque at the measured
tangential force, ``tau_lo(g) m_max(f_t / f_lo(g))``: the learned surface has no centre of
rotation to evaluate.
"""

from __future__ import annotations

import math
from functools import lru_cache
from pathlib import Path

from affordance.query.fast import _min_grip, _shape_ops
from affordance.sim.pads import SpherePad

__all__ = ["LearnedGripModel", "load_learned_grip_model"]

_RTOL = 1e-9  # as affordance.query.fast


class LearnedGripModel:
    """Limit surface of a learned affordance model's lower bound at ``grasp_pose_m``.

    Parameters
    ----------
    model : AffordanceModel
        Fitted model with one pose feature (``^O x_H``) and a closed-form shape.
    grasp_pose_m : float
        The grasp's ``^O x_H``.
    pad : SpherePad, optional
        The gripper's pads (for the gripper driver's lag model; not the object's friction).

    Attributes
    ----------
    force_per_N : float
        ``f_lo / g``: the translational lower bound per newton of grip.
    torque_per_N_k : float
        ``tau_lo / g^k``, N m per N^k.
    extrapolating : bool
        The model flags the pose as outside its training data.
    """

    def __init__(self, model, grasp_pose_m: float, pad: SpherePad | None = None) -> None:
        ops = _shape_ops(model.surface, model.fitted_exponent)
        if ops is None or model.n_features_in_ != 1:
            raise ValueError(
                "a learned grip model needs a linear, elliptic or fitted surface on one pose "
                f"feature, got surface {model.surface!r} with {model.n_features_in_} features"
            )
        x = float(grasp_pose_m)
        if not math.isfinite(x):
            raise ValueError(f"grasp_pose_m must be finite, got {grasp_pose_m!r}")
        g0 = model.training_grip_force_N
        q = model.query_one(x, [0.0] * 6, g0)
        f_lo, t_lo = q["f_slip_lower_N"], q["tau_slip_lower_Nm"]
        if not (f_lo > 0.0 and t_lo > 0.0):
            raise ValueError(
                f"the learned lower bound at ^O x_H = {x!r} m is not positive (f_slip "
                f"{f_lo!r} N, tau_slip {t_lo!r} N m at {g0!r} N): no grip holds by it"
            )
        self.model = model
        self.grasp_pose_m = x
        self.pad = SpherePad() if pad is None else pad
        self.k = float(model.torsion_exponent)
        self.force_per_N = f_lo / g0
        self.torque_per_N_k = t_lo / g0**self.k
        self.extrapolating = bool(q["extrapolating"])
        self._lam, self._grad, self._m_max, self._f_max = ops

    @property
    def virtual_mu(self) -> float:
        """``f_lo / g`` (the coefficient controlled sliding divides by)."""
        return self.force_per_N

    @property
    def torsion_exponent(self) -> float:
        return self.k

    def max_force_N(self, grip_force_N: float) -> float:
        return self.force_per_N * float(grip_force_N)

    def max_torque_Nm(self, grip_force_N: float) -> float:
        return self.torque_per_N_k * float(grip_force_N) ** self.k

    def r_y(self, grip_force_N: float, f_t_N: float, tau_n_Nm: float) -> float:
        """[Bogaard] Eq. 5 on the lower-bound surface (as ``AffordanceModel.query``'s R_y)."""
        g = float(grip_force_N)
        if not (g > 0.0 and math.isfinite(g)):
            return math.nan
        x = abs(float(f_t_N)) / (self.force_per_N * g)
        y = abs(float(tau_n_Nm)) / (self.torque_per_N_k * g**self.k)
        lam = self._lam(x, y)
        if lam < 1.0 - _RTOL:
            mm = self._m_max(x)
            return min(1.0, max(0.0, 1.0 - y / mm)) if mm > 0 else 0.0
        if lam > 1.0 + _RTOL:
            return 1.0 - lam
        return 0.0

    def min_grip_force(self, f_t_N: float, tau_n_Nm: float) -> float:
        """The smallest grip whose lower-bound surface holds ``(f_t, |tau_n|)``."""
        f, t = abs(float(f_t_N)), abs(float(tau_n_Nm))
        return _min_grip(
            self._lam, self._grad, f, t, self.force_per_N, self.torque_per_N_k, self.k, 1.0
        )

    def max_friction_torque(self, grip_force_N: float, f_t_N: float, tau_n_Nm: float) -> float:
        """The largest torque the surface allows at the tangential force ``f_t`` (0 at no grip;
        a non-finite grip gives NaN, which the controllers treat as a fault)."""
        g = float(grip_force_N)
        if not g > 0.0:
            return 0.0 if g == g else math.nan
        x = abs(float(f_t_N)) / (self.force_per_N * g)
        return self.max_torque_Nm(g) * self._m_max(x)


@lru_cache(maxsize=8)
def _load(path: str, mtime_ns: int):
    # on first use: the affordance model needs torch (through the gp layer)
    from affordance.query import AffordanceModel

    return AffordanceModel.load(path)


def load_learned_grip_model(
    path, grasp_pose_m: float, pad: SpherePad | None = None
) -> LearnedGripModel:
    """:class:`LearnedGripModel` of the affordance model saved at ``path`` (``affordance fit``),
    loaded once per file version."""
    p = Path(path)
    if not p.is_file():
        raise ValueError(f"--model: no affordance model file at {str(p)!r}")
    return LearnedGripModel(_load(str(p.resolve()), p.stat().st_mtime_ns), grasp_pose_m, pad)
