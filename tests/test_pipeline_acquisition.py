"""Batched acquisition of grasp poses (affordance.pipeline.acquisition)."""

from __future__ import annotations

import numpy as np
import pytest

from affordance.gp import SlipBoundGP
from affordance.pipeline.acquisition import BandState, band_state, next_batch, uncertain_poses


def _gp(x, y, noise=0.05):
    return SlipBoundGP.from_hyperparameters(
        np.asarray(x, float).reshape(-1, 1), np.asarray(y, float), sigma_f=5.0,
        length_scale=0.02, sigma_n=noise, backend="sklearn",
    )  # fmt: skip


def test_rank_one_update_is_the_posterior_with_one_more_point():
    """Observing at a candidate reduces the band exactly as refitting with that point."""
    x_train = np.array([-0.05, 0.0, 0.06])
    gp = _gp(x_train, [20.0, 21.0, 19.0])
    cand = np.linspace(-0.06, 0.08, 57)
    state = band_state("sliding", {"sliding": gp}, cand)
    j = 40
    state.observe(j)
    gp2 = _gp(np.append(x_train, cand[j]), [20.0, 21.0, 19.0, 0.0])  # y does not matter
    _, cov2 = gp2.predict(cand.reshape(-1, 1), return_cov=True, kind="latent")
    np.testing.assert_allclose(state.covs[0] * state.level**2, cov2, atol=1e-9)


def test_batch_spreads_over_the_widest_bands_and_stops_at_the_target():
    gp = _gp([-0.05, 0.05], [20.0, 20.0])
    cand = np.linspace(-0.06, 0.06, 121)
    state = band_state("sliding", {"sliding": gp}, cand)
    first = float(np.max(state.band()))
    picks = next_batch([state], 3, target_band=1e-4)
    assert len(picks) == 3 and picks[0].band_before == pytest.approx(first)
    xs = sorted(p.pose_x_m for p in picks)
    assert np.min(np.diff(xs)) > 0.01  # the rank-one update pushes the next pick away
    assert next_batch([state], 3, target_band=10.0) == []  # everything below the target
    assert state.band().max() == pytest.approx(first)  # next_batch works on copies


def test_coupled_procedure_follows_the_other_band():
    """sliding's acquisition also sees pushing's band (the same friction map)."""
    cand = np.linspace(-0.06, 0.06, 121)
    flat = _gp(np.linspace(-0.06, 0.06, 13), np.full(13, 20.0))
    sparse = SlipBoundGP.from_hyperparameters(
        np.array([[-0.06], [0.06]]), np.array([0.15, 0.15]), sigma_f=0.05,
        length_scale=0.02, sigma_n=1e-4, backend="sklearn",
    )  # fmt: skip
    alone = band_state("sliding", {"sliding": flat}, cand)
    both = band_state("sliding", {"sliding": flat, "pushing": sparse}, cand)
    assert len(both.covs) == 2
    assert both.band().max() > 10 * alone.band().max()
    (pick,) = next_batch([both], 1, target_band=0.01)
    assert pick.procedure == "sliding" and abs(pick.pose_x_m) < 0.01


def test_uncertain_poses_keep_their_distance():
    x = np.linspace(0.0, 0.1, 101)
    band = np.exp(-((x - 0.05) ** 2) / 0.001)
    out = uncertain_poses(x, band, 3, avoid_x=[0.05], min_gap_m=0.01)
    assert len(out) == 3
    assert all(abs(a - 0.05) >= 0.01 - 1e-12 for a in out)
    assert min(abs(a - b) for i, a in enumerate(out) for b in out[i + 1 :]) >= 0.01 - 1e-12


def test_bad_arguments():
    s = BandState("sliding", np.zeros(2), [np.eye(2)], [1e-4], 1.0)
    with pytest.raises(ValueError, match="target_band"):
        next_batch([s], 2, 0.0)


def test_gaps_go_first_and_close_with_the_fewest_equally_spaced_poses():
    """A 60 mm gap under a 25 mm limit needs two poses (20 mm apart), before any edge."""
    from affordance.pipeline.acquisition import Jump

    cand = np.linspace(0.0, 0.1, 101)
    state = band_state("sliding", {"sliding": _gp([0.0, 0.06, 0.1], [20.0, 20.0, 10.0])}, cand)
    edge = Jump("sliding", 0.06, 0.1, 0.5)
    picks = next_batch([state], 3, 0.01, edges={"sliding": [edge]}, gaps={"sliding": [(0.0, 0.06)]},
                       gap_limit_m=0.025)  # fmt: skip
    assert [round(p.pose_x_m, 9) for p in picks] == [0.02, 0.04, 0.08]
    assert [round(p.band_before, 9) for p in picks[:2]] == [2.4, 1.6]  # width over the limit
    none = next_batch([state], 2, 0.01, gaps={"sliding": [(0.0, 0.02)]}, gap_limit_m=0.025)
    assert none[0].band_before == pytest.approx(state.band().max())  # a band pick: no gap


def test_the_systematic_floor_does_not_steer_the_acquisition():
    """No episode narrows the floor: the bands the picks compare leave it out."""
    cand = np.linspace(-0.06, 0.06, 61)
    x, y = np.linspace(-0.06, 0.06, 5), np.full(5, 20.0)
    plain = band_state("sliding", {"sliding": _gp(x, y)}, cand)
    floored = SlipBoundGP.from_hyperparameters(
        x.reshape(-1, 1), y, sigma_f=5.0, length_scale=0.02, sigma_n=0.05, backend="sklearn",
        systematic_rel=0.01,
    )  # fmt: skip
    with_floor = band_state("sliding", {"sliding": floored}, cand)
    np.testing.assert_allclose(with_floor.band(), plain.band(), rtol=1e-9, atol=1e-12)
    assert floored.predict(cand[:1, None], return_std=True)[1][0] > 0.19  # the band keeps it
