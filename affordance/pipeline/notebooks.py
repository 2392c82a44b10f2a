"""Run the study notebooks (``studies/*.ipynb``) on a report and keep them as offline pages.

:func:`run_studies` executes each notebook with nbclient (a fresh ``python3`` kernel in the
notebooks' folder) on the report folder just written (``AFFORDANCE_REPORT_DIR``), saving its
figures under ``report/studies/figures/`` (``AFFORDANCE_FIGURES_DIR``), and writes
``report/studies/<name>.html`` with :func:`notebook_html`: markdown rendered
(markdown-it-py, which rich already brings), code, printed text, tables, and the figures
inline as ``data:`` images -- one file, no script, nothing fetched.  In smoke mode (``CI``
set, as in CI) the notebooks make their own dry-run data instead (:mod:`~affordance.pipeline
.studies`).  ``affordance run --studies`` calls it after the report; nbclient, nbformat
and ipykernel come with the ``studies`` (or ``dev``) extra.
"""

from __future__ import annotations

import base64
import contextlib
import html
import os
import re
from pathlib import Path

from markdown_it import MarkdownIt

import affordance
from affordance.dataset._io import atomic_write

__all__ = ["notebook_html", "run_studies", "studies_dir"]

STUDIES = "studies"
"""The notebooks' folder in the checkout, and the pages' folder in the report."""
_ANSI = re.compile(r"\x1b\[[0-9;]*[A-Za-z]")
_CSS = """body{font-family:system-ui,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;
line-height:1.45;color:#222}pre{background:#f6f8fa;padding:.6em;overflow-x:auto;font-size:.85em}
pre.src{border-left:4px solid #8ab}pre.error{background:#fdeaea}img{max-width:100%}
table{border-collapse:collapse;font-size:.9em}td,th{border:1px solid #ccc;padding:.2em .5em}
.out{margin:.4em 0 1.2em 0}"""


def studies_dir() -> Path:
    """The checkout's ``studies/`` folder (beside the ``affordance`` package); ``ValueError``
    if this installation has none (the notebooks are not packaged)."""
    path = Path(affordance.__file__).resolve().parents[1] / STUDIES
    if not path.is_dir() or not any(path.glob("*.ipynb")):
        raise ValueError(f"{path}: no study notebooks (run from a checkout of the project)")
    return path


def _text(v) -> str:
    return "".join(v) if isinstance(v, list) else str(v)


def _output(o, md) -> str:
    kind = o.get("output_type")
    if kind == "stream":
        return f"<pre>{html.escape(_ANSI.sub('', _text(o.get('text', ''))))}</pre>"
    if kind == "error":
        tb = _ANSI.sub(
            "", "\n".join(o.get("traceback") or [f"{o.get('ename')}: {o.get('evalue')}"])
        )
        return f'<pre class="error">{html.escape(tb)}</pre>'
    data = o.get("data") or {}
    if "image/png" in data:
        png = "".join(_text(data["image/png"]).split())
        base64.b64decode(png, validate=True)  # data, not markup
        return f'<img alt="figure" src="data:image/png;base64,{png}">'
    if "text/markdown" in data:
        return md.render(_text(data["text/markdown"]))
    if "text/html" in data:  # a table from the notebook's own code (pandas)
        return _text(data["text/html"])
    if "text/plain" in data:
        return f"<pre>{html.escape(_text(data['text/plain']))}</pre>"
    return ""


def notebook_html(nb, title: str) -> str:
    """An executed notebook (nbformat v4) as one offline HTML page (see the module doc)."""
    md = MarkdownIt("commonmark", {"html": False}).enable("table")
    parts = []
    for cell in nb.cells:
        if cell.cell_type == "markdown":
            parts.append(md.render(_text(cell.source)))
        elif cell.cell_type == "code":
            parts.append(f'<pre class="src">{html.escape(_text(cell.source))}</pre>')
            outs = "".join(_output(o, md) for o in cell.get("outputs", []))
            if outs:
                parts.append(f'<div class="out">{outs}</div>')
    return ('<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
            f'<title>{html.escape(title)}</title><link rel="icon" href="data:,">'
            f"<style>{_CSS}</style></head><body>{''.join(parts)}</body></html>\n")  # fmt: skip


@contextlib.contextmanager
def _env(values: dict):
    old = {k: os.environ.get(k) for k in values}
    os.environ.update({k: v for k, v in values.items() if v is not None})
    for k, v in values.items():
        if v is None:
            os.environ.pop(k, None)
    try:
        yield
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def run_studies(report_dir, *, smoke: bool, names=None, timeout_s: float = 600.0,
                progress=None) -> list[Path]:  # fmt: skip
    """Execute the study notebooks ``names`` (default every ``studies/*.ipynb``) on
    ``report_dir`` and write ``report_dir/studies/<stem>.html``; their paths.  A notebook
    that raises is still written (its error shown) and then reported: ``RuntimeError``
    naming the notebooks that failed.  ``progress``: a callable taking a message."""
    try:
        import nbformat
        from nbclient import NotebookClient
        from nbclient.exceptions import CellExecutionError
    except ImportError as exc:
        raise ValueError(f"running the studies needs nbclient, nbformat and ipykernel "
                         f"(pip install -e '.[studies]'): {exc}") from None  # fmt: skip

    src = studies_dir()
    books = sorted(src.glob("*.ipynb")) if names is None else [src / n for n in names]
    for b in books:
        if not b.is_file():
            raise ValueError(f"{b}: no such study notebook")
    out = Path(report_dir).resolve() / STUDIES
    (out / "figures").mkdir(parents=True, exist_ok=True)
    env = {"AFFORDANCE_REPORT_DIR": str(Path(report_dir).resolve()),
           "AFFORDANCE_FIGURES_DIR": str(out / "figures"), "CI": "1" if smoke else None,
           "OMP_NUM_THREADS": os.environ.get("OMP_NUM_THREADS", "1")}  # fmt: skip
    written, failed = [], []
    for book in books:
        nb = nbformat.read(book, as_version=4)
        client = NotebookClient(nb, timeout=int(timeout_s), kernel_name="python3",
                                resources={"metadata": {"path": str(src)}})  # fmt: skip
        with _env(env):
            try:
                client.execute()
            except CellExecutionError:
                failed.append(book.name)
        path = out / f"{book.stem}.html"
        atomic_write(path, notebook_html(nb, book.stem).encode("utf-8"))
        written.append(path)
        if progress is not None:
            progress(f"study {book.name}: {'FAILED' if book.name in failed else 'ok'} -> {path}")
    if failed:
        raise RuntimeError(f"study notebooks failed: {', '.join(failed)} (see {out})")
    return written
