"""The report page ``report/index.html``: what the robot learned, whether to trust it, why.

:func:`write_index` renders one self-contained, offline HTML page from a report folder
(``affordance run`` writes it; ``affordance report DIR`` rebuilds it after a refit or for
a folder from elsewhere): no script, no stylesheet or font from anywhere else; the figures
are the PNGs beside it (``figures/``), the Meshcat replays the standalone pages in
``replays/`` (:mod:`affordance.pipeline.replays`).  Sections: the object and campaign,
the verdict (:mod:`affordance.pipeline.verdict`: "safe to use between ...", "not
trustworthy near ..."), the figures ([Vina] Figs. 10-12 with the ground truth, the limit
surface, the affordance map), the calibration numbers, the episode table (from the
dataset, with the failures' reasons), the replays, the hyperparameters, versions and seed.

Every number is read from ``summary.json`` (and the event table for the episode list);
nothing is refitted.  The page is a view of the report's generation, not part of it
(:mod:`affordance.pipeline.generation`): it names the ``summary.json`` SHA-256 it was made
from and whether the folder was complete then, and is written atomically after the
generation is committed.
"""

from __future__ import annotations

import html
import json
import math
from pathlib import Path

from affordance.dataset import load
from affordance.dataset._io import atomic_write, sha256_file
from affordance.pipeline.generation import report_status
from affordance.pipeline.verdict import Statement, statements

__all__ = ["FIGURES", "INDEX", "load_summary", "render_index", "write_index"]

INDEX = "index.html"
"""The page's file name inside the report folder."""

FIGURES = (
    ("fig10_f_slip.png", "Force limit f_slip along the object ([Vina] Fig. 10)",
     "GP mean, its band (the lower edge is the safe limit), the sliding measurements, the "
     "test pushes and the ground truth (green)."),
    ("fig11_tau_slip_pushing.png", "Torque limit tau_slip learned by pushing (Fig. 11)",
     "The torque limit the model uses, with the test pushes' implied limits."),
    ("fig12_tau_slip_rotating.png", "Torque limit tau_slip learned by rotating (Fig. 12)",
     "The second, independent torque measurement: where it and Fig. 11 agree, the torque "
     "limit does not depend on how it was measured."),
    ("limit_surface.png", "Limit surface",
     "The combined pushes in the normalized load plane with the candidate surfaces: a "
     "load inside the surface holds."),
    ("affordance_map.png", "Affordance map",
     "Slip probability over grasp pose and load; the dashed line is the safe limit."),
)  # fmt: skip
"""``(file, title, caption)`` of every figure of ``figures/``, in page order."""

_CSS = """
body{font-family:system-ui,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;
color:#222;line-height:1.45}
h1{margin-bottom:.2em}h2{border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:2em}
table{border-collapse:collapse;margin:.5em 0;font-size:.92em}
td,th{border:1px solid #ccc;padding:.25em .6em;text-align:left;vertical-align:top}
th{background:#f3f3f3}.num{text-align:right;font-variant-numeric:tabular-nums}
.verdict li{margin:.35em 0;padding:.3em .6em;border-left:5px solid #999;list-style:none}
.verdict{padding-left:0}.ok{border-color:#2a8f3c!important;background:#eef8ef}
.warn{border-color:#d08a00!important;background:#fff6e0}
.bad{border-color:#c0262d!important;background:#fdeaea}.info{background:#f4f6f8}
figure{margin:1em 0}figure img{max-width:100%;border:1px solid #ddd}
figcaption{font-size:.9em;color:#555}.muted{color:#666;font-size:.9em}
.status-failed{color:#c0262d}.status-censored{color:#b07000}
"""


def _e(v) -> str:
    return html.escape("" if v is None else str(v), quote=True)


def _num(v, fmt: str = ".4g") -> str:
    if v is None:
        return "n/a"
    if isinstance(v, bool) or not isinstance(v, int | float):
        return _e(v)
    return format(v, fmt)


def _table(header, rows, num_cols=()) -> str:
    head = "".join(f"<th>{_e(h)}</th>" for h in header)
    body = []
    for row in rows:
        cells = []
        for i, v in enumerate(row):
            cls = ' class="num"' if i in num_cols else ""
            cells.append(f"<td{cls}>{v}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    return f"<table><tr>{head}</tr>{''.join(body)}</table>"


def load_summary(report_dir) -> dict:
    """``report_dir/summary.json`` as a dict; ``ValueError`` naming the file if it is missing
    or not a JSON object."""
    path = Path(report_dir) / "summary.json"
    if not path.is_file():
        raise ValueError(f"{path}: no summary.json (expected a report folder written by "
                         "affordance run, or give --data to fit a dataset first)")  # fmt: skip
    try:
        summary = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise ValueError(f"{path}: not readable JSON ({exc})") from None
    if not isinstance(summary, dict):
        raise ValueError(f"{path}: expected a JSON object, got {type(summary).__name__}")
    return summary


# ------------------------------------------------------------------------------ sections
def _header(s: dict, status) -> str:
    camp = s.get("campaign") or {}
    obj = s.get("object") or camp.get("object") or "unknown object"
    kind = "dry run (synthetic ideal-station signals, no simulation)" if camp.get("dry_run") \
        else "simulated campaign (Drake)"  # fmt: skip
    rows = [
        ("object", _e(obj)),
        (
            "campaign",
            _e(
                f"{kind}; design {camp.get('design', 'n/a')}"
                + ("; smoke (small)" if camp.get("smoke") else "")
            ),
        ),
        ("campaign seed", _e(s.get("seed"))),
        ("GP fit seed", _e(((s.get("model") or {}).get("fit") or {}).get("random_state"))),
        ("dataset", _e(camp.get("refit_of") or "dataset/ (in this folder)")),
        ("event table SHA-256", f"<code>{_e(camp.get('dataset_sha256'))}</code>"),
    ]
    ad = camp.get("adaptive")
    if ad:
        rows.append(("adaptive design", _e(f"{ad.get('n_training')} training episodes in "
                                           f"{len(ad.get('rounds') or [])} rounds, stopped at "
                                           f"the {ad.get('stopped')}")))  # fmt: skip
    state = "complete" if status.complete else f"INCOMPLETE: {status.reason}"
    rows.append(("report folder", _e(state)))
    body = "".join(f"<tr><th>{k}</th><td>{v}</td></tr>" for k, v in rows)
    return f"<h1>What the robot learned about {_e(obj)}</h1><table>{body}</table>"


def _verdict(found: list[Statement]) -> str:
    items = "".join(
        f'<li class="{s.level}" data-check="{_e(s.check)}"><b>{s.level.upper()}</b> '
        f"{_e(s.text)}</li>"
        for s in found
    )
    return ('<h2 id="trust">Can you trust it?</h2><p class="muted">Each line is one of the '
            "model's self-checks, worded from <code>summary.json</code>.</p>"
            f'<ul class="verdict">{items}</ul>')  # fmt: skip


def _figures(report_dir: Path) -> str:
    parts = ['<h2 id="figures">What it learned</h2>']
    shown = 0
    for name, title, caption in FIGURES:
        if not (report_dir / "figures" / name).is_file():
            continue
        shown += 1
        parts.append(f'<figure><img src="figures/{_e(name)}" alt="{_e(title)}">'
                     f"<figcaption><b>{_e(title)}.</b> {_e(caption)}</figcaption>"
                     "</figure>")  # fmt: skip
    if not shown:
        parts.append("<p>No figures in this report (the run was made without them).</p>")
    return "".join(parts)


def _calibration(s: dict) -> str:
    rows = []
    gtd = s.get("ground_truth_detail") or {}
    for key in ("f_slip", "tau_slip"):
        d = (gtd.get("detail") or {}).get(key) or {}
        rows.append([_e(key), _num(gtd.get(key), ".1%"), _num(d.get("observation_band"), ".1%"),
                     _num(d.get("above_lower_bound"), ".1%"), _num(d.get("rms_z_latent"), ".2f"),
                     _num(d.get("relative_band_width_to_mean"), ".1%"),
                     _num((s.get("test_push_coverage") or {}).get(key), ".1%")])  # fmt: skip
    table = _table(["limit", "truth in latent band", "in observation band", "above lower bound",
                    "RMS z (truth)", "band width / mean", "test pushes above bound"], rows,
                   num_cols=range(1, 7))  # fmt: skip
    loo = []
    for proc, d in sorted(((s.get("model") or {}).get("procedures") or {}).items()):
        a = d.get("adequacy") or {}
        loo.append([_e(proc), _e(d.get("kernel")), _num(a.get("loo_rms_z"), ".2f"),
                    _num(a.get("loo_max_abs_z"), ".2f"), _num(a.get("loo_chi2"), ".3g"),
                    _num(a.get("loo_chi2_limit"), ".3g"), _num(a.get("free_sigma_n"), ".3g"),
                    _num(a.get("noise_upper"), ".3g"),
                    "yes" if a.get("adequate") else "<b>no</b>"])  # fmt: skip
    loo_t = _table(["procedure", "kernel", "LOO RMS z", "LOO max |z|", "sum z^2", "limit",
                    "free sigma_n", "noise (99 % upper)", "adequate"], loo,
                   num_cols=range(2, 8))  # fmt: skip
    ex = s.get("extraction_error") or {}
    truth = gtd.get("truth") or gtd.get("reason") or "n/a"
    return ('<h2 id="calibration">Calibration numbers</h2>'
            f"<p>Ground truth: {_e(truth)} ({_num(gtd.get('n_grid'))} poses; band "
            f"k = {_num(gtd.get('k_sigma'))}).</p>{table}"
            "<h3>Leave-one-out and misfit check per procedure</h3>" + loo_t +
            f"<p>Extraction error of the slip values against the simulator: median "
            f"{_num(ex.get('median'), '.2%')}, max {_num(ex.get('max'), '.2%')} over "
            f"{_num(ex.get('n'))} episodes.</p>")  # fmt: skip


def _episodes(s: dict, events) -> str:
    ep = s.get("episodes") or {}
    per = ep.get("per_procedure") or {}
    rows = [[_e(p), str(c.get("completed", 0)), str(c.get("censored", 0)), str(c.get("failed", 0))]
            for p, c in sorted(per.items())]  # fmt: skip
    rows.append(["<b>all</b>", str(ep.get("completed", 0)), str(ep.get("censored", 0)),
                 str(ep.get("failed", 0))])  # fmt: skip
    parts = ['<h2 id="episodes">Episodes</h2>',
             _table(["procedure", "completed", "censored (held to the ceiling)", "failed"],
                    rows, num_cols=(1, 2, 3))]  # fmt: skip
    fails = ep.get("failures") or []
    if fails:
        parts.append("<h3>Failed episodes</h3>" + _table(
            ["episode", "reason"], [[_e(a), _e(b)] for a, b in fails]))  # fmt: skip
    if events is not None:
        parts.append("<h3>Every episode</h3>" + _event_table(events))
    else:
        parts.append('<p class="muted">The event table was not found beside this report.</p>')
    return "".join(parts)


def _event_table(events) -> str:
    def val(v, scale, fmt):
        return "" if v is None or (isinstance(v, float) and math.isnan(v)) else \
            format(float(v) * scale, fmt)  # fmt: skip

    rows = []
    for r in events.sort_values("episode_id").itertuples(index=False):
        status = str(r.status)
        reason = getattr(r, "failure_reason", None)
        rows.append([_e(r.episode_id), _e(r.procedure), val(r.pose_x_m, 1e3, ".1f"),
                     val(r.grip_force_N, 1.0, ".3g"), f'<span class="status-{_e(status)}">'
                     f"{_e(status)}</span>", val(r.f_slip_N, 1.0, ".3f"),
                     val(r.tau_slip_Nm, 1e3, ".2f"),
                     "" if not isinstance(reason, str) else _e(reason)])  # fmt: skip
    return _table(["episode", "procedure", "pose x [mm]", "grip [N]", "status", "f_slip [N]",
                   "tau_slip [mN m]", "failure reason"], rows,
                  num_cols=(2, 3, 5, 6))  # fmt: skip


def _replays(report_dir: Path, s: dict) -> str:
    parts = ['<h2 id="replays">Replays</h2>']
    index = report_dir / "replays" / "replays.json"
    listed = []
    if index.is_file():
        try:
            listed = json.loads(index.read_text(encoding="utf-8")).get("replays") or []
        except (OSError, ValueError, AttributeError):
            listed = []
    rows = [[f'<a href="replays/{_e(r["file"])}">{_e(r.get("procedure"))}</a>',
             _e(r.get("episode_id")), _e(r.get("status")),
             _num(r.get("pose_x_m") and 1e3 * r["pose_x_m"], ".1f"),
             _num(r.get("wall_time_s"), ".1f"),
             {True: "yes", False: "<b>no</b>"}.get(r.get("reproduced"), "n/a")]
            for r in listed if isinstance(r, dict) and (report_dir / "replays" /
                                                        str(r.get("file"))).is_file()]  # fmt: skip
    if rows:
        parts.append("<p>Meshcat recordings of one episode per procedure: each link is a "
                     "standalone page (drag to orbit, the animation panel replays).</p>"
                     + _table(["procedure", "episode", "status", "pose x [mm]",
                               "recording time [s]", "same slip value as the dataset"], rows,
                              num_cols=(3, 4)))  # fmt: skip
    elif (s.get("campaign") or {}).get("dry_run"):
        parts.append("<p>No replays: a dry run has no Drake scene (its episodes are "
                     "synthetic signals).</p>")  # fmt: skip
    else:
        parts.append("<p>No replays in this report (run with <code>--replays</code> to "
                     "record one episode per procedure).</p>")  # fmt: skip
    return "".join(parts)


def _studies(report_dir: Path) -> str:
    pages = sorted((report_dir / "studies").glob("*.html"))
    if not pages:
        return ('<h2 id="studies">Studies</h2><p>Not run for this report (<code>affordance '
                "run --studies</code> runs the study notebooks on it).</p>")  # fmt: skip
    items = "".join(f'<li><a href="studies/{_e(p.name)}">{_e(p.stem)}</a></li>' for p in pages)
    head = '<h2 id="studies">Studies</h2><p>The study notebooks, run on this report:</p>'
    return f"{head}<ul>{items}</ul>"


def _model(s: dict) -> str:
    m = s.get("model") or {}
    hp_rows = [[_e(name), _e(h.get("kernel")), _num(h.get("sigma_f")),
                _num((h.get("length_scale_m") or [None])[0]), _num(h.get("sigma_n")),
                _e(h.get("mean")), _num(h.get("n_train")), _e(h.get("warped")),
                _num(h.get("log_marginal_likelihood"))]
               for name, h in sorted((m.get("hyperparameters") or {}).items())]  # fmt: skip
    hp = _table(["GP", "kernel", "sigma_f", "length scale [m]", "sigma_n", "mean", "n",
                 "warped", "log marginal likelihood"], hp_rows,
                num_cols=(2, 3, 4, 6, 8))  # fmt: skip
    settings = [[_e(k), _e(json.dumps(v))] for k, v in sorted((m.get("fit") or {}).items())]
    for k in ("surface", "k_sigma", "training_grip_force_N", "tau_procedure", "fitted_exponent"):
        if k in m:
            settings.append([_e(f"model.{k}"), _e(m[k])])
    warn = "".join(f"<li>{_e(w)}</li>" for w in m.get("fit_warnings") or [])
    vers = [[_e(k), _e(v)] for k, v in sorted((s.get("versions") or {}).items())]
    timing = s.get("timing") or {}
    t_rows = [[_e(k), _num(v, ".1f")] for k, v in sorted(timing.items())]
    t_rows.append(["wall time", _num(s.get("wall_time_s"), ".1f")])
    return ('<h2 id="model">Model, hyperparameters, versions</h2>' + hp +
            "<h3>Fit settings</h3>" + _table(["setting", "value"], settings) +
            (f"<h3>Fit warnings</h3><ul>{warn}</ul>" if warn else "") +
            "<h3>Versions</h3>" + _table(["package", "version"], vers) +
            "<h3>Timing [s]</h3>" + _table(["step", "seconds"], t_rows, num_cols=(1,)))  # fmt: skip


def _events_of(report_dir: Path):
    """The report's event table (pandas) or None: the marker's dataset, else ``dataset/``."""
    where = report_dir / "dataset"
    try:
        marker = json.loads((report_dir / "REPORT.json").read_text(encoding="utf-8"))
        path = (marker.get("dataset") or {}).get("path")
        if isinstance(path, str):
            where = report_dir / path if not Path(path).is_absolute() else Path(path)
    except (OSError, ValueError, AttributeError):
        pass
    try:
        return load(where).to_pandas()
    except (OSError, ValueError):
        return None


def render_index(report_dir, summary: dict | None = None, *, events=None) -> str:
    """The page's HTML for ``report_dir`` (see the module doc); ``summary`` default: its
    ``summary.json``; ``events`` default: the report's event table (None if not found)."""

    report_dir = Path(report_dir)
    s = load_summary(report_dir) if summary is None else summary
    events = _events_of(report_dir) if events is None else events
    status = report_status(report_dir)
    found = statements(s)
    digest = sha256_file(report_dir / "summary.json") if (report_dir / "summary.json").is_file() \
        else "n/a"  # fmt: skip
    obj = s.get("object") or (s.get("campaign") or {}).get("object") or "report"
    nav = " · ".join(f'<a href="#{a}">{t}</a>' for a, t in (
        ("trust", "trust"), ("figures", "figures"), ("calibration", "calibration"),
        ("episodes", "episodes"), ("replays", "replays"), ("studies", "studies"),
        ("model", "model")))  # fmt: skip
    body = "".join([
        _header(s, status), f"<p>{nav}</p>", _verdict(found), _figures(report_dir),
        _calibration(s), _episodes(s, events), _replays(report_dir, s), _studies(report_dir),
        _model(s),
        f'<p class="muted">Made from summary.json (SHA-256 <code>{_e(digest)}</code>). '
        "Rebuild with <code>affordance report DIR</code>.</p>",
    ])  # fmt: skip
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>affordance report: {_e(obj)}</title>"
            '<meta name="viewport" content="width=device-width, initial-scale=1">'
            '<link rel="icon" href="data:,">'
            f"<style>{_CSS}</style></head><body>{body}</body></html>\n")  # fmt: skip


def write_index(report_dir, summary: dict | None = None) -> Path:
    """Write ``report_dir/index.html`` atomically (see :func:`render_index`); its path."""
    report_dir = Path(report_dir)
    text = render_index(report_dir, summary)
    path = report_dir / INDEX
    atomic_write(path, text.encode("utf-8"))
    return path
