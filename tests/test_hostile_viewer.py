"""Issue 13, defect 3: the meshcat viewer survives floods, and ``set_pose()`` still returns in 1 s.

* 1,000 well-behaved websocket clients (handshake, then a close frame) and 1,000 requests for
  30 KB URLs that 404: each is logged, and a server whose output went to an unread pipe blocked
  after 64 KiB.
* 1,000 clients that close their socket right after the handshake (a tab closed mid-load): stock
  meshcat then fails before answering the ZMQ request and hangs within 3 of them.

All on 127.0.0.1; the viewer is closed, and its server gone, at the end.
"""

import base64
import os
import socket
import struct
import threading
import time

import psutil
import pytest

pytest.importorskip("meshcat")

N = 1000


@pytest.fixture(scope="module")
def viewer():
    from imitlab.viz import RobotViewer
    v = RobotViewer()
    yield v
    pid = v._server.pid
    v.close()
    assert not psutil.pid_exists(pid) or psutil.Process(pid).status() == psutil.STATUS_ZOMBIE


def _port(v):
    host, port = v.url.split("//", 1)[1].split("/", 1)[0].split(":")
    assert host == "127.0.0.1"
    return int(port)


def _handshake(port, abrupt):
    s = socket.create_connection(("127.0.0.1", port), timeout=5)
    try:
        key = base64.b64encode(os.urandom(16)).decode()
        s.sendall((f"GET / HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                   f"Sec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n\r\n").encode())
        head = b""
        while b"\r\n\r\n" not in head:
            chunk = s.recv(4096)
            if not chunk:
                break
            head += chunk
        assert head.startswith(b"HTTP/1.1 101"), head[:80]
        if abrupt:  # RST instead of FIN: gone at once, as a killed tab
            s.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
        else:  # a masked close frame, code 1000
            mask = os.urandom(4)
            payload = bytes(b ^ mask[k % 4] for k, b in enumerate(struct.pack("!H", 1000)))
            s.sendall(b"\x88\x82" + mask + payload)
    finally:
        s.close()


def _not_found(port, length=30_000):
    with socket.create_connection(("127.0.0.1", port), timeout=5) as s:
        s.sendall(f"GET /{'x' * length} HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n".encode())
        status = s.recv(64).split(b"\r\n", 1)[0]
    assert b" 404 " in status, status


def _set_pose_within(v, seconds=1.0):
    done = threading.Event()
    errors = []

    def call():
        try:
            v.set_pose({"l_elbow": 30.0, "r_knee": -20.0})
        except Exception as exc:  # noqa: BLE001 - reported below
            errors.append(exc)
        done.set()

    t0 = time.perf_counter()
    threading.Thread(target=call, daemon=True).start()
    assert done.wait(seconds), f"set_pose did not return within {seconds} s"
    assert not errors, errors
    return time.perf_counter() - t0


def test_flood_of_clients_and_404s(viewer):
    port = _port(viewer)
    for k in range(N):
        _handshake(port, abrupt=False)
        _not_found(port)
        if k % 250 == 0:
            _set_pose_within(viewer)
    assert _set_pose_within(viewer) < 1.0
    log = viewer._server.log_path
    assert os.path.getsize(log) > 64 * 1024  # more than a pipe holds was written, and nobody read it


def test_flood_of_clients_that_close_at_once(viewer):
    port = _port(viewer)
    for k in range(N):
        _handshake(port, abrupt=True)
        if k % 250 == 0:
            _set_pose_within(viewer)
    assert _set_pose_within(viewer) < 1.0
    assert viewer._server.running


def test_server_output_is_capped(viewer):
    from imitlab.viz.meshcat_server import LOG_LIMIT
    assert os.path.getsize(viewer._server.log_path) <= LOG_LIMIT + 4096
