"""GROUND TRUTH slip limits of the simulated world, from the station's own contact patch.

The object model's analytic limits (:meth:`ObjectSpec.ground_truth_f_slip_N`,
``tau_slip = 2 (8/15) mu_s a f_n``) integrate the paraboloid pressure of a *continuous*
hydroelastic sphere.  The station's pads are tetrahedral meshes (:class:`SpherePad`, level 2
by default): Drake's contact patch is a set of polygons (tet ∩ face triangle) and its
discrete solvers put one contact point per polygon, at its centroid ``c_i`` with the normal
force ``p(c_i) A_i``.  The slip limits of the simulated world are therefore the sums

    f_slip(x)   = sum_pads sum_i w_i,             w_i = mu_s(x + r_x,i) p_i A_i,
    tau_slip(x) = min_c sum_pads sum_i w_i |r_i - c|,

with ``r_i`` the polygon centroid's offset from the grasp axis ``x_H`` (through H, the
grasp centre, as the procedures measure the torque ``t_x`` in H) and ``r_x,i`` its part
along the object's length ``x_O``.  ``tau_slip`` is the limit of a pure twist: the object
turns about the point ``c`` where the friction forces cancel (the ``w``-weighted
geometric median of the contact points), which is H on a face of one coefficient and
moves off-centre, lowering the limit by up to ~0.5 %, where ``mu_s`` varies across the
patch (the simulator's own torsional slips there are 0.4-0.9 % below the sum about H).
The polygonal patch has its pressure concentrated slightly nearer the centre than the
paraboloid (the inscribed polyhedron's facets are flatter than the sphere), so
``tau_slip`` is ~6 % below the analytic formula while ``sum p A = f_n`` holds exactly: see
``tests/test_station_truth.py``.

A grasp face of uniform thickness makes the patch (polygons, areas, pressures, offsets) the
same wherever along ``x_O`` the grasp is; only ``mu_s`` under it changes.  So one static
grasp per grip force (:func:`affordance.procedures.contact_patch.measure_contact_patch`,
~1 s, cached: an experiment in the episode's own scene) gives the truth on any
grid of poses (:func:`simulated_slip_limits`, pure numpy).  Polygons are assigned the
coefficient at their centroid, except those that straddle a friction edge: these are cut
there, as Drake clips them at each friction geometry's boundary, one point per piece with the
polygon's linear pressure at the piece's centroid.

Validation only: a learner may not use it.
"""

from __future__ import annotations

import dataclasses as dc
import itertools
import math

import numpy as np
import pandas as pd

from affordance._validation import as_finite, as_positive
from affordance.sim.pads import SpherePad
from affordance.station.layout import EDGE_MARGIN_M

__all__ = [
    "ContactPatch",
    "PatchesAlong",
    "default_patch_pose",
    "simulated_slip_limits",
]


@dc.dataclass(frozen=True)
class ContactPatch:
    """The hydroelastic contact polygons of both left pads in a static grasp.

    Attributes
    ----------
    object_name : str
        The object (shipped name or sidecar path).
    grip_force_N : float
        Commanded grip force of the left hand.
    pad : SpherePad
        The pads' model (mesh level from ``resolution_hint_m``).
    pose_x_m : float
        ``^O x_H`` of the grasp where the patch was measured.
    time_s : float
        Simulated time of the measurement.
    pad_index : ndarray of int, shape (n,)
        Which pad (0: finger_a, 1: finger_b) each polygon belongs to.
    r_x_m : ndarray, shape (n,)
        Polygon centroid's offset from H along ``x_O``.
    lever_m : ndarray, shape (n,)
        Polygon centroid's distance from the grasp axis ``x_H``.
    area_m2, pressure_Pa : ndarray, shape (n,)
        Polygon area and the pressure at its centroid.
    solver_normal_force_N : tuple of float
        Each pad's normal force from the contact results (the solver's), for comparison
        with ``sum p A``.
    v_m : ndarray, shape (n,)
        Polygon centroid's in-plane offset normal to ``x_O`` (``lever = hypot(r_x, v)``).
    pressure_gradient_Pa_m : ndarray, shape (n, 2)
        In-plane gradient ``(dp/du, dp/dv)`` of the (linear) pressure over each polygon.
    vertex_offsets : ndarray of int, shape (n + 1,)
        Polygon ``i``'s vertices are ``vertices_m[vertex_offsets[i]:vertex_offsets[i + 1]]``.
    vertices_m : ndarray, shape (m, 2)
        Polygon vertices ``(u, v)`` in the patch plane (u along ``x_O``, from the axis).
    wedge_along_N, wedge_across_N : float
        The pads' net *normal* force on the object (``sum p A n``) along the sliding
        direction ``y_H`` and across it in the slip plane (``z_H``), N: zero between
        parallel faces; on a tapered object the tilted faces squeeze it towards its thick
        end, and a slide's load is the friction limit plus that push
        (:func:`simulated_slip_limits`).
    """

    object_name: str
    grip_force_N: float
    pad: SpherePad
    pose_x_m: float
    time_s: float
    pad_index: np.ndarray
    r_x_m: np.ndarray
    lever_m: np.ndarray
    area_m2: np.ndarray
    pressure_Pa: np.ndarray
    solver_normal_force_N: tuple[float, ...]
    v_m: np.ndarray
    pressure_gradient_Pa_m: np.ndarray
    vertex_offsets: np.ndarray
    vertices_m: np.ndarray
    wedge_along_N: float = 0.0
    wedge_across_N: float = 0.0

    @property
    def normal_force_N(self) -> np.ndarray:
        """``sum p A`` of each pad, shape (2,)."""
        w = self.pressure_Pa * self.area_m2
        return np.array([w[self.pad_index == k].sum() for k in (0, 1)])

    def summary(self) -> dict:
        """Where it was measured and what it holds (for a report), JSON-ready."""
        return {"pose_x_m": self.pose_x_m, "n_polygons": int(self.area_m2.size),
                "normal_force_N": self.normal_force_N.tolist(),
                "wedge_along_N": self.wedge_along_N,
                "pad_resolution_hint_m": self.pad.resolution_hint_m}  # fmt: skip

    @property
    def contact_radius_m(self) -> float:
        """Largest polygon-centroid lever (a lower bound of the patch radius)."""
        return float(self.lever_m.max())

    def to_pandas(self) -> pd.DataFrame:
        """One row per polygon: ``pad, r_x_m, lever_m, area_m2, pressure_Pa``."""
        return pd.DataFrame(
            {
                "pad": self.pad_index,
                "r_x_m": self.r_x_m,
                "lever_m": self.lever_m,
                "area_m2": self.area_m2,
                "pressure_Pa": self.pressure_Pa,
            }
        )


def default_patch_pose(spec) -> float:
    """A pose ``^O x_H`` (m) whose patch lies on one friction segment, where the right
    gripper fits: the middle of the widest friction segment."""
    half = spec.length_m / 2
    lo, hi = -half + 0.085, half - EDGE_MARGIN_M  # right gripper >= 7 cm away, on the face
    edges, _ = spec._segments(kinetic=False)
    best, best_room = 0.5 * (lo + hi), -math.inf
    for a, b in itertools.pairwise(edges):
        x = min(max(0.5 * (a + b), lo), hi)
        room = min(x - a, b - x)
        if room > best_room:
            best, best_room = x, room
    return float(best)


@dc.dataclass(frozen=True)
class PatchesAlong:
    """Contact patches measured at knot poses along ``x_O``, for an object whose patch
    depends on the pose (a varying thickness tilts the faces and changes the squeeze).

    ``patches``: one :class:`ContactPatch` per knot, in increasing ``pose_x_m``, all at
    one grip force and pad.  :func:`simulated_slip_limits` evaluates a pose with the two
    knots around it and interpolates linearly (beyond the knots: the nearest one).
    """

    patches: tuple[ContactPatch, ...]

    @property
    def knots_x_m(self) -> np.ndarray:
        return np.array([p.pose_x_m for p in self.patches])

    @property
    def grip_force_N(self) -> float:
        return self.patches[0].grip_force_N

    def summary(self) -> dict:
        """Each knot's :meth:`ContactPatch.summary`, as lists, JSON-ready."""
        rows = [p.summary() for p in self.patches]
        return {k: [r[k] for r in rows] for k in rows[0]}


def simulated_slip_limits(spec, x_m, grip_force_N: float, patch, *, twist: str = "free"):
    """Slip limits of the simulated world at the grasp poses ``x_m`` (GROUND TRUTH).

    ``f_slip(x) = |L + P_y, P_z|`` with the friction limit ``L = sum_i w_i``,
    ``w_i = mu_s(x + r_x,i) p_i A_i`` over both pads' polygons (see the module docstring),
    and ``P`` the pads' net normal push in the slip plane (``wedge_along_N``,
    ``wedge_across_N``: zero between parallel faces; a slide along ``y_H`` towards a
    taper's thin end carries ``L`` less the squeeze towards the thick end).
    ``tau_slip(x) = min_c sum_i w_i |r_i - c|``, the limit of a pure twist (no net force;
    :func:`_twist_limit`), which is ``sum_i w_i |r_i|`` about H on a face of one
    coefficient; ``twist="H"``: that sum about H on any face (a twist about H held by a
    stiff arm, an upper bound).  ``mu_s`` from ``spec`` (:meth:`ObjectSpec.mu_static_at`),
    evaluated at the polygon centroid's ``x_O`` (clipped to the object's length).

    Parameters
    ----------
    spec : ObjectSpec
        The object (its friction profile).
    x_m : float or array_like
        Grasp positions ``^O x_H``, m.
    grip_force_N : float
        Must equal ``patch.grip_force_N`` (the patch depends on it).
    patch : ContactPatch or PatchesAlong
        From :func:`~affordance.procedures.contact_patch.measure_contact_patch` for this
        object and grip (uniform thickness), or :func:`~affordance.procedures.contact_patch.
        measure_contact_patches` (any object; required for a varying thickness).

    Returns
    -------
    (f_slip_N, tau_slip_Nm) : float or ndarray each
    """
    if twist not in ("free", "H"):
        raise ValueError(f"twist must be 'free' or 'H', got {twist!r}")
    x = as_finite("x_m", x_m)
    g = float(as_positive("grip_force_N", grip_force_N))
    if not math.isclose(g, patch.grip_force_N, rel_tol=1e-9):
        raise ValueError(
            f"grip_force_N {g!r} differs from the patch's {patch.grip_force_N!r} N; measure "
            "the patch at this grip force (measure_contact_patch)"
        )
    if isinstance(patch, ContactPatch) and spec.thickness_m and np.ptp(spec.thickness_m) > 0:
        raise ValueError(
            f"object {spec.name!r} has a varying thickness; its patch depends on the pose "
            "(measure it along the poses: measure_contact_patches)"
        )
    half = spec.length_m / 2
    if np.any(np.abs(x) > half + 1e-12):
        raise ValueError(f"x_m must be within +-{half!r} m (the object's length), got {x!r}")
    xs = np.atleast_1d(x).astype(float)
    if isinstance(patch, ContactPatch):
        f, tau = _limits(spec, xs, patch, twist)
    else:
        f, tau = _interpolated(spec, xs, patch, twist)
    if x.ndim == 0:
        return float(f[0]), float(tau[0])
    return f.reshape(x.shape), tau.reshape(x.shape)


def _interpolated(spec, xs: np.ndarray, along: PatchesAlong, twist: str):
    """Each pose from the two knots' patches around it, linearly (the nearest beyond)."""
    knots = along.knots_x_m
    if knots.size == 1:
        return _limits(spec, xs, along.patches[0], twist)
    hi = np.clip(np.searchsorted(knots, xs), 1, knots.size - 1)
    t = np.clip((xs - knots[hi - 1]) / (knots[hi] - knots[hi - 1]), 0.0, 1.0)
    f, tau = np.zeros(xs.size), np.zeros(xs.size)
    for k, patch in enumerate(along.patches):
        weight = np.where(hi - 1 == k, 1.0 - t, 0.0) + np.where(hi == k, t, 0.0)
        use = weight > 0.0
        if use.any():
            fk, tk = _limits(spec, xs[use], patch, twist)
            f[use] += weight[use] * fk
            tau[use] += weight[use] * tk
    return f, tau


def _limits(spec, xs: np.ndarray, patch: ContactPatch, twist: str):
    half = spec.length_m / 2
    edges, mus = spec._segments(kinetic=False)
    f, tau = np.empty(xs.size), np.empty(xs.size)
    u_range = _u_range(patch)  # pose-independent: once
    for j, xj in enumerate(xs):
        u_mu = np.clip(xj + patch.r_x_m, -half, half) - xj
        r, w = _quadrature(patch, edges[1:-1] - xj, mus, u_mu, u_range)
        f[j] = math.hypot(float(w.sum()) + patch.wedge_along_N, patch.wedge_across_N)
        tau[j] = _twist_limit(r, w) if twist == "free" else float(w @ np.hypot(r[:, 0], r[:, 1]))
    return f, tau


def _quadrature(patch: ContactPatch, cut: np.ndarray, mus: np.ndarray, u_mu: np.ndarray,
                u_range: tuple[np.ndarray, np.ndarray] | None = None):  # fmt: skip
    """Contact points ``r`` (n, 2) in the grasp plane (``u`` along ``x_O``, ``v``) and their
    friction limits ``w = mu_s p A`` (n,): one per polygon at its centroid, or, for a
    polygon that straddles a friction edge ``u = cut``, one per piece (as Drake clips a
    pad's polygons at each friction geometry's boundary) at the piece's centroid with the
    pressure of the polygon's plane.  ``u_mu``: where each centroid reads ``mu_s``;
    ``u_range``: each polygon's lowest and highest ``u`` (:func:`_u_range`)."""
    u_lo, u_hi = _u_range(patch) if u_range is None else u_range
    crossing = np.searchsorted(cut, u_lo, side="right") != np.searchsorted(cut, u_hi)
    whole = ~crossing
    m = mus[np.searchsorted(cut, u_mu, side="right")]
    r = [np.stack([patch.r_x_m[whole], patch.v_m[whole]], axis=1)]
    w = [m[whole] * (patch.pressure_Pa * patch.area_m2)[whole]]
    for i in np.flatnonzero(crossing):
        ri, wi = _clipped(patch, i, cut, mus)
        r.append(ri)
        w.append(wi)
    return np.concatenate(r), np.concatenate(w)


def _u_range(patch: ContactPatch) -> tuple[np.ndarray, np.ndarray]:
    """Each polygon's lowest and highest ``u`` (along ``x_O``)."""
    u, starts = patch.vertices_m[:, 0], patch.vertex_offsets[:-1]
    return np.minimum.reduceat(u, starts), np.maximum.reduceat(u, starts)


def _twist_limit(r: np.ndarray, w: np.ndarray, tol_m: float = 1e-12) -> float:
    """Torque limit of a pure twist (no net force): ``min_c sum_i w_i |r_i - c|``.

    A patch of friction limits ``w_i`` at ``r_i`` twisted without a net force turns about
    the point ``c`` where the friction forces ``w_i (r_i - c) / |r_i - c|`` sum to zero:
    the ``w``-weighted geometric median (Weiszfeld's iteration), which minimizes the
    torque.  A symmetric patch on one coefficient turns about its centre, ``sum w |r|``;
    where ``mu_s`` varies across the patch (the varnish band's flanks) the centre moves
    towards the grippier side and the limit is lower (~1 % there).

    >>> r = np.array([[-1.0, 0.0], [1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    >>> _twist_limit(r, np.ones(4))  # symmetric: about the centre
    4.0
    >>> round(_twist_limit(r, np.array([1.0, 3.0, 1.0, 1.0])), 6)  # pinned at the heavy point
    4.828427
    """
    c = (w @ r) / w.sum()
    for _ in range(200):
        d = np.maximum(np.hypot(*(r - c).T), 1e-15)
        c_new = ((w / d) @ r) / np.sum(w / d)
        done = np.hypot(*(c_new - c)) < tol_m
        c = c_new
        if done:
            break
    return float(w @ np.hypot(*(r - c).T))


def _clipped(patch: ContactPatch, i: int, cut: np.ndarray, mus: np.ndarray):
    """Points (k, 2) and limits (k,) of polygon ``i`` cut at the mu edges ``u = cut``."""
    poly = patch.vertices_m[patch.vertex_offsets[i] : patch.vertex_offsets[i + 1]]
    c0 = np.array([patch.r_x_m[i], patch.v_m[i]])
    g = patch.pressure_gradient_Pa_m[i]
    bounds = np.concatenate([[-np.inf], cut, [np.inf]])
    pts, lim = [], []
    for k, mu in enumerate(mus):
        lo, hi = bounds[k], bounds[k + 1]
        if hi <= poly[:, 0].min() or lo >= poly[:, 0].max():
            continue
        piece = _clip_halfplane(_clip_halfplane(poly, lo, +1.0), hi, -1.0)
        area, c = _area_centroid(piece)
        if area <= 0.0:
            continue
        pts.append(c)
        lim.append(mu * (patch.pressure_Pa[i] + g @ (c - c0)) * area)
    return np.array(pts).reshape(-1, 2), np.array(lim)


def _clip_halfplane(poly: np.ndarray, u0: float, sign: float) -> np.ndarray:
    """The part of a convex polygon with ``sign * (u - u0) >= 0`` (Sutherland-Hodgman)."""
    if not np.isfinite(u0) or poly.shape[0] == 0:
        return poly
    d = sign * (poly[:, 0] - u0)
    out = []
    for k in range(poly.shape[0]):
        a, b, da, db = poly[k - 1], poly[k], d[k - 1], d[k]
        if da >= 0.0:
            if db < 0.0:
                out.append(a + (b - a) * (da / (da - db)))
        elif db >= 0.0:
            out.append(a + (b - a) * (da / (da - db)))
        if db >= 0.0:
            out.append(b)
    return np.array(out).reshape(-1, 2)


def _area_centroid(poly: np.ndarray) -> tuple[float, np.ndarray]:
    """Area and centroid of a simple polygon (shoelace)."""
    if poly.shape[0] < 3:
        return 0.0, np.zeros(2)
    x, y = poly[:, 0], poly[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    a2 = cross.sum()
    if abs(a2) < 1e-300:
        return 0.0, np.zeros(2)
    c = np.array([((x + xn) * cross).sum(), ((y + yn) * cross).sum()]) / (3.0 * a2)
    return abs(a2) / 2.0, c
