"""Limit surfaces fitted to slip points ([Bogaard] Sec. III-D, App. A) and the error record."""

from __future__ import annotations

import math

import numpy as np
import pytest

from affordance.limit_surface import (
    EllipticLimitSurface,
    FitErrors,
    FittedEllipticLimitSurface,
    FittedLimitSurface,
    QuadraticSurface,
    fit_ellipse,
    fit_ellipses_by_normal_force,
    fit_errors,
    fit_quadratic_surface,
)


def _ellipse_points(rng, a, b, n, noise):
    th = rng.uniform(0.05, math.pi / 2 - 0.05, n)
    f = a * np.cos(th) * (1 + noise * rng.standard_normal(n))
    t = b * np.sin(th) * (1 + noise * rng.standard_normal(n))
    return f, t


@pytest.mark.parametrize(("a", "b"), [(5.0, 0.02), (1.2, 0.004), (30.0, 0.5)])
def test_fit_ellipse_exact_points(a, b):
    th = np.linspace(0.0, math.pi / 2, 7)
    ls = fit_ellipse(a * np.cos(th), -b * np.sin(th))  # torque sign does not matter
    assert isinstance(ls, FittedEllipticLimitSurface) and isinstance(ls, EllipticLimitSurface)
    assert ls.max_force_N == pytest.approx(a, rel=1e-10)
    assert ls.max_torque_Nm == pytest.approx(b, rel=1e-10)
    assert ls.n_points == 7 and ls.rms_residual < 1e-12


@pytest.mark.parametrize("noise", [0.005, 0.01, 0.02])
def test_fit_ellipse_noisy_recovers_axes(rng, noise):
    """Relative noise s on both coordinates of N points gives each fitted axis a relative
    standard deviation ~ s sqrt(2 / N) (Monte Carlo over 2000 seeds at s = 1 %, N = 200:
    0.11 %, bias 0.02 %); the tolerance is 5 of those."""
    n = 200
    f, t = _ellipse_points(rng, 5.0, 0.02, n, noise)
    ls = fit_ellipse(f, t)
    tol = 5 * noise * math.sqrt(2 / n)
    assert ls.max_force_N == pytest.approx(5.0, rel=tol)
    assert ls.max_torque_Nm == pytest.approx(0.02, rel=tol)
    assert ls.rms_residual == pytest.approx(2 * noise, rel=0.5)  # ~ 2 s per point


def test_fit_ellipse_weights(rng):
    f, t = _ellipse_points(rng, 5.0, 0.02, 50, 0.0)
    bad_f, bad_t = np.append(f, 9.0), np.append(t, 0.03)  # one gross outlier
    w = np.append(np.ones(50), 0.0)
    ls = fit_ellipse(bad_f, bad_t, weights=w)
    assert ls.max_force_N == pytest.approx(5.0, rel=1e-10)
    assert fit_ellipse(bad_f, bad_t).max_force_N > 5.05  # unweighted, the outlier pulls


def test_fit_ellipse_degenerate_and_bad_input():
    with pytest.raises(ValueError, match="do not bound an ellipse"):
        fit_ellipse([1.0, 2.0, 3.0], [0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="at least 2"):
        fit_ellipse([1.0], [0.01])
    with pytest.raises(ValueError, match="force_N"):
        fit_ellipse([1.0, math.nan], [0.01, 0.02])
    with pytest.raises(ValueError, match="torque_Nm"):
        fit_ellipse([1.0, 2.0], [0.01, math.inf])
    with pytest.raises(ValueError, match="same length"):
        fit_ellipse([1.0, 2.0], [0.01, 0.02, 0.03])
    with pytest.raises(ValueError, match="weights"):
        fit_ellipse([1.0, 2.0], [0.01, 0.02], weights=[1.0, -1.0])


def test_fit_ellipses_by_normal_force(rng):
    """Three grip levels (jittered like [Bogaard]'s slider friction), axes proportional to F_z."""
    levels = np.array([2.0, 5.0, 9.0])
    f, t, fz = [], [], []
    for level in levels:
        fi, ti = _ellipse_points(rng, 0.6 * level, 0.002 * level, 40, 0.0)
        f.append(fi)
        t.append(ti)
        fz.append(level + rng.uniform(-0.3, 0.3, 40))
    f, t, fz = map(np.concatenate, (f, t, fz))
    fits = fit_ellipses_by_normal_force(f, t, fz, bins=[1.0, 3.5, 7.0, 10.0])
    assert len(fits) == 3
    for ls, level in zip(fits, levels, strict=True):
        assert ls.normal_force_N == pytest.approx(level, abs=0.1)
        assert ls.max_force_N == pytest.approx(0.6 * level, rel=1e-9)
        assert ls.max_torque_Nm == pytest.approx(0.002 * level, rel=1e-9)
        assert ls.n_points == 40
    # an int number of equal-width bins; empty middle bins are skipped
    fits8 = fit_ellipses_by_normal_force(f, t, fz, bins=8)
    assert [round(x.normal_force_N) for x in fits8] == [2, 5, 9]
    with pytest.raises(ValueError, match="bins"):
        fit_ellipses_by_normal_force(f, t, fz, bins=[3.0, 1.0])
    with pytest.raises(ValueError, match="normal_force_N"):
        fit_ellipses_by_normal_force(f, t, -fz)


def test_quadratic_surface_recovers_coefficients(rng):
    c = np.array([0.004, -0.0001, 0.0002])  # [Bogaard] Eq. 6 scale; z > 0 on the domain
    x = rng.uniform(0, 6, 200)
    y = rng.uniform(2, 9, 200)
    z = c[0] + c[1] * x**2 + c[2] * y**2
    q = fit_quadratic_surface(x, y, -z)  # torque sign does not matter
    np.testing.assert_allclose(q.coef_, c, rtol=1e-9)
    assert q.n_points_ == 200 and q.rms_residual_ < 1e-12
    assert q.predict(2.0, 3.0) == pytest.approx(c[0] + 4 * c[1] + 9 * c[2])
    sigma = 1e-4
    noisy = QuadraticSurface().fit(x, y, z + sigma * rng.standard_normal(200))
    design = np.column_stack([np.ones_like(x), x**2, y**2])
    std = sigma * np.sqrt(np.diag(np.linalg.inv(design.T @ design)))  # least-squares covariance
    assert np.all(np.abs(noisy.coef_ - c) < 5 * std)


def test_quadratic_slice_is_a_limit_surface():
    q = QuadraticSurface().fit(
        [0.0, 1.0, 2.0, 0.0], [2.0, 2.0, 4.0, 4.0], [0.012, 0.011, 0.014, 0.018]
    )
    ls = q.limit_surface(3.0)
    assert isinstance(ls, FittedLimitSurface)
    c0, c1, c2 = q.coef_
    assert ls.max_torque_Nm == pytest.approx(c0 + c2 * 9)
    assert ls.max_force_N == pytest.approx(math.sqrt(-(c0 + c2 * 9) / c1))
    f, t = ls.boundary(20)
    np.testing.assert_allclose(t, np.maximum(c0 + c1 * f**2 + c2 * 9, 0), atol=1e-15)
    np.testing.assert_allclose(q.predict(f[1:-1], 3.0), t[1:-1], rtol=1e-12)


def test_quadratic_bad_input():
    with pytest.raises(ValueError, match="not fitted"):
        QuadraticSurface().predict(1.0, 2.0)
    with pytest.raises(ValueError, match="at least 3"):
        QuadraticSurface().fit([1.0, 1.0, 1.0], [2.0, 2.0, 2.0], [0.1, 0.1, 0.1])
    with pytest.raises(ValueError, match="normal_force_N"):
        QuadraticSurface().fit([1.0, 2.0], [2.0, math.nan], [0.1, 0.1])
    with pytest.raises(ValueError, match="c1 must be < 0"):
        FittedLimitSurface((0.01, 0.001, 0.0), 2.0)
    with pytest.raises(ValueError, match="normal_force_N"):
        FittedLimitSurface((-0.01, -0.001, 0.0001), 2.0)
    with pytest.raises(ValueError, match="coef"):
        FittedLimitSurface((0.01, -0.001), 2.0)


def test_fit_errors_hand_computed():
    # errors e (dyadic, so every sum is exact): sum |e| = 6, sum e^2 = 7.875, |e| / 2 sorted
    # [0, 0, 0, 0, .125, .125, .25, .25, .5, .75, 1]: the 90th percentile is the 10th value
    e = [0.0, 0.5, -0.5, 1.0, 0.0, 0.0, 0.25, -0.25, 0.0, 1.5, -2.0]
    measured = np.full(11, -2.0)  # signed values: relative errors use |measured|
    got = fit_errors(measured, measured + np.array(e))
    assert got == FitErrors(
        n=11,
        mae=6.0 / 11,
        rmse=math.sqrt(7.875 / 11),
        mean_abs_relative_error=3.0 / 11,
        p90_relative_error=0.75,
    )
    assert got.to_dict()["p90_relative_error"] == 0.75
    df = got.to_pandas()
    assert list(df.columns) == ["n", "mae", "rmse", "mean_abs_relative_error", "p90_relative_error"]
    with pytest.raises(ValueError, match="measured must be nonzero"):
        fit_errors([0.0, 1.0], [0.1, 1.0])
    with pytest.raises(ValueError, match="equal in length"):
        fit_errors([1.0, 2.0], [1.0])
    with pytest.raises(ValueError, match="predicted"):
        fit_errors([1.0, 2.0], [1.0, math.nan])


def test_fit_errors_on_a_fitted_surface(rng):
    """The [Bogaard] App. A pipeline: fit Eq. 6, then report its errors on the slip torques."""
    x = rng.uniform(0, 6, 62)
    y = rng.uniform(2, 9, 62)
    z = 0.004 - 0.0002 * x**2 + 0.0002 * y**2
    noisy = z * (1 + 0.1 * rng.standard_normal(62))
    q = fit_quadratic_surface(x, y, noisy)
    e = fit_errors(noisy, q.predict(x, y))
    assert e.rmse == pytest.approx(q.rms_residual_, rel=1e-12)
    assert 0.03 < e.mean_abs_relative_error < 0.2  # 10 % noise: mean |N(0, 1)| ~ 0.08
