"""The LimitSurface interface and the generalized safety margin ([Bogaard] Eq. 5, Fig. 2)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from affordance.limit_surface import (
    EllipticLimitSurface,
    FittedLimitSurface,
    LimitSurface,
    LinearLimitSurface,
    VirtualLimitSurface,
)

SURFACES = {
    "linear": LinearLimitSurface(5.0, 0.02),
    "elliptic": EllipticLimitSurface(5.0, 0.02),
    "virtual-uniform": VirtualLimitSurface(0.5, 10.0, 0.005),
    "virtual-hertz": VirtualLimitSurface(0.8, 4.0, 0.003, "hertz", radius_exponent=1 / 3),
    "quadratic": FittedLimitSurface((0.01, -0.001, 0.0005), 2.0),
}
NAMES = list(SURFACES)
HYP = settings(max_examples=60, deadline=None, derandomize=True)
angles = st.floats(0.0, math.pi / 2)


def _direction(ls: LimitSurface, theta: float):
    return ls.max_force_N * math.cos(theta), ls.max_torque_Nm * math.sin(theta)


def _hit(ls: LimitSurface, theta: float):
    f, t = ls.ray_hit(*_direction(ls, theta))
    return float(f), float(t)


@pytest.fixture(params=NAMES)
def ls(request) -> LimitSurface:
    return SURFACES[request.param]


# ------------------------------------------------------------------ fixed points


def test_no_load_margins_are_one(ls):
    r_y, r_x = ls.safety_margins(0.0, 0.0)
    assert (r_y, r_x) == (1.0, 1.0)
    assert ls.load_ratio(0.0, 0.0) == 0.0 and ls.contains(0.0, 0.0)
    assert ls.ray_hit(0.0, 0.0) == (0.0, ls.max_torque_Nm)  # the pure-torque convention


def test_boundary_is_on_the_surface(ls):
    f, t = ls.boundary(200)
    assert (f[0], t[0]) == (ls.max_force_N, 0.0) and (f[-1], t[-1]) == (0.0, ls.max_torque_Nm)
    assert np.all(np.diff(f) < 0) and np.all(np.diff(t) > 0)
    np.testing.assert_allclose(ls.load_ratio(f, t), 1.0, rtol=1e-12)
    r_y, r_x = ls.safety_margins(f, t)
    assert np.all(r_y == 0.0) and np.all(r_x == 0.0)
    assert np.all(ls.contains(f, t))
    # the ray kernel and the M_max(F) / F_max(M) kernels describe the same curve
    np.testing.assert_allclose(ls.max_torque_at_force(f), t, atol=1e-9 * ls.max_torque_Nm)
    np.testing.assert_allclose(ls.max_force_at_torque(t), f, atol=1e-9 * ls.max_force_N)


def test_intercepts_and_beyond(ls):
    assert ls.max_torque_at_force(0.0) == pytest.approx(ls.max_torque_Nm, rel=1e-12)
    assert ls.max_force_at_torque(0.0) == pytest.approx(ls.max_force_N, rel=1e-12)
    assert ls.max_torque_at_force(1.5 * ls.max_force_N) == 0.0
    assert ls.max_force_at_torque(-1.5 * ls.max_torque_Nm) == 0.0
    # R_y on the open segment M = 0, F < F_max is 1 (the paper's ratio); 0 at the corner
    assert ls.safety_margins(0.5 * ls.max_force_N, 0.0)[0] == 1.0
    assert ls.safety_margins(ls.max_force_N, 0.0) == (0.0, 0.0)


# ------------------------------------------------------------------ properties


@HYP
@given(theta=angles, scale=st.floats(0.0, 0.9))
def test_strictly_positive_inside(theta, scale):
    for ls in SURFACES.values():
        f, t = _hit(ls, theta)
        r_y, r_x = ls.safety_margins(scale * f, scale * t)
        assert 0 < r_y <= 1 and 0 < r_x <= 1
        assert r_y >= 0.1 - 1e-9 or r_x >= 0.1 - 1e-9  # at least the radial slack
        assert ls.contains(scale * f, scale * t)
        assert ls.load_ratio(scale * f, scale * t) == pytest.approx(scale, abs=1e-12)
        # the paper's formulas, from the public M_max(F) and F_max(M)
        m_cap = ls.max_torque_at_force(scale * f)
        f_cap = ls.max_force_at_torque(scale * t)
        assert r_y == pytest.approx(1 - scale * t / m_cap, abs=1e-9)
        assert r_x == pytest.approx(1 - scale * f / f_cap, abs=1e-9)


@HYP
@given(theta=angles, scale=st.floats(1.1, 10.0))
def test_negative_outside_and_radial(theta, scale):
    for ls in SURFACES.values():
        f, t = _hit(ls, theta)
        r_y, r_x = ls.safety_margins(scale * f, scale * t)
        assert r_y == pytest.approx(1 - scale, rel=1e-9) and r_x == r_y
        assert not ls.contains(scale * f, scale * t)


@HYP
@given(theta=angles, eps=st.floats(1e-8, 1e-4))
def test_margins_continuous_across_boundary(theta, eps):
    for ls in SURFACES.values():
        f, t = _hit(ls, theta)
        below = ls.safety_margins((1 - eps) * f, (1 - eps) * t)
        above = ls.safety_margins((1 + eps) * f, (1 + eps) * t)
        assert max(abs(x) for x in above) <= 1.01 * eps
        # inside, the paper's ratios shrink with the distance to the curve
        if 0.05 < theta < math.pi / 2 - 0.05:
            assert max(below) <= 200 * eps
        assert min(below) >= 0 and max(above) < 0


@HYP
@given(
    f=st.floats(0.0, 8.0),
    t=st.floats(-0.03, 0.03),
    df=st.floats(0.0, 2.0),
    dt=st.floats(0.0, 0.01),
)
def test_margins_monotone_and_contains_agrees(f, t, df, dt):
    for ls in SURFACES.values():
        sf, st_ = ls.max_force_N / 5.0, ls.max_torque_Nm / 0.02  # same relative load everywhere
        a = ls.safety_margins(f * sf, t * st_)
        b = ls.safety_margins((f + df) * sf, (abs(t) + dt) * st_)
        assert b[0] <= a[0] + 1e-12 and b[1] <= a[1] + 1e-12
        held = ls.contains(f * sf, t * st_)
        assert bool(held) == (min(a) >= 0)
        assert bool(held) == (ls.load_ratio(f * sf, t * st_) <= 1 + 1e-9)


@HYP
@given(theta=angles, s=st.floats(0.01, 100.0))
def test_load_ratio_homogeneous_and_normal(theta, s):
    for ls in SURFACES.values():
        f, t = _direction(ls, theta)
        lam = ls.load_ratio(f, t)
        assert ls.load_ratio(s * f, s * t) == pytest.approx(s * lam, rel=1e-9)
        n_f, n_m = ls.boundary_normal(f, t)
        hf, ht = ls.ray_hit(f, t)
        assert n_f >= 0 and n_m >= 0
        assert n_f * hf + n_m * ht == pytest.approx(1.0, rel=1e-6)


@pytest.mark.parametrize("name", NAMES)
def test_normal_is_gradient_of_load_ratio(name):
    """Second implementation: central differences of lambda at boundary points."""
    ls = SURFACES[name]
    f, t = ls.boundary(9)
    f, t = f[1:-1], t[1:-1]
    h_f, h_t = 1e-5 * ls.max_force_N, 1e-5 * ls.max_torque_Nm
    g_f = (ls.load_ratio(f + h_f, t) - ls.load_ratio(f - h_f, t)) / (2 * h_f)
    g_t = (ls.load_ratio(f, t + h_t) - ls.load_ratio(f, t - h_t)) / (2 * h_t)
    n_f, n_m = ls.boundary_normal(f, t)
    np.testing.assert_allclose(n_f * ls.max_force_N, g_f * ls.max_force_N, rtol=1e-3, atol=1e-4)
    np.testing.assert_allclose(n_m * ls.max_torque_Nm, g_t * ls.max_torque_Nm, rtol=1e-3, atol=1e-4)
    slope = ls.boundary_slope(f)
    np.testing.assert_allclose(slope, -n_f / n_m, rtol=1e-6)


# ------------------------------------------------------------------ closed forms


def test_linear_closed_forms():
    ls = SURFACES["linear"]
    assert ls.max_torque_at_force(2.0) == pytest.approx(0.02 * (1 - 2 / 5))
    assert ls.load_ratio(2.0, 0.006) == pytest.approx(0.4 + 0.3)
    r_y, r_x = ls.safety_margins(2.0, 0.006)
    assert r_y == pytest.approx(1 - 0.006 / 0.012) and r_x == pytest.approx(1 - 2.0 / 3.5)
    assert ls.boundary_slope(1.0) == pytest.approx(-0.02 / 5)


def test_elliptic_closed_forms_and_fast_path():
    ls = SURFACES["elliptic"]
    assert ls.max_torque_at_force(3.0) == pytest.approx(0.016)
    assert ls.max_force_at_torque(0.012) == pytest.approx(4.0)
    assert ls.boundary_slope(5.0) == -math.inf and ls.boundary_slope(0.0) == 0.0
    rng = np.random.default_rng(7)
    f = np.concatenate([rng.uniform(0, 7, 2000), ls.boundary(50)[0]])
    t = np.concatenate([rng.uniform(-0.03, 0.03, 2000), ls.boundary(50)[1]])
    fast = ls.safety_margins(f, t)
    generic = LimitSurface._margins(ls, f, np.abs(t))  # the base-class implementation
    np.testing.assert_allclose(fast, generic, rtol=1e-12, atol=1e-12)


def test_virtual_contains_agrees_with_exact_integrals():
    ls = SURFACES["virtual-hertz"]
    c = np.logspace(-3, 3, 101) * ls.contact_radius_m
    f, t = ls.wrench_at_cor(c)  # exact points of the true LS
    assert np.all(ls.contains(0.995 * f, 0.995 * t))
    assert not np.any(ls.contains(1.005 * f, 1.005 * t))


def test_shapes_and_types():
    ls = SURFACES["virtual-uniform"]
    r_y, r_x = ls.safety_margins(1.0, 0.001)
    assert isinstance(r_y, float) and np.ndim(r_y) == 0  # float or np.float64
    r_y, r_x = ls.safety_margins(np.ones((2, 3)), np.array([0.0, 0.001, 0.002]))
    assert r_y.shape == (2, 3) and r_x.shape == (2, 3)
    assert ls.contains(np.array([1.0, 9.0]), 0.0).tolist() == [True, False]
    assert ls.boundary(3)[0].shape == (3,)


# ------------------------------------------------------------------ bad input


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize(
    ("force", "torque", "arg"),
    [
        (math.nan, 0.0, "force_N"),
        (-0.1, 0.0, "force_N"),
        (1.0, math.inf, "torque_Nm"),
        (np.array([1.0, 2.0]), np.array([1.0, 2.0, 3.0]), "force_N and torque_Nm"),
    ],
)
def test_bad_loads(name, force, torque, arg):
    ls = SURFACES[name]
    for method in (ls.safety_margins, ls.contains, ls.load_ratio, ls.ray_hit, ls.boundary_normal):
        with pytest.raises(ValueError, match=arg):
            method(force, torque)


@pytest.mark.parametrize("cls", [LinearLimitSurface, EllipticLimitSurface])
def test_bad_intercepts(cls):
    with pytest.raises(ValueError, match="max_force_N"):
        cls(-1.0, 0.01)
    with pytest.raises(ValueError, match="max_torque_Nm"):
        cls(1.0, math.nan)
    with pytest.raises(ValueError, match="max_force_N"):
        cls([1.0, 2.0], 0.01)
    ls = cls(1.0, 0.01)
    with pytest.raises(ValueError, match="force_N"):
        ls.max_torque_at_force(-1.0)
    with pytest.raises(ValueError, match="force_N must be <="):
        ls.boundary_slope(2.0)
    with pytest.raises(ValueError, match="n must be"):
        ls.boundary(1)
