"""A viewer's connection to its server: one ZeroMQ socket that refuses to send once the viewer
is closed, and the nodes below the viewer's root that indexing cannot leave."""

from __future__ import annotations

from typing import Any

import meshcat
import zmq
from meshcat.servers.tree import SceneTree
from meshcat.servers.zmqserver import ZMQWebSocketBridge
from meshcat.visualizer import ViewerWindow

from dhkin.errors import InvalidInputError, ViewerError

ROOT = "dhkin"  # the viewer's root node, below meshcat's /meshcat: the world frame
_ANSWER_MS = 10_000  # how long a server given by zmq_url has to tell its web URL [ms]


def _closed_error() -> ViewerError:
    return ViewerError(
        "viewer: closed (close() was called, or its with block ended): nothing can be drawn or "
        "sent through it any more; open a new Viewer"
    )


class _Window(ViewerWindow):
    """meshcat's connection to one server, which refuses to send once its viewer is closed
    (a node kept from a closed viewer raises :class:`ViewerError`, not ZeroMQ's error)."""

    closed = False

    def send(self, command: Any) -> Any:
        if self.closed:
            raise _closed_error()
        return super().send(command)

    def get_scene(self) -> str:
        if self.closed:
            raise _closed_error()
        return str(super().get_scene())


class _Replies:
    """Where meshcat's server code puts its answers, for :class:`_InProcessSocket`."""

    def __init__(self) -> None:
        self.last = b""

    def send(self, data: bytes) -> None:
        self.last = data


class _InProcessSocket:
    """A stand-in for a window's ZeroMQ socket: each request is answered at once by meshcat's
    own server code (its scene tree and the page it writes), run in this process on a server
    object with no sockets, web server or browser connection (nothing is forwarded)."""

    def __init__(self) -> None:
        self._replies = _Replies()
        self._bridge = ZMQWebSocketBridge.__new__(ZMQWebSocketBridge)  # its state only
        self._bridge.tree = SceneTree()
        self._bridge.websocket_pool = set()
        self._bridge.zmq_socket = self._replies

    def send_multipart(self, frames: list[bytes]) -> None:
        self._replies.last = b""
        self._bridge.handle_zmq(frames)
        if frames[0] != b"get_scene" and self._replies.last != b"ok":
            raise ViewerError(f"viewer: meshcat refused the command {frames[0]!r} "
                              f"({self._replies.last!r})")  # fmt: skip

    def send(self, data: bytes) -> None:
        self.send_multipart([data])

    def recv(self) -> bytes:
        return self._replies.last


class _PageWindow(_Window):
    """The window of a page that no browser shows live (an exported page): meshcat's own
    window code, its requests answered in this process (:class:`_InProcessSocket`), so that its
    scene, asked for, is the page a server would write, and no server is started."""

    def __init__(self) -> None:
        self.server_proc = None
        self.zmq_url = None
        self.web_url = None
        self.zmq_socket = _InProcessSocket()


def _relative_path(path: Any) -> str:
    """``path`` checked to name a node below a viewer's root: meshcat starts again from the
    page's top at a leading ``/`` or an empty part (``a//b``, ``a/``)."""
    parts = path.split("/") if isinstance(path, str) else [""]
    if any(part in ("", ".", "..") for part in parts):
        raise InvalidInputError(
            "path", path,
            "a node below the viewer's root: names joined by '/', with no leading or trailing "
            "'/' and no empty, '.' or '..' part (e.g. 'scene/table')",
        )  # fmt: skip
    return str(path)


class _Node(meshcat.Visualizer):
    """A meshcat node at or below a viewer's root; indexing it reaches only nodes below it."""

    __slots__ = ()

    def __getitem__(self, path: str) -> _Node:
        node = _Node(window=self.window)
        node.path = self.path.append(_relative_path(path))
        return node


def _window(zmq_url: str, web_url: str | None) -> _Window:
    """A meshcat window with one ZeroMQ socket (meshcat's own opens two and closes none)."""
    window = _Window.__new__(_Window)
    window.server_proc = None
    window.zmq_url = zmq_url
    if web_url is None:
        probe = _Window.context.socket(zmq.REQ)
        try:
            probe.setsockopt(zmq.RCVTIMEO, _ANSWER_MS)
            probe.connect(zmq_url)
            probe.send(b"url")
            web_url = probe.recv().decode("utf-8")
        except zmq.ZMQError as exc:
            raise ViewerError(
                f"zmq_url: no meshcat server answers at {zmq_url!r} within {_ANSWER_MS} ms ({exc})"
            ) from exc
        finally:
            probe.close(linger=0)
    window.web_url = web_url
    window.connect_zmq()
    return window
