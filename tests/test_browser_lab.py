"""JupyterLab as ``make lab`` starts it: loopback only, no browser, the Makefile's own flags.

The notebooks themselves are driven in a real browser by tests/test_browser_notebooks.py, on a
JupyterLab started by the same helper (tests/browser.py: JupyterLab).
"""

import psutil
import pytest

from imitlab.paths import REPO_ROOT

from .browser import JupyterLab, make_lab_args

pytestmark = [pytest.mark.slow]


def test_make_lab_flags_are_read_from_the_makefile():
    args = make_lab_args()
    assert "--no-browser" in args and "--ServerApp.ip=127.0.0.1" in args
    assert "--ServerApp.port_retries=0" in args
    assert any(a.startswith("--ServerApp.root_dir=") for a in args)


def test_lab_listens_on_loopback_only_and_stops_cleanly(tmp_path):
    lab = JupyterLab(tmp_path, REPO_ROOT / "notebooks")
    try:
        lab.wait_ready()
        assert "--ServerApp.ip=127.0.0.1" in lab.args
        listening = set()
        for p in [psutil.Process(lab.proc.pid), *psutil.Process(lab.proc.pid).children(True)]:
            try:  # a short-lived child (an extension's probe) may be gone by the time it is asked
                listening |= {c.laddr.ip for c in p.net_connections(kind="inet") if c.status == "LISTEN"}
            except psutil.NoSuchProcess:
                continue
        assert listening == {"127.0.0.1"}
        assert sorted(p.name for p in lab.root.glob("*.ipynb")) == sorted(
            p.name for p in (REPO_ROOT / "notebooks").glob("*.ipynb"))  # it serves a copy
    finally:
        lab.stop()
    assert lab.proc.poll() is not None


def test_the_teachers_tools_stay_out_of_the_learners_jupyterlab():
    """nbgrader and Voila are installed (imitlab[teach]) but make setup turns their JupyterLab and server
    extensions off, so make lab shows what it showed before."""
    import subprocess
    import sys
    from pathlib import Path

    jupyter = str(Path(sys.executable).parent / "jupyter")
    lab = subprocess.run([jupyter, "labextension", "list"], capture_output=True, text=True, timeout=120)
    server = subprocess.run([jupyter, "server", "extension", "list"], capture_output=True, text=True, timeout=120)
    out = lab.stdout + lab.stderr
    for ext in ("@jupyter/nbgrader", "@voila-dashboards/jupyterlab-preview", "@jupyter-notebook/lab-extension"):
        line = next(ln for ln in out.splitlines() if ext in ln and "v" in ln)
        assert "disabled" in line, line
    listed = server.stdout + server.stderr
    for mod in ("formgrader", "validate_assignment", "assignment_list", "course_list"):
        line = next(ln for ln in listed.splitlines() if f"nbgrader.server_extensions.{mod} " in ln)
        assert "disabled" in line, line
