"""``affordance limit-surface`` through typer's CliRunner."""

from __future__ import annotations

import json
import math

import pytest
from typer.testing import CliRunner

from affordance.cli import app
from affordance.limit_surface import (
    EllipticLimitSurface,
    LinearLimitSurface,
    VirtualLimitSurface,
)

BASE = ["limit-surface", "--mu", "0.5", "--normal-force", "10", "--radius", "0.005"]
KEYS = {"max_force_N", "max_torque_Nm", "inside", "R_y", "R_x", "load_ratio", "min_grip_force_N"}


def _run(*args: str):
    return CliRunner().invoke(app, [*BASE, *args])


def _json(*args: str) -> dict:
    result = _run(*args, "--json")
    assert result.exit_code == 0, result.stderr
    return json.loads(result.stdout)


@pytest.mark.parametrize("pressure", ["uniform", "hertz"])
@pytest.mark.parametrize("gamma", ["0", "1/3", "0.25"])
def test_json_matches_library_virtual(pressure, gamma):
    out = _json(
        "--force", "2", "--torque", "-0.006", "--pressure", pressure, "--radius-exponent", gamma
    )
    assert set(out) >= KEYS
    g = {"0": 0.0, "1/3": 1 / 3, "0.25": 0.25}[gamma]
    ls = VirtualLimitSurface(0.5, 10.0, 0.005, pressure, radius_exponent=g)
    r_y, r_x = ls.safety_margins(2.0, 0.006)
    assert out["max_force_N"] == ls.max_force_N and out["max_torque_Nm"] == ls.max_torque_Nm
    assert out["inside"] is True
    assert (out["R_y"], out["R_x"]) == (float(r_y), float(r_x))
    assert out["load_ratio"] == float(ls.load_ratio(2.0, 0.006))
    assert out["min_grip_force_N"] == ls.min_grip_force_N(2.0, 0.006)
    assert out["cor_normalized"] == ls.cor_from_wrench(2.0, 0.006)
    assert out["cor_m"] == pytest.approx(out["cor_normalized"] * 0.005)


@pytest.mark.parametrize(
    ("kind", "cls"), [("linear", LinearLimitSurface), ("elliptic", EllipticLimitSurface)]
)
def test_json_linear_and_elliptic(kind, cls):
    out = _json("--force", "3", "--torque", "0.012", "--surface", kind)
    ls = cls(5.0, 2 / 3 * 0.5 * 10 * 0.005)
    assert out["max_torque_Nm"] == pytest.approx(ls.max_torque_Nm, rel=1e-12)
    assert out["inside"] == bool(ls.contains(3.0, 0.012))
    assert out["load_ratio"] == pytest.approx(float(ls.load_ratio(3.0, 0.012)))
    # fixed radius: intercepts scale with the grip, so f_min = f_n * load ratio
    assert out["min_grip_force_N"] == pytest.approx(10 * out["load_ratio"], rel=1e-10)
    assert out["cor_normalized"] is None


def test_json_grip_scaling_with_radius_exponent():
    """With a(f) ~ f^(1/3) the torque intercept grows like f^(4/3): check the root found."""
    out = _json(
        "--force", "1", "--torque", "0.03", "--surface", "linear", "--radius-exponent", "1/3"
    )
    f = out["min_grip_force_N"]
    ls = LinearLimitSurface(0.5 * f, 2 / 3 * 0.5 * f * 0.005 * (f / 10) ** (1 / 3))
    assert ls.load_ratio(1.0, 0.03) == pytest.approx(1.0, rel=1e-10)
    assert out["inside"] is False and out["R_y"] < 0 and out["R_y"] == out["R_x"]


def test_outside_pure_force_and_zero_load():
    out = _json("--force", "6", "--torque", "0")
    assert out["inside"] is False
    assert out["R_y"] == pytest.approx(-0.2) and out["load_ratio"] == pytest.approx(1.2)
    assert out["cor_normalized"] is None and out["min_grip_force_N"] == pytest.approx(12.0)
    zero = _json("--force", "0", "--torque", "0")
    assert (zero["R_y"], zero["R_x"], zero["load_ratio"], zero["min_grip_force_N"]) == (1, 1, 0, 0)


def test_text_output_is_readable():
    result = _run("--force", "2", "--torque", "0.01")
    assert result.exit_code == 0
    text = result.stdout
    for needle in ("Virtual limit surface", "max force", "5 N", "0.01667 N m", "inside", "yes"):
        assert needle in text
    assert "R_y torque margin  0.3172" in text and "min grip force     7.607 N" in text
    assert "CoR c~" in text and "mm from the pad centre" in text
    out = _run("--force", "9", "--torque", "0.01", "--surface", "elliptic").stdout
    assert "NO (slips)" in out and "CoR" not in out


@pytest.mark.parametrize(
    ("args", "flag"),
    [
        (["--force", "2", "--torque", "0.01", "--radius", "0"], "--radius"),
        (["--force", "nan", "--torque", "0.01"], "--force"),
        (["--force", "-1", "--torque", "0.01"], "--force"),
        (["--force", "abc", "--torque", "0.01"], "--force"),
        (["--force", "2", "--torque", "inf"], "--torque"),
        (["--force", "2", "--torque", "0.01", "--mu", "0"], "--mu"),
        (["--force", "2", "--torque", "0.01", "--radius-exponent", "2"], "--radius-exponent"),
        (["--force", "2", "--torque", "0.01", "--radius-exponent", "1/0"], "--radius-exponent"),
        (["--force", "2", "--torque", "0.01", "--pressure", "cone"], "--pressure"),
        (["--force", "2", "--torque", "0.01", "--surface", "round"], "--surface"),
    ],
)
def test_bad_input_one_line_exit_2(args, flag):
    result = CliRunner().invoke(app, [*BASE, *args])
    assert result.exit_code == 2
    assert result.stdout == ""
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and flag in lines[0]
    assert "Traceback" not in result.stderr
    assert not isinstance(result.exception, ValueError)


def test_help_lists_the_command():
    result = CliRunner().invoke(app, ["--help"])
    assert result.exit_code == 0 and "limit-surface" in result.stdout
    assert math.isfinite(_json("--force", "1", "--torque", "1e-300")["cor_normalized"])


# ------------------------------------------------------------- issue 16: numeric extremes
@pytest.mark.parametrize("option", ["--mu", "--normal-force", "--radius", "--force", "--torque"])
@pytest.mark.parametrize("value", ["1e308", "-1e308", "1e-300", "inf"])
@pytest.mark.parametrize("surface", ["virtual", "linear"])
def test_extreme_magnitudes_name_the_valid_range(option, value, surface):
    from affordance.cli.limit_surface import RANGES

    args = {"--mu": "0.5", "--normal-force": "10", "--radius": "0.005", "--force": "2",
            "--torque": "0.01"}  # fmt: skip
    args[option] = value
    flat = [x for kv in args.items() for x in kv]
    res = CliRunner().invoke(app, ["limit-surface", *flat, "--surface", surface, "--json"])
    lo, hi = RANGES[option]
    inside = value != "inf" and lo <= float(value) <= hi
    if inside:  # 1e-300 N of load is a (tiny) load: a finite answer, strict JSON
        assert res.exit_code == 0, res.output
        out = json.loads(res.stdout, parse_constant=lambda c: pytest.fail(f"non-JSON {c}"))
        assert all(v is None or not isinstance(v, float) or math.isfinite(v) for v in out.values())
        return
    assert res.exit_code == 2 and "Traceback" not in res.output
    line = res.stderr.strip()
    assert "\n" not in line and not res.stdout
    assert line.startswith(f"error: {option} must be") and (
        f"must be in [{lo}, {hi}]" in line or "must be finite" in line
    )
