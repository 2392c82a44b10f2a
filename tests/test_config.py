"""The typed configuration loader (:mod:`affordance._config`): errors name file, key, type."""

from __future__ import annotations

import dataclasses as dc
from pathlib import Path
from typing import ClassVar, Literal

import pytest

from affordance._config import ConfigError, from_data, load_config


@dc.dataclass(frozen=True)
class Inner:
    gain: float = 1.0
    count: int = dc.field(default=2, metadata={"range": (1, 5)})


@dc.dataclass(frozen=True)
class Alpha:
    KIND: ClassVar[str] = "alpha"
    rate_Hz: float = 10.0


@dc.dataclass(frozen=True)
class Beta:
    KIND: ClassVar[str] = "beta"
    order: int = 1


@dc.dataclass(frozen=True)
class Outer:
    name: Literal["a", "b"]
    values: tuple[float, ...] = ()
    pair: tuple[float, float] | None = None
    inner: Inner = dc.field(default_factory=Inner)
    stage: Alpha | Beta | None = None
    flags: dict[str, bool] = dc.field(default_factory=dict)
    note: str = dc.field(default="", metadata={"yaml": None})

    def checked(self, raw, fail):
        if self.pair is not None and self.pair[0] > self.pair[1]:
            fail("pair", "low must be <= high")
        return self


def test_a_valid_file_gives_the_dataclass(tmp_path: Path) -> None:
    path = tmp_path / "c.yaml"
    path.write_text(
        "name: b\nvalues: [1, 2.5e1]\npair: [0, 1]\ninner: {gain: 3}\n"
        "stage: {kind: beta, order: 4}\nflags: {x: true}\n"
    )
    got = load_config(path, Outer)
    assert got == Outer("b", (1.0, 25.0), (0.0, 1.0), Inner(3.0, 2), Beta(4), {"x": True})
    assert isinstance(got.values[0], float)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("values: [1]", "name: missing"),
        ("name: c", "name: unknown name 'c', expected one of ('a', 'b')"),
        ("name: a\nvalues: [1, x]", "values[1]: expected a number, got 'x'"),
        ("name: a\nvalues: 3", "values: expected a list, got 3"),
        ("name: a\npair: [1, 2, 3]", "pair: expected a list of 2 values, got 3"),
        ("name: a\npair: [2, 1]", "pair: low must be <= high"),
        ("name: a\ninner: {count: 9}", "inner.count: expected an integer in [1, 5], got 9"),
        ("name: a\ninner: {count: 2.5}", "inner.count: expected an integer, got 2.5"),
        ("name: a\ninner: {gain: .nan}", "inner.gain: expected a finite number, got nan"),
        ("name: a\ninner: {speed: 1}", "inner.speed: unknown field (expected one of"),
        ("name: a\nstage: {kind: gamma}", "stage.kind: unknown kind 'gamma', expected one of"),
        ("name: a\nstage: {kind: alpha, order: 2}", "stage.order: unknown field"),
        ("name: a\nflags: {x: 1}", "flags.x: expected true or false, got 1"),
        ("name: a\nnote: hi", "note: unknown field"),
        ("- 1", "<top>: expected a mapping, got [1]"),
        ("name: a\nname: b", "not valid YAML: duplicated key 'name'"),
    ],
)
def test_a_bad_file_is_one_line_naming_file_key_and_type(tmp_path, text, message) -> None:
    path = tmp_path / "c.yaml"
    path.write_text(text + "\n")
    with pytest.raises(ConfigError) as info:
        load_config(path, Outer)
    text = str(info.value)
    assert text.startswith(f"{path}: ") and message in text and "\n" not in text, text


def test_a_missing_file_and_the_callers_error_class(tmp_path) -> None:
    class MyError(ValueError):
        pass

    with pytest.raises(MyError, match="no such thing file"):
        load_config(tmp_path / "nope.yaml", Outer, error=MyError, what="thing")
    with pytest.raises(MyError, match=r"^src: inner: expected a mapping, got 3$"):
        from_data(Outer, {"name": "a", "inner": 3}, source="src", error=MyError)
