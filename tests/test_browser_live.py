"""Notebook 09's live N slider in the browser: moving it recomputes Table II's grid.

JupyterLab as ``make lab`` starts it, in headless chromium (see test_browser_notebooks.py, whose
helpers this reuses; the fixtures are conftest.py's).  Skips where chromium is absent.
"""

import time

import pytest

from .test_browser_notebooks import _run_all, _warnings

pytestmark = [pytest.mark.browser, pytest.mark.slow]

NAME = "09_learning_order.ipynb"


def _grid(pg) -> str:
    return pg.locator(".imitlab-live-grid").first.inner_text()


def test_moving_n_recomputes_the_grid(lab, page, artifacts):
    try:
        _run_all(page, lab, NAME)
        page.wait_for_selector(".imitlab-live-grid table", timeout=120_000)
        before, warned = _grid(page), _warnings(page)
        assert "learning cost" in before
        timing = page.locator(".imitlab-live-timing").first.inner_text()
        assert "N = 20" in timing
        handle = page.locator(".imitlab-live-states .noUi-handle").first
        handle.scroll_into_view_if_needed()
        handle.focus()
        page.keyboard.press("ArrowLeft")  # N = 20 → 15
        page.wait_for_function("(old) => { const g = document.querySelector('.imitlab-live-grid');"
                               " return g !== null && g.innerText !== old && g.innerText.includes('learning cost'); }",
                               arg=before, timeout=120_000)
        page.wait_for_selector(".jp-Notebook-ExecutionIndicator[data-status='idle']", timeout=120_000)
        time.sleep(1.0)
        moved = page.locator(".imitlab-live-timing").first.inner_text()
        assert "N = 15" in moved and "pieces" in moved
        assert _grid(page) != before
        assert _warnings(page) <= warned, "moving N put an error message in the panel"
        page.screenshot(path=str(artifacts / "09_live_n_moved.png"))
    finally:
        page.keyboard.press("Escape")
