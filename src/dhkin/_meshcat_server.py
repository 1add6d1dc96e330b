"""A meshcat server that listens on 127.0.0.1 only.

meshcat 0.3.2's server binds its ZeroMQ socket to 127.0.0.1 but its web server to every
interface. Run as ``python -m dhkin._meshcat_server``, this starts the same server with the web
server bound to the loopback address; it prints ``zmq_url=…`` and ``web_url=…`` like the
original, trying the next port when one is in use.
"""

from __future__ import annotations

import contextlib

LOOPBACK = "127.0.0.1"


def main() -> None:
    """Start the bridge and serve until killed."""
    import tornado.web

    original = tornado.web.Application.listen

    def listen_on_loopback(self, port, address=None, **kwargs):
        return original(self, port, address=LOOPBACK, **kwargs)

    tornado.web.Application.listen = listen_on_loopback  # type: ignore[method-assign]
    from meshcat.servers.zmqserver import ZMQWebSocketBridge

    bridge = ZMQWebSocketBridge(host=LOOPBACK)
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    with contextlib.suppress(KeyboardInterrupt):
        bridge.run()


if __name__ == "__main__":
    main()
