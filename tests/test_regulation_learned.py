"""The controllers' grip model from a learned affordance model (issue 7, item: learned bounds
in the loop): against the model's own query (second implementation), and its errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from affordance.gp import SlipBoundGP
from affordance.query import AffordanceModel
from affordance.regulation.learned import LearnedGripModel, load_learned_grip_model

G0 = 25.0


@pytest.fixture(scope="module")
def gps():
    """GPs of a box like uniform_box: f_slip = 2 mu G0 (mu 0.8), tau_slip ~ 0.16 N m."""
    rng = np.random.default_rng(3)
    x = np.linspace(-0.04, 0.12, 14)[:, None]
    xt = np.linspace(-0.04, 0.12, 10)[:, None]
    f = 40.0 + 5.0 * x[:, 0] + 0.2 * rng.standard_normal(14)
    t = 0.16 + 0.1 * xt[:, 0] + 0.002 * rng.standard_normal(10)
    kw = dict(backend="sklearn", mean="constant", n_restarts=1, random_state=0)
    return SlipBoundGP(**kw).fit(x, f), SlipBoundGP(**kw).fit(xt, t)


@pytest.mark.parametrize("surface", ["linear", "elliptic", "fitted"])
def test_learned_grip_model_is_the_affordance_query(gps, surface) -> None:
    model = AffordanceModel(*gps, training_grip_force_N=G0, surface=surface, fitted_exponent=1.5)
    lg = LearnedGripModel(model, 0.03)
    assert lg.extrapolating == model.query_one(0.03, [0.0] * 6)["extrapolating"]
    for grip in (3.0, 12.0, 30.0):
        for f_t, tau in ((0.0, 0.0), (2.9, 0.0), (0.0, 0.08), (2.9, 0.087), (20.0, 0.2)):
            q = model.query_one(0.03, [0.0, f_t, 0.0, -tau, 0.0, 0.0], grip)
            assert lg.r_y(grip, f_t, -tau) == pytest.approx(q["R_y"], abs=1e-9)
            assert lg.min_grip_force(f_t, tau) == pytest.approx(q["min_grip_force_N"], rel=1e-9)
            assert lg.max_friction_torque(grip, f_t, tau) == pytest.approx(
                q["max_rotation_torque_Nm"], rel=1e-9
            )
            assert lg.max_force_N(grip) == pytest.approx(q["f_slip_lower_N"], rel=1e-12)
    # a load on the surface at its own minimum grip: R_y = 0 there
    g = lg.min_grip_force(2.9, 0.087)
    assert lg.r_y(g, 2.9, 0.087) == pytest.approx(0.0, abs=1e-6)
    assert lg.virtual_mu == pytest.approx(lg.max_force_N(1.0))
    assert math.isnan(lg.r_y(math.nan, 1.0, 0.01))  # the controllers then hold and flag
    assert math.isnan(lg.max_friction_torque(math.nan, 1.0, 0.01))
    assert lg.max_friction_torque(0.0, 1.0, 0.01) == 0.0  # no grip, no friction


def test_learned_grip_model_errors(gps, tmp_path) -> None:
    virtual = AffordanceModel(*gps, training_grip_force_N=G0, surface="virtual")
    with pytest.raises(ValueError, match="surface 'virtual'"):
        LearnedGripModel(virtual, 0.03)
    model = AffordanceModel(*gps, training_grip_force_N=G0, surface="elliptic", k_sigma=1e4)
    with pytest.raises(ValueError, match="not positive"):  # a bound of mean - 1e4 std
        LearnedGripModel(model, 0.03)
    with pytest.raises(ValueError, match="no affordance model file"):
        load_learned_grip_model(tmp_path / "missing.json", 0.03)
    path = tmp_path / "model.json"
    AffordanceModel(*gps, training_grip_force_N=G0, surface="elliptic").save(path)
    lg = load_learned_grip_model(path, 0.03)
    assert lg.min_grip_force(2.9, 0.0) == pytest.approx(2.9 / lg.force_per_N, rel=1e-9)
