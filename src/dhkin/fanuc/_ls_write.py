"""Writing a TP program (``.ls``): a joint plan or a Cartesian move in the controller's terms.

The layout is the one the controller writes when it saves a program as ASCII: ``/PROG``,
``/ATTR``, ``/MN`` (numbered lines ``   1:``, each ending in ``;``), ``/POS`` and ``/END``;
positions with three decimals. How each part of a dhkin plan becomes a line is documented in
docs/guide/fanuc.md (speeds, ``CNT``, frames) and in :func:`write_ls`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from dhkin._atomic import atomic_write_text
from dhkin._validate import FloatArray, as_float_array, real_number, transform, whole_number
from dhkin.errors import InvalidInputError
from dhkin.fanuc._convention import (
    config_string,
    from_controller,
    in_controller_world,
    pose_to_xyzwpr,
    solve_config,
    to_controller,
    xyzwpr_to_pose,
)
from dhkin.fanuc._ls_model import TPProgram, check_program_name
from dhkin.fanuc._ls_read import parse_ls
from dhkin.robot import Robot

DECIMALS = 3
"""Decimals of the positions, as the controller writes them (0.001 mm, 0.001 deg)."""
TIME_STEP = 0.01
"""[s] The resolution of a segment's time (``2.35sec``)."""
MOTIONS = ("joint", "linear")
MIN_TCP_SPEED = 0.0005
"""[m/s] The slowest TCP speed written (``L`` lines hold whole mm/s: 0.5 mm/s is written 1)."""
MAX_TCP_SPEED = 10.0
"""[m/s] The fastest TCP speed written: beyond any arm's, a whole number of mm/s (``L`` lines)."""
_SPEED_RANGE = f"a TCP speed from {MIN_TCP_SPEED} to {MAX_TCP_SPEED:g} m/s"


@dataclass(frozen=True)
class LsWritten:
    """What :func:`write_ls` wrote and what its rounding costs.

    Attributes:
        path: the file written.
        program: the program as written (its positions rounded), as :func:`read_ls` reads it.
        joint_error: [rad] the largest difference, over every position and joint, between the
            D-H joint vector given and the one the written position stands for.
        tcp_error: [m] the largest distance between the TCP of a given joint vector and that of
            the written position, by forward kinematics.
        time_error: [s] the largest difference between a segment's duration and its written
            ``sec`` (0 for a linear move).
        cnt: the ``CNT`` value of each via, in order (empty when every corner is ``FINE``).
        speed_error: [m/s] the written ``mm/sec`` (whole mm/s) less the TCP speed given (a
            linear move; 0 for a joint plan): 0.6 mm/s is written 1, +0.4 mm/s.
    """

    path: Path
    program: TPProgram
    joint_error: float
    tcp_error: float
    time_error: float
    cnt: tuple[int, ...]
    speed_error: float = 0.0


def _name_of(path: Path, spec: Any) -> str:
    if path.suffix.lower() != ".ls":
        raise InvalidInputError("path", spec, "a file name ending in .ls", f"it ends in "
                                f"{path.suffix or 'no extension'!r}")  # fmt: skip
    return check_program_name(path.stem.upper(), "path", spec)


def _number(x: float, width: int = 9) -> str:
    """``x`` with :data:`DECIMALS` decimals, right-aligned; ``-0.000`` written ``0.000``."""
    r = round(float(x), DECIMALS)
    return f"{0.0 if r == 0 else r:{width}.{DECIMALS}f}"


def _ascii(text: str, argument: str, most: int) -> str:
    if not (text.isascii() and text.isprintable() and '"' not in text and len(text) <= most):
        raise InvalidInputError(argument, text, f"printable ASCII without '\"', at most {most} "
                                "characters (the controller's limit)")  # fmt: skip
    return text


def _frame_words(T: FloatArray) -> str:
    v = pose_to_xyzwpr(T)
    return " ".join(f"{k} {_number(x, 0)}" for k, x in zip("XYZWPR", v))


def _attributes(name: str, comment: str, lines: int) -> list[str]:
    stamp = time.strftime("DATE %y-%m-%d  TIME %H:%M:%S")
    return [
        "/ATTR",
        "OWNER\t\t= MNEDITOR;",
        f'COMMENT\t\t= "{comment}";',
        f"CREATE\t\t= {stamp};",
        f"MODIFIED\t= {stamp};",
        f"FILE_NAME\t= {name};",
        "VERSION\t\t= 0;",
        f"LINE_COUNT\t= {lines};",
        "PROTECT\t\t= READ_WRITE;",
        "TCD:  STACK_SIZE\t= 0,",
        "      TASK_PRIORITY\t= 50,",
        "      TIME_SLICE\t= 0,",
        "      BUSY_LAMP_OFF\t= 0,",
        "      ABORT_REQUEST\t= 0,",
        "      PAUSE_REQUEST\t= 0;",
        "DEFAULT_GROUP\t= 1,*,*,*,*;",
        "CONTROL_CODE\t= 00000000 00000000;",
    ]


def _joint_block(k: int, uf: int, ut: int, deg: FloatArray) -> list[str]:
    fields = [f"J{j + 1}={_number(a)} deg" for j, a in enumerate(deg)]
    rows = [",\t".join(fields[i : i + 3]) for i in range(0, len(fields), 3)]
    return [f"P[{k}]{{", "   GP1:", f"\tUF : {uf}, UT : {ut},",
            *(f"\t{r}{',' if i < len(rows) - 1 else ''}" for i, r in enumerate(rows)),
            "};"]  # fmt: skip


def _cartesian_block(k: int, uf: int, ut: int, config: str, v: FloatArray) -> list[str]:
    xyz = ",\t".join(f"{c} ={_number(x, 10)}  mm" for c, x in zip("XYZ", v[:3]))
    wpr = ",\t".join(f"{c} ={_number(x, 10)} deg" for c, x in zip("WPR", v[3:]))
    return [f"P[{k}]{{", "   GP1:", f"\tUF : {uf}, UT : {ut},\t\tCONFIG : '{config}',",
            f"\t{xyz},", f"\t{wpr}", "};"]  # fmt: skip


def _corner_cnt(points: FloatArray, blend: float) -> list[int]:
    """Per inner corner of the polyline ``points`` [m]: ``CNT`` for a blend radius [m]: the
    share of the room a blend has there (half the shorter adjacent segment, where dhkin's blend
    radius is capped) that the radius takes, 0 for none (``FINE``)."""
    lengths = np.linalg.norm(np.diff(points, axis=0), axis=1)
    out = []
    for i in range(1, len(points) - 1):
        room = 0.5 * min(lengths[i - 1], lengths[i])
        if blend <= 0 or room <= 0:
            out.append(0)
        else:
            out.append(max(1, min(100, round(100 * min(blend, room) / room))))
    return out


def write_ls(
    path: str | Path,
    robot: Robot,
    q: Any,
    *,
    motion: str = "joint",
    durations: Any = None,
    speed: float | None = None,
    blend: float = 0.0,
    cnt: int = 100,
    utool: int = 1,
    uframe: int = 0,
    T_world_uframe: Any = None,
    approach: float = 10.0,
    comment: str = "dhkin",
) -> LsWritten:
    """Write a TP program (``.ls``) that moves ``robot`` through the joint vectors ``q``.

    ``P[1]`` is the start, reached by ``J P[1] <approach>% FINE`` (the approach is no part of
    the plan: mind it). Then, for ``motion="joint"``, ``J P[i] <t>sec CNT<cnt>`` through the
    vias and ``FINE`` at the goal, ``t`` each segment's duration (rounded up to
    :data:`TIME_STEP`): the controller then gives each segment the plan's time, its own
    planner the profile. For
    ``motion="linear"``, ``L P[i] <v>mm/sec CNT<n>`` (``v`` the speed in whole mm/s) with ``n``
    from the blend radius (:func:`_corner_cnt`: 100 where dhkin's blend takes all the room a
    corner has, half the shorter adjacent segment; ``FINE`` without a blend) and ``FINE`` at
    the goal.

    Joint positions are the controller's angles (:func:`to_controller`, J2/J3 interaction) for
    a joint plan; a linear move's are the TCP poses (``robot``'s tool, which ``UT`` stands for)
    as X Y Z W P R in the user frame ``uframe`` (0: the controller's world frame,
    :func:`in_controller_world`) with each joint vector's ``CONFIG``. The tool and user frames
    are written out in remarks (``! UTOOL 1: X … R …``), to be entered on the controller as
    they are. Values are rounded to :data:`DECIMALS` decimals; what that costs is measured by
    converting the written values back (FK, and IK for the configuration) and returned.

    Args:
        path: the ``.ls`` file; its name (upper-cased) is the program's name, which must be a
            FANUC program name (a letter, then letters, digits or ``_``, 36 at most).
        robot: a robot with FANUC conventions, with the tool the program's ``UT`` stands for.
        q: ``(k, n)`` D-H joint vectors [rad], k ≥ 2: the start, the vias, the goal.
        motion: ``"joint"`` (J lines, needs ``durations``) or ``"linear"`` (L lines, needs
            ``speed``).
        durations: ``(k - 1,)`` segment durations [s] (``"joint"``), each ≥ :data:`TIME_STEP`.
        speed: the TCP speed [m/s] (``"linear"``), 0.5 mm/s to :data:`MAX_TCP_SPEED`.
        blend: the corner blend radius [m] (``"linear"``), ≥ 0.
        cnt: the ``CNT`` of a joint plan's vias, 0…100.
        utool: the ``UT`` (tool frame number) written, 1…10.
        uframe: the ``UF`` (user frame number), 0…9; not 0 needs ``T_world_uframe``.
        T_world_uframe: [m] that user frame in the controller's world frame (4×4).
        approach: [%] the joint speed of the move to ``P[1]``, 1…100.
        comment: the program's comment (``/ATTR COMMENT``), at most 16 characters.

    Returns:
        :class:`LsWritten`: the path, the program, the rounding's joint and TCP errors.

    Raises:
        InvalidInputError: a bad argument (named), or a path that is no ``.ls`` file with a
            valid program name; :class:`~dhkin.errors.FileWriteError` when the system refuses
            the write (the file is written atomically: whole or not at all).
        UnsupportedRobotError: the robot has no FANUC conventions.
    """
    path = Path(path)
    name = _name_of(path, str(path))
    comment = _ascii(comment, "comment", 16)
    if motion not in MOTIONS:
        raise InvalidInputError("motion", motion, f"one of {MOTIONS}")
    Q = as_float_array(q, "q", "(k, n) joint vectors [rad]")
    if Q.ndim != 2 or Q.shape[1] != robot.n or len(Q) < 2 or not np.isfinite(Q).all():
        raise InvalidInputError("q", q, f"(k, {robot.n}) finite joint vectors [rad], k >= 2")
    utool = whole_number(utool, "utool", "a whole number 1…10", 1, 10)
    uframe = whole_number(uframe, "uframe", "a whole number 0…9", 0, 9)
    cnt = whole_number(cnt, "cnt", "a whole number 0…100", 0, 100)
    approach = real_number(approach, "approach", "a joint speed 1…100 [%]", 1.0, maximum=100.0)
    T_uf = np.eye(4)
    if uframe != 0:
        if T_world_uframe is None:
            raise InvalidInputError("T_world_uframe", None, f"the user frame UF {uframe} (4×4 [m])")
        T_uf = transform(T_world_uframe, "T_world_uframe")
    qc = to_controller(robot, Q)
    cell = in_controller_world(robot)
    tcp = cell.fk(Q)  # T_world_tcp in the controller's world frame
    mn = [f"! {name} by dhkin", f"! UTOOL {utool}: {_frame_words(robot.T_flange_tcp)}",
          f"! UFRAME {uframe}: {_frame_words(T_uf)}" if uframe else "! UFRAME 0: world frame",
          f"UFRAME_NUM={uframe}", f"UTOOL_NUM={utool}",
          f"J P[1] {approach:g}% FINE"]  # fmt: skip
    pos: list[str] = []
    vias: list[int] = []
    time_error = speed_error = 0.0
    if motion == "joint":
        d = as_float_array(durations, "durations", f"{len(Q) - 1} segment durations [s]")
        if d.shape != (len(Q) - 1,) or not (np.isfinite(d).all() and (d >= TIME_STEP).all()):
            raise InvalidInputError("durations", durations, f"{len(Q) - 1} segment durations "
                                    f">= {TIME_STEP:g} s")  # fmt: skip
        # up to the step: a segment written shorter than planned could exceed the plan's limits
        written = np.ceil(d / TIME_STEP - 1e-9) * TIME_STEP
        time_error = float(np.abs(written - d).max())
        vias = [cnt] * (len(Q) - 2)
        for i in range(1, len(Q)):
            end = "FINE" if i == len(Q) - 1 else f"CNT{cnt}"
            mn.append(f"J P[{i + 1}] {written[i - 1]:.2f}sec {end}")
        deg = np.round(np.degrees(qc), DECIMALS)
        for i in range(len(Q)):
            pos += _joint_block(i + 1, uframe, utool, deg[i])
        Q_back = from_controller(robot, np.radians(deg))
    else:
        speed = real_number(speed, "speed", _SPEED_RANGE, MIN_TCP_SPEED, maximum=MAX_TCP_SPEED)
        blend = real_number(blend, "blend", "a blend radius >= 0 [m]", minimum=0.0)
        mm_s = max(1, round(speed * 1000.0))
        speed_error = mm_s / 1000.0 - speed
        vias = _corner_cnt(tcp[:, :3, 3], blend)
        for i in range(1, len(Q)):
            end = "FINE" if i == len(Q) - 1 or vias[i - 1] == 0 else f"CNT{vias[i - 1]}"
            mn.append(f"L P[{i + 1}] {mm_s}mm/sec {end}")
        v = np.round(pose_to_xyzwpr(np.linalg.inv(T_uf) @ tcp), DECIMALS)
        configs = [config_string(robot, qi) for qi in Q]
        for i in range(len(Q)):
            pos += _cartesian_block(i + 1, uframe, utool, configs[i], v[i])
        T_back = T_uf @ xyzwpr_to_pose(v)
        Q_back = np.array([solve_config(cell, T, c, qi) for T, c, qi in zip(T_back, configs, Q)])
        if all(c == 0 for c in vias):
            vias = []
    joint_error = float(np.abs(Q_back - Q).max())
    tcp_error = float(np.linalg.norm(cell.fk(Q_back)[:, :3, 3] - tcp[:, :3, 3], axis=1).max())
    lines = [f"{i + 1:4d}:{'' if m[:2] in ('J ', 'L ') else '  '}{m} ;" for i, m in enumerate(mn)]
    text = "\n".join([f"/PROG  {name}", *_attributes(name, comment, len(lines)), "/MN", *lines,
                      "/POS", *pos, "/END", ""])  # fmt: skip
    atomic_write_text(path, text)
    program = parse_ls(text, str(path))
    return LsWritten(path, program, joint_error, tcp_error, time_error, tuple(vias), speed_error)
