"""The workbook as a student sees it: JupyterLab started by `make lab`, driven in headless Chromium.

For each notebook: open it, Run All, and require that every check cell shows its verdict
("Correct" in the source notebooks, "Not attempted" in the practice copy), that no cell shows an
error, that every plotting cell shows a picture and the widget renders, that the page logs no
JavaScript error, and that the notebooks on disk are unchanged.  The source runs in the Light
theme and the practice copy in the Dark one, where the check message must stay readable.  One
wrong answer is typed into the practice copy through the page, and its named mistake must appear.
A screenshot per notebook and theme goes to build/browser/.

Needs Debian's chromium (/usr/bin/chromium) and playwright from PyPI; no browser download.
"""

from __future__ import annotations

import hashlib
import re
import shutil
import subprocess
from pathlib import Path

import nbformat
import pytest
from browser_helpers import (
    CURRENT,
    ROOT,
    SHOTS,
    Lab,
    log,
    needs_chromium,
    notebook_in_view,
    open_notebook,
    run_all,
    save_and_reopen,
)

NOTEBOOKS = sorted(p.stem for p in (ROOT / "notebooks").glob("*.ipynb"))

pytestmark = [needs_chromium, pytest.mark.usefixtures("watchdog")]
pytest.importorskip("playwright.sync_api")

PLOT_WORDS = ("plot.", "plt.")


def _digest(folder: Path) -> dict:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(folder.glob("*.ipynb"))}


@pytest.fixture(scope="module")
def practice(tmp_path_factory):
    out = tmp_path_factory.mktemp("practice") / "practice"
    subprocess.run([str(ROOT / ".venv" / "bin" / "orientlab"), "release", "--source",
                    str(ROOT / "notebooks"), "--out", str(out)], check=True, capture_output=True)
    return out


def _cells(page) -> list[dict]:
    return page.evaluate(
        f"""() => [...document.querySelectorAll('{CURRENT} .jp-Notebook .jp-Cell')].map(c => ({{
            code: c.classList.contains('jp-CodeCell'),
            source: c.querySelector('.jp-InputArea-editor') ?
                    c.querySelector('.jp-InputArea-editor').innerText : '',
            output: c.querySelector('.jp-OutputArea') ? c.querySelector('.jp-OutputArea').innerText : '',
            errors: c.querySelectorAll('[data-mime-type="application/vnd.jupyter.error"],'
                                       + '.jp-OutputArea-output[data-mime-type*="stderr"]').length,
            images: c.querySelectorAll('.jp-OutputArea img').length,
            alts: [...c.querySelectorAll('.jp-OutputArea img')].map(i => i.getAttribute('alt') || ''),
            widgets: c.querySelectorAll('.jp-OutputArea .widget-slider, .jp-OutputArea .jupyter-widgets')
                      .length,
            results: [...c.querySelectorAll('.orientlab-result')].map(r => {{
                const s = getComputedStyle(r);
                return {{text: r.innerText, color: s.color, background: s.backgroundColor}};
            }}),
        }}))""")


def _shoot_cells(page, stem: Path):
    """A picture of every plotting cell and of every check result, for people to look at."""
    cells = notebook_in_view(page).locator(".jp-Cell")
    for i in range(cells.count()):
        cell = cells.nth(i)
        if cell.locator(".orientlab-result, .jp-OutputArea img").count():
            cell.scroll_into_view_if_needed()
            cell.screenshot(path=f"{stem}-cell{i:02d}.png")


def _luminance(css: str) -> float:
    r, g, b = (int(x) / 255 for x in re.findall(r"\d+", css)[:3])
    lin = [c / 12.92 if c <= 0.03928 else ((c + 0.055) / 1.055) ** 2.4 for c in (r, g, b)]
    return 0.2126 * lin[0] + 0.7152 * lin[1] + 0.0722 * lin[2]


def contrast(fg: str, bg: str) -> float:
    a, b = sorted((_luminance(fg), _luminance(bg)), reverse=True)
    return (a + 0.05) / (b + 0.05)


def _check_notebook(page, name: str, verdict: str, errors: list):
    nb = nbformat.read(ROOT / "notebooks" / f"{name}.ipynb", as_version=4)
    sources = [c.source for c in nb.cells]
    checks = sum(1 for s in sources if s.startswith("check("))
    plots = [s for s in sources if any(w in s for w in PLOT_WORDS) and "check(" not in s]
    cells = _cells(page)
    assert len(cells) == len(sources), f"{name}: {len(cells)} cells shown, {len(sources)} in the file"
    results = [r for c in cells for r in c["results"]]
    assert len(results) == checks, f"{name}: {len(results)} check results for {checks} check cells"
    for r in results:
        assert verdict in r["text"], f"{name}: {r['text'][:200]}"
        assert contrast(r["color"], r["background"]) >= 4.5, f"{name}: unreadable check message {r}"
    for c in cells:
        assert c["errors"] == 0, f"{name}: a cell shows an error: {c['source'][:80]!r}: {c['output'][:300]}"
        assert "Traceback" not in c["output"], f"{name}: {c['output'][:300]}"
    drawn = [c for c in cells if c["code"] and any(w in c["source"] for w in PLOT_WORDS)
             and "check(" not in c["source"]]
    assert len(drawn) == len(plots)
    for c in drawn:
        if "rpy_explorer" in c["source"]:
            assert c["widgets"] > 0, f"{name}: the roll-pitch-yaw sliders do not render"
        assert c["images"] > 0, f"{name}: no picture under {c['source'][:80]!r}"
    for c in cells:
        assert all(len(alt) > 20 for alt in c["alts"]), f"{name}: a picture without alt text {c['alts']}"
    assert not errors, f"{name}: the page logged JavaScript errors: {errors[:5]}"


@pytest.mark.parametrize("theme, copy", [("JupyterLab Light", "source"), ("JupyterLab Dark", "practice")])
def test_every_notebook_runs_in_the_browser(browser, practice, tmp_path, theme, copy):
    folder = ROOT / "notebooks" if copy == "source" else practice
    verdict = "Correct" if copy == "source" else "Not attempted"
    before = _digest(folder)
    log("start JupyterLab on", folder, theme)
    lab = Lab(folder, tmp_path, theme)
    shots = SHOTS / theme.split()[-1].lower()
    shots.mkdir(parents=True, exist_ok=True)
    try:
        for name in NOTEBOOKS:
            page, errors = open_notebook(browser, lab, name)
            try:
                run_all(page)
                page.screenshot(path=str(shots / f"{copy}-{name}.png"))
                _shoot_cells(page, shots / f"{copy}-{name}")
                _check_notebook(page, name, verdict, errors)
            finally:
                page.close()
    finally:
        lab.close()
    assert _digest(folder) == before, "running the notebooks in the browser changed them on disk"


def test_a_wrong_answer_typed_in_the_practice_copy_is_named(browser, practice, tmp_path):
    work = tmp_path / "work"
    shutil.copytree(practice, work)
    lab = Lab(work, tmp_path / "lab", "JupyterLab Light")
    try:
        page, errors = open_notebook(browser, lab, "02-principal-rotations")
        try:
            editor = notebook_in_view(page).locator(".jp-CodeCell .jp-InputArea-editor").filter(
                has_text="R_x = ...")
            editor.click()
            page.keyboard.press("Control+a")
            page.keyboard.type("R_x = S.rot_x().T")
            run_all(page)
            notebook_in_view(page).locator(".orientlab-result").first.scroll_into_view_if_needed()
            page.screenshot(path=str(SHOTS / "wrong-answer-02.png"))
            texts = [r["text"] for c in _cells(page) for r in c["results"]]
            assert any("Not yet" in t and "transpose" in t for t in texts), texts
            assert not errors, errors
        finally:
            page.close()
    finally:
        lab.close()


def test_the_sliders_redraw_and_a_saved_notebook_keeps_its_picture(browser, practice, tmp_path):
    """The roll-pitch-yaw sliders redraw the frame; saved and reopened with no kernel, the notebook
    shows the last picture and its sliders, not "Error displaying widget: model not found"."""
    work = tmp_path / "work"
    shutil.copytree(practice, work)
    name = "04-euler-angles"
    lab = Lab(work, tmp_path / "lab", "JupyterLab Light")
    find = (f"[...document.querySelectorAll('{CURRENT} .jp-CodeCell')]"
            ".find(c => /rpy_explorer\\(/.test(c.innerText))")
    try:
        page, errors = open_notebook(browser, lab, name)
        try:
            run_all(page)
            cell = notebook_in_view(page).locator(".jp-CodeCell").filter(has_text="plot.rpy_explorer(")
            alt = cell.locator(".jp-OutputArea img").first.get_attribute("alt")
            assert "roll 20, pitch 10, yaw 45 deg" in alt
            cell.locator(".widget-slider .noUi-handle").first.focus()
            for _ in range(5):
                page.keyboard.press("ArrowRight")
            page.wait_for_function(
                f"() => /roll 25, pitch 10, yaw 45 deg/.test({find}.querySelector('.jp-OutputArea img').alt)",
                timeout=30_000)
            log("  slider moved the picture to roll 25")
            cell.scroll_into_view_if_needed()
            page.screenshot(path=str(SHOTS / "slider-moved-04.png"))
        except BaseException:
            page.close()
            raise
        page, errors = save_and_reopen(browser, lab, name, page, errors)
        try:
            cell = notebook_in_view(page).locator(".jp-CodeCell").filter(has_text="plot.rpy_explorer(")
            cell.locator(".jp-OutputArea img").first.wait_for(timeout=60_000)
            page.wait_for_timeout(1500)
            assert "model not found" not in cell.inner_text(), "the saved sliders are gone"
            assert cell.locator(".widget-slider").count() == 3
            alt = cell.locator(".jp-OutputArea img").first.get_attribute("alt")
            assert "roll 25, pitch 10, yaw 45 deg" in alt
            cell.scroll_into_view_if_needed()
            page.screenshot(path=str(SHOTS / "reopened-04.png"))
            assert not errors, errors
        finally:
            page.close()
    finally:
        lab.close()
    saved = nbformat.read(work / f"{name}.ipynb", as_version=4)
    assert "application/vnd.jupyter.widget-state+json" in saved.metadata.get("widgets", {})


def _class_report(tmp_path) -> tuple[Path, dict]:
    """A gradebook of 30 over every notebook, its report; returns the page and each total."""
    from orientlab.checker.exercises import REGISTRY
    from orientlab.grading import gradebook, report

    conn = gradebook.connect(tmp_path / "g.sqlite")
    mistakes = {"principal.rot_x": "transpose", "euler.rpy_from_matrix": "degrees+no lock branch",
                "composition.compose": "reversed order", "quaternion.multiply": "scalar-last"}
    totals = {}
    for i in range(30):
        for nb in sorted({e.notebook for e in REGISTRY.values()}):
            results = []
            for ex in (e for e in REGISTRY.values() if e.notebook == nb):
                wrong = ex.id in mistakes and i % (3 + len(ex.id) % 4) == 0
                status = "incorrect" if wrong else ("not-attempted" if i % 7 == 6 else "correct")
                results.append({"exercise_id": ex.id, "score": 0.0 if status != "correct" else ex.points,
                                "max_score": ex.points, "status": status, "message": "m",
                                "diagnosis": mistakes[ex.id] if wrong else None})
            gradebook.record(conn, student=f"s{i:02d}", notebook=nb, path=None, sha256=str(i),
                             status="graded", reason="review: cell 3 touches builtins" if i == 5 else "",
                             results=results)
            totals[f"s{i:02d}"] = totals.get(f"s{i:02d}", 0) + sum(r["score"] for r in results)
    conn.close()
    report.main(db=tmp_path / "g.sqlite", out=tmp_path / "report")
    return tmp_path / "report" / "index.html", totals


def _look_at_report(page, width: int) -> None:
    """What every viewport must show: no sideways scroll of the page (wide tables scroll in their
    own box), figures drawn, described and not shrunk below the text column, names in the table."""
    sideways = page.evaluate("() => document.documentElement.scrollWidth - window.innerWidth")
    assert sideways <= 0, f"the page scrolls {sideways} px sideways at {width} px"
    images = page.evaluate("() => [...document.images].map(i => [i.naturalWidth, i.alt, "
                           "i.getBoundingClientRect().width])")
    column = page.evaluate("() => document.querySelector('h1').getBoundingClientRect().width")
    assert len(images) == 3 and all(w > 100 and len(alt) > 30 for w, alt, _ in images), images
    assert all(shown >= min(column, 440) - 1 for _, _, shown in images), (width, column, images)
    from orientlab.checker.exercises import REGISTRY

    sines = next(d.label for d in REGISTRY["principal.rot_x"].diagnoses if d.key == "transpose")
    assert sines in page.locator("#habits").evaluate("e => e.parentElement.innerText")


def test_the_class_report_reads_on_a_phone_and_a_desktop_offline(browser, tmp_path):
    """`orientlab report` on a gradebook of 30 over the whole workbook, at 390 px (a phone) and
    1280 px: no request leaves the file, no JavaScript error, no horizontal page scroll (the
    15-exercise student table scrolls inside its own box), every figure drawn and described at
    the text column's width; the student table sorts by a heading click; printed, nothing is wider
    than an A4 page (the student table becomes a list).  Screenshots of both viewports."""
    index, totals = _class_report(tmp_path)
    for width, shot in ((390, "report-390.png"), (1280, "report.png")):
        page = browser.new_page(viewport={"width": width, "height": 900})
        errors, requests = [], []
        page.on("pageerror", lambda exc, errors=errors: errors.append(str(exc)))
        page.on("console", lambda m, errors=errors: errors.append(m.text) if m.type == "error" else None)
        page.on("request", lambda r, requests=requests: requests.append(r.url))
        try:
            page.goto(index.as_uri())
            page.wait_for_load_state("load")
            _look_at_report(page, width)
            box = page.locator(".student-table")
            assert box.evaluate("e => e.scrollWidth > e.clientWidth"), "the student table is not in its box"
            if width == 1280:
                heading = page.locator("table.students thead button", has_text="total")
                heading.click()
                first = page.locator("table.students tbody tr").first.locator("th").inner_text()
                assert totals[first] == min(totals.values()), (first, totals[first])
                heading.click()
                first = page.locator("table.students tbody tr").first.locator("th").inner_text()
                assert totals[first] == max(totals.values()), (first, totals[first])
                heading.click()            # back to lowest first: the screenshot shows who needs help
            page.screenshot(path=str(SHOTS / shot), full_page=True)
            if width == 1280:              # on paper (A4 at 96 dpi): nothing wider than the page
                page.set_viewport_size({"width": 794, "height": 1123})
                page.emulate_media(media="print")
                sideways = page.evaluate("() => document.documentElement.scrollWidth - window.innerWidth")
                assert sideways <= 0, f"the printed page is {sideways} px too wide"
                assert page.locator("table.students").is_hidden()
                assert page.locator("ul.by-student li").count() == len(totals)
        finally:
            page.close()
        assert not errors, errors
        assert [u for u in requests if not u.startswith(("file:", "data:"))] == []
