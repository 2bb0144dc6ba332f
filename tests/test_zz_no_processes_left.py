"""Runs after the other test files: every meshcat server and JupyterLab a test started is gone."""

import os
import subprocess
import sys
import time

import psutil


def _meshcat_servers():
    out = []
    for p in psutil.process_iter(["cmdline"]):
        try:
            if "imitlab.viz.meshcat_server" in " ".join(p.info["cmdline"] or []):
                out.append(p)
        except psutil.Error:
            pass
    return out


def test_no_meshcat_server_or_kernel_left():
    mine = [p for p in psutil.Process().children(recursive=True) if p.is_running()
            and p.status() != psutil.STATUS_ZOMBIE]
    assert not mine, [p.cmdline() for p in mine]
    assert not [p for p in _meshcat_servers() if p.ppid() == os.getpid()]


def test_server_of_a_killed_kernel_exits_by_itself():
    code = ("from imitlab.viz import RobotViewer; v = RobotViewer(); print(v._server.pid, flush=True); "
            "import time; time.sleep(60)")
    kernel = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    server_pid = int(kernel.stdout.readline())
    kernel.kill()  # no atexit, no close(): like a kernel killed hard
    kernel.wait()
    kernel.stdout.close()
    server = psutil.Process(server_pid)
    deadline = time.monotonic() + 10
    while server.is_running() and server.status() != psutil.STATUS_ZOMBIE and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not server.is_running() or server.status() == psutil.STATUS_ZOMBIE
