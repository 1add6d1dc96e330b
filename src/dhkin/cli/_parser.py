"""The argument parser of the ``dhkin`` command: every command, its arguments and their help.

A command's module is imported only when the command runs (:func:`_command`), so that the
parser, ``--help`` and ``--version`` load none of them.
"""

from __future__ import annotations

import argparse
import importlib
import math
import os
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, NoReturn

from dhkin.cli._limits import _add_limit_arguments
from dhkin.cli._plan_budget import PLAN_METHODS
from dhkin.cli._status import EXIT_CODES, EXIT_ERROR


def _columns() -> int:
    """The terminal's width as :func:`shutil.get_terminal_size` gives it (``$COLUMNS``, else the
    terminal of standard output, else 80), without importing :mod:`shutil` and the three
    compression modules it loads: argparse does on every ``add_argument``, for every command."""
    try:
        columns = int(os.environ.get("COLUMNS", "0"))
    except ValueError:
        columns = 0
    if columns <= 0:
        try:
            columns = os.get_terminal_size(sys.__stdout__.fileno()).columns  # type: ignore[union-attr]
        except (AttributeError, ValueError, OSError):
            columns = 0
    return columns or 80


class _Width:
    """An argparse help formatter of the terminal's width (:func:`_columns`), less 2 as argparse
    has it."""

    def __init__(self, prog: str, indent_increment: int = 2, max_help_position: int = 24,
                 width: int | None = None) -> None:  # fmt: skip
        width = _columns() - 2 if width is None else width
        super().__init__(prog, indent_increment, max_help_position, width)  # type: ignore[call-arg]


class _Formatter(_Width, argparse.HelpFormatter):
    pass


class _RawFormatter(_Width, argparse.RawDescriptionHelpFormatter):
    pass


class _Parser(argparse.ArgumentParser):
    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("formatter_class", _Formatter)
        super().__init__(*args, **kwargs)

    def error(self, message: str) -> NoReturn:  # one line, exit 2, like every other error
        self.exit(EXIT_ERROR, f"dhkin: error: {message}\n")


def _command(module: str, name: str) -> Callable[[argparse.Namespace], int]:
    """The command ``name`` of the module ``dhkin.cli.<module>``, imported when it runs."""

    def run(args: argparse.Namespace) -> int:
        command: Callable[[argparse.Namespace], int] = getattr(
            importlib.import_module(f"dhkin.cli.{module}"), name
        )
        return command(args)

    return run


def _add_frame_arguments(p: argparse.ArgumentParser, controller: bool) -> None:
    """``--tool`` / ``--utool`` / ``--base`` (and ``--controller``): where the TCP is and where
    the robot stands; poses are then the TCP's in the world frame (see
    :func:`dhkin.cli._args._framed_robot`)."""
    six = ("X", "Y", "Z", "W", "P", "R")
    p.add_argument("--tool", nargs=6, metavar=six,
                   help="tool (flange → TCP): X Y Z [mm], W P R [deg] about fixed x, y, "
                   "z")  # fmt: skip
    p.add_argument("--utool", metavar="NAME", help="a named tool of the robot ([tools.NAME])")
    p.add_argument("--base", nargs=6, metavar=six,
                   help="robot mount (world → base): X Y Z [mm], W P R [deg]")  # fmt: skip
    if controller:
        p.add_argument("--controller", action="store_true",
                       help="FANUC controller's terms: its joint angles (J3 from the horizontal), "
                       "poses in its world frame as X Y Z W P R; prints both views")  # fmt: skip


def _number(expected: str, minimum: float, strict: bool) -> Callable[[str], float]:
    """An argparse ``type=``: a finite number ``> minimum`` (``strict``) or ``>= minimum``; any
    other text is argparse's one-line error (exit 2) naming the argument, the text and
    ``expected``."""

    def number(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            value = math.nan
        if not (math.isfinite(value) and (value > minimum if strict else value >= minimum)):
            raise argparse.ArgumentTypeError(f"got {text!r}, expected {expected}")
        return value

    return number


def _link_radius(text: str) -> float:
    """``--link-radius``: the URDF writer's rule (finite, at least ``dhkin.urdf.MIN_LINK_RADIUS``),
    read from there when the option is given (the writer is loaded then anyway)."""
    from dhkin.urdf import MIN_LINK_RADIUS

    rule = _number(f"a finite radius >= {MIN_LINK_RADIUS:g} [m]", MIN_LINK_RADIUS, strict=False)
    return rule(text)


def _whole(expected: str, minimum: int) -> Callable[[str], int]:
    """An argparse ``type=``: a whole number ``>= minimum`` written as one (``2``, not ``2.0``);
    any other text is argparse's one-line error (exit 2) naming the argument, the text and
    ``expected``."""

    def whole(text: str) -> int:
        # digits alone: int() would also take "+3", " 3 " and "1_0"
        value = int(text) if text.isascii() and text.isdigit() else minimum - 1
        if value < minimum:
            raise argparse.ArgumentTypeError(f"got {text!r}, expected {expected}")
        return value

    return whole


_RATE = _number("a finite sample rate > 0 [Hz]", 0.0, strict=True)
_POSITIVE = _number("a finite number > 0", 0.0, strict=True)


def _add_scene_arguments(p: argparse.ArgumentParser, what: str) -> None:
    """``--scene`` / ``--resolution``: the obstacles to check ``what`` against (``plan``,
    ``check-ls``)."""
    p.add_argument("--scene", help="a scene file (.toml: floor, boxes, spheres, cylinders [m]) "
                   f"to check {what} against, self-collision included")  # fmt: skip
    p.add_argument("--resolution", type=_number("a finite distance > 0 [mm]", 0.0, strict=True),
                   default=5.0,
                   help="with --scene: the most any robot point moves between two checked "
                   "instants [mm] (default: %(default)s)")  # fmt: skip


def _fk_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("q", nargs="*", help="joint angles, degrees unless --rad")
    p.add_argument(
        "--robot", default="m710ic50", help="robot name or .toml/.urdf path (default m710ic50)"
    )
    p.add_argument("--config", help="a named configuration instead of angles (e.g. home, check)")
    p.add_argument("--frame", help="frame to report (default the robot's tip frame)")
    p.add_argument("--rad", action="store_true", help="angles are in radians")
    _add_frame_arguments(p, controller=True)
    p.add_argument("--json", action="store_true", help="machine-readable output (SI units)")


def _ik_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--robot", default="m710ic50", help="robot name or .toml/.urdf path (default: %(default)s)"
    )
    p.add_argument(
        "--xyz",
        nargs=3,
        type=float,
        metavar=("X", "Y", "Z"),
        help="TCP position (the flange's without a tool), mm (or m with --m)",
    )
    p.add_argument(
        "--rpy",
        nargs=3,
        metavar=("ROLL", "PITCH", "YAW"),
        help="orientation R = Rz(yaw)·Ry(pitch)·Rx(roll), degrees unless --rad",
    )
    p.add_argument(
        "--matrix",
        nargs=9,
        type=float,
        metavar="R",
        help="orientation as a rotation matrix, 9 numbers row by row",
    )
    p.add_argument("--config", help="the pose of a named configuration (e.g. check)")
    p.add_argument("--from-q", nargs="+", metavar="Q", help="the pose of these joint angles")
    p.add_argument("--near", nargs="+", metavar="Q", help="mark the solution nearest these angles")
    p.add_argument("--m", action="store_true", help="--xyz is in metres")
    p.add_argument("--rad", action="store_true", help="angles are in radians")
    p.add_argument(
        "--numeric",
        action="store_true",
        help="damped least squares instead of the closed form (any robot)",
    )
    _add_frame_arguments(p, controller=True)
    p.add_argument(
        "--fanuc-config",
        metavar="CONF",
        help="only the solution of this FANUC configuration, e.g. 'N U T, 0, 0, 0'",
    )
    p.add_argument("--json", action="store_true", help="machine-readable output (SI units)")


def _demo_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", default="dhkin-demo", help="output folder (default: %(default)s)")
    p.add_argument(
        "--live",
        action="store_true",
        help="also stream the plan to a browser viewer, and keep it open until Ctrl-C",
    )
    p.add_argument(
        "--hold",
        type=_number("a finite time ≥ 0 [s]", 0.0, strict=False),
        default=None,
        metavar="SECONDS",
        help="with --live, close the viewer this long after streaming instead of waiting for "
        "Ctrl-C [s] (default: wait for Ctrl-C)",
    )
    p.add_argument(
        "--playback-speed",
        type=_number("a finite factor > 0 (1: real time)", 0.0, strict=True),
        default=1.0,
        metavar="FACTOR",
        help="with --live, stream the plan at this multiple of real time (2: twice as fast) "
        "(default: %(default)s)",
    )


def _workspace_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--robot", default="m710ic50",
                   help="robot name or .toml path (D-H robots) (default: %(default)s)")  # fmt: skip
    p.add_argument(
        "--n", type=int, default=1_000_000, help="number of samples (default: %(default)s)"
    )
    p.add_argument("--seed", type=int, default=0, help="random seed (default: %(default)s)")
    p.add_argument(
        "--voxel",
        type=float,
        default=0.15,
        help="reachability voxel edge [m] (default: %(default)s)",
    )
    p.add_argument(
        "--orientations", type=int, default=32, help="orientations per voxel (default: %(default)s)"
    )
    p.add_argument("--scheduler", help="address of a dask scheduler (tcp://host:port)")
    p.add_argument("--timeout", type=_number("a finite time > 0 [s]", 0.0, strict=True),
                   default=10.0,
                   help="scheduler connect timeout [s] (default: %(default)s)")  # fmt: skip
    p.add_argument("--out", default="dhkin-workspace", help="output folder (default: %(default)s)")


def _plan_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--robot",
        default="m710ic50_paper",
        help="robot name or .toml/.urdf path (default: %(default)s: the table5 waypoints are "
        "the paper's, in its table's joint angles)",
    )
    p.add_argument(
        "--waypoints",
        default="table5",
        help="CSV of joint angles in degrees, one row per point (a header only as the first "
        "row), or 'table5' (default)",
    )
    p.add_argument(
        "--method",
        nargs="+",
        default=["all"],
        choices=["all", *PLAN_METHODS],
        metavar="METHOD",
        help="what to plan, one or more of: cubic, quintic, hybrid_353 (at the given "
        "durations, each also time-scaled onto the limits), time_optimal_353 (the 3-5-3 with "
        "the shortest durations: exactly 4 waypoints), fastest (the fastest jerk-limited "
        "motion through the waypoints: needs velocity, acceleration and jerk limits), or all "
        "(each that applies); more waypoints than a method plans in about a minute are refused "
        "(fastest: 1000) (default: all)",
    )
    p.add_argument(
        "--restarts",
        type=_whole("a whole number >= 0", 0),
        default=None,
        help="--method fastest: this many perturbed restarts after its search, each kept if "
        "shorter (a shorter plan on many sets, at about one more search each; the plan and its "
        "lower bound are reported either way) (default: one for 7 to 50 waypoints, else none)",
    )
    p.add_argument(
        "--durations",
        nargs="+",
        type=float,
        help="segment durations [s], one per segment or one for all (default 2 s each, as "
        "chosen for Table 5)",
    )
    p.add_argument(
        "--joint",
        type=int,
        default=2,
        help="joint to plot and tabulate (1-based) (default: %(default)s)",
    )
    p.add_argument(
        "--rate", type=_RATE, default=100.0, help="CSV sample rate [Hz] (default: %(default)s)"
    )
    figures = p.add_mutually_exclusive_group()
    figures.add_argument(
        "--all-joints",
        action="store_true",
        help="also plot every joint's position, one panel each (<method>_joints.png)",
    )
    figures.add_argument(
        "--no-plots",
        action="store_true",
        help="write the CSV and JSON files only, no figure (quicker, for scripted runs)",
    )
    p.add_argument("--out", default="dhkin-plan", help="output folder (default: %(default)s)")
    p.add_argument("--ros", metavar="FILE",
                   help="also write the plan of the one --method as a ROS 2 JointTrajectory "
                   "(YAML: points at --rate and at every via instant) to FILE")  # fmt: skip
    _add_scene_arguments(p, "every plan")
    p.add_argument(
        "--ls",
        metavar="FILE",
        help="also write the waypoints as a FANUC TP program (J P[i] <t>sec CNT100; FANUC "
        "robots), at --durations, or at the plan's times with --method time_optimal_353 alone",
    )
    _add_limit_arguments(p)


def _move_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--robot", default="m710ic50", help="robot name or .toml/.urdf path (default: %(default)s)"
    )
    p.add_argument("--start", nargs="+", metavar="Q",
                   help="start joint angles, degrees unless --rad (the controller's J1..J6 with "
                   "--controller) (default: --start-config)")  # fmt: skip
    p.add_argument(
        "--start-config",
        default="home",
        help="start at a named configuration (default: %(default)s)",
    )
    p.add_argument(
        "--to",
        nargs=3,
        type=float,
        action="append",
        required=True,
        metavar=("X", "Y", "Z"),
        help="a tip (TCP) position to move to, mm: in the base frame, the world frame with "
        "--base, the controller's world frame with --controller (repeat for a polyline; "
        "orientation kept)",
    )
    p.add_argument(
        "--speed",
        type=_POSITIVE,
        default=500.0,
        help="linear tip speed [mm/s] (default: %(default)s)",
    )
    p.add_argument(
        "--angular-speed",
        type=_POSITIVE,
        default=180.0,
        help="angular speed [deg/s, rad/s with --rad] (default: %(default)s)",
    )
    p.add_argument(
        "--blend",
        type=_number("a finite number >= 0", 0.0, strict=False),
        default=0.0,
        help="corner blend radius [mm] (0: stop) (default: %(default)s)",
    )
    p.add_argument("--rad", action="store_true", help="angles are in radians")
    p.add_argument(
        "--rate", type=_RATE, default=100.0, help="CSV sample rate [Hz] (default: %(default)s)"
    )
    p.add_argument("--out", default="dhkin-move", help="output folder (default: %(default)s)")
    p.add_argument("--ls", metavar="FILE", help="also write the move as a FANUC TP program "
                   "(L P[i] <speed>mm/sec CNTn; FANUC robots)")  # fmt: skip
    p.add_argument("--ros", metavar="FILE",
                   help="also write the move as a ROS 2 JointTrajectory (YAML: points at --rate "
                   "and at every breakpoint) to FILE")  # fmt: skip
    _add_frame_arguments(p, controller=True)
    _add_limit_arguments(p)


def _check_ls_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("program", help="the TP program (.ls, the ASCII form)")
    p.add_argument(
        "--robot", default="m710ic50", help="robot name or .toml path (default: %(default)s)"
    )
    _add_scene_arguments(p, "the whole motion")
    p.add_argument("--html", metavar="FILE", help="write an offline playback page of the program")
    _add_frame_arguments(p, controller=False)
    _add_limit_arguments(p)


def _urdf_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("table", type=Path, help="D-H table (.toml)")
    p.add_argument("-o", "--output", type=Path, help="output file (default: standard output)")
    p.add_argument(
        "--link-radius",
        type=_link_radius,
        default=None,
        help="radius of the visual link cylinders [m] (default: from the robot's size)",
    )


_COMMANDS: dict[str, tuple[str, Callable[[argparse.ArgumentParser], None] | None, str, str]] = {
    "fk": ("forward kinematics: the tip pose for joint angles", _fk_arguments, "_kinematics",
           "_cmd_fk"),
    "ik": ("inverse kinematics: every joint solution of a TCP pose", _ik_arguments,
           "_kinematics", "_cmd_ik"),
    "demo": ("the whole job on the embedded M-710iC/50", _demo_arguments, "_models", "_cmd_demo"),
    "workspace": ("Monte Carlo workspace, reach statistics, reachability", _workspace_arguments,
                  "_workspace", "_cmd_workspace"),
    "plan": ("joint trajectories through waypoints: metrics, plots, CSV", _plan_arguments,
             "_plan", "_cmd_plan"),
    "move": ("a tip move along straight lines at a speed (FANUC L ... mm/sec, CNT blend)",
             _move_arguments, "_move", "_cmd_move"),
    "check-ls": ("check a FANUC TP program (.ls) before it runs; play it in the browser",
                 _check_ls_arguments, "_check_ls", "_cmd_check_ls"),
    "urdf": ("write the URDF of a D-H table file", _urdf_arguments, "_models", "_cmd_urdf"),
    "robots": ("list the robots known by name", None, "_models", "_cmd_robots"),
}  # fmt: skip
"""Every command: its one-line help, what adds its arguments, and its module and function."""


def command_of(argv: Sequence[str]) -> str | None:
    """The command ``argv`` runs, if it names one (the first word that is not an option: the
    command itself has only ``--help`` and ``--version``), else None."""
    word = next((a for a in argv if not a.startswith("-")), None)
    return word if word in _COMMANDS else None


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The argument parser of the ``dhkin`` command.

    With ``command`` (one of its commands), only that command's arguments are added (every
    command is still known by name): what a command's run needs, at a tenth of the cost of the
    whole parser, which ``dhkin --help`` and the docs read.
    """
    import dhkin

    epilog = None
    if command is None:  # the exit statuses, in the command's own --help only
        import textwrap

        epilog = "exit status:\n" + "\n".join(
            textwrap.fill(text, 79, initial_indent=f"  {code:<4d} ", subsequent_indent=" " * 7)
            for code, text in EXIT_CODES.items()
        )
    parser = _Parser(
        prog="dhkin",
        description="D-H tables, URDF and kinematics of serial robots.",
        epilog=epilog,
        formatter_class=_RawFormatter,
    )
    parser.add_argument("--version", action="version", version=f"dhkin {dhkin.__version__}")
    sub = parser.add_subparsers(
        dest="command", required=True, metavar="COMMAND", parser_class=_Parser
    )
    for name, (help_, add_arguments, module, function) in _COMMANDS.items():
        p = sub.add_parser(name, help=help_)
        if add_arguments is not None and command in (None, name):
            add_arguments(p)
        p.set_defaults(func=_command(module, function))
    return parser
