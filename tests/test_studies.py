"""The study notebooks run in smoke mode (``CI`` set): each states its question, shows its
figures inline (not only in files), saves them, and ends with what it found, in prose."""

from __future__ import annotations

from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

STUDIES = Path(__file__).resolve().parents[1] / "studies"

NOTEBOOKS = {
    "001_reproduction.ipynb": ["001_figs_10_12.png"],
    "limit_surfaces.ipynb": ["limit_surfaces.png"],
    "affordances.ipynb": ["affordance_map.png", "pouring.png"],
}


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(NOTEBOOKS))
def test_notebook_runs_in_smoke_mode_and_saves_figures(name, tmp_path, monkeypatch):
    monkeypatch.setenv("CI", "1")
    monkeypatch.setenv("AFFORDANCE_FIGURES_DIR", str(tmp_path))
    monkeypatch.setenv("OMP_NUM_THREADS", "1")
    nb = nbformat.read(STUDIES / name, as_version=4)
    client = NotebookClient(
        nb, timeout=120, kernel_name="python3", resources={"metadata": {"path": str(STUDIES)}}
    )
    client.execute()
    errors = [
        o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])
        if o.get("output_type") == "error"
    ]  # fmt: skip
    assert not errors
    for fig in NOTEBOOKS[name]:
        assert (tmp_path / fig).stat().st_size > 1000, fig
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    inline = [o for o in outputs if "image/png" in o.get("data", {})]
    assert len(inline) >= len(NOTEBOOKS[name])  # shown in the notebook, not only saved
    assert "**Question.**" in nb.cells[0].source
    assert nb.cells[-2].cell_type == "markdown" and "What it found" in nb.cells[-2].source
    found = [o["data"]["text/markdown"] for o in nb.cells[-1].get("outputs", [])
             if "text/markdown" in o.get("data", {})]  # fmt: skip
    assert found and len(found[0].split()) > 30, found  # sentences, not a number
    setup = [c for c in nb.cells if "studies.setup()" in c.source]
    assert len(setup) == 1 and "matplotlib.use" not in "".join(c.source for c in nb.cells)
