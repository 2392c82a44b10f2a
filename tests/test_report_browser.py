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
