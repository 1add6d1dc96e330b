"""A scene: obstacles in the world frame, and the checks of a robot among them."""

from __future__ import annotations

import os
import threading
import weakref
from collections.abc import Iterable, Mapping
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from dhkin._collision_geometry import padding_margin
from dhkin._toml import parse
from dhkin._validate import (
    FloatArray,
    file_path,
    joint_vector,
    positive_scalar,
    read_text_file,
)
from dhkin.collision.binding import _Bound, _geometry, _thread_count
from dhkin.collision.obstacles import Obstacle, _readonly, _require_robot
from dhkin.collision.path import DEFAULT_RESOLUTION, first_contact
from dhkin.collision.reports import (
    BatchCollisionReport,
    CollisionReport,
    Contact,
    PathCollisionReport,
)
from dhkin.collision.scene_file import MAX_SCENE_BYTES, _scene_from_dict
from dhkin.errors import InvalidInputError

if TYPE_CHECKING:
    from dhkin.robot import Robot
    from dhkin.traj.trajectory import Trajectory


class Scene:
    """Obstacles in the world frame, and the checks of a robot among them.

    Every obstacle's coordinates are in the world frame, where the robot stands at its
    ``T_world_base``; ``Floor()`` without a height is placed at the plane each robot stands on
    (:meth:`placed`).

    Args:
        obstacles: :class:`Floor`, :class:`Box`, :class:`Sphere`, :class:`Cylinder` objects
            (names unique).
        padding: safety margin added to the robot's shapes [m], from 0 to 10 m (default 0).

    A scene is immutable and may be shared by threads. The first check of a robot builds its
    shapes and the pair list (about 0.1 s for a 6-axis arm, 0.2 s from meshes), kept while the
    robot's model lives (its ``with_tool`` / ``with_base`` variants share them); the scene holds
    nothing that keeps a robot alive. Building them raises :class:`MeshError` (a
    :class:`~dhkin.errors.DhkinError`) when a collision mesh is outside the robot's asset
    folders, missing, not a mesh or flat, naming the file and why.
    """

    def __init__(self, obstacles: Iterable[Obstacle] = (), padding: float = 0.0) -> None:
        items = tuple(obstacles) if not isinstance(obstacles, Obstacle) else (obstacles,)
        seen: set[str] = set()
        for o in items:
            if not isinstance(o, Obstacle):
                raise InvalidInputError("obstacles", o, "Floor, Box, Sphere or Cylinder objects")
            if o.name in seen:
                raise InvalidInputError(
                    "obstacles", o.name, "unique obstacle names", "the name is used twice"
                )
            seen.add(o.name)
        self._obstacles = items
        self._padding = padding_margin(padding)
        self._bound: weakref.WeakKeyDictionary[Robot, _Bound] = weakref.WeakKeyDictionary()
        self._lock = threading.Lock()

    @property
    def obstacles(self) -> tuple[Obstacle, ...]:
        return self._obstacles

    @property
    def padding(self) -> float:
        return self._padding

    def placed(self, robot: Robot) -> tuple[Obstacle, ...]:
        """The obstacles as they stand around ``robot``, each at its ``T_world_obstacle``
        (world frame): every obstacle as given, except a :class:`Floor` without a height, put
        at the plane ``robot`` stands on (:meth:`Floor.placed`).

        Every check of ``robot`` and every drawing of the scene for it uses these.

        Raises:
            InvalidInputError: ``robot`` is not a Robot; a floor without a height for a robot
                whose base is not upright.
        """
        _require_robot(robot)
        return tuple(o.placed(robot) for o in self._obstacles)

    def __repr__(self) -> str:
        names = ", ".join(f"{o.kind} {o.name!r}" for o in self._obstacles)
        return f"Scene([{names}])"

    def __getitem__(self, name: str) -> Obstacle:
        for o in self._obstacles:
            if o.name == name:
                return o
        raise InvalidInputError(
            "name", name, f"an obstacle of the scene: {', '.join(o.name for o in self._obstacles)}"
        )

    def with_obstacles(self, *obstacles: Obstacle) -> Scene:
        """A new scene with ``*obstacles`` added."""
        return Scene([*self._obstacles, *obstacles], self._padding)

    # ---------------------------------------------------------------- files
    @classmethod
    def from_toml(cls, path: str | os.PathLike[str]) -> Scene:
        """Read the scene file ``path`` (see ``dhkin/robots/m710ic50_paper/cell.toml``).

        Its ``[units]`` table names ``length`` (m | cm | mm, default m) and ``angle`` (rad |
        deg, default deg), as the robot file does (whose default angle is rad).

        Raises:
            InvalidInputError: unreadable, not a regular file (a FIFO, a device: refused without
                waiting), not TOML (or nested too deeply to read), an unknown key (the nearest
                valid one is named), a bad value (the key and the value are named).
        """
        p = file_path(path, "path")
        text = read_text_file(p, MAX_SCENE_BYTES, "scene file (TOML)")
        return cls.from_dict(parse(text, p, "a TOML scene file"), str(p))

    @classmethod
    def from_dict(cls, doc: Mapping[str, Any], source: str = "<scene>") -> Scene:
        """A scene from the parsed TOML document ``doc`` (``source`` names it in messages)."""
        return cls(*_scene_from_dict(doc, source))

    # ---------------------------------------------------------------- binding
    def _bind(self, robot: Robot) -> _Bound:
        _require_robot(robot)
        with self._lock:
            bound = self._bound.get(robot)
            if bound is None:
                bound = _Bound(self, robot, _geometry(robot, self._padding))
                self._bound[robot] = bound
            return bound

    def pairs(self, robot: Robot) -> tuple[tuple[str, str], ...]:
        """The pairs checked for ``robot``: (robot link, link or obstacle) names, one per pair."""
        return tuple(dict.fromkeys(self._bind(robot).pair_names))

    def fixed_contacts(self, robot: Robot) -> tuple[Contact, ...]:
        """Shapes of ``robot`` that never move (its base) in contact with an obstacle (the floor it
        stands on): decided once, not checked again."""
        return tuple(self._bind(robot).fixed_contacts)

    # ---------------------------------------------------------------- checks
    def check(self, robot: Robot, q: Any, distance: bool = True) -> CollisionReport:
        """Whether ``robot`` at ``q`` [rad] ``(n,)`` collides with itself or the scene.

        Args:
            robot: the robot, placed in the scene at its ``T_world_base``.
            q: its joint vector [rad], ``(n,)``.
            distance: also compute the signed minimum distance [m] and the closest pair
                (slower: every pair's distance instead of a yes/no per pair).
        """
        _require_robot(robot)
        q = joint_vector(q, robot.n, "q", batch=False)
        return self._bind(robot).report(q, bool(distance))

    def check_batch(
        self, robot: Robot, q: Any, distance: bool = False, threads: int = 1
    ) -> BatchCollisionReport:
        """:meth:`check` of every row of ``q`` ``(N, n)`` [rad].

        Args:
            robot: the robot, as in :meth:`check`.
            q: joint vectors [rad], ``(N, n)``.
            distance: also compute each row's signed minimum distance [m] (else NaN).
            threads: threads for the yes/no checks (Pinocchio's ``computeCollisionsInParallel``
                over one ``GeometryPool`` per robot and scene), from 1 to the cores this process
                may run on (``os.sched_getaffinity`` where the system has it).

        Returns:
            ``collides, min_distance`` masks ``(N,)``.

        Raises:
            InvalidInputError: ``threads`` is not a whole number (a bool is not) within that
                range (the message gives the range).
        """
        _require_robot(robot)
        Q = joint_vector(q, robot.n, "q", batch=True)
        Q = Q.reshape(-1, robot.n)
        threads = _thread_count(threads)
        bound = self._bind(robot)
        if len(Q) == 0:
            return BatchCollisionReport(_readonly(np.zeros(0), bool), _readonly(np.zeros(0)))
        with self._lock:  # the pool's buffers are shared: one call at a time
            pool = bound.pool()
            hit = pin.computeCollisionsInParallel(threads, pool, np.asfortranarray(Q.T), True)
        collides = np.asarray(hit, dtype=bool).ravel()
        d = np.full(len(Q), np.nan)
        if distance:
            for i, qi in enumerate(Q):
                di = bound.distances(qi)
                d[i] = di.min() if len(di) else np.inf
            collides = collides | (d < 0)
        return BatchCollisionReport(_readonly(collides, bool), _readonly(d))

    def filter(self, robot: Robot, q: Any) -> FloatArray:
        """The rows of ``q`` ``(k, n)`` [rad] (e.g. ``robot.ik_all(T)``) at which ``robot`` does not
        collide, in order, read-only."""
        _require_robot(robot)
        Q = joint_vector(q, robot.n, "q", batch=True).reshape(-1, robot.n)
        if len(Q) == 0:
            return _readonly(Q)
        collides, _ = self.check_batch(robot, Q)
        return _readonly(Q[~collides])

    def check_path(
        self, robot: Robot, traj: Trajectory, resolution: float = DEFAULT_RESOLUTION
    ) -> PathCollisionReport:
        """The first contact along ``traj``, with a bound on what can be missed.

        Between two checked instants no point of the robot moves more than ``resolution`` [m]
        (or, where the robot is farther than that from everything, more than the clearance at the
        first of them, so that no contact can begin): a contact that is missed is one that
        begins and ends between two instants, no deeper than ``resolution``. See the
        :mod:`dhkin.collision` docstring for the bound.

        Each step is the whole motion allowed, ``max(resolution, clearance)``, wherever on the
        path it ends (not rounded down to an instant of a grid spaced by ``resolution``, which
        made coarse resolutions lose up to a grid interval a step and check more often than fine
        ones). Where the robot is farther than ``resolution`` from everything, the clearance
        sets the steps, at any resolution; a finer resolution adds checks only where the robot
        is nearer, so it does not need fewer checks than a coarser one (up to a check or two:
        a step lands within 1/64 of a grid interval of its target, and the grids differ).

        Args:
            robot: the robot.
            traj: a joint trajectory of the robot's joints [rad].
            resolution: the largest motion of any robot point between two checked instants [m].
        """
        _require_robot(robot)
        from dhkin.traj.trajectory import Trajectory

        if not isinstance(traj, Trajectory):
            raise InvalidInputError("traj", traj, "a dhkin.traj Trajectory")
        if traj.n_joints != robot.n:
            raise InvalidInputError(
                "traj", f"{traj.n_joints} joints", f"{robot.n} joints, like {robot.name}"
            )
        res = positive_scalar(resolution, "resolution", "m")
        bound = self._bind(robot)
        return first_contact(bound, traj, res, resolution)
