"""Objects of the station and their GROUND-TRUTH contact parameters (validation only).

Every object is an SDFormat model with one body (default ``"body"``) whose frame is the
object frame O: origin at the centre of its bounding box, ``x_O`` along its length (the
grasp-position feature ``^O x_H`` of [Vina] Eq. 7 is H's x coordinate in O), the grasp
faces at ``y_O = +-thickness / 2`` (the hand's grasp axis ``x_H`` is along ``+-y_O``) and
``z_O`` up.  Next to the SDF file a *sidecar* YAML (same stem, ``.yaml``) holds an
:class:`ObjectSpec`: mass, size, thickness profile, and the friction coefficients of the
grasp faces, possibly varying along ``x_O`` as a list of :class:`FrictionPatch` (each patch
is one collision geometry of the SDF covering ``x_min_m <= x < x_max_m`` on both grasp faces).

Friction coefficients in a sidecar are COMBINED pad/object coefficients (Drake combines a
pair as ``2 mu_1 mu_2 / (mu_1 + mu_2)``) for pads of coefficient ``reference_pad_mu`` (the
left hand's); the SDF stores the object's own coefficient that yields them
(:func:`affordance.sim.stick_slip.object_friction_for`), and these combined values are the
targets of :class:`affordance.sim.stick_slip.StickSlipFriction`.

Ground truth for a grasp by two sphere pads, each pressing with ``grip_force_N`` ([Vina]
Eqs. 2-3; the pressure is the paraboloid patch of a Drake hydroelastic sphere, see
:mod:`affordance.soft_contact`): on a face of uniform ``mu_s``, ``f_slip = 2 mu_s f_n`` and
``tau_slip = 2 (8/15) mu_s a f_n``; where the patch straddles patches of different ``mu_s``
both are the pressure-weighted integrals over the patch (:meth:`ObjectSpec.ground_truth_f_slip_N`).
"""

import dataclasses as dc
import itertools
import os
from functools import cache
from pathlib import Path

import numpy as np
from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed

from affordance._datafile import atomic_write_text
from affordance._validation import as_finite, as_nonnegative, as_positive
from affordance.soft_contact import hydroelastic_sphere_depth, hydroelastic_sphere_pressure
from affordance.station.hardware import LEFT_HAND
from affordance.station.models import package_path, resolve_url, url_for

__all__ = [
    "OBJECT_ALIASES",
    "FrictionPatch",
    "ObjectRef",
    "ObjectSpec",
    "get_object",
    "list_objects",
    "load_object_spec",
    "object_spec_for",
    "resolve_object_ref",
    "save_object_spec",
]


@dc.dataclass
class FrictionPatch:
    """A region ``x_min_m <= x_O < x_max_m`` of both grasp faces with its own friction.

    ``geometry`` is the name of the SDF collision geometry that carries it.
    """

    geometry: str = ""
    x_min_m: float = 0.0
    x_max_m: float = 0.0
    mu_static: float = 0.0
    mu_kinetic: float = 0.0


@dc.dataclass
class ObjectSpec:
    """Sidecar of an object model: geometry, inertia and ground-truth friction.

    Attributes
    ----------
    name : str
        Model name in the SDF and in the scenario (``object: {name: ...}``).
    sdf : str
        SDF file, relative to the sidecar's folder (or a ``package://`` URL).
    body : str
        The body whose frame is O.
    mass_kg, size_m
        Mass and bounding box ``[length (x_O), thickness (y_O), height (z_O)]``.
    mu_static, mu_kinetic
        Combined coefficients of the grasp faces outside every patch.
    collision : str
        Name of the collision geometry carrying ``mu_static`` / ``mu_kinetic``.
    patches : list of FrictionPatch
        Regions of the grasp faces with their own coefficients (may be empty).
    thickness_x_m, thickness_m
        Piecewise-linear thickness profile ``t(x_O)`` (empty: constant ``size_m[1]``).
    reference_pad_mu : float
        Coefficient of the pads the combined coefficients refer to.
    description : str
        Free text.
    """

    name: str = ""
    sdf: str = ""
    body: str = "body"
    mass_kg: float = 0.0
    size_m: list[float] = dc.field(default_factory=lambda: [0.0, 0.0, 0.0])
    mu_static: float = 0.0
    mu_kinetic: float = 0.0
    collision: str = "collision"
    patches: list[FrictionPatch] = dc.field(default_factory=list)
    thickness_x_m: list[float] = dc.field(default_factory=list)
    thickness_m: list[float] = dc.field(default_factory=list)
    reference_pad_mu: float = 1.0
    description: str = ""

    # ------------------------------------------------------------------ validation
    def validate(self) -> "ObjectSpec":
        """Raise ``ValueError`` naming the field if the spec is inconsistent; return self."""
        where = f"object {self.name!r}"
        if not self.name:
            raise ValueError(f"{where}: name must not be empty")
        try:
            as_positive("mass_kg", self.mass_kg)
            size = as_positive("size_m", self.size_m, ndim=1)
            if size.shape != (3,):
                raise ValueError(f"size_m must have 3 entries, got {list(self.size_m)!r}")
            for name in ("mu_static", "mu_kinetic", "reference_pad_mu"):
                as_nonnegative(name, getattr(self, name))
            half = size[0] / 2
            for i, p in enumerate(self.patches):
                if not (-half - 1e-12 <= p.x_min_m < p.x_max_m <= half + 1e-12):
                    raise ValueError(
                        f"patches[{i}] must satisfy -length/2 <= x_min_m < x_max_m <= length/2, "
                        f"got [{p.x_min_m!r}, {p.x_max_m!r}] for length {size[0]!r}"
                    )
                if p.mu_kinetic > p.mu_static:
                    raise ValueError(f"patches[{i}]: mu_kinetic must be <= mu_static")
            edges = sorted((p.x_min_m, p.x_max_m) for p in self.patches)
            for (_, hi), (lo, _) in itertools.pairwise(edges):
                if lo < hi - 1e-12:
                    raise ValueError(f"patches overlap at x = {lo!r} m")
            if len(self.thickness_x_m) != len(self.thickness_m):
                raise ValueError("thickness_x_m and thickness_m must have the same length")
            if self.thickness_m:
                as_positive("thickness_m", self.thickness_m)
                if np.any(np.diff(as_finite("thickness_x_m", self.thickness_x_m)) <= 0):
                    raise ValueError("thickness_x_m must be strictly increasing")
        except ValueError as exc:
            raise ValueError(f"{where}: {exc}") from None
        return self

    # ------------------------------------------------------------------ geometry
    @property
    def length_m(self) -> float:
        return float(self.size_m[0])

    @property
    def sdf_path(self) -> Path:
        """The SDF file on disk (``sdf`` is a ``package://`` URL or a path)."""
        if self.sdf.startswith("package://"):
            return Path(resolve_url(self.sdf))
        return Path(self.sdf)

    def _x(self, x_m) -> np.ndarray:
        x = as_finite("x_m", x_m)
        half = self.length_m / 2
        if np.any(np.abs(x) > half + 1e-12):
            raise ValueError(f"x_m must be within +-{half!r} m (the object's length), got {x!r}")
        return x

    def thickness_at(self, x_m):
        """Thickness ``t(x_O)`` in m (piecewise linear; constant if no profile).

        >>> ObjectSpec(name="b", mass_kg=1, size_m=[0.2, 0.05, 0.1]).thickness_at(0.0)
        0.05
        """
        x = self._x(x_m)
        if not self.thickness_m:
            out = np.full_like(x, float(self.size_m[1]))
        else:
            out = np.interp(x, self.thickness_x_m, self.thickness_m)
        return float(out) if out.ndim == 0 else out

    # ------------------------------------------------------------------ friction
    def _segments(self, kinetic: bool) -> tuple[np.ndarray, np.ndarray]:
        """Edges (n+1,) and coefficients (n,) of the piecewise-constant mu(x) on the faces."""
        half = self.length_m / 2
        base = self.mu_kinetic if kinetic else self.mu_static
        edges, mus, x = [-half], [], -half
        for p in sorted(self.patches, key=lambda p: p.x_min_m):
            if p.x_min_m > x:
                edges.append(p.x_min_m)
                mus.append(base)
            edges.append(p.x_max_m)
            mus.append(p.mu_kinetic if kinetic else p.mu_static)
            x = p.x_max_m
        if x < half:
            edges.append(half)
            mus.append(base)
        return np.asarray(edges), np.asarray(mus)

    def mu_static_at(self, x_m):
        """Combined static coefficient of the grasp faces at ``x_O = x_m`` (a point).

        >>> spec = ObjectSpec(name="b", mass_kg=1, size_m=[0.2, 0.05, 0.1], mu_static=0.8,
        ...     patches=[FrictionPatch("label", 0.0, 0.05, 0.3, 0.2)])
        >>> spec.mu_static_at([-0.05, 0.02, 0.08]).tolist()
        [0.8, 0.3, 0.8]
        """
        return self._mu_at(x_m, kinetic=False)

    def mu_kinetic_at(self, x_m):
        """Combined kinetic coefficient at ``x_O = x_m`` (see :meth:`mu_static_at`)."""
        return self._mu_at(x_m, kinetic=True)

    def _mu_at(self, x_m, *, kinetic: bool):
        x = self._x(x_m)
        edges, mus = self._segments(kinetic)
        i = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, mus.size - 1)
        out = mus[i]
        return float(out) if out.ndim == 0 else out

    def geometry_friction(self) -> dict[str, tuple[float, float]]:
        """``collision geometry name -> (mu_static, mu_kinetic)`` (combined coefficients)."""
        out = {self.collision: (self.mu_static, self.mu_kinetic)}
        out.update({p.geometry: (p.mu_static, p.mu_kinetic) for p in self.patches})
        return out

    def _patch_integrals(self, x_m, grip_force_N, pad) -> tuple[np.ndarray, np.ndarray]:
        """``(int mu p dA, int mu p rho dA)`` of one sphere pad's patch centred at x."""
        x = self._x(x_m)
        f = as_nonnegative("grip_force_N", grip_force_N)
        x, f = np.broadcast_arrays(x, f)
        d = np.asarray(hydroelastic_sphere_depth(f, pad.radius_m, pad.modulus_Pa))
        a = np.sqrt(np.maximum(2.0 * pad.radius_m * d - d * d, 0.0))
        edges, mus = self._segments(kinetic=False)
        nodes, weights = np.polynomial.legendre.leggauss(_QUADRATURE_NODES)
        force, torque = np.zeros(x.shape), np.zeros(x.shape)
        for idx in np.ndindex(x.shape):
            ai, fi = float(a[idx]), float(f[idx])
            if fi == 0.0:
                continue

            # the exact sphere's pressure E (1 - sqrt(rho^2 + h^2) / R), h = R - delta
            def p(rho2, depth=float(d[idx])):
                return hydroelastic_sphere_pressure(
                    np.sqrt(rho2), depth, pad.radius_m, pad.modulus_Pa
                )

            # slabs between the patch edges xi = a sin(phi); split at xi = 0 and eta = 0 where
            # the lever rho = hypot(xi, eta) has its kink; eta = b sin(psi), b^2 = a^2 - xi^2
            cuts = np.arcsin(np.clip((edges - x[idx]) / ai, -1.0, 1.0))
            for mu, lo, hi in zip(mus, cuts[:-1], cuts[1:], strict=True):
                for lo_, hi_ in ((lo, min(hi, 0.0)), (max(lo, 0.0), hi)):
                    if hi_ <= lo_:
                        continue
                    f_slab, t_slab = _slab(ai, p, lo_, hi_, nodes, weights)
                    force[idx] += mu * f_slab
                    torque[idx] += mu * t_slab
        return force, torque

    def ground_truth_f_slip_N(self, x_m, grip_force_N, *, pad=None, n_pads: int = 2):
        """Translational slip force of a grasp by ``n_pads`` sphere pads at ``x_O = x_m``.

        ``f_slip = sum over pads of int mu_s(x_O) p dA`` ([Vina] Eq. 2 integrated over the
        patch), ``= n_pads mu_s grip_force_N`` on a uniform face.  ``pad``: an
        :class:`affordance.sim.pads.SpherePad` (default: the left hand's).

        >>> spec = ObjectSpec(name="b", mass_kg=1, size_m=[0.2, 0.05, 0.1], mu_static=0.8)
        >>> round(spec.ground_truth_f_slip_N(0.0, 10.0), 9)
        16.0
        """
        f, _ = self._patch_integrals(x_m, grip_force_N, _pad(pad))
        out = n_pads * f
        return float(out) if out.ndim == 0 else out

    def ground_truth_tau_slip_Nm(self, x_m, grip_force_N, *, pad=None, n_pads: int = 2):
        """Torsional slip torque about ``x_H`` of a grasp by ``n_pads`` sphere pads.

        ``tau_slip = sum over pads of int mu_s(x_O) p rho dA`` about each patch centre, with
        the pressure of the finite-depth sphere
        (:func:`affordance.soft_contact.hydroelastic_sphere_pressure`); on a uniform face it is
        ``n_pads`` times ``hydroelastic_sphere_slip_torque(..., exact=True)``, 2.6 % (10 N)
        to 4.4 % (25 N) below the small-depth ``(8/15) mu_s a f_n`` ([Vina] Eq. 3 with
        exponent 5/4).

        >>> from affordance.soft_contact import hydroelastic_sphere_slip_torque
        >>> spec = ObjectSpec(name="b", mass_kg=1, size_m=[0.2, 0.05, 0.1], mu_static=0.8)
        >>> tau = spec.ground_truth_tau_slip_Nm(0.0, 10.0)
        >>> exact = hydroelastic_sphere_slip_torque(0.8, 10.0, 0.01, 1e6, exact=True)
        >>> bool(np.isclose(tau, 2 * exact, rtol=1e-9))
        True
        """
        _, t = self._patch_integrals(x_m, grip_force_N, _pad(pad))
        out = n_pads * t
        return float(out) if out.ndim == 0 else out


_QUADRATURE_NODES = 24


def _slab(a, p, phi_lo, phi_hi, nodes, weights) -> tuple[float, float]:
    """``(int p dA, int p rho dA)`` of a patch of radius a, pressure ``p(rho^2)``, over the slab
    ``a sin(phi_lo) <= xi <= a sin(phi_hi)`` by Gauss-Legendre in (phi, psi), psi split at 0."""
    phi = phi_lo + (phi_hi - phi_lo) * (nodes + 1.0) / 2.0
    w_phi = (phi_hi - phi_lo) / 2.0 * weights
    xi, b = a * np.sin(phi)[:, None], a * np.cos(phi)[:, None]
    f_sum = t_sum = 0.0
    for psi_lo, psi_hi in ((-0.5 * np.pi, 0.0), (0.0, 0.5 * np.pi)):
        psi = psi_lo + (psi_hi - psi_lo) * (nodes + 1.0) / 2.0
        w_psi = (psi_hi - psi_lo) / 2.0 * weights
        eta = b * np.sin(psi)[None, :]
        jac = b * b * np.cos(psi)[None, :]  # d(xi) d(eta) = a cos(phi) b cos(psi) dphi dpsi
        w = w_phi[:, None] * w_psi[None, :] * jac * p(xi * xi + eta * eta)
        f_sum += w.sum()
        t_sum += (w * np.hypot(xi, eta)).sum()
    return f_sum, t_sum


def _pad(pad):
    if pad is not None:
        return pad
    return LEFT_HAND.sphere_pad


# ---------------------------------------------------------------------- sidecar files
def load_object_spec(path: str | os.PathLike) -> ObjectSpec:
    """Load and validate a sidecar YAML; errors name the file.

    A relative ``sdf`` is resolved against the sidecar's folder: to a
    ``package://affordance_models/...`` URL inside the package, else to an absolute path.
    """
    path = Path(path)
    try:
        spec = yaml_load_typed(schema=ObjectSpec, filename=str(path))
    except FileNotFoundError:
        raise ValueError(f"{path}: object sidecar not found") from None
    except Exception as exc:  # yaml syntax, unknown keys, bad values
        raise ValueError(f"{path}: {exc}") from None
    if spec.sdf and "://" not in spec.sdf and not os.path.isabs(spec.sdf):
        spec.sdf = url_for(path.resolve().parent / spec.sdf)
    try:
        return spec.validate()
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None


def save_object_spec(spec: ObjectSpec, path: str | os.PathLike) -> None:
    """Write ``spec`` as a sidecar YAML (atomically: :func:`affordance._datafile.atomic_write`)."""
    atomic_write_text(Path(path), yaml_dump_typed(spec, schema=ObjectSpec))


@cache
def _catalog() -> dict[str, ObjectSpec]:
    out = {}
    for sidecar in sorted((package_path() / "objects").glob("*.yaml")):
        spec = load_object_spec(sidecar)
        out[spec.name] = spec
    return out


def list_objects() -> list[str]:
    """Names of the objects shipped in ``affordance_models/objects``."""
    return sorted(_catalog())


def get_object(name: str) -> ObjectSpec:
    """The shipped object ``name`` (a copy); unknown names raise ``ValueError``."""
    catalog = _catalog()
    if name not in catalog:
        raise ValueError(f"unknown object {name!r}; known objects: {', '.join(sorted(catalog))}")
    return dc.replace(catalog[name], patches=list(catalog[name].patches))


#: Short names of shipped objects that every command accepts (``box`` -> ``uniform_box``).
OBJECT_ALIASES = {
    "box": "uniform_box",
    "uniform": "uniform_box",
    "label": "label_box",
    "label_box_fast": "label_box",
    "cereal": "cereal_box",
}


@dc.dataclass(frozen=True)
class ObjectRef:
    """What a user's object reference resolved to.

    ``name``: the object's name (the sidecar's); ``spec``: its ground truth; ``sidecar``:
    the absolute path of your model's sidecar YAML (None for a shipped object);
    ``ref``: what was given.
    """

    ref: str
    name: str
    spec: ObjectSpec
    sidecar: Path | None

    def to_dict(self) -> dict:
        """JSON-ready record (a dataset manifest keeps it to find the ground truth again)."""
        return {"ref": self.ref, "name": self.name,
                "sidecar": None if self.sidecar is None else str(self.sidecar)}  # fmt: skip


def resolve_object_ref(ref, *, base_dir: str | os.PathLike | None = None) -> ObjectRef:
    """Resolve a shipped object name or the path of your model (sidecar ``.yaml``/``.yml``,
    or its ``.sdf`` with the sidecar of the same stem beside it).

    A relative path is taken relative to ``base_dir`` (e.g. the campaign YAML's folder), else
    to the working directory.  Raises ``ValueError`` naming the path it tried and why.

    >>> resolve_object_ref("label_box").sidecar is None
    True
    """
    if not isinstance(ref, str) or not ref.strip():
        raise ValueError(f"object: expected an object name or a path, got {ref!r}")
    name = OBJECT_ALIASES.get(ref, ref)
    if name in _catalog():
        return ObjectRef(ref, name, get_object(name), None)
    path = Path(ref).expanduser()
    if not path.is_absolute() and base_dir is not None:
        path = Path(base_dir) / path
    suffix = path.suffix.lower()
    if suffix not in (".yaml", ".yml", ".sdf"):
        raise ValueError(
            f"unknown object {ref!r}: neither a shipped object ({', '.join(sorted(_catalog()))}) "
            "nor the path of an object's sidecar .yaml or .sdf file"
        )
    if suffix == ".sdf":
        if not path.is_file():
            raise ValueError(f"object {ref!r}: tried {path.absolute()}: no such object model file")
        sidecar = path.with_suffix(".yaml")
        if not sidecar.is_file():
            raise ValueError(
                f"object {ref!r}: tried {sidecar.absolute()}: the sidecar of {path.name} "
                "(ground truth, size, friction; docs/OBJECTS.md) is missing"
            )
        path = sidecar
    elif not path.is_file():
        raise ValueError(f"object {ref!r}: tried {path.absolute()}: no such object sidecar file")
    path = path.resolve()
    spec = load_object_spec(path)
    return ObjectRef(ref, spec.name, spec, path)


def object_spec_for(ref: str) -> ObjectSpec:
    """A shipped object by name, or your own model by the path of its sidecar YAML (or of
    its SDF file, the sidecar next to it with the same stem); ``ValueError`` otherwise
    (:func:`resolve_object_ref` with the working directory as the base)."""
    return resolve_object_ref(ref).spec
