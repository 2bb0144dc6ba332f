import shutil

import pytest

from imitlab.paths import shared_dir


@pytest.fixture(scope="session")
def shared():
    """The ../shared folder; tests that need it skip cleanly when it is absent."""
    d = shared_dir()
    if d is None:
        pytest.skip("../shared is absent (a user's clone has no shared/)")
    return d


@pytest.fixture(scope="session")
def chromium():
    path = shutil.which("chromium") or shutil.which("chromium-browser")
    if path is None:
        pytest.skip("Debian's chromium is not installed (.ci/run installs it)")
    return path


@pytest.fixture(scope="module")
def M():
    """The seven instructed motions A–G, loaded once per test module."""
    from imitlab.gymnastics import load_gymnastics

    return load_gymnastics()


@pytest.fixture(scope="module")
def T2(M):
    """Table II of A–G at the defaults, once per test module."""
    from imitlab.experiments import table2

    return table2(M)


# JupyterLab in headless chromium, for the browser tests.  Module-scoped: each test file that uses
# them gets a JupyterLab and a browser of its own (pytest-xdist runs the files side by side).


@pytest.fixture(scope="module")
def lab(tmp_path_factory, chromium):
    """JupyterLab as ``make lab`` starts it, on a copy of notebooks/ (stopped after the module)."""
    from imitlab.paths import REPO_ROOT

    from .browser import JupyterLab

    lab = JupyterLab(tmp_path_factory.mktemp("lab"), REPO_ROOT / "notebooks")
    try:
        lab.wait_ready()
        yield lab
    finally:
        lab.stop()


@pytest.fixture(scope="module")
def browser(lab, chromium):
    """One browser context for every notebook: JupyterLab's scripts load from its cache after the first."""
    from .browser import chromium_context

    with chromium_context(chromium, (1200, 850)) as context:
        yield context


@pytest.fixture(scope="module")
def page(browser):
    p = browser.new_page()
    yield p
    p.close()


@pytest.fixture(scope="module")
def artifacts():
    """Where the browser tests put their screenshots (CI keeps them)."""
    import os
    from pathlib import Path

    from imitlab.paths import REPO_ROOT

    out = Path(os.environ.get("IMITLAB_SCREENSHOT_DIR", REPO_ROOT / "test-artifacts")) / "notebooks"
    out.mkdir(parents=True, exist_ok=True)
    return out
