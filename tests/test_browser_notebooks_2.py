"""The other half of the notebooks, in the browser (see test_browser_notebooks.py).

A file of its own so that pytest-xdist (``--dist loadfile``) runs it beside the first half.
"""

import pytest

# conftest.py's fixtures are module-scoped: this file gets a JupyterLab and a browser of its own
from .test_browser_notebooks import FIRST, NOTEBOOKS, check_notebook

pytestmark = [pytest.mark.browser, pytest.mark.slow]
#: Notebook 11 (a video as the instructor) has checks of its own below.
VIDEO = "11_you_as_instructor.ipynb"


@pytest.mark.parametrize("name", [n for n in NOTEBOOKS if n not in FIRST and n != VIDEO])
def test_notebook_in_jupyterlab(name, lab, page, artifacts):
    check_notebook(name, lab, page, artifacts)


def test_video_notebook_in_jupyterlab(lab, page, artifacts):
    """Notebook 11 as the others (Run All clean, the robot in the 3D view, a widget moved), and: the
    film's frame shown in the player (a decoded JPEG), the upload box present, and both exercises'
    checks saying "Not yet" to the committed stubs."""
    check_notebook(VIDEO, lab, page, artifacts)
    frame = page.locator(".jp-OutputArea img.widget-image").first
    frame.scroll_into_view_if_needed()
    assert frame.evaluate("img => img.complete && img.naturalWidth") >= 100, "no film frame in the player"
    assert page.locator(".jp-OutputArea .widget-upload").count() == 1, "no upload box"
    assert page.locator(".jp-OutputArea :text('Not yet.')").count() >= 2, "an exercise's check did not answer"


def test_the_two_files_run_every_notebook():
    assert len(NOTEBOOKS) >= 12 and set(FIRST) < set(NOTEBOOKS) and VIDEO in NOTEBOOKS and VIDEO not in FIRST
