"""Helpers of the browser tests (tests/test_browser.py, tests/test_browser_figures.py): JupyterLab
started as `make lab` starts it, headless Chromium driven by Playwright, and the notebook in view.

Playwright is imported only by what drives the browser, so importing this file needs none; the
test files skip themselves where Chromium or Playwright is missing (:data:`needs_chromium`).
"""

from __future__ import annotations

import json
import os
import re
import secrets
import signal
import socket
import subprocess
import time
import urllib.request
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CHROMIUM = "/usr/bin/chromium"
SHOTS = ROOT / "build" / "browser"

needs_chromium = pytest.mark.skipif(not os.access(CHROMIUM, os.X_OK),
                                    reason="needs Debian's chromium: apt-get install -y chromium")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Lab:
    """`make lab` on a folder, with its own settings, workspaces and runtime dirs and a token."""

    def __init__(self, folder: Path, tmp: Path, theme: str):
        self.folder, self.port, self.token = folder, _free_port(), secrets.token_hex(16)
        settings = tmp / "settings"
        for plugin, values in {
            "@jupyterlab/apputils-extension/themes.jupyterlab-settings": {"theme": theme},
            "@jupyterlab/docmanager-extension/plugin.jupyterlab-settings": {
                "autosave": False, "autoStartDefaultKernel": True},
            "@jupyterlab/notebook-extension/tracker.jupyterlab-settings": {"windowingMode": "none"},
            "@jupyterlab/apputils-extension/notification.jupyterlab-settings": {
                "fetchNews": "false", "checkForUpdates": False},
        }.items():
            path = settings / plugin
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(json.dumps(values))
        env = {**os.environ, "JUPYTERLAB_SETTINGS_DIR": str(settings),
               "JUPYTERLAB_WORKSPACES_DIR": str(tmp / "workspaces"),
               "JUPYTER_RUNTIME_DIR": str(tmp / "runtime"), "JUPYTER_CONFIG_DIR": str(tmp / "config")}
        env.pop("MPLBACKEND", None)
        args = (f"--port={self.port} --ip=127.0.0.1 --ServerApp.token={self.token} "
                "--ServerApp.port_retries=0 --LabApp.news_url=None --LabApp.expose_app_in_browser=True")
        self.proc = subprocess.Popen(["make", "--no-print-directory", "lab", f"LAB_DIR={folder}",
                                      f"LAB_ARGS={args}"], cwd=ROOT, env=env,
                                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                     start_new_session=True)
        deadline = time.monotonic() + 90
        while time.monotonic() < deadline:
            try:
                urllib.request.urlopen(f"{self.base}/api/status?token={self.token}", timeout=2)
                return
            except OSError:
                time.sleep(0.3)
        self.close()
        raise RuntimeError("JupyterLab did not start within 90 s")

    @property
    def base(self) -> str:
        return f"http://127.0.0.1:{self.port}"

    def url(self, name: str) -> str:
        return f"{self.base}/lab/tree/{name}.ipynb?token={self.token}&reset"

    def close(self):
        try:
            os.killpg(self.proc.pid, 15)
            self.proc.wait(20)
        except (ProcessLookupError, subprocess.TimeoutExpired):
            os.killpg(self.proc.pid, 9)


#: Seconds one browser test may take before it fails instead of waiting forever.
WATCHDOG = 600


@pytest.fixture
def watchdog():
    """Fail a browser test that takes longer than :data:`WATCHDOG` (the browser test files use it)."""
    def expire(signum, frame):
        raise TimeoutError(f"the browser test took longer than {WATCHDOG} s")
    previous = signal.signal(signal.SIGALRM, expire)
    signal.alarm(WATCHDOG)
    yield
    signal.alarm(0)
    signal.signal(signal.SIGALRM, previous)



@pytest.fixture(scope="module")
def browser():
    """Headless Chromium (Debian's), driven by Playwright; one per test file."""
    from playwright import sync_api

    log("launch", CHROMIUM)
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=[
            "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
            "--disable-background-networking", "--disable-component-update", "--disable-sync"])
        yield b
        b.close()


def log(*words):
    """One line in build/browser/progress.log: where a run is, for a person watching it."""
    SHOTS.mkdir(parents=True, exist_ok=True)
    with open(SHOTS / "progress.log", "a") as f:
        print(time.strftime("%H:%M:%S"), *words, file=f, flush=True)


#: JavaScript for the notebook the student is looking at: JupyterLab's own current widget
#: (window.jupyterapp, exposed by --LabApp.expose_app_in_browser), never a CSS class that says
#: which tab is hidden (JupyterLab 4.7 hides background tabs with content-visibility instead).
PANEL = "window.jupyterapp.shell.currentWidget"
CURRENT = "[data-orientlab-current]"


def shut_down_kernels(lab) -> None:
    """Shut down every kernel of the JupyterLab server ``lab`` (its REST API), as closing it would."""
    for kernel in json.load(urllib.request.urlopen(f"{lab.base}/api/kernels?token={lab.token}")):
        urllib.request.urlopen(urllib.request.Request(
            f"{lab.base}/api/kernels/{kernel['id']}?token={lab.token}", method="DELETE"))


def open_notebook(browser, lab: Lab, name: str):
    log("open", lab.folder.name, name)
    page = browser.new_page(viewport={"width": 1280, "height": 900})
    page.set_default_timeout(60_000)
    errors: list[str] = []
    page.on("pageerror", lambda exc: errors.append(f"pageerror: {exc}"))
    page.on("console", lambda m: errors.append(f"console: {m.text}") if m.type == "error" else None)
    page.goto(lab.url(name))
    log("  loaded")
    page.wait_for_function(
        f"() => {{ const w = window.jupyterapp && {PANEL};"
        f" return w && w.content && w.content.widgets && w.content.widgets.length > 0"
        f" && w.context && w.context.path === {json.dumps(name + '.ipynb')}; }}",
        timeout=60_000, polling=250)
    page.evaluate(f"() => {{ document.querySelectorAll('{CURRENT}').forEach("
                  f"e => e.removeAttribute('data-orientlab-current'));"
                  f" {PANEL}.node.setAttribute('data-orientlab-current', ''); }}")
    log("  cells shown")
    page.wait_for_function(
        f"() => {{ const c = {PANEL}.sessionContext;"
        " return c && c.isReady && c.session && c.session.kernel"
        " && c.session.kernel.status === 'idle'; }", timeout=60_000, polling=250)
    dismiss_dialog(page)
    log("  kernel idle")
    return page, errors


def notebook_in_view(page):
    """The cells of the notebook in view (the current widget marked by open_notebook)."""
    return page.locator(f"{CURRENT} .jp-Notebook")


def dismiss_dialog(page) -> None:
    """Accept a modal dialog JupyterLab put up (e.g. "Select Kernel" when Run All came before the
    session was wired to its kernel), logging what it said."""
    dialog = page.locator(".jp-Dialog")
    if dialog.count():
        log("  dialog:", " ".join(dialog.first.inner_text().split())[:200])
        accept = page.locator(".jp-Dialog .jp-mod-accept")
        if accept.count():
            accept.first.click()
        else:
            page.keyboard.press("Escape")
        page.wait_for_timeout(1000)


#: The Run menu's "Run All Cells" by command id (the menu's own id, or the notebook command's).
RUN_ALL = ('.lm-Menu-item[data-command="runmenu:run-all"], '
           '.lm-Menu-item[data-command="notebook:run-all-cells"]')


def run_all(page):
    """Run > Run All Cells, as a student does: the menu item is found by its JupyterLab command id
    (runmenu:run-all, which runs notebook:run-all-cells), which outlives the ARIA roles and labels
    of a release (4.7 made it a menuitemcheckbox). Clicked again
    if the first click did not start the run (right after a kernel start the menu can act before
    the session is wired up)."""
    from playwright import sync_api

    for attempt in range(4):
        dismiss_dialog(page)
        page.locator(".lm-MenuBar-item").filter(
            has=page.locator(".lm-MenuBar-itemLabel", has_text=re.compile(r"^Run$"))).click()
        page.locator(RUN_ALL).click()
        log("  run all" + (f" (click {attempt + 1})" if attempt else ""))
        try:
            page.wait_for_function(
                f"() => [...document.querySelectorAll('{CURRENT} .jp-CodeCell .jp-InputPrompt')]"
                ".some(p => /\\[(\\*|\\d+)\\]/.test(p.textContent))", timeout=15_000, polling=250)
            break
        except sync_api.TimeoutError:
            if not page.locator(".jp-Dialog").count():
                page.keyboard.press("Escape")      # close a menu left open; a dialog is accepted
    wait_idle(page)
    log("  done")


def wait_idle(page, timeout=240_000):
    page.wait_for_function(
        f"""() => {{
            const prompts = [...document.querySelectorAll('{CURRENT} .jp-CodeCell .jp-InputPrompt')];
            const c = {PANEL}.sessionContext;
            return prompts.length > 0 && prompts.every(p => /\\[\\d+\\]/.test(p.textContent))
                && c.session && c.session.kernel && c.session.kernel.status === 'idle';
        }}""", timeout=timeout, polling=250)
    page.wait_for_timeout(500)


def save_and_reopen(browser, lab: Lab, name: str, page, errors: list):
    """Save the notebook in view (Control+s, until its dirty mark is gone), require that its page
    logged no error, close the page, shut the kernels down and open the notebook again, with no
    kernel state: the new page and its list of errors."""
    try:
        page.keyboard.press("Control+s")
        page.wait_for_function("() => !document.querySelector('.jp-mod-dirty')", timeout=30_000)
        assert not errors, errors
    finally:
        page.close()
    shut_down_kernels(lab)
    log("  kernels shut down; reopen", name)
    return open_notebook(browser, lab, name)
