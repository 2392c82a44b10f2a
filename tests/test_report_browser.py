"""The report page in a real browser: headless Chromium (Debian's ``chromium``, which
``scripts/setup.sh`` installs where it can) driven by playwright.

The page loads with no console error, every image decodes and every link resolves, and a
flagged model's "not trustworthy" statement is visible.  Skips, saying why, where playwright
or Chromium is missing.
"""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path
from urllib.parse import unquote, urlparse

import pytest

pytestmark = pytest.mark.slow

#: What Chromium needs to start headless on a machine with no network but the registries:
#: without the background-networking flags it stalls on the closed network.
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update",
                 "--disable-sync"]  # fmt: skip


def chromium_path() -> str | None:
    """Debian's Chromium, if installed."""
    for name in ("chromium", "chromium-browser"):
        found = shutil.which(name)
        if found:
            return found
    return None


@pytest.fixture(scope="module")
def browser():
    sync_api = pytest.importorskip(
        "playwright.sync_api", reason="playwright is not installed (pip install -e '.[dev]')"
    )
    exe = chromium_path()
    if exe is None:
        pytest.skip("no chromium on PATH: scripts/setup.sh installs Debian's package as root "
                    "with apt-get; install it with apt-get install chromium")  # fmt: skip
    with sync_api.sync_playwright() as p, tempfile.TemporaryDirectory() as profile:
        ctx = p.chromium.launch_persistent_context(
            profile, executable_path=exe, headless=True, args=CHROMIUM_ARGS,
            viewport={"width": 1200, "height": 900},
        )  # fmt: skip
        yield ctx
        ctx.close()


def open_page(browser, path: Path):
    """``(page, problems)``: ``path`` loaded, with every console error, page error and
    failed request collected in ``problems``."""
    page = browser.new_page()
    problems: list[str] = []
    page.on("console", lambda m: problems.append(f"console {m.type}: {m.text}")
            if m.type in ("error", "warning") else None)  # fmt: skip
    page.on("pageerror", lambda e: problems.append(f"page error: {e}"))
    page.on("requestfailed", lambda r: problems.append(f"request failed: {r.url}"))
    page.goto(path.resolve().as_uri(), wait_until="load")
    return page, problems


def _local(url: str) -> Path:
    return Path(unquote(urlparse(url).path))


def test_the_page_loads_clean_and_every_image_and_link_resolves(browser, dry_report):
    page, problems = open_page(browser, dry_report / "index.html")
    try:
        imgs = page.eval_on_selector_all(
            "img", "els => els.map(e => [e.src, e.complete, e.naturalWidth])"
        )
        assert len(imgs) == 5
        for src, complete, width in imgs:
            assert complete and width > 100, src  # decoded, not a broken-image icon
        links = page.eval_on_selector_all("a[href]", "els => els.map(e => e.href)")
        assert links
        for url in links:
            parsed = urlparse(url)
            assert parsed.scheme == "file", url  # offline: nothing from elsewhere
            if parsed.fragment:
                assert page.locator(f"#{parsed.fragment}").count() == 1, url
            else:
                assert _local(url).is_file(), url
        assert page.locator("h1").inner_text().startswith("What the robot learned")
        assert page.get_by_text("Safe to use between x =").is_visible()
    finally:
        page.close()
    assert problems == []


def test_a_flagged_model_shows_where_not_to_trust_it(browser, flagged_report):
    page, problems = open_page(browser, flagged_report / "index.html")
    try:
        bad = page.locator("ul.verdict li.bad")
        assert bad.count() >= 1
        assert "Do not use this model" in bad.first.inner_text()
        flag = page.locator("ul.verdict li", has_text="Not trustworthy")
        assert flag.count() >= 1 and flag.first.is_visible()
        assert page.get_by_text("Safe to use").count() == 0
    finally:
        page.close()
    assert problems == []


#: Chromium's software WebGL says when it reads pixels back: a performance note, not an error.
_GL_NOTE = "GL Driver Message"


def _screenshot(page, path: Path):
    """The page's pixels (``(h, w, 3)`` uint8) after its first frames have rendered."""
    import numpy as np
    from PIL import Image

    page.screenshot(path=str(path))
    with Image.open(path) as im:
        return np.asarray(im.convert("RGB"))


def _distinct_colors(pixels) -> int:
    import numpy as np

    return int(np.unique(pixels.reshape(-1, 3), axis=0).shape[0])


def _render(browser, path: Path, shot: Path):
    page, problems = open_page(browser, path)
    try:
        page.wait_for_selector("canvas", timeout=30_000)
        page.wait_for_timeout(2500)  # the viewer's first frames (software WebGL)
        return _screenshot(page, shot), [p for p in problems if _GL_NOTE not in p]
    finally:
        page.close()


@pytest.mark.drake
def test_a_replay_renders_the_recorded_scene(browser, sim_replays, dry_report, tmp_path):
    import numpy as np
    from pydrake.geometry import Meshcat

    from affordance.pipeline.page import write_index
    from affordance.station.meshcat import export_html

    sim, index = sim_replays
    report = tmp_path / "report"  # a report page listing the replays
    shutil.copytree(dry_report, report)
    shutil.copytree(sim / "replays", report / "replays")
    write_index(report)
    page, problems = open_page(browser, report / "index.html")
    try:
        links = page.eval_on_selector_all("a[href*='replays/']", "els => els.map(e => e.href)")
    finally:
        page.close()
    assert problems == [] and len(links) == len(index["replays"]) == 3
    blank = tmp_path / "blank.html"
    blank.write_text("<!DOCTYPE html><html><body></body></html>")
    page, _ = open_page(browser, blank)
    blank_px = _screenshot(page, tmp_path / "blank.png")
    page.close()
    empty_px, _ = _render(browser, export_html(Meshcat(), tmp_path / "empty.html"),
                          tmp_path / "empty.png")  # fmt: skip
    for url in links:
        px, errors = _render(browser, _local(url), tmp_path / (_local(url).stem + ".png"))
        assert errors == [], url
        assert _distinct_colors(px) > 50 * _distinct_colors(blank_px), url  # not a blank page
        # and not the empty viewer: the station (arms, table, object) is drawn
        changed = np.any(np.abs(px.astype(int) - empty_px.astype(int)) > 30, axis=2).mean()
        assert changed > 0.02, (url, changed)
