"""The obstacles of a scene: convex shapes at poses of the world frame [m], and the floor.

:class:`Box`, :class:`Sphere` and :class:`Cylinder` stand where they are given in the world
frame; :class:`Floor` is the half-space below a horizontal plane, ``Floor()`` the plane the robot
stands on (:func:`standing_height`), placed for each robot it is checked with.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import coal
import numpy as np

from dhkin._validate import FloatArray, as_float_array, positive_scalar, real_number, transform
from dhkin.errors import InvalidInputError
from dhkin.tolerances import ROTATION_ATOL

if TYPE_CHECKING:
    from dhkin.robot import Robot


def _readonly(a: Any, dtype: Any = np.float64) -> Any:
    array = np.array(a, dtype=dtype)
    array.setflags(write=False)
    return array


def _name(value: Any, argument: str) -> str:
    if not isinstance(value, str) or not value.strip() or value != value.strip() or "/" in value:
        raise InvalidInputError(argument, value, "a non-empty name without '/' or outer spaces")
    return value


def _length(value: Any, argument: str) -> float:
    return positive_scalar(value, argument, "m")


def _pose(T: Any, argument: str) -> FloatArray:
    return _readonly(transform(T, argument))


@dataclass(frozen=True)
class Obstacle:
    """An obstacle: a convex shape at ``T_world_obstacle`` (4×4, [m], world frame). Build one
    with :class:`Box`, :class:`Sphere`, :class:`Cylinder` or :class:`Floor`."""

    name: str
    T_world_obstacle: FloatArray

    def shape(self) -> Any:  # pragma: no cover - every subclass has its own
        raise NotImplementedError

    @property
    def kind(self) -> str:
        return type(self).__name__.lower()

    def placed(self, robot: Robot) -> Obstacle:
        """This obstacle as it stands around ``robot``: itself, fixed in the world (a
        :class:`Floor` without a height is the one that follows the robot)."""
        return self


@dataclass(frozen=True, init=False)
class Box(Obstacle):
    """A box of edge lengths ``size`` (x, y, z) [m], centred at ``T_world_box``."""

    size: FloatArray = field(default_factory=lambda: _readonly(np.ones(3)))

    def __init__(self, name: str, size: Any, T_world_box: Any = None) -> None:
        s = as_float_array(size, "size", "3 edge lengths > 0 [m]")
        if s.shape != (3,) or not np.all(np.isfinite(s)) or np.any(s <= 0):
            raise InvalidInputError("size", size, "3 finite edge lengths > 0 [m]")
        object.__setattr__(self, "name", _name(name, "name"))
        object.__setattr__(self, "T_world_obstacle", _pose(_eye(T_world_box), "T_world_box"))
        object.__setattr__(self, "size", _readonly(s))

    def shape(self) -> Any:
        return coal.Box(*self.size)


@dataclass(frozen=True, init=False)
class Sphere(Obstacle):
    """A sphere of ``radius`` [m] about ``center`` (world frame, [m])."""

    radius: float = 1.0

    def __init__(self, name: str, radius: Any, center: Any = (0.0, 0.0, 0.0)) -> None:
        c = as_float_array(center, "center", "3 coordinates [m]")
        if c.shape != (3,) or not np.all(np.isfinite(c)):
            raise InvalidInputError("center", center, "3 finite coordinates [m]")
        T = np.eye(4)
        T[:3, 3] = c
        object.__setattr__(self, "name", _name(name, "name"))
        object.__setattr__(self, "T_world_obstacle", _readonly(T))
        object.__setattr__(self, "radius", _length(radius, "radius"))

    def shape(self) -> Any:
        return coal.Sphere(self.radius)


@dataclass(frozen=True, init=False)
class Cylinder(Obstacle):
    """A cylinder of ``radius`` and ``length`` [m] along the z axis of ``T_world_cylinder``,
    centred at its origin."""

    radius: float = 1.0
    length: float = 1.0

    def __init__(self, name: str, radius: Any, length: Any, T_world_cylinder: Any = None) -> None:
        object.__setattr__(self, "name", _name(name, "name"))
        object.__setattr__(
            self, "T_world_obstacle", _pose(_eye(T_world_cylinder), "T_world_cylinder")
        )
        object.__setattr__(self, "radius", _length(radius, "radius"))
        object.__setattr__(self, "length", _length(length, "length"))

    def shape(self) -> Any:
        return coal.Cylinder(self.radius, self.length)


def standing_height(robot: Robot) -> float | None:
    """The world height [m] of the plane ``robot`` stands on, or None when that plane is not
    horizontal.

    The plane a robot stands on is its base frame's z = 0 plane, seen in the world through
    ``T_world_base``: the mounting face under the base of every embedded robot (the bottom of
    the base block of ``m710ic50`` and ``m710ic50_paper``, of the base mesh of ``panda``; the
    base mesh of ``ur5`` reaches 3 mm below it). It is horizontal when the base's z axis is the
    world's (within :data:`~dhkin.tolerances.ROTATION_ATOL`), as for a robot moved or turned
    about z (``robot.with_base``, :func:`dhkin.fanuc.in_controller_world`); a robot on a wall or
    a ceiling stands on no floor.
    """
    _require_robot(robot)
    T = robot.T_world_base
    if float(np.abs(T[:3, 2] - (0.0, 0.0, 1.0)).max()) > ROTATION_ATOL:
        return None
    return float(T[2, 3])


class _UnplacedError(InvalidInputError, AttributeError):
    """A pose asked of a floor that has none until it is placed for a robot."""


@dataclass(frozen=True, init=False, repr=False, eq=False)
class Floor(Obstacle):
    """The half-space below a horizontal plane of the world frame.

    ``Floor()``, with no height, is the plane the robot stands on (:func:`standing_height`): its
    base frame's z = 0 plane, wherever the robot is placed in the world (``robot.with_base``,
    :func:`dhkin.fanuc.in_controller_world`). It is placed for each robot it is checked with or
    drawn for (:meth:`Scene.placed`, :meth:`placed`); until then it has no pose
    (``T_world_obstacle`` raises). ``Floor(height)`` is the plane ``z = height`` [m] of the world
    frame, for every robot.

    Args:
        height: the plane's height [m] in the world frame, or None for the plane the robot
            stands on.
        name: the obstacle's name.

    Raises:
        InvalidInputError: ``height`` is not a finite number (or None), a bad ``name``; when
            placed, a floor without a height for a robot whose base is not upright (its z axis
            is not the world's: give the height).
    """

    height: float | None = None

    def __init__(self, height: Any = None, name: str = "floor") -> None:
        object.__setattr__(self, "name", _name(name, "name"))
        if height is None:
            object.__setattr__(self, "height", None)
            return
        expected = "a finite height [m] (world frame), or None for the plane the robot stands on"
        h = real_number(height, "height", expected)
        T = np.eye(4)
        T[2, 3] = h
        object.__setattr__(self, "T_world_obstacle", _readonly(T))
        object.__setattr__(self, "height", h)

    def __getattr__(self, name: str) -> Any:  # only for what the instance lacks
        if name == "T_world_obstacle":
            raise _UnplacedError(
                "T_world_obstacle", f"{self!r}", "a floor placed for a robot: scene.placed(robot) "
                "or floor.placed(robot)", "Floor() is the plane the robot stands on",
            )  # fmt: skip
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    def __repr__(self) -> str:
        return f"Floor(height={self.height!r}, name={self.name!r})"

    def __eq__(self, other: object) -> bool:
        return type(other) is Floor and (self.height, self.name) == (other.height, other.name)

    def __hash__(self) -> int:
        return hash((Floor, self.height, self.name))

    def placed(self, robot: Robot) -> Floor:
        """The floor as it stands around ``robot``: itself with a height, else at the plane
        ``robot`` stands on (:func:`standing_height`), a world height.

        Raises:
            InvalidInputError: no height, and ``robot``'s base is not upright.
        """
        if self.height is not None:
            return self
        height = standing_height(robot)
        if height is None:
            z = np.round(robot.T_world_base[:3, 2], 6).tolist()
            raise InvalidInputError(
                "height", None, "the floor's world height [m] for this robot",
                f"Floor() is the plane the robot stands on, its base frame's z = 0 plane, which "
                f"is not horizontal for {robot.name} (its base's z axis in the world is {z})",
            )  # fmt: skip
        return Floor(height, self.name)

    def shape(self) -> Any:
        return coal.Halfspace(np.array([0.0, 0.0, 1.0]), 0.0)


def _eye(T: Any) -> Any:
    return np.eye(4) if T is None else T


def _require_robot(robot: Any) -> None:
    from dhkin.robot import Robot

    if not isinstance(robot, Robot):
        raise InvalidInputError("robot", robot, "a dhkin Robot (see dhkin.load)")
