"""Offline Meshcat replays of a few of a campaign's episodes, for the report page.

:func:`record_replays` reruns one episode per procedure (sliding, pushing, rotating by
default) of a finished campaign with a ``pydrake.geometry.Meshcat`` recording it
(:func:`affordance.procedures.run_episode`'s ``meshcat``) and writes each as a standalone
page (``Meshcat.StaticHtml()``, :func:`affordance.station.meshcat.export_html`: the scene,
the animation and the viewer's script inline; it fetches nothing when opened) into
``report/replays/<procedure>.html``, with ``replays.json`` listing them.

Which episode: the procedure's first completed one (by episode id), else its first.  An
episode is deterministic in its spec (the seed drives the noise), so the rerun is the
dataset's episode: ``reproduced`` says whether its extracted slip value equals the
dataset's.  Cost: one more simulation per procedure (~10 s each with the fast pad mesh,
more with the default pads); the recording itself adds no measurable time.  A dry run has
no Drake scene, so it has no replays.
"""

from __future__ import annotations

import dataclasses as dc
import json
import math
import time
from pathlib import Path

from pydrake.geometry import Meshcat

from affordance.campaign.design import EpisodeSpec
from affordance.dataset import load
from affordance.dataset._io import atomic_write
from affordance.procedures import run_episode
from affordance.procedures.options import EpisodeOptions
from affordance.station.meshcat import export_html

__all__ = ["INDEX", "PROCEDURES", "REPLAYS", "episode_options", "record_replays", "replay_specs"]

REPLAYS = "replays"
"""The replays' folder inside the report folder."""
INDEX = "replays.json"
"""The list of replays inside :data:`REPLAYS`."""
PROCEDURES = ("sliding", "pushing", "rotating")
"""The procedures replayed by default (one episode each)."""


def episode_options(manifest: dict):
    """The campaign's :class:`~affordance.procedures.options.EpisodeOptions` from its manifest
    (the runner records them as a dict; nested settings rebuilt from theirs)."""
    recorded = ((manifest.get("campaign") or {}).get("config") or {}).get("options")
    if not recorded:
        return EpisodeOptions()
    base = EpisodeOptions()
    kw = {}
    for f in dc.fields(EpisodeOptions):
        if f.name not in recorded:
            continue
        value, default = recorded[f.name], getattr(base, f.name)
        kw[f.name] = type(default)(**value) if dc.is_dataclass(default) else value
    return EpisodeOptions(**kw)


def replay_specs(events, manifest: dict, procedures=PROCEDURES) -> list:
    """One :class:`~affordance.campaign.design.EpisodeSpec` per procedure of ``procedures``
    that the event table holds (see the module doc), with the dataset's row."""
    found = ((manifest.get("campaign") or {}).get("object")) or {}
    out = []
    for proc in procedures:
        if proc not in PROCEDURES and proc != "test_push":
            raise ValueError(f"procedure must be one of {(*PROCEDURES, 'test_push')}, got {proc!r}")
        rows = events[events["procedure"] == proc].sort_values("episode_id")
        if rows.empty:
            continue
        done = rows[rows["status"] == "completed"]
        r = (done if not done.empty else rows).iloc[0]
        obj = found.get("sidecar") or found.get("ref") or str(r["object"])
        spec = EpisodeSpec(str(r["episode_id"]), proc, str(obj), float(r["pose_x_m"]),
                           _float(r.get("pose_y_m")), _float(r.get("pose_angle_rad")),
                           float(r["grip_force_N"]), int(r["seed"]))  # fmt: skip
        out.append((spec, r))
    return out


def _float(v) -> float:
    return 0.0 if v is None or (isinstance(v, float) and math.isnan(v)) else float(v)


def _same(a, b) -> bool:
    a, b = float(a), float(b)
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return abs(a - b) <= 1e-9 * max(1.0, abs(b))


def record_replays(dataset_dir, report_dir, *, procedures=PROCEDURES, progress=None) -> dict:
    """Record one replay per procedure into ``report_dir/replays/`` (see the module doc);
    returns the ``replays.json`` content.  ``progress``: a callable taking a message."""

    ds = load(dataset_dir)
    if "synthetic" in str(((ds.manifest.get("campaign") or {}).get("config") or {})
                          .get("episode_fn") or ""):  # fmt: skip
        raise ValueError("a dry run's episodes are synthetic signals: no Drake scene to replay")
    options = episode_options(ds.manifest)
    folder = Path(report_dir) / REPLAYS
    folder.mkdir(parents=True, exist_ok=True)
    entries, t0 = [], time.perf_counter()
    for spec, row in replay_specs(ds.to_pandas(), ds.manifest, procedures):
        t = time.perf_counter()
        meshcat = Meshcat()
        outcome = run_episode(spec, options=options, meshcat=meshcat)
        name = f"{spec.procedure}.html"
        export_html(meshcat, folder / name)
        del meshcat  # its server stops with it
        rec = outcome.record
        col = "f_slip_N" if spec.procedure == "sliding" else "tau_slip_Nm"
        entries.append({"procedure": spec.procedure, "episode_id": spec.episode_id,
                        "file": name, "status": rec.status, "pose_x_m": spec.pose_x_m,
                        "grip_force_N": spec.grip_force_N, "seed": spec.seed,
                        "reproduced": rec.status == row["status"]
                        and _same(getattr(rec, col), row[col]),
                        "wall_time_s": time.perf_counter() - t})  # fmt: skip
        if progress is not None:
            progress(
                f"replay {spec.episode_id}: {rec.status} in {entries[-1]['wall_time_s']:.1f} s"
            )
    keep = {e["file"] for e in entries}
    for stale in folder.glob("*.html"):
        if stale.name not in keep:
            stale.unlink()
    index = {"replays": entries, "wall_time_s": time.perf_counter() - t0}
    atomic_write(folder / INDEX, (json.dumps(index, indent=2, sort_keys=True) + "\n").encode())
    return index
