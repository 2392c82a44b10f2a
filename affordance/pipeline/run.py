"""The main job: run a campaign, fit the GPs, build the affordance model, write the report.

Report folder layout (default ``report/``)::

    report/
      summary.json      calibration and run summary (see affordance.pipeline.report)
      model             the affordance model (affordance query --model report/model)
      tau_slip_rotating_gp.*   the rotating-trained tau_slip GP (consistency check)
      dataset/          the campaign's slip-event dataset (affordance.dataset.load)
      figures/          fig10_f_slip.png, fig11_tau_slip_pushing.png,
                        fig12_tau_slip_rotating.png, limit_surface.png, affordance_map.png
      replays/          with --replays: one offline Meshcat page per procedure and replays.json
                        (affordance.pipeline.replays; made from the dataset, kept by a refit)
      studies/          with --studies: the study notebooks run on this report, as offline
                        pages (affordance.pipeline.notebooks)
      REPORT.json       the completion marker, written last (affordance.pipeline.generation)
      index.html        the report page (affordance.pipeline.page), written after the marker;
                        ``affordance report DIR`` rebuilds it

The model, GP, figures and summary are one generation: staged in ``report/.next/`` and
renamed into place, the marker written last;
:func:`affordance.pipeline.generation.report_status` tells a reader whether the folder
holds a complete report (a killed run leaves it marked incomplete; rerun to finish it).

The same seed gives the same ``summary.json`` except for the timings (``wall_time_s`` and
``timing``): the campaign is deterministic per episode seed and every fit is seeded.  A rerun
into the same folder resumes the campaign (finished episodes are kept).
"""

from __future__ import annotations

import dataclasses as dc
import sys
import time
from collections.abc import Callable
from pathlib import Path

from affordance.campaign import named_campaign
from affordance.campaign.config import load_campaign_config
from affordance.campaign.runner import run_campaign
from affordance.campaign.synthetic import synthetic_episode
from affordance.dataset import load
from affordance.pipeline import figures as figs
from affordance.pipeline import report
from affordance.pipeline.adaptive import run_adaptive_campaign
from affordance.pipeline.fit import FitConfig, FitError, FitResult, fit_dataset
from affordance.pipeline.generation import ReportGeneration, mark_incomplete
from affordance.pipeline.notebooks import run_studies
from affordance.pipeline.page import write_index
from affordance.pipeline.replays import record_replays

__all__ = ["RunConfig", "RunResult", "campaign_config", "refit_report", "run_pipeline"]

TIMING_KEYS = ("wall_time_s", "timing")
"""Keys of ``summary.json`` that differ between two runs with the same seed."""


@dc.dataclass(frozen=True)
class RunConfig:
    """Settings of :func:`run_pipeline` (the ``affordance run`` options).

    ``dry_run``: episodes from :func:`affordance.campaign.synthetic.synthetic_episode` (the
    object's ground truth as ideal F/T signals, no simulation) instead of the Drake procedures.
    ``executor`` / ``address``: where the campaign's episodes run (``"local"`` or ``"ray"``
    and the Ray cluster, :func:`~affordance.campaign.runner.run_campaign`; default: the
    campaign config's ``executor:`` section).  ``design``: the packaged campaign without
    ``config_path``: ``"adaptive"`` (default, :mod:`affordance.pipeline.adaptive`) or
    ``"paper"`` ([Vina]'s fixed 14 / 10 / 10 / 10 design).  ``replays``: record one
    episode per procedure as an offline Meshcat page into ``replays/``
    (:mod:`affordance.pipeline.replays`; one more simulation each); refused for a dry run,
    which has no Drake scene.  ``studies``: then execute the study notebooks on the report
    into ``studies/*.html`` (:mod:`affordance.pipeline.notebooks`; smoke mode with ``smoke``).
    """

    out_dir: Path = Path("report")
    seed: int | None = None
    smoke: bool = False
    dry_run: bool = False
    workers: int | None = None
    config_path: Path | None = None
    progress: bool = True
    figures: bool = True
    fit: FitConfig = dc.field(default_factory=FitConfig)
    executor: str | None = None
    address: str | None = None
    design: str = "adaptive"
    replays: bool = False
    studies: bool = False


@dc.dataclass(frozen=True)
class RunResult:
    """What the main job produced: paths, the fitted model and the summary."""

    out_dir: Path
    summary_path: Path
    model_path: Path
    dataset_path: Path
    figures: tuple[Path, ...]
    summary: dict
    fit: FitResult

    def to_dict(self) -> dict:
        return {
            "out_dir": str(self.out_dir),
            "summary_path": str(self.summary_path),
            "model_path": str(self.model_path),
            "dataset_path": str(self.dataset_path),
            "figures": [str(p) for p in self.figures],
        }


def campaign_config(run: RunConfig):
    """The campaign of a run: ``--config`` YAML, else the default (smoke) one; ``--seed``."""
    if run.config_path is not None:
        config = load_campaign_config(run.config_path)
    else:
        config = named_campaign(run.design, smoke=run.smoke)
    if run.seed is not None:
        if isinstance(run.seed, bool) or not isinstance(run.seed, int) or run.seed < 0:
            raise ValueError(f"seed must be a non-negative integer, got {run.seed!r}")
        config = dc.replace(config, seed=int(run.seed))
    return config


def _say(progress: bool, message: str) -> None:
    if progress:
        print(f"[affordance run] {message}", file=sys.stderr, flush=True)


def _partial_summary(dataset_dir: Path, config, error: str, wall_time_s: float) -> dict:
    """What can be said of a campaign whose GPs cannot be fitted (the same top-level keys)."""
    events = load(dataset_dir).to_pandas()
    none = {"f_slip": None, "tau_slip": None}
    return report.sanitize(
        {
            "seed": config.seed,
            "error": error,
            "test_push_coverage": none,
            "ground_truth_coverage": none,
            "extraction_error": report.extraction_error(events),
            "consistency": {
                p: {"statistic": None, "flagged": None} for p in ("pushing", "rotating")
            },
            "episodes": report.episode_counts(events),
            "versions": report.versions(),
            "wall_time_s": wall_time_s,
        }
    )


def run_pipeline(run: RunConfig | None = None, *, campaign_fn: Callable | None = None) -> RunResult:
    """Run the whole job (see the module doc); returns a :class:`RunResult`.

    ``campaign_fn(config, out_dir, workers=, progress=[, episode_fn=, executor=, address=])``
    runs the campaign (default :func:`affordance.campaign.runner.run_campaign`).
    """
    run = RunConfig() if run is None else run
    if run.replays and run.dry_run:
        raise ValueError("replays need the simulation: a dry run has no Drake scene to record")
    t0 = time.perf_counter()
    config = campaign_config(run)
    out = Path(run.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    dataset_dir = out / "dataset"
    outcome = _campaign(run, config, _campaign_fn(run, config, campaign_fn), dataset_dir, t0)
    timing = {}
    if run.replays:  # before the page, which links them (timing.replays_s)
        t_rep = time.perf_counter()
        record_replays(dataset_dir, out, progress=lambda m: _say(run.progress, m))
        timing["replays_s"] = time.perf_counter() - t_rep
    t1 = time.perf_counter()
    fit = _fit_or_partial(run, config, dataset_dir, out, t0)
    campaign = _campaign_block(run, config, outcome)
    result = _save_and_report(fit, run, out, dataset_dir, campaign, t0, t1, timing)
    if run.studies:  # on the committed report; then the page again, linking them
        run_studies(out, smoke=run.smoke, progress=lambda m: _say(run.progress, m))
        write_index(out, result.summary)
    return result


def _campaign_fn(run: RunConfig, config, campaign_fn: Callable | None) -> Callable:
    """The given campaign function, else the adaptive or the fixed campaign of ``config``."""
    if campaign_fn is not None:
        return campaign_fn
    if config.adaptive is None:
        return run_campaign

    def adaptive(config, out_dir, **kw):
        return run_adaptive_campaign(config, out_dir, fit=run.fit, **kw)

    return adaptive


def _campaign(run: RunConfig, config, campaign_fn: Callable, dataset_dir: Path, t0: float):
    """Run the campaign into ``dataset_dir`` (synthetic episodes for a dry run)."""
    if config.adaptive is None:
        what = f"~{sum(d.count for d in config.designs)} episodes"
    else:
        what = f"adaptive, <= {config.adaptive.max_training_episodes} training episodes"
    _say(run.progress, f"campaign: object {config.object!r}, seed {config.seed}, {what} "
                       f"-> {dataset_dir}")  # fmt: skip
    kw = {}
    if run.dry_run:
        kw["episode_fn"] = synthetic_episode
    kw.update({k: v for k, v in (("executor", run.executor), ("address", run.address)) if v})
    outcome = campaign_fn(config, dataset_dir, workers=run.workers, progress=run.progress, **kw)
    _say(run.progress, f"campaign done in {time.perf_counter() - t0:.1f} s")
    return outcome


def _fit_or_partial(run: RunConfig, config, dataset_dir: Path, out: Path, t0: float):
    """The GPs of the dataset; if they cannot be fitted, a summary without a model is
    written (the report marked incomplete) and the :class:`FitError` raised names it."""
    _say(run.progress, "fitting the GPs")
    try:
        return fit_dataset(dataset_dir, run.fit)
    except FitError as exc:
        partial = _partial_summary(dataset_dir, config, str(exc), time.perf_counter() - t0)
        mark_incomplete(out)  # a summary without a model: never a complete report
        path = report.write_summary(partial, out / "summary.json")
        raise FitError(f"{exc} (campaign summary without a model: {path})") from None


def _campaign_block(run: RunConfig, config, outcome) -> dict:
    """The summary's ``campaign`` block (the adaptive rounds' record when there are some)."""
    campaign = {"object": config.object, "seed": config.seed, "smoke": bool(run.smoke),
                "dry_run": bool(run.dry_run),
                "design": "adaptive" if config.adaptive is not None else "fixed"}  # fmt: skip
    if config.adaptive is not None and hasattr(outcome, "to_dict"):
        campaign["adaptive"] = {k: v for k, v in outcome.to_dict().items()
                              if k not in ("dataset_path", "campaign")}  # fmt: skip
    return campaign


def _save_and_report(
    fit: FitResult,
    run: RunConfig,
    out: Path,
    dataset_dir: Path,
    campaign: dict,
    t0,
    t1,
    timing: dict | None = None,
) -> RunResult:
    """Model files, figures and ``summary.json`` of a fit (the second half of the job)."""
    gen = ReportGeneration(out)  # staged, then committed as one generation
    model_path = gen.final("model")
    fit.model.save(gen.path("model"))
    if fit.tau_slip_gp_rotating is not None:
        fit.tau_slip_gp_rotating.save(gen.path("tau_slip_rotating_gp"))
    t2 = time.perf_counter()
    _say(run.progress, f"fit done in {t2 - t1:.1f} s; writing the report")
    ds = load(dataset_dir)
    events = ds.to_pandas()
    spec = report.object_spec_for(events, ds.manifest)
    paths = _figures(fit, run, events, spec, ds.manifest, gen)
    t3 = time.perf_counter()
    timing = {
        "campaign_s": t1 - t0 - (timing or {}).get("replays_s", 0.0),
        "fit_s": t2 - t1,
        "report_s": t3 - t2,
        **(timing or {}),
    }
    campaign = {**campaign, "dataset_sha256": ds.manifest["event_table"]["sha256"]}
    summary = report.build_summary(
        fit,
        events,
        spec=spec,
        seed=campaign.get("seed"),
        wall_time_s=t3 - t0,
        extra={"campaign": campaign, "timing": timing},
        manifest=ds.manifest,
    )
    summary["timing"]["summary_s"] = time.perf_counter() - t3  # includes the truth's patch
    summary["wall_time_s"] = time.perf_counter() - t0
    report.write_summary(summary, gen.path("summary.json"))
    gen.record_dataset(dataset_dir, ds.manifest)
    gen.commit()
    summary_path = gen.final("summary.json")
    write_index(out, summary)  # a view of the generation, after it
    _say(run.progress, f"done in {t3 - t0:.1f} s: {summary_path}")
    return RunResult(
        out_dir=out,
        summary_path=summary_path,
        model_path=model_path,
        dataset_path=dataset_dir,
        figures=paths,
        summary=summary,
        fit=fit,
    )


def _figures(fit: FitResult, run: RunConfig, events, spec, manifest, gen) -> tuple[Path, ...]:
    """The report's figures, staged in ``gen`` (none with ``run.figures`` off); their final
    paths.  The truth curves are the simulated world's where its patch can be measured."""
    if not run.figures:
        return ()
    patch = None  # the simulated world's ground truth (measured once, cached)
    if spec is not None:
        try:
            patch = report.truth_patch(fit, spec, manifest)
        except (RuntimeError, ValueError):  # build_summary records why
            patch = None
    staged = figs.write_figures(fit, events, gen.path("figures"), spec=spec, patch=patch)
    return tuple(gen.final(str(p.relative_to(gen.stage))) for p in staged)


def refit_report(
    dataset_dir,
    out_dir,
    fit: FitConfig | None = None,
    *,
    figures: bool = True,
    progress: bool = False,
) -> RunResult:
    """Fit, model files, figures and ``summary.json`` from an existing dataset: no campaign.

    For a new fit setting on a finished campaign (``affordance run`` writes its dataset to
    ``report/dataset``) without simulating again; ``out_dir`` gets the same files as
    ``affordance run`` except the dataset, which stays in ``dataset_dir`` (``out_dir`` may be
    its parent).  The campaign block of the summary comes from the dataset's manifest
    (``smoke`` is ``None``: a manifest does not record it); ``timing.campaign_s`` is 0.
    """
    run = RunConfig(out_dir=Path(out_dir), progress=progress, figures=figures,
                    fit=FitConfig() if fit is None else fit)  # fmt: skip
    dataset_dir = Path(dataset_dir)
    t0 = time.perf_counter()
    manifest = load(dataset_dir).manifest
    config = ((manifest.get("campaign") or {}).get("config") or {}).get("campaign") or {}
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    fitted = fit_dataset(dataset_dir, run.fit)
    campaign = {"object": config.get("object"), "seed": config.get("seed"), "smoke": None,
                "dry_run": report.is_dry_run(manifest), "refit_of": str(dataset_dir)}  # fmt: skip
    return _save_and_report(fitted, run, out, dataset_dir, campaign, t0, t0)
