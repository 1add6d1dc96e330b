"""``--ls FILE`` of ``dhkin plan`` and ``dhkin move``: the plan as a FANUC TP program."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from dhkin.errors import InvalidInputError


def _check_ls(spec: str | None, robot: Any) -> None:
    """Refuse ``--ls`` before planning: a robot without FANUC conventions, or a file name that
    is no ``.ls`` file with a FANUC program name."""
    if spec is None:
        return
    from dhkin import fanuc
    from dhkin.fanuc._ls_model import check_program_name

    fanuc.world_frame(robot)  # UnsupportedRobotError, naming what the robot file needs
    path = Path(spec)
    if path.suffix.lower() != ".ls":
        raise InvalidInputError("--ls", spec, "a file name ending in .ls")
    check_program_name(path.stem.upper(), "--ls", spec)


def _write_ls(spec: str, robot: Any, q: Any, **options: Any) -> None:
    """Write the program and say what its three decimals cost (deg, mm)."""
    from dhkin.fanuc import write_ls

    out = write_ls(spec, robot, q, **options)
    cnt = f", CNT {', '.join(str(c) for c in out.cnt)} at the vias" if out.cnt else ""
    timing = (
        f", times within {out.time_error:.3g} s" if options.get("durations") is not None else ""
    )
    if abs(out.speed_error) > 1e-9:  # whole mm/s: 0.6 mm/s is written 1
        given = 1000.0 * options["speed"]
        timing += f", speed {given + 1000.0 * out.speed_error:.0f} mm/s for the {given:g} planned"
    print(f"wrote TP program {out.program.name} to {out.path} ({len(out.program.positions)} "
          f"positions{cnt}); rounded to 0.001: joints within {math.degrees(out.joint_error):.2g} "
          f"deg, TCP within {1000 * out.tcp_error:.2g} mm{timing}")  # fmt: skip
