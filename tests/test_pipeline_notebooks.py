"""The study notebooks as offline pages: ``affordance run --studies``."""

from __future__ import annotations

import base64
import io
import re

import pytest
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook, new_output
from typer.testing import CliRunner

from affordance.pipeline.generation import report_status
from affordance.pipeline.notebooks import notebook_html, run_studies


def _png() -> str:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(1, 1))
    ax.plot([0, 1], [0, 1])
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    return base64.b64encode(buf.getvalue()).decode()


def test_every_output_kind_is_rendered_offline():
    png = _png()
    cell = new_code_cell("print('hi')")
    cell.outputs = [
        new_output("stream", name="stdout", text="a < b\n"),
        new_output("display_data", data={"image/png": png, "text/plain": "<Figure>"}),
        new_output("display_data", data={"text/markdown": "**found** it"}),
        new_output(
            "execute_result",
            data={"text/html": "<table><tr><td>1</td></tr></table>", "text/plain": "t"},
            execution_count=1,
        ),
        new_output(
            "error", ename="ValueError", evalue="bad", traceback=["\x1b[31mValueError\x1b[0m: bad"]
        ),
    ]
    nb = new_notebook(cells=[new_markdown_cell("# Title\n\n<script>alert(1)</script>"), cell])
    page = notebook_html(nb, "t")
    assert "<h1>Title</h1>" in page and "<script>" not in page  # markdown's raw HTML escaped
    assert f'src="data:image/png;base64,{png}"' in page
    assert "a &lt; b" in page and "<strong>found</strong>" in page and "<td>1</td>" in page
    assert "ValueError: bad" in page and "\x1b" not in page
    assert not re.findall(r'(?:src|href)="https?://', page)


def test_a_figure_that_is_not_base64_is_refused():
    cell = new_code_cell("")
    cell.outputs = [new_output("display_data", data={"image/png": "not png!"})]
    with pytest.raises(ValueError):
        notebook_html(new_notebook(cells=[cell]), "t")


def test_an_unknown_notebook_is_named(tmp_path):
    with pytest.raises(ValueError, match="no such study notebook"):
        run_studies(tmp_path, smoke=True, names=["nope.ipynb"])


@pytest.mark.slow
def test_run_with_studies_writes_their_pages_and_links_them(tmp_path, monkeypatch):
    from affordance.cli import app

    monkeypatch.setenv("OMP_NUM_THREADS", "1")
    out = tmp_path / "report"
    args = ["run", "--dry-run", "--smoke", "--studies", "--workers", "1", "--quiet"]
    res = CliRunner().invoke(app, [*args, "--backend", "sklearn", "--out", str(out)])
    assert res.exit_code == 0, res.output
    pages = sorted(p.name for p in (out / "studies").glob("*.html"))
    assert pages == ["001_reproduction.html", "affordances.html", "limit_surfaces.html"]
    index = (out / "index.html").read_text()
    for name in pages:
        text = (out / "studies" / name).read_text()
        assert 'src="data:image/png;base64,' in text and "What it found" in text
        assert "Question." in text and 'class="error"' not in text
        assert f'href="studies/{name}"' in index
    assert report_status(out).complete  # the pages sit beside the generation
