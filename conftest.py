"""Session-wide checks: no test may leave a process running (meshcat servers, kernels, JupyterLab)."""

import os
import time
import uuid

import psutil

_START = time.time()
# Every process this test session starts (kernels, viewers, JupyterLab) inherits this marker, so the
# stray check below finds our own leftovers and never touches another session's processes.  Each
# pytest-xdist worker imports this file afresh, so each worker has a marker of its own.
_MARK = "IMITLAB_TEST_SESSION"
os.environ[_MARK] = uuid.uuid4().hex


def _ours(p) -> bool:
    try:
        return p.environ().get(_MARK) == os.environ[_MARK]
    except (psutil.Error, OSError):
        return False


def _children():
    try:
        return [p for p in psutil.Process().children(recursive=True) if p.is_running()]
    except psutil.Error:
        return []


def pytest_sessionfinish(session, exitstatus):
    if session.config.pluginmanager.has_plugin("dsession"):
        return  # pytest-xdist's controller: its children are the workers, and each checks its own
    # Stop whatever imitlab itself still tracks (viewers closed at exit), then look for strays.
    try:
        from imitlab.viz.server import close_all
        close_all()
    except Exception:  # viz not importable: nothing of ours to close
        pass
    strays = _children()
    # servers whose parent died are re-parented away from us: look for them by name as well
    for p in psutil.process_iter(["cmdline", "create_time"]):
        try:
            cmd = " ".join(p.info["cmdline"] or [])
            if ("imitlab.viz.meshcat_server" in cmd and p.info["create_time"] >= _START - 1 and p not in strays
                    and _ours(p)):
                strays.append(p)
        except psutil.Error:
            pass
    gone, alive = psutil.wait_procs(strays, timeout=5)
    if alive:
        names = [f"{p.pid}:{' '.join(p.cmdline()[:4])}" for p in alive]
        print(f"\nERROR: processes left running after the test session: {names}")
        for p in alive:
            p.kill()
        session.exitstatus = 1
