"""Objects from a declarative friction profile: a YAML file -> SDF model + sidecar.

A :class:`FrictionProfile` describes a box-shaped object by what a researcher knows of it:
size, mass, the friction of its grasp faces as a function of the position ``x_O`` along
its length (a base coefficient changed by *features*: a sticker or tape strip, a linear
ramp, a sprayed dip), and optionally a thickness that varies along ``x_O``.
:func:`profile_patches` lays the profile down as piecewise-constant friction strips (one
collision geometry each, as Drake needs) and :func:`profile_files` writes the SDF, its
strip meshes and the ground-truth sidecar (:class:`~affordance.station.objects.ObjectSpec`).

(No ``from __future__ import annotations`` here: Drake's ``yaml_load_typed`` reads the
dataclasses' real field types.)

Profile YAML (every coefficient is a COMBINED pad/object one, for pads of
``reference_pad_mu``; the SDF gets the object's own coefficient)::

    name: strip_box
    mass_kg: 0.2
    size_m: [0.30, 0.05, 0.08]     # length (x_O), thickness (y_O), height (z_O)
    mu_static: 0.8                 # the plain faces
    mu_kinetic: 0.6
    kinetic_ratio: 0.75            # mu_k / mu_s on the features (default mu_kinetic/mu_static)
    resolution_m: 0.005            # continuous features: strips of at most this width
    features:                      # applied in order; a later one overrides an earlier one
      - {kind: strip, x_min_m: 0.02, x_max_m: 0.035, mu_static: 0.35}
      - {kind: ramp, x_min_m: -0.15, x_max_m: 0.15, mu_start: 0.6, mu_end: 0.9}
      - {kind: gaussian, centre_m: 0.035, sd_m: 0.02, depth: 0.5}  # mu - depth exp(...)
    thickness_x_m: [-0.15, 0.15]   # optional piecewise-linear thickness t(x_O)
    thickness_m: [0.055, 0.045]

The features' kinds: ``strip`` sets ``mu_static`` on ``[x_min_m, x_max_m)`` (a label, a
tape, a rubber patch: sharp edges); ``ramp`` sets ``mu_s`` linear from ``mu_start`` at
``x_min_m`` to ``mu_end`` at ``x_max_m``; ``gaussian`` subtracts ``depth exp(-(x - centre)^2
/ (2 sd^2))`` over ``centre +- half_width_sd sd`` (a spray deposit; ``depth < 0`` is a
bump).  Continuous features are cut into strips (``strips`` of a gaussian, else of at
most ``resolution_m``) that each carry the profile's exact mean over them, rounded to
1e-3, so the sidecar's piecewise-constant ``mu_s(x)`` is what the simulated world has.
"""

import dataclasses as dc
import itertools
import math
import os
from pathlib import Path

import numpy as np
from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed

from affordance._datafile import atomic_write_text
from affordance.station.objects import FrictionPatch, ObjectSpec

__all__ = [
    "FEATURE_KINDS",
    "FrictionProfile",
    "ProfileError",
    "ProfileFeature",
    "load_profile",
    "profile_files",
    "profile_patches",
    "profile_spec",
    "write_object",
]

FEATURE_KINDS = ("strip", "ramp", "gaussian")
_NAN = float("nan")
_ROUND = 3  # coefficients in 1e-3 steps
_EDGE_DIGITS = 6  # strip edges in micrometres
_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(16)
#: Plausible combined coefficients of a grasp face (paper, cardboard, tape, rubber).
MU_RANGE = (0.05, 1.8)


class ProfileError(ValueError):
    """A friction profile that cannot be made into an object; names the file and field."""


@dc.dataclass
class ProfileFeature:
    """One change of the grasp faces' friction along ``x_O`` (see the module doc).

    Fields a kind does not use stay NaN.  ``kinetic_ratio`` (NaN: the profile's) is
    ``mu_k / mu_s`` on the feature.
    """

    kind: str = ""
    x_min_m: float = _NAN
    x_max_m: float = _NAN
    mu_static: float = _NAN
    mu_start: float = _NAN
    mu_end: float = _NAN
    centre_m: float = _NAN
    sd_m: float = _NAN
    depth: float = _NAN
    half_width_sd: float = 2.5
    strips: int = 0
    kinetic_ratio: float = _NAN

    def window(self) -> tuple[float, float]:
        """``[lo, hi)`` of ``x_O`` the feature changes (m)."""
        if self.kind == "gaussian":
            w = self.half_width_sd * self.sd_m
            return self.centre_m - w, self.centre_m + w
        return self.x_min_m, self.x_max_m

    def apply(self, x: np.ndarray, mu: np.ndarray) -> np.ndarray:
        """``mu_s`` after this feature at points ``x`` (the profile before it is ``mu``)."""
        lo, hi = self.window()
        inside = (x >= lo) & (x < hi)
        if self.kind == "strip":
            new = np.full_like(mu, self.mu_static)
        elif self.kind == "ramp":
            new = self.mu_start + (self.mu_end - self.mu_start) * (x - lo) / (hi - lo)
        else:
            new = mu - self.depth * np.exp(-0.5 * ((x - self.centre_m) / self.sd_m) ** 2)
        return np.where(inside, new, mu)


@dc.dataclass
class FrictionProfile:
    """A box-shaped object defined by its friction profile (see the module doc).

    ``kinetic_ratio`` NaN means ``mu_kinetic / mu_static``; ``color`` is the SDF visual's
    RGBA (empty: a cardboard brown); ``reference_pad_mu`` the pads the combined
    coefficients refer to (the left hand's, 1.0).
    """

    name: str = ""
    mass_kg: float = 0.0
    size_m: list[float] = dc.field(default_factory=lambda: [0.0, 0.0, 0.0])
    mu_static: float = 0.0
    mu_kinetic: float = 0.0
    kinetic_ratio: float = _NAN
    resolution_m: float = 0.005
    features: list[ProfileFeature] = dc.field(default_factory=list)
    thickness_x_m: list[float] = dc.field(default_factory=list)
    thickness_m: list[float] = dc.field(default_factory=list)
    reference_pad_mu: float = 1.0
    color: list[float] = dc.field(default_factory=list)
    description: str = ""

    @property
    def ratio(self) -> float:
        """``mu_k / mu_s`` of the features."""
        if math.isfinite(self.kinetic_ratio):
            return float(self.kinetic_ratio)
        return round(self.mu_kinetic / self.mu_static, 12)  # 0.6 / 0.8 is 0.75, not 0.7499..

    def mu_static_at(self, x) -> np.ndarray:
        """The profile's continuous ``mu_s(x)`` (before it is laid down as strips)."""
        x = np.asarray(x, dtype=float)
        mu = np.full(x.shape, float(self.mu_static))
        for feature in self.features:
            mu = feature.apply(x, mu)
        return mu

    def validate(self, where: str = "profile") -> "FrictionProfile":
        """Raise :class:`ProfileError` naming ``where`` and the field; return self."""
        _check_profile(self, where)
        return self


def _fail(where: str, field: str, message: str):
    raise ProfileError(f"{where}: {field}: {message}")


def _finite(where, field, value, lo=-math.inf, hi=math.inf) -> None:
    ok = isinstance(value, int | float) and not isinstance(value, bool)
    if not ok or not math.isfinite(value) or not lo <= value <= hi:
        _fail(where, field, f"expected a finite number in [{lo:g}, {hi:g}], got {value!r}")


def _check_profile(p: FrictionProfile, where: str) -> None:
    if not p.name or not p.name.replace("_", "").isalnum():
        _fail(where, "name", f"expected a name of letters, digits and _, got {p.name!r}")
    _finite(where, "mass_kg", p.mass_kg, 1e-3, 10.0)
    if len(p.size_m) != 3:
        _fail(where, "size_m", f"expected [length, thickness, height], got {p.size_m!r}")
    for i, s in enumerate(p.size_m):
        _finite(where, f"size_m[{i}]", s, 0.01, 1.0)
    _finite(where, "mu_static", p.mu_static, *MU_RANGE)
    _finite(where, "mu_kinetic", p.mu_kinetic, 0.0, p.mu_static)
    if not math.isnan(p.kinetic_ratio):
        _finite(where, "kinetic_ratio", p.kinetic_ratio, 0.0, 1.0)
    _finite(where, "resolution_m", p.resolution_m, 5e-4, 0.05)
    half = p.size_m[0] / 2
    for i, feature in enumerate(p.features):
        _check_feature(feature, f"{where}: features[{i}]", half)
    lo, hi = float(np.min(p.mu_static_at(_grid(p)))), float(np.max(p.mu_static_at(_grid(p))))
    if lo < MU_RANGE[0] or hi > MU_RANGE[1]:
        _fail(where, "features", f"mu_s ranges over [{lo:.3g}, {hi:.3g}], outside {MU_RANGE}")
    if len(p.thickness_x_m) != len(p.thickness_m):
        _fail(where, "thickness_m", "thickness_x_m and thickness_m must have the same length")
    if p.thickness_m:
        if np.any(np.diff(p.thickness_x_m) <= 0):
            _fail(where, "thickness_x_m", "must be strictly increasing")
        for i, t in enumerate(p.thickness_m):
            _finite(where, f"thickness_m[{i}]", t, 0.01, p.size_m[1])
        if not math.isclose(max(p.thickness_m), p.size_m[1], abs_tol=1e-9):
            _fail(where, "size_m[1]", "must be the largest thickness of thickness_m")
    if len(p.color) not in (0, 4):
        _fail(where, "color", f"expected [r, g, b, a] or nothing, got {p.color!r}")


def _check_feature(f: ProfileFeature, where: str, half: float) -> None:
    if f.kind not in FEATURE_KINDS:
        _fail(where, "kind", f"expected one of {FEATURE_KINDS}, got {f.kind!r}")
    if f.kind == "gaussian":
        _finite(where, "centre_m", f.centre_m, -half, half)
        _finite(where, "sd_m", f.sd_m, 1e-4, half)
        _finite(where, "depth", f.depth, -MU_RANGE[1], MU_RANGE[1])
        _finite(where, "half_width_sd", f.half_width_sd, 0.5, 10.0)
        if isinstance(f.strips, bool) or not isinstance(f.strips, int) or f.strips < 0:
            _fail(where, "strips", f"expected a non-negative integer, got {f.strips!r}")
    else:
        _finite(where, "x_min_m", f.x_min_m, -half, half)
        _finite(where, "x_max_m", f.x_max_m, -half, half)
        if not f.x_min_m < f.x_max_m:
            _fail(where, "x_max_m", f"must exceed x_min_m, got [{f.x_min_m}, {f.x_max_m}]")
    if f.kind == "strip":
        _finite(where, "mu_static", f.mu_static, *MU_RANGE)
    if f.kind == "ramp":
        _finite(where, "mu_start", f.mu_start, *MU_RANGE)
        _finite(where, "mu_end", f.mu_end, *MU_RANGE)
    if not math.isnan(f.kinetic_ratio):
        _finite(where, "kinetic_ratio", f.kinetic_ratio, 0.0, 1.0)


def _grid(p: FrictionProfile) -> np.ndarray:
    half = p.size_m[0] / 2
    return np.linspace(-half, half, 2001)[:-1]


# ------------------------------------------------------------------------------ strips
def _cell_edges(p: FrictionProfile) -> list[float]:
    """Every strip edge: object ends, feature windows, gaussian strips, resolution cuts."""
    half = p.size_m[0] / 2
    edges = {-half, half}
    for f in p.features:
        lo, hi = (min(max(e, -half), half) for e in f.window())
        edges |= {lo, hi}
        if f.kind == "gaussian" and f.strips > 0:
            lo_w, hi_w = f.window()
            cuts = np.round(np.linspace(lo_w, hi_w, f.strips + 1), _EDGE_DIGITS)
            edges |= {float(c) for c in cuts if -half <= c <= half}
    edges |= {x for x in p.thickness_x_m if -half < x < half}
    out = sorted(edges)
    cells = [out[0]]
    for a, b in itertools.pairwise(out):
        n = 1
        if _continuous(p, a, b):
            n = max(1, math.ceil((b - a) / p.resolution_m - 1e-9))
        cells += [float(np.round(a + (b - a) * k / n, _EDGE_DIGITS)) for k in range(1, n)]
        cells.append(b)
    return cells


def _covering(p: FrictionProfile, a: float, b: float) -> list[ProfileFeature]:
    mid = 0.5 * (a + b)
    return [f for f in p.features if f.window()[0] <= mid < f.window()[1]]


def _continuous(p: FrictionProfile, a: float, b: float) -> bool:
    """Whether a continuous feature (a ramp, a gaussian without fixed strips) after the last
    strip covering ``[a, b)`` shapes it (a strip makes it constant again)."""
    smooth = False
    for f in _covering(p, a, b):
        smooth = f.kind == "ramp" or (f.kind == "gaussian" and (smooth or f.strips == 0))
    return smooth


def _cell_mean(p: FrictionProfile, a: float, b: float) -> float:
    x = a + (b - a) * (_NODES + 1.0) / 2.0
    return float(np.sum(_WEIGHTS * p.mu_static_at(x)) / 2.0)


def profile_patches(p: FrictionProfile) -> list[FrictionPatch]:
    """The profile as strips ``strip_0 ..`` covering both grasp faces end to end.

    A strip no feature touches has the plain faces' ``(mu_static, mu_kinetic)``; any
    other carries the profile's mean ``mu_s`` over it (16-point Gauss-Legendre, exact for
    strips and ramps, ~1e-12 for a gaussian) rounded to 1e-3, and ``mu_k = r mu_s``
    with ``r`` the last covering feature's ``kinetic_ratio`` (else the profile's).
    """
    edges = _cell_edges(p)
    out = []
    for i, (a, b) in enumerate(itertools.pairwise(edges)):
        covering = _covering(p, a, b)
        if not covering:
            mu_s, mu_k = float(p.mu_static), float(p.mu_kinetic)
        else:
            mu_s = round(_cell_mean(p, a, b), _ROUND)
            r = covering[-1].kinetic_ratio
            mu_k = round((r if math.isfinite(r) else p.ratio) * mu_s, _ROUND)
        out.append(FrictionPatch(f"strip_{i}", a, b, mu_s, mu_k))
    return out


def profile_spec(p: FrictionProfile) -> ObjectSpec:
    """The object's sidecar (ground truth) for its SDF ``<name>.sdf``.

    A profile without features or thickness profile is a plain box (collision
    ``collision``); otherwise every face strip is a geometry of its own over a recessed
    ``core``.
    """
    plain = not p.features and not p.thickness_m
    return ObjectSpec(
        name=p.name,
        sdf=f"{p.name}.sdf",
        mass_kg=float(p.mass_kg),
        size_m=[float(s) for s in p.size_m],
        mu_static=float(p.mu_static),
        mu_kinetic=float(p.mu_kinetic),
        collision="collision" if plain else "core",
        patches=[] if plain else profile_patches(p),
        thickness_x_m=[float(x) for x in p.thickness_x_m],
        thickness_m=[float(t) for t in p.thickness_m],
        reference_pad_mu=float(p.reference_pad_mu),
        description=p.description,
    )


# ------------------------------------------------------------------------------ files
def load_profile(path: str | os.PathLike) -> FrictionProfile:
    """Read and validate a profile YAML; errors name the file and the field."""
    path = Path(path)
    if not path.is_file():
        raise ProfileError(f"{path}: no such friction profile file")
    try:
        profile = yaml_load_typed(schema=FrictionProfile, filename=str(path))
    except Exception as exc:  # yaml syntax, unknown keys, wrong types
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ProfileError(f"{path}: {first}") from None
    return profile.validate(str(path))


def profile_files(p: FrictionProfile) -> dict[str, str]:
    """``file name -> text`` of the object: ``<name>.sdf``, its strip meshes, the sidecar."""
    from affordance.station.objectgen import box_object_sdf, strip_box_files

    spec = profile_spec(p)
    color = tuple(p.color) if p.color else (0.75, 0.6, 0.4, 1.0)
    if not spec.patches:
        files = {f"{p.name}.sdf": box_object_sdf(spec, color)}
    else:
        files = strip_box_files(spec, color)
    files[f"{p.name}.yaml"] = sidecar_text(spec)
    return files


def sidecar_text(spec: ObjectSpec) -> str:
    """The sidecar YAML of ``spec`` with its generated-file header."""
    return (
        "# Generated by affordance.station.modelgen: ground truth of the object (see\n"
        "# affordance.station.objects.ObjectSpec and drake_models/README.md).\n"
        + yaml_dump_typed(spec, schema=ObjectSpec)
    )


def write_object(p: FrictionProfile, out_dir: str | os.PathLike) -> list[Path]:
    """Write :func:`profile_files` into ``out_dir`` (atomically each); return the paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, text in profile_files(p).items():
        path = out / name
        atomic_write_text(path, text)
        paths.append(path)
    return paths
