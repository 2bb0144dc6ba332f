"""Every notebook as a learner meets it: JupyterLab (as ``make lab`` starts it) in headless chromium.

For each notebook in ``notebooks/`` (00-10 and any added later; this file runs five of them and
test_browser_notebooks_2.py the rest): Run All, wait for the kernel to
finish, then

* no cell has an error output or writes to stderr, no exercise says "Correct" (Run All runs no
  solution), and no cell prints a stray repr (``Text(...)``, ``<matplotlib…>``,
  a raw ``<span …>`` string, a dump of many screens);
* every 3D view shows the robot (not meshcat's empty scene) filling at least half its height,
  and no view says it is closed;
* one widget is moved (a dropdown, else a slider) and the outputs change, with no new error
  message in a panel.

One JupyterLab serves every notebook of a file (a copy of notebooks/, so autosave never touches the
repo; the fixtures ``lab``, ``browser``, ``page`` and ``artifacts`` are conftest.py's);
kernels run in fast mode (IMITLAB_FAST=1).  Screenshots go to ``test-artifacts/notebooks/`` (or
``$IMITLAB_SCREENSHOT_DIR``), which CI keeps.  Skips only where chromium is absent.
"""

import json
import re
import time

import pytest

from imitlab.paths import REPO_ROOT

from .browser import has_robot, robot_height_fraction, shoot_view

pytestmark = [pytest.mark.browser, pytest.mark.slow]

NOTEBOOKS = sorted(p.name for p in (REPO_ROOT / "notebooks").glob("[0-9][0-9]_*.ipynb"))
#: The notebooks this file runs; test_browser_notebooks_2.py runs the others (and any added later),
#: so that ``make test``'s two workers each take about half.
FIRST = [n for n in NOTEBOOKS if n[:2] in {"00", "03", "04", "06", "07"}]
RUN_TIMEOUT_MS = 300_000
STRAY = re.compile(r"^(Text\(|\[?<matplotlib|<Axes|<Figure|\[<matplotlib)")


def _outputs_snapshot(page) -> str:
    """Everything the outputs show: their text, and the images' sources (plots are PNGs)."""
    return page.evaluate(
        "() => [...document.querySelectorAll('.jp-OutputArea')].map(o => o.innerText + "
        "[...o.querySelectorAll('img')].map(i => i.src.length + i.src.slice(-64)).join('|')).join('\\n')")


def _warnings(page) -> int:
    return page.locator(".widget-html-content:has-text('⚠')").count()


def _kernel_ready(lab, timeout=120.0):
    """Wait until the page's kernel has started, is connected and idle."""
    import urllib.error

    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            kernels = lab.api("GET", "kernels")
        except urllib.error.HTTPError as e:  # jupyter_server can answer 500 while a kernel is still starting
            if e.code < 500:
                raise
            time.sleep(0.5)
            continue
        live = [k for k in kernels if k["connections"] > 0]
        if live and all(k["execution_state"] == "idle" for k in live):
            return
        time.sleep(0.5)
    raise AssertionError("the notebook's kernel did not become idle")


def _answer_dialogs(page, rounds=3):
    """Answer JupyterLab's dialogs when closing a notebook: discard changes, shut the kernel down."""
    for _ in range(rounds):
        try:
            page.wait_for_selector(".jp-Dialog", timeout=2_000)
        except Exception:
            return
        warn = page.locator(".jp-Dialog .jp-Dialog-button.jp-mod-warn")
        (warn if warn.count() else page.locator(".jp-Dialog .jp-Dialog-button.jp-mod-accept")).first.click()
        time.sleep(0.3)


def _open(page, lab, name):
    """Open ``name``: the first time by URL (a fresh, reset workspace), then inside the running app
    (close the previous notebook, double-click the next in the file browser), which saves loading
    JupyterLab again for every notebook."""
    if page.url.startswith(lab.url + "/lab") and page.locator(".jp-NotebookPanel").count():
        try:
            page.click("li.lm-MenuBar-item:has-text('File')")
            page.click("li.lm-Menu-item:has-text('Close and Shut Down Notebook')")
            _answer_dialogs(page)
            page.wait_for_function("() => document.querySelectorAll('.jp-NotebookPanel').length === 0",
                                   timeout=20_000)
            page.locator(".jp-DirListing-itemText", has_text=name).first.dblclick()
            page.wait_for_selector(".jp-NotebookPanel .jp-Notebook .jp-Cell", timeout=60_000)
            return
        except Exception as exc:  # fall back to loading the page afresh
            print(f"{name}: opening inside the app failed ({type(exc).__name__}); reloading")
    # a workspace of its own, reset: JupyterLab would otherwise reopen (and start kernels for) every
    # notebook an earlier test opened
    page.goto(f"{lab.url}/lab/workspaces/{name[:2]}/tree/{name}?token={lab.token}&reset", timeout=120_000)


def _run_all(page, lab, name):
    t0 = time.monotonic()
    _open(page, lab, name)
    page.wait_for_selector(".jp-Notebook .jp-Cell", timeout=120_000)
    page.wait_for_selector(".jp-Notebook-ExecutionIndicator[data-status='idle']", timeout=120_000)
    print(f"{name}: JupyterLab and the notebook loaded in {time.monotonic() - t0:.0f} s")
    started = ("() => [...document.querySelectorAll('.jp-CodeCell .jp-InputArea-prompt')]"
               ".some(e => /\\[(\\*|\\d+)\\]/.test(e.textContent))")
    for _attempt in range(3):
        _kernel_ready(lab)
        page.click("li.lm-MenuBar-item:has-text('Run')")
        page.click("li.lm-Menu-item:has-text('Run All Cells')")
        try:
            page.wait_for_function(started, timeout=20_000)
            break
        except Exception:  # the click came before the kernel listened: try again
            page.keyboard.press("Escape")
    # done: every code cell has an execution count, and the kernel is idle
    page.wait_for_function(
        "() => { const p = [...document.querySelectorAll('.jp-CodeCell .jp-InputArea-prompt')];"
        " return p.length > 0 && p.every(e => /\\[\\d+\\]/.test(e.textContent)) && "
        "document.querySelector(\".jp-Notebook-ExecutionIndicator[data-status='idle']\") !== null; }",
        timeout=RUN_TIMEOUT_MS)


def _saved_notebook(page, lab, name) -> dict:
    """Save from the browser and read what JupyterLab wrote (the copy, never the repo)."""
    page.locator(".jp-Notebook").first.click(position={"x": 5, "y": 5})
    page.keyboard.press("Control+s")
    path = lab.root / name
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        try:
            nb = json.loads(path.read_text())
        except json.JSONDecodeError:  # caught JupyterLab in the middle of writing it
            time.sleep(0.5)
            continue
        code = [c for c in nb["cells"] if c["cell_type"] == "code"]
        if code and all(c.get("execution_count") for c in code):
            return nb
        time.sleep(0.5)
    raise AssertionError(f"{name}: JupyterLab did not save the executed notebook")


def _check_outputs(nb, name):
    for i, c in enumerate(nb["cells"]):
        for o in c.get("outputs", []):
            assert o["output_type"] != "error", f"{name} cell {i}: {o.get('ename')}: {o.get('evalue')}"
            assert not (o["output_type"] == "stream" and o.get("name") == "stderr"), \
                f"{name} cell {i} writes to stderr: {''.join(o.get('text', ''))[:200]!r}"
            data = o.get("data", {})
            assert "Correct." not in "".join(data.get("text/html", "")), \
                f"{name} cell {i}: an exercise says Correct before the learner wrote anything"
            if any(k.startswith("image/") or k in ("text/html", "application/vnd.jupyter.widget-view+json")
                   for k in data):
                continue  # a figure, a table or a widget: its text/plain is only a fallback
            text = "".join(o.get("text", "")) + "".join(data.get("text/plain", ""))
            assert not STRAY.match(text.strip()), f"{name} cell {i} prints a stray repr: {text[:80]!r}"
            assert "<span style=" not in text, f"{name} cell {i} prints raw HTML: {text[:80]!r}"
            assert len(text) < 4000, f"{name} cell {i} prints {len(text)} characters"


def _check_views(page, name, artifacts):
    assert page.locator("text=This 3D view is closed").count() == 0, f"{name}: a 3D view is closed"
    views = page.locator("iframe[src*='/static/']")
    fractions = []
    for k in range(views.count()):
        img = shoot_view(views.nth(k), artifacts / f"{name[:-6]}_view{k}.png", 15)
        assert has_robot(img), f"{name}: no robot in 3D view {k} (meshcat's empty scene?)"
        fractions.append(robot_height_fraction(img))
        assert fractions[-1] >= 0.5, f"{name}: the robot fills only {fractions[-1]:.0%} of view {k}'s height"
    return fractions


def _move_one_widget(page, name):
    """A dropdown (another option), else a slider (one step with the keyboard); True if moved."""
    selects = page.locator(".widget-dropdown select")
    if selects.count():
        s = selects.first
        s.scroll_into_view_if_needed()
        current = s.input_value()
        values = s.locator("option").evaluate_all("os => os.map(o => o.value)")
        other = next(v for v in values if v != current)
        s.select_option(other)
        return True
    handles = page.locator(".widget-slider:not(.imitlab-player) .noUi-handle")
    if handles.count():
        h = handles.first
        h.scroll_into_view_if_needed()
        h.focus()
        page.keyboard.press("ArrowRight")
        page.keyboard.press("ArrowRight")
        return True
    return False


@pytest.mark.parametrize("name", FIRST)
def test_notebook_in_jupyterlab(name, lab, page, artifacts):
    check_notebook(name, lab, page, artifacts)


def check_notebook(name, lab, page, artifacts):
    """Run All in JupyterLab, check the outputs and the 3D views, move a widget."""
    if lab.proc.poll() is not None:
        pytest.fail("JupyterLab is no longer running: " + (lab.tmp / "lab.log").read_text()[-1500:])
    try:
        t0 = time.monotonic()
        _run_all(page, lab, name)
        t_run = time.monotonic() - t0
        nb = _saved_notebook(page, lab, name)
        _check_outputs(nb, name)
        fractions = _check_views(page, name, artifacts)
        t_views = time.monotonic() - t0
        page.screenshot(path=str(artifacts / f"{name[:-6]}_page.png"))
        before, warned = _outputs_snapshot(page), _warnings(page)
        moved = _move_one_widget(page, name)
        assert moved, f"{name} has no widget to move"
        page.wait_for_function("(old) => [...document.querySelectorAll('.jp-OutputArea')].map(o => o.innerText + "
                               "[...o.querySelectorAll('img')].map(i => i.src.length + i.src.slice(-64)).join('|'))"
                               ".join('\\n') !== old", arg=before, timeout=120_000)
        page.wait_for_selector(".jp-Notebook-ExecutionIndicator[data-status='idle']", timeout=120_000)
        time.sleep(1.0)
        assert _warnings(page) <= warned, f"{name}: moving a widget put an error message in a panel"
        page.screenshot(path=str(artifacts / f"{name[:-6]}_moved.png"))
        print(f"{name}: {time.monotonic() - t0:.0f} s (open and Run All {t_run:.0f} s, views {t_views - t_run:.0f} s), "
              f"robot height in views {[f'{f:.2f}' for f in fractions]}")
    finally:
        page.keyboard.press("Escape")  # the next test closes this notebook and shuts its kernel down
