"""Training procedures as single episodes in the dual-arm station ([Vina] Sec. V-A/B).

Closed forms: sliding on the uniform box peaks at ``2 mu_s f_n`` ([Vina] Eq. 2); the F/T
extraction must agree with the simulator's ground-truth slip-onset load (contact results);
on the label box f_slip follows the object's ground truth along ^O x_H.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

pytest.importorskip("pydrake")

from affordance.campaign.design import EpisodeSpec
from affordance.dataset.tables import signal_table
from affordance.procedures import EpisodeOptions, graspable_object_ref, run_episode, validate_spec

pytestmark = pytest.mark.drake


def _spec(procedure="sliding", obj="box", x=0.0, f=10.0, seed=3, **kw) -> EpisodeSpec:
    return EpisodeSpec(
        episode_id=f"{procedure}-000",
        procedure=procedure,
        object=obj,
        pose_x_m=x,
        pose_y_m=kw.get("y", 0.0),
        pose_angle_rad=kw.get("angle", 0.0),
        grip_force_N=f,
        seed=seed,
    )


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"procedure": "slide"}, "procedure must be one of"),
        ({"obj": "teapot"}, "unknown object 'teapot'"),
        ({"x": 0.2}, "pose_x_m must be within"),
        ({"f": -1.0}, "grip_force_N must be in"),
        ({"f": 45.0}, "grip_force_N must be in"),
        ({"f": math.nan}, "grip_force_N must be a finite number"),
        ({"seed": -2}, "seed must be a non-negative integer"),
    ],
)
def test_invalid_spec_raises_naming_the_field(kwargs, match) -> None:
    with pytest.raises(ValueError, match=match):
        run_episode(_spec(**kwargs))


def test_object_aliases_match_the_campaign_default() -> None:
    from affordance.campaign import default_campaign, paper_campaign
    from affordance.campaign.config import CampaignConfig

    assert CampaignConfig().object == default_campaign().object == paper_campaign().object
    assert graspable_object_ref("box") == "uniform_box"
    assert validate_spec(_spec(obj="label_box")) == "label_box"


def test_pose_off_the_face_is_rejected_before_simulating() -> None:
    with pytest.raises(ValueError, match="pose_y_m"):
        run_episode(_spec(y=0.05))


@pytest.fixture(scope="module")
def slide_box():
    return run_episode(_spec("sliding", x=0.0, f=10.0, seed=11))


def test_sliding_on_the_uniform_box_peaks_at_two_mu_s_f_n(slide_box) -> None:
    r = slide_box.record
    assert r.status == "completed", r.failure_reason
    expected = 2 * 0.8 * 10.0  # 2 mu_s f_n, [Vina] Eq. 2 (uniform_box: mu_s = 0.8)
    assert r.gt_extra["gt_expected_f_slip_N"] == pytest.approx(expected, rel=1e-9)
    assert r.f_slip_N == pytest.approx(expected, rel=0.02)  # from the F/T signal alone
    assert r.gt_f_slip_N == pytest.approx(expected, rel=0.02)  # simulator contact results
    assert r.f_slip_N == pytest.approx(r.gt_f_slip_N, rel=0.02)
    assert r.onset_time_s == pytest.approx(r.gt_extra["gt_onset_time_s"], abs=0.03)


def test_episode_signals_follow_the_dataset_schema(slide_box) -> None:
    s = slide_box.signals
    table = signal_table(s)  # raises on a schema violation
    assert table.num_rows == len(s)
    assert np.allclose(np.diff(s["t"]), 1 / 650.0, rtol=0, atol=1e-9)
    for col in ("q_left_j1", "v_right_j7", "gripper_left_width_m", "gt_f_t_N"):
        assert col in s.columns
    # the tared left wrist reads ~0 (noise) in the tare window, hand empty and at rest
    o = EpisodeOptions()
    before = s[(s.t >= o.tare_start_s) & (s.t < o.tare_end_s)]
    assert np.abs(before[["left_fx", "left_fy", "left_fz"]].to_numpy()).max() < 0.2
    f_t = np.hypot(s.left_fy, s.left_fz)
    assert f_t.max() == pytest.approx(slide_box.record.f_slip_N, rel=0.03)
    # the simulation stopped soon after the slip instead of running the whole motion
    assert s.t.iloc[-1] < slide_box.record.onset_time_s + 0.2
    out = json.loads(json.dumps(slide_box.to_dict(), allow_nan=True))
    assert out["status"] == "completed" and out["real_time_factor"] > 0


@pytest.mark.parametrize("procedure", ["pushing", "rotating"])
def test_torsion_procedures_match_ground_truth_and_pad_theory(procedure) -> None:
    # noiseless sensor: the extraction itself against the simulator's contact results (with
    # Mini45 noise the torque about x_H scatters by ~5 %, see benchmarks/bench_episode.py)
    out = run_episode(_spec(procedure, x=0.05, f=10.0, seed=5), options=EpisodeOptions(noise=False))
    r = out.record
    assert r.status == "completed", r.failure_reason
    # the pad theory: two finite-depth sphere pads (delta / R = 0.19 at 10 N), 2.6 % below
    # the small-depth 2 (8/15) mu_s a f_n = 0.05097 N m
    theory = r.gt_extra["gt_expected_tau_slip_Nm"]
    assert theory == pytest.approx(0.049663, rel=1e-4)
    assert r.tau_slip_Nm == pytest.approx(r.gt_tau_slip_Nm, rel=0.02)
    assert r.tau_slip_Nm == pytest.approx(theory, rel=0.02)
    # the tetrahedral pad mesh (resolution hint 5 mm) holds ~2 % less than the smooth sphere
    assert r.gt_tau_slip_Nm == pytest.approx(theory, rel=0.03)


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1])
def test_test_push_records_the_wrench_at_slip_onset(seed) -> None:
    options = EpisodeOptions(test_push_force_share=0.0)  # torque pushes: a combined load
    out = run_episode(_spec("test_push", x=0.0, f=10.0, seed=seed), options=options)
    r = out.record
    assert r.status == "completed", r.failure_reason
    # single noisy episodes scatter by up to ~7 % (benchmarks/bench_episode.py --accuracy)
    assert r.f_t_star_N == pytest.approx(r.gt_extra["gt_f_t_star_N"], rel=0.08)
    assert r.tau_n_star_Nm == pytest.approx(r.gt_extra["gt_tau_n_star_Nm"], rel=0.08)
    # a combined load below both pure limits (the limit surface's inside, [Vina] Fig. 4)
    assert abs(r.gt_extra["gt_f_t_star_N"]) < r.gt_f_slip_N
    assert abs(r.gt_extra["gt_tau_n_star_Nm"]) < r.gt_tau_slip_Nm


def test_a_handover_slip_under_the_weight_is_a_test_push_observation() -> None:
    """0.3 kg at -0.068 m: m g x = 0.20 N m > the 25 N grasp's 0.15 N m; the hand-over
    slips.  That slip is a combined-load event (the weight's wrench), not a failure."""
    out = run_episode(_spec("test_push", x=-0.068, f=25.0))
    r = out.record
    assert r.status == "completed", r.failure_reason
    assert r.gt_extra["gt_handover_slip"] == 1.0
    # the event's torque is the grasp's torsional limit under the weight's force
    assert abs(r.tau_n_star_Nm) == pytest.approx(abs(r.gt_extra["gt_tau_n_star_Nm"]), rel=0.1)
    assert abs(r.tau_n_star_Nm) < 1.1 * r.gt_tau_slip_Nm


def test_an_unmeasurable_handover_slip_fails_cleanly() -> None:
    # 0.3 kg at 0.1 m: m g x = 0.29 N m >> the 10 N grasp's 0.05 N m: the object turns at
    # once, with no ramp the wrist's torque noise (6.5 mN m) resolves
    out = run_episode(_spec("test_push", x=0.1, f=10.0))
    assert out.record.status == "failed"
    assert "own weight" in out.record.failure_reason
    assert "shows no slip event" in out.record.failure_reason


def test_same_spec_gives_bit_identical_record_and_signals() -> None:
    options = EpisodeOptions()
    a = run_episode(_spec("rotating", x=0.02, seed=9), options=options)
    b = run_episode(_spec("rotating", x=0.02, seed=9), options=options)
    assert a.record == b.record
    assert a.signals.equals(b.signals)
    c = run_episode(_spec("rotating", x=0.02, seed=10), options=options)
    assert not np.array_equal(a.signals.left_fx.to_numpy(), c.signals.left_fx.to_numpy())


@pytest.mark.slow
def test_sliding_on_the_label_box_follows_its_ground_truth() -> None:
    from affordance.station import get_object

    spec = get_object("label_box")
    values = {}
    for x in (-0.06, 0.03, 0.1):  # core, the glossy label, core again ([Vina] Fig. 10)
        r = run_episode(_spec("sliding", obj="label", x=x, f=10.0, seed=2)).record
        assert r.status == "completed", r.failure_reason
        truth = spec.ground_truth_f_slip_N(x, 10.0)
        assert r.f_slip_N == pytest.approx(truth, rel=0.03), x
        values[x] = r.f_slip_N
    assert values[0.03] < 0.5 * values[-0.06]  # the label is slippery


def test_sliding_on_the_band_flank_records_the_grasp_pose_at_slip_onset() -> None:
    """On the varnish band's flank (~1 N/mm at 25 N) the grasp creeps ~0.4 mm along x_O
    before it slips.  The kinematic onset pose (both arms' encoders) follows the object's
    true pose within 0.1 mm, where the commanded pose is > 0.3 mm off, and the F/T peak
    matches the simulator's onset load within 0.3 % (the creep bends the ramp into the
    peak; a line over the whole ramp overshot it by 0.6 %)."""
    r = run_episode(_spec("sliding", obj="label", x=0.0185, f=25.0, seed=3)).record
    assert r.status == "completed", r.failure_reason
    truth = r.gt_extra["gt_onset_pose_x_m"]
    assert abs(truth - r.pose_x_m) > 3e-4
    assert r.pose_extra["pose_onset_x_m"] == pytest.approx(truth, abs=1e-4)
    assert r.f_slip_N == pytest.approx(r.gt_f_slip_N, rel=3e-3)


def test_cli_episode_json_and_errors(tmp_path) -> None:
    from typer.testing import CliRunner

    from affordance.cli import app

    runner = CliRunner()
    bad = runner.invoke(app, ["episode", "--procedure", "slide", "--pose", "0.5", "--json"])
    assert bad.exit_code == 2 and "pose_x_m" in bad.output
    assert runner.invoke(app, ["episode", "--procedure", "twist"]).exit_code == 2
    res = runner.invoke(
        app, ["episode", "--procedure", "slide", "--object", "box", "--pose", "0.0",
              "--grip-force", "10", "--seed", "4", "--json"],
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    d = json.loads(res.output)
    assert d["status"] == "completed" and d["expected_f_slip_N"] == pytest.approx(16.0)
    assert d["f_slip_N"] == pytest.approx(d["ground_truth_f_slip_N"], rel=0.02)
    assert d["real_time_factor"] > 0


@pytest.mark.slow
def test_cli_episode_writes_an_offline_replay(tmp_path) -> None:
    from typer.testing import CliRunner

    from affordance.cli import app

    path = tmp_path / "replay.html"
    res = CliRunner().invoke(
        app, ["episode", "--procedure", "rotating", "--pose", "0.02", "--html", str(path)]
    )
    assert res.exit_code == 0, res.output
    text = path.read_text()
    assert "<html" in text[:2000].lower() and len(text) > 100_000


def test_test_push_where_the_weight_nearly_slips_the_grasp_records_the_onset() -> None:
    """Label box, 17.5 N, ^O x_H = 5.3 cm, a torque push: the weight alone loads the torsion
    to ~90 % of its limit, so the grasp slips soon after the push starts (then the object
    turns and f_t breaks much later).  The event is the wrench at the torsional slip's
    onset, from F/T only (the hand-over is part of the load history)."""
    out = run_episode(
        _spec("test_push", obj="label_box", x=0.05277, f=17.5, seed=88768735826167287),
        options=EpisodeOptions(test_push_force_share=0.0),
    )
    r = out.record
    assert r.status == "completed", r.failure_reason
    gt = r.gt_extra
    assert gt["gt_push_force_dominated"] == 0.0
    assert 0.8 < 0.981 * 0.05277 / r.gt_tau_slip_Nm < 1.0  # the weight's share of the limit
    assert r.onset_time_s == pytest.approx(gt["gt_onset_time_s"], abs=2 / 650)
    assert r.f_t_star_N == pytest.approx(gt["gt_f_t_star_N"], rel=0.03)
    assert r.tau_n_star_Nm == pytest.approx(gt["gt_tau_n_star_Nm"], rel=0.03)
    # the later break of f_t (the object turning in the hand) is far above the onset's
    assert out.signals["gt_f_t_N"].max() > 3.0 * r.f_t_star_N


def test_force_push_loads_the_grasp_to_its_translational_limit() -> None:
    """A force push (line of action through the grasp, balancing the weight's torque at the
    plain face's slip force) on the plain face: f_t* reaches f_slip, the torque stays a
    minor share of its limit, and the F/T event matches the simulator's onset."""
    out = run_episode(
        _spec("test_push", obj="label_box", x=0.1, f=25.0, seed=0),
        options=EpisodeOptions(test_push_force_share=1.0),
    )
    r = out.record
    assert r.status == "completed", r.failure_reason
    gt = r.gt_extra
    assert gt["gt_push_force_dominated"] == 1.0
    assert r.f_t_star_N == pytest.approx(gt["gt_f_t_star_N"], rel=0.01)
    assert r.f_t_star_N == pytest.approx(r.gt_f_slip_N, rel=0.02)
    assert abs(gt["gt_tau_n_star_Nm"]) < 0.2 * r.gt_tau_slip_Nm
    assert abs(r.tau_n_star_Nm) < 0.2 * r.gt_tau_slip_Nm


@pytest.mark.parametrize("x", [-0.045, 0.0, 0.035, 0.12])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_force_push_line_of_action_balances_the_weight(x, seed) -> None:
    from affordance.procedures.test_push import _moment_y, force_push_point
    from affordance.station import get_object

    spec = get_object("label_box")
    L, h = spec.length_m, spec.size_m[2]
    g = np.array([x, 0.0, 0.02])
    weight = _moment_y(-g, np.array([0.0, 0.0, -spec.mass_kg * 9.81]))  # centre of mass at O
    p, d = force_push_point(spec, g, weight, 40.0, np.random.default_rng(seed))
    # the push's torque about the grasp axis cancels the weight's at 40 N (closed form)
    F = 40.0 * d
    torque = (p[2] - g[2]) * F[0] - (p[0] - g[0]) * F[2]
    assert torque + weight == pytest.approx(0.0, abs=1e-12)
    assert np.linalg.norm(d) == pytest.approx(1.0) and abs(d[0]) >= math.cos(math.radians(30))
    on_end = abs(abs(p[0]) - L / 2) < 1e-9
    on_face = abs(abs(p[2]) - h / 2) < 1e-9
    assert on_end or (on_face and abs(p[0] - x) >= 0.04)  # on the surface, clear of the hand
    inward = -np.sign(p[0]) * d[0] if on_end else -np.sign(p[2]) * d[2]
    assert inward > 0  # it pushes into the object
    assert np.sign(d[0]) == (1.0 if x >= 0 else -1.0)  # from the far end towards the hand


@pytest.mark.slow
def test_sliding_on_rubber_stops_at_the_ceiling_and_is_censored() -> None:
    """mu 1.3 at 25 N: f_slip = 65 N, beyond the 60 N ceiling; the grasp holds, the record
    says f_slip > the largest load the wrist measured."""
    spec = EpisodeSpec("sliding-000", "sliding", "rubber_tape_box", 0.03, 0.0, 0.0, 25.0, 7)
    r = run_episode(spec).record
    assert r.status == "censored", r.failure_reason
    assert 59.5 < r.f_slip_N < 61.5 < r.gt_extra["gt_expected_f_slip_N"]
    assert "load ceiling" in r.failure_reason
