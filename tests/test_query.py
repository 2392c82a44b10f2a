"""Affordance queries: safety, slip probability, margins, slip mode, minimum grip, persistence."""

from __future__ import annotations

import numpy as np
import pytest

from affordance.gp import SlipBoundGP
from affordance.query import (
    AffordanceModel,
    AffordanceModelFormatError,
    fit_superellipse_exponent,
    slip_probability,
    slip_probability_mc,
    unit_shape,
)

G0 = 10.0  # training grip force (N)


def _f_true(x):
    return 8.0 + 30.0 * x**2 + 10.0 * x


def _t_true(x):
    return 0.05 + 0.1 * x


@pytest.fixture(scope="module")
def gps():
    rng = np.random.default_rng(7)
    x = np.linspace(-0.1, 0.1, 14)[:, None]
    xt = np.linspace(-0.1, 0.1, 10)[:, None]
    f = _f_true(x[:, 0]) + 0.15 * rng.standard_normal(14)
    t = _t_true(xt[:, 0]) + 0.002 * rng.standard_normal(10)
    kw = dict(backend="sklearn", mean="constant", n_restarts=1, random_state=0)
    return SlipBoundGP(**kw).fit(x, f), SlipBoundGP(**kw).fit(xt, t)


@pytest.fixture(params=["linear", "elliptic", "fitted", "virtual"])
def model(request, gps):
    return AffordanceModel(
        *gps, training_grip_force_N=G0, surface=request.param, fitted_exponent=1.5
    )


def _wrench(f_t, tau, angle=0.3):
    f_t, tau = np.broadcast_arrays(np.asarray(f_t, float), np.asarray(tau, float))
    W = np.zeros((*f_t.shape, 6))
    W[..., 1] = f_t * np.cos(angle)
    W[..., 2] = f_t * np.sin(angle)
    W[..., 3] = tau
    return W


def test_safe_flips_at_the_lower_bound_boundary(model):
    pose = np.array([0.02])
    rep0 = model.query(pose, _wrench(1.0, 0.001))
    f_lo, t_lo = rep0.f_slip_lower_N[0], rep0.tau_slip_lower_Nm[0]
    # A boundary point of the lower-bound surface, along a mixed direction.
    shape = model.shape_
    xh, yh = shape.ray_hit(0.6, 0.5)
    inside = model.query(pose, _wrench(0.99 * xh * f_lo, 0.99 * yh * t_lo))
    outside = model.query(pose, _wrench(1.01 * xh * f_lo, 1.01 * yh * t_lo))
    assert inside.safe[0] and not outside.safe[0]
    assert inside.load_ratio[0] == pytest.approx(0.99, rel=1e-6)
    assert outside.load_ratio[0] == pytest.approx(1.01, rel=1e-6)
    assert inside.R_y[0] > 0 and inside.R_x[0] > 0
    assert outside.R_y[0] < 0 and outside.R_x[0] < 0
    # The lower bound sits ~2 sigma below the mean: slip there is unlikely but not impossible.
    assert 0.0 < inside.slip_probability[0] < 0.2


@pytest.mark.parametrize("surface", ["linear", "elliptic", "virtual"])
def test_slip_probability_matches_monte_carlo(gps, surface, rng):
    model = AffordanceModel(*gps, training_grip_force_N=G0, surface=surface)
    n = 12
    poses = rng.uniform(-0.09, 0.09, n)
    rep = model.query(poses, _wrench(1.0, 0.0))
    # Loads spread around the mean boundary, where the probability is far from 0 and 1.
    u = rng.uniform(0.05, 0.95, n)
    xh, yh = model.shape_.ray_hit(1.0 - u, u)
    scale = rng.uniform(0.85, 1.1, n)
    f = scale * xh * rep.f_slip_mean_N
    tau = scale * yh * rep.tau_slip_mean_Nm
    p = model.query(poses, _wrench(f, tau)).slip_probability
    p_mc = slip_probability_mc(
        f,
        tau,
        rep.f_slip_mean_N,
        rep.f_slip_std_N,
        rep.tau_slip_mean_Nm,
        rep.tau_slip_std_Nm,
        model._h,
        n_samples=100_000,
        seed=3,
    )
    assert np.abs(p - p_mc).max() < 0.01
    assert p.min() < 0.3 and p.max() > 0.7  # the test spans the interesting range


def test_probability_closed_forms():
    lin = unit_shape("linear")

    def h(m):
        return np.asarray(lin.max_force_at_torque(m))

    # Pure force: P = Phi((f - m_F) / s_F).
    p = slip_probability(2.2, 0.0, 2.0, 0.2, 0.05, 0.01, h)
    assert float(p) == pytest.approx(0.8413447460685429, abs=1e-6)
    # Pure torque: P = Phi((tau - m_T) / s_T).
    p = slip_probability(0.0, 0.04, 2.0, 0.2, 0.05, 0.01, h)
    assert float(p) == pytest.approx(0.15865525393145707, abs=1e-6)
    # Monotone in the load.
    ps = slip_probability(np.linspace(0, 3, 20), 0.02, 2.0, 0.2, 0.05, 0.01, h)
    assert np.all(np.diff(ps) >= -1e-12)


def test_slip_mode_pure_loads_and_switch(gps):
    model = AffordanceModel(*gps, training_grip_force_N=G0, surface="elliptic")
    pose = 0.0
    rep = model.query(pose, np.array([_wrench(2.0, 0.0), _wrench(0.0, 0.02)]).reshape(2, 6))
    assert list(rep.slip_mode) == ["translate", "rotate"]
    # The elliptic surface's twist (its normal) switches from translation- to rotation-
    # dominated where the normalized load crosses the diagonal f / F_lo = tau / T_lo.
    f_lo, t_lo = rep.f_slip_lower_N[0], rep.tau_slip_lower_Nm[0]
    modes = model.query(pose, _wrench(0.5 * f_lo * np.array([1.02, 0.98]), 0.5 * t_lo)).slip_mode
    assert list(modes) == ["translate", "rotate"]


def test_affordances_are_boundary_capacities(gps):
    model = AffordanceModel(*gps, training_grip_force_N=G0, surface="linear")
    rep = model.query(0.03, _wrench(1.0, 0.01))
    f_lo, t_lo = rep.f_slip_lower_N[0], rep.tau_slip_lower_Nm[0]
    # Linear surface ([Vina] Eq. 10): f_t < f_slip (1 - tau / tau_slip).
    assert rep.max_translation_force_N[0] == pytest.approx(f_lo * (1 - 0.01 / t_lo))
    assert rep.max_rotation_torque_Nm[0] == pytest.approx(t_lo * (1 - 1.0 / f_lo))


@pytest.mark.parametrize("margin", [0.0, 0.3])
def test_min_grip_force_puts_load_at_margin(model, margin):
    poses = np.array([-0.05, 0.0, 0.04])
    W = np.array([_wrench(6.0, 0.01), _wrench(2.0, 0.06), _wrench(12.0, 0.03)])
    rep = model.query(poses, W, margin=margin)
    g = rep.min_grip_force_N
    assert np.all(np.isfinite(g)) and np.all(g > 0)
    again = model.query(poses, W, grip_force_N=g)
    assert again.load_ratio == pytest.approx(np.full(3, 1.0 - margin), rel=1e-9)


def test_min_grip_force_linear_closed_form(gps):
    # With k = 1 both limits scale with g, so the linear bound gives g = g0 * lambda(g0).
    model = AffordanceModel(*gps, training_grip_force_N=G0, surface="linear", torsion_exponent=1.0)
    rep = model.query(0.01, _wrench(5.0, 0.02))
    assert rep.min_grip_force_N[0] == pytest.approx(G0 * rep.load_ratio[0], rel=1e-12)


def test_grip_force_scales_limits(gps):
    model = AffordanceModel(*gps, training_grip_force_N=G0, torsion_exponent=1.25)
    a = model.query(0.0, _wrench(1.0, 0.0))
    b = model.query(0.0, _wrench(1.0, 0.0), grip_force_N=2 * G0)
    assert b.f_slip_mean_N[0] == pytest.approx(2 * a.f_slip_mean_N[0])
    assert b.tau_slip_mean_Nm[0] == pytest.approx(2**1.25 * a.tau_slip_mean_Nm[0])


def test_extrapolating_never_safe(model):
    rep = model.query(np.array([0.0, 0.5, -3.0]), _wrench(0.1, 0.0))
    assert list(rep.extrapolating) == [False, True, True]
    assert rep.safe[0] and not rep.safe[1] and not rep.safe[2]


def test_wrench_projection_uses_ft_and_tx_only(gps):
    model = AffordanceModel(*gps, training_grip_force_N=G0)
    base = model.query(0.0, [0.0, 3.0, 4.0, 0.01, 0.0, 0.0])
    assert base.tangential_force_N[0] == pytest.approx(5.0)
    assert base.torsion_Nm[0] == pytest.approx(0.01)
    other = model.query(0.0, [7.0, -4.0, 3.0, -0.01, 0.5, -0.2])  # squeeze and bending ignored
    assert other.load_ratio[0] == pytest.approx(base.load_ratio[0])
    assert other.slip_probability[0] == pytest.approx(base.slip_probability[0])


def test_save_load_round_trip(model, tmp_path):
    path = tmp_path / "model.npz"
    model.save(path)
    again = AffordanceModel.load(path)
    W = _wrench(np.array([1.0, 4.0]), np.array([0.01, 0.03]))
    a, b = model.query([0.0, 0.05], W), again.query([0.0, 0.05], W)
    assert a.to_dict() == b.to_dict()


def test_load_rejects_foreign_and_other_versions(model, tmp_path):
    with pytest.raises(FileNotFoundError, match="no such"):
        AffordanceModel.load(tmp_path / "missing.npz")
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"not a model")
    with pytest.raises(AffordanceModelFormatError, match="not an affordance model"):
        AffordanceModel.load(junk)
    path = tmp_path / "m.npz"
    model.save(path)
    with np.load(path) as data:
        arrays = dict(data)
    import json

    meta = json.loads(str(arrays.pop("metadata")))
    meta["version"] = 99
    np.savez(path, metadata=np.array(json.dumps(meta)), **arrays)
    with pytest.raises(AffordanceModelFormatError, match="version 99, expected"):
        AffordanceModel.load(path)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (dict(grasp_pose=0.0, wrench_H=[0, 1, 0, np.nan, 0, 0]), "wrench_H"),
        (dict(grasp_pose=0.0, wrench_H=[0, 1, 0, 0, 0, np.inf]), "wrench_H"),
        (dict(grasp_pose=0.0, wrench_H=[0, 1, 0]), "wrench_H"),
        (dict(grasp_pose=[[0.0, 1.0]], wrench_H=[0, 1, 0, 0, 0, 0]), "grasp_pose"),
        (dict(grasp_pose=np.nan, wrench_H=[0, 1, 0, 0, 0, 0]), "grasp_pose"),
        (dict(grasp_pose=0.0, wrench_H=[0, 1, 0, 0, 0, 0], grip_force_N=-1.0), "grip_force_N"),
        (dict(grasp_pose=0.0, wrench_H=[0, 1, 0, 0, 0, 0], margin=1.5), "margin"),
    ],
)
def test_bad_input_names_the_argument(gps, kwargs, match):
    model = AffordanceModel(*gps, training_grip_force_N=G0)
    with pytest.raises(ValueError, match=match):
        model.query(**kwargs)


def test_bad_settings(gps):
    with pytest.raises(ValueError, match="surface"):
        AffordanceModel(*gps, training_grip_force_N=G0, surface="round")
    with pytest.raises(ValueError, match="training_grip_force_N"):
        AffordanceModel(*gps, training_grip_force_N=0.0)
    with pytest.raises(ValueError, match="fitted"):
        AffordanceModel(SlipBoundGP(), gps[1], training_grip_force_N=G0)


@pytest.mark.parametrize("p", [1.0, 1.7, 2.0, 3.5])
def test_superellipse_fit_recovers_exponent(p, rng):
    x = rng.uniform(0.05, 0.95, 30)
    y = (1 - x**p) ** (1 / p) * (1 + 0.002 * rng.standard_normal(30))
    assert fit_superellipse_exponent(x, y) == pytest.approx(p, rel=0.02)


# ---------------------------------------------------------------------- CLI
@pytest.fixture
def model_file(gps, tmp_path):
    path = tmp_path / "model.npz"
    AffordanceModel(*gps, training_grip_force_N=G0).save(path)
    return path


def _cli(*args):
    from typer.testing import CliRunner

    from affordance.cli import app

    return CliRunner().invoke(app, ["query", *map(str, args)])


def test_cli_query_json(model_file):
    import json

    res = _cli("--model", model_file, "--pose", "0.0,0.03", "--wrench", "0,2,1,0.01,0,0", "--json")
    assert res.exit_code == 0, res.output
    rows = json.loads(res.stdout)
    assert len(rows) == 2
    for key in ("safe", "slip_probability", "R_y", "R_x", "slip_mode", "extrapolating"):
        assert key in rows[0]
    assert "min_grip_force_N" in rows[0]
    assert rows[0]["slip_mode"] in ("translate", "rotate")
    model = AffordanceModel.load(model_file)
    direct = model.query([0.0, 0.03], [0, 2, 1, 0.01, 0, 0]).records()
    assert rows[1]["slip_probability"] == pytest.approx(direct[1]["slip_probability"])


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (("--pose", "0", "--wrench", "0,1,0,nan,0,0"), "--wrench must be finite"),
        (("--pose", "0", "--wrench", "0,1,0,0,0"), "6 comma-separated"),
        (("--pose", "a", "--wrench", "0,1,0,0,0,0"), "--pose"),
        (("--pose", "0", "--wrench", "0,1,0,0,0,0", "--grip-force", "-2"), "grip_force_N"),
    ],
)
def test_cli_query_bad_input_exits_2(model_file, args, match):
    res = _cli("--model", model_file, *args)
    assert res.exit_code == 2
    assert match in res.output
    assert "Traceback" not in res.output


def test_cli_query_bad_model_files(tmp_path):
    res = _cli("--model", tmp_path / "none.npz", "--pose", "0", "--wrench", "0,1,0,0,0,0")
    assert res.exit_code == 2 and "no such" in res.output
    junk = tmp_path / "junk.npz"
    junk.write_text("hello")
    res = _cli("--model", junk, "--pose", "0", "--wrench", "0,1,0,0,0,0")
    assert res.exit_code == 2 and "not an affordance model" in res.output


# ---------------------------------------------------------------------- fast path
@pytest.mark.parametrize("surface", ["linear", "elliptic", "fitted", "virtual"])
def test_fast_path_matches_vectorized_query(gps, surface, rng):
    model = AffordanceModel(*gps, training_grip_force_N=G0, surface=surface, fitted_exponent=1.7)
    poses = np.r_[rng.uniform(-0.1, 0.1, 15), 0.4]
    W = np.zeros((16, 6))
    W[:, 1:3] = rng.uniform(-6, 6, (16, 2))
    W[:, 3] = rng.uniform(-0.06, 0.06, 16)
    W[3] = 0.0  # no load
    W[4, 1:3] = 0.0  # pure torque
    W[5, 3] = 0.0  # pure force
    grips = rng.uniform(4, 20, 16)
    vec = model.query(poses, W, grip_force_N=grips).records()
    for i in range(16):
        one = model.query_one(float(poses[i]), W[i].tolist(), float(grips[i]))
        for key, value in vec[i].items():
            got = one[key]
            if isinstance(value, float) or value is None:
                got = None if isinstance(got, float) and not np.isfinite(got) else got
                if value is None or got is None:
                    assert value == got, (i, key)
                else:
                    assert got == pytest.approx(value, rel=1e-9, abs=1e-12), (i, key)
            else:
                assert got == value, (i, key)


def test_fast_path_bad_input(gps):
    model = AffordanceModel(*gps, training_grip_force_N=G0)
    with pytest.raises(ValueError, match="wrench_H"):
        model.query_one(0.0, [0, 1, 0, float("nan"), 0, 0])
    with pytest.raises(ValueError, match="wrench_H"):
        model.query_one(0.0, [0, 1, 0])
    with pytest.raises(ValueError, match="grasp_pose"):
        model.query_one(float("inf"), [0, 1, 0, 0, 0, 0])
    with pytest.raises(ValueError, match="grip_force_N"):
        model.query_one(0.0, [0, 1, 0, 0, 0, 0], -3.0)


# ------------------------------------------------- issue 16: answers inside what was learned
def test_grip_outside_the_trusted_range_is_flagged_and_never_safe(gps):
    from affordance.query.trust import trusted_grip_range

    model = AffordanceModel(*gps, training_grip_force_N=G0)  # trained at 10 N: trust 5-20 N
    assert model.trusted_grip_range_N == trusted_grip_range(G0, 2.0) == (5.0, 20.0)
    grips = np.array([2.0, 5.0, 10.0, 20.0, 35.0, 100.0])
    rep = model.query(np.zeros(6), _wrench(0.5, 0.001), grip_force_N=grips)
    assert rep.extrapolating.tolist() == [True, False, False, False, True, True]
    assert not rep.safe[[0, 4, 5]].any() and rep.safe[[1, 2, 3]].all()
    assert "below the trusted range [5, 20] N (training 10 N" in rep.extrapolation_reason[0]
    assert "above the trusted range" in rep.extrapolation_reason[5]
    assert rep.extrapolation_reason[2] == ""
    for g, reason in zip(grips, rep.extrapolation_reason, strict=True):
        one = model.query_one(0.0, _wrench(0.5, 0.001).tolist(), float(g))
        assert one["extrapolation_reason"] == reason
    wide = AffordanceModel(*gps, training_grip_force_N=G0, grip_trust_factor=4.0)
    assert wide.trusted_grip_range_N == (2.5, 40.0)  # capped at the hand's 40 N


@pytest.mark.parametrize("grip", [1e6, 1e300, 1e-300, 5e-4, 2e4])
def test_meaningless_grip_forces_are_refused_with_the_range(gps, grip):
    model = AffordanceModel(*gps, training_grip_force_N=G0)
    with pytest.raises(ValueError, match=r"grip_force_N must be in \[0.001, 10000\] N"):
        model.query(0.0, _wrench(1.0, 0.01), grip_force_N=grip)
    with pytest.raises(ValueError, match=r"grip_force_N must be in \[0.001, 10000\] N"):
        model.query_one(0.0, _wrench(1.0, 0.01).tolist(), grip)


@pytest.mark.parametrize(
    ("pose", "wrench", "match"),
    [
        (1e300, [0, 1, 0, 0, 0, 0], r"grasp_pose must be within \+-1000"),
        (0.0, [0, 1e300, 0, 0, 0, 0], r"wrench_H forces must be 0 or within 1e-100 .. 10000 N"),
        (0.0, [0, 1, 0, -1e300, 0, 0], r"wrench_H torques must be 0 or within .* 1000 N m"),
        (0.0, [0, 2.2e-313, 0, 0, 0, 0], r"wrench_H forces must be 0 or within 1e-100"),
    ],
)
def test_meaningless_poses_and_wrenches_are_refused(gps, pose, wrench, match):
    model = AffordanceModel(*gps, training_grip_force_N=G0)
    with pytest.raises(ValueError, match=match):
        model.query(pose, wrench)
    with pytest.raises(ValueError, match=match):
        model.query_one(pose, wrench)


@pytest.mark.filterwarnings("ignore::affordance.gp.HyperparameterBoundWarning")
def test_unbounded_answers_are_flagged():
    """Far outside the poses a zero-mean GP's lower bound is 0: null only with the reason."""
    x = np.linspace(-0.1, 0.1, 10)[:, None]
    kw = dict(backend="sklearn", mean="zero", n_restarts=0)
    f_gp = SlipBoundGP(**kw).fit(x, _f_true(x[:, 0]))
    t_gp = SlipBoundGP(**kw).fit(x, _t_true(x[:, 0]))
    model = AffordanceModel(f_gp, t_gp, training_grip_force_N=G0)
    rec = model.query([5.0], _wrench(1.0, 0.01)).records()[0]
    assert rec["extrapolating"] and not rec["safe"]
    assert rec["min_grip_force_N"] is None and "vouches for no load" in rec["extrapolation_reason"]
    assert "pose outside the training poses [-0.1, 0.1] m" in rec["extrapolation_reason"]


def test_cli_query_extremes(model_file):
    import json

    for grip in ("1e6", "1e300", "1e-300"):
        res = _cli("--model", model_file, "--pose", "0", "--wrench", "0,3,0,0.01,0,0",
                   "--grip-force", grip, "--json")  # fmt: skip
        assert res.exit_code == 2 and res.stderr.count("\n") == 1
        assert "must be in [0.001, 10000] N" in res.stderr
    res = _cli("--model", model_file, "--pose", "0", "--wrench", "0,3,0,0.01,0,0",
               "--grip-force", "30", "--json")  # fmt: skip
    row = json.loads(res.stdout)
    assert res.exit_code == 0 and row["extrapolating"] and row["safe"] is False
    assert "above the trusted range [5, 20] N" in row["extrapolation_reason"]


@pytest.mark.filterwarnings("ignore::affordance.gp.HyperparameterBoundWarning")
def test_model_file_with_a_custom_mean_loads_with_it_in_code(tmp_path):
    rng = np.random.default_rng(7)
    x = np.linspace(-0.1, 0.1, 12)[:, None]
    mean = lambda X: 8.0 + 10.0 * X[:, 0]  # noqa: E731 - a user's own prior mean
    f_gp = SlipBoundGP(backend="sklearn", mean=mean, n_restarts=0).fit(
        x, _f_true(x[:, 0]) + 0.1 * rng.standard_normal(12)
    )
    t_gp = SlipBoundGP(backend="sklearn", n_restarts=0).fit(x, _t_true(x[:, 0]))
    model = AffordanceModel(f_gp, t_gp, training_grip_force_N=G0)
    path = tmp_path / "m"
    model.save(path)
    with pytest.raises(AffordanceModelFormatError, match=r"means=\{\"f_slip\": <function>\}"):
        AffordanceModel.load(path)
    back = AffordanceModel.load(path, means={"f_slip": mean})
    W = _wrench(1.0, 0.01)
    assert back.query([0.0, 0.05], W).to_dict() == model.query([0.0, 0.05], W).to_dict()
    with pytest.raises(ValueError, match="unknown GP name"):
        AffordanceModel.load(path, means={"f": mean})


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (lambda m, a: m["settings"].__setitem__("training_grip_force_N", float("1e300")),
         r"'settings.training_grip_force_N': expected a value in \(0, 1000\]"),
        (lambda m, a: m["settings"].__setitem__("n_nodes", 1.5), "expected an integer"),
        (lambda m, a: m["settings"].__setitem__("surface", "round"), "surface must be one of"),
        (lambda m, a: m["settings"].pop("training_grip_force_N"), "missing"),
        (lambda m, a: m.pop("tau_slip_gp"), r"'tau_slip_gp': missing"),
        (lambda m, a: a["f_slip.y_train"].__setitem__(0, np.nan), r"'f_slip.y_train': expected"),
        (lambda m, a: m["f_slip_gp"]["fitted"].__setitem__("y_scale", -1.0), "y_scale"),
        (lambda m, a: a.__setitem__("other.x", np.zeros(1)), r"'other.x': unknown array"),
    ],
)  # fmt: skip
def test_bad_model_file_content_names_the_field(model_file, edit, match):
    import json

    from affordance._datafile import content_sha256

    with np.load(model_file) as data:
        arrays = {k: data[k] for k in data.files}
    meta = json.loads(str(arrays.pop("metadata")))
    arrays.pop("sha256")
    edit(meta, arrays)
    text = json.dumps(meta)
    with open(model_file, "wb") as fh:
        np.savez(fh, metadata=np.array(text), sha256=np.array(content_sha256(text, arrays)),
                 **arrays)  # fmt: skip
    with pytest.raises(AffordanceModelFormatError, match=match) as info:
        AffordanceModel.load(model_file)
    assert str(model_file) in str(info.value) and "\n" not in str(info.value)
