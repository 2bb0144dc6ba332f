"""Session-wide checks: no test may leave a process running (meshcat servers, kernels, JupyterLab)."""

import psutil


def _children():
    try:
        return [p for p in psutil.Process().children(recursive=True) if p.is_running()]
    except psutil.Error:
        return []


def pytest_sessionfinish(session, exitstatus):
    # Stop whatever imitlab itself still tracks (viewers closed at exit), then look for strays.
    try:
        from imitlab.viz.server import close_all
        close_all()
    except Exception:  # viz not importable: nothing of ours to close
        pass
    gone, alive = psutil.wait_procs(_children(), timeout=5)
    if alive:
        names = [f"{p.pid}:{' '.join(p.cmdline()[:4])}" for p in alive]
        print(f"\nERROR: processes left running after the test session: {names}")
        for p in alive:
            p.kill()
        session.exitstatus = 1
