"""The meshcat viewer: loopback-only servers that stop, and what a browser really shows."""

from __future__ import annotations

import math
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import psutil
import pytest

import dhkin
from browser import (
    FLOAT32,
    browser_page,
    colour_fraction,
    flange_in_page,
    settled_flange,
    wait_for_robot,
)
from dhkin import workspace
from dhkin.paper import TABLE5_DEG
from dhkin.traj import time_optimal_353
from dhkin.viewer import Viewer, export_html, start_server

DOCS = Path(__file__).resolve().parents[1] / "docs"
# link colours of the generated URDF (robots/m710ic50), as 0-255 RGB, lit shades vary
YELLOW, ORANGE, BLUE, GREEN = (242, 196, 15), (230, 97, 20), (41, 128, 186), (38, 173, 97)


def _listening(pid: int) -> list[tuple[str, int]]:
    proc = psutil.Process(pid)
    return [(c.laddr.ip, c.laddr.port) for c in proc.net_connections(kind="inet")
            if c.status == psutil.CONN_LISTEN]  # fmt: skip


def _ended(pid: int) -> bool:
    try:
        return psutil.Process(pid).status() == psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return True


def test_server_listens_on_loopback_only_and_stops(m710: dhkin.Robot) -> None:
    viewer = Viewer(m710)
    pid = viewer._server.pid
    addresses = _listening(pid)
    assert addresses, "the server listens on nothing"
    assert {ip for ip, _ in addresses} == {"127.0.0.1"}, addresses
    web_port = int(viewer.url.split(":")[2].split("/")[0])
    zmq_port = int(viewer.zmq_url.rsplit(":", 1)[1])
    assert ("127.0.0.1", web_port) in addresses and ("127.0.0.1", zmq_port) in addresses
    assert viewer.url.startswith("http://127.0.0.1:")
    viewer.close()
    deadline = time.monotonic() + 30.0  # a loaded machine may take a while to reap it
    while time.monotonic() < deadline and not _ended(pid):
        time.sleep(0.05)
    assert _ended(pid)
    with pytest.raises(ConnectionRefusedError):
        socket.create_connection(("127.0.0.1", web_port), timeout=1).close()


def test_connecting_to_a_running_server_leaves_it_running(m710: dhkin.Robot) -> None:
    proc, zmq_url, web_url = start_server()
    try:
        viewer = Viewer(m710, zmq_url=zmq_url)
        assert viewer.url == web_url and viewer._server is None
        viewer.close()
        assert proc.poll() is None  # not ours to stop
    finally:
        proc.terminate()
        proc.wait(timeout=10)


def test_port_in_use_moves_to_the_next(m710: dhkin.Robot) -> None:
    with Viewer(m710) as first:
        port = int(first.url.split(":")[2].split("/")[0])
        with Viewer(m710) as second:
            other = int(second.url.split(":")[2].split("/")[0])
            # another port, whichever is free (other test processes may hold some on either side)
            assert other != port
            assert ("127.0.0.1", other) in _listening(second._server.pid)


def test_servers_stop_at_interpreter_exit() -> None:
    code = ("import dhkin; from dhkin.viewer import Viewer; v = Viewer(dhkin.load('m710ic50')); "
            "print('PID', v._server.pid, flush=True)")  # fmt: skip
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    pid = int(out.stdout.split("PID")[1].split()[0])
    for _ in range(50):
        if not psutil.pid_exists(pid):
            break
        time.sleep(0.1)
    assert not psutil.pid_exists(pid)


def test_stream_keeps_to_real_time(m710: dhkin.Robot) -> None:
    traj = time_optimal_353(np.radians(TABLE5_DEG), m710.limits()).scaled(0.25)  # ~1 s
    with Viewer(m710) as viewer:
        start = time.monotonic()
        frames = viewer.stream(traj, rate=30.0, speed=2.0)
        elapsed = time.monotonic() - start
    assert frames == len(traj.times(30.0))
    assert elapsed >= traj.duration / 2.0 - 0.05  # paced by the clock, never ahead of it


def test_viewer_bad_input(m710: dhkin.Robot) -> None:
    with Viewer(m710) as viewer:
        with pytest.raises(dhkin.InvalidInputError, match="q: got"):
            viewer.show([0, 0])
        with pytest.raises(dhkin.InvalidInputError, match="points"):
            viewer.trace("x", np.zeros((1, 3)))
        with pytest.raises(dhkin.InvalidInputError, match="T: got"):
            viewer.triad("x", np.eye(3))


def _check_colours(png: bytes) -> None:
    for name, rgb in (("yellow", YELLOW), ("orange", ORANGE), ("blue", BLUE), ("green", GREEN)):
        assert colour_fraction(png, rgb) > 2e-4, f"no {name} link in the picture"


def test_live_page_shows_the_pose(m710: dhkin.Robot, tmp_path: Path) -> None:
    q = m710.configuration("check")
    n_visuals = len(m710.visual_model().geometryObjects)
    with Viewer(m710) as viewer, browser_page() as page:
        viewer.show(q)
        page.goto(viewer.url)
        wait_for_robot(page, n_visuals)
        np.testing.assert_allclose(settled_flange(page, m710.fk(q)), m710.fk(q), atol=FLOAT32)
        # a live update reaches the page
        q2 = m710.configuration("home")
        viewer.show(q2)
        np.testing.assert_allclose(settled_flange(page, m710.fk(q2)), m710.fk(q2), atol=FLOAT32)
        # a workspace point cloud and a target triad arrive as scene objects
        cloud = workspace.sample_positions(m710, 1000, seed=0)
        viewer.points("workspace", cloud)
        viewer.triad("target", m710.fk(q))
        page.wait_for_function(
            """() => { const n = viewer.scene_tree.find(['meshcat', 'dhkin', 'points',
                                                          'workspace', '<object>']);
                       return n.object && n.object.geometry
                              && n.object.geometry.attributes.position.count === 1000; }""",
            timeout=15_000,
        )
        pos = page.evaluate("""() => Array.from(viewer.scene_tree.find(['meshcat', 'dhkin',
            'points', 'workspace', '<object>']).object.geometry.attributes.position.array
            .slice(0, 6))""")  # fmt: skip
        np.testing.assert_allclose(np.reshape(pos, (2, 3)), cloud[:2], atol=1e-6)
        png = page.screenshot()
    _check_colours(png)  # the page as it opens: tests/test_viewer_framing.py, docs/viewer-open.png


def test_exported_html_plays_the_plan_offline(m710: dhkin.Robot, tmp_path: Path) -> None:
    w = np.radians(TABLE5_DEG)
    limits = m710.limits()
    traj = time_optimal_353(w, limits)
    path = export_html(m710, traj, tmp_path / "plan.html")
    html = path.read_text()
    assert "<script" in html and "http://" not in html.split("<body>")[0]
    n_visuals = len(m710.visual_model().geometryObjects)
    shots = []
    with browser_page() as page:
        page.route("http*://**", lambda route: route.abort())  # offline: no network at all
        page.goto(path.as_uri())
        wait_for_robot(page, n_visuals)
        duration = page.evaluate("() => viewer.animator.duration")
        assert duration == pytest.approx(traj.duration, abs=1 / 30)
        for t in (0.0, 1.0, 2.0, 3.5, traj.times(30.0)[-2]):
            expected = m710.fk(traj.evaluate(t))
            np.testing.assert_allclose(flange_in_page(page, t), expected, atol=FLOAT32)
            page.wait_for_timeout(200)
            shots.append(page.screenshot())
    for png in shots:
        _check_colours(png)
    assert len({hash(s) for s in shots}) == len(shots)  # the robot moved between instants
    if os.environ.get("DHKIN_UPDATE_DOCS"):
        (DOCS / "viewer-plan-t2s.png").write_bytes(shots[2])


def test_the_exported_page_is_the_one_meshcat_s_server_writes(m710: dhkin.Robot, tmp_path: Path,
                                                             monkeypatch: pytest.MonkeyPatch
                                                             ) -> None:  # fmt: skip
    """export_html keeps the scene in this process (no server): its page is, byte for byte, the
    one a real meshcat server writes for the same commands (a scene, a contact, a trace and an
    animation; meshcat's random object ids made a counter's for both)."""
    import itertools
    import uuid

    import meshcat.geometry

    from dhkin.collision import Box, Floor, Scene
    from dhkin.viewer import _static_page

    traj = time_optimal_353(np.radians(TABLE5_DEG), m710.limits())
    T_world_box = np.eye(4)
    T_world_box[:3, 3] = [1.2, 0.0, 0.4]
    scene = Scene([Floor(), Box("table", [0.6, 0.6, 0.8], T_world_box)])
    pages = []
    for viewer in (_static_page._PageViewer, Viewer):  # in this process, then through a server
        ids = itertools.count()
        monkeypatch.setattr(meshcat.geometry.uuid, "uuid1",
                            lambda ids=ids: uuid.UUID(int=next(ids)))  # fmt: skip
        monkeypatch.setattr(_static_page, "_PageViewer", viewer)
        pages.append(export_html(m710, traj, tmp_path / "plan.html", scene=scene).read_text())
    assert pages[0].count("handle_command_bytearray") > 20  # robot, triads, scene, trace, ...
    assert pages[0] == pages[1]


# ------------------------------------------------------------------ the root, a closed viewer
def test_drawing_reaches_only_nodes_below_the_root(m710: dhkin.Robot) -> None:
    """``node(path)`` (and the root node ``viewer.meshcat``) refuse every path meshcat would
    read from the page's top: a leading or trailing '/', an empty, '.' or '..' part."""
    with Viewer(m710) as viewer:
        assert viewer.node("scene/table").path.lower() == "/meshcat/dhkin/scene/table"
        assert viewer.meshcat["a"]["b"].path.lower() == "/meshcat/dhkin/a/b"
        for bad in ("/dhkin/scene/table", "scene/", "scene//table", "", "..", "a/./b", None):
            with pytest.raises(dhkin.InvalidInputError, match=r"^path: .*below the viewer's root"):
                viewer.node(bad)
            with pytest.raises(dhkin.InvalidInputError, match=r"^path: "):
                viewer.meshcat[bad]
        with pytest.raises(dhkin.InvalidInputError, match=r"^path: "):
            viewer.triad("a/", np.eye(4))
        with pytest.raises(dhkin.InvalidInputError, match=r"^path: "):
            viewer.delete("")  # meshcat would delete the whole page


def test_a_closed_viewer_raises_a_typed_error(m710: dhkin.Robot) -> None:
    from dhkin.collision import Floor, Scene
    from dhkin.errors import ViewerError

    traj = time_optimal_353(np.radians(TABLE5_DEG), m710.limits())
    report = Scene([Floor()]).check(m710, np.zeros(6))
    viewer = Viewer(m710)
    kept = viewer.node("marks/kept")
    viewer.close()
    viewer.close()  # twice: nothing
    calls = {
        "show": lambda: viewer.show(np.zeros(6)),
        "triad": lambda: viewer.triad("x", np.eye(4)),
        "trace": lambda: viewer.trace("x", np.zeros((2, 3))),
        "flange_trace": lambda: viewer.flange_trace(traj),
        "points": lambda: viewer.points("x", np.zeros((2, 3))),
        "delete": lambda: viewer.delete("traces"),
        "node": lambda: viewer.node("x"),
        "frame": lambda: viewer.frame(),
        "set_camera": lambda: viewer.set_camera([3, 3, 3]),
        "stream": lambda: viewer.stream(traj, realtime=False),
        "animation": lambda: viewer.animation(traj),
        "animate": lambda: viewer.animate(traj),
        "static_html": viewer.static_html,
        "draw_scene": lambda: viewer.draw_scene(Scene([Floor()])),
        "mark_contact": lambda: viewer.mark_contact(report, np.zeros(6)),
        "a node kept from before": lambda: kept.set_object(meshcat_box()),
    }
    for call in calls.values():  # (pytest -l names the one that does not raise)
        with pytest.raises(ViewerError, match=r"^viewer: closed"):
            call()
    assert "closed" in repr(viewer)


def meshcat_box() -> object:
    import meshcat.geometry as g

    return g.Box([0.1, 0.1, 0.1])


def test_drawing_refuses_bad_arguments(m710: dhkin.Robot) -> None:
    from dhkin.collision import Floor, Scene

    with Viewer(m710) as viewer:
        with pytest.raises(dhkin.InvalidInputError, match=r"^scene: "):
            viewer.draw_scene([Floor()])
        with pytest.raises(dhkin.InvalidInputError, match=r"^opacity: "):
            viewer.draw_scene(Scene([Floor()]), opacity=1.5)
        with pytest.raises(dhkin.InvalidInputError, match=r"^report: "):
            viewer.mark_contact("floor")
        with pytest.raises(dhkin.InvalidInputError, match=r"^q: got None"):
            viewer.mark_contact(Scene([Floor()]).check(m710, np.zeros(6)))
        with pytest.raises(dhkin.InvalidInputError, match=r"^target: "):
            viewer.set_camera([3, 3, 3], [0, 0])
        with pytest.raises(dhkin.InvalidInputError, match=r"^position: "):
            viewer.set_camera([1, 1, 1], [1, 1, 1])
    with pytest.raises(dhkin.InvalidInputError, match=r"^robot: "):
        Viewer("m710ic50")


def _page_commands(html: str) -> bytes:
    """meshcat's msgpack commands of a page, decoded from their base64 strings."""
    import base64
    import re

    return b"".join(base64.b64decode(b) for b in re.findall(r"base64,([A-Za-z0-9+/=]+)", html))


# ------------------------------------------------------------------ the size of a page
def test_export_html_refuses_a_page_too_large_before_building_it(
    m710: dhkin.Robot, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """fps = 1e6, or a 10 000-s trajectory at 30 frames/s: refused from the estimate, naming
    ``fps``, the largest rate that fits and the limit; no server starts, nothing is written.
    The rate quoted does fit."""
    from dhkin import viewer as viewer_module
    from dhkin.traj import quintic
    from dhkin.viewer import _page_size, _viewer

    def no_server(*args: object, **kwargs: object) -> None:
        raise AssertionError("a server was started")

    monkeypatch.setattr(_viewer, "start_server", no_server)
    short = time_optimal_353(np.radians(TABLE5_DEG), m710.limits())
    long = quintic(np.zeros(6), np.full(6, 0.5), 10_000.0)
    limit = f"the limit is {viewer_module.MAX_PAGE_BYTES / 2**20:g} MiB"
    for traj, fps in ((short, 1e6), (long, 30.0), (short, 1e300)):
        target = tmp_path / "page.html"
        with pytest.raises(dhkin.InvalidInputError, match=r"^fps: got .*expected at most") as err:
            export_html(m710, traj, target, fps=fps)
        assert limit in str(err.value) and f"{traj.duration:.6g}-s trajectory" in str(err.value)
        assert not target.exists() and not list(tmp_path.iterdir())
        top = float(str(err.value).split("at most ")[1].split(" Hz")[0])
        nodes = _page_size._animated_nodes(m710)
        fixed = _page_size._fixed_page_bytes(m710) + (traj.duration * 100 + 2) * 16
        size = _page_size._require_page_room(traj.duration, top, nodes, fixed)
        assert 0.99 * viewer_module.MAX_PAGE_BYTES < size <= viewer_module.MAX_PAGE_BYTES
    for bad, match in ((np.zeros(3), r"^trajectory: "), ("m710", r"^trajectory: ")):
        with pytest.raises(dhkin.InvalidInputError, match=match):
            export_html(m710, bad, tmp_path / "x.html")
    with pytest.raises(dhkin.InvalidInputError, match=r"^trajectory: .*6 joints"):
        export_html(m710, quintic([0.0], [1.0], 1.0), tmp_path / "x.html")
    with pytest.raises(dhkin.InvalidInputError, match=r"^scene: "):
        export_html(m710, short, tmp_path / "x.html", scene="cell.toml")


def test_a_live_animation_is_refused_by_its_size(m710: dhkin.Robot) -> None:
    traj = time_optimal_353(np.radians(TABLE5_DEG), m710.limits())
    with Viewer(m710) as viewer:
        with pytest.raises(dhkin.InvalidInputError, match=r"^fps: got 1000000.0, expected at most"):
            viewer.animate(traj, fps=1e6)
        viewer.animate(traj, fps=10.0)  # the viewer is still usable


def test_the_page_size_estimate_bounds_the_page(m710: dhkin.Robot, tmp_path: Path) -> None:
    """The estimate is an upper bound of the page written, and tight where the animation
    dominates (within 10 % from 30 to 1000 frames/s)."""
    from dhkin.traj import quintic
    from dhkin.viewer import _page_size

    traj = quintic(np.zeros(6), np.full(6, 0.5), 0.5)
    nodes = _page_size._animated_nodes(m710)
    fixed = _page_size._fixed_page_bytes(m710) + (traj.duration * 100 + 2) * 16
    sizes = {}
    for fps in (30.0, 1000.0):
        page = export_html(m710, traj, tmp_path / f"{fps:g}.html", fps=fps)
        estimate = _page_size._require_page_room(traj.duration, fps, nodes, fixed)
        sizes[fps] = (page.stat().st_size, estimate)
        assert page.stat().st_size <= estimate
    (small, small_est), (big, big_est) = sizes[30.0], sizes[1000.0]
    assert big_est - small_est <= 1.10 * (big - small)  # the animation's bytes, tight


def test_a_robot_with_no_extent_is_framed(tmp_path: Path, monkeypatch: pytest.MonkeyPatch
                                          ) -> None:  # fmt: skip
    """Two joints at one point and no visual: the viewer opens, the camera aimed at the point
    from where a cube of FRAME_MIN_EXTENT about it fits the view."""
    from dhkin.viewer import CAMERA_FOV_DEG, FRAME_MARGIN, FRAME_MIN_EXTENT

    urdf = tmp_path / "point.urdf"
    urdf.write_text(
        '<robot name="point"><link name="base"/><link name="l1"/><link name="l2"/>'
        '<joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>'
        '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
        '<joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>'
        '<axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
        "</robot>"
    )
    cameras: list[tuple[np.ndarray, np.ndarray]] = []
    set_camera = Viewer.set_camera

    def recorded(self: Viewer, position: object, target: object = (0.0, 0.0, 0.0)) -> None:
        cameras.append((np.asarray(position, dtype=float), np.asarray(target, dtype=float)))
        set_camera(self, position, target)

    monkeypatch.setattr(Viewer, "set_camera", recorded)
    with Viewer(dhkin.load(urdf)):
        pass
    ((position, target),) = cameras
    assert np.linalg.norm(target) < FRAME_MIN_EXTENT / 2  # at the cube about the point
    half = math.atan(math.tan(math.radians(CAMERA_FOV_DEG) / 2) / FRAME_MARGIN)
    distance = float(np.linalg.norm(position - target))
    # farther than where the cube's inscribed sphere fills the view, nearer than its
    # circumscribed sphere with room
    assert FRAME_MIN_EXTENT / 2 / math.sin(half) < distance < 2 * FRAME_MIN_EXTENT / math.sin(half)
