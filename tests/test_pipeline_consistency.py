"""The consistency check's per-push variance (affordance.pipeline.consistency)."""

import warnings
from types import SimpleNamespace

import numpy as np
import pytest

from affordance.pipeline.consistency import TEST_PUSH_RANDOM_REL, _implied_variance
from affordance.pipeline.report import implied_limits
from affordance.query.shapes import unit_shape

RESULT = SimpleNamespace(model=SimpleNamespace(pressure="uniform"))


@pytest.mark.parametrize("f_over_limit", [0.0, 0.3, 0.7])
def test_the_variance_is_the_shape_spread_plus_the_reading_error(f_over_limit):
    """Half the range of the implied torque over the shapes, as a std, plus 2.1 % of it."""
    f, t, mf = np.array([f_over_limit * 20.0]), np.array([0.08]), np.array([20.0])
    T = [implied_limits(unit_shape(s, pressure="uniform"), f, t, mf, np.ones(1))[1][0]
         for s in ("linear", "elliptic", "virtual")]  # fmt: skip
    var = _implied_variance(RESULT, f, t, mf, np.array([T[0]]))
    want = (0.5 * (max(T) - min(T))) ** 2 + (TEST_PUSH_RANDOM_REL * T[0]) ** 2
    assert var[0] == pytest.approx(want, rel=1e-12)
    assert (f_over_limit == 0.0) == (var[0] == pytest.approx((TEST_PUSH_RANDOM_REL * 0.08) ** 2))


def test_a_push_beyond_the_force_limit_gives_a_finite_variance_and_no_warning():
    """A push at or above f_slip implies no torque limit on any shape (all NaN): spread 0."""
    f, t, mf = np.array([25.0, 10.0]), np.array([0.05, 0.05]), np.array([20.0, 20.0])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        var = _implied_variance(RESULT, f, t, mf, np.array([np.nan, 0.1]))
    assert var[0] == 0.0 and np.isfinite(var[1]) and var[1] > 0
