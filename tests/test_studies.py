"""The study notebooks run in smoke mode (``CI`` set) and save their figures."""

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
