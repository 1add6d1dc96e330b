"""A meshcat server that listens on 127.0.0.1 only and ends when its parent does.

meshcat 0.3.2's server binds its ZeroMQ socket to 127.0.0.1 but its web server to every
interface. Run as ``python -m dhkin.viewer._meshcat_server`` (the viewer runs this file
directly, which skips importing the dhkin package), this starts the same server with the web
server bound to the loopback address; it prints ``zmq_url=…`` and ``web_url=…`` like the
original, trying the next port when one is in use. It imports nothing from dhkin.

The parent keeps the write end of this process's stdin open. When it goes away, however it ends
(``close()``, exit, SIGTERM, SIGKILL, a crash), the pipe reaches end-of-file and the server exits
at once; a change of parent process id (re-parenting to init) ends it within a second too. Run
by hand, it serves until its stdin closes (Ctrl-D) or Ctrl-C.
"""

from __future__ import annotations

import contextlib
import os
import select
import sys
import threading

LOOPBACK = "127.0.0.1"
POLL_S = 0.5  # how often the parent watch checks the parent's pid [s]


def _watch_parent(parent_pid: int) -> None:
    """Exit the process once stdin reaches EOF or the parent process id changes."""
    fd = sys.stdin.fileno()
    while True:
        if os.getppid() != parent_pid:
            os._exit(0)
        ready, _, _ = select.select([fd], [], [], POLL_S)
        if ready:
            try:
                chunk = os.read(fd, 4096)
            except OSError:
                chunk = b""
            if not chunk:
                os._exit(0)


def _skip_package_init(*packages: str) -> None:
    """Make ``packages`` importable as bare packages whose ``__init__`` does not run.

    The server needs meshcat's ``servers.zmqserver`` (tornado, ZeroMQ and its scene tree) only;
    meshcat's own ``__init__`` imports the visualizer, numpy and IPython, about half of the
    server's start-up (0.12 of 0.25 s here), none of which it uses."""
    import importlib.util
    import types

    for name in packages:
        if name in sys.modules:
            continue
        spec = importlib.util.find_spec(name)
        if spec is None or spec.submodule_search_locations is None:
            return  # not there: the import below says so
        module = types.ModuleType(name)
        module.__path__ = list(spec.submodule_search_locations)
        module.__spec__ = spec
        sys.modules[name] = module


def main() -> None:
    """Start the bridge and serve until the parent is gone or the process is killed."""
    threading.Thread(target=_watch_parent, args=(os.getppid(),), daemon=True).start()
    import tornado.web

    original = tornado.web.Application.listen

    def listen_on_loopback(self, port, address=None, **kwargs):
        return original(self, port, address=LOOPBACK, **kwargs)

    tornado.web.Application.listen = listen_on_loopback  # type: ignore[method-assign]
    _skip_package_init("meshcat", "meshcat.servers")
    from meshcat.servers.zmqserver import ZMQWebSocketBridge

    bridge = ZMQWebSocketBridge(host=LOOPBACK)
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    # nobody reads stdout after the URLs: send anything printed later nowhere
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())
    os.close(devnull)
    with contextlib.suppress(KeyboardInterrupt):
        bridge.run()


if __name__ == "__main__":
    main()
