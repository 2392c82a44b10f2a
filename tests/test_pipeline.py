"""The main job: fit on a campaign dataset, calibration numbers, ``affordance fit`` / ``run``.

The dataset fixture is a real campaign run by :func:`affordance.campaign.run_campaign` with
the dry-run episode function (the label box's ground truth as 650 Hz F/T signals with sensor
noise, slip values extracted by the detector): its truth is known, so the GP band, the
coverage definitions and the consistency flag can be checked against it.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from affordance.campaign import paper_campaign, run_campaign
from affordance.campaign.synthetic import synthetic_episode
from affordance.cli import app
from affordance.dataset import load
from affordance.pipeline import report
from affordance.pipeline.fit import FitConfig, FitError, fit_dataset, fit_events
from affordance.pipeline.run import TIMING_KEYS, refit_report
from affordance.query import AffordanceModel
from affordance.query.shapes import unit_shape

runner = CliRunner()


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    out = tmp_path_factory.mktemp("campaign") / "dataset"
    run_campaign(paper_campaign(), out, workers=1, progress=False, episode_fn=synthetic_episode)
    return out


@pytest.fixture(scope="module")
def fitted(dataset):
    """[Vina]'s fit of [Vina]'s design (the reference the paper's figures come from)."""
    return fit_dataset(dataset, FitConfig.paper(backend="sklearn"))


@pytest.fixture(scope="module")
def events(dataset):
    return load(dataset).to_pandas()


def test_fit_recovers_the_ground_truth_within_the_band(fitted, events):
    spec = report.object_spec_for(events)
    assert spec is not None and spec.name == "label_box"
    gt = report.ground_truth_coverage(fitted, spec)
    for key in ("f_slip", "tau_slip"):
        assert gt[key] >= 0.95, (key, gt)
        d = gt["detail"][key]
        # not absurdly wide: the band is a fraction of the signal (label box: 6 .. 16 N)
        assert d["relative_band_width_to_mean"] < 0.5, d
        gt_col = "gt_f_slip_N" if key == "f_slip" else "gt_tau_slip_Nm"
        assert d["rmse_of_mean"] < 0.1 * float(np.mean(events[gt_col]))
        # standardized errors: the observation band is the wider one, and its largest |z|
        # is within k = 2 exactly when the whole grid is inside the band
        assert 0.0 < d["rms_z_observation"] < d["rms_z_latent"]
        assert (d["max_abs_z_observation"] <= 2.0) == (d["observation_band"] == 1.0)
        assert d["sigma_n"] == pytest.approx(
            (fitted.f_slip_gp if key == "f_slip" else fitted.tau_slip_gp).sigma_n_
        )
    assert fitted.n_training == {"sliding": 14, "pushing": 10, "rotating": 10}
    assert fitted.training_grip_force_N == paper_campaign().grip_force_N


def test_sigma_n_floor_keeps_the_search_off_the_noise_free_ridge(dataset):
    """Without the floor the dry run's 10 nearly noise-free pushing torques leave ML-II a
    flat ridge towards sigma_n -> 0 (< 0.01 nats), on which scikit-learn's search stops at
    sigma_n ~ 5e-6 N m: its latent band then misses the truth near every training pose.
    (The ridge is the constant mean's; the zero mean puts the offset into sigma_f and
    stays off it.)"""
    fitted = fit_dataset(dataset, FitConfig.paper(backend="sklearn", mean="constant"))
    events = load(dataset).to_pandas()
    sliding, pushing = (events[events.procedure == p] for p in ("sliding", "pushing"))
    pairs = ((fitted.f_slip_gp, sliding["f_slip_N"]), (fitted.tau_slip_gp, pushing["tau_slip_Nm"]))
    for gp, y in pairs:
        assert gp.sigma_n_ >= 1e-3 * float(np.mean(np.abs(y))) * (1 - 1e-9)
    bare = fit_dataset(
        dataset, FitConfig.paper(backend="sklearn", mean="constant", min_noise_fraction=0.0)
    )
    assert bare.tau_slip_gp.sigma_n_ < 0.1 * fitted.tau_slip_gp.sigma_n_  # on the ridge
    lml = bare.tau_slip_gp.log_marginal_likelihood_
    assert lml == pytest.approx(fitted.tau_slip_gp.log_marginal_likelihood_, abs=0.05)
    spec = report.object_spec_for(events)
    assert report.ground_truth_coverage(bare, spec)["tau_slip"] < 0.9
    with pytest.raises(FitError, match="min_noise_fraction"):
        FitConfig.paper(min_noise_fraction=-0.1)


def test_gpytorch_and_sklearn_fits_agree(dataset, fitted):
    other = fit_dataset(dataset, FitConfig.paper(backend="gpytorch"))
    x = np.linspace(-0.04, 0.11, 7).reshape(-1, 1)
    for a, b in ((fitted.f_slip_gp, other.f_slip_gp), (fitted.tau_slip_gp, other.tau_slip_gp)):
        np.testing.assert_allclose(a.lower_bound(x), b.lower_bound(x), rtol=1e-3)


def test_the_default_fit_agrees_across_backends(dataset):
    """Kernels x warps chosen by cross-validation, measured-noise bounds: the same choice and
    the same bounds from both backends (the adaptive rounds fit with scikit-learn)."""
    a = fit_dataset(dataset, FitConfig(backend="sklearn"))
    b = fit_dataset(dataset, FitConfig(backend="gpytorch"))
    x = np.linspace(-0.04, 0.11, 7).reshape(-1, 1)
    for p in ("sliding", "pushing"):
        ga, gb = a.fits[p].gp, b.fits[p].gp
        assert (ga.kernel, ga.input_warp) == (gb.kernel, gb.input_warp)
        np.testing.assert_allclose(ga.lower_bound(x), gb.lower_bound(x), rtol=1e-3)


def _pushes(x, f, tau) -> pd.DataFrame:
    n, g = len(x), paper_campaign().grip_force_N
    return pd.DataFrame({"procedure": ["test_push"] * n, "status": ["completed"] * n,
                         "pose_x_m": x, "grip_force_N": g, "f_t_star_N": f,
                         "tau_n_star_Nm": tau})  # fmt: skip


@pytest.mark.parametrize("scale, covered", [(1.0, True), (1.02, True), (0.9, False)])
def test_push_coverage_uses_the_lower_bound_surface(fitted, scale, covered):
    """A push at ``scale`` x the lower-bound boundary (linear surface): covered iff >= 1."""
    x = np.array([0.0, 0.05])
    mf, sf, mt, st, _ = fitted.model.slip_limits(x.reshape(-1, 1))
    F_lo, T_lo = mf - 2 * sf, mt - 2 * st
    # half force, half torque: on the linear lower-bound surface when scale = 1; the band is
    # ~1 % of the mean here, so scale 1.02 puts a push at 51 % of the other limit: informative
    # up to 60 %
    pushes = _pushes(x, scale * 0.5 * F_lo, -scale * 0.5 * T_lo)
    cov = report.push_coverage(fitted, pushes, max_other_ratio=0.6)
    assert cov["joint"] == float(covered)
    assert cov["n_informative"] == {"f_slip": 2, "tau_slip": 2}
    # per quantity: the other GP at its mean makes the push's implied limit larger
    F_imp, _ = report.implied_limits(unit_shape("linear"), scale * 0.5 * F_lo, 0.5 * T_lo * scale,
                                     mf, mt)  # fmt: skip
    assert cov["f_slip"] == float(np.mean(F_imp >= F_lo))


def test_torque_dominated_pushes_are_not_scored_against_f_slip(fitted):
    """5 % of the force limit with 90 % of the torque limit (the campaign's test pushes are
    like this): the implied force limit hangs on 1 - tau*/T_mean = 0.1, so a 5 % error of
    T_mean moves it by -30 % / +90 %.  Such a push is counted under ``ill_conditioned``, not scored;
    for tau_slip it is well conditioned and scored."""
    x = np.array([-0.03, 0.02, 0.08])
    mf, _, mt, st, _ = fitted.model.slip_limits(x.reshape(-1, 1))
    f, tau = 0.05 * mf, 0.9 * mt
    cov = report.push_coverage(fitted, _pushes(x, f, -tau))
    assert cov["n_informative"] == {"f_slip": 0, "tau_slip": 3}
    assert cov["f_slip"] is None
    ill = cov["ill_conditioned"]["f_slip"]
    assert ill["n"] == 3 and ill["other_ratio_min"] == pytest.approx(0.9)
    shape = unit_shape("linear")
    F_imp, T_imp = report.implied_limits(shape, f, tau, mf, mt)
    F_hi, _ = report.implied_limits(shape, f, tau, mf, 1.05 * mt)
    F_lo, _ = report.implied_limits(shape, f, tau, mf, 0.95 * mt)
    np.testing.assert_allclose(F_imp, 0.5 * mf)
    assert np.all(F_hi / F_imp < 0.75) and np.all(F_lo / F_imp > 1.8)  # ill conditioned
    assert cov["tau_slip"] == float(np.mean(T_imp >= mt - 2 * st))
    # the same push with the shares swapped is scored against f_slip only
    cov = report.push_coverage(fitted, _pushes(x, 0.9 * mf, -0.05 * mt))
    assert cov["n_informative"] == {"f_slip": 3, "tau_slip": 0} and cov["tau_slip"] is None


def test_auto_mean_keeps_the_constant_only_when_the_likelihood_pays_for_it(events):
    fitted = fit_events(events, FitConfig(backend="sklearn", mean="auto"))
    hp = fitted.hyperparameters()
    for name, gp in (("f_slip", fitted.f_slip_gp), ("tau_slip_pushing", fitted.tau_slip_gp)):
        sel = hp[name]["mean_selection"]
        lml = sel["log_marginal_likelihood"]
        assert sel["threshold_nats"] == pytest.approx(0.5 * math.log(hp[name]["n_train"]))
        gain = lml["constant"] - lml["zero"]
        assert sel["chosen"] == ("constant" if gain > sel["threshold_nats"] else "zero")
        assert gp.mean == sel["chosen"] == hp[name]["mean"]
        assert hp[name]["log_marginal_likelihood"] == pytest.approx(lml[sel["chosen"]])
    # label box: 15 .. 40 N, far from zero; the constant wins by more than its price
    assert hp["f_slip"]["mean_selection"]["chosen"] == "constant"
    # the same shape centred on zero: the constant buys nothing, the paper's zero mean stays
    centred = events.copy()
    rows = centred["procedure"] == "sliding"
    centred.loc[rows, "f_slip_N"] -= centred.loc[rows, "f_slip_N"].mean()
    res = fit_events(centred, FitConfig(backend="sklearn", mean="auto"))
    assert res.hyperparameters()["f_slip"]["mean_selection"]["chosen"] == "zero"
    assert res.f_slip_gp.mean == "zero"
    fixed = fit_events(events, FitConfig(backend="sklearn"))  # the default: [Vina]'s zero
    assert fixed.config.mean == "zero" and fixed.f_slip_gp.mean == "zero"
    assert fixed.mean_selection == {} and "mean_selection" not in fixed.hyperparameters()["f_slip"]
    with pytest.raises(FitError, match="mean must be one of"):
        FitConfig(mean="physics")


@pytest.fixture(scope="module")
def many_pushes(tmp_path_factory):
    """The default campaign with 40 test pushes (enough torque-dominated ones to test)."""
    import dataclasses as dc

    config = paper_campaign()
    designs = tuple(
        dc.replace(d, count=40) if d.procedure == "test_push" else d for d in config.designs
    )
    out = tmp_path_factory.mktemp("pushes") / "dataset"
    config = dc.replace(config, designs=designs)
    run_campaign(config, out, workers=1, progress=False, episode_fn=synthetic_episode)
    events = load(out).to_pandas()
    return fit_events(events, FitConfig(backend="sklearn")), events


def test_consistency_flags_a_biased_procedure(many_pushes):
    """Rotating slip torques 30 % high (as [Vina] Fig. 12): only that GP is flagged."""
    fitted, events = many_pushes
    # the dry run's test pushes slip on the elliptic surface (affordance.campaign.synthetic):
    # project on it.  On the default virtual surface the GPs' 0.5 % band flags the few %
    # by which it differs (z = +12), a true statement about the projection, not the GPs
    base = report.consistency(fitted, events, projection="elliptic")
    assert base["rotating"]["n"] >= 5, base
    assert base["pushing"]["flagged"] is False and base["rotating"]["flagged"] is False
    # on the default virtual surface too: the test allows for the limit surface's own
    # uncertainty (the spread of the implied torque over linear, elliptic and virtual
    # shapes) and for a test push's reading error; without them the GPs' 0.5 % band
    # flagged the few % by which the shapes differ (z = +12, issue 15)
    assert report.consistency(fitted, events)["pushing"]["flagged"] is False
    biased = events.copy()
    rot = biased["procedure"] == "rotating"
    biased.loc[rot, "tau_slip_Nm"] *= 1.3
    res = fit_events(biased, FitConfig(backend="sklearn"))
    c = report.consistency(res, biased, projection="elliptic")
    assert c["pushing"]["flagged"] is False
    assert c["rotating"]["flagged"] is True
    assert c["rotating"]["mean_shift_z"] < 0  # test pushes sit below the rotating GP


def test_summary_has_every_field(fitted, events):
    spec = report.object_spec_for(events)
    s = report.build_summary(fitted, events, spec=spec, seed=0, wall_time_s=1.5)
    for key in ("test_push_coverage", "ground_truth_coverage"):
        assert set(s[key]) == {"f_slip", "tau_slip"}
        assert all(0.0 <= v <= 1.0 for v in s[key].values())
    assert set(s["extraction_error"]) >= {"median", "max"}
    assert 0 <= s["extraction_error"]["median"] <= s["extraction_error"]["max"] < 0.05
    for proc in ("pushing", "rotating"):
        assert set(s["consistency"][proc]) >= {"statistic", "flagged"}
        assert math.isfinite(s["consistency"][proc]["statistic"])
    assert s["episodes"]["completed"] == 44 and s["episodes"]["failed"] == 0
    assert s["simulated_truth"]["f_slip"]["in_band"] >= 0.9
    assert s["wall_time_s"] == 1.5 and s["seed"] == 0
    assert {"affordance", "drake", "numpy", "torch"} <= set(s["versions"])
    json.dumps(s, allow_nan=False)  # strict JSON


def test_fit_errors_name_what_is_missing(events):
    with pytest.raises(FitError, match="no completed sliding episodes"):
        fit_events(events[events["procedure"] != "sliding"])
    with pytest.raises(FitError, match="no completed rotating episodes"):
        fit_events(events[events["procedure"] != "rotating"], FitConfig(tau_procedure="rotating"))
    no_tau = events[~events["procedure"].isin(["pushing", "rotating"])]
    with pytest.raises(FitError, match="no completed pushing or rotating episodes"):
        fit_events(no_tau)
    with pytest.raises(FitError, match="surface must be one of"):
        FitConfig(surface="round")


def test_training_pose_is_the_grasp_pose_at_slip_onset(events):
    """``pose="onset"`` trains on ``pose_onset_x_m`` (the dry run records it equal to
    ``pose_x_m``: no creep); rows without it fall back to ``pose_x_m`` with a warning."""
    from affordance.pipeline.fit import training_sets

    crept = events.copy()
    two_handed = crept["procedure"].isin(["sliding", "pushing", "rotating"])
    assert np.allclose(crept.loc[two_handed, "pose_onset_x_m"], crept.loc[two_handed, "pose_x_m"])
    crept.loc[two_handed, "pose_onset_x_m"] += 4e-4
    onset = training_sets(crept)["sliding"][0][:, 0]
    nominal = training_sets(crept, pose="nominal")["sliding"][0][:, 0]
    np.testing.assert_allclose(onset - nominal, 4e-4, atol=1e-12)
    res = fit_events(crept, FitConfig(backend="sklearn"))
    np.testing.assert_allclose(res.f_slip_gp.X_train_[:, 0], onset)
    assert not any("pose_onset_x_m" in w for w in res.fit_warnings)
    old = events.drop(columns="pose_onset_x_m")
    res = fit_events(old, FitConfig(backend="sklearn"))
    assert any("14 completed sliding episode(s) without pose_onset_x_m" in w
               for w in res.fit_warnings)  # fmt: skip
    with pytest.raises(FitError, match="pose must be one of"):
        FitConfig(pose="commanded")


def test_auto_tau_procedure_falls_back_to_rotating(events):
    res = fit_events(events[events["procedure"] != "pushing"], FitConfig(backend="sklearn"))
    assert res.tau_procedure == "rotating" and res.tau_slip_gp is res.tau_slip_gp_rotating


def test_other_grip_forces_are_moved_by_the_friction_laws(events, fitted):
    """Half the sliding / pushing episodes at twice the grip, with f x 2 and tau x 2^(5/4)
    ([Vina] Eqs. 2-3): the fit at the median grip (the campaign's) is the same as without."""
    g0 = paper_campaign().grip_force_N
    moved = events.copy()
    for proc, col, k in (("sliding", "f_slip_N", 1.0), ("pushing", "tau_slip_Nm", 1.25)):
        rows = moved.index[moved["procedure"] == proc][::2]
        moved.loc[rows, "grip_force_N"] = 2.0 * g0
        moved.loc[rows, col] *= 2.0**k
    res = fit_events(moved, FitConfig.paper(backend="sklearn"))
    assert res.training_grip_force_N == g0
    assert any(f"moved to the median {g0:g} N" in w for w in res.fit_warnings)
    x = np.linspace(-0.04, 0.11, 5).reshape(-1, 1)
    for a, b in ((res.f_slip_gp, fitted.f_slip_gp), (res.tau_slip_gp, fitted.tau_slip_gp)):
        np.testing.assert_allclose(a.predict(x), b.predict(x), rtol=1e-6)


def test_fit_cli_writes_a_model_that_query_reads(dataset, tmp_path):
    model = tmp_path / "model"
    res = runner.invoke(app, ["fit", "--data", str(dataset), "--out", str(model),
                              "--backend", "sklearn", "--surface", "fitted"])  # fmt: skip
    assert res.exit_code == 0, res.output
    m = AffordanceModel.load(model)
    assert m.surface == "fitted" and 1.0 <= m.fitted_exponent <= 6.0
    res = runner.invoke(app, ["query", "--model", str(model), "--pose", "0.05",
                              "--wrench", "0,1,0,0,0,0", "--json"])  # fmt: skip
    assert res.exit_code == 0, res.output
    answer = json.loads(res.output)
    assert answer["model_adequate"] is True and answer["safe"] is True
    assert answer["max_translation_force_N"] > 5.0


def test_fit_cli_bad_inputs_exit_2(tmp_path, dataset):
    res = runner.invoke(app, ["fit", "--data", str(tmp_path / "nope"), "--out", "m"])
    assert res.exit_code == 2 and "no such dataset folder" in res.output
    # a dataset without sliding episodes
    only = tmp_path / "pushing_only"
    run_campaign(paper_campaign(smoke=True), only, workers=1, progress=False,
                 episode_fn=synthetic_episode, procedures=("pushing", "test_push"))  # fmt: skip
    res = runner.invoke(app, ["fit", "--data", str(only), "--out", str(tmp_path / "m")])
    assert res.exit_code == 2 and "no completed sliding episodes" in res.output
    assert "Traceback" not in res.output
    res = runner.invoke(app, ["fit", "--data", str(dataset), "--out", "m", "--backend", "jax"])
    assert res.exit_code == 2 and "backend must be one of" in res.output
    res = runner.invoke(app, ["fit", "--data", str(dataset), "--out", "m", "--pose", "true"])
    assert res.exit_code == 2 and "pose must be one of" in res.output


def _run(out, *extra):
    return runner.invoke(app, ["run", "--out", str(out), "--dry-run", "--smoke", "--workers",
                               "1", "--quiet", "--backend", "sklearn", *extra])  # fmt: skip


def _strip(summary: dict) -> dict:
    return {k: v for k, v in summary.items() if k not in TIMING_KEYS}


def test_run_dry_smoke_is_complete_and_deterministic(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    res = _run(a, "--seed", "3")
    assert res.exit_code == 0, res.output
    assert _run(b, "--seed", "3").exit_code == 0
    sa = json.loads((a / "summary.json").read_text())
    sb = json.loads((b / "summary.json").read_text())
    assert sa["seed"] == 3 and sa["campaign"]["dry_run"] is True
    assert sa["wall_time_s"] > 0
    assert _strip(sa) == _strip(sb)
    for name in ("fig10_f_slip.png", "fig11_tau_slip_pushing.png", "fig12_tau_slip_rotating.png",
                 "limit_surface.png", "affordance_map.png"):  # fmt: skip
        assert (a / "figures" / name).stat().st_size > 1000
    assert len(load(a / "dataset")) == 14  # the adaptive smoke: 12 training + 2 test pushes
    assert sa["campaign"]["design"] == "adaptive" and sa["campaign"]["adaptive"]["n_training"] == 12
    AffordanceModel.load(a / "model")
    # another seed into the same folder: a clear error, not a traceback
    res = _run(a, "--seed", "4")
    assert res.exit_code == 2 and "different campaign" in res.output


def test_refit_report_rebuilds_the_summary_without_a_campaign(dataset, fitted, tmp_path):
    before = set(dataset.iterdir())
    res = refit_report(dataset, tmp_path / "r", FitConfig.paper(backend="sklearn"), figures=False)
    s = json.loads(res.summary_path.read_text())
    assert s["model"]["hyperparameters"] == json.loads(json.dumps(fitted.hyperparameters()))
    assert s["campaign"]["object"] == "label_box" and s["campaign"]["dry_run"] is True
    assert s["campaign"]["refit_of"] == str(dataset) and s["timing"]["campaign_s"] == 0.0
    assert s["ground_truth_coverage"]["f_slip"] is not None
    AffordanceModel.load(res.model_path)
    assert set(dataset.iterdir()) == before  # the dataset is only read


def test_run_bad_config_exits_2(tmp_path):
    bad = tmp_path / "c.yaml"
    bad.write_text("seed: 0\nobject: label_box\ndesigns:\n  - procedure: juggling\n")
    res = _run(tmp_path / "r", "--config", str(bad))
    assert res.exit_code == 2 and "unknown procedure 'juggling'" in res.output
    res = _run(tmp_path / "r", "--config", str(tmp_path / "missing.yaml"))
    assert res.exit_code == 2 and "no such campaign file" in res.output


def test_run_without_torque_episodes_writes_a_partial_summary(tmp_path):
    cfg = tmp_path / "c.yaml"
    cfg.write_text(
        "seed: 1\nobject: label_box\ndesigns:\n"
        "  - {procedure: sliding, count: 3, pose_x_m: [-0.04, 0.1]}\n"
        "  - {procedure: test_push, count: 2, layout: random, pose_x_m: [-0.04, 0.1]}\n"
    )
    res = _run(tmp_path / "r", "--config", str(cfg))
    assert res.exit_code == 2, res.output
    assert "no completed pushing or rotating episodes" in res.output
    s = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert s["episodes"]["completed"] == 5 and s["test_push_coverage"]["f_slip"] is None
    assert s["extraction_error"]["per_procedure"]["sliding"]["n"] == 3
    assert not (tmp_path / "r" / "model").exists()


@pytest.mark.drake
@pytest.mark.slow
def test_run_smoke_on_the_simulated_station(tmp_path):
    procedures = pytest.importorskip("affordance.procedures")
    if not hasattr(procedures, "run_episode"):
        pytest.skip("affordance.procedures.run_episode is not available")
    res = runner.invoke(app, ["run", "--out", str(tmp_path), "--smoke", "--quiet"])
    assert res.exit_code == 0, res.output
    s = json.loads((tmp_path / "summary.json").read_text())
    adaptive = s["campaign"]["adaptive"]  # the smoke design: round 0 of 10, <= 12, 2 tests
    assert 10 <= adaptive["n_training"] <= 12 and len(adaptive["test_push_poses_m"]) == 2
    assert s["episodes"]["completed"] + s["episodes"]["failed"] == adaptive["n_training"] + 2
    for key in ("test_push_coverage", "ground_truth_coverage", "extraction_error",
                "consistency", "episodes", "wall_time_s"):  # fmt: skip
        assert key in s


@pytest.fixture
def user_model(tmp_path):
    """A user's own object made from a profile, in a folder beside the campaign YAML."""
    from affordance.station.profiles import FrictionProfile, ProfileFeature, write_object

    profile = FrictionProfile(
        name="my_box", mass_kg=0.2, size_m=[0.3, 0.05, 0.08], mu_static=0.7,
        mu_kinetic=0.525, kinetic_ratio=0.75,
        features=[ProfileFeature("strip", 0.04, 0.06, mu_static=0.3)],
    )  # fmt: skip
    write_object(profile, tmp_path / "models")
    return tmp_path


@pytest.mark.parametrize("form", ["models/my_box.sdf", "models/my_box.yaml", "absolute"])
def test_run_finds_the_ground_truth_of_a_user_object(user_model, form, monkeypatch):
    """The campaign's object, relative to the campaign file or absolute, reaches the report:
    the manifest records the resolved sidecar and the summary has its ground truth."""
    ref = str(user_model / "models" / "my_box.sdf") if form == "absolute" else form
    cfg = user_model / "mine.yaml"
    cfg.write_text(
        f"seed: 2\nobject: {ref}\ngrip_force_N: 20.0\ndesigns:\n"
        "  - {procedure: sliding, count: 4, pose_x_m: [-0.04, 0.1]}\n"
        "  - {procedure: pushing, count: 3, pose_x_m: [-0.04, 0.1]}\n"
    )
    monkeypatch.chdir(user_model.parent)  # the working directory is not the YAML's folder
    out = user_model / "report"
    res = runner.invoke(app, ["run", "--dry-run", "--config", str(cfg), "--out", str(out),
                              "--quiet", "--workers", "1"])  # fmt: skip
    assert res.exit_code == 0, res.output
    manifest = load(out / "dataset").manifest
    assert manifest["campaign"]["object"]["sidecar"] == str(user_model / "models" / "my_box.yaml")
    s = json.loads((out / "summary.json").read_text())
    assert s["object"] == "my_box"
    assert s["ground_truth_coverage"]["f_slip"] is not None
    assert s["ground_truth_detail"]["truth"] == "analytic"  # a dry run


def test_missing_ground_truth_says_which_paths_it_tried(dataset, tmp_path):
    events = load(dataset).to_pandas()
    events["object"] = "somebody_elses_box"
    manifest = {"campaign": {"object": {"sidecar": str(tmp_path / "gone.yaml")},
                             "config": {"campaign": {"object": "gone.sdf"}}}}  # fmt: skip
    spec, why = report.find_object_spec(events, manifest)
    assert spec is None
    assert str(tmp_path / "gone.yaml") in why and "gone.sdf" in why
    assert "somebody_elses_box" in why


def test_unsafe_answers_count_loads_beyond_the_truth_called_safe(fitted, events):
    """The metric is zero for a model that is conservative everywhere and grows when the
    model's bound is moved above the truth (a model 30 % too confident about f_slip)."""
    import copy

    spec = report.object_spec_for(events)
    base = report.unsafe_answers(fitted, spec)
    assert base["n_loads"] == 41 * 7 * 6 and 0.0 <= base["fraction"] <= 0.025
    bold = copy.copy(fitted)
    model = copy.copy(fitted.model)
    gp = copy.deepcopy(fitted.f_slip_gp)
    gp.predictor_._m0 += 0.3 * float(np.mean(gp.y_train_))  # every f_slip mean 30 % higher
    gp.predictor_._w = gp.predictor_._w.copy()
    model.f_slip_gp = gp
    model.adequacy_notes = ()
    object.__setattr__(bold, "model", model)
    worse = report.unsafe_answers(bold, spec)
    assert worse["fraction"] > base["fraction"] + 0.05
    assert worse["worst"]["direction_deg"] < 45.0  # the force-dominated loads
