"""Meshcat viewer: show configurations, stream trajectories live, send animations, export HTML.

``Viewer(robot)`` starts its own meshcat server (on 127.0.0.1 only; the next free port when one
is taken) or connects to one given by ``zmq_url``, and loads the robot's URDF visuals through
Pinocchio's ``MeshcatVisualizer``. The servers it starts are stopped by :meth:`Viewer.close` and
at interpreter exit (meshcat's own ``close`` leaves them running).

Scene paths: the robot under ``/dhkin/robot``, frame triads under ``/dhkin/frames/<name>`` (the
``flange`` triad follows the flange in :meth:`Viewer.show`, :meth:`Viewer.stream` and
:meth:`Viewer.animate`), traces under ``/dhkin/traces/<name>``, point clouds under
``/dhkin/points/<name>``. Units are metres and seconds.
"""

from __future__ import annotations

import atexit
import contextlib
import io
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import meshcat
import meshcat.animation
import meshcat.geometry as g
import numpy as np
import pinocchio as pin
from pinocchio.visualize import MeshcatVisualizer

from dhkin._atomic import atomic_write_text
from dhkin._validate import FloatArray, as_float_array, joint_vector, positive_scalar, transform
from dhkin.errors import DhkinError, InvalidInputError
from dhkin.robot import Robot
from dhkin.traj.trajectory import Trajectory

__all__ = ["Viewer", "ViewerError", "export_html", "start_server"]

ROOT = "dhkin"


class ViewerError(DhkinError):
    """The meshcat server could not be started or reached."""


def start_server(timeout: float = 30.0) -> tuple[subprocess.Popen[bytes], str, str]:
    """Start a loopback-only meshcat server; returns ``(process, zmq_url, web_url)``."""
    proc = subprocess.Popen(
        [sys.executable, "-u", "-m", "dhkin._meshcat_server"],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    urls: dict[str, str] = {}
    deadline = time.monotonic() + timeout
    stdout = proc.stdout
    if stdout is None:  # pragma: no cover - Popen(stdout=PIPE) always has one
        raise ViewerError("the meshcat server has no output to read its URLs from")
    while len(urls) < 2:
        if time.monotonic() > deadline or proc.poll() is not None:
            _stop(proc)
            raise ViewerError(f"the meshcat server did not start (exit code {proc.poll()})")
        line = stdout.readline().decode("utf-8", "replace").strip()
        match = re.match(r"(zmq_url|web_url)=(\S+)", line)
        if match:
            urls[match.group(1)] = match.group(2)
    atexit.register(_stop, proc)
    return proc, urls["zmq_url"], urls["web_url"]


def _stop(proc: subprocess.Popen[bytes]) -> None:
    if proc.poll() is None:
        try:
            os.killpg(proc.pid, signal.SIGTERM)
        except ProcessLookupError:  # pragma: no cover - already gone
            return
        try:
            proc.wait(timeout=5)
        except subprocess.TimeoutExpired:  # pragma: no cover
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()


def _rgba_hex(color: Any) -> int:
    c = np.clip(np.asarray(color, dtype=float)[:3], 0, 1)
    return round(c[0] * 255) << 16 | round(c[1] * 255) << 8 | round(c[2] * 255)


class Viewer:
    """A meshcat viewer of one robot.

    Args:
        robot: the robot to show.
        zmq_url: connect to this running server instead of starting one.
        triads: show base and flange triads.
    """

    def __init__(self, robot: Robot, zmq_url: str | None = None, triads: bool = True) -> None:
        self.robot = robot
        self._server: subprocess.Popen[bytes] | None = None
        if zmq_url is None:
            self._server, zmq_url, self.url = start_server()
        else:
            self.url = ""
        self.zmq_url = zmq_url
        with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints its URL; we return it
            self.meshcat = meshcat.Visualizer(zmq_url=zmq_url)
        if not self.url:
            self.url = self.meshcat.url()
        visual = robot.visual_model()
        self._viz = MeshcatVisualizer(robot.model, visual, visual)
        self._viz.initViewer(viewer=self.meshcat, loadModel=False)
        self._viz.loadViewerModel(rootNodeName=f"{ROOT}/robot")
        self._visual = visual
        self._vdata = visual.createData()
        self._data = robot.model.createData()
        self._closed = False
        if triads:
            self.triad("base", np.eye(4), scale=0.3)
            self.triad("flange", robot.fk(self._start_q()), scale=0.15)
        self.set_camera([2.9, -2.4, 2.0], [0.5, 0.0, 0.9])
        self.show(self._start_q())
        atexit.register(self.close)

    def _start_q(self) -> FloatArray:
        if "home" in self.robot.configurations:
            return self.robot.configuration("home")
        return np.clip(np.zeros(self.robot.n), self.robot.lower, self.robot.upper)

    def __enter__(self) -> Viewer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"Viewer({self.robot.name!r}, url={self.url!r})"

    # ------------------------------------------------------------------ scene
    def _placements(self, q: FloatArray) -> tuple[list[FloatArray], FloatArray]:
        """Poses of every visual geometry and of the tip frame, from one FK pass."""
        model = self.robot.model
        pin.forwardKinematics(model, self._data, q)
        pin.updateGeometryPlacements(model, self._data, self._visual, self._vdata)
        tip = pin.updateFramePlacement(model, self._data, model.getFrameId(self.robot.tip_frame))
        return [M.homogeneous for M in self._vdata.oMg], tip.homogeneous

    def _node(self, i: int) -> str:
        return self._viz.getViewerNodeName(self._visual.geometryObjects[i], pin.GeometryType.VISUAL)

    def show(self, q: Any) -> None:
        """Put the robot at ``q`` [rad] (and the flange triad at its pose)."""
        q = joint_vector(q, self.robot.n, batch=False)
        self._viz.display(q)
        self.meshcat[f"{ROOT}/frames/flange"].set_transform(self.robot.fk(q))

    def triad(self, name: str, T: Any, scale: float = 0.2) -> None:
        """A coordinate triad (x red, y green, z blue) of ``scale`` [m] at pose ``T`` (4×4)."""
        T = transform(T, "T")
        node = self.meshcat[f"{ROOT}/frames/{name}"]
        node.set_object(g.triad(positive_scalar(scale, "scale", "m")))
        node.set_transform(T)

    def trace(self, name: str, points: Any, color: Any = (0.9, 0.2, 0.2)) -> None:
        """A polyline through ``points`` (k, 3) [m], e.g. the flange path."""
        P = as_float_array(points, "points", "a (k, 3) array of positions [m]")
        if P.ndim != 2 or P.shape[1] != 3 or len(P) < 2:
            raise InvalidInputError("points", P.shape, "a (k ≥ 2, 3) array of positions [m]")
        geometry = g.PointsGeometry(P.T.astype(np.float32))
        material = g.LineBasicMaterial(color=_rgba_hex(color), linewidth=2)
        self.meshcat[f"{ROOT}/traces/{name}"].set_object(g.Line(geometry, material))

    def flange_trace(self, traj: Trajectory, name: str = "flange", rate: float = 100.0) -> None:
        """The flange path of a joint trajectory, as a trace."""
        q = traj.evaluate(traj.times(rate))
        self.trace(name, self.robot.fk(q)[:, :3, 3])

    def points(self, name: str, points: Any, color: Any = (0.2, 0.4, 0.9), size: float = 0.01
               ) -> None:  # fmt: skip
        """A point cloud of ``points`` (k, 3) [m] (for workspaces), ``size`` [m]."""
        P = as_float_array(points, "points", "a (k, 3) array of positions [m]")
        if P.ndim != 2 or P.shape[1] != 3:
            raise InvalidInputError("points", P.shape, "a (k, 3) array of positions [m]")
        colors = np.tile(np.asarray(color, dtype=np.float32)[:3, None], (1, len(P)))
        geometry = g.PointsGeometry(P.T.astype(np.float32), color=colors)
        self.meshcat[f"{ROOT}/points/{name}"].set_object(
            geometry, g.PointsMaterial(size=positive_scalar(size, "size", "m"))
        )

    def delete(self, path: str) -> None:
        """Remove ``/dhkin/<path>`` (e.g. ``"traces/flange"``) from the scene."""
        self.meshcat[f"{ROOT}/{path}"].delete()

    def set_camera(self, position: Any, target: Any = (0.0, 0.0, 0.0)) -> None:
        """Camera at ``position`` looking at ``target`` [m], world frame (z up).

        Pinocchio's ``setCameraPosition`` fails with meshcat 0.3.2; this sets the camera through
        the ``/Cameras/default/rotated/<object>`` property and the orbit target.
        """
        p = as_float_array(position, "position", "3 coordinates [m]")
        t = as_float_array(target, "target", "3 coordinates [m]")
        if p.shape != (3,) or t.shape != (3,):
            raise InvalidInputError("position", p.shape, "3 coordinates [m] each")

        # the camera nodes live in three.js's y-up frame: (x, y, z)_world -> (x, z, -y). The
        # orbit target is the origin of /Cameras/default, so that node moves to the target.
        def y_up(v: FloatArray) -> list[float]:
            return [float(v[0]), float(v[2]), float(-v[1])]

        self.meshcat["/Cameras/default"].set_transform(
            meshcat.transformations.translation_matrix(y_up(t))
        )
        self.meshcat["/Cameras/default/rotated/<object>"].set_property("position", y_up(p - t))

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
        """A meshcat Animation of ``traj`` (robot links and the flange triad), ``fps`` [Hz]."""
        fps = positive_scalar(fps, "fps", "Hz")
        anim = meshcat.animation.Animation(default_framerate=fps)
        times = traj.times(fps)
        flange = f"{ROOT}/frames/flange"
        for frame_index, qi in enumerate(traj.evaluate(times)):
            frame_no = round(times[frame_index] * fps)
            geometries, T_base_flange = self._placements(qi)
            with anim.at_frame(self.meshcat, frame_no) as frame:
                for i, T in enumerate(geometries):
                    frame[self._node(i)].set_transform(T)
                frame[flange].set_transform(T_base_flange)
        return anim

    def animate(self, traj: Trajectory, fps: float = 30.0, repetitions: int = 1,
                play: bool = True) -> None:  # fmt: skip
        """Send ``traj`` as an animation: the browser gets play / pause / scrub controls."""
        self.meshcat.set_animation(self.animation(traj, fps), play=play, repetitions=repetitions)

    # ------------------------------------------------------------------ output
    def static_html(self) -> str:
        """The current scene (and animation) as one self-contained HTML page."""
        return self.meshcat.static_html()

    def close(self) -> None:
        """Stop the server this viewer started (a connected-to server is left running)."""
        if getattr(self, "_closed", True):
            return
        self._closed = True
        if self._server is not None:
            _stop(self._server)
            self._server = None


def export_html(robot: Robot, trajectory: Trajectory | None, path: str | Path, fps: float = 30.0,
                trace: bool = True) -> Path:  # fmt: skip
    """Write an offline HTML page of ``robot`` playing ``trajectory`` (opens from disk, no network).

    The animation plays once on opening; the page's "Animations" controls play, pause and scrub
    it. Written atomically. With ``trajectory=None`` the page shows the robot at home.
    """
    with Viewer(robot) as viewer:
        if trajectory is not None:
            if trace:
                viewer.flange_trace(trajectory)
            viewer.show(trajectory.evaluate(0.0))
            viewer.animate(trajectory, fps=fps, play=True)
        html = viewer.static_html()
    return atomic_write_text(path, html)
