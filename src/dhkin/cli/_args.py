"""Joint angles, poses and frames given on the command line (degrees and millimetres) as the
robot and arrays they name (radians and metres)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from dhkin.errors import InvalidInputError

if TYPE_CHECKING:
    import argparse

    import numpy as np


def _angles(values: Sequence[str], rad: bool, argument: str = "q") -> np.ndarray:
    import numpy as np

    try:
        q = np.array([float(v) for v in values], dtype=float)
    except ValueError as exc:
        raise InvalidInputError(argument, list(values), "numbers (joint angles)") from exc
    return q if rad else np.radians(q)


def _robot_and_q(args: argparse.Namespace) -> tuple[Any, np.ndarray]:
    from dhkin.registry import load

    robot = load(args.robot)
    if args.config is not None and args.q:
        raise InvalidInputError("q", args.q, "either joint angles or --config, not both")
    if args.config is not None:
        return robot, robot.configuration(args.config)
    if not args.q:
        names = ", ".join(sorted(robot.configurations)) or "none"
        raise InvalidInputError(
            "q",
            [],
            f"{robot.n} joint angles ({'rad' if args.rad else 'deg'}) or --config NAME "
            f"(known: {names})",
        )
    q = _angles(args.q, args.rad)
    if q.shape != (robot.n,):
        unit = "rad" if args.rad else "deg"
        raise InvalidInputError("q", args.q, f"{robot.n} joint angles in {unit} for {robot.name}")
    return robot, q


def _xyzwpr_argument(values: Sequence[str] | None, argument: str) -> np.ndarray | None:
    """``--tool`` / ``--base``: X Y Z [mm] W P R [deg] → a 4×4 transform [m]."""
    if values is None:
        return None
    from dhkin.fanuc import xyzwpr_to_pose

    try:
        numbers = [float(v) for v in values]
    except ValueError as exc:
        raise InvalidInputError(argument, list(values), "X Y Z [mm] W P R [deg]") from exc
    return xyzwpr_to_pose(numbers)


def _framed_robot(args: argparse.Namespace, robot: Any) -> tuple[Any, bool]:
    """The robot with ``--utool`` / ``--tool`` / ``--base`` / ``--controller`` applied; and
    whether poses are then TCP poses in a world frame (not the flange in the base frame)."""
    import numpy as np

    tool = _xyzwpr_argument(args.tool, "--tool")
    base = _xyzwpr_argument(args.base, "--base")
    if args.utool is not None and tool is not None:
        raise InvalidInputError("--utool", args.utool, "either --utool or --tool, not both")
    if args.utool is not None:
        try:
            robot = robot.with_tool(args.utool)
        except InvalidInputError as exc:  # named as the command line spells it
            raise InvalidInputError("--utool", args.utool, exc.expected, exc.detail) from exc
    if tool is not None:
        robot = robot.with_tool(tool)
    if getattr(args, "controller", False):
        from dhkin import fanuc

        if base is not None:
            raise InvalidInputError(
                "--base", args.base, "no --base with --controller (poses are then in the "
                "controller's world frame, fixed to the robot)"
            )  # fmt: skip
        robot = fanuc.in_controller_world(robot)
    elif base is not None:
        robot = robot.with_base(base)
    framed = getattr(args, "controller", False) or any(
        x is not None for x in (tool, base, args.utool)
    )
    return robot, framed or not (
        np.array_equal(robot.T_flange_tcp, np.eye(4))
        and np.array_equal(robot.T_world_base, np.eye(4))
    )


def _fanuc_or_none(robot: Any, required: bool = False) -> Any:
    """:mod:`dhkin.fanuc` when the robot has FANUC controller conventions, else None (or, if
    ``required``, the error saying that it has none)."""
    from dhkin import fanuc

    if robot.dh is None or robot.dh.controller.get("convention") != "fanuc":
        if required:
            fanuc.world_frame(robot)  # raises UnsupportedRobotError, naming what is missing
        return None
    return fanuc
