"""Start and stop the loopback meshcat server as a child process.

Every server started here is tracked and killed at :meth:`MeshcatServer.close`, when its owner is
garbage-collected, and at interpreter exit, so no process is left behind.
"""

from __future__ import annotations

import atexit
import os
import socket
import subprocess
import sys
import time
import weakref

HOST = "127.0.0.1"
_LIVE: weakref.WeakSet[MeshcatServer] = weakref.WeakSet()


def free_port() -> int:
    """A TCP port on 127.0.0.1 that is free right now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((HOST, 0))
        return s.getsockname()[1]


def _kill(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.kill()
    try:
        proc.wait(timeout=5)
    except subprocess.TimeoutExpired:  # pragma: no cover - kill cannot be refused
        pass
    for stream in (proc.stdout, proc.stderr):
        if stream is not None:
            stream.close()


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
    """

    def __init__(self, timeout: float = 20.0):
        last_error = ""
        for _attempt in range(5):  # a port can be taken between free_port() and bind
            web, zmq = free_port(), free_port()
            env = dict(os.environ)
            proc = subprocess.Popen(
                [sys.executable, "-u", "-m", "imitlab.viz.meshcat_server",
                 "--port", str(web), "--zmq-port", str(zmq), "--parent-pid", str(os.getpid())],
                stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env, start_new_session=True,
            )
            lines, deadline = [], time.monotonic() + timeout
            while len(lines) < 2 and time.monotonic() < deadline:
                line = proc.stdout.readline().decode().strip()
                if not line and proc.poll() is not None:
                    break
                if line.startswith(("zmq_url=", "web_url=")):
                    lines.append(line)
            if len(lines) == 2:
                self._proc = proc
                self.zmq_url = lines[0].split("=", 1)[1]
                self.web_url = lines[1].split("=", 1)[1]
                self.pid = proc.pid
                self._finalizer = weakref.finalize(self, _kill, proc)
                _LIVE.add(self)
                return
            last_error = proc.stderr.read().decode()[-2000:] if proc.poll() is not None else "timed out"
            _kill(proc)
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
