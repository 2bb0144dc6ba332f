"""meshcat's ZMQ/WebSocket server, bound to 127.0.0.1 only.

meshcat's own ``meshcat.servers.zmqserver`` binds its ZMQ socket to 127.0.0.1 but its web server
(tornado's ``app.listen(port)``) to every interface.  This wrapper runs the same bridge with the
web server bound to loopback.  Run as ``python -m imitlab.viz.meshcat_server``; it prints
``zmq_url=...`` and ``web_url=...`` lines like meshcat's server, then serves until killed.
"""

from __future__ import annotations

import argparse
import os

import tornado.ioloop
import tornado.web
from meshcat.servers import zmqserver

HOST = "127.0.0.1"


class _LoopbackApplication(tornado.web.Application):
    def listen(self, port, address=HOST, **kwargs):  # noqa: D102 - tornado signature
        if address not in (HOST, "localhost"):
            raise ValueError(f"imitlab's meshcat server binds {HOST} only, not {address!r}")
        return super().listen(port, address=HOST, **kwargs)


class LoopbackBridge(zmqserver.ZMQWebSocketBridge):
    """meshcat's bridge whose HTTP/WebSocket server listens on 127.0.0.1 only."""

    def make_app(self):
        return _LoopbackApplication([
            (r"/static/(.*)", zmqserver.StaticFileHandlerNoCache,
             {"path": zmqserver.VIEWER_ROOT, "default_filename": zmqserver.VIEWER_HTML}),
            (r"/", zmqserver.WebSocketHandler, {"bridge": self}),
        ])


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--port", type=int, required=True, help="web port on 127.0.0.1")
    parser.add_argument("--zmq-port", type=int, required=True, help="ZMQ port on 127.0.0.1")
    parser.add_argument("--parent-pid", type=int, default=None,
                        help="exit when this process is gone (so a killed kernel leaves no server)")
    args = parser.parse_args(argv)
    bridge = LoopbackBridge(zmq_url=f"tcp://{HOST}:{args.zmq_port}", host=HOST, port=args.port)
    if args.parent_pid:
        def _check_parent():
            if os.getppid() != args.parent_pid:
                os._exit(0)
        tornado.ioloop.PeriodicCallback(_check_parent, 500).start()
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    try:
        bridge.run()
    except KeyboardInterrupt:
        pass


if __name__ == "__main__":
    main()
