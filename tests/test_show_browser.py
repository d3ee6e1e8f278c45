"""`eegrasp show` pages in a real browser: Debian's chromium, headless, driven by playwright.

Each page must load from disk with no console errors, draw the object's colour in the 3D view, and
change its picture when a layer is switched off or the posture slider moves. Skips with the reason
when chromium or playwright is missing locally; CI installs both (.ci/run).
"""

from __future__ import annotations

import io
import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import REPO, run_cli
from tests.show_helpers import hue_mask, make_plan

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
FLAGS = ["--headless=new", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-extensions", "--disable-sync", "--no-first-run", "--mute-audio",
         "--use-angle=swiftshader", "--enable-unsafe-swiftshader"]  # software WebGL, no GPU


@pytest.fixture(scope="module")
def browser():
    """One headless chromium for the module."""
    if CHROMIUM is None:
        pytest.skip("chromium not installed (CI installs Debian's chromium; locally: apt-get install chromium)")
    sync_api = pytest.importorskip("playwright.sync_api", reason="playwright not installed (pip install -e '.[test]')")
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
        yield b
        b.close()


@pytest.fixture(scope="module")
def pages(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """A plan page and a search gallery (three plans, JSON Lines), made with the CLI."""
    d = tmp_path_factory.mktemp("pages")
    p01, p02 = make_plan(d / "p01.json"), make_plan(d / "p02.json", "object02.yaml")
    jsonl = d / "search.jsonl"
    jsonl.write_text("".join(json.dumps(json.loads(p.read_text()), separators=(",", ":")) + "\n"
                             for p in (p01, p02, p01)))
    out = {}
    for name, src in (("plan", p01), ("gallery", jsonl)):
        out[name] = d / f"{name}.html"
        r = run_cli("show", str(src), "-o", str(out[name]), cwd=REPO)
        assert r.returncode == 0, r.stderr
    return out


def _open(browser, path: Path):
    page = browser.new_page(viewport={"width": 1000, "height": 700})
    errors: list[str] = []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.on("request", lambda r: errors.append(f"network request {r.url}") if not r.url.startswith(
        ("file:", "data:", "blob:")) else None)
    page.goto(path.as_uri())
    page.wait_for_function("window.eegraspReady !== undefined", timeout=60_000)
    page.evaluate("window.eegraspReady")
    page.wait_for_timeout(300)
    return page, errors


def _shot(page) -> np.ndarray:
    from PIL import Image

    box = page.locator("#plot").bounding_box()
    png = page.screenshot(clip=box)
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))


def test_plan_page_renders_and_layers_toggle(browser, pages: dict[str, Path]) -> None:
    page, errors = _open(browser, pages["plan"])
    img = _shot(page)
    h, w, _ = img.shape
    blue = hue_mask(img, "object")
    assert blue.mean() > 0.005, "the object's colour is not on the canvas"
    rows, cols = np.nonzero(blue)
    assert 0.1 * h < rows.mean() < 0.9 * h and 0.1 * w < cols.mean() < 0.9 * w  # in the view, not at an edge
    page.locator("input[data-layer=object]").uncheck()
    page.wait_for_timeout(300)
    hidden = _shot(page)
    assert hue_mask(hidden, "object").sum() < 0.2 * blue.sum()
    page.locator("input[data-layer=object]").check()
    page.locator("#posture").fill("0")  # open hand
    page.wait_for_timeout(300)
    assert page.locator("#posture-name").inner_text() == "open"
    assert np.mean(np.abs(_shot(page).astype(int) - img.astype(int)) > 30) > 0.01
    assert errors == []
    page.close()


def test_search_gallery_selects_a_plan(browser, pages: dict[str, Path]) -> None:
    page, errors = _open(browser, pages["gallery"])
    assert page.locator("#entry option").count() == 3
    first = page.locator("#title").inner_text()
    page.locator("#entry").select_option("1")
    page.wait_for_timeout(500)
    assert "object02" in page.locator("#title").inner_text() and "object01" in first
    assert hue_mask(_shot(page), "object").mean() > 0.005
    assert errors == []
    page.close()
