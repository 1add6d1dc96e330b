"""The input files and output folder of a command: checked before it starts, read with a size
limit, refused in one line naming the argument."""

from __future__ import annotations

import errno
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

from dhkin.errors import InvalidInputError

if TYPE_CHECKING:
    import argparse

    import numpy as np

MAX_INPUT_BYTES = 64 << 20  # the largest input file (waypoints, tables) read [bytes]


def _read_text(spec: str, argument: str, expected: str) -> str:
    """The UTF-8 text of the regular file ``spec``, at most :data:`MAX_INPUT_BYTES` read (the
    library's reader, :func:`dhkin._validate.read_text`: opened without blocking, the node opened
    checked, so a FIFO never hangs the command).

    A path that names no regular file (missing, a link to nothing, a folder, a device, pipe or
    socket), a file too large or not UTF-8 is bad input (:class:`InvalidInputError`, status 2);
    a file the system refuses to read (no permission, an I/O error) is an :class:`OSError`
    naming ``argument`` and the file (status 3).
    """
    from dhkin._validate import UnreadableFile, read_text  # numpy: not for --help

    path = Path(spec)
    try:
        return read_text(path, MAX_INPUT_BYTES)
    except UnreadableFile as exc:
        if exc.error is not None:
            at = path if exc.kind == "open" else None  # a path that names nothing readable
            raise _unreadable(exc.error, argument, spec, expected, at) from exc.error
        if exc.kind == "special":
            detail = _not_a_file(path)
        elif exc.kind == "size" and exc.size is not None:
            detail = f"{exc.size} bytes, larger than {MAX_INPUT_BYTES}"
        elif exc.kind == "size":
            detail = f"larger than {MAX_INPUT_BYTES} bytes"
        else:
            detail = "not UTF-8 text"
        raise InvalidInputError(argument, spec, expected, detail) from None


def _not_a_file(path: Path) -> str:
    """What ``path``, which is not a regular file, is instead (for a message)."""
    try:
        if path.is_symlink() and not path.exists():
            return f"a link to {os.readlink(path)}, which does not exist"
        if path.is_dir():
            return "it is a folder"
        if path.exists():
            return "a device, pipe or socket, not a regular file"
    except OSError as exc:
        return exc.strerror or type(exc).__name__
    return "no such file"


_BAD_PATH_ERRNOS = (errno.ENOENT, errno.ENOTDIR, errno.ENAMETOOLONG, errno.ELOOP, errno.EISDIR)
"""The errors of a path that names nothing readable (bad input, status 2); any other error of
reading an input (no permission, an I/O error) is the system's refusal (status 3)."""


def _unreadable(exc: OSError, argument: str, spec: str, expected: str,
                path: Path | None = None) -> Exception:  # fmt: skip
    """The error to raise for ``exc``, met while opening (``path`` given: what the path is then
    says why) or reading the input ``spec`` of ``argument``."""
    if path is not None and exc.errno in _BAD_PATH_ERRNOS:
        return InvalidInputError(argument, spec, expected, _not_a_file(path))
    if exc.errno in _BAD_PATH_ERRNOS or exc.errno is None:
        return InvalidInputError(argument, spec, expected, exc.strerror or type(exc).__name__)
    return type(exc)(exc.errno, f"{exc.strerror or 'unreadable'} (reading {argument})", spec)


def _input_file(spec: str, argument: str) -> None:
    """Refuse an input path that names something, but not a readable UTF-8 regular file of at
    most :data:`MAX_INPUT_BYTES` (as :func:`_read_text`: status 2, or 3 for a read the system
    refuses); a missing one is left to the command, which says what it needs."""
    path = Path(spec)
    try:
        if not path.exists() and not path.is_symlink():
            return
    except OSError as exc:  # a name too long, no permission to look in a folder, ...
        raise _unreadable(exc, argument, spec, "a readable file") from exc
    _read_text(spec, argument, "a readable UTF-8 text file")


def _check_paths(args: argparse.Namespace) -> None:
    """The input files, output folder and sizes of any command, checked before it starts."""
    robot = getattr(args, "robot", None)
    if robot is not None and (os.sep in robot or robot.endswith((".toml", ".urdf"))):
        _input_file(robot, "--robot")  # refuses a path it cannot even look up
        if not Path(robot).exists():
            expected = "a robot name (dhkin robots) or the path of a .toml or .urdf file"
            raise InvalidInputError("--robot", robot, expected, "file not found")
    if getattr(args, "table", None) is not None:
        _input_file(str(args.table), "table")
    if getattr(args, "scene", None) is not None:
        _input_file(args.scene, "--scene")
        if not Path(args.scene).exists():
            raise InvalidInputError("--scene", args.scene, "a scene file (.toml)", "no such file")
    waypoints = getattr(args, "waypoints", None)
    if waypoints is not None and waypoints != "table5":
        _input_file(waypoints, "--waypoints")
    for option in ("ros", "ls", "html"):  # output files: a name in a folder that is there
        spec = getattr(args, option, None)
        if spec is not None and (Path(spec).is_dir() or not Path(spec).parent.is_dir()):
            why = "a folder" if Path(spec).is_dir() else f"no folder {Path(spec).parent}"
            raise InvalidInputError(f"--{option}", spec, "a file in an existing folder", why)
    program = getattr(args, "program", None)
    if program is not None:
        _input_file(program, "program")
        if not Path(program).exists():
            raise InvalidInputError("program", program, "a TP program (.ls)", "no such file")
    out = getattr(args, "out", None)
    if out is not None:
        expected = "a folder (or a path where one can be made)"
        for folder in (Path(out), *Path(out).parents):
            if folder.exists() and not folder.is_dir():
                raise InvalidInputError("--out", out, expected, f"{folder} is not a folder")


def _output_folder(spec: str) -> Path:
    """The output folder ``spec`` (checked by :func:`_check_paths`), made if missing."""
    out = Path(spec)
    out.mkdir(parents=True, exist_ok=True)
    return out


def _read_scene(spec: str | None) -> Any:
    """The scene of ``--scene`` (``None`` without it), read before any robot or plan: the
    collision layer is imported only then."""
    if spec is None:
        return None
    from dhkin.collision import Scene

    return Scene.from_toml(spec)


def _read_waypoints(spec: str) -> np.ndarray:
    """Waypoints [deg] from ``table5`` or a CSV file.

    One row per point, numbers separated by ``,`` or ``;``; ``#`` starts a comment; blank lines
    are skipped; a UTF-8 byte-order mark is ignored. A header (a row with no number in it) is
    allowed only as the first row. Every other row must hold finite numbers, all rows the same
    count: the file is planned completely or refused, naming the row and column.
    """
    import numpy as np

    from dhkin.paper import TABLE5_DEG

    if spec == "table5":
        return TABLE5_DEG.copy()
    text = _read_text(spec, "--waypoints", "'table5' or a readable CSV file of joint angles [deg]")
    rows: list[list[float]] = []
    first = True
    for number, line in enumerate(text.splitlines(), start=1):
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        cells = [c.strip() for c in line.replace(";", ",").split(",")]
        values = [_number(c) for c in cells]
        if first and all(v is None for v in values):
            first = False
            continue  # the header
        first = False
        for column, (cell, value) in enumerate(zip(cells, values), start=1):
            if value is None or not np.isfinite(value):
                raise InvalidInputError(
                    f"--waypoints {spec} line {number}, column {column}",
                    cell,
                    "a finite number [deg] (a header only as the first row)",
                )
        if rows and len(values) != len(rows[0]):
            raise InvalidInputError(
                f"--waypoints {spec} line {number}",
                line,
                f"{len(rows[0])} angles [deg], like the rows above",
            )
        rows.append([float(v) for v in values if v is not None])
    if not rows:
        raise InvalidInputError("--waypoints", spec, "at least one row of angles [deg]")
    return np.array(rows)


def _number(cell: str) -> float | None:
    """``cell`` as a float (``1.5e1``, ``-3``, ``nan``), or ``None`` if it is not a number."""
    if not cell or "_" in cell:
        return None
    try:
        return float(cell)
    except ValueError:
        return None


def _write_ros(traj: Any, spec: str, rate: float, joint_names: tuple[str, ...]) -> str:
    """Write ``traj`` as the ROS 2 ``JointTrajectory`` YAML of ``--ros`` ``spec`` (points at
    ``rate`` [Hz] and at its breakpoints, joints named ``joint_names``); the line to print."""
    from dhkin._atomic import atomic_write_text
    from dhkin.traj import _ros

    msg = traj.to_ros(rate, joint_names)
    path = atomic_write_text(Path(spec), _ros.to_yaml(msg))
    return (
        f"wrote the ROS 2 JointTrajectory ({len(msg['points'])} points: {rate:g} Hz and "
        f"the {len(traj.breakpoints)} breakpoints, {traj.duration:.6g} s) to {path}"
    )
