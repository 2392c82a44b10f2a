"""The report's self-checks in words a user understands, read from ``summary.json`` alone.

:func:`statements` turns a summary (:func:`affordance.pipeline.report.build_summary`) into
:class:`Statement` s -- "safe to use between x = ... and ...", "not trustworthy near ...",
"do not use this model" -- each with a level (``ok``, ``warn``, ``bad``, ``info``) and the
check it comes from.  Nothing is recomputed: every number is the summary's (an older
summary without a block gets no statement from it, never a guess).  Poses are printed in
mm along the object (``^O x_H``), forces in N, torques in mN m.
"""

from __future__ import annotations

import dataclasses as dc
import itertools

__all__ = ["LEVELS", "Statement", "headline", "merged", "mm", "statements"]

LEVELS = ("bad", "warn", "ok", "info")
"""Statement levels, most severe first."""

_GP_NAMES = {"f_slip": "the force limit f_slip", "tau_slip": "the torque limit tau_slip"}
_PROC_WHAT = {"sliding": "force (sliding)", "pushing": "torque (pushing)",
              "rotating": "torque (rotating)"}  # fmt: skip


@dc.dataclass(frozen=True)
class Statement:
    """One sentence of the report's verdict: ``level`` (one of :data:`LEVELS`), ``check``
    (the self-check it words, e.g. ``"misfit"``), ``text``."""

    level: str
    check: str
    text: str

    def __post_init__(self):
        if self.level not in LEVELS:
            raise ValueError(f"level must be one of {LEVELS}, got {self.level!r}")


def mm(x_m) -> str:
    """A pose in m as ``"12.3 mm"``.

    >>> mm(0.0123), mm(-0.068)
    ('12.3 mm', '-68.0 mm')
    """
    return f"{1e3 * float(x_m):.1f} mm"


def _pct(v) -> str:
    return "n/a" if v is None else f"{100.0 * float(v):.0f} %"


def merged(iv) -> list[list[float]]:
    """Intervals ``[[a, b], ...]`` sorted, with touching or overlapping ones joined.

    >>> merged([[0.03, 0.08], [0.0, 0.03], [0.1, 0.2]])
    [[0.0, 0.08], [0.1, 0.2]]
    """
    out: list[list[float]] = []
    for a, b in sorted([float(a), float(b)] for a, b in iv):
        if out and a <= out[-1][1] + 1e-12:
            out[-1][1] = max(out[-1][1], b)
        else:
            out.append([a, b])
    return out


def _between(iv) -> str:
    return " and ".join(f"between x = {mm(a)} and {mm(b)}" for a, b in merged(iv))


def headline(summary: dict) -> Statement:
    """The one statement a user reads first: the most severe of :func:`statements`."""
    found = statements(summary)
    return min(found, key=lambda s: LEVELS.index(s.level))


def statements(summary: dict) -> list[Statement]:
    """Every statement of ``summary``, in reading order (see the module doc)."""
    out: list[Statement] = []
    if summary.get("error"):
        return [Statement("bad", "fit", f"No model: the GPs could not be fitted "
                          f"({summary['error']}).")]  # fmt: skip
    for part in (_misfit, _region, _near, _loo, _truth, _pushes, _consistency, _unsafe,
                 _episodes):  # fmt: skip
        out.extend(part(summary))
    return out


def _misfit(s: dict) -> list[Statement]:
    ad = s.get("model_adequacy")
    if not ad:
        return []
    if ad.get("adequate") is False:
        why = "; ".join(ad.get("notes") or []) or "no reason recorded"
        return [Statement("bad", "misfit", "Do not use this model for decisions: its fit "
                          "cannot vouch for its own bounds, so every query answers 'not safe'. "
                          f"Why: {why}.")]  # fmt: skip
    return [Statement("ok", "misfit", "Misfit check passed: the GPs' noise and "
                      "leave-one-out errors are what the F/T sensor explains.")]  # fmt: skip


def _region(s: dict) -> list[Statement]:
    t = s.get("trust")
    if not t:
        return []
    grip = f"at the training grip force of {t['grip_force_N']:g} N"
    iv = t.get("trusted_intervals_m") or []
    if not t.get("adequate", True):
        return [Statement("bad", "region", "Not trustworthy anywhere along the object "
                          f"(poses {mm(t['pose_range_m'][0])} to {mm(t['pose_range_m'][1])} "
                          "were measured): see the misfit check.")]  # fmt: skip
    if not iv:
        return [Statement("bad", "region", f"Not safe to use at any grasp pose {grip}: the "
                          "model is extrapolating everywhere.")]  # fmt: skip
    out = [Statement("ok", "region", f"Safe to use {_between(iv)} (grasp pose along the "
                     f"object, {grip}); outside, the model says it is extrapolating and "
                     "answers 'not safe'.")]  # fmt: skip
    lo, hi = t["pose_range_m"]
    holes = [[a, b] for (_, a), (b, _) in itertools.pairwise(iv)]
    if holes:
        out.append(Statement("warn", "region", f"Not trustworthy {_between(holes)}: the "
                             "model is too uncertain there (poses too far from any "
                             "measurement)."))  # fmt: skip
    if iv[0][0] > lo or iv[-1][1] < hi:
        out.append(Statement("info", "region", f"Measured poses span {mm(lo)} to {mm(hi)}; "
                             f"the safe range covers {_pct(t.get('trusted_share'))} of "
                             "it."))  # fmt: skip
    return out


def _near(s: dict) -> list[Statement]:
    """The misfit flag's places, and where the ground truth leaves the band."""
    out = []
    t = s.get("trust") or {}
    for proc, x in sorted((t.get("suspect_poses_m") or {}).items()):
        out.append(Statement("warn", "misfit", f"Not trustworthy near x = {mm(x)}: the "
                             f"{_PROC_WHAT.get(proc, proc)} measurement there is not predicted "
                             "by its neighbours (leave-one-out), so something changes between "
                             "the poses that the model cannot place."))  # fmt: skip
    for proc, gaps in sorted((t.get("gaps_m") or {}).items()):
        out.append(Statement("warn", "misfit", f"Not trustworthy {_between(gaps)} "
                             f"({_PROC_WHAT.get(proc, proc)}): the measured poses are too far "
                             "apart to rule out a narrow friction feature (a tape, a label) "
                             "between them."))  # fmt: skip
    gtd = (s.get("ground_truth_detail") or {}).get("detail") or {}
    for key in ("f_slip", "tau_slip"):
        bad = (gtd.get(key) or {}).get("outside_band_m") or []
        if bad:
            out.append(Statement("warn", "ground_truth", f"Not trustworthy near x = "
                                 f"{_span(bad)}: there the true {key} lies outside the "
                                 "model's band."))  # fmt: skip
    return out


def _span(iv) -> str:
    parts = [mm(a) if abs(b - a) < 1e-12 else f"{mm(a)} to {mm(b)}" for a, b in iv]
    return ", ".join(parts)


def _loo(s: dict) -> list[Statement]:
    out = []
    procs = (s.get("model") or {}).get("procedures") or {}
    for proc, d in sorted(procs.items()):
        a = d.get("adequacy") or {}
        rms = a.get("loo_rms_z")
        if rms is None:
            continue
        if rms < 0.5:
            word = "smaller than the band says (the band is cautious)"
        elif rms <= 1.5:
            word = "about what the band says (calibrated)"
        else:
            word = "larger than the band says (the band is too narrow)"
        ok = a.get("loo_chi2") is not None and a["loo_chi2"] <= a.get("loo_chi2_limit", 0)
        out.append(Statement("ok" if ok else "warn", "loo", f"Leave-one-out ({proc}): "
                             f"predicting each measured pose from the others, the errors are "
                             f"{rms:.2f} standard deviations (RMS; 1 is calibrated): {word}; "
                             f"largest {a.get('loo_max_abs_z', float('nan')):.1f}."))  # fmt: skip
    return out


def _truth(s: dict) -> list[Statement]:
    g = s.get("ground_truth_detail")
    if not g:
        return []
    if g.get("f_slip") is None:
        why = g.get("reason") or "not available"
        return [Statement("info", "ground_truth", f"No ground-truth check: {why}.")]
    which = "the simulated world's" if g.get("truth") == "simulated" else "the object's analytic"
    k = g.get("k_sigma", 2.0)
    parts = []
    for key in ("f_slip", "tau_slip"):
        d = (g.get("detail") or {}).get(key) or {}
        rz = d.get("rms_z_latent")
        tail = "" if rz is None else f" (RMS error {rz:.2f} sd)"
        parts.append(f"{_pct(g.get(key))} of poses for {key}{tail}")
    level = "ok" if min(g["f_slip"], g["tau_slip"]) >= 0.9 else "warn"
    return [Statement(level, "ground_truth", f"Checked against {which} slip limits: the "
                      f"truth lies inside the model's {k:g}-sigma band at "
                      f"{' and '.join(parts)}.")]  # fmt: skip


def _pushes(s: dict) -> list[Statement]:
    p = s.get("test_push_detail")
    if not p:
        return []
    n = p.get("n_events", 0)
    if not n:
        return [Statement("info", "test_pushes", "No test pushes: the combined-load check "
                          "was not made.")]  # fmt: skip
    joint = p.get("joint")
    level = "ok" if joint is not None and joint >= 0.9 else "warn"
    inf = p.get("n_informative") or {}
    text = (
        f"Test pushes: {_pct(joint)} of {n} combined pushes slipped at or beyond the "
        f"model's safe limit surface (it would not have called them safe)"
    )
    cov = [f"{_pct(p.get(k))} of {inf.get(k, 0)} for {k}" for k in ("f_slip", "tau_slip")
           if inf.get(k)]  # fmt: skip
    text += f"; per limit: {', '.join(cov)}." if cov else "."
    return [Statement(level, "test_pushes", text)]


def _consistency(s: dict) -> list[Statement]:
    out = []
    used = (s.get("model") or {}).get("tau_procedure")
    for proc, c in sorted((s.get("consistency") or {}).items()):
        if not isinstance(c, dict) or "flagged" not in c:
            continue
        if c["flagged"] is None:
            out.append(Statement("info", "consistency", f"Consistency of the {proc}-trained "
                                 f"tau_slip with the test pushes: not tested "
                                 f"({c.get('reason', 'n/a')})."))  # fmt: skip
        elif c["flagged"]:
            out.append(Statement("warn", "consistency", f"The test pushes disagree with the "
                                 f"torque limit learned by {proc} (chi-square "
                                 f"{c['statistic']:.3g}, p = {c.get('pvalue') or 0:.2g}): "
                                 f"{c.get('message', '')}" + (
                                     f" The model's own torque limit is the {used}-trained "
                                     "one; this one only checks it." if used and used != proc
                                     else "")))  # fmt: skip
        else:
            out.append(Statement("ok", "consistency", f"The test pushes agree with the torque "
                                 f"limit learned by {proc} (chi-square {c['statistic']:.3g}, "
                                 f"p = {c.get('pvalue') or 0:.2g})."))  # fmt: skip
    return out


def _unsafe(s: dict) -> list[Statement]:
    u = s.get("unsafe_answers") or {}
    if u.get("fraction") is None:
        return []
    lo, hi = (u.get("magnitudes") or [1.02, 1.5])[0], (u.get("magnitudes") or [1.02, 1.5])[-1]
    level = "ok" if u["fraction"] == 0 else "bad"
    return [Statement(level, "unsafe", f"Unsafe answers: {_pct(u['fraction'])} of "
                      f"{u.get('n_loads', 0)} loads {100 * (lo - 1):.0f}-{100 * (hi - 1):.0f} % "
                      "beyond the true limit were called safe.")]  # fmt: skip


def _episodes(s: dict) -> list[Statement]:
    ep = s.get("episodes") or {}
    n_bad = ep.get("failed", 0)
    if not n_bad:
        return []
    return [Statement("warn", "episodes", f"{n_bad} episode(s) failed and were not used "
                      "(reasons in the episode table).")]  # fmt: skip
