"""Virtual limit surface ([Costanzo] Sec. II-A, II-C, Eq. 13): integrals, approximators, inverse."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from affordance.limit_surface import VirtualLimitSurface
from affordance.limit_surface.approximators import (
    _C_CHECK,
    approximator_for,
    derive_all,
)
from affordance.limit_surface.pressure import normalized_wrench, pressure_shape

MU, FN, A = 0.5, 10.0, 0.005
K = {"uniform": 2.0 / 3.0, "hertz": 3.0 * math.pi / 16.0}  # [Bogaard] Eq. 4, uniform disk
KAPPA = {"uniform": 3.0 / 8.0, "hertz": 16.0 / (15.0 * math.pi)}  # <y^2> / (k a^2)
SLOPE0 = {"uniform": 1.0, "hertz": 3.0 * math.pi / 8.0}  # d f~ / d c~ at 0 = pi a int p dr / f_n
SHAPES = ("uniform", "hertz")
GAMMAS = (0.0, 1.0 / 3.0, 0.25)


def _brute_force_wrench(shape: str, c_tilde: float, n_r: int = 600, n_theta: int = 1200):
    """Second implementation: 2-D midpoint rule in polar coordinates about the pad centre."""
    r = (np.arange(n_r) + 0.5) / n_r
    th = (np.arange(n_theta) + 0.5) * 2 * np.pi / n_theta
    rr, tt = np.meshgrid(r, th, indexing="ij")
    p = np.ones_like(rr) if shape == "uniform" else np.sqrt(1 - rr**2)
    x, y = rr * np.cos(tt), rr * np.sin(tt)
    rho = np.hypot(x - c_tilde, y)
    da = rr * (1.0 / n_r) * (2 * np.pi / n_theta)
    w = p * da / np.sum(p * da)
    return np.sum(w * (c_tilde - x) / rho), np.sum(w * (x * x + y * y - c_tilde * x) / rho)


# ------------------------------------------------------------------ exact integrals


@pytest.mark.parametrize("shape", SHAPES)
def test_closed_form_limits(shape):
    ls = VirtualLimitSurface(MU, FN, A, shape)
    assert ls.max_force_N == pytest.approx(MU * FN, rel=1e-15)
    assert ls.max_torque_Nm == pytest.approx(K[shape] * MU * FN * A, rel=1e-12)
    for exact in (True, False):
        f0, t0 = ls.wrench_at_cor(0.0, exact=exact)
        f_inf, t_inf = ls.wrench_at_cor(1e6 * A, exact=exact)
        tol = 1e-9 if exact else 5e-3
        assert abs(f0) <= tol * ls.max_force_N
        assert t0 == pytest.approx(K[shape] * MU * FN * A, rel=tol)
        assert f_inf == pytest.approx(MU * FN, rel=tol)
        assert 0 <= t_inf <= max(tol, 1e-6) * ls.max_torque_Nm  # tau~ = kappa / c~ ~ 4e-7


@pytest.mark.parametrize("shape", SHAPES)
def test_closed_forms_match_friction_module(shape):
    friction = pytest.importorskip("affordance.soft_contact")
    fn = getattr(
        friction, "uniform_disk_slip_moment" if shape == "uniform" else "hertz_slip_moment"
    )
    ls = VirtualLimitSurface(MU, FN, A, shape)
    assert ls.max_torque_Nm == pytest.approx(float(fn(MU, FN, A)), rel=1e-12)
    assert float(ls.wrench_at_cor(0.0)[1]) == pytest.approx(float(fn(MU, FN, A)), rel=1e-9)


@pytest.mark.parametrize("shape", SHAPES)
def test_asymptotics_near_and_far(shape):
    s = pressure_shape(shape)
    f, _ = normalized_wrench(s, np.array([1e-6]))
    assert f[0] / 1e-6 == pytest.approx(SLOPE0[shape], rel=1e-6)
    _, t = normalized_wrench(s, np.array([1e5]))
    assert t[0] / s.torque_coefficient * 1e5 == pytest.approx(KAPPA[shape], rel=1e-6)
    assert s.tail_coefficient == pytest.approx(KAPPA[shape], rel=1e-12)


@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("c_tilde", [0.0, 0.3, 0.97, 1.0, 1.5, 4.0])
def test_exact_wrench_matches_2d_quadrature(shape, c_tilde):
    f, t = normalized_wrench(pressure_shape(shape), np.array([c_tilde]))
    fb, tb = _brute_force_wrench(shape, c_tilde)
    assert f[0] == pytest.approx(fb, abs=2e-4)
    assert t[0] == pytest.approx(tb, abs=2e-4)


@pytest.mark.parametrize("shape", SHAPES)
def test_traced_curve_convex_monotone_between_linear_and_elliptic(shape):
    ls = VirtualLimitSurface(MU, FN, A, shape)
    c = np.concatenate([[0.0], np.logspace(-4, 4, 3001)]) * A
    f, t = ls.wrench_at_cor(c)
    x, y = f / ls.max_force_N, t / ls.max_torque_Nm
    assert np.all(np.diff(x) > 0) and np.all(np.diff(y) < 0)
    assert np.all(x + y >= 1 - 1e-12)  # outside (or on) the linear surface
    assert np.all(x**2 + y**2 <= 1 + 1e-12)  # inside (or on) the ellipse
    d = np.diff(np.column_stack([x, y]), axis=0)
    cross = d[:-1, 0] * d[1:, 1] - d[:-1, 1] * d[1:, 0]
    assert np.all(cross <= 1e-15)  # turns one way: the region is convex
    assert np.all(ls.contains(0.999 * f, 0.999 * t))
    assert not np.any(ls.contains(1.003 * f[1:-1], 1.003 * t[1:-1]))


# ------------------------------------------------------------------ approximators


@pytest.mark.parametrize("shape", SHAPES)
def test_approximators_reproduce_integrated_curve(shape):
    s = pressure_shape(shape)
    ap = approximator_for(s)
    f, t = normalized_wrench(s, _C_CHECK)
    err_f = np.max(np.abs(ap.force(_C_CHECK) - f))
    err_t = np.max(np.abs(ap.torque(_C_CHECK) - t / s.torque_coefficient))
    assert err_f < 5e-4 and err_t < 5e-4  # the brief asks 5e-3
    assert err_f == pytest.approx(ap.max_error_force, rel=1e-6)
    assert err_t == pytest.approx(ap.max_error_torque, rel=1e-6)
    # exact end values by construction
    assert ap.force(np.array([0.0]))[0] == 0.0 and ap.torque(np.array([0.0]))[0] == pytest.approx(1)
    assert ap.force(np.array([1e12]))[0] == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize("shape", SHAPES)
def test_boundary_radially_close_to_integrated_curve(shape):
    ls = VirtualLimitSurface(MU, FN, A, shape)
    fb, tb = ls.boundary(513)
    c = np.concatenate([[0.0], np.logspace(-5, 6, 20001)]) * A
    fe, te = ls.wrench_at_cor(c)
    ang_e = np.arctan2(te / ls.max_torque_Nm, fe / ls.max_force_N)
    rad_e = np.hypot(fe / ls.max_force_N, te / ls.max_torque_Nm)
    ang_b = np.arctan2(tb / ls.max_torque_Nm, fb / ls.max_force_N)
    rad_b = np.hypot(fb / ls.max_force_N, tb / ls.max_torque_Nm)
    order = np.argsort(ang_e)
    rad_ref = np.interp(ang_b, ang_e[order], rad_e[order])
    assert np.max(np.abs(rad_b / rad_ref - 1)) < 5e-3
    assert np.max(np.abs(rad_b / rad_ref - 1)) < 1e-3  # what is achieved


def test_shipped_coefficients_rederive():
    """``approximators.json`` is what ``python -m affordance.limit_surface`` makes.

    The re-fit starts from the same fixed point, but Levenberg-Marquardt over redundant
    sums of sigmoids amplifies last-bit differences of the summation order (array alignment),
    so the curves, not the coefficients, are compared: to 5e-5, a fifth of the fit error.
    """
    data = derive_all()
    for name, d in data["shapes"].items():
        shipped = approximator_for(pressure_shape(name))
        fresh = type(shipped).from_dict(d)
        assert np.max(np.abs(fresh.force(_C_CHECK) - shipped.force(_C_CHECK))) < 5e-5
        assert np.max(np.abs(fresh.torque(_C_CHECK) - shipped.torque(_C_CHECK))) < 5e-5
        assert fresh.max_error_force == pytest.approx(shipped.max_error_force, abs=2e-5)
        assert fresh.max_error_torque == pytest.approx(shipped.max_error_torque, abs=2e-5)
        assert max(fresh.max_error_force, fresh.max_error_torque) < 5e-4


def test_callable_pressure_uniform_equals_builtin():
    ls_c = VirtualLimitSurface(MU, FN, A, lambda rho: np.ones_like(rho))
    ls_u = VirtualLimitSurface(MU, FN, A, "uniform")
    assert ls_c.max_torque_Nm == pytest.approx(ls_u.max_torque_Nm, rel=1e-12)
    c = np.array([0.0, 0.5, 1.0, 3.0]) * A
    np.testing.assert_allclose(ls_c.wrench_at_cor(c), ls_u.wrench_at_cor(c), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(
        ls_c.wrench_at_cor(c, exact=False), ls_u.wrench_at_cor(c, exact=False), atol=5e-4
    )


def test_paraboloid_callable_closed_forms_and_fit():
    """p ~ 1 - rho^2 (a hydroelastic sphere pad): k = 8/15, f~'(0) = 4/3, kappa = 5/16."""
    ls = VirtualLimitSurface(MU, FN, A, lambda rho: 1 - rho**2)
    assert ls.max_torque_Nm == pytest.approx(8 / 15 * MU * FN * A, rel=1e-10)
    assert ls.shape.tail_coefficient == pytest.approx(5 / 16, rel=1e-10)
    f, _ = normalized_wrench(ls.shape, np.array([1e-6]))
    assert f[0] / 1e-6 == pytest.approx(4 / 3, rel=1e-6)
    ap = ls.approximator
    assert ap.max_error_force < 1e-3 and ap.max_error_torque < 1e-3
    f_t, tau = ls.wrench_at_cor(np.logspace(-3, 3, 200) * A)
    x, y = f_t / ls.max_force_N, tau / ls.max_torque_Nm
    assert np.all(x + y >= 1 - 1e-12) and np.all(x**2 + y**2 <= 1 + 1e-12)


# ------------------------------------------------------------------ inverse problem (Eq. 13)

C_TILDES = np.array([0.0, 1e-4, 1e-2, 0.1, 0.5, 0.9, 1.0, 1.1, 2.0, 5.0, 30.0, 1e3, 1e5, 1e7])


@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("gamma", GAMMAS)
@pytest.mark.parametrize("f_true", [0.3 * FN, FN, 6.0 * FN])
def test_min_grip_force_recovers_known_normal_force(shape, gamma, f_true):
    ls = VirtualLimitSurface(MU, FN, A, shape, radius_exponent=gamma)
    truth = ls.at_normal_force(f_true)  # a(f) = a0 (f / f0)^gamma
    assert truth.contact_radius_m == pytest.approx(A * (f_true / FN) ** gamma)
    f_t, tau = truth.wrench_at_cor(C_TILDES * truth.contact_radius_m)  # exact integrals
    fn, c = ls.min_grip_force_N(f_t, tau, return_cor=True)
    np.testing.assert_allclose(fn, f_true, rtol=2e-3)  # the brief: 0.5 %
    mid = (C_TILDES > 0.05) & (C_TILDES < 20)
    np.testing.assert_allclose(c[mid], C_TILDES[mid], rtol=0.02)
    scalar = [ls.min_grip_force_N(float(a), float(b)) for a, b in zip(f_t, tau, strict=True)]
    np.testing.assert_allclose(scalar, fn, rtol=1e-12)


def test_min_grip_with_hertz_and_hydroelastic_radius_laws():
    """Radii from the friction module's contact laws: Hertz a ~ f^(1/3), hydroelastic f^(1/4)."""
    friction = pytest.importorskip("affordance.soft_contact")
    cases = [
        ("hertz", 1 / 3, lambda f: friction.hertz_contact_radius(f, 0.02, 1e6)),
        (
            lambda rho: 1 - rho**2,
            0.25,
            lambda f: friction.hydroelastic_sphere_contact_radius(f, 0.02, 1e6),
        ),
    ]
    for pressure, gamma, radius in cases:
        ls = VirtualLimitSurface(MU, FN, float(radius(FN)), pressure, radius_exponent=gamma)
        for f_true in (2.0, 25.0):
            truth = VirtualLimitSurface(MU, f_true, float(radius(f_true)), pressure)
            f_t, tau = truth.wrench_at_cor(np.array([0.0, 0.3, 1.0, 4.0]) * truth.contact_radius_m)
            np.testing.assert_allclose(ls.min_grip_force_N(f_t, tau), f_true, rtol=2e-3)


@pytest.mark.parametrize("gamma", GAMMAS)
def test_min_grip_special_loads(gamma):
    ls = VirtualLimitSurface(MU, FN, A, "hertz", radius_exponent=gamma)
    k = K["hertz"]
    pure_torque = (0.004 * FN**gamma / (k * MU * A)) ** (1 / (1 + gamma))
    for force, torque in [(0.0, 0.0), (3.0, 0.0), (0.0, 0.004), (0.0, -0.004)]:
        expect = {0.0: 0.0, 3.0: 3.0 / MU}[force] if torque == 0 else pure_torque
        assert ls.min_grip_force_N(force, torque) == pytest.approx(expect, rel=1e-12)
    fn, c = ls.min_grip_force_N(
        np.array([0.0, 3.0, 0.0]), np.array([0.0, 0.0, 0.004]), return_cor=True
    )
    np.testing.assert_allclose(fn, [0.0, 3.0 / MU, pure_torque], rtol=1e-12)
    assert c.tolist() == [0.0, math.inf, 0.0]
    # on this surface the minimum grip of its own boundary is its grip force
    f_b, t_b = ls.boundary(33)
    np.testing.assert_allclose(ls.min_grip_force_N(f_b, t_b), FN, rtol=1e-6)
    # scaling the load along a ray: Eq. 13 is homogeneous of degree 1 when gamma = 0
    if gamma == 0:
        assert ls.min_grip_force_N(2.0, 0.006) * 2 == pytest.approx(ls.min_grip_force_N(4.0, 0.012))


def test_cor_from_wrench_conventions_and_scalar_path(rng):
    ls = VirtualLimitSurface(MU, FN, A)
    f_t, tau = ls.wrench_at_cor(np.array([0.2, 1.0, 3.0]) * A)
    np.testing.assert_allclose(ls.cor_from_wrench(f_t, tau), [0.2, 1.0, 3.0], rtol=0.02)
    assert ls.cor_from_wrench(2.0, 0.0) == math.inf
    assert ls.cor_from_wrench(0.0, 0.01) == 0.0 and ls.cor_from_wrench(0.0, 0.0) == 0.0
    f = rng.uniform(0, 6, 50)
    t = rng.uniform(-0.02, 0.02, 50)
    vec = ls.cor_from_wrench(f, t)
    np.testing.assert_allclose(
        [ls.cor_from_wrench(float(a), float(b)) for a, b in zip(f, t, strict=True)], vec
    )
    # scaling the load does not move its ray
    np.testing.assert_allclose(ls.cor_from_wrench(3 * f, 3 * t), vec, rtol=1e-10)


def test_scalar_paths_equal_vector_paths(rng):
    """The plain-Python float paths (for control loops) are the numpy paths, number for number."""
    ls = VirtualLimitSurface(MU, FN, A, "hertz", radius_exponent=0.25)
    fb, tb = ls.boundary(40)
    f = np.concatenate([rng.uniform(0, 7, 300), [0, 0, 3.0], fb, 1.02 * fb])
    t = np.concatenate([rng.uniform(-0.03, 0.03, 300), [0, 0.004, 0], tb, 1.02 * tb])
    pairs = list(zip(f.tolist(), t.tolist(), strict=True))
    np.testing.assert_allclose(
        np.array([ls.safety_margins(a, b) for a, b in pairs]).T, ls.safety_margins(f, t), atol=1e-12
    )
    np.testing.assert_allclose(
        [ls.load_ratio(a, b) for a, b in pairs], ls.load_ratio(f, t), rtol=1e-12
    )
    assert [ls.contains(a, b) for a, b in pairs] == ls.contains(f, t).tolist()
    with pytest.raises(ValueError, match="force_N"):
        ls.safety_margins(-1.0, 0.0)


def test_boundary_slope_is_minus_cor_offset():
    """The LS normal is the twist (c, 1), so dtau/df_t = -c along the surface ([Costanzo] Eq. 4)."""
    ls = VirtualLimitSurface(MU, FN, A, "hertz")
    c = np.array([0.3, 0.7, 1.5, 3.0]) * A
    f_t, tau = ls.wrench_at_cor(c)
    np.testing.assert_allclose(ls.boundary_slope(f_t), -c, rtol=0.03)
    n_f, n_m = ls.boundary_normal(f_t, tau)
    np.testing.assert_allclose(n_f / n_m, c, rtol=0.03)


# ------------------------------------------------------------------ bad input


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"mu": 0.0}, "mu"),
        ({"mu": float("nan")}, "mu"),
        ({"normal_force_N": -1.0}, "normal_force_N"),
        ({"normal_force_N": float("inf")}, "normal_force_N"),
        ({"contact_radius_m": 0.0}, "contact_radius_m"),
        ({"pressure": "parabolic"}, "pressure"),
        ({"pressure": 3}, "pressure"),
        ({"pressure": lambda r: -np.ones_like(r)}, "pressure"),
        ({"pressure": lambda r: np.full_like(r, np.nan)}, "pressure"),
        ({"radius_exponent": 1.5}, "radius_exponent"),
        ({"radius_exponent": float("nan")}, "radius_exponent"),
    ],
)
def test_bad_construction_names_the_argument(kwargs, name):
    args = {"mu": MU, "normal_force_N": FN, "contact_radius_m": A, **kwargs}
    with pytest.raises(ValueError, match=name):
        VirtualLimitSurface(**args)


@pytest.mark.parametrize(
    ("force", "torque", "name"),
    [
        (float("nan"), 0.01, "force_N"),
        (-1.0, 0.01, "force_N"),
        (1.0, float("inf"), "torque_Nm"),
        (np.array([1.0, np.nan]), np.array([0.0, 0.0]), "force_N"),
        (np.array([1.0, 2.0]), np.array([0.0, -np.inf]), "torque_Nm"),
    ],
)
def test_bad_loads_name_the_argument(force, torque, name):
    ls = VirtualLimitSurface(MU, FN, A)
    for method in (ls.min_grip_force_N, ls.cor_from_wrench, ls.safety_margins, ls.load_ratio):
        with pytest.raises(ValueError, match=name):
            method(force, torque)


def test_bad_cor_and_zero_pressure():
    ls = VirtualLimitSurface(MU, FN, A)
    with pytest.raises(ValueError, match="c_m"):
        ls.wrench_at_cor(-0.001)
    with pytest.raises(ValueError, match="c_m"):
        ls.wrench_at_cor(np.nan)
    with pytest.raises(ValueError, match="pressure must be positive"):
        VirtualLimitSurface(MU, FN, A, lambda r: np.zeros_like(r))


@settings(max_examples=80, deadline=None, derandomize=True)
@given(
    log_f=st.one_of(st.just(-math.inf), st.floats(-320, 4)),
    log_t=st.one_of(st.just(-math.inf), st.floats(-320, 2)),
    gamma=st.sampled_from(GAMMAS),
    shape=st.sampled_from(SHAPES),
)
def test_min_grip_puts_the_load_on_its_surface(log_f, log_t, gamma, shape):
    """Property: at f_nLS the load's load ratio is 1 (a second solver: the ray inversion at
    fixed grip), across 300 decades including subnormals, zeros and the scalar path."""
    ls = VirtualLimitSurface(MU, FN, A, shape, radius_exponent=gamma)
    f, t = 10.0**log_f, -(10.0**log_t)
    fn, c = ls.min_grip_force_N(f, t, return_cor=True)
    vec = ls.min_grip_force_N(np.array([f]), np.array([t]))
    assert fn == pytest.approx(float(vec[0]), rel=1e-12) and fn >= 0 and c >= 0
    if f == 0 and t == 0:
        assert fn == 0
    elif fn > 1e-250:
        assert ls.at_normal_force(fn).load_ratio(f, t) == pytest.approx(1.0, rel=1e-7)
