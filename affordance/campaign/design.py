"""Expand a campaign's designs into episodes, each with its own derived seed.

Every episode gets ``seed = H(campaign seed, episode id)`` (the first 8 bytes of a SHA-256,
stable across Python versions and machines), so an episode's randomness does not depend on
which other episodes run, in what order, or on how many processes: the same campaign seed
gives the same dataset.
"""

from __future__ import annotations

import hashlib
import itertools
import math

import numpy as np
from scipy.stats import qmc

from affordance.campaign.config import (
    POSE_FIELDS,
    CampaignConfig,
    CampaignConfigError,
    DesignConfig,
)
from affordance.procedures.spec import EpisodeSpec
from affordance.station.layout import EDGE_MARGIN_M, left_pose_range

__all__ = [
    "EDGE_MARGIN_M",
    "EpisodeSpec",
    "derive_seed",
    "expand_design",
    "grasp_limits",
    "reachable_pose_range",
]


def derive_seed(campaign_seed: int, episode_id: str) -> int:
    """Stable 63-bit seed of an episode.

    >>> derive_seed(0, "sliding-000") == derive_seed(0, "sliding-000")
    True
    >>> derive_seed(0, "sliding-000") != derive_seed(1, "sliding-000")
    True
    """
    digest = hashlib.sha256(f"{int(campaign_seed)}:{episode_id}".encode()).digest()
    return int.from_bytes(digest[:8], "little") >> 1


def grasp_limits(length_m: float, height_m: float) -> dict[str, tuple[float, float]]:
    """Admissible pose ranges on an object of the given length (x_O) and height (z_O)."""
    hx = max(0.0, 0.5 * length_m - EDGE_MARGIN_M)
    hy = max(0.0, 0.5 * height_m - EDGE_MARGIN_M)
    return {"pose_x_m": (-hx, hx), "pose_y_m": (-hy, hy), "pose_angle_rad": (-math.pi, math.pi)}


def reachable_pose_range(spec) -> tuple[float, float]:
    """The grasp poses ``^O x_H`` (m) an object affords the left hand beside the holding
    right gripper (:func:`affordance.station.layout.left_pose_range`)."""
    return left_pose_range(spec)


def _axis_points(values, n: int) -> np.ndarray:
    if len(values) == 1:
        return np.array([values[0]])
    return np.linspace(values[0], values[1], n)


def _dims(design: DesignConfig, default_grip: float, limits) -> dict:
    dims = {}
    for name in (*POSE_FIELDS, "grip_force_N"):
        v = getattr(design, name)
        if v is None:
            v = (
                (default_grip,)
                if name == "grip_force_N"
                else (limits[name] if name == "pose_x_m" else (0.0,))
            )
        dims[name] = tuple(float(x) for x in v)
    return dims


def _points(design: DesignConfig, dims: dict, rng_seed: int) -> list[dict]:
    names = list(dims)
    if design.layout == "list":
        lengths = {len(v) for v in dims.values() if len(v) > 1}
        if len(lengths) > 1:
            raise CampaignConfigError(
                f"design {design.procedure}: list layout needs equal-length lists, got {lengths}"
            )
        n = lengths.pop() if lengths else 1
        return [{k: (v[i] if len(v) > 1 else v[0]) for k, v in dims.items()} for i in range(n)]
    ranged = [k for k in names if len(dims[k]) == 2 and dims[k][0] != dims[k][1]]
    if design.layout == "grid":
        per = max(2, round(design.count ** (1.0 / max(1, len(ranged))))) if ranged else 1
        if len(ranged) == 1:
            per = design.count
        axes = {
            k: (_axis_points(dims[k], per) if k in ranged else np.array([dims[k][0]]))
            for k in names
        }
        return [dict(zip(names, combo, strict=True)) for combo in itertools.product(*axes.values())]
    # random: a seeded Latin hypercube over the ranged dimensions
    if not ranged:
        return [{k: v[0] for k, v in dims.items()} for _ in range(design.count)]
    sampler = qmc.LatinHypercube(d=len(ranged), seed=np.random.default_rng(rng_seed))
    u = sampler.random(design.count)
    out = []
    for row in u:
        p = {k: dims[k][0] for k in names}
        for j, k in enumerate(ranged):
            lo, hi = dims[k]
            p[k] = lo + (hi - lo) * float(row[j])
        out.append(p)
    return out


def _avoid_gap(designs_x: list[np.ndarray]) -> float:
    """Clearance of test poses from training poses (m).

    A third of the finest spacing within one training design, but at most a quarter of
    the median spacing of all training poses together (interleaved grids, e.g. 14 sliding
    and 10 pushing poses over one range, leave little room between them), and never less
    than a third of the smallest spacing of all of them.
    """
    xs = np.unique(np.concatenate(designs_x))
    if xs.size < 2:
        return 0.0
    union = np.diff(xs)
    within = [np.min(np.diff(np.unique(x))) for x in designs_x if np.unique(x).size > 1]
    finest = min(within) if within else float(np.median(union))
    return float(max(np.min(union) / 3.0, min(finest / 3.0, np.median(union) / 4.0)))


def _avoid(points: list[dict], designs_x: list[np.ndarray], dims: dict, seed: int) -> list[dict]:
    """Move test poses off the training grid (at least :func:`_avoid_gap` from it)."""
    if not designs_x or np.unique(np.concatenate(designs_x)).size < 2:
        return points
    xs = np.unique(np.concatenate(designs_x))
    gap = _avoid_gap(designs_x)
    lo, hi = dims["pose_x_m"][0], dims["pose_x_m"][-1]
    rng = np.random.default_rng(seed)
    out = []
    for p in points:
        x = p["pose_x_m"]
        for _ in range(1000):
            if np.min(np.abs(xs - x)) >= gap:
                break
            x = float(rng.uniform(lo, hi))
        else:  # pragma: no cover - only with a pathological grid
            raise CampaignConfigError("test_push: cannot place test poses away from training poses")
        out.append({**p, "pose_x_m": x})
    return out


def expand_design(config: CampaignConfig, *, length_m: float, height_m: float) -> list[EpisodeSpec]:
    """All episodes of a campaign, validated against the object's size (m).

    Raises :class:`CampaignConfigError` naming the design and field when a pose lies off the
    grasp faces (closer than ``EDGE_MARGIN_M`` to an edge).
    """
    limits = grasp_limits(length_m, height_m)
    specs: list[EpisodeSpec] = []
    training_x: list[np.ndarray] = []  # the pose_x_m of each training design
    counters: dict[str, int] = {}
    for i, design in enumerate(config.designs):
        where = f"{config.source}: designs[{i}]"
        dims = _dims(design, config.grip_force_N, limits)
        for name in POSE_FIELDS:
            lo, hi = limits[name]
            bad = [v for v in dims[name] if not lo - 1e-12 <= v <= hi + 1e-12]
            if bad:
                raise CampaignConfigError(
                    f"{where}.{name}: pose {bad[0]!r} is outside the object (allowed "
                    f"[{lo:.4g}, {hi:.4g}] for a {length_m:g} m x {height_m:g} m grasp face)"
                )
        points = _points(design, dims, derive_seed(config.seed, f"design-{i}"))
        if design.avoid_training:
            points = _avoid(points, training_x, dims, derive_seed(config.seed, f"avoid-{i}"))
        elif design.procedure != "test_push":
            training_x.append(np.array([p["pose_x_m"] for p in points]))
        for p in points:
            k = counters.get(design.procedure, 0)
            counters[design.procedure] = k + 1
            eid = f"{design.procedure}-{k:03d}"
            specs.append(
                EpisodeSpec(
                    episode_id=eid,
                    procedure=design.procedure,
                    object=config.object,
                    pose_x_m=float(p["pose_x_m"]),
                    pose_y_m=float(p["pose_y_m"]),
                    pose_angle_rad=float(p["pose_angle_rad"]),
                    grip_force_N=float(p["grip_force_N"]),
                    seed=derive_seed(config.seed, eid),
                )
            )
    return specs
