"""meshcat's ZMQ/WebSocket server, bound to 127.0.0.1 only, and hardened against its clients.

meshcat's own ``meshcat.servers.zmqserver`` binds its ZMQ socket to 127.0.0.1 but its web server
(tornado's ``app.listen(port)``) to every interface.  This wrapper runs the same bridge with the
web server bound to loopback.  Run as ``python -m imitlab.viz.meshcat_server``; it prints
``zmq_url=...`` and ``web_url=...`` lines like meshcat's server, then serves until killed.

Two faults of the stock server are guarded here (tests/test_hostile_viewer.py):

* Its output.  Every 404 and every websocket open and close is logged; with ``--log FILE`` the
  output goes to that file after the two URL lines, and at most :data:`LOG_LIMIT` bytes of it.
* A client that closes its socket right after the websocket handshake.  meshcat then writes the
  scene to a closed socket; the error escapes ``handle_zmq`` before it answers the ZMQ request,
  and the ZMQ REP socket, and with it every later ``set_pose``, waits forever.  Here a closed
  websocket is dropped from the pool, and every ZMQ request gets an answer even when handling it
  fails.
"""

from __future__ import annotations

import argparse
import os
import sys

import tornado.ioloop
import tornado.web
import tornado.websocket
import zmq
from meshcat.servers import zmqserver

from ..errors import ConfigError

HOST = "127.0.0.1"
#: Most bytes the server writes to its log; later output is dropped.
LOG_LIMIT = 4 * 1024 * 1024


class _CappedWriter:
    """A text stream that stops writing after ``limit`` bytes (and never raises)."""

    def __init__(self, stream, limit: int = LOG_LIMIT):
        self._stream, self._left = stream, limit

    def write(self, text):
        if self._left > 0:
            data = text[: self._left]
            self._left -= len(data)
            try:
                self._stream.write(data)
                if self._left <= 0:
                    self._stream.write("\n[imitlab: log limit reached, further output dropped]\n")
                self._stream.flush()
            except (OSError, ValueError):
                self._left = 0
        return len(text)

    def flush(self):
        try:
            self._stream.flush()
        except (OSError, ValueError):
            pass

    def isatty(self):
        return False


class _LoopbackApplication(tornado.web.Application):
    def listen(self, port, address=HOST, **kwargs):  # noqa: D102 - tornado signature
        if address not in (HOST, "localhost"):
            raise ConfigError(f"imitlab's meshcat server binds {HOST} only, not {address!r}")
        return super().listen(port, address=HOST, **kwargs)


_CLOSED = (tornado.websocket.WebSocketClosedError, tornado.iostream.StreamClosedError)


class _SafeWebSocketHandler(zmqserver.WebSocketHandler):
    """meshcat's handler that survives a client gone before the scene is sent."""

    def open(self):  # noqa: D102
        try:
            super().open()
        except _CLOSED:
            self.bridge.websocket_pool.discard(self)

    def on_close(self):  # noqa: D102
        self.bridge.websocket_pool.discard(self)


class LoopbackBridge(zmqserver.ZMQWebSocketBridge):
    """meshcat's bridge whose HTTP/WebSocket server listens on 127.0.0.1 only, and that drops
    closed websockets instead of failing on them."""

    def make_app(self):
        return _LoopbackApplication([
            (r"/static/(.*)", zmqserver.StaticFileHandlerNoCache,
             {"path": zmqserver.VIEWER_ROOT, "default_filename": zmqserver.VIEWER_HTML}),
            (r"/", _SafeWebSocketHandler, {"bridge": self}),
        ])

    def _write(self, websocket, data) -> None:
        try:
            fut = websocket.write_message(data, binary=True)
        except _CLOSED:
            self.websocket_pool.discard(websocket)
            return
        if fut is not None:  # a write that fails later must not be logged as never retrieved
            fut.add_done_callback(lambda f: f.exception())

    def forward_to_websockets(self, frames):  # noqa: D102
        _cmd, _path, data = frames
        for websocket in list(self.websocket_pool):
            self._write(websocket, data)

    def send_scene(self, websocket):  # noqa: D102
        for node in zmqserver.walk(self.tree):
            for data in (node.object, *node.properties, node.transform, node.animation):
                if data is not None:
                    self._write(websocket, data)
                    if websocket not in self.websocket_pool:
                        return

    def handle_zmq(self, frames):  # noqa: D102
        try:
            super().handle_zmq(frames)
        except Exception as exc:  # answer anyway: an unanswered REQ blocks its client forever
            print(f"imitlab meshcat server: {type(exc).__name__}: {exc}", file=sys.stderr)
            try:
                self.zmq_socket.send(f"error: {type(exc).__name__}".encode(), zmq.NOBLOCK)
            except zmq.ZMQError:  # it had answered before failing
                pass


def _to_log(path: str) -> None:
    """Send stdout and stderr (file descriptors and Python streams) to ``path``, capped."""
    fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o600)
    os.dup2(fd, 1)
    os.dup2(fd, 2)
    os.close(fd)
    log = open(path, "a", buffering=1, encoding="utf-8", errors="replace")  # noqa: SIM115
    sys.stdout = sys.stderr = _CappedWriter(log)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--port", type=int, required=True, help="web port on 127.0.0.1")
    parser.add_argument("--zmq-port", type=int, required=True, help="ZMQ port on 127.0.0.1")
    parser.add_argument("--parent-pid", type=int, default=None,
                        help="exit when this process is gone (so a killed kernel leaves no server)")
    parser.add_argument("--log", default=None, help="write all output here after the URLs (capped)")
    args = parser.parse_args(argv)
    bridge = LoopbackBridge(zmq_url=f"tcp://{HOST}:{args.zmq_port}", host=HOST, port=args.port)
    if args.parent_pid:
        def _check_parent():
            if os.getppid() != args.parent_pid:
                if args.log:  # the parent cannot remove it any more
                    try:
                        os.unlink(args.log)
                    except OSError:
                        pass
                os._exit(0)
        tornado.ioloop.PeriodicCallback(_check_parent, 500).start()
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    if args.log:
        _to_log(args.log)
    else:
        sys.stdout = sys.stderr = _CappedWriter(sys.stderr)
    try:
        bridge.run()
    except KeyboardInterrupt:
        pass


if __name__ == "__main__":
    main()
