"""`make lab` starts JupyterLab on 127.0.0.1 with token auth; a test fetches /lab and stops it."""

import os
import re
import signal
import subprocess
import threading
import time
import urllib.error
import urllib.request

import psutil
import pytest

from imitlab.paths import REPO_ROOT
from imitlab.viz.server import free_port


def _killpg(pgid, sig):
    try:
        os.killpg(pgid, sig)
    except ProcessLookupError:
        pass


@pytest.fixture
def lab():
    port = free_port()
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen(["make", "--no-print-directory", "lab", f"LAB_PORT={port}"], cwd=REPO_ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, env=env,
                            start_new_session=True, text=True)
    lines = []
    reader = threading.Thread(target=lambda: lines.extend(iter(proc.stdout.readline, "")), daemon=True)
    reader.start()
    url, deadline = None, time.monotonic() + 120
    while url is None and time.monotonic() < deadline and proc.poll() is None:
        m = re.search(rf"(http://127\.0\.0\.1:{port}/lab\?token=[0-9a-f]+)", "".join(lines))
        if m:
            url = m.group(1)
        time.sleep(0.2)
    buf = "".join(lines)
    try:
        if url is None:
            pytest.fail(f"JupyterLab printed no URL with a token:\n{buf[-3000:]}")
        yield port, url, proc
    finally:
        _killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            _killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        reader.join(timeout=5)
        proc.stdout.close()


def test_make_lab_serves_lab_on_loopback_with_token(lab):
    port, url, proc = lab
    page = urllib.request.urlopen(url, timeout=30)
    assert page.status == 200
    assert b"JupyterLab" in page.read()
    # token auth is kept: the API refuses a request without the token
    with pytest.raises(urllib.error.HTTPError) as err:
        urllib.request.urlopen(f"http://127.0.0.1:{port}/api/contents", timeout=30)
    assert err.value.code in (401, 403)
    # it listens on loopback only
    servers = [p for p in psutil.Process(proc.pid).children(recursive=True) if "jupyter" in " ".join(p.cmdline())]
    assert servers
    addrs = {c.laddr.ip for p in servers for c in p.net_connections(kind="inet") if c.status == "LISTEN"}
    assert addrs == {"127.0.0.1"}
