"""Docs tables written by the benchmarks, between markers, stamped with command and commit."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from affordance._doctable import commit, markdown_table, replace_table, stamp, write_tables

ROOT = Path(__file__).resolve().parents[1]
DOC = "# Title\n\nprose before\n\n<!-- table:speed -->\nold\n<!-- /table:speed -->\n\nafter\n"


def test_a_block_is_replaced_and_the_prose_kept(tmp_path):
    path = tmp_path / "DOC.md"
    path.write_text(DOC)
    write_tables(path, {"speed": markdown_table(["a"], [[1.5]])}, command="bench --x")
    text = path.read_text()
    assert "old" not in text and "prose before" in text and text.endswith("after\n")
    assert "| a |\n|---|\n| 1.5 |" in text
    assert re.search(
        r"\*Written by `bench --x` at commit `(\w+(\+dirty)?|unknown)` on \d{4}-", text
    )


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("no markers", "expected one"),
        (DOC + DOC, "expected one"),
        ("<!-- /table:speed --> <!-- table:speed -->", "expected one"),
    ],
)
def test_missing_or_repeated_markers_are_refused(text, match):
    with pytest.raises(ValueError, match=match):
        replace_table(text, "speed", "x")


def test_a_missing_block_leaves_the_document_untouched(tmp_path):
    path = tmp_path / "DOC.md"
    path.write_text(DOC)
    with pytest.raises(ValueError):
        write_tables(path, {"speed": "new", "absent": "x"}, command="c")
    assert path.read_text() == DOC


def test_bad_names_and_rows_are_refused():
    with pytest.raises(ValueError, match="table name"):
        replace_table(DOC, "Speed Table", "x")
    with pytest.raises(ValueError, match="has 1 cells"):
        markdown_table(["a", "b"], [[1]])


def test_the_stamp_names_this_commit():
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        pytest.skip("not a git checkout")
    head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True,
                          text=True, check=True).stdout.strip()  # fmt: skip
    assert commit().split("+")[0] == head
    assert f"`{commit()}`" in stamp("x")
    assert commit(Path("/")) == "unknown"


@pytest.mark.parametrize(
    ("doc", "blocks"),
    [
        ("docs/PERFORMANCE.md", ("episode-speed", "episode-profile", "engine-floor")),
        ("docs/REGULATION.md", ("regulation-load", "regulation-lift", "regulation-lift-objects",
                                "regulation-pivot", "regulation-pour")),
    ],
)  # fmt: skip
def test_the_docs_have_the_benchmarks_markers(doc, blocks):
    text = (ROOT / doc).read_text()
    for name in blocks:
        replace_table(text, name, "x")  # exactly one pair each


@pytest.mark.drake
@pytest.mark.slow
def _block(text: str, name: str) -> str:
    """What lies between a document's markers of table ``name``."""
    return text.split(f"<!-- table:{name} -->")[1].split(f"<!-- /table:{name} -->")[0]


def test_bench_episode_smoke_writes_its_tables_into_a_copy(tmp_path):
    doc = tmp_path / "PERFORMANCE.md"
    shutil.copy(ROOT / "docs" / "PERFORMANCE.md", doc)
    before = (ROOT / "docs" / "PERFORMANCE.md").read_text()
    cmd = [sys.executable, str(ROOT / "benchmarks" / "bench_episode.py"), "--repeats", "1",
           "--docs", str(doc)]  # fmt: skip
    subprocess.run(cmd, check=True, capture_output=True, text=True, timeout=600)
    text = doc.read_text()
    assert "Hand-copied" not in text.split("<!-- /table:episode-profile -->")[0]
    assert "Written by `python benchmarks/bench_episode.py --repeats 1 --docs" in text
    speed = text.split("<!-- table:episode-speed -->")[1].split("<!-- /table:episode-speed -->")[0]
    rows = [r for r in speed.splitlines() if r.startswith("| station") or r.startswith("| minimal")]
    assert len(rows) == 2
    assert all(float(r.split("|")[2]) > 0 for r in rows)  # an RTF was measured
    assert _block(text, "engine-floor") == _block(before, "engine-floor")  # not measured: kept
    assert (ROOT / "docs" / "PERFORMANCE.md").read_text() == before  # docs/ untouched


def _bench_regulation():
    import importlib.util

    spec = importlib.util.spec_from_file_location(
        "bench_regulation", ROOT / "benchmarks" / "bench_regulation.py"
    )
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_the_regulation_matrix_cells_say_ratio_rotation_and_drops():
    import pandas as pd

    bench = _bench_regulation()
    load = pd.DataFrame([
        {"controller": "slip_avoidance", "variant": "mass", "dropped": False,
         "mean_grip_force_ratio": 1.171, "max_rotation_rad": 0.011, "max_slip_m": 2e-5},
        {"controller": "slip_avoidance", "variant": "torque", "dropped": False,
         "mean_grip_force_ratio": 1.18, "max_rotation_rad": 0.001, "max_slip_m": 3e-3},
        {"controller": "constant", "variant": "mass", "dropped": True,
         "mean_grip_force_ratio": 0.9, "max_rotation_rad": 0.5, "max_slip_m": 0.05},
    ])  # fmt: skip
    empty = pd.DataFrame()
    tables = bench.matrix_tables(load, empty, empty, empty, empty)
    assert list(tables) == ["regulation-load"]  # nothing measured, no table
    assert "| slip_avoidance | 1.17x, 0.011 rad | 1.18x, slip 3.0 mm |" in tables["regulation-load"]
    assert "| constant | drops |  |" in tables["regulation-load"]
    assert set(bench.DOC_TABLES) >= set(tables)


@pytest.mark.drake
@pytest.mark.slow
def test_bench_regulation_quick_writes_its_tables_into_a_copy(tmp_path):
    doc = tmp_path / "REGULATION.md"
    shutil.copy(ROOT / "docs" / "REGULATION.md", doc)
    cmd = [sys.executable, str(ROOT / "benchmarks" / "bench_regulation.py"), "--quick",
           "--out", str(tmp_path / "out"), "--docs", str(doc)]  # fmt: skip
    subprocess.run(cmd, check=True, capture_output=True, text=True, timeout=900)
    text = doc.read_text()
    for name in ("regulation-load", "regulation-lift", "regulation-pivot", "regulation-pour"):
        block = text.split(f"<!-- table:{name} -->")[1].split(f"<!-- /table:{name} -->")[0]
        assert "Written by `python benchmarks/bench_regulation.py --quick" in block, name
        assert block.count("\n|") >= 3, name  # a header, a rule and a measured row
    # --quick measures no per-object lift: that block keeps the earlier numbers
    before = (ROOT / "docs" / "REGULATION.md").read_text()
    assert _block(text, "regulation-lift-objects") == _block(before, "regulation-lift-objects")
