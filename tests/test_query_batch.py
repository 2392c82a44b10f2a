"""The optimized batch query against a reference built on the generic limit-surface API.

:meth:`AffordanceModel.query` evaluates closed-form shape operations, an active-set Newton
for the minimum grip force and an in-place quadrature (:mod:`affordance.query.batch`).  The
reference below recomputes every field the way the model did before: GP predictions query
by query (``predict_one``), the shape's :class:`LimitSurface` methods (validated, generic),
a Newton over all queries at once, and the general quadrature that allows zero stds.
"""

from __future__ import annotations

import numpy as np
import pytest

from affordance.gp import SlipBoundGP
from affordance.query import AffordanceModel, slip_probability
from affordance.query.probability import _quadrature, _quadrature_general

G0 = 10.0


@pytest.fixture(scope="module")
def gps():
    rng = np.random.default_rng(11)
    x = np.linspace(-0.1, 0.1, 14)[:, None]
    xt = np.linspace(-0.1, 0.1, 10)[:, None]
    f = 8.0 + 30.0 * x[:, 0] ** 2 + 10.0 * x[:, 0] + 0.15 * rng.standard_normal(14)
    t = 0.05 + 0.1 * xt[:, 0] + 0.002 * rng.standard_normal(10)
    kw = dict(backend="sklearn", mean="zero", n_restarts=1, random_state=0)
    return SlipBoundGP(**kw).fit(x, f), SlipBoundGP(**kw).fit(xt, t)


def _reference(model: AffordanceModel, poses, W, g, margin):
    """Every field of the report through the generic LimitSurface API (the former code)."""
    pf, pt = model.f_slip_gp.predictor_, model.tau_slip_gp.predictor_
    mf, sf = np.array([pf.predict_one(float(x), "observation") for x in poses]).T
    mt, st = np.array([pt.predict_one(float(x), "observation") for x in poses]).T
    lf = np.sqrt(np.maximum(sf**2 - pf.noise_var, 0.0))
    lt = np.sqrt(np.maximum(st**2 - pt.noise_var, 0.0))
    extrap = (poses < model.pose_low_[0]) | (poses > model.pose_high_[0])
    extrap |= lf > model.max_std_ratio * model.f_slip_gp.sigma_f_
    extrap |= lt > model.max_std_ratio * model.tau_slip_gp.sigma_f_
    extrap |= (g < G0 / 2.0) | (g > min(2.0 * G0, 40.0))  # the trusted grip range, factor 2
    s = g / G0
    sk = s**model.torsion_exponent
    mf, sf, mt, st = mf * s, sf * s, mt * sk, st * sk
    f, tau = np.hypot(W[:, 1], W[:, 2]), np.abs(W[:, 3])
    f_lo = np.maximum(mf - model.k_sigma * sf, 0.0)
    t_lo = np.maximum(mt - model.k_sigma * st, 0.0)
    shape = model.shape_
    held = (f_lo > 0) & (t_lo > 0)
    extrap |= ~held  # a zero lower bound: the model vouches for no load
    x = np.where(held, f / np.where(held, f_lo, 1.0), 0.0)
    y = np.where(held, tau / np.where(held, t_lo, 1.0), 0.0)
    lam = np.where(held, shape.load_ratio(x, y), np.inf)
    r_y, r_x = (np.where(held, r, -np.inf) for r in shape.safety_margins(x, y))
    n_f, n_t = np.broadcast_arrays(*(np.asarray(v, float) for v in shape.boundary_normal(x, y)))
    tie = np.abs(n_t - n_f) <= 1e-9 * (np.abs(n_t) + np.abs(n_f))
    rotate = np.where(held, np.where(tie, y > x, n_t > n_f), tau > f)
    # minimum grip: Newton on log g over all queries until every step is below 1e-13
    k = model.torsion_exponent
    a_f, a_t = f_lo / g, t_lo / g**k
    zero = (f == 0) & (tau == 0)
    live = held & ~zero
    af, at = np.where(live, a_f, 1.0), np.where(live, a_t, 1.0)
    fl, tl = np.where(live, f, 1.0), np.where(live, tau, 1.0)
    t = np.log(shape.load_ratio(fl / af, tl / at) / (1.0 - margin)) / (0.5 * (1.0 + k))
    for _ in range(50):
        xx, yy = fl / (af * np.exp(t)), tl / (at * np.exp(t) ** k)
        lam_n = np.asarray(shape.load_ratio(xx, yy), float)
        gx, gy = (np.asarray(v, float) for v in shape.boundary_normal(xx, yy))
        step = (np.log(lam_n) - np.log(1.0 - margin)) / (-(xx * gx + k * yy * gy) / lam_n)
        t = t - step
        if np.all(np.abs(step) < 1e-13):
            break
    g_min = np.where(zero, 0.0, np.where(live, np.exp(t), np.inf))
    return {
        "safe": held & (lam <= 1.0) & ~extrap,
        "R_y": r_y,
        "R_x": r_x,
        "load_ratio": np.where(held | (f > 0) | (tau > 0), lam, 0.0),
        "slip_mode": np.where(rotate, "rotate", "translate"),
        "max_translation_force_N": np.where(held, f_lo * shape.max_force_at_torque(y), 0.0),
        "max_rotation_torque_Nm": np.where(held, t_lo * shape.max_torque_at_force(x), 0.0),
        "min_grip_force_N": g_min,
        "extrapolating": extrap,
        "f_slip_mean_N": mf,
        "f_slip_std_N": sf,
        "tau_slip_mean_Nm": mt,
        "tau_slip_std_Nm": st,
        "f_slip_lower_N": f_lo,
        "tau_slip_lower_Nm": t_lo,
        "slip_probability": slip_probability(f, tau, mf, sf, mt, st, model._h),
    }


@pytest.mark.parametrize("surface", ["linear", "elliptic", "fitted", "virtual"])
@pytest.mark.parametrize("margin", [0.0, 0.2])
def test_batch_query_matches_reference(gps, surface, margin, rng):
    model = AffordanceModel(*gps, training_grip_force_N=G0, surface=surface, fitted_exponent=1.6)
    n = 600
    poses = rng.uniform(-0.12, 0.12, n)
    poses[:20] = rng.uniform(1.0, 5.0, 20)  # far outside: wide posterior, often not held
    W = np.zeros((n, 6))
    W[:, 1:3] = rng.uniform(-5, 5, (n, 2))
    W[:, 3] = rng.uniform(-0.05, 0.05, n)
    W[20:25] = 0.0  # no load
    W[25:30, 1:3] = 0.0  # pure torque
    W[30:35, 3] = 0.0  # pure force
    g = rng.uniform(3.0, 25.0, n)
    rep = model.query(poses, W, grip_force_N=g, margin=margin)
    ref = _reference(model, poses, W, g, margin)
    assert not all(np.asarray(rep.f_slip_lower_N) > 0)  # both branches are exercised
    for key, want in ref.items():
        got = np.asarray(getattr(rep, key))
        if want.dtype.kind in "bU":
            np.testing.assert_array_equal(got, want, err_msg=key)
        else:
            np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-12, err_msg=key)


def test_inplace_quadrature_matches_general(rng):
    n = 400
    f, tau = rng.uniform(0, 4, n), rng.uniform(0, 0.06, n)
    mf, sf = rng.uniform(2, 8, n), rng.uniform(0.05, 1.0, n)
    mt, st = rng.uniform(0.02, 0.08, n), rng.uniform(0.001, 0.02, n)
    for h in (lambda m: 1.0 - m, lambda m: np.sqrt(1.0 - m * m)):
        fast = _quadrature(f, tau, mf, sf, mt, st, h, 32)
        np.testing.assert_allclose(
            fast, _quadrature_general(f, tau, mf, sf, mt, st, h, 32), rtol=1e-12, atol=1e-15
        )
        assert 0.05 < fast.mean() < 0.95  # a mix of likely and unlikely slips


def test_batch_predict_matches_scalar_path(gps, rng):
    x = rng.uniform(-0.3, 0.3, 300)
    for gp in gps:
        p = gp.predictor_
        for kind in ("latent", "observation"):
            mean, std = p.predict_batch(x, kind=kind)
            one = np.array([p.predict_one(float(v), kind) for v in x])
            np.testing.assert_allclose(mean, one[:, 0], rtol=1e-12)
            np.testing.assert_allclose(std, one[:, 1], rtol=1e-9, atol=1e-12 * std.max())
