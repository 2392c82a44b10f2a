"""The command line's error mechanism: one line, exit code 2, no traceback; output paths first."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
import typer
from typer.testing import CliRunner

from affordance.cli import app
from affordance.cli._errors import OneLineErrorGroup, check_output

runner = CliRunner()


def _one_line(res, code: int = 2) -> str:
    assert res.exit_code == code, res.output
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), res.stderr
    assert "Traceback" not in res.output
    return lines[0]


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (["query", "--model", "m", "--pose", "0", "--wrench", "0,1,0,0,0,0", "--grip-force",
          "abc"], "Invalid value for '--grip-force'"),
        (["query", "--bogus"], "No such option: --bogus"),
        (["nosuch"], "No such command 'nosuch'"),
        (["regulate", "--scenario", "load", "--seed", "1.5"], "Invalid value for '--seed'"),
    ],
)  # fmt: skip
def test_usage_errors_are_one_line(args, match):
    assert match in _one_line(runner.invoke(app, args))


def test_unexpected_errors_are_one_line_and_exit_1(monkeypatch):
    """A bug still never shows a traceback (unless AFFORDANCE_DEBUG=1)."""
    bug = typer.Typer(cls=OneLineErrorGroup)

    @bug.command()
    def boom() -> None:
        raise ZeroDivisionError("division by zero")

    @bug.command()
    def bad() -> None:
        raise ValueError("a bad\nvalue")

    line = _one_line(runner.invoke(bug, ["boom"]), code=1)
    assert line.startswith("error: internal error (ZeroDivisionError: division by zero)")
    assert _one_line(runner.invoke(bug, ["bad"])) == "error: a bad value"
    monkeypatch.setenv("AFFORDANCE_DEBUG", "1")
    assert "Traceback" in runner.invoke(bug, ["boom"]).stderr


def test_run_out_empty_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    line = _one_line(runner.invoke(app, ["run", "--dry-run", "--quiet", "--out", ""]))
    assert "Invalid value for '--out': an empty path" in line
    assert not list(tmp_path.iterdir())


def _never(*args, **kwargs):
    raise AssertionError("the work started before the output path was checked")


def test_fit_out_existing_folder_fails_before_fitting(tmp_path, monkeypatch):
    import affordance.pipeline.fit as fit_module

    monkeypatch.setattr(fit_module, "fit_dataset", _never)
    (tmp_path / "exists").mkdir()
    res = runner.invoke(app, ["fit", "--data", str(tmp_path), "--out", str(tmp_path / "exists")])
    assert "--out" in _one_line(res) and "is a folder; give a file name" in res.stderr


@pytest.mark.drake
def test_regulate_trace_in_a_missing_folder_fails_before_simulating(tmp_path, monkeypatch):
    import affordance.regulation.scenarios as scenarios

    monkeypatch.setattr(scenarios, "run_increasing_load", _never)
    res = runner.invoke(app, ["regulate", "--scenario", "load", "--controller", "constant",
                              "--trace", str(tmp_path / "no" / "dir" / "t.csv")])  # fmt: skip
    assert "--trace" in _one_line(res) and "does not exist" in res.stderr


@pytest.mark.parametrize("cmd", ["campaign", "run"])
def test_a_folder_output_that_is_a_file(tmp_path, cmd):
    f = tmp_path / "file"
    f.write_text("x")
    res = runner.invoke(app, [cmd, "--out", str(f), "--dry-run"])
    assert "exists and is not a folder" in _one_line(res)
    assert f.read_text() == "x"


def test_check_output(tmp_path):
    check_output("--out", tmp_path / "new" / "deeper", kind="folder")  # created later: fine
    check_output("--out", tmp_path / "model", kind="file")
    check_output("--out", tmp_path / "new" / "model", kind="file", parents=True)
    with pytest.raises(ValueError, match="does not exist"):
        check_output("--out", tmp_path / "new" / "model", kind="file")
    (tmp_path / "f").write_text("")
    with pytest.raises(ValueError, match="is a file, not a folder"):
        check_output("--out", tmp_path / "f" / "sub", kind="folder")
    if os.geteuid() != 0:  # root may write anywhere
        ro = tmp_path / "ro"
        ro.mkdir(mode=0o500)
        with pytest.raises(ValueError, match="not writable"):
            check_output("--out", ro / "x", kind="file")
    assert not (tmp_path / "new").exists()


def test_episode_html_folder_is_checked_first(tmp_path):
    res = runner.invoke(app, ["episode", "--html", str(tmp_path / "no" / "x.html")])
    assert "--html" in _one_line(res)
    assert not Path(tmp_path / "no").exists()
