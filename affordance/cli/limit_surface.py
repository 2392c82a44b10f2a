"""``affordance limit-surface``: is a load held, how far from slip, and what grip it needs.

Example::

    affordance limit-surface --mu 0.5 --normal-force 10 --radius 0.005 --force 2 --torque 0.01
"""

from __future__ import annotations

import json
import math
from fractions import Fraction

import typer

from affordance.cli import app

__all__ = ["limit_surface"]

_SURFACES = ("linear", "elliptic", "virtual")
#: Valid ranges of the numeric options (SI units).  Beyond them a grasp contact means
#: nothing physically (friction coefficients of real pads are 0.05-2, a hand's grip is
#: newtons to kilonewtons, a contact patch micrometres to centimetres) and the arithmetic
#: degrades (``1e308`` overflows the JSON output, a ``1e-300`` m radius underflows).
RANGES = {
    "--mu": (1e-3, 10.0),
    "--normal-force": (1e-3, 1e5),
    "--radius": (1e-6, 1.0),
    "--force": (0.0, 1e6),
    "--torque": (-1e5, 1e5),
}
_TITLES = {
    "linear": "Linear limit surface ([Vina] Eq. 10)",
    "elliptic": "Elliptic limit surface ([Bogaard] Fig. 2)",
    "virtual": "Virtual limit surface ([Costanzo] Sec. II-A)",
}


def _min_grip_scaled(kind: str, vls, force_N: float, torque_Nm: float) -> float:
    """Minimum grip of a linear/elliptic LS with [Costanzo]'s grip scaling of the intercepts.

    At grip ``s f0`` the intercepts are ``mu s f0`` and ``k mu s f0 a0 s^gamma``; solve
    ``gauge(x0 / s, y0 / s^(1 + gamma)) = 1`` with the loads ``(x0, y0)`` normalized at ``f0``.
    """
    from scipy.optimize import brentq  # not at CLI start (package doc)

    x0 = force_N / vls.max_force_N
    y0 = abs(torque_Nm) / vls.max_torque_Nm
    if x0 == 0.0 and y0 == 0.0:
        return 0.0
    g1 = 1.0 + vls.radius_exponent

    def gauge(x: float, y: float) -> float:
        return x + y if kind == "linear" else math.hypot(x, y)

    lo = max(x0, y0 ** (1.0 / g1))
    hi = max(2.0 * x0, (2.0 * y0) ** (1.0 / g1))
    if gauge(x0 / lo, y0 / lo**g1) <= 1.0:
        return lo * vls.normal_force_N
    s = brentq(lambda s: gauge(x0 / s, y0 / s**g1) - 1.0, lo, hi, xtol=1e-14, rtol=1e-14)
    return s * vls.normal_force_N


def _number(text: str):
    """A float, also written as a fraction such as ``1/3``; other text is left to validation."""
    if isinstance(text, str) and "/" in text:
        try:
            return float(Fraction(text.strip()))
        except (ValueError, ZeroDivisionError):
            return text
    return text


def _finite_or_none(x: float | None) -> float | None:
    return None if x is None or not math.isfinite(x) else float(x)


def _evaluate(mu, normal_force, radius, pressure, radius_exponent, force, torque, surface):
    from affordance._validation import as_in_range
    from affordance.limit_surface import (
        EllipticLimitSurface,
        LinearLimitSurface,
        VirtualLimitSurface,
    )

    kind = surface.strip().lower()
    if kind not in _SURFACES:
        raise ValueError(f"--surface must be one of {', '.join(_SURFACES)}, got {surface!r}")
    if pressure.strip().lower() not in ("uniform", "hertz"):
        raise ValueError(f"--pressure must be uniform or hertz, got {pressure!r}")

    # parse and validate under the option names, so that the message names what to fix
    def num(name: str, text) -> float:
        lo, hi = RANGES[name]
        return float(as_in_range(name, _number(text), lo, hi).reshape(()))

    mu, normal_force, radius = (
        num("--mu", mu),
        num("--normal-force", normal_force),
        num("--radius", radius),
    )
    radius_exponent = _number(radius_exponent)
    radius_exponent = float(as_in_range("--radius-exponent", radius_exponent, 0.0, 1.0))
    force, torque = num("--force", force), num("--torque", torque)
    vls = VirtualLimitSurface(mu, normal_force, radius, pressure, radius_exponent=radius_exponent)
    if kind == "virtual":
        ls = vls
    else:
        cls = LinearLimitSurface if kind == "linear" else EllipticLimitSurface
        ls = cls(vls.max_force_N, vls.max_torque_Nm)
    r_y, r_x = ls.safety_margins(force, torque)
    result = {
        "surface": kind,
        "pressure": vls.shape.name,
        "max_force_N": float(ls.max_force_N),
        "max_torque_Nm": float(ls.max_torque_Nm),
        "inside": bool(ls.contains(force, torque)),
        "R_y": float(r_y),
        "R_x": float(r_x),
        "load_ratio": float(ls.load_ratio(force, torque)),
        "cor_normalized": None,
        "cor_m": None,
        "min_grip_force_N": None,
    }
    if kind == "virtual":
        c = float(vls.cor_from_wrench(float(force), float(torque)))
        result["cor_normalized"] = _finite_or_none(c)
        result["cor_m"] = _finite_or_none(c * vls.contact_radius_m)
        result["min_grip_force_N"] = float(vls.min_grip_force_N(float(force), float(torque)))
    else:
        result["min_grip_force_N"] = _min_grip_scaled(kind, vls, float(force), float(torque))
    return result, vls, force, torque


def _text(result: dict, vls, force: float, torque: float) -> str:
    def num(x: float, unit: str = "") -> str:
        return f"{x:.4g}{' ' + unit if unit else ''}"

    gamma = vls.radius_exponent
    lines = [
        _TITLES[result["surface"]],
        f"  mu {num(vls.mu)}, grip force {num(vls.normal_force_N, 'N')}, contact radius "
        f"{num(vls.contact_radius_m * 1e3, 'mm')}, {result['pressure']} pressure"
        + (f", radius exponent {num(gamma)}" if gamma else ""),
        f"  max force          {num(result['max_force_N'], 'N')}",
        f"  max torque         {num(result['max_torque_Nm'], 'N m')}",
        f"  load               f_t {num(force, 'N')}, |tau_n| {num(abs(torque), 'N m')}",
        f"  inside             {'yes' if result['inside'] else 'NO (slips)'}",
        f"  R_y torque margin  {num(result['R_y'])}",
        f"  R_x force margin   {num(result['R_x'])}",
        f"  load ratio         {num(result['load_ratio'])}",
    ]
    if result["surface"] == "virtual":
        c = result["cor_normalized"]
        cor = (
            "inf (pure force)"
            if c is None
            else f"{num(c)} (c = {num(result['cor_m'] * 1e3, 'mm')} from the pad centre)"
        )
        lines.append(f"  CoR c~             {cor}")
    lines.append(f"  min grip force     {num(result['min_grip_force_N'], 'N')}")
    return "\n".join(lines)


_HELP = (
    "Margins of a (force, torque) load on a limit surface, and the grip it needs.\n\n"
    "Prints the surface's max force and torque, whether the load is held, the generalized "
    "safety margin (R_y, R_x) of [Bogaard] Eq. 5 (1 at no load, 0 on the boundary, "
    "1 - load ratio outside), the load ratio along the load's ray, the centre of rotation c~ "
    "(virtual surface) and the minimum grip force ([Costanzo] Eq. 13; for the linear and "
    "elliptic surfaces, with the same grip scaling of the intercepts)."
)


def _opt(default, flag: str, help: str, metavar: str = "FLOAT"):
    return typer.Option(default, flag, metavar=metavar, help=help)


@app.command("limit-surface", help=_HELP)
def limit_surface(
    mu: str = _opt(..., "--mu", "Friction coefficient, 0.001 to 10."),
    normal_force: str = _opt(..., "--normal-force", "Grip force f_n in N, 0.001 to 1e5."),
    radius: str = _opt(..., "--radius", "Contact radius at f_n in m, 1e-6 to 1."),
    force: str = _opt(..., "--force", "Tangential load f_t in N, 0 to 1e6."),
    torque: str = _opt(
        ..., "--torque", "Torsional load tau_n in N m, |tau_n| <= 1e5 (sign ignored)."
    ),
    pressure: str = _opt("uniform", "--pressure", "Pressure shape: uniform or hertz.", "NAME"),
    radius_exponent: str = _opt(
        "0", "--radius-exponent", "gamma in a(f) = a0 (f/f0)^gamma: 0 fixed pad, 1/3 Hertz, 1/4."
    ),
    surface: str = _opt("virtual", "--surface", "linear, elliptic or virtual.", "KIND"),
    json_output: bool = typer.Option(False, "--json", help="Print one JSON object."),
) -> None:
    """Margins of a (force, torque) load on a limit surface, and the grip it needs."""
    try:
        result, vls, force, torque = _evaluate(
            mu, normal_force, radius, pressure, radius_exponent, force, torque, surface
        )
    except ValueError as exc:
        typer.echo(f"error: {' '.join(str(exc).split())}", err=True)
        raise typer.Exit(2) from None
    if json_output:
        keys = ("max_force_N", "max_torque_Nm", "inside", "R_y", "R_x", "load_ratio")
        keys += ("min_grip_force_N", "cor_normalized", "cor_m", "surface", "pressure")
        typer.echo(json.dumps({k: result[k] for k in keys}, allow_nan=False))
    else:
        typer.echo(_text(result, vls, force, torque))
