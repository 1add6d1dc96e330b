"""The page a user opens shows every object where the model puts it.

The journey of the guide: ``dhkin demo`` writes ``playback.html`` (the Table 5 plan in the example
cell, the first contact marked in red), a live :class:`~dhkin.viewer.Viewer` draws a scene, a
contact, a trace and a point cloud, and a FANUC cell is set up in the controller's world with a
``Floor()``. Each page is opened in headless Chromium and every object it draws is read back from
the page's three.js scene graph, relative to the robot's base node, at several instants of the
animation (seeked), and compared with the model, never with the viewer's own numbers:

* robot links, flange, TCP and base triads: Pinocchio's joint and frame placements at the
  trajectory's configuration (``oMi · placement`` of each visual geometry);
* the trace: Pinocchio's TCP positions at the trace's instants;
* obstacles: the poses written in the scene file (read here with ``tomllib``, rotations from
  Pinocchio's ``rpyToMatrix``), seen from the robot's base (``T_base_world · T_world_obstacle``);
  ``Floor()``: the base frame's z = 0 plane;
* the contact marks: the collision shapes' placements on their joints (Pinocchio) at the contact
  configuration, and the lowest point of the marked link on the floor;
* the grid: the base frame's z = 0 plane.

Every drawn mesh, line and point cloud must be one of those checked, and below the viewer's root.
The largest offset over everything drawn is printed (``-s``) and asserted under
:data:`POSE_TOL`. With ``DHKIN_UPDATE_DOCS=1`` the demo page's pictures at t = 0 and at the
first contact are written to docs/figures/.
"""

from __future__ import annotations

import io
import json
import math
import os
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import pytest

import dhkin
from browser import browser_page, wait_for_robot
from dhkin import fanuc
from dhkin.collision import Box, Cylinder, Floor, Scene, Sphere, robot_geometry
from dhkin.collision.path import CONTACT_TIME_FRACTION
from dhkin.demo import run_demo
from dhkin.paper import TABLE5_DEG
from dhkin.registry import embedded_file
from dhkin.traj import Trajectory, time_optimal_353
from dhkin.viewer import FLOOR_DRAWN_THICKNESS, Viewer

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

pytestmark = pytest.mark.slow

DOCS = Path(__file__).resolve().parents[2] / "docs"
PAPER_ROBOT = "m710ic50_paper"
CELL = embedded_file(PAPER_ROBOT, "cell.toml")
# [m and rotation entries] the page holds float32 transforms and keyframes (a few 1e-7 at 2 m),
# composed down the node chain: 10 µm is two orders above that and far below any drawing error
POSE_TOL = 1e-5
TRACE_RATE = 100.0  # [Hz] Viewer.flange_trace's default sampling
FPS = 30.0  # [Hz] the animations' frame rate (export_html's and Viewer.animate's default)
UPDATE_DOCS = bool(os.environ.get("DHKIN_UPDATE_DOCS"))  # write the guide's pictures too
WORST: dict[str, tuple[float, str]] = {}  # test -> (largest offset [m], what)

# The page's scene graph, read without creating nodes (meshcat's own find() creates missing
# ones): the pose of each node relative to the robot's base node, after seeking the animation
# to t (null: no seek); every drawn mesh, line and point cloud by its path; trace and point
# cloud positions; the grid.
_READ = """([paths, t, clouds]) => {
    if (t !== null) {  // hold the clock, then jump: seek() applies to playing actions
        if (!viewer.animator.playing) viewer.animator.play();
        viewer.animator.pause();
        viewer.animator.seek(t);
    }
    viewer.scene.updateMatrixWorld(true);
    const get = (path) => {
        let node = viewer.scene_tree;
        for (const name of path.split('/')) {
            node = node.children[name];
            if (node === undefined) return null;
        }
        return node.object;
    };
    const base = get('meshcat/dhkin/robot');
    const toBase = base.matrixWorld.clone().invert();
    const rel = (o) => Array.from(toBase.clone().multiply(o.matrixWorld).elements);
    const poses = {};
    for (const p of paths) {
        const o = get(p);
        poses[p] = o === null ? null : rel(o);
    }
    const points = {};
    for (const p of clouds) {
        const o = get(p + '/<object>');
        if (o === null) { points[p] = null; continue; }
        const m = toBase.clone().multiply(o.matrixWorld);
        const pos = o.geometry.attributes.position, out = [];
        for (let i = 0; i < pos.count; i += 1) {
            const v = o.position.clone().set(pos.getX(i), pos.getY(i), pos.getZ(i));
            v.applyMatrix4(m);
            out.push([v.x, v.y, v.z]);
        }
        points[p] = out;
    }
    const drawn = [];
    viewer.scene.traverse(o => {
        if (!(o.isMesh || o.isLine || o.isPoints)) return;
        const names = [];
        for (let n = o; n !== null && n !== viewer.scene; n = n.parent) names.unshift(n.name);
        while (names.length && (names[names.length - 1] === ''
                                || names[names.length - 1] === '<object>')) names.pop();
        drawn.push(names.join('/'));
    });
    return {poses: poses, points: points, drawn: drawn, grid: rel(get('meshcat/dhkin/grid')),
            meshcatGridShown: viewer.scene_tree.find(['Grid']).object.visible,
            root: rel(get('meshcat/dhkin'))};
}"""


def _matrix(elements: list[float] | None, what: str) -> np.ndarray:
    assert elements is not None, f"{what}: not in the page"
    return np.array(elements).reshape(4, 4).T  # three.js stores column-major


class Offsets:
    """The largest difference seen between the page and the model, and where."""

    def __init__(self, name: str) -> None:
        self.name, self.worst, self.where, self.count = name, 0.0, "", 0

    def pose(self, what: str, page: np.ndarray, model: np.ndarray) -> None:
        err = float(np.abs(page - model).max())  # translation [m] and rotation entries
        self._seen(what, err)

    def point(self, what: str, page: np.ndarray, model: np.ndarray) -> None:
        diff = np.atleast_1d(np.asarray(page, dtype=float) - np.asarray(model, dtype=float))
        err = float(np.linalg.norm(diff, axis=-1).max())  # [m] the farthest point
        self._seen(what, err)

    def _seen(self, what: str, err: float) -> None:
        self.count += 1
        if err >= self.worst:
            self.worst, self.where = err, what
        assert err <= POSE_TOL, f"{what}: {err * 1e3:.4f} mm (or rotation entries) from the model"

    def report(self) -> None:
        WORST[self.name] = (self.worst, self.where)
        print(f"\n{self.name}: {self.count} comparisons, largest offset "
              f"{self.worst * 1e3:.5f} mm ({self.where})")  # fmt: skip


# ------------------------------------------------------------------ the model, independently
def _model_frames(robot: dhkin.Robot, q: np.ndarray) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """``T_base_node`` of each visual node (Pinocchio: ``oMi[joint] · placement``, the mesh's
    scale in the rotation's columns, as meshcat draws it) and ``T_base_flange`` (Pinocchio's
    frame placement of the robot's tip frame)."""
    model = robot.model
    data = model.createData()
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacements(model, data)
    links = {}
    for obj in robot.visual_model().geometryObjects:
        T = (data.oMi[obj.parentJoint] * obj.placement).homogeneous
        links[f"robot/visuals/{obj.name}"] = T @ np.diag([*np.ravel(obj.meshScale), 1.0])
    return links, data.oMf[model.getFrameId(robot.tip_frame)].homogeneous


def _interpolated(T0: np.ndarray, T1: np.ndarray, alpha: float) -> np.ndarray:
    """Between two rigid poses as three.js plays keyframes: the position linearly, the rotation
    by spherical interpolation (shortest arc)."""
    q0 = pin.Quaternion(T0[:3, :3])
    q1 = pin.Quaternion(T1[:3, :3])
    T = np.eye(4)
    T[:3, :3] = q0.slerp(alpha, q1).toRotationMatrix()
    T[:3, 3] = (1 - alpha) * T0[:3, 3] + alpha * T1[:3, 3]
    return T


def _played(robot: dhkin.Robot, traj: Trajectory, t: float, fps: float
            ) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray]:  # fmt: skip
    """What an animation of ``traj`` at ``fps`` [Hz] shows at ``t`` [s] (the visual nodes, the
    flange and the TCP, base frame): the model at ``t`` on a frame instant; between two, the
    model at both, each node interpolated on its own as the page does."""
    tool = robot.T_flange_tcp
    k = t * fps
    if abs(k - round(k)) < 1e-9:
        links, flange = _model_frames(robot, traj.evaluate(t))
        return links, flange, flange @ tool
    k0 = math.floor(k)
    (a, fa), (b, fb) = (_model_frames(robot, traj.evaluate(i / fps)) for i in (k0, k0 + 1))
    alpha = k - k0
    links = {}
    for name, T in a.items():  # the visuals' scale, if any, rides on the rotation's columns
        scale = np.linalg.norm(T[:3, :3], axis=0)
        S = np.diag([*scale, 1.0])
        links[name] = _interpolated(T @ np.linalg.inv(S), b[name] @ np.linalg.inv(S), alpha) @ S
    return links, _interpolated(fa, fb, alpha), _interpolated(fa @ tool, fb @ tool, alpha)


def _shape_frames(robot: dhkin.Robot, q: np.ndarray, links: set[str]) -> dict[str, Any]:
    """The collision shapes of ``links`` at ``q``: name -> (T_base_shape, coal shape)."""
    geometry = robot_geometry(robot)
    data = robot.model.createData()
    pin.forwardKinematics(robot.model, data, q)
    out = {}
    for i, obj in enumerate(geometry.model.geometryObjects):
        if geometry.links[i] in links:
            out[obj.name] = ((data.oMi[obj.parentJoint] * obj.placement).homogeneous, obj.geometry)
    return out


def _cell_obstacles() -> dict[str, np.ndarray]:
    """``T_world_obstacle`` of the cell file's boxes, spheres and cylinders, from its text."""
    doc = tomllib.loads(CELL.read_text())
    assert doc["units"] == {"length": "m", "angle": "deg"}
    out = {}
    for kind in ("box", "sphere", "cylinder"):
        for raw in doc.get(kind, []):
            T = np.eye(4)
            T[:3, 3] = raw["xyz"]
            T[:3, :3] = pin.rpy.rpyToMatrix(*np.radians(raw.get("rpy", [0.0, 0.0, 0.0])))
            out[raw["name"]] = T
    return out


def _lowest(T: np.ndarray, shape: Any) -> float:
    """The lowest z [m] of a capsule, cylinder or box at ``T`` (closed forms)."""
    import coal

    c, a = T[:3, 3], T[:3, 2]
    if isinstance(shape, coal.Capsule):
        return float(c[2] - shape.halfLength * abs(a[2]) - shape.radius)
    if isinstance(shape, coal.Cylinder):
        return float(c[2] - shape.halfLength * abs(a[2])
                     - shape.radius * math.sqrt(max(0.0, 1 - a[2] ** 2)))  # fmt: skip
    return float(c[2] - np.abs(T[2, :3]) @ np.asarray(shape.halfSide))


# ---------------------------------------------------------------------------- the checks
def _check_page(page: Any, robot: dhkin.Robot, offsets: Offsets, *, times: list[float],
                traj: Trajectory | None, q_static: np.ndarray | None,
                obstacles: dict[str, np.ndarray], contact_q: np.ndarray | None,
                contact_links: set[str], contact_triad: bool, clouds: dict[str, np.ndarray],
                trace: bool) -> list[dict[str, Any]]:  # fmt: skip
    """Compare everything the page draws with the model, at each of ``times`` (seeked; with
    ``traj=None`` the page's robot is at ``q_static``); returns the raw readings."""
    tool = not np.array_equal(robot.T_flange_tcp, np.eye(4))
    shapes = _shape_frames(robot, contact_q, contact_links) if contact_q is not None else {}
    static = ["frames/base", *(f"scene/{n}" for n in obstacles), *(f"contacts/{n}" for n in shapes)]
    static += [f"scene/{n}/<object>" for n in obstacles]
    static += ["frames/contact"] if contact_triad else []
    moving = [*_model_frames(robot, np.zeros(robot.n))[0], "frames/flange"]
    moving += ["frames/tcp"] if tool else []
    clouds_drawn = ["traces/flange"] if trace else []
    clouds_drawn += [f"points/{n}" for n in clouds]
    readings = []
    T_base_world = np.linalg.inv(robot.T_world_base)
    if trace:  # the TCP at the trace's instants, once for every reading
        model_trace = np.array([(_model_frames(robot, qi)[1] @ robot.T_flange_tcp)[:3, 3]
                                for qi in traj.evaluate(traj.times(TRACE_RATE))])  # fmt: skip
    for t in times:
        paths = [f"meshcat/dhkin/{p}" for p in [*moving, *static]]
        r = page.evaluate(_READ, [paths, None if traj is None else t,
                                  [f"meshcat/dhkin/{p}" for p in clouds_drawn]])  # fmt: skip
        readings.append(r)

        def at(p: str, r: dict[str, Any] = r) -> np.ndarray:
            return _matrix(r["poses"][f"meshcat/dhkin/{p}"], p)

        if traj is None:
            links, T_base_flange = _model_frames(robot, q_static)
            T_base_tcp = T_base_flange @ robot.T_flange_tcp
        else:
            links, T_base_flange, T_base_tcp = _played(robot, traj, t, FPS)
        for name, T in links.items():
            offsets.pose(f"{name} at t = {t:g} s", at(name), T)
        offsets.pose(f"flange triad at t = {t:g} s", at("frames/flange"), T_base_flange)
        if tool:
            offsets.pose(f"TCP triad at t = {t:g} s", at("frames/tcp"), T_base_tcp)
        offsets.pose("base triad", at("frames/base"), np.eye(4))
        # the root of everything drawn is the world frame: the base node sits at T_world_base
        offsets.pose("the viewer's root", _matrix(r["root"], "root"), T_base_world)
        grid = _matrix(r["grid"], "grid")
        offsets.point("grid (its plane's height)", grid[2, 3], 0.0)
        assert r["meshcatGridShown"] is False, "meshcat's own grid is drawn over the floor"
        for name, T_world in obstacles.items():
            T_base = T_base_world @ T_world
            offsets.pose(f"obstacle {name}", at(f"scene/{name}"), T_base)
            shape_in_page = at(f"scene/{name}/<object>")
            if name == "floor":  # the slab's top face in the plane, centred under the base
                top = shape_in_page[:3, 3] + shape_in_page[:3, 2] * FLOOR_DRAWN_THICKNESS / 2
                offsets.point("floor slab's top face (height)", top[2], T_base[2, 3])
                offsets.point("floor slab's centre (under the base)", top[:2], [0.0, 0.0])
                offsets.point("floor slab's normal", shape_in_page[:3, 2], T_base[:3, 2])
            elif name in CYLINDERS:  # three.js's cylinder axis (its y) is the obstacle's z
                offsets.point(f"cylinder {name}'s axis", shape_in_page[:3, 1], T_base[:3, 2])
        for name, (T, _) in shapes.items():
            offsets.pose(f"contact mark {name}", at(f"contacts/{name}"), T)
        if contact_triad:
            offsets.pose("contact triad", at("frames/contact"),
                         _model_frames(robot, contact_q)[1] @ robot.T_flange_tcp)  # fmt: skip
        if trace:
            page_points = np.array(r["points"]["meshcat/dhkin/traces/flange"])
            assert page_points.shape == model_trace.shape
            offsets.point("flange trace", page_points, model_trace)
        for name, P in clouds.items():
            page_points = np.array(r["points"][f"meshcat/dhkin/points/{name}"])
            offsets.point(f"point cloud {name}", page_points, P @ T_base_world[:3, :3].T
                          + T_base_world[:3, 3])  # fmt: skip
        # everything drawn is below the viewer's root and is one of the objects checked here
        checked = [*moving, *static, *clouds_drawn, "grid"]
        for path in r["drawn"]:
            if path in ("Grid", "Axes"):  # meshcat's own: its grid is hidden (checked above),
                continue  # the axes are the page's origin
            assert path.startswith("meshcat/dhkin/"), f"{path} is outside the viewer's root"
            inner = path.removeprefix("meshcat/dhkin/")
            assert any(inner == c or inner.startswith(c + "/") for c in checked), (
                f"{inner} is drawn but not checked"
            )
    return readings


CYLINDERS = {"fence_post"}


# ------------------------------------------------------------------------- the demo's page
@pytest.fixture(scope="module")
def demo(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    """``dhkin demo`` run in-process into a temporary folder, as the guide says."""
    out = tmp_path_factory.mktemp("demo")
    figures = run_demo(out, stream=io.StringIO())
    return {"out": out, "figures": figures}


def test_demo_page_draws_everything_where_the_model_is(demo: dict[str, Any],
                                                       capsys: pytest.CaptureFixture[str]
                                                       ) -> None:  # fmt: skip
    """playback.html: robot, triads, trace, the five obstacles of the cell file and the red
    link 6 at its first contact with the floor, at five instants of the animation; the marked
    link's lowest point lies on the floor."""
    robot = dhkin.load(PAPER_ROBOT)
    out = demo["out"]
    plan = Trajectory.from_dict(json.loads((out / "time_optimal_353_at_limits.json").read_text()))
    scene = Scene.from_toml(CELL)
    report = scene.check_path(robot, plan)
    assert report.collides and demo["figures"]["collisions"]["time_optimal_353"]["collides"]
    assert report.links == ("link_6",)
    obstacles = {"floor": np.eye(4), **_cell_obstacles()}  # the cell's floor: height 0
    offsets = Offsets("demo page")
    shots = {}
    with browser_page() as page:
        page.route("http*://**", lambda route: route.abort())  # offline: no network at all
        page.goto((out / "playback.html").as_uri())
        wait_for_robot(page, len(robot.visual_model().geometryObjects))
        assert page.evaluate("() => viewer.animator.duration") == pytest.approx(
            plan.duration, abs=1 / 30
        )
        # frame instants, and the contact between two frames (the page interpolates there)
        times = [0.0, 1.0, float(report.time), 3.5, float(plan.times(FPS)[-2])]
        _check_page(page, robot, offsets, times=times, traj=plan, q_static=None,
                    obstacles=obstacles, contact_q=report.q, contact_links={"link_6"},
                    contact_triad=True, clouds={}, trace=True)  # fmt: skip
        for t in (0.0, float(report.time)) if UPDATE_DOCS else ():  # the guide's two pictures
            page.evaluate(_READ, [[], t, []])  # seeked there
            page.wait_for_timeout(200)
            shots[t] = page.screenshot()
        marks = _shape_frames(robot, report.q, {"link_6"})
        readings = page.evaluate(_READ, [[f"meshcat/dhkin/contacts/{n}" for n in marks], None, []])
    # the red link touches what it hits: its lowest point on the floor (z = 0 of the base), to
    # the motion check_path's bisection leaves (CONTACT_TIME_FRACTION of its resolution)
    poses = readings["poses"]
    lowest = min(_lowest(_matrix(poses[f"meshcat/dhkin/contacts/{n}"], n), shape)
                 for n, (_, shape) in marks.items())  # fmt: skip
    bound = CONTACT_TIME_FRACTION * report.resolution + POSE_TOL
    assert abs(lowest) <= bound, f"the red link is {lowest * 1e3:.4f} mm off the floor"
    with capsys.disabled():
        offsets.report()
        print(f"demo page: the red link's lowest point is {lowest * 1e3:+.4f} mm from the floor")
    if UPDATE_DOCS:
        (DOCS / "figures").mkdir(exist_ok=True)
        (DOCS / "figures" / "playback-start.png").write_bytes(shots[0.0])
        (DOCS / "figures" / "playback-contact.png").write_bytes(shots[float(report.time)])


# ----------------------------------------------------------------------- a live viewer
def _mounted_robot() -> dhkin.Robot:
    """The paper's robot on a 0.25 m pedestal, turned 20° about z, with a 0.2 m tool."""
    T_world_base = np.eye(4)
    T_world_base[:3, :3] = pin.rpy.rpyToMatrix(0.0, 0.0, math.radians(20.0))
    T_world_base[:3, 3] = [0.3, -0.2, 0.25]
    T_flange_tcp = np.eye(4)
    T_flange_tcp[2, 3] = 0.2
    return dhkin.load(PAPER_ROBOT).with_base(T_world_base).with_tool(T_flange_tcp)


def _wait_for(page: Any, paths: list[str], animated: bool) -> None:
    page.wait_for_function(
        """([paths, animated]) => {
            for (const path of paths) {
                let node = viewer.scene_tree;
                for (const name of path.split('/')) {
                    node = node.children[name];
                    if (node === undefined) return false;
                }
            }
            return !animated || viewer.animator.duration > 0;
        }""",
        arg=[paths, animated],
        timeout=30_000,
    )


def test_live_viewer_draws_everything_where_the_model_is(capsys: pytest.CaptureFixture[str]
                                                        ) -> None:  # fmt: skip
    """A mounted robot with a tool in a live viewer: the cell's obstacles with ``Floor()`` (at
    the pedestal's top, the plane the robot stands on), the contact of q = 0 (the arm hanging
    through the floor), the TCP trace, a point cloud and the Table 5 plan as an animation, at
    four instants; then a live ``show``."""
    robot = _mounted_robot()
    limits = robot.limits()
    plan = time_optimal_353(np.radians(TABLE5_DEG), limits)  # fmt: skip
    world = _cell_obstacles()
    doc = tomllib.loads(CELL.read_text())
    scene = Scene([Floor(),
                   *(Box(b["name"], b["size"], world[b["name"]]) for b in doc["box"]),
                   *(Sphere(s["name"], s["radius"], s["xyz"]) for s in doc["sphere"]),
                   *(Cylinder(c["name"], c["radius"], c["length"], world[c["name"]])
                     for c in doc["cylinder"])])  # fmt: skip
    floor = np.eye(4)
    floor[2, 3] = robot.T_world_base[2, 3]  # Floor(): the horizontal plane through the base
    obstacles = {"floor": floor, **world}
    q_hit = np.zeros(6)  # the flange hangs 0.5 m below the base plane
    report = scene.check(robot, q_hit)
    assert report.collides and ("flange", "floor") in {(c.first, c.second) for c in
                                                       report.contacts}  # fmt: skip
    cloud = np.random.default_rng(0).uniform([-1, -1, 0], [2, 1, 2], (200, 3))
    offsets = Offsets("live viewer")
    with Viewer(robot) as viewer, browser_page() as page:
        viewer.draw_scene(scene)
        viewer.mark_contact(report, q_hit)
        viewer.flange_trace(plan)
        viewer.points("cloud", cloud)
        viewer.frame(plan)
        viewer.animate(plan, play=False)
        page.goto(viewer.url)
        wait_for_robot(page, len(robot.visual_model().geometryObjects))
        shapes = _shape_frames(robot, q_hit, set(report.links))
        _wait_for(page, [f"meshcat/dhkin/contacts/{n}" for n in shapes]
                  + [f"meshcat/dhkin/scene/{n}" for n in obstacles], True)  # fmt: skip
        _check_page(page, robot, offsets, times=[0.0, 1.2, 2.51, float(plan.times(FPS)[-2])],
                    traj=plan, q_static=None, obstacles=obstacles, contact_q=q_hit,
                    contact_links=set(report.links), contact_triad=False,
                    clouds={"cloud": cloud}, trace=True)  # fmt: skip
    with capsys.disabled():
        offsets.report()


# ------------------------------------------------------------------ the controller's world
def test_controller_world_cell_stands_on_its_floor(capsys: pytest.CaptureFixture[str]) -> None:
    """``fanuc.in_controller_world(m710ic50)`` (world origin at the J2 height, 565 mm above the
    base plate) with ``Floor()``: home is free, the floor is drawn at the base plate, and the TCP
    pushed 50 mm below the base plate collides with the floor; a ``Floor(0.0)`` stays at the
    world's z = 0, the J2 height, which home crosses."""
    robot = fanuc.in_controller_world(dhkin.load("m710ic50"))
    T_base_world = fanuc.world_frame(robot)  # the controller's world in the base frame
    assert T_base_world[2, 3] == pytest.approx(0.565)
    home = robot.configuration("home")
    scene = Scene([Floor()])
    assert not scene.check(robot, home).collides
    assert Scene([Floor(0.0)]).check(robot, home).collides  # an explicit height is the world's
    # the TCP 50 mm below the base plate, the tool pointing down as at home (IK in the world)
    T = robot.fk(home)
    T[2, 3] = -T_base_world[2, 3] - 0.05
    q_low = robot.ik(T, q_seed=home)
    _, T_base_flange = _model_frames(robot, q_low)
    assert T_base_flange[2, 3] == pytest.approx(-0.05, abs=1e-9)  # Pinocchio, the base frame
    low = scene.check(robot, q_low)
    assert low.collides and {c.second for c in low.contacts} == {"floor"}
    assert "link_6" in low.links
    floor_world = np.eye(4)
    floor_world[2, 3] = -T_base_world[2, 3]  # the base plate, in the controller's world
    offsets = Offsets("controller world")
    with Viewer(robot) as viewer, browser_page() as page:
        viewer.draw_scene(scene)
        viewer.mark_contact(low, q_low)
        page.goto(viewer.url)
        wait_for_robot(page, len(robot.visual_model().geometryObjects))
        shapes = _shape_frames(robot, q_low, set(low.links))
        _wait_for(page, [f"meshcat/dhkin/contacts/{n}" for n in shapes]
                  + ["meshcat/dhkin/scene/floor"], False)  # fmt: skip
        page.wait_for_timeout(300)  # the live pose of mark_contact's show(q) arrives last
        _check_page(page, robot, offsets, times=[0.0], traj=None, q_static=q_low,
                    obstacles={"floor": floor_world}, contact_q=q_low,
                    contact_links=set(low.links), contact_triad=False, clouds={},
                    trace=False)  # fmt: skip
        r = page.evaluate(_READ, [["meshcat/dhkin/scene/floor"], None, []])
    # the floor node in the base frame: the base plate, z = 0
    floor_in_base = _matrix(r["poses"]["meshcat/dhkin/scene/floor"], "floor")
    assert np.abs(floor_in_base - np.eye(4)).max() <= POSE_TOL
    assert viewer.floor_z == pytest.approx(-0.565)
    with capsys.disabled():
        offsets.report()
