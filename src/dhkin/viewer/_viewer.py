"""The :class:`Viewer` of one robot (see :mod:`dhkin.viewer`)."""

from __future__ import annotations

import subprocess
import time
import weakref
from typing import Any

import coal
import meshcat
import meshcat.animation
import meshcat.geometry as g
import numpy as np
import pinocchio as pin
import zmq
from meshcat.path import Path as MeshcatPath

from dhkin._validate import FloatArray, as_float_array, joint_vector, positive_scalar, transform
from dhkin.collision import CollisionReport, Obstacle, PathCollisionReport, Scene
from dhkin.collision.obstacles import standing_height
from dhkin.errors import DhkinError, InvalidInputError, MeshError
from dhkin.robot import Robot
from dhkin.traj.trajectory import Trajectory
from dhkin.viewer._assets import _checked_meshes, _CheckedVisualizer
from dhkin.viewer._camera import CAMERA_FOV_DEG, camera_pose, visual_corners
from dhkin.viewer._connection import (
    ROOT,
    _closed_error,
    _Node,
    _PageWindow,
    _relative_path,
    _Window,
    _window,
)
from dhkin.viewer._page_size import _TRACE_RATE, _animated_nodes, _require_page_room
from dhkin.viewer._server import _release, start_server
from dhkin.viewer._shapes import (
    _CONTACT_COLOR,
    _GRID_COLOR,
    _OBSTACLE_COLOR,
    _box_corners,
    _grid_segments,
    _link_shapes,
    _rgba_hex,
    _shape_parts,
)


class Viewer:
    """A meshcat viewer of one robot.

    Keep a reference to it while its page should stay live: a viewer that is garbage-collected
    stops the server it started, as :meth:`close` does. After :meth:`close` every method that
    draws or sends raises :class:`ViewerError`.

    Args:
        robot: the robot to show.
        zmq_url: connect to this running server instead of starting one.
        triads: show base and flange triads.

    Attributes:
        robot: the robot shown.
        url: the page's address (open it in a browser).
        meshcat: the viewer's root node, a meshcat ``Visualizer`` whose frame is the world frame
            (``viewer.meshcat.jupyter_cell()`` shows the page in a notebook); indexing it, as
            :meth:`node` does, reaches only nodes below it.
        floor_z: world height [m] of the grid: the plane the robot stands on
            (:func:`dhkin.collision.standing_height`; for a base whose z axis is not the world's,
            the lowest point of the base and of the first link).

    Raises:
        MeshError: a mesh of the robot is outside its asset folders, missing or unreadable.
        ViewerError: the server did not start, or none answers at ``zmq_url``.
        InvalidInputError: ``robot`` is not a dhkin Robot.
    """

    _page_only = False  # True: no server, the scene kept in this process for static_html()

    def __init__(self, robot: Robot, zmq_url: str | None = None, triads: bool = True) -> None:
        if not isinstance(robot, Robot):
            raise InvalidInputError("robot", robot, "a dhkin Robot (see dhkin.load)")
        self.robot = robot
        self._closed = True
        self._window: _Window | None = None
        self.floor_z = 0.0
        self._target: FloatArray = np.zeros(3)  # [m] the camera's target (the page's origin)
        self._obstacle_corners: FloatArray = np.zeros((0, 3))  # [m] world, of draw_scene's
        try:
            visual = robot.visual_model()
        except DhkinError:
            raise
        except (RuntimeError, ValueError) as exc:
            raise MeshError(robot.name, f"the visual geometry cannot be loaded ({exc})") from exc
        checked = _checked_meshes(robot, visual)  # before any server starts or byte is sent
        self._server: subprocess.Popen[bytes] | None = None
        sockets: list[zmq.Socket[Any]] = []
        web_url: str | None = None
        if zmq_url is None and not self._page_only:
            self._server, zmq_url, web_url = start_server()
        self._finalizer = weakref.finalize(self, _release, self._server, sockets)
        self._closed = False
        try:
            if zmq_url is None:  # a page-only viewer
                window: _Window = _PageWindow()
            else:
                window = _window(zmq_url, web_url)
                sockets.append(window.zmq_socket)
            self._window = window
            self.zmq_url = zmq_url
            self.url = window.web_url
            self._page = meshcat.Visualizer(window=window)  # /meshcat, the camera
            self._page["/Grid"].set_property("visible", False)  # drawn in the root instead
            self.meshcat = _Node(window=window)
            self.meshcat.path = MeshcatPath(("meshcat", ROOT))
            self._viz = _CheckedVisualizer(robot.model, None, visual)
            self._viz.checked = checked
            # Pinocchio's nodes below the root too (it names the page's camera and background
            # by absolute paths, which it never draws into)
            pinocchio_root = meshcat.Visualizer.view_into(window, self.meshcat.path)
            self._viz.initViewer(viewer=pinocchio_root, loadModel=False)
            self._viz.loadViewerModel(rootNodeName="robot")
            self._visual = visual
            self._vdata = visual.createData()
            self._data = robot.model.createData()
            self._tool = not np.array_equal(robot.T_flange_tcp, np.eye(4))
            self.node("robot").set_transform(robot.T_world_base)  # the mount
            if triads:
                self.triad("base", robot.T_world_base, scale=0.3)
                q0 = self._start_q()
                self.triad("flange", robot.fk(q0, frame=robot.tip_frame), scale=0.15)
                if self._tool:  # the TCP of the robot's tool
                    self.triad("tcp", robot.fk(q0), scale=0.1)
            self.show(self._start_q())
            self._put_grid_on_the_floor()
            self.frame()
        except BaseException:
            self.close()
            raise

    def _start_q(self) -> FloatArray:
        if "home" in self.robot.configurations:
            return self.robot.configuration("home")
        return np.clip(np.zeros(self.robot.n), self.robot.lower, self.robot.upper)

    def __enter__(self) -> Viewer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        state = "closed" if self._closed else f"url={getattr(self, 'url', None)!r}"
        return f"Viewer({self.robot.name!r}, {state})"

    def _require_open(self) -> None:
        if self._closed:
            raise _closed_error()

    # ------------------------------------------------------------------ scene
    def node(self, path: str) -> Any:
        """The meshcat node at ``path`` below the viewer's root (the world frame, [m]), e.g.
        ``viewer.node("marks/target").set_object(...)``: the one way to draw into the page, so
        that whatever is drawn moves with the rest when the camera is framed.

        Raises:
            InvalidInputError: ``path`` would leave the root (a leading or trailing ``/``, an
                empty, ``.`` or ``..`` part).
            ViewerError: the viewer is closed.
        """
        self._require_open()
        return self.meshcat[path]

    def _placements(self, q: FloatArray) -> tuple[list[FloatArray], FloatArray]:
        """Poses of every visual geometry and of the tip frame, from one FK pass, base frame."""
        model = self.robot.model
        pin.forwardKinematics(model, self._data, q)
        pin.updateGeometryPlacements(model, self._data, self._visual, self._vdata)
        tip = pin.updateFramePlacement(model, self._data, model.getFrameId(self.robot.tip_frame))
        return [M.homogeneous for M in self._vdata.oMg], tip.homogeneous

    def _link_transforms(self, q: FloatArray) -> tuple[list[FloatArray], FloatArray]:
        """The transforms of the robot's visual nodes at ``q`` (base frame; a mesh's scale in the
        rotation's columns, as Pinocchio's MeshcatVisualizer sets them) and ``T_base_tip``."""
        geometries, tip = self._placements(q)
        scaled = [T @ np.diag([*np.asarray(obj.meshScale, dtype=float).ravel(), 1.0])
                  for obj, T in zip(self._visual.geometryObjects, geometries)]  # fmt: skip
        return scaled, tip

    def _node(self, i: int) -> str:
        return self._viz.getViewerNodeName(self._visual.geometryObjects[i], pin.GeometryType.VISUAL)

    def show(self, q: Any) -> None:
        """Put the robot at ``q`` [rad] (and the flange and TCP triads at their poses)."""
        self._require_open()
        q = joint_vector(q, self.robot.n, batch=False)
        links, T_base_tip = self._link_transforms(q)
        for i, T in enumerate(links):
            self.node(self._node(i)).set_transform(T)
        T_world_flange = self.robot.T_world_base @ T_base_tip
        self.node("frames/flange").set_transform(T_world_flange)
        if self._tool:
            self.node("frames/tcp").set_transform(T_world_flange @ self.robot.T_flange_tcp)

    def triad(self, name: str, T: Any, scale: float = 0.2) -> None:
        """A coordinate triad ``name`` (x red, y green, z blue) of ``scale`` [m] at pose ``T``
        (4×4, world frame), under ``frames/<name>``."""
        self._require_open()
        T = transform(T, "T")
        node = self.node(f"frames/{_relative_path(name)}")
        node.set_object(g.triad(positive_scalar(scale, "scale", "m")))
        node.set_transform(T)

    def trace(self, name: str, points: Any, color: Any = (0.9, 0.2, 0.2)) -> None:
        """A polyline ``name`` through ``points`` (k, 3) [m] (world frame) in ``color`` (RGB, 0
        to 1), e.g. the flange path, under ``traces/<name>``."""
        self._require_open()
        P = as_float_array(points, "points", "a (k, 3) array of positions [m]")
        if P.ndim != 2 or P.shape[1] != 3 or len(P) < 2:
            raise InvalidInputError("points", P.shape, "a (k ≥ 2, 3) array of positions [m]")
        geometry = g.PointsGeometry(P.T.astype(np.float32))
        material = g.LineBasicMaterial(color=_rgba_hex(color), linewidth=2)
        self.node(f"traces/{_relative_path(name)}").set_object(g.Line(geometry, material))

    def flange_trace(self, traj: Trajectory, name: str = "flange", rate: float = _TRACE_RATE
                     ) -> None:  # fmt: skip
        """The TCP path of ``traj`` (the flange's without a tool), world frame, sampled at
        ``rate`` [Hz], as the trace ``name``."""
        self._require_open()
        q = traj.evaluate(traj.times(rate))
        self.trace(name, self.robot.fk(q)[:, :3, 3])

    def points(self, name: str, points: Any, color: Any = (0.2, 0.4, 0.9), size: float = 0.01
               ) -> None:  # fmt: skip
        """A point cloud ``name`` of ``points`` (k, 3) [m] (world frame; for workspaces) in
        ``color`` (RGB, 0 to 1), ``size`` [m], under ``points/<name>``."""
        self._require_open()
        P = as_float_array(points, "points", "a (k, 3) array of positions [m]")
        if P.ndim != 2 or P.shape[1] != 3:
            raise InvalidInputError("points", P.shape, "a (k, 3) array of positions [m]")
        colors = np.tile(np.asarray(color, dtype=np.float32)[:3, None], (1, len(P)))
        geometry = g.PointsGeometry(P.T.astype(np.float32), color=colors)
        self.node(f"points/{_relative_path(name)}").set_object(
            geometry, g.PointsMaterial(size=positive_scalar(size, "size", "m"))
        )

    def delete(self, path: str) -> None:
        """Remove the node at ``path`` below the root (e.g. ``"traces/flange"``, ``"contacts"``)
        and everything below it."""
        self.node(path).delete()

    def _draw_shape(self, path: str, shape: Any, T_world_shape: FloatArray, material: Any,
                    centre: FloatArray | None = None) -> None:  # fmt: skip
        """A coal shape at ``T_world_shape`` as the node ``path`` (see :func:`_shape_parts`)."""
        node = self.node(path)
        for part, geometry in _shape_parts(shape, centre):
            (node if part is None else node[part]).set_object(geometry, material)
        node.set_transform(T_world_shape)

    def draw_scene(self, scene: Scene, opacity: float = 0.5) -> None:
        """Draw the obstacles of ``scene`` as they stand around the viewer's robot
        (:meth:`dhkin.collision.Scene.placed`), each under ``scene/<name>`` at its
        ``T_world_obstacle``; replaces a scene drawn before.

        A floor is drawn as a square slab of :data:`FLOOR_DRAWN_SIZE` [m] just below its plane,
        centred under the robot's base.

        Args:
            scene: a :class:`dhkin.collision.Scene`.
            opacity: of the obstacles, in (0, 1].
        """
        self._require_open()
        if not isinstance(scene, Scene):
            raise InvalidInputError("scene", scene, "a dhkin.collision.Scene")
        opacity = positive_scalar(opacity, "opacity", "unitless")
        if opacity > 1:
            raise InvalidInputError("opacity", opacity, "a number in (0, 1]")
        material = g.MeshLambertMaterial(
            color=_OBSTACLE_COLOR, opacity=opacity, transparent=opacity < 1
        )
        placed: list[Obstacle] = list(scene.placed(self.robot))
        self.delete("scene")
        base = self.robot.T_world_base[:3, 3]
        corners = []
        for o in placed:
            T = np.asarray(o.T_world_obstacle)
            centre = T[:3, :3].T @ (base - T[:3, 3])  # the base, in the obstacle's frame
            shape = o.shape()
            self._draw_shape(f"scene/{_relative_path(o.name)}", shape, T, material, centre)
            if not isinstance(shape, coal.Halfspace):  # a floor is not framed: it has no end
                corners.append(_box_corners(shape, T))
        self._obstacle_corners = np.concatenate(corners) if corners else np.zeros((0, 3))

    def mark_contact(self, report: CollisionReport | PathCollisionReport, q: Any = None) -> None:
        """Show the robot at a contact and mark the colliding links' shapes in red.

        For a :class:`~dhkin.collision.PathCollisionReport` the robot is put at the first
        contact instant (``q`` defaults to ``report.q``) and a ``contact`` triad at its TCP; for
        a :class:`~dhkin.collision.CollisionReport` pass the ``q`` [rad] it was checked at. Each
        colliding link's shapes (:func:`dhkin.collision.robot_geometry`) are drawn under
        ``contacts/<shape>`` at their world pose at ``q``; ``viewer.delete("contacts")`` removes
        them, as the next ``mark_contact`` does.

        Raises:
            InvalidInputError: ``report`` is not a collision report, or there is no ``q``.
        """
        self._require_open()
        if not isinstance(report, (CollisionReport, PathCollisionReport)):
            raise InvalidInputError("report", report, "a CollisionReport or PathCollisionReport")
        robot = self.robot
        if q is None:
            q = getattr(report, "q", None)
        if q is None:
            raise InvalidInputError("q", None, "the configuration the report was made at [rad]")
        q = joint_vector(q, robot.n, "q", batch=False)
        self.delete("contacts")
        self.show(q)
        red = g.MeshLambertMaterial(color=_CONTACT_COLOR, opacity=0.6, transparent=True)
        for name, shape, T in _link_shapes(robot, q, set(report.links)):
            self._draw_shape(f"contacts/{_relative_path(name)}", shape, T, red)
        if isinstance(report, PathCollisionReport) and report.time is not None:
            self.triad("contact", robot.fk(q), scale=0.25)

    def set_camera(self, position: Any, target: Any = (0.0, 0.0, 0.0)) -> None:
        """Camera at ``position`` looking at ``target`` [m], world frame (z up).

        Pinocchio's ``setCameraPosition`` fails with meshcat 0.3.2, and meshcat 0.3.2's orbit
        controls always turn about the page's origin (their target cannot be set). So the scene
        moves instead: the ``/meshcat`` node (above the viewer's root: everything this viewer
        draws, the grid included) and meshcat's axes are shifted by ``-target``, and the camera is
        put at ``position - target`` from the page's origin. Every pose *within* the root is
        unchanged; the mouse orbits about ``target``.

        Raises:
            InvalidInputError: ``position`` or ``target`` is not 3 finite coordinates, or they
                coincide.
        """
        self._require_open()
        p = as_float_array(position, "position", "3 coordinates [m]")
        t = as_float_array(target, "target", "3 coordinates [m]")
        for name, v, given in (("position", p, position), ("target", t, target)):
            if v.shape != (3,) or not np.all(np.isfinite(v)):
                raise InvalidInputError(name, given, "3 finite coordinates [m]")
        if np.allclose(p, t):
            raise InvalidInputError("position", p.tolist(), "a point away from the target")
        self._target = t.copy()
        self._camera_offset = p - t  # where the page's camera sits, from the page's origin
        self._page["/meshcat"].set_transform(meshcat.transformations.translation_matrix(-t))
        self._place_grid()

        # below /Cameras/default, "rotated" turns to three.js's y-up frame, where the camera
        # object's position is given: (x, y, z)_world -> (x, z, -y)
        def y_up(v: FloatArray) -> list[float]:
            return [float(v[0]), float(v[2]), float(-v[1])]

        self._page["/Cameras/default"].set_transform(np.eye(4))
        self._page["/Cameras/default/rotated/<object>"].set_property("fov", CAMERA_FOV_DEG)
        self._page["/Cameras/default/rotated/<object>"].set_property("position", y_up(p - t))

    def _place_grid(self) -> None:
        """The grid (the floor) at ``z = floor_z`` of the world under the base, in the root (so
        framing moves it with the rest); meshcat's axes at the world origin."""
        x, y = self.robot.T_world_base[:2, 3]
        self.node("grid").set_transform(
            meshcat.transformations.translation_matrix([x, y, self.floor_z])
        )
        self._page["/Axes"].set_transform(meshcat.transformations.translation_matrix(-self._target))

    def _visual_corners(self, q: FloatArray, joints: int | None = None) -> FloatArray:
        """:func:`~dhkin.viewer._camera.visual_corners` of the robot at ``q`` [rad]."""
        geometries, _ = self._placements(q)
        return visual_corners(self.robot, self._visual, self._data, geometries, q, joints)

    def _put_grid_on_the_floor(self) -> None:
        """meshcat's grid (at z = 0 of the page) to the plane the robot stands on; for a base
        whose z axis is not the world's, to the lowest point of the base and the first link."""
        height = standing_height(self.robot)
        if height is None:
            height = float(self._visual_corners(self._start_q(), joints=1)[:, 2].min())
        self.floor_z = height
        lines = g.PointsGeometry(_grid_segments().astype(np.float32))
        self.node("grid").set_object(g.LineSegments(lines, g.LineBasicMaterial(color=_GRID_COLOR)))
        self._place_grid()

    def frame(self, traj: Trajectory | None = None, q: Any = None) -> None:
        """Aim the camera at the robot, the obstacles drawn (:meth:`draw_scene`; not a floor)
        and, with ``traj``, the flange path of ``traj``.

        The robot is taken at ``q`` [rad] (default its start pose: ``home`` when it has one),
        and the camera looks from the front right and above (:data:`CAMERA_DIRECTION`) at the
        middle of everything framed, from the distance at which all of it fits in the view with
        :data:`FRAME_MARGIN` to spare (a vertical field of view of :data:`CAMERA_FOV_DEG`, a
        window at least as wide as it is tall); what is framed spans at least
        :data:`FRAME_MIN_EXTENT` [m]. Done on opening; :func:`export_html` frames its trajectory.
        """
        self._require_open()
        q = self._start_q() if q is None else joint_vector(q, self.robot.n, batch=False)
        points = [self._visual_corners(q), self._obstacle_corners]
        if traj is not None:
            points.append(self.robot.fk(traj.evaluate(traj.times(50.0)))[:, :3, 3])
        self.set_camera(*camera_pose(np.concatenate(points)))

    # ------------------------------------------------------------------ motion
    def stream(self, traj: Trajectory, rate: float = 60.0, speed: float = 1.0,
               realtime: bool = True) -> int:  # fmt: skip
        """Play ``traj`` live: send a configuration every ``1/rate`` s of trajectory time.

        Args:
            traj: the joint trajectory.
            rate: frames per second of trajectory time [Hz].
            speed: playback speed (2 = twice as fast).
            realtime: sleep to keep wall time in step with ``speed``; ``False`` sends frames as
                fast as possible.

        Returns:
            the number of frames sent.
        """
        self._require_open()
        rate = positive_scalar(rate, "rate", "Hz")
        speed = positive_scalar(speed, "speed", "unitless")
        times = traj.times(rate)
        q = traj.evaluate(times)
        start = time.monotonic()
        for t, qi in zip(times, q):
            if realtime:
                delay = t / speed - (time.monotonic() - start)
                if delay > 0:
                    time.sleep(delay)
            self.show(qi)
        return len(times)

    def animation(self, traj: Trajectory, fps: float = 30.0) -> meshcat.animation.Animation:
        """A meshcat Animation of ``traj`` (robot links, the flange and TCP triads), ``fps`` [Hz].

        Raises:
            InvalidInputError: ``fps`` or the trajectory's duration would make an animation
                larger than :data:`MAX_PAGE_BYTES` (the largest ``fps`` that fits is named).
            InsufficientMemoryError: building it would not fit in memory.
        """
        self._require_open()
        fps = positive_scalar(fps, "fps", "Hz")
        _require_page_room(traj.duration, fps, _animated_nodes(self.robot), 0.0)
        anim = meshcat.animation.Animation(default_framerate=fps)
        times = traj.times(fps)
        flange = _relative_path("frames/flange")
        nodes = [_relative_path(self._node(i)) for i in range(len(self._visual.geometryObjects))]
        for frame_index, qi in enumerate(traj.evaluate(times)):
            frame_no = round(times[frame_index] * fps)
            links, T_base_flange = self._link_transforms(qi)
            T_world_flange = self.robot.T_world_base @ T_base_flange
            with anim.at_frame(self.meshcat, frame_no) as frame:
                for name, T in zip(nodes, links):
                    frame[name].set_transform(T)
                frame[flange].set_transform(T_world_flange)
                if self._tool:
                    frame["frames/tcp"].set_transform(T_world_flange @ self.robot.T_flange_tcp)
        return anim

    def animate(self, traj: Trajectory, fps: float = 30.0, repetitions: int = 1,
                play: bool = True) -> None:  # fmt: skip
        """Send ``traj`` as an animation at ``fps`` frames per second, ``repetitions`` times
        (started at once with ``play``): the browser gets play / pause / scrub controls."""
        self._require_open()
        self._page.set_animation(self.animation(traj, fps), play=play, repetitions=repetitions)

    # ------------------------------------------------------------------ output
    def static_html(self) -> str:
        """The current scene (and animation) as one self-contained HTML page."""
        self._require_open()
        return str(self._page.static_html())

    def close(self) -> None:
        """Close the connection and stop the server this viewer started.

        A server it connected to is left running. Also done when the viewer is garbage-collected
        and at interpreter exit. Closing twice does nothing.
        """
        if self._closed:
            return
        self._closed = True
        if self._window is not None:
            self._window.closed = True
        self._finalizer()
        self._server = None


class _PageViewer(Viewer):
    """A viewer of a page that no browser shows live (:func:`export_html`'s): no server, its
    scene kept in this process (:class:`_PageWindow`); ``url`` and ``zmq_url`` are None."""

    _page_only = True
