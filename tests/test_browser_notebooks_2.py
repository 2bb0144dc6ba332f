"""The other half of the notebooks, in the browser (see test_browser_notebooks.py).

A file of its own so that pytest-xdist (``--dist loadfile``) runs it beside the first half.
"""

import pytest

# the fixtures are module-scoped: imported here, this file gets a JupyterLab and a browser of its own
from .test_browser_notebooks import (  # noqa: F401
    FIRST,
    NOTEBOOKS,
    artifacts,
    browser,
    check_notebook,
    lab,
    page,
)

pytestmark = [pytest.mark.browser, pytest.mark.slow]


@pytest.mark.parametrize("name", [n for n in NOTEBOOKS if n not in FIRST])
def test_notebook_in_jupyterlab(name, lab, page, artifacts):  # noqa: F811
    check_notebook(name, lab, page, artifacts)


def test_the_two_files_run_every_notebook():
    assert len(NOTEBOOKS) >= 11 and set(FIRST) < set(NOTEBOOKS)
