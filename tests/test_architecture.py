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
#: a cold path, the notebook runner of ``affordance run --studies``, filterpy: only the
#: Kalman filter's reference backend uses it, ~1 s to import).
OPTIONAL = ("matplotlib", "ray", "torch", "gpytorch", "pydrake.geometry", "pandas",
            "pydrake.multibody.meshcat", "nbclient", "nbformat", "IPython", "playwright",
            "filterpy")  # fmt: skip

#: What the command line imports when a command runs, not at start: the library, scipy
#: and pydrake (``affordance --help`` in ~0.5 s instead of ~5 s; affordance/cli/__init__).
CLI_LAZY = ("affordance", "scipy", "pydrake")

#: The packages and modules whose functions import only what :data:`OPTIONAL` allows
#: (:data:`CLI_LAZY` too in the CLI); the others have not been cleaned up yet.
MODULE_LEVEL = ("world", "procedures", "pipeline", "cli", "campaign", "gp", "query",
                "signals", "limit_surface", "dataset", "_datafile.py", "friction.py",
                "station/modelgen.py")  # fmt: skip

#: ``(module, imported)`` left as they are while another change rewrites the module.
PENDING: set[tuple[str, str]] = set()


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


def _allowed(name: str, allowed: tuple[str, ...]) -> bool:
    return any(name == m or name.startswith(m + ".") for m in allowed)


def _local_imports(path: Path):
    """``(line, imported module)`` of every import inside a function of ``path``."""
    tree = ast.parse(path.read_text(), str(path))
    for fn in ast.walk(tree):
        if isinstance(fn, ast.FunctionDef | ast.AsyncFunctionDef):
            for node in ast.walk(fn):
                if isinstance(node, ast.ImportFrom):
                    yield node.lineno, "." * node.level + str(node.module)
                elif isinstance(node, ast.Import):
                    yield from ((node.lineno, a.name) for a in node.names)


@pytest.mark.parametrize("package", MODULE_LEVEL)
def test_function_local_imports_only_of_optional_modules(package: str) -> None:
    """A function imports only an optional or heavy module (:data:`OPTIONAL`); everything
    else is imported at the top of the module, so the import graph (and import-linter's
    layers) is the one a reader sees."""
    root = PACKAGE / package
    paths = [root] if root.suffix == ".py" else sorted(root.rglob("*.py"))
    allowed = OPTIONAL + (CLI_LAZY if package == "cli" else ())
    local = [
        f"{rel}:{line} {name}"
        for path in paths
        for rel in [str(path.relative_to(REPO))]
        for line, name in _local_imports(path)
        if not _allowed(name, allowed) and (rel, name) not in PENDING
    ]
    assert paths and not local, local


def test_the_local_import_check_sees_a_local_import(tmp_path: Path) -> None:
    path = tmp_path / "m.py"
    path.write_text("def f():\n    from affordance.gp import io\n    import matplotlib\n")
    names = [n for _, n in _local_imports(path)]
    assert names == ["affordance.gp", "matplotlib"]
    assert not _allowed(names[0], OPTIONAL) and _allowed(names[1], OPTIONAL)
    assert _allowed("affordance.gp", CLI_LAZY) and not _allowed("scipyx", CLI_LAZY)
