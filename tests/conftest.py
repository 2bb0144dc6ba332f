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
