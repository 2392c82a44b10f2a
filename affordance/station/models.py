"""The model package ``affordance_models``: where it is and how a Drake parser finds it.

The model files live in the Python package ``drake_models`` (shipped in the wheel) which is
also a ROS-style package named ``affordance_models`` (``drake_models/package.xml``); files
are referenced as ``package://affordance_models/<path>``.  Never use
``package://drake_models/...``: Drake's own package of that name is downloaded at run time
and fails offline.

>>> package_path().joinpath("package.xml").is_file()
True
>>> resolve_url("package://affordance_models/arm/arm7.sdf").endswith("arm7.sdf")
True
"""

from __future__ import annotations

import contextlib
import importlib.resources
import os
from functools import cache
from pathlib import Path

__all__ = [
    "PACKAGE_NAME",
    "add_package",
    "package_map",
    "package_path",
    "resolve_url",
    "url_for",
]

#: The ROS package name of ``drake_models/package.xml``.
PACKAGE_NAME = "affordance_models"


@cache
def package_path() -> Path:
    """The folder of the installed ``drake_models`` package (holds ``package.xml``)."""
    import drake_models

    # A regular install: the package's folder.  An editable install made before
    # drake_models/__init__.py existed sees a namespace package: search its path entries.
    candidates = [Path(drake_models.__file__).parent] if drake_models.__file__ else []
    candidates += [Path(p) for p in getattr(drake_models, "__path__", [])]
    with contextlib.suppress(NotADirectoryError, TypeError):
        candidates.append(Path(str(importlib.resources.files("drake_models"))))
    for path in candidates:
        if (path / "package.xml").is_file():
            return path
    raise RuntimeError(
        f"drake_models has no package.xml (looked in {[str(p) for p in candidates]}); "
        "install the affordance wheel unzipped (pip does) or use an editable install"
    )


def add_package(parser) -> None:
    """Register ``affordance_models`` in ``parser``'s package map (once; idempotent)."""
    pm = parser.package_map()
    if not pm.Contains(PACKAGE_NAME):
        pm.AddPackageXml(str(package_path() / "package.xml"))


def package_map():
    """A Drake ``PackageMap`` with only ``affordance_models`` in it."""
    from pydrake.multibody.parsing import PackageMap

    pm = PackageMap.MakeEmpty()
    pm.AddPackageXml(str(package_path() / "package.xml"))
    return pm


def resolve_url(url: str) -> str:
    """The file path of a ``package://affordance_models/...`` URL (or a plain path).

    Raises ``ValueError`` naming the URL if the package is unknown or the file is missing.
    """
    prefix = f"package://{PACKAGE_NAME}/"
    if url.startswith("package://"):
        if not url.startswith(prefix):
            raise ValueError(f"unknown package in {url!r}; only {prefix}... is available")
        path = package_path() / url[len(prefix) :]
    elif url.startswith("file://"):
        path = Path(url[len("file://") :])
    else:
        path = Path(url)
    if not path.is_file():
        raise ValueError(f"model file not found: {url!r} (looked at {path})")
    return str(path)


def url_for(path: str | os.PathLike) -> str:
    """``package://affordance_models/...`` for a file inside the package, else its path."""
    path = Path(path).resolve()
    try:
        rel = path.relative_to(package_path().resolve())
    except ValueError:
        return str(path)
    return f"package://{PACKAGE_NAME}/{rel.as_posix()}"
