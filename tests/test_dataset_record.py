"""EpisodeRecord: field validation, dict round trip, SlipEvent conversion."""

from __future__ import annotations

import math

import pytest

from affordance.dataset import EVENT_COLUMNS, PROCEDURES, EpisodeRecord, software_versions
from affordance.signals import SlipEvent

BASE = {
    "episode_id": "slide-0001",
    "object": "cereal_box",
    "procedure": "sliding",
    "pose_x_m": 0.031,
    "grip_force_N": 12.0,
    "seed": 7,
    "f_slip_N": 8.1,
    "onset_time_s": 1.52,
}


def _rec(**kw) -> EpisodeRecord:
    return EpisodeRecord(**{**BASE, **kw})


def test_defaults_and_versions():
    r = _rec()
    assert r.status == "completed" and r.failure_reason is None
    assert math.isnan(r.tau_slip_Nm) and math.isnan(r.gt_mu_static)
    v = software_versions()
    assert (r.affordance_version, r.drake_version, r.numpy_version) == (
        v["affordance"], v["drake"], v["numpy"],
    )  # fmt: skip
    assert r.drake_version.startswith("1.")


def test_dict_round_trip_with_extras_and_nan():
    r = _rec(
        pose_extra={"pose_z_m": 0.0, "pose_theta_rad": 0.1},
        gt_extra={"gt_mu_kinetic": 0.4, "gt_patch_radius_m": math.nan},
        gt_f_slip_N=8.0,
        gt_mu_static=0.5,
    )
    d = r.to_dict()
    assert list(d)[:8] == [
        "episode_id", "object", "procedure", "status", "failure_reason", "pose_x_m",
        "pose_theta_rad", "pose_z_m",
    ]  # fmt: skip
    assert list(d)[-2:] == ["gt_mu_kinetic", "gt_patch_radius_m"]
    assert set(EVENT_COLUMNS) <= set(d)
    back = EpisodeRecord.from_dict(d)
    assert back == r and hash(back) == hash(r)
    assert back != _rec()
    # None means NaN for fixed fields and 'absent' for extras
    d2 = {**d, "tau_slip_Nm": None, "pose_y_m": None}
    assert EpisodeRecord.from_dict(d2) == r


@pytest.mark.parametrize("procedure", PROCEDURES)
def test_failed_episode_needs_only_a_reason(procedure):
    r = _rec(procedure=procedure, status="failed", failure_reason="no slip detected",
             f_slip_N=math.nan, onset_time_s=math.nan)  # fmt: skip
    assert r.status == "failed"


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"procedure": "slide"}, "EpisodeRecord.procedure must be one of"),
        ({"grip_force_N": -1.0}, "EpisodeRecord.grip_force_N must be >= 0"),
        ({"grip_force_N": math.nan}, "EpisodeRecord.grip_force_N must be finite"),
        ({"pose_x_m": math.inf}, "EpisodeRecord.pose_x_m must be finite"),
        ({"status": "done"}, "EpisodeRecord.status must be one of"),
        ({"failure_reason": "oops"}, "EpisodeRecord.failure_reason must be None"),
        ({"status": "failed"}, "EpisodeRecord.failure_reason must be a non-empty string"),
        ({"status": "failed", "failure_reason": " "}, "EpisodeRecord.failure_reason"),
        ({"f_slip_N": math.nan}, "EpisodeRecord.f_slip_N must be finite for a completed"),
        ({"procedure": "pushing"}, "EpisodeRecord.tau_slip_Nm must be finite for a completed"),
        ({"procedure": "test_push"}, "EpisodeRecord.f_t_star_N must be finite"),
        ({"onset_time_s": math.nan}, "EpisodeRecord.onset_time_s must be finite"),
        ({"f_slip_N": -2.0}, "EpisodeRecord.f_slip_N must be >= 0"),
        ({"tau_n_star_Nm": math.inf}, "EpisodeRecord.tau_n_star_Nm must be finite"),
        ({"gt_mu_static": -0.1}, "EpisodeRecord.gt_mu_static must be >= 0"),
        ({"f_slip_N": "8.1"}, "EpisodeRecord.f_slip_N must be a number"),
        ({"episode_id": "a/b"}, "EpisodeRecord.episode_id must be 1-128 characters"),
        ({"episode_id": ".hidden"}, "EpisodeRecord.episode_id"),
        ({"object": ""}, "EpisodeRecord.object must be a non-empty string"),
        ({"seed": -1}, "EpisodeRecord.seed must be >= 0"),
        ({"seed": True}, "EpisodeRecord.seed must be an integer"),
        ({"seed": 1.5}, "EpisodeRecord.seed must be an integer"),
        ({"pose_extra": {"y": 0.0}}, r"EpisodeRecord.pose_extra keys must look like 'pose_"),
        ({"pose_extra": {"pose_x_m": 0.0}}, "is a fixed field"),
        ({"pose_extra": {"pose_y_m": math.nan}}, r"EpisodeRecord.pose_extra\['pose_y_m'\]"),
        ({"gt_extra": {"gt_mu_static": 0.3}}, "is a fixed field"),
        ({"gt_extra": {"gt_v": math.inf}}, r"EpisodeRecord.gt_extra\['gt_v'\] must be finite"),
        ({"gt_extra": [("gt_v", 1.0)]}, "EpisodeRecord.gt_extra must be a dict"),
        ({"drake_version": ""}, "EpisodeRecord.drake_version"),
    ],
)
def test_bad_fields_name_the_field(kw, match):
    with pytest.raises(ValueError, match=match):
        _rec(**kw)


def test_from_dict_unknown_or_missing_fields():
    d = _rec().to_dict()
    with pytest.raises(ValueError, match=r"unknown field\(s\) \['colour'\]"):
        EpisodeRecord.from_dict({**d, "colour": "red"})
    d.pop("grip_force_N")
    with pytest.raises(ValueError, match=r"missing field\(s\) \['grip_force_N'\]"):
        EpisodeRecord.from_dict(d)


@pytest.mark.parametrize(
    ("event", "procedure", "expected"),
    [
        (SlipEvent("force", 8.0, 1.5, 975, 8.0, 0.01, True, None, "drop"), "sliding",
         {"f_slip_N": 8.0}),
        (SlipEvent("torque", 0.08, 1.7, 1105, 0.5, -0.08, True, None, "drop"), "pushing",
         {"tau_slip_Nm": 0.08}),
        (SlipEvent("push", 5.0, 1.4, 910, 5.0, 0.05, True, None, "knee"), "test_push",
         {"f_t_star_N": 5.0, "tau_n_star_Nm": 0.05}),
    ],
)  # fmt: skip
def test_from_slip_event(event, procedure, expected):
    fields = {k: BASE[k] for k in ("episode_id", "object", "pose_x_m", "grip_force_N", "seed")}
    r = EpisodeRecord.from_slip_event(event, procedure=procedure, **fields)
    assert r.status == "completed" and r.onset_time_s == event.onset_time_s
    for k, v in expected.items():
        assert getattr(r, k) == v


def test_from_failed_slip_event():
    ev = SlipEvent.failure("force", "no slip detected in [0.5, 3] s")
    fields = {k: BASE[k] for k in ("episode_id", "object", "pose_x_m", "grip_force_N", "seed")}
    r = EpisodeRecord.from_slip_event(ev, procedure="sliding", **fields)
    assert r.status == "failed" and r.failure_reason.startswith("no slip")
    assert math.isnan(r.f_slip_N)


def test_a_censored_record_holds_its_bound_and_why():
    """No slip up to the load ceiling: the value column is the bound (the slip force is
    above it), the reason says so; without the bound it is refused."""
    from affordance.dataset import EpisodeRecord

    base = {"episode_id": "sliding-000", "object": "b", "procedure": "sliding",
            "pose_x_m": 0.0, "grip_force_N": 25.0, "seed": 1}  # fmt: skip
    r = EpisodeRecord(**base, status="censored", failure_reason="no slip up to 60 N",
                      f_slip_N=60.2)  # fmt: skip
    assert r.status == "censored" and r.f_slip_N == 60.2
    assert EpisodeRecord.from_dict(r.to_dict()) == r
    with pytest.raises(ValueError, match="censored 'sliding' episode needs its bound"):
        EpisodeRecord(**base, status="censored", failure_reason="no slip")
    with pytest.raises(ValueError, match="failure_reason must be a non-empty string"):
        EpisodeRecord(**base, status="censored", f_slip_N=60.0)


def test_the_dry_run_censors_a_slip_force_above_the_ceiling():
    from affordance.campaign.design import EpisodeSpec
    from affordance.campaign.synthetic import SyntheticOptions, synthetic_episode

    spec = EpisodeSpec("sliding-000", "sliding", "rubber_tape_box", 0.03, 0.0, 0.0, 25.0, 3)
    out = synthetic_episode(spec)
    r = out.record
    assert r.status == "censored" and r.gt_f_slip_N == pytest.approx(65.0)
    assert 59.8 < r.f_slip_N < 60.3  # the measured plateau at the 60 N ceiling
    # with a higher ceiling the slip is measured
    free = synthetic_episode(spec, options=SyntheticOptions(slide_max_force_N=80.0)).record
    assert free.status == "completed" and free.f_slip_N == pytest.approx(65.0, rel=0.01)
