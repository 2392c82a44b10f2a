"""The layers of docs/ARCHITECTURE.md hold: the import-linter contracts in pyproject.toml
(a backward import fails here), one step loop, and module-level imports in the core."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PACKAGE = REPO / "affordance"

#: Where a function-local import is still allowed: optional or heavy dependencies that a
#: module must not pull in at import time (plots, Ray, Meshcat, torch/gpytorch, pandas in
#: a cold path).
OPTIONAL = ("matplotlib", "ray", "torch", "gpytorch", "pydrake.geometry", "pandas",
            "pydrake.multibody.meshcat")  # fmt: skip

#: The packages whose modules import at module level (the simulation core and what rests
#: on it directly).
MODULE_LEVEL = ("world", "procedures")


def test_import_linter_contracts_are_kept() -> None:
    importlinter = pytest.importorskip("importlinter.cli")
    rc = importlinter.lint_imports(
        config_filename=str(REPO / "pyproject.toml"), no_cache=True, no_logo=True
    )
    assert rc == 0, "a layer contract is broken: run `lint-imports` for the import chain"


def _calls_named(name: str) -> list[str]:
    out = []
    for path in sorted(PACKAGE.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if (
                isinstance(node, ast.Call)
                and isinstance(node.func, ast.Attribute)
                and node.func.attr == name
            ):
                out.append(f"{path.relative_to(REPO)}:{node.lineno}")
    return out


def test_exactly_one_function_advances_the_plant() -> None:
    """``AdvanceTo`` is called only in the core's loop (affordance/world/loop.py)."""
    calls = _calls_named("AdvanceTo")
    assert calls and all(c.startswith("affordance/world/loop.py:") for c in calls), calls


@pytest.mark.parametrize("package", MODULE_LEVEL)
def test_core_imports_at_module_level(package: str) -> None:
    local = []
    for path in sorted((PACKAGE / package).rglob("*.py")):
        tree = ast.parse(path.read_text(), str(path))
        for fn in ast.walk(tree):
            if not isinstance(fn, ast.FunctionDef | ast.AsyncFunctionDef):
                continue
            for node in ast.walk(fn):
                if isinstance(node, ast.Import | ast.ImportFrom):
                    names = (
                        [node.module]
                        if isinstance(node, ast.ImportFrom)
                        else [a.name for a in node.names]
                    )
                    if not all(str(n).startswith(OPTIONAL) for n in names):
                        local.append(f"{path.relative_to(REPO)}:{node.lineno} {names}")
    assert not local, local
