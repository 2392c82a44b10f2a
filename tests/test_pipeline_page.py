"""The report page: ``affordance run`` writes ``report/index.html``, ``affordance report DIR``
rebuilds it; offline (nothing loaded from elsewhere), every figure beside it."""

from __future__ import annotations

import json
import re
import shutil

import pytest
from typer.testing import CliRunner

from affordance.cli import app
from affordance.pipeline.generation import report_status
from affordance.pipeline.page import FIGURES, render_index

runner = CliRunner()
pytestmark = pytest.mark.slow  # the fixtures run a dry-run campaign (~20 s, once)


def _refs(text: str) -> list[str]:
    return re.findall(r'(?:src|href)="([^"]*)"', text)


def test_run_writes_an_offline_page_with_every_figure(dry_report):
    text = (dry_report / "index.html").read_text()
    assert "<script" not in text.lower()  # nothing to run, nothing to fetch
    for ref in _refs(text):
        assert not re.match(r"^(https?:)?//", ref), ref
        if ref.startswith("#") or ref.startswith("data:"):
            continue
        assert (dry_report / ref).is_file(), ref
    for name, _, _ in FIGURES:
        assert f'src="figures/{name}"' in text
    assert "Safe to use between x = " in text
    assert "label_box" in text and "No replays: a dry run has no Drake scene" in text
    # the page is a view: the generation stays complete with it beside
    assert report_status(dry_report).complete


def test_the_page_lists_every_episode_and_the_failures(dry_report, tmp_path):
    s = json.loads((dry_report / "summary.json").read_text())
    text = (dry_report / "index.html").read_text()
    assert text.count("<td>sliding-") == s["episodes"]["per_procedure"]["sliding"]["completed"]
    s["episodes"]["failed"] = 1
    s["episodes"]["failures"] = [["sliding-099", "IK failed at the pose <x>"]]
    out = tmp_path / "r"
    shutil.copytree(dry_report, out)
    page = render_index(out, s)
    assert "IK failed at the pose &lt;x&gt;" in page  # escaped, not markup
    assert "1 episode(s) failed" in page


def test_a_flagged_model_says_where_not_to_trust_it(flagged_report):
    text = (flagged_report / "index.html").read_text()
    assert "Do not use this model" in text and "Not trustworthy" in text
    assert "Safe to use" not in text


def test_report_cli_rebuilds_the_page(dry_report, tmp_path):
    out = tmp_path / "copy"
    shutil.copytree(dry_report, out)
    (out / "index.html").unlink()
    res = runner.invoke(app, ["report", str(out)])
    assert res.exit_code == 0, res.output
    assert "report page:" in res.output and (out / "index.html").is_file()
    assert report_status(out).complete


def test_report_cli_fits_a_dataset_from_elsewhere(dry_report, tmp_path):
    out = tmp_path / "elsewhere"
    res = runner.invoke(app, ["report", str(out), "--data", str(dry_report / "dataset"),
                              "--backend", "sklearn"])  # fmt: skip
    assert res.exit_code == 0, res.output
    text = (out / "index.html").read_text()
    assert str(dry_report / "dataset") in text and "<td>sliding-000</td>" in text
    assert (out / "figures" / "fig10_f_slip.png").is_file()


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (["report", "{tmp}/missing"], "no such report folder"),
        (["report", "{tmp}"], "no summary.json"),
        (["report", "{tmp}/x", "--data", "{tmp}"], "not a slip-event dataset folder"),
    ],
)
def test_report_cli_bad_input_is_one_line(args, match, tmp_path):
    res = runner.invoke(app, [a.replace("{tmp}", str(tmp_path)) for a in args])
    assert res.exit_code == 2
    lines = [ln for ln in res.output.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error:") and match in lines[0], res.output
