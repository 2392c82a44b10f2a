"""Where to grasp next: batched acquisition of grasp poses for the slip-bound GPs.

An adaptive campaign (:mod:`affordance.pipeline.adaptive`) fits one GP per training
procedure after each round and asks this module for the next ``batch`` poses.  The rule
targets what the stability boundary needs: the boundary is ``mean - 2 sigma`` of each GP
([Vina] Fig. 10), so a pose is worth a new episode where the *latent* band of its GP is
wide relative to the signal, ``2 sigma(x) / mean``, above the campaign's target.  Why the
posterior std, not integrated variance reduction or LOO residuals alone: the boundary is a
pointwise bound, so its worst pose is what limits every query there; with the noise level
bounded by what the sensor explains (:mod:`affordance.pipeline.noise`) an unresolved edge
cannot be called noise, ML-II shortens the length scale and the band between the poses
widens exactly where the edge is, so the std already carries the LOO residuals' message.
The band here is the part more episodes can narrow: the GP's systematic floor (the
procedure's calibrated bias and the sensor's gain error, common to every pose,
:mod:`affordance.pipeline.noise`) is left out of both the picks and the stopping target.

Batches are greedy and exact: a GP's posterior covariance does not depend on the values
still to be measured, so after each pick the candidates' covariance is updated by the
rank-one step of one more observation at that pose (with the GP's noise variance), and the
next pick sees the reduced band ("kriging believer" without the belief).  Picks go to the
procedure and pose with the largest ratio of band to target, so a batch is shared between
procedures by need.

A GP's band is only as good as its hyperparameters: one sampled pose inside a sticker gives
ML-II a bump whose width nothing pins down, and a stationary kernel that can follow the
sticker's edges is as unsure on the plain faces as at the edges.  So the batch first
bisects *edges*: the intervals beside a pose whose value departs from the straight line
through its neighbours by more than ``target_band`` of the signal (:func:`jumps`, a
model-free leave-one-out residual: zero on a ramp, large at a label's edge) get a pose at
their midpoint, as an experimenter would look for the edge, until the poses are ``2
min_spacing_m`` apart (the pads' patch, radius 5-7 mm at 10-25 N, averages the friction
over that scale, so finer poses tell little more).  Evidence in the data goes before the
model's own doubt: bands are picked once no edge is left.

With the fit's ``min_feature_m`` set, *gaps* come before edges and bands (a blind spot goes
before what the data show): an interval between neighbouring poses wider than
``min_feature + 2 a`` (:func:`affordance.pipeline.gpfit.max_pose_gap_m`) could hold a tape
or a label's strip that no pose's patch touched, which neither the data nor the band can
show (on a plain face the band is narrow everywhere); the widest such gap gets a pose, the
first of the fewest equally spaced ones that close it, until none is left.  The gaps are
those of sliding's and pushing's poses together: both integrate the same friction map, and
a feature one of them brushes is an edge the other's acquisition follows.

Procedures whose slip limits integrate the same friction map follow
each other's bands (:data:`COUPLING`): a sticker that the pushing grid hit and the sliding
grid missed draws sliding episodes too, and each such pick conditions both bands.
Everything is deterministic: ties go to the lower pose and to the
procedure first in ``TRAINING_PROCEDURES``.
"""

from __future__ import annotations

import dataclasses as dc
import math

import numpy as np
import pandas as pd

__all__ = [
    "COUPLING",
    "BandState",
    "Jump",
    "Pick",
    "band_state",
    "jumps",
    "next_batch",
    "uncertain_poses",
]


@dc.dataclass
class BandState:
    """One procedure's latent bands over the candidate poses (relative to their signals).

    ``x``: candidate poses (m), shape (m,); ``covs``: latent posterior covariances over them,
    each divided by its GP's ``level**2`` (shape (m, m)): the procedure's own GP first, then
    the GPs it shares structure with (see :func:`coupled`); ``noise_rel2``: each GP's
    ``(sigma_n / level)**2``; ``level``: the own GP's mean level (N or N m).
    """

    procedure: str
    x: np.ndarray
    covs: list
    noise_rel2: list
    level: float

    def band(self) -> np.ndarray:
        """``max over the GPs of 2 sigma(x) / level`` at every candidate, shape (m,)."""
        return np.max([2.0 * np.sqrt(np.maximum(np.diag(c), 0.0)) for c in self.covs], axis=0)

    def observe(self, j: int) -> None:
        """Condition every GP on one more noisy observation at candidate ``j`` (rank one)."""
        for cov, n2 in zip(self.covs, self.noise_rel2, strict=True):
            c = cov[:, j].copy()
            cov -= np.outer(c, c) / (c[j] + n2)

    def copy(self) -> BandState:
        return dc.replace(self, covs=[c.copy() for c in self.covs])


@dc.dataclass(frozen=True)
class Pick:
    """One acquired pose: ``procedure``, ``pose_x_m`` and its score (the band or the edge's
    relative jump) before the pick."""

    procedure: str
    pose_x_m: float
    band_before: float

    def to_dict(self) -> dict:
        return dc.asdict(self)


#: Which other procedures' GPs a procedure's acquisition also follows: sliding's f_slip and
#: pushing's tau_slip are integrals of the same friction map mu(x_O) over the pads' patch
#: ([Vina] Eqs. 2-3), so an edge one of them sees is an edge of the other; rotating's
#: tau_slip follows pushing's (the same quantity, checked against each other, Fig. 12).
COUPLING = {"sliding": ("pushing",), "pushing": ("sliding",), "rotating": ("pushing",)}


def _relative(gp, x: np.ndarray) -> tuple[np.ndarray, float, float]:
    mean, cov = gp.predict(x.reshape(-1, 1), return_cov=True, kind="latent")
    level = float(np.mean(np.abs(mean)))
    if not np.isfinite(level) or level <= 0.0:
        raise ValueError(f"a GP's mean level must be positive, got {level!r}")
    r = float(getattr(gp, "systematic_rel", 0.0))  # the floor: no episode narrows it
    cov = np.array(cov) - r * r * np.outer(mean, mean)
    return cov / level**2, level, float(gp.sigma_n_) ** 2 / level**2


def band_state(procedure: str, gps: dict, x_candidates) -> BandState:
    """The latent bands of ``gps[procedure]`` and of the GPs it is coupled with
    (:data:`COUPLING`, those present in ``gps``) over the candidate poses.

    A GP's ``level`` is the mean of its posterior mean over the candidates (the signal its
    band is relative to; a GP of a positive slip threshold has a positive level).
    """
    x = np.asarray(x_candidates, dtype=float).reshape(-1)
    cov, level, n2 = _relative(gps[procedure], x)
    covs, noise = [cov], [n2]
    for other in COUPLING.get(procedure, ()):
        if other in gps:
            c, _, n2_other = _relative(gps[other], x)
            covs.append(c)
            noise.append(n2_other)
    return BandState(procedure, x, covs, noise, level)


@dc.dataclass(frozen=True)
class Jump:
    """An interval between two neighbouring sampled poses of ``procedure`` next to a pose
    whose slip value departs from the straight line through its neighbours by ``jump_rel``
    of the signal level: an edge or a bend the poses do not resolve lies there."""

    procedure: str
    x_lo: float
    x_hi: float
    jump_rel: float

    @property
    def midpoint(self) -> float:
        return 0.5 * (self.x_lo + self.x_hi)


def jumps(procedure: str, x, y, level: float, min_spacing_m: float) -> list[Jump]:
    """The intervals to bisect (see :class:`Jump`): for each interior distinct pose
    (replicates averaged), ``r = |y_i - line(y_{i-1}, y_{i+1})(x_i)| / level``, the
    residual of the local linear interpolant (a model-free leave-one-out: zero on a ramp,
    large beside an edge); each interval wider than ``2 min_spacing_m`` gets the larger
    ``r`` of its two ends.

    >>> [round(j.jump_rel, 3) for j in jumps("sliding", [0.0, 0.04, 0.08], [40, 20, 40], 40.0,
    ...                                            0.004)]
    [0.5, 0.5]
    """
    x = np.round(np.asarray(x, dtype=float).reshape(-1), 9)
    y = np.asarray(y, dtype=float).reshape(-1)
    xs = np.unique(x)
    ys = np.array([float(np.mean(y[x == v])) for v in xs])
    r = np.zeros(xs.size)
    for i in range(1, xs.size - 1):
        t = (xs[i] - xs[i - 1]) / (xs[i + 1] - xs[i - 1])
        r[i] = abs(ys[i] - (ys[i - 1] + t * (ys[i + 1] - ys[i - 1]))) / level
    out = []
    for i in range(xs.size - 1):
        if xs[i + 1] - xs[i] > 2.0 * min_spacing_m:
            out.append(Jump(procedure, float(xs[i]), float(xs[i + 1]), float(max(r[i], r[i + 1]))))
    return out


def _best_band(states, target_band):
    best = None
    for k, s in enumerate(states):
        b = s.band()
        j = int(np.argmax(b))  # first (lowest pose) of ties
        if b[j] > target_band and (best is None or b[j] > best[2] + 1e-12):
            best = (k, j, float(b[j]))
    return best


def _best_jump(states, pending: dict, posed: dict, min_spacing_m: float, target_band: float):
    best = None
    for k, s in enumerate(states):
        for jmp in pending.get(s.procedure, ()):
            near = any(abs(jmp.midpoint - v) < min_spacing_m for v in posed[s.procedure])
            if (
                jmp.jump_rel > target_band
                and not near
                and (best is None or jmp.jump_rel > best[2] + 1e-12)
            ):
                best = (k, jmp, jmp.jump_rel)
    return best


def _widest_gap(gaps: dict, limit_m: float):
    best = None
    for p, intervals in gaps.items():
        for a, b in intervals:
            if b - a > limit_m and (best is None or b - a > best[2] + 1e-12):
                best = (p, (a, b), b - a)
    return best


def next_batch(
    states: list[BandState],
    batch: int,
    target_band: float,
    *,
    edges: dict | None = None,
    posed: dict | None = None,
    min_spacing_m: float = 0.004,
    gaps: dict | None = None,
    gap_limit_m: float = np.inf,
) -> list[Pick]:
    """Up to ``batch`` picks, greedily: gaps first, then edges, then the widest band (see
    the module doc); only scores above ``target_band`` are picked (an empty list: all
    resolved).

    ``edges``: ``procedure -> list of Jump`` each procedure should bisect (its own and its
    coupled procedures', :func:`jumps`); ``posed``: ``procedure -> sampled poses``, so an
    edge is not bisected where the procedure already has a pose within ``min_spacing_m``;
    ``gaps``: ``procedure -> list of (lo, hi)`` intervals between poses (m) that procedure
    is to close: each pick is the first of the fewest equally spaced poses that leave no
    interval wider than ``gap_limit_m`` (a gap pick's score is its width over the limit).
    """
    if batch < 0 or not target_band > 0.0:
        raise ValueError(f"need batch >= 0 and target_band > 0, got {batch!r}, {target_band!r}")
    states = [s.copy() for s in states]
    pending = {p: list(v) for p, v in (edges or {}).items()}
    posed = {s.procedure: list((posed or {}).get(s.procedure, ())) for s in states}
    open_gaps = {s.procedure: list((gaps or {}).get(s.procedure, ())) for s in states}
    index = {s.procedure: k for k, s in enumerate(states)}
    picks: list[Pick] = []
    for _ in range(int(batch)):
        gap = _widest_gap(open_gaps, gap_limit_m)
        edge = None if gap is not None else _best_jump(states, pending, posed, min_spacing_m,
                                                        target_band)  # fmt: skip
        band = _best_band(states, target_band) if edge is None and gap is None else None
        if band is None and edge is None and gap is None:
            break
        if edge is not None:
            k, jmp, score = edge
            pending[states[k].procedure].remove(jmp)
            x = jmp.midpoint
            j = int(np.argmin(np.abs(states[k].x - x)))
        elif gap is not None:  # the first of the fewest equally spaced poses that close it
            p, (a, b), width = gap
            n = math.ceil(width / gap_limit_m - 1e-9) - 1
            k, x, score = index[p], a + width / (n + 1), width / gap_limit_m
            open_gaps[p].remove((a, b))
            open_gaps[p].append((x, b))
            j = int(np.argmin(np.abs(states[k].x - x)))
        else:
            k, j, score = band
            x = float(states[k].x[j])
        picks.append(Pick(states[k].procedure, float(x), score))
        posed[states[k].procedure].append(float(x))
        states[k].observe(j)
    return picks


def uncertain_poses(
    x_candidates, band: np.ndarray, n: int, avoid_x, min_gap_m: float
) -> list[float]:
    """``n`` poses of largest ``band`` (any array over the candidates), each at least
    ``min_gap_m`` from the others and from ``avoid_x`` (the training poses): where a test
    push tells most about a bound the model is least sure of."""
    x = np.asarray(x_candidates, dtype=float)
    order = np.lexsort((x, -np.asarray(band, dtype=float)))
    taken = [float(v) for v in np.asarray(avoid_x, dtype=float).reshape(-1)]
    out: list[float] = []
    for j in order:
        if len(out) >= n:
            break
        if all(abs(x[j] - t) >= min_gap_m for t in taken):
            out.append(float(x[j]))
            taken.append(float(x[j]))
    return out


def picks_to_pandas(picks: list[Pick]) -> pd.DataFrame:
    """One row per pick."""
    return pd.DataFrame([p.to_dict() for p in picks], columns=["procedure", "pose_x_m",
                                                                 "band_before"])  # fmt: skip
