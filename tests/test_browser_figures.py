"""A 3D picture that the student turns with the mouse, in JupyterLab as `make lab` starts it.

05's figure of Rodrigues' construction is shown as an image with alt text; "turn with the mouse"
puts it on the matplotlib widget canvas (ipympl); a drag across the canvas must change what the
canvas shows, and pressing the button again must give back an image whose alt text names the new
view (the kernel's figure turned, not only the pixels). Saved, and reopened with no kernel, the
notebook shows that picture. Screenshots go to build/browser/.

Uses the JupyterLab and Chromium helpers of tests/browser_helpers.py; one JupyterLab, one page.
"""

from __future__ import annotations

import io
import re
import shutil

import browser_helpers as browsing
import pytest

pytestmark = [browsing.needs_chromium, pytest.mark.usefixtures("watchdog")]
pytest.importorskip("playwright.sync_api")
Image = pytest.importorskip("PIL.Image")
ImageChops = pytest.importorskip("PIL.ImageChops")

NAME = "05-axis-angle"
CELL = "plot.turnable(plot.draw_rodrigues("
VIEW = re.compile(r"seen from elevation (-?\d+)°, azimuth (-?\d+)°")


def _changed_fraction(a: bytes, b: bytes) -> float:
    """The fraction of pixels that differ between two PNG screenshots of one element."""
    first, second = (Image.open(io.BytesIO(x)).convert("RGB") for x in (a, b))
    if first.size != second.size:
        return 1.0
    diff = ImageChops.difference(first, second).convert("L").point(lambda v: 255 if v > 24 else 0)
    return sum(diff.histogram()[255:]) / (first.size[0] * first.size[1])


def _view(alt: str) -> tuple[int, int]:
    match = VIEW.search(alt)
    assert match, alt
    return int(match.group(1)), int(match.group(2))


def test_a_drag_turns_the_picture_and_the_saved_notebook_keeps_it(browser, tmp_path):
    work = tmp_path / "work"
    work.mkdir()
    shutil.copy(browsing.ROOT / "notebooks" / f"{NAME}.ipynb", work)
    lab = browsing.Lab(work, tmp_path / "lab", "JupyterLab Light")
    try:
        page, errors = browsing.open_notebook(browser, lab, NAME)
        try:
            browsing.run_all(page)
            cell = browsing.notebook_in_view(page).locator(".jp-CodeCell").filter(has_text=CELL)
            image = cell.locator(".jp-OutputArea img").first
            first_alt = image.get_attribute("alt")
            assert "Rodrigues' construction" in first_alt
            before_view = _view(first_alt)
            button = cell.locator(".widget-toggle-button", has_text="turn with the mouse")
            button.click()
            canvas = cell.locator(".jupyter-matplotlib-canvas-div canvas").last
            canvas.wait_for(timeout=30_000)
            page.wait_for_timeout(2000)
            cell.scroll_into_view_if_needed()
            box = canvas.bounding_box()
            assert box and box["width"] > 200, box
            before = canvas.screenshot()
            page.screenshot(path=str(browsing.SHOTS / f"turnable-{NAME}-before.png"))
            x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
            page.mouse.move(x, y)
            page.mouse.down()
            page.mouse.move(x + 140, y + 50, steps=12)
            page.mouse.up()
            page.wait_for_timeout(2500)
            after = canvas.screenshot()
            page.screenshot(path=str(browsing.SHOTS / f"turnable-{NAME}-dragged.png"))
            changed = _changed_fraction(before, after)
            browsing.log(f"  drag changed {changed:.1%} of the canvas")
            assert changed > 0.02, f"the drag changed {changed:.2%} of the canvas"
            button.click()
            page.wait_for_function(
                "([cell, view]) => { const c = [...document.querySelectorAll('[data-orientlab-current] "
                ".jp-CodeCell')].find(e => e.innerText.includes(cell));"
                " const i = c && c.querySelector('.jp-OutputArea img');"
                " return i && i.alt.includes('seen from') && !i.alt.includes(view); }",
                arg=[CELL, "elevation {}°, azimuth {}°".format(*before_view)], timeout=30_000)
            turned_alt = image.get_attribute("alt")
            assert _view(turned_alt) != before_view, (turned_alt, before_view)
        except BaseException:
            page.close()
            raise
        page, errors = browsing.save_and_reopen(browser, lab, NAME, page, errors)
        try:
            cell = browsing.notebook_in_view(page).locator(".jp-CodeCell").filter(has_text=CELL)
            image = cell.locator(".jp-OutputArea img").first
            image.wait_for(timeout=60_000)
            assert image.evaluate("i => i.naturalWidth") > 200
            assert _view(image.get_attribute("alt")) == _view(turned_alt)
            cell.scroll_into_view_if_needed()
            page.screenshot(path=str(browsing.SHOTS / f"turnable-{NAME}-reopened.png"))
            assert not errors, errors
        finally:
            page.close()
    finally:
        lab.close()
