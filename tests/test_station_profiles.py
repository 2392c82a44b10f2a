"""Friction profiles -> objects (affordance.station.profiles) and the object suite."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.special import erf

from affordance.station.objectgen import PROFILES
from affordance.station.objects import get_object, list_objects, load_object_spec
from affordance.station.profiles import (
    FrictionProfile,
    ProfileError,
    ProfileFeature,
    load_profile,
    profile_patches,
    profile_spec,
    write_object,
)

SUITE = (
    "uniform_box",
    "label_box",
    "strip_box",
    "sticker_ramp_box",
    "stair_box",
    "ramp_box",
    "twin_tape_box",
    "taper_box",
    "rubber_tape_box",
    "cereal_box",
)


def _box(**kw) -> FrictionProfile:
    base = {"name": "b", "mass_kg": 0.2, "size_m": [0.3, 0.05, 0.08], "mu_static": 0.8,
            "mu_kinetic": 0.6}  # fmt: skip
    return FrictionProfile(**{**base, **kw})


def test_the_suite_is_shipped_with_a_sidecar_each():
    assert set(SUITE) <= set(list_objects())
    for name in SUITE:
        spec = get_object(name)
        assert 0.1 <= spec.mass_kg <= 0.35  # a light box, liftable by a 25 N grasp
        assert spec.sdf_path.is_file()


def test_label_box_profile_gives_the_erf_strip_means():
    """The gaussian feature with fixed strips is the varnish band's closed form (erf)."""
    spec = get_object("label_box")
    centre, sd, depth = 0.035, 0.02, 0.5
    for p in spec.patches[1:-1]:
        u0, u1 = ((e - centre) / (math.sqrt(2) * sd) for e in (p.x_min_m, p.x_max_m))
        mean = 0.8 - depth * math.sqrt(math.pi / 2) * sd * (erf(u1) - erf(u0)) / (
            p.x_max_m - p.x_min_m
        )
        assert p.mu_static == round(mean, 3)
        assert p.mu_kinetic == round(0.75 * p.mu_static, 3)
    assert len(spec.patches) == 15


@pytest.mark.parametrize(
    ("feature", "x", "mu"),
    [
        (
            ProfileFeature("strip", 0.02, 0.035, mu_static=0.35),
            [0.0, 0.025, 0.04],
            [0.8, 0.35, 0.8],
        ),
        (
            ProfileFeature("ramp", -0.15, 0.15, mu_start=0.5, mu_end=0.95),
            [-0.15, 0.0, 0.149],
            [0.5, 0.725, 0.5 + 0.45 * 0.299 / 0.3],
        ),
    ],
)
def test_feature_point_values(feature, x, mu):
    np.testing.assert_allclose(_box(features=[feature]).mu_static_at(x), mu, atol=1e-12)


def test_strips_carry_the_exact_mean_of_a_ramp():
    p = _box(features=[ProfileFeature("ramp", -0.15, 0.15, mu_start=0.5, mu_end=0.95)])
    patches = profile_patches(p)
    assert len(patches) == 60  # 5 mm resolution over 0.3 m
    for q in patches:
        mid = 0.5 * (q.x_min_m + q.x_max_m)
        assert q.mu_static == round(0.5 + 0.45 * (mid + 0.15) / 0.3, 3)
        assert q.mu_kinetic == round(0.75 * q.mu_static, 3)
    edges = [q.x_min_m for q in patches] + [patches[-1].x_max_m]
    assert edges[0] == -0.15 and edges[-1] == 0.15
    assert np.all(np.diff(edges) > 0)


def test_a_later_strip_overrides_a_ramp_and_keeps_its_edges():
    p = _box(
        features=[
            ProfileFeature("ramp", -0.15, 0.15, mu_start=0.55, mu_end=0.9),
            ProfileFeature("strip", 0.04, 0.06, mu_static=0.3),
        ]
    )
    spec = profile_spec(p)
    assert spec.mu_static_at(0.05) == 0.3
    assert spec.mu_static_at(0.0399) == pytest.approx(0.55 + 0.35 * (0.0375 + 0.15) / 0.3, abs=1e-3)
    inside = [q for q in spec.patches if 0.04 <= q.x_min_m < 0.06]
    assert inside and all(q.mu_static == 0.3 for q in inside)


def test_plain_profile_is_a_plain_box():
    spec = profile_spec(_box())
    assert spec.patches == [] and spec.collision == "collision"


def test_thickness_profile_makes_tapered_strips(tmp_path):
    p = _box(thickness_x_m=[-0.15, 0.15], thickness_m=[0.05, 0.044])
    paths = write_object(p, tmp_path)
    mesh = next(q for q in paths if q.suffix == ".obj").read_text().splitlines()
    ys = sorted({float(line.split()[2]) for line in mesh if line.startswith("v ")})
    assert ys == pytest.approx([-0.025, -0.022, 0.022, 0.025])
    spec = load_object_spec(tmp_path / "b.yaml")
    assert spec.thickness_at(0.0) == pytest.approx(0.047)


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("mass_kg: -1", "mass_kg"),
        ("features: [{kind: glue, x_min_m: 0, x_max_m: 0.01}]", "kind"),
        ("features: [{kind: strip, x_min_m: 0.02, x_max_m: 0.01, mu_static: 0.3}]", "x_max_m"),
        ("features: [{kind: strip, x_min_m: 0.0, x_max_m: 0.01, mu_static: 5}]", "mu_static"),
        ("features: [{kind: strip, x_min_m: 0.0, x_max_m: 0.9, mu_static: 0.3}]", "x_max_m"),
        ("colour: [1, 0, 0, 1]", "colour"),
    ],
)
def test_bad_profiles_name_the_field(tmp_path, text, needle):
    body = "name: b\nmass_kg: 0.2\nsize_m: [0.3, 0.05, 0.08]\nmu_static: 0.8\nmu_kinetic: 0.6\n"
    lines = [ln for ln in body.splitlines() if not ln.startswith(text.split(":")[0] + ":")]
    path = tmp_path / "p.yaml"
    path.write_text("\n".join([*lines, text]) + "\n")
    with pytest.raises(ProfileError, match=needle) as info:
        load_profile(path)
    assert str(path) in str(info.value) and "\n" not in str(info.value)


def test_shipped_profiles_are_the_sidecars():
    """Every shipped box's sidecar is what its profile generates (also test_models)."""
    for name, p in PROFILES.items():
        assert profile_spec(p).patches == get_object(name).patches
