"""benchmarks/bench_tuning.py: its experiments and the stamped sections it writes (issue 17)."""

from __future__ import annotations

import importlib.util
import itertools
import sys
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def bench():
    spec = importlib.util.spec_from_file_location(
        "bench_tuning", REPO / "benchmarks" / "bench_tuning.py"
    )
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclasses look their module up
    spec.loader.exec_module(module)
    return module


def test_sections_replace_themselves_and_go_before_the_archive(bench, tmp_path) -> None:
    doc = tmp_path / "t.md"
    doc.write_text(f"# title\n\n{bench.ARCHIVE}\nnotes\n")
    bench.write_section(doc, "a", "## a\nfirst")
    bench.write_section(doc, "b", "## b")
    bench.write_section(doc, "a", "## a\nsecond")
    text = doc.read_text()
    assert "first" not in text and text.count("## a") == 1
    assert text.index("## a") < text.index("## b") < text.index(bench.ARCHIVE)


@pytest.mark.drake
def test_every_experiment_plans_runs_that_vary_its_setting(bench) -> None:
    for name, (_, runs) in bench.EXPERIMENTS.items():
        planned = list(runs())
        assert len({r.setting for r in planned}) >= 2, name  # a comparison, not one value
        assert all(callable(r.run) for r in planned), name


def test_the_document_names_its_commands_and_commits() -> None:
    text = (REPO / "docs" / "experiments" / "regulation_tuning.md").read_text()
    for line in (ln for ln in text.splitlines() if ln.startswith("Written by")):
        assert "benchmarks/bench_tuning.py --experiment" in line and "at commit `" in line


def test_the_onset_fit_scatter_of_white_noise_matches_least_squares(bench) -> None:
    """pivot_fit_noise, unfiltered: the intercept of a 40-sample straight-line fit at the
    window's end has the std sigma sqrt(1/n + (x0 - mean)^2 / Sxx) (4.2 mN m: 1.354 mN m);
    a low-pass lowers it monotonically."""
    n = bench._FIT_WINDOW
    k = np.arange(n, dtype=float) - n
    exact = 4.2 * (1.0 / n + k.mean() ** 2 / ((k - k.mean()) ** 2).sum()) ** 0.5
    values = [bench._fit_scatter(t)["intercept_std_mNm"] for t in (0.0, 0.01, 0.04, 0.08)]
    assert values[0] == pytest.approx(exact, rel=0.03)
    assert all(b < a for a, b in itertools.pairwise(values))
