"""Scalar fast path of :meth:`AffordanceModel.query` for control loops (one query, floats only).

Same answers as the vectorized query (the tests hold them to 1e-9), computed with ``math``
on floats: the GPs' cached Cholesky predictors (:class:`affordance.gp.FastGPPredictor`),
closed-form linear / elliptic / superelliptic shapes, the slip-probability quadrature of
:mod:`affordance.query.probability` on its few nodes, and a Newton solve for the minimum
grip force.  The virtual shape has no closed form and falls back to the vectorized query.
"""

from __future__ import annotations

import math

import numpy as np

from affordance.query import trust
from affordance.query.probability import _PRUNE_SIGMA, _quadrature

__all__ = ["query_one"]

_RTOL = 1e-9


def _shape_ops(surface: str, p: float):
    """(lam, grad, m_max(x), f_max(y)) of the unit shape as float functions."""
    if surface == "linear":
        return (
            lambda x, y: x + y,
            lambda x, y, lam: (1.0, 1.0),
            lambda x: max(0.0, 1.0 - x),
            lambda y: max(0.0, 1.0 - y),
        )
    if surface == "elliptic":
        return (
            math.hypot,
            lambda x, y, lam: (x / lam, y / lam) if lam > 0 else (0.0, 1.0),
            lambda x: math.sqrt(max(0.0, 1.0 - x * x)),
            lambda y: math.sqrt(max(0.0, 1.0 - y * y)),
        )
    if surface == "fitted":
        inv = 1.0 / p

        def grad(x, y, lam):
            if lam <= 0:
                return 0.0, 1.0
            g = lam ** (1.0 - p)
            return g * x ** (p - 1.0), g * y ** (p - 1.0)

        return (
            lambda x, y: (x**p + y**p) ** inv,
            grad,
            lambda x: max(0.0, 1.0 - min(x, 1.0) ** p) ** inv,
            lambda y: max(0.0, 1.0 - min(y, 1.0) ** p) ** inv,
        )
    return None


def _probability(f, tau, mf, sf, mt, st, h_vec, n_nodes) -> float:
    """:func:`affordance.query.probability.slip_probability` for one load (same rules)."""
    z = _PRUNE_SIGMA
    f_a, t_a = mf - z * sf, mt - z * st
    if f_a > 0 and t_a > tau and f < f_a * float(h_vec(np.array([tau / t_a]))[0]):
        return 0.0
    f_b, t_b = mf + z * sf, mt + z * st
    if t_b <= tau or f_b <= 0 or f >= f_b * float(h_vec(np.array([tau / t_b]))[0]):
        return 1.0
    args = (np.array([v]) for v in (f, tau, mf, sf, mt, st))
    return float(_quadrature(*args, h_vec, n_nodes)[0])


def _min_grip(lam_fn, grad_fn, f, tau, a_f, a_t, k, target) -> float:
    """Smallest g with lam(f / (a_f g), tau / (a_t g^k)) = target, by Newton on log g.

    d log(lam) / d log(g) = -(x lam_x + k y lam_y) / lam lies in [-k, -1] for a gauge, so
    Newton from a good start converges in a few steps.
    """
    if f == 0.0 and tau == 0.0:
        return 0.0
    if a_f <= 0.0 or a_t <= 0.0:
        return math.inf
    t = 0.0
    lam = lam_fn(f / a_f, tau / a_t)
    t = math.log(lam / target) / (0.5 * (1.0 + k))
    for _ in range(50):
        g = math.exp(t)
        x, y = f / (a_f * g), tau / (a_t * g**k)
        lam = lam_fn(x, y)
        gx, gy = grad_fn(x, y, lam)
        slope = -(x * gx + k * y * gy) / lam
        step = (math.log(lam) - math.log(target)) / slope
        t -= step
        if abs(step) < 1e-13:
            break
    return math.exp(t)


def query_one(model, grasp_pose: float, wrench_H, grip_force_N: float | None = None) -> dict:
    """One query on floats; returns the fields of :class:`QueryReport` as a dict of scalars."""
    ops = _shape_ops(model.surface, model.fitted_exponent)
    if ops is None or model.n_features_in_ != 1:
        return model.query(grasp_pose, wrench_H, grip_force_N).to_dict(0)
    lam_fn, grad_fn = ops[0], ops[1]
    x_pose, g = _checked(model, grasp_pose, wrench_H, grip_force_N)
    fy, fz, tx = float(wrench_H[1]), float(wrench_H[2]), float(wrench_H[3])
    f, tau = math.hypot(fy, fz), abs(tx)
    mf, sf, mt, st, code = _bounds(model, x_pose, g)
    kk = model.k_sigma
    f_lo, t_lo = max(mf - kk * sf, 0.0), max(mt - kk * st, 0.0)
    held = f_lo > 0 and t_lo > 0
    code |= 0 if held else trust.NO_BOUND
    extrap = code != 0
    if held:
        lam, r_y, r_x, rotate, max_f, max_t = _margins(ops, f / f_lo, tau / t_lo, f_lo, t_lo)
    else:
        lam = math.inf if (f > 0 or tau > 0) else 0.0
        r_y = r_x = -math.inf
        rotate = tau > f
        max_f = max_t = 0.0
    p = _probability(f, tau, mf, sf, mt, st, model._h, model.n_nodes)
    k = model.torsion_exponent
    g_min = _min_grip(lam_fn, grad_fn, f, tau, f_lo / g, t_lo / g**k, k, 1.0)
    return {
        "safe": bool(held and lam <= 1.0 and not extrap and model.model_adequate),
        "slip_probability": p,
        "R_y": r_y,
        "R_x": r_x,
        "load_ratio": lam,
        "slip_mode": "rotate" if rotate else "translate",
        "max_translation_force_N": max_f,
        "max_rotation_torque_Nm": max_t,
        "min_grip_force_N": g_min,
        "extrapolating": bool(extrap),
        "extrapolation_reason": trust.explain(code, model) if code else "",
        "tangential_force_N": f,
        "torsion_Nm": tau,
        "f_slip_mean_N": mf,
        "f_slip_std_N": sf,
        "tau_slip_mean_Nm": mt,
        "tau_slip_std_Nm": st,
        "f_slip_lower_N": f_lo,
        "tau_slip_lower_Nm": t_lo,
        "grip_force_N": g,
        "model_adequate": model.model_adequate,
    }


def _checked(model, grasp_pose, wrench_H, grip_force_N) -> tuple[float, float]:
    """``(pose, grip force N)`` of one query; ``ValueError`` naming a non-finite or
    out-of-range input (the magnitudes through the vectorized check, which names them)."""
    x_pose = float(grasp_pose)
    if not math.isfinite(x_pose):
        raise ValueError(f"grasp_pose must be finite, got {grasp_pose!r}")
    if len(wrench_H) != 6:
        raise ValueError(f"wrench_H must be a 6-vector [fx, fy, fz, tx, ty, tz], got {wrench_H!r}")
    if not all(math.isfinite(float(v)) for v in wrench_H):
        raise ValueError(f"wrench_H must be finite, got {list(wrench_H)!r}")
    g0 = model.training_grip_force_N
    g = g0 if grip_force_N is None else float(grip_force_N)
    if not (g > 0 and math.isfinite(g)):
        raise ValueError(f"grip_force_N must be > 0, got {grip_force_N!r}")
    forces = tuple(abs(float(wrench_H[i])) for i in (0, 1, 2))
    torques = tuple(abs(float(wrench_H[i])) for i in (3, 4, 5))
    if not (
        abs(x_pose) <= trust.MAX_POSE
        and max(forces) <= trust.MAX_FORCE_N
        and max(torques) <= trust.MAX_TORQUE_NM
        and all(v == 0.0 or v >= trust.MIN_LOAD for v in (*forces, *torques))
        and trust.GRIP_FORCE_LIMITS_N[0] <= g <= trust.GRIP_FORCE_LIMITS_N[1]
    ):  # the vectorized check names the bad value
        trust.check_magnitudes(
            np.array([x_pose]), np.array([float(v) for v in wrench_H]), np.array([g])
        )
    return x_pose, g


def _bounds(model, x_pose: float, g: float) -> tuple:
    """``(mf, sf, mt, st, code)``: the GPs' observation means and stds at ``x_pose``
    scaled to the grip ``g`` (N, N m), and the trust flags of :mod:`affordance.query.trust`
    (pose outside the training, latent std too large, grip outside the trusted range)."""
    pf, pt = model.f_slip_gp.predictor_, model.tau_slip_gp.predictor_
    mf, sf = pf.predict_one(x_pose, "observation")
    mt, st = pt.predict_one(x_pose, "observation")
    lf = math.sqrt(max(sf * sf - pf.noise_var, 0.0))
    lt = math.sqrt(max(st * st - pt.noise_var, 0.0))
    g_lo, g_hi = model.trusted_grip_range_N
    code = trust.POSE if not (model.pose_low_[0] <= x_pose <= model.pose_high_[0]) else 0
    code |= trust.STD_F if lf > model.max_std_ratio * model.f_slip_gp.sigma_f_ else 0
    code |= trust.STD_TAU if lt > model.max_std_ratio * model.tau_slip_gp.sigma_f_ else 0
    code |= trust.GRIP_LOW if g < g_lo else (trust.GRIP_HIGH if g > g_hi else 0)
    s = g / model.training_grip_force_N
    sk = s**model.torsion_exponent
    return mf * s, sf * s, mt * sk, st * sk, code


def _margins(ops, x: float, y: float, f_lo: float, t_lo: float) -> tuple:
    """``(load ratio, R_y, R_x, rotate, max force N, max torque N m)`` of the load ``(x, y)``
    normalized by the lower bounds ``(f_lo, t_lo)`` on the shape ``ops``."""
    lam_fn, grad_fn, m_max, f_max = ops
    lam = lam_fn(x, y)
    if lam < 1.0 - _RTOL:
        mm, ff = m_max(x), f_max(y)
        r_y = min(1.0, max(0.0, 1.0 - y / mm)) if mm > 0 else 0.0
        r_x = min(1.0, max(0.0, 1.0 - x / ff)) if ff > 0 else 0.0
    elif lam > 1.0 + _RTOL:
        r_y = r_x = 1.0 - lam
    else:
        r_y = r_x = 0.0
    gx, gy = grad_fn(x, y, lam if lam > 0 else 0.0)
    rotate = y > x if abs(gy - gx) <= 1e-09 * (abs(gx) + abs(gy)) else gy > gx
    return lam, r_y, r_x, rotate, f_lo * f_max(y), t_lo * m_max(x)
