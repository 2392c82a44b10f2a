"""The one atomic write (:func:`affordance._datafile.atomic_write`) and who uses it (issue 17)."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from affordance._datafile import TMP_SUFFIX, atomic_write, atomic_write_text, write_archive

REPO = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("existing", [False, True])
def test_atomic_write_replaces_and_leaves_no_temporary(tmp_path: Path, existing: bool) -> None:
    path = tmp_path / "f.txt"
    if existing:
        path.write_text("old")
    atomic_write_text(path, "new ü")
    assert path.read_text(encoding="utf-8") == "new ü"
    assert [p.name for p in tmp_path.iterdir()] == ["f.txt"]


def test_a_failed_write_keeps_the_old_file_and_removes_its_temporary(tmp_path: Path) -> None:
    path = tmp_path / "f.bin"
    atomic_write(path, b"old")
    with pytest.raises(TypeError):
        atomic_write(path, "not bytes")  # fails inside the write, after the temp file exists
    assert path.read_bytes() == b"old"
    assert not list(tmp_path.glob(f"*{TMP_SUFFIX}"))


def test_write_archive_goes_through_the_atomic_write(tmp_path: Path, monkeypatch) -> None:
    import affordance._datafile as datafile

    seen = []
    monkeypatch.setattr(datafile, "atomic_write", lambda p, d: seen.append((Path(p), d)))
    write_archive(tmp_path / "m.npz", {"schema": "x", "version": 2}, {"a": np.zeros(2)})
    assert [p.name for p, _ in seen] == ["m.npz"] and seen[0][1][:2] == b"PK"


def test_no_module_reimplements_the_atomic_write() -> None:
    """``os.replace`` / ``mkstemp`` only in the one atomic write (and the report generation's
    move of whole staged folders, which writes nothing)."""
    allowed = {"affordance/_datafile.py", "affordance/pipeline/generation.py"}
    found = []
    for path in sorted((REPO / "affordance").rglob("*.py")):
        rel = path.relative_to(REPO).as_posix()
        code = "\n".join(
            line for line in path.read_text().splitlines() if not line.lstrip().startswith("#")
        )
        if re.search(r"\bos\.replace\(|\bmkstemp\(|\.replace\(p\)", code) and rel not in allowed:
            found.append(rel)
    assert found == []
