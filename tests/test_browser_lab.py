"""A real browser on the product: JupyterLab opens 00_tour, runs it, a slider moves, the robot shows.

Playwright drives Debian's chromium (executable_path, no browser download).  Skips only where
chromium is absent; CI installs it.
"""

import json
import os
import secrets
import shutil
import signal
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest

from imitlab.paths import REPO_ROOT
from imitlab.viz.server import free_port

from .browser import CHROMIUM_FLAGS, robot_pixels

pytestmark = [pytest.mark.browser, pytest.mark.slow]


@pytest.fixture
def lab(tmp_path):
    port, token = free_port(), secrets.token_hex(16)
    # A fresh settings dir: render every cell (no windowing, so the page holds all outputs) and no
    # "news" pop-up over the notebook.  The user's own settings are untouched.
    settings = tmp_path / "settings"
    for plugin, values in {"notebook-extension/tracker": {"windowingMode": "none"},
                           "apputils-extension/notification": {"fetchNews": "false"}}.items():
        f = settings / "@jupyterlab" / f"{plugin}.jupyterlab-settings"
        f.parent.mkdir(parents=True, exist_ok=True)
        f.write_text(json.dumps(values))
    env = {**os.environ, "IMITLAB_FAST": "1", "JUPYTER_RUNTIME_DIR": str(tmp_path / "rt"),
           "JUPYTERLAB_SETTINGS_DIR": str(settings), "JUPYTERLAB_WORKSPACES_DIR": str(tmp_path / "ws")}
    # JupyterLab autosaves what it runs: serve a copy, so the committed notebooks stay stripped
    root = tmp_path / "notebooks"
    shutil.copytree(REPO_ROOT / "notebooks", root)
    args = [sys.executable, "-m", "jupyterlab", "--no-browser", "--ServerApp.ip=127.0.0.1",
            f"--ServerApp.port={port}", "--ServerApp.port_retries=0", f"--IdentityProvider.token={token}",
            f"--ServerApp.root_dir={root}", "--ServerApp.open_browser=False"]
    if os.geteuid() == 0:
        args.append("--allow-root")
    log = open(tmp_path / "lab.log", "w")
    proc = subprocess.Popen(args, stdout=log, stderr=subprocess.STDOUT, env=env, start_new_session=True)
    url = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + 90
    while time.monotonic() < deadline:
        try:
            urllib.request.urlopen(f"{url}/api/status?token={token}", timeout=2)
            break
        except OSError:
            time.sleep(0.5)
    else:
        proc.kill()
        pytest.fail("JupyterLab did not start: " + (tmp_path / "lab.log").read_text()[-2000:])
    try:
        yield url, token
    finally:
        os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        log.close()


def test_tour_in_jupyterlab(chromium, lab, tmp_path):
    from playwright.sync_api import sync_playwright

    url, token = lab
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=chromium, args=CHROMIUM_FLAGS[1:])
        try:
            page = browser.new_page(viewport={"width": 1400, "height": 1000})
            page.goto(f"{url}/lab/tree/00_tour.ipynb?token={token}", timeout=120_000)
            page.wait_for_selector(".jp-Notebook", timeout=120_000)
            page.wait_for_selector(".jp-Notebook-ExecutionIndicator[data-status='idle']", timeout=120_000)
            # run everything but the last cell, which closes the viewer: select it, run all above
            page.locator(".jp-Cell").last.click()
            page.click("li.lm-MenuBar-item:has-text('Run')")
            page.click("li.lm-Menu-item:has-text('Run All Above Selected Cell')")
            # the experiment panel (last widget) appears when the notebook has run through
            page.wait_for_selector("text=total cost", timeout=240_000)
            page.wait_for_function(
                "() => document.querySelectorAll('.jp-InputArea-prompt').length > 0 && "
                "![...document.querySelectorAll('.jp-InputArea-prompt')].some(p => p.textContent.includes('*'))",
                timeout=240_000)
            errors = page.locator(".jp-RenderedText[data-mime-type='application/vnd.jupyter.stderr']:has-text('Error')")
            assert errors.count() == 0
            status = page.locator(".widget-html-content:has-text('learning cost')").first
            before = status.inner_text()
            # move the motion dropdown of the tour: the status line under it changes
            select = page.locator(".widget-dropdown select").first
            options = select.locator("option").all_inner_texts()
            new = next(o for o in options if o not in before.split(":")[0])
            select.select_option(new)
            page.wait_for_function(
                "(old) => [...document.querySelectorAll('.widget-html-content')].some("
                "e => e.textContent.includes('learning cost') && e.textContent !== old)", arg=before,
                timeout=60_000)
            # and a slider: N_q of the experiment panel, moved with the keyboard
            handle = page.locator(".widget-slider .noUi-handle").nth(1)
            handle.scroll_into_view_if_needed()
            panel_status = page.locator(".widget-html-content:has-text('total cost')").first
            old = panel_status.inner_text()
            handle.focus()
            page.keyboard.press("ArrowLeft")
            page.wait_for_function(
                "(old) => [...document.querySelectorAll('.widget-html-content')].some("
                "e => e.textContent.includes('total cost') && e.textContent !== old)", arg=old, timeout=120_000)
            assert "N_q = 9" in page.locator(".widget-html-content:has-text('total cost')").first.inner_text()
            # what a user sees: the widget and the meshcat view with the robot
            frame_el = page.locator("iframe[src*='/static/']").first
            frame_el.scroll_into_view_if_needed()
            time.sleep(3)
            shot = tmp_path / "tour.png"
            frame_el.screenshot(path=str(shot))
            page.screenshot(path=str(tmp_path / "page.png"))
            from matplotlib.image import imread
            img = (imread(str(shot))[..., :3] * 255).astype(np.uint8)
            assert robot_pixels(img).mean() > 0.01, "no robot in the meshcat view"
            assert page.locator(".widget-slider").count() >= 3
            out_dir = Path(os.environ.get("IMITLAB_SCREENSHOT_DIR", tmp_path))
            out_dir.mkdir(parents=True, exist_ok=True)
            (out_dir / "tour_page.png").write_bytes((tmp_path / "page.png").read_bytes())
        finally:
            browser.close()
