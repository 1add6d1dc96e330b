"""An offline HTML page of a robot playing a trajectory: :func:`export_html`."""

from __future__ import annotations

from pathlib import Path

from dhkin._atomic import atomic_write_text
from dhkin._validate import positive_scalar
from dhkin.collision import Scene
from dhkin.errors import InvalidInputError
from dhkin.robot import Robot
from dhkin.traj.trajectory import Trajectory
from dhkin.viewer._page_size import (
    _TRACE_POINT_BYTES,
    _TRACE_RATE,
    _animated_nodes,
    _fixed_page_bytes,
    _require_page_room,
)
from dhkin.viewer._viewer import _PageViewer


def export_html(robot: Robot, trajectory: Trajectory | None, path: str | Path, fps: float = 30.0,
                trace: bool = True, scene: Scene | None = None) -> Path:  # fmt: skip
    """Write an offline HTML page of ``robot`` playing ``trajectory`` (opens from disk, no network).

    The animation plays once on opening; the page's "Animations" controls play, pause and scrub
    it. Written atomically; no server is started (the page is built in this process, as
    meshcat's server would build it). With ``trajectory=None`` the page shows the robot at
    home. The page holds the robot's own mesh files and textures only (module doc). With
    ``scene`` (a :class:`dhkin.collision.Scene`) the page draws its obstacles and, if the
    trajectory collides, the colliding links in red where they first touch
    (:meth:`Viewer.draw_scene`, :meth:`Viewer.mark_contact`).

    The page's size is estimated before anything is built (at most 132 bytes per moving node
    and frame, :data:`MAX_PAGE_BYTES` in all).

    Args:
        robot: the robot.
        trajectory: its joint trajectory [rad], or None.
        path: the file to write.
        fps: frames per second of the animation [Hz].
        trace: draw the TCP path (the flange's without a tool).
        scene: obstacles to draw, and to check the trajectory against.

    Raises:
        InvalidInputError: a bad argument; ``fps`` (or the trajectory's duration) that would make
            the page larger than :data:`MAX_PAGE_BYTES`, naming the largest ``fps`` that fits.
        InsufficientMemoryError: building the page would not fit in memory.
        MeshError: a mesh, or a file a mesh names, is outside the robot's asset folders, missing
            or unreadable; nothing is written.
    """
    if not isinstance(robot, Robot):
        raise InvalidInputError("robot", robot, "a dhkin Robot (see dhkin.load)")
    if trajectory is not None and not isinstance(trajectory, Trajectory):
        raise InvalidInputError("trajectory", trajectory, "a dhkin.traj Trajectory, or None")
    if trajectory is not None and trajectory.n_joints != robot.n:
        raise InvalidInputError(
            "trajectory", f"{trajectory.n_joints} joints", f"{robot.n} joints, like {robot.name}"
        )
    if scene is not None and not isinstance(scene, Scene):
        raise InvalidInputError("scene", scene, "a dhkin.collision.Scene, or None")
    fps = positive_scalar(fps, "fps", "Hz")
    if trajectory is not None:
        fixed = _fixed_page_bytes(robot)
        if trace:
            fixed += (trajectory.duration * _TRACE_RATE + 2.0) * _TRACE_POINT_BYTES
        _require_page_room(trajectory.duration, fps, _animated_nodes(robot), fixed)
    with _PageViewer(robot) as viewer:  # no server: the page is written from this process
        if scene is not None:
            viewer.draw_scene(scene)
            if trajectory is not None:
                report = scene.check_path(robot, trajectory)
                if report.collides:
                    viewer.mark_contact(report)
        if trajectory is not None:
            if trace:
                viewer.flange_trace(trajectory)
            viewer.show(trajectory.evaluate(0.0))
            viewer.frame(trajectory, trajectory.evaluate(0.0))
            viewer.animate(trajectory, fps=fps, play=True)
        html = viewer.static_html()
    return atomic_write_text(path, html)
