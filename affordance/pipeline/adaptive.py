"""Adaptive campaigns: the robot chooses where to grasp next (beyond [Vina]'s fixed grid).

[Vina] Sec. V-A collects its slip events on a fixed grid of grasp poses (14 sliding, 10
pushing, 10 rotating).  A grid fine enough for a label's sharp edge wastes episodes on a
uniform box, and one coarse enough for the box misses the label.  An adaptive campaign
(``adaptive:`` in the campaign YAML, :class:`~affordance.campaign.config.AdaptiveConfig`)
instead runs

1. **round 0**: a coarse grid per training procedure over the poses the object affords
   (:func:`~affordance.campaign.design.reachable_pose_range`), plus replicate episodes at
   a few of its poses, which measure the extraction noise (:mod:`affordance.pipeline.noise`);
2. **rounds 1, 2, ...**: fit the procedures' GPs exactly as the final fit does
   (:func:`affordance.pipeline.fit.fit_procedure_gps`) and run the batch of poses where the
   latent band is widest relative to its signal, after unresolved edges and gaps wide
   enough to hide a narrow feature (:func:`affordance.pipeline.acquisition.next_batch`),
   until no candidate pose's ``2 sigma / mean`` exceeds ``target_band`` and no gap is left
   (stopping rule: ``"target"``) or the training episodes reach ``max_training_episodes``
   (``"budget"``);
3. **test pushes**: ``uncertain_share`` of them at the poses where the two bounds are least
   sure (largest of the two relative bands, away from the training poses) and the rest at
   seeded random poses, so the self-check looks where the model could be wrong; both only
   where the grasp is predicted to hold the object's weight through the hand-over.

Every round is a pure function of the dataset so far and the config, the episodes' seeds
derive from the campaign seed and their ids (``<procedure>-<k>``, numbered in the order
they are planned), and each round is committed by the campaign runner before the next is
planned: the same seed gives the same dataset, and a rerun after ``kill -9`` recomputes the
rounds from the committed episodes, skips them and goes on where it stopped.  Each round's
batch goes through one :class:`~affordance.campaign.executor.Executor` (local processes or
a Ray cluster), opened once for the whole campaign.
"""

from __future__ import annotations

import contextlib
import dataclasses as dc
import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from affordance.campaign.config import TRAINING_PROCEDURES, CampaignConfig, CampaignConfigError
from affordance.campaign.design import EpisodeSpec, derive_seed, reachable_pose_range
from affordance.campaign.executor import Executor, open_executor
from affordance.campaign.object_check import object_ref
from affordance.campaign.runner import default_episode_fn, executor_choice, run_campaign
from affordance.dataset import load
from affordance.pipeline.acquisition import (
    Pick,
    band_state,
    jumps,
    next_batch,
    uncertain_poses,
)
from affordance.pipeline.fit import VALUE_COLUMNS, FitConfig, fit_procedure_gps
from affordance.pipeline.gpfit import max_pose_gap_m, pose_gaps

if TYPE_CHECKING:
    from affordance.campaign.runner import CampaignResult

__all__ = ["AdaptiveResult", "Round", "plan_initial", "run_adaptive_campaign"]

#: Candidate poses per metre of the pose range (one per millimetre).
CANDIDATES_PER_M = 1000


@dc.dataclass(frozen=True)
class Round:
    """One planning step: the widest relative band per procedure and the poses picked."""

    index: int
    n_training: int
    max_band: dict
    picks: tuple[Pick, ...]
    max_gap_m: dict = dc.field(default_factory=dict)

    def to_dict(self) -> dict:
        return {"index": self.index, "n_training": self.n_training, "max_band": self.max_band,
                "max_gap_m": self.max_gap_m,
                "picks": [p.to_dict() for p in self.picks]}  # fmt: skip


@dc.dataclass(frozen=True)
class AdaptiveResult:
    """What an adaptive campaign did: its rounds, why it stopped, what it ran.

    ``campaign``: the dataset's :class:`~affordance.campaign.runner.CampaignResult` over
    every round (episodes run, times and failures summed; the executor and its workers).
    """

    dataset_path: str
    pose_range_m: tuple[float, float]
    rounds: tuple[Round, ...]
    stopped: str
    n_training: int
    test_push_poses_m: tuple[float, ...]
    uncertain_test_push_poses_m: tuple[float, ...]
    campaign: CampaignResult | None = None

    def to_dict(self) -> dict:
        """Plain JSON types (``campaign`` as its own ``to_dict()``)."""
        d = {f.name: getattr(self, f.name) for f in dc.fields(self)}
        d["rounds"] = [r.to_dict() for r in self.rounds]
        d["campaign"] = None if self.campaign is None else self.campaign.to_dict()
        return d

    def to_pandas(self) -> pd.DataFrame:
        """One row per acquired pose: ``round, procedure, pose_x_m, band_before``."""
        rows = [{"round": r.index, **p.to_dict()} for r in self.rounds for p in r.picks]
        return pd.DataFrame(rows, columns=["round", "procedure", "pose_x_m", "band_before"])


class _Planner:
    """Numbers the episodes of each procedure in planning order (``issued``: their ids)."""

    def __init__(self, config: CampaignConfig, object_ref: str) -> None:
        self.config, self.object_ref = config, object_ref
        self.counts: dict[str, int] = {}
        self.issued: set[str] = set()

    def spec(self, procedure: str, pose_x_m: float) -> EpisodeSpec:
        k = self.counts.get(procedure, 0)
        self.counts[procedure] = k + 1
        eid = f"{procedure}-{k:03d}"
        self.issued.add(eid)
        return EpisodeSpec(
            episode_id=eid, procedure=procedure, object=self.object_ref,
            pose_x_m=float(pose_x_m), pose_y_m=0.0, pose_angle_rad=0.0,
            grip_force_N=float(self.config.grip_force_N),
            seed=derive_seed(self.config.seed, eid),
        )  # fmt: skip

    def n_training(self) -> int:
        return sum(self.counts.get(p, 0) for p in TRAINING_PROCEDURES)


def _replicate_indices(n: int, r: int) -> list[int]:
    """``r`` interior grid indices spread over ``n`` grid points (ends only if needed)."""
    if r <= 0:
        return []
    inner = list(range(1, n - 1)) or list(range(n))
    picks = np.linspace(0, len(inner) - 1, r + 2)[1:-1] if r < len(inner) else range(r)
    return [inner[round(i) % len(inner)] for i in picks]


def plan_initial(planner: _Planner, lo: float, hi: float) -> list[EpisodeSpec]:
    """Round 0: each procedure's coarse grid over ``[lo, hi]``, then its replicates."""
    cfg = planner.config.adaptive
    specs = []
    for proc in TRAINING_PROCEDURES:
        n = cfg.count("initial", proc)
        grid = np.linspace(lo, hi, n)
        specs += [planner.spec(proc, x) for x in grid]
        specs += [planner.spec(proc, grid[i]) for i in
                  _replicate_indices(n, cfg.count("replicates", proc))]  # fmt: skip
    return specs


def _candidates(lo: float, hi: float) -> np.ndarray:
    return np.linspace(lo, hi, max(21, round((hi - lo) * CANDIDATES_PER_M) + 1))


#: Edge bisection stops when poses are this close (m); see pipeline.acquisition.
MIN_SPACING_M = 0.004
#: Who bisects edges, and whose besides its own: sliding and pushing share the friction map;
#: rotating's GP only checks pushing's ([Vina] Fig. 12), so it takes band picks only.
EDGE_COUPLING = {"sliding": ("pushing",), "pushing": ("sliding",)}


def _edges(gps: dict, states, events) -> tuple[dict, dict]:
    """``(edges, posed)`` of every procedure (see :func:`~affordance.pipeline.acquisition.
    next_batch`) from the committed training events."""
    level = {s.procedure: s.level for s in states}
    own, posed = {}, {}
    for p in gps:
        # a censored bound is a value the slip limit exceeds: an edge up to it is an edge
        rows = events[(events["procedure"] == p) & events["status"].isin(("completed", "censored"))]
        x = rows["pose_x_m"].to_numpy(float)
        y = rows[VALUE_COLUMNS[p]].to_numpy(float)
        ok = np.isfinite(x) & np.isfinite(y)
        own[p] = jumps(p, x[ok], y[ok], level[p], MIN_SPACING_M) if p in EDGE_COUPLING else []
        posed[p] = events.loc[events["procedure"] == p, "pose_x_m"].to_numpy(float).tolist()
    edges = {p: [*own[p], *(j for q in EDGE_COUPLING.get(p, ()) if q in own for j in own[q])]
             for p in gps}  # fmt: skip
    return edges, posed


def _gaps(gps: dict, limit_m: float | None) -> dict:
    """The gaps wider than ``limit_m`` between sliding's and pushing's poses together
    (:func:`affordance.pipeline.gpfit.pose_gaps`; they see one friction map), each given to
    the one of the two whose own poses leave the wider gap there (sliding on a tie)."""
    procs = [p for p in EDGE_COUPLING if p in gps]
    if limit_m is None or not procs:
        return {}
    own = {p: np.unique(np.round(gps[p].X_train_[:, 0], 9)) for p in procs}
    out: dict = {p: [] for p in procs}
    for a, b in pose_gaps(np.concatenate(list(own.values())), limit_m):
        mid = 0.5 * (a + b)

        def width(p, mid=mid):
            x = own[p]
            lo, hi = x[x <= mid], x[x >= mid]
            return (hi.min() if hi.size else np.inf) - (lo.max() if lo.size else -np.inf)

        out[max(procs, key=lambda p: (width(p), p == "sliding"))].append((a, b))
    return out


def _plan_round(index: int, gps: dict, events, planner: _Planner, lo, hi,
                gap_limit_m: float | None) -> tuple[Round, list]:  # fmt: skip
    cfg = planner.config.adaptive
    x = _candidates(lo, hi)
    states = [band_state(p, gps, x) for p in TRAINING_PROCEDURES if p in gps]
    left = cfg.max_training_episodes - planner.n_training()
    edges, posed = _edges(gps, states, events)
    gaps = _gaps(gps, gap_limit_m)
    picks = next_batch(states, max(0, min(cfg.batch_size, left)), cfg.target_band,
                       edges=edges, posed=posed, min_spacing_m=MIN_SPACING_M, gaps=gaps,
                       gap_limit_m=np.inf if gap_limit_m is None else gap_limit_m)  # fmt: skip
    specs = [planner.spec(p.procedure, p.pose_x_m) for p in picks]
    bands = {s.procedure: float(np.max(s.band())) for s in states}
    widest = {p: max((b - a for a, b in g), default=0.0) for p, g in gaps.items()}
    return Round(index, planner.n_training(), bands, tuple(picks), widest), specs


#: A test push needs the grasp to hold the object's own weight through the hand-over: its
#: poses keep the weight's torque about x_H below this share of the tau_slip GP's mean.
WEIGHT_TORQUE_SHARE = 0.8


def _holds_weight(gps: dict, x: np.ndarray, mass_kg: float) -> np.ndarray:
    """Where the object's weight (at its frame's origin, the box's centre) twists the grasp
    by less than :data:`WEIGHT_TORQUE_SHARE` of the predicted slip torque."""
    if "pushing" not in gps:
        return np.ones(x.size, bool)
    tau = gps["pushing"].predict(x.reshape(-1, 1))
    return mass_kg * 9.81 * np.abs(x) <= WEIGHT_TORQUE_SHARE * tau


def _test_push_poses(gps: dict, config: CampaignConfig, lo, hi, training_x,
                     mass_kg: float) -> tuple[list, list]:  # fmt: skip
    """``(uncertain, random)`` test-push poses (see the module doc), where the grasp holds
    the object's weight (a push is a load on top of it; the robot knows the mass it holds)."""
    cfg = config.adaptive
    n = cfg.test_pushes
    n_unsure = round(n * cfg.uncertain_share)
    xs = np.unique(np.round(np.asarray(training_x, float), 9))
    gap = 0.25 * float(np.median(np.diff(xs))) if xs.size > 1 else 0.0
    x = _candidates(lo, hi)
    ok = _holds_weight(gps, x, mass_kg)
    if not ok.any():
        ok[:] = True  # nowhere holds: test where it is least bad rather than nowhere
    x = x[ok]
    bands = [band_state(p, gps, x).band() for p in ("sliding", "pushing") if p in gps]
    band = np.max(bands, axis=0) if bands else np.zeros_like(x)
    unsure = uncertain_poses(x, band, n_unsure, xs, gap)
    rng = np.random.default_rng(derive_seed(config.seed, "adaptive-test-pushes"))
    taken, out = [*xs.tolist(), *unsure], []
    for _ in range(1000 * max(n, 1)):
        if len(out) >= n - len(unsure):
            break
        v = float(x[rng.integers(x.size)])
        if all(abs(v - t) >= gap for t in taken):
            out.append(v)
            taken.append(v)
    return unsure, out


def _fit(dataset, fit_config, issued: set[str]):
    """The round's GPs from the episodes planned so far (``issued``): a resumed campaign
    finds later rounds' episodes committed too, and must plan as the uninterrupted run did."""

    events = load(dataset).to_pandas()
    events = events[events["episode_id"].isin(issued)].reset_index(drop=True)
    # the rounds fit with scikit-learn: the same ML-II objective as gpytorch (they agree to
    # ~1e-6), in a third of the time on these small problems; and from two starts (the
    # deterministic one and the design's sampling scale) instead of four: a round's GPs
    # only steer the next poses, the final fit searches as usual
    cfg = dc.replace(fit_config, backend="sklearn", n_restarts=min(fit_config.n_restarts, 1))
    return fit_procedure_gps(events, cfg, adequacy_check=False), events


def run_adaptive_campaign(
    config: CampaignConfig,
    out_dir,
    *,
    fit=None,
    workers: int | None = None,
    progress: bool = True,
    episode_fn=None,
    options=None,
    executor=None,
    address: str | None = None,
) -> AdaptiveResult:
    """Run (or resume) the adaptive campaign ``config`` into the dataset folder ``out_dir``.

    ``fit``: the :class:`~affordance.pipeline.fit.FitConfig` the rounds fit with (default
    the pipeline's); the other arguments are :func:`affordance.campaign.run_campaign`'s.
    Raises :class:`~affordance.campaign.config.CampaignConfigError` as the runner does, and
    for a config without an ``adaptive:`` section.
    """

    if not isinstance(config, CampaignConfig) or config.adaptive is None:
        raise CampaignConfigError(f"{getattr(config, 'source', config)}: no adaptive: section")
    fit = FitConfig() if fit is None else fit
    source = Path(config.source)
    ref = object_ref(config.object, base_dir=source.parent if source.is_file() else None)
    lo, hi = config.adaptive.pose_x_m or reachable_pose_range(ref.spec)
    _check_range(config, ref.spec, lo, hi)
    planner = _Planner(config, ref.name if ref.sidecar is None else str(ref.sidecar))
    gap_limit = None if fit.min_feature_m is None else max_pose_gap_m(
        config.grip_force_N, fit.min_feature_m)  # fmt: skip
    kw = {"workers": workers, "progress": progress, "episode_fn": episode_fn,
          "options": options, "address": address}  # fmt: skip
    results = []
    with _executor(config, executor, kw) as ex:

        def run(specs):
            results.append(run_campaign(config, out_dir, specs=specs, executor=ex, **kw))

        run(plan_initial(planner, lo, hi))
        rounds, stopped = [], "target"
        for index in range(1, 10_000):
            gps, events = _fit(out_dir, fit, planner.issued)
            r, specs = _plan_round(index, gps, events, planner, lo, hi, gap_limit)
            rounds.append(r)
            if not specs:
                left = config.adaptive.max_training_episodes - planner.n_training()
                unresolved = any(b > config.adaptive.target_band for b in r.max_band.values())
                unresolved |= any(g > 0.0 for g in r.max_gap_m.values())
                stopped = "budget" if left <= 0 and unresolved else "target"
                break
            run(specs)
        training_x = events.loc[events["procedure"].isin(TRAINING_PROCEDURES), "pose_x_m"]
        unsure, rand = _test_push_poses(gps, config, lo, hi, training_x, ref.spec.mass_kg)
        run([planner.spec("test_push", x) for x in [*unsure, *rand]])
    return AdaptiveResult(
        dataset_path=str(out_dir), pose_range_m=(float(lo), float(hi)), rounds=tuple(rounds),
        stopped=stopped, n_training=planner.n_training(),
        test_push_poses_m=tuple(float(v) for v in [*unsure, *rand]),
        uncertain_test_push_poses_m=tuple(float(v) for v in unsure),
        campaign=_summed(results, ex),
    )  # fmt: skip


def _summed(results: list, ex) -> CampaignResult:
    """The last run's dataset summary with every run's episodes and times summed."""
    last = results[-1]
    summed = ("n_run", "n_skipped", "wall_time_s", "episode_wall_time_s", "episode_cpu_time_s")
    total = {k: sum(getattr(r, k) for r in results) for k in summed}
    repaired = tuple(x for r in results for x in r.repaired)
    return dc.replace(last, **total, repaired=repaired,
                      workers=ex.slots, executor=ex.kind)  # fmt: skip


def _check_range(config: CampaignConfig, spec, lo: float, hi: float) -> None:
    a, b = reachable_pose_range(spec)
    if not (a - 1e-12 <= lo < hi <= b + 1e-12) or not math.isfinite(lo + hi):
        raise CampaignConfigError(
            f"{config.source}: adaptive.pose_x_m: [{lo:.4g}, {hi:.4g}] is not within the poses "
            f"the {spec.name} affords the left hand, [{a:.4g}, {b:.4g}] m"
        )


@contextlib.contextmanager
def _executor(config: CampaignConfig, executor, kw: dict):
    """One executor for every round (opened here unless the caller passed one)."""

    choice = executor_choice(config, executor, kw.pop("address"))
    if isinstance(choice, Executor):
        yield choice
        return
    fn = kw.get("episode_fn") or default_episode_fn()
    workers = kw.get("workers")
    workers = config.workers if workers is None else workers
    with open_executor(choice, fn, kw.get("options"), workers=workers) as ex:
        kw["episode_fn"] = fn
        yield ex
