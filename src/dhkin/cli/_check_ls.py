"""``dhkin check-ls``: a FANUC TP program checked before it runs, and played in the browser."""

from __future__ import annotations

from typing import TYPE_CHECKING

from dhkin.cli._args import _fanuc_or_none, _framed_robot
from dhkin.cli._limits import _joint_limits, _limit_words
from dhkin.cli._status import EXIT_CHECK_FAILED, EXIT_OK

if TYPE_CHECKING:
    import argparse


def _cmd_check_ls(args: argparse.Namespace) -> int:
    import math

    from dhkin.cli._files import _read_scene
    from dhkin.fanuc import read_ls
    from dhkin.fanuc._ls_check import fails
    from dhkin.registry import load

    program = read_ls(args.program)
    scene = _read_scene(args.scene)
    robot, _ = _framed_robot(args, load(args.robot))
    fanuc = _fanuc_or_none(robot, required=True)
    limits, words = _joint_limits(args, robot)
    report = program.check(robot, limits=limits, scene=scene,
                           resolution=args.resolution * 1e-3)  # fmt: skip
    tools = sorted({p.utool for p in program.positions.values()})
    print(f"{program.name} ({args.program}) on {robot.title} ({robot.name}): "
          f"{len(program.positions)} positions, {len(program.motions)} motion lines, "
          f"{len(program.unmodelled)} other instructions (not modelled)")  # fmt: skip
    print(f"  UT {', '.join(map(str, tools)) or '-'} checked as the tool "
          f"X Y Z W P R = {_xyzwpr(fanuc, robot.T_flange_tcp)} (--tool / --utool)")  # fmt: skip
    print(f"  limits: {_limit_words(words)}")
    print("positions:")
    for p in report.positions:
        ctrl = "" if p.q is None or not p.ok else (
            f"  controller J1..J6 [deg]: {_deg(fanuc.to_controller(robot, p.q))}")  # fmt: skip
        print(f"  {p}{ctrl}")
    print("motions:")
    for m in report.motions:
        print(f"  {m}" + (f"  ({m.duration:.3f} s)" if m.ok and m.duration > 0 else ""))
        for sd in m.slowdowns:
            if not fails(sd):
                print(f"      slower (not a failure: {sd.cause} through the motion): {sd}")
    if report.trajectory is not None:
        print(f"the whole program: {report.trajectory.duration:.3f} s, joint limits "
              f"{'within' if report.limits.ok else 'EXCEEDED: ' + str(report.limits)}")  # fmt: skip
    if scene is not None:
        print(
            f"collisions (at most {args.resolution:g} mm of motion between checks): "
            f"{report.collision if report.collision is not None else 'no motion to check'}"
        )
    for item in program.unmodelled:
        print(f"  not modelled, line {item.line}: {item.text}")
    if args.html is not None:
        from dhkin.viewer import export_html

        traj = report.trajectory
        # 30 frames/s, fewer for a long program (the page holds every frame: at most 20 000)
        fps = 30.0 if traj is None else max(1.0, min(30.0, math.floor(20000.0 / traj.duration)))
        path = export_html(robot, traj, args.html, fps=fps, scene=scene)
        print(f"wrote the playback to {path}")
    problems = report.problems
    if problems:
        print(f"\n{len(problems)} problem(s): the program does not hold as written")
        for problem in problems:
            print(f"  {problem}")
        return EXIT_CHECK_FAILED
    print("\nevery position, motion and limit holds" + (", no contact" if scene else ""))
    return EXIT_OK


def _deg(q_ctrl: object) -> str:
    import numpy as np

    from dhkin.cli._text import _tidy

    return "  ".join(f"{v:.3f}" for v in _tidy(np.degrees(np.asarray(q_ctrl, dtype=float))))


def _xyzwpr(fanuc: object, T: object) -> str:
    from dhkin.cli._text import _tidy

    return " ".join(f"{v:.3f}" for v in _tidy(fanuc.pose_to_xyzwpr(T)))  # type: ignore[attr-defined]
