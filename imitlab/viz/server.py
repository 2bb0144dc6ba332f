"""Start and stop the loopback meshcat server as a child process.

Every server started here is tracked and killed at :meth:`MeshcatServer.close`, when its owner is
garbage-collected, and at interpreter exit, so no process is left behind.

The server's output goes to a log file (:attr:`MeshcatServer.log_path`, capped in size by the
server), never to a pipe nobody reads: a pipe fills after 64 KiB of request logs and then blocks
the server, and with it every ``set_pose``.
"""

from __future__ import annotations

import atexit
import os
import socket
import subprocess
import sys
import tempfile
import time
import weakref
from pathlib import Path

HOST = "127.0.0.1"
_LIVE: weakref.WeakSet[MeshcatServer] = weakref.WeakSet()


def free_port() -> int:
    """A TCP port on 127.0.0.1 that is free right now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((HOST, 0))
        return s.getsockname()[1]


def _kill(proc: subprocess.Popen, log_path: str | None = None) -> None:
    if proc.poll() is None:
        proc.kill()
    try:
        proc.wait(timeout=5)
    except subprocess.TimeoutExpired:  # pragma: no cover - kill cannot be refused
        pass
    for stream in (proc.stdout, proc.stderr):
        if stream is not None and not stream.closed:
            stream.close()
    if log_path:
        Path(log_path).unlink(missing_ok=True)


def _log_tail(log_path: str, n: int = 2000) -> str:
    try:
        return Path(log_path).read_bytes()[-n:].decode(errors="replace")
    except OSError:
        return ""


class MeshcatServer:
    """A meshcat ZMQ/WebSocket server on 127.0.0.1 in a child process.

    Attributes
    ----------
    zmq_url : str
        Where a :class:`meshcat.Visualizer` connects.
    web_url : str
        The page to open in a browser.
    pid : int
        The child's process id.
    log_path : str
        The server's log (stdout and stderr), removed at :meth:`close`.
    """

    def __init__(self, timeout: float = 20.0):
        last_error = ""
        for _attempt in range(5):  # a port can be taken between free_port() and bind
            web, zmq = free_port(), free_port()
            env = dict(os.environ)
            fd, log_path = tempfile.mkstemp(prefix="imitlab-meshcat-", suffix=".log")
            with os.fdopen(fd, "wb") as log:
                proc = subprocess.Popen(
                    [sys.executable, "-u", "-m", "imitlab.viz.meshcat_server",
                     "--port", str(web), "--zmq-port", str(zmq), "--parent-pid", str(os.getpid()),
                     "--log", log_path],
                    stdout=subprocess.PIPE, stderr=log, stdin=subprocess.DEVNULL, env=env,
                    start_new_session=True,
                )
            lines, deadline = [], time.monotonic() + timeout
            while len(lines) < 2 and time.monotonic() < deadline:
                line = proc.stdout.readline().decode().strip()
                if not line and proc.poll() is not None:
                    break
                if line.startswith(("zmq_url=", "web_url=")):
                    lines.append(line)
            if len(lines) == 2:
                proc.stdout.close()  # the server writes only to its log from now on
                self._proc = proc
                self.zmq_url = lines[0].split("=", 1)[1]
                self.web_url = lines[1].split("=", 1)[1]
                self.pid = proc.pid
                self.log_path = log_path
                self._finalizer = weakref.finalize(self, _kill, proc, log_path)
                _LIVE.add(self)
                return
            last_error = _log_tail(log_path) if proc.poll() is not None else "timed out"
            _kill(proc, log_path)
        raise RuntimeError(f"could not start the meshcat server: {last_error}")

    @property
    def running(self) -> bool:
        """True while the child process is alive."""
        return self._proc.poll() is None

    def close(self) -> None:
        """Kill the server process and wait for it."""
        self._finalizer()


def close_all() -> None:
    """Stop every meshcat server this process started."""
    for srv in list(_LIVE):
        srv.close()


atexit.register(close_all)
