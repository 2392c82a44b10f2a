"""Configuration files as typed data: one loader from YAML into frozen dataclasses.

A configuration (a campaign, a regulation preset, a controller) is a dataclass whose field
annotations are its schema.  :func:`load_config` reads a YAML file (:class:`StrictLoader`:
YAML 1.2 floats such as ``1e9``, duplicated keys refused) and :func:`from_data` turns the
parsed mapping into the dataclass, checking every key against the annotations:
``int``, ``float`` (finite), ``bool``, ``str``, ``Literal[...]``, ``X | None``, unions of
plain types (the first that fits), ``tuple[T, ...]``, ``tuple[A, B]``, ``dict[K, V]``,
nested dataclasses, and unions of dataclasses tagged by a ``kind:`` key (each class's
``KIND`` class variable).  Anything wrong raises the caller's ``ValueError`` subclass in one
line naming the file, the key (``designs[0].count``) and what was expected.

Field metadata adapts a field to its YAML form: ``"yaml"``: the type the file holds when it
differs from the field's (``None``: not a file key); ``"convert"``: a function from that
typed value to the field's value; ``"range"``: ``(low, high)`` bounds of a number (either
``None``).  After construction a class may check what types cannot say in a method
``checked(self, raw, fail) -> instance`` (``raw``: the file's mapping; ``fail(key,
message)`` raises the one-line error); it returns the instance, possibly completed.

Drake's ``yaml_load_typed`` serves the object sidecars (Drake's own schema); these files
need value rules it has no place for (a scalar or a list, counts per procedure) and errors
that name the file and key.
"""

from __future__ import annotations

import dataclasses as dc
import math
import re
import types
import typing
from pathlib import Path
from typing import Any, Literal, Union

import yaml

__all__ = ["ConfigError", "StrictLoader", "from_data", "load_config", "read_yaml"]


class ConfigError(ValueError):
    """A configuration that cannot be used; the message names the file and key."""


class StrictLoader(yaml.SafeLoader):
    """PyYAML's safe loader with YAML 1.2 floats (``1e9``) and duplicated keys as errors.

    PyYAML implements YAML 1.1, whose floats need a dot and a signed exponent (``1.0e+9``):
    ``1e9`` would be the *string* "1e9".  A duplicated key would silently drop the first
    value (a whole ``designs:`` block).
    """

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            seen = {}
            for key_node, _ in node.value:
                key = self.construct_object(key_node, deep=True)
                if isinstance(key, list | dict):  # unhashable: let PyYAML's own check report it
                    continue
                if key in seen:
                    raise yaml.constructor.ConstructorError(
                        None,
                        None,
                        f"duplicated key {key!r} (first on line {seen[key] + 1}; a "
                        "duplicate would silently replace the first)",
                        key_node.start_mark,
                    )
                seen[key] = key_node.start_mark.line
        return super().construct_mapping(node, deep=deep)


StrictLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:\.[0-9]+|[0-9][0-9_]*(?:\.[0-9_]*)?)[eE][-+]?[0-9]+$"),
    list("-+.0123456789"),
)


def _yaml_problem(exc: yaml.YAMLError) -> str:
    """One line: PyYAML's problem and where it is (line and column, 1-based)."""
    mark = getattr(exc, "problem_mark", None)
    problem = getattr(exc, "problem", None) or str(exc)
    where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
    return " ".join(f"{problem}{where}".split())


def read_yaml(path, *, error: type[ValueError] = ConfigError, what: str = "configuration"):
    """The parsed content of the YAML file ``path`` (:class:`StrictLoader`)."""
    path = Path(path)
    if not path.is_file():
        raise error(f"{path}: no such {what} file")
    try:
        return yaml.load(path.read_text(), Loader=StrictLoader)
    except yaml.YAMLError as exc:
        raise error(f"{path}: not valid YAML: {_yaml_problem(exc)}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise error(f"{path}: unreadable ({exc})") from None


def load_config(path, schema: type, *, error: type[ValueError] = ConfigError, what: str = ""):
    """The ``schema`` dataclass read from the YAML file ``path`` (module doc)."""
    raw = read_yaml(path, error=error, what=what or "configuration")
    return from_data(schema, raw, source=str(path), error=error)


def from_data(schema: type, raw, *, source: str = "<dict>", error: type[ValueError] = ConfigError):
    """The ``schema`` dataclass from parsed YAML ``raw``; errors name ``source`` and the key."""
    return _Reader(source, error).value(schema, raw, "")


def _short(value) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _describe(args) -> str:
    """``(str, float, None)`` -> "a text or a number" (one-line error text)."""
    words = []
    for tp in [a for a in args if a is not type(None)] or args:  # null is allowed, not asked
        if typing.get_origin(tp) is Literal:
            words += [repr(a) for a in typing.get_args(tp)]
        elif dc.is_dataclass(tp) or typing.get_origin(tp) is dict:
            words.append("a mapping")
        elif typing.get_origin(tp) is tuple:
            words.append("a list")
        else:
            names = {bool: "true or false", int: "an integer", float: "a number", str: "a text"}
            words.append(names.get(tp, "nothing" if tp is type(None) else repr(tp)))
    return words[0] if len(words) == 1 else ", ".join(words[:-1]) + " or " + words[-1]


def _key(where: str, key) -> str:
    if key == "":
        return where
    return f"{where}.{key}" if where else str(key)


class _Reader:
    def __init__(self, source: str, error: type[ValueError]) -> None:
        self.source, self.error = source, error

    def fail(self, where: str, message: str):
        raise self.error(f"{self.source}: {where or '<top>'}: {message}")

    # ----------------------------------------------------------------- values
    def value(self, tp, raw, where: str, bounds=None):
        origin, args = typing.get_origin(tp), typing.get_args(tp)
        if dc.is_dataclass(tp):
            return self.dataclass(tp, raw, where)
        if origin is Literal:
            return self.choice(args, raw, where, re.sub(r"\[\d+\]$", "", where).rsplit(".")[-1])
        if origin in (Union, types.UnionType):
            return self.union(args, raw, where, bounds)
        if origin is tuple:
            return self.tuple(args, raw, where, bounds)
        if origin is dict:
            return self.mapping(args, raw, where, bounds)
        return self.scalar(tp, raw, where, bounds)

    def choice(self, options, raw, where: str, noun: str):
        if isinstance(raw, bool) or raw not in options:
            self.fail(where, f"unknown {noun} {_short(raw)}, expected one of {options}")
        return raw

    def scalar(self, tp, raw, where: str, bounds):
        if tp is type(None):
            if raw is not None:
                self.fail(where, f"expected nothing (null), got {_short(raw)}")
            return None
        if tp is bool:
            if not isinstance(raw, bool):
                self.fail(where, f"expected true or false, got {_short(raw)}")
            return raw
        if tp is str:
            if not isinstance(raw, str):
                self.fail(where, f"expected a text, got {_short(raw)}")
            return raw
        if tp is Any:
            return raw
        if tp not in (int, float):
            raise TypeError(f"unsupported configuration type {tp!r} at {where}")
        integer = tp is int
        if isinstance(raw, bool) or not isinstance(raw, int if integer else int | float):
            self.fail(
                where, f"expected {'an integer' if integer else 'a number'}, got {_short(raw)}"
            )
        if not math.isfinite(raw):
            self.fail(where, f"expected a finite number, got {raw!r}")
        self.bounds(where, raw, bounds, integer)
        return raw if integer else float(raw)

    def bounds(self, where: str, x, bounds, integer: bool) -> None:
        if bounds is None:
            return
        lo, hi = bounds
        if (lo is not None and x < lo) or (hi is not None and x > hi):
            kind = "an integer" if integer else "a number"
            if hi is None:
                self.fail(where, f"expected {kind} >= {lo}, got {x!r}")
            low = "-inf" if lo is None else lo
            self.fail(where, f"expected {kind} in [{low}, {hi}], got {x!r}")

    def union(self, args, raw, where: str, bounds):
        if type(None) in args and raw is None:
            return None
        options = [a for a in args if a is not type(None)]
        if all(dc.is_dataclass(a) and hasattr(a, "KIND") for a in options):
            return self.tagged(options, raw, where)
        for tp in options:  # a mapping or a list: the option of that shape names the problem
            shape = dict if dc.is_dataclass(tp) else typing.get_origin(tp)
            if shape in (dict, tuple) and isinstance(raw, dict if shape is dict else list | tuple):
                return self.value(tp, raw, where, bounds)
        for tp in options:
            try:
                return self.value(tp, raw, where, bounds)
            except self.error:
                pass
        self.fail(where, f"expected {_describe(args)}, got {_short(raw)}")

    def tagged(self, classes, raw, where: str):
        kinds = {c.KIND: c for c in classes}
        if not isinstance(raw, dict):
            self.fail(
                where, f"expected a mapping with kind: one of {list(kinds)}, got {_short(raw)}"
            )
        kind = raw.get("kind")
        if kind not in kinds:
            self.fail(
                _key(where, "kind"), f"unknown kind {_short(kind)}, expected one of {list(kinds)}"
            )
        return self.dataclass(kinds[kind], {k: v for k, v in raw.items() if k != "kind"}, where)

    def tuple(self, args, raw, where: str, bounds):
        if not isinstance(raw, list | tuple):
            self.fail(where, f"expected a list, got {_short(raw)}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(self.value(args[0], v, f"{where}[{i}]", bounds) for i, v in enumerate(raw))
        if len(raw) != len(args):
            self.fail(where, f"expected a list of {len(args)} values, got {len(raw)}")
        return tuple(
            self.value(t, v, f"{where}[{i}]", bounds)
            for i, (t, v) in enumerate(zip(args, raw, strict=True))
        )

    def mapping(self, args, raw, where: str, bounds):
        if not isinstance(raw, dict):
            self.fail(where, f"expected a mapping, got {_short(raw)}")
        k_tp, v_tp = args
        out = {}
        for k, v in raw.items():
            if typing.get_origin(k_tp) is Literal:
                self.choice(typing.get_args(k_tp), k, _key(where, k), "key")
            else:
                self.value(k_tp, k, _key(where, k))
            out[k] = self.value(v_tp, v, _key(where, k), bounds)
        return out

    # ----------------------------------------------------------------- dataclasses
    def dataclass(self, cls, raw, where: str):
        if not isinstance(raw, dict):
            self.fail(where, f"expected a mapping, got {_short(raw)}")
        hints = typing.get_type_hints(cls)
        fields = {
            f.name: f for f in dc.fields(cls) if f.init and f.metadata.get("yaml", 0) is not None
        }
        for key in raw:
            if key not in fields:
                self.fail(_key(where, key), f"unknown field (expected one of {sorted(fields)})")
        kwargs = {}
        for name, f in fields.items():
            if name not in raw:
                if f.default is dc.MISSING and f.default_factory is dc.MISSING:
                    self.fail(_key(where, name), "missing")
                continue
            tp = f.metadata.get("yaml", hints[name])
            kwargs[name] = self.value(tp, raw[name], _key(where, name), f.metadata.get("range"))
        try:
            for name, value in kwargs.items():
                if "convert" in fields[name].metadata:
                    kwargs[name] = fields[name].metadata["convert"](value)
            obj = cls(**kwargs)
        except self.error as exc:  # the class's own checks name the field
            raise self.error(f"{self.source}: {exc}") from None
        except (TypeError, ValueError) as exc:  # a value check of the class: name the key
            raise self.error(f"{self.source}: {where + ': ' if where else ''}{exc}") from None
        if hasattr(obj, "checked"):
            obj = obj.checked(raw, lambda key, message: self.fail(_key(where, key), message))
        return obj
