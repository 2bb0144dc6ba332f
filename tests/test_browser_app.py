"""The app pages as a room sees them: Voilà as ``make app`` starts it (the Makefile's own flags, on a
port of the test's own), on the app notebooks ``make app`` writes, in headless chromium.

For each page (00, 08, 09): the notebook runs to the end; no code cell (nor its source) is on the
page; every 3D view shows the robot (00 and 08 have one; 09, the orders, none); a slider moved
changes the output.  Voilà listens on 127.0.0.1
only and stops with its kernels.
"""

from __future__ import annotations

import html
import os
import re
import signal
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import psutil
import pytest

from imitlab.course.edition import APP_NOTEBOOKS, build_app
from imitlab.paths import REPO_ROOT

from .browser import chromium_context, has_robot, shoot_view

pytestmark = [pytest.mark.browser, pytest.mark.slow]


def make_app_args() -> list[str]:
    """The flags ``make app`` gives Voilà, read from the Makefile's ``app`` recipe."""
    text = (REPO_ROOT / "Makefile").read_text()
    recipe = text[text.index("\napp:"):].split("\n\n", 1)[0].replace("\\\n", " ")
    return re.findall(r"--[A-Za-z_.-]+(?:=\S+)?", recipe.split("/voila", 1)[1])


@pytest.fixture(scope="module")
def app(tmp_path_factory, chromium):
    from imitlab.viz.server import free_port

    root = tmp_path_factory.mktemp("app")
    pages = build_app(root / "app")
    port = free_port()
    args = [a for a in make_app_args() if not a.startswith("--port=")] + [f"--port={port}"]
    log = open(root / "voila.log", "w")
    env = {**os.environ, "IMITLAB_FAST": "1", "JUPYTER_RUNTIME_DIR": str(root / "rt")}
    voila = Path(sys.executable).parent / "voila"
    proc = subprocess.Popen([str(voila), str(root / "app"), *args], stdout=log, stderr=subprocess.STDOUT, env=env,
                            start_new_session=True)
    url = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + 90
    while True:
        try:
            urllib.request.urlopen(url, timeout=2)
            break
        except OSError:
            if proc.poll() is not None or time.monotonic() > deadline:
                os.killpg(proc.pid, signal.SIGKILL)
                pytest.fail("Voilà did not start: " + (root / "voila.log").read_text()[-2000:])
            time.sleep(0.5)
    try:
        yield {"url": url, "proc": proc, "pages": pages, "args": args}
    finally:
        os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        log.close()


@pytest.fixture(scope="module")
def page(app, chromium):
    with chromium_context(chromium, (1200, 900)) as context:
        yield context.new_page()


def test_make_app_serves_on_loopback_without_code(app):
    assert "--Voila.ip=127.0.0.1" in app["args"] and "--no-browser" in app["args"]
    assert "--strip_sources=True" in app["args"]
    assert sorted(p.name[:2] for p in app["pages"]) == sorted(APP_NOTEBOOKS)
    procs = [psutil.Process(app["proc"].pid), *psutil.Process(app["proc"].pid).children(True)]
    listening = {c.laddr.ip for p in procs for c in p.net_connections(kind="inet") if c.status == "LISTEN"}
    assert listening <= {"127.0.0.1"} and listening


def _code_lines(path) -> list[str]:
    """Lines of the page's code cells that its prose does not quote (the prose shows calls)."""
    from imitlab.course.notebooks import read_cells, source

    cells = read_cells(path)
    prose = "\n".join(source(c) for c in cells if c["cell_type"] == "markdown").replace("`", "")
    lines = {ln.strip() for c in cells if c["cell_type"] == "code" for ln in source(c).splitlines()}
    return sorted(ln for ln in lines if len(ln) > 20 and ln not in prose and not ln.startswith("#"))


def _snapshot(page) -> str:
    return page.evaluate(
        "() => [...document.querySelectorAll('.jp-OutputArea, .widget-html-content')].map(o => o.innerText + "
        "[...o.querySelectorAll('img')].map(i => i.src.length + i.src.slice(-64)).join('|')).join('\\n')")


@pytest.mark.parametrize("code", APP_NOTEBOOKS)
def test_an_app_page_shows_the_robot_no_code_and_a_live_slider(app, page, code, tmp_path):

    name = next(p.name for p in app["pages"] if p.name.startswith(code))
    page.goto(f"{app['url']}/voila/render/{name}", timeout=300_000, wait_until="load")
    # the notebook has run when its widgets are drawn: a slider, and the 3D views of a page that has some
    path = next(p for p in app["pages"] if p.name == name)
    from imitlab.course.notebooks import read_cells, source
    has_view = any("RobotViewer(" in source(c) for c in read_cells(path) if c["cell_type"] == "code")
    page.wait_for_selector(".widget-slider .noUi-handle", timeout=300_000)
    if has_view:
        page.wait_for_selector("iframe[src*='/static/']", timeout=300_000)
    time.sleep(2.0)
    # no code: no input area, no editor, and none of the notebook's source on the page
    visible_code = page.locator(".jp-CodeCell .jp-InputArea:visible, .jp-CodeMirrorEditor:visible, "
                                ".cm-editor:visible, .jp-CodeCell .jp-InputPrompt:visible")
    assert page.locator(".jp-CodeCell").count() > 0 or page.locator(".jp-OutputArea").count() > 0
    assert visible_code.count() == 0, f"{name}: a code cell is visible"
    text, markup = page.inner_text("body"), page.content()
    for line in _code_lines(next(p for p in app["pages"] if p.name == name)):
        assert line not in text and html.escape(line, quote=False) not in markup, \
            f"{name}: the page holds code: {line!r}"
    assert "Traceback" not in text, f"{name}: an error on the page"
    assert page.locator("[data-mime-type='application/vnd.jupyter.stderr']").count() == 0, f"{name}: stderr output"
    # the robot in every 3D view
    views = page.locator("iframe[src*='/static/']")
    assert views.count() >= has_view
    for k in range(views.count()):
        assert has_robot(shoot_view(views.nth(k), tmp_path / f"view{k}.png", 20)), f"{name}: no robot in 3D view {k}"
    # a slider moved changes the output
    before = _snapshot(page)
    h = page.locator(".widget-slider:not(.imitlab-player) .noUi-handle").first
    h.scroll_into_view_if_needed()
    h.focus()
    page.keyboard.press("ArrowRight")
    page.keyboard.press("ArrowRight")
    page.wait_for_function(
        "(old) => [...document.querySelectorAll('.jp-OutputArea, .widget-html-content')].map(o => o.innerText + "
        "[...o.querySelectorAll('img')].map(i => i.src.length + i.src.slice(-64)).join('|')).join('\\n') !== old",
        arg=before, timeout=120_000)
    shots = Path(os.environ.get("IMITLAB_SCREENSHOT_DIR", REPO_ROOT / "test-artifacts")) / "app"
    shots.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(shots / f"{name[:-6]}.png"), full_page=True)
