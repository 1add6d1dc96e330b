"""``dhkin move``: a tip move along straight lines at a speed, with blended corners."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from dhkin.cli._args import _angles, _fanuc_or_none, _framed_robot
from dhkin.cli._files import _output_folder, _write_ros
from dhkin.cli._limits import _joint_limits, _limit_words, _missing_limits
from dhkin.cli._ls import _check_ls, _write_ls
from dhkin.cli._text import _degrees_text, _pose_text, _tool_line, _xyzwpr_line
from dhkin.errors import InvalidInputError

if TYPE_CHECKING:
    import argparse


def _cmd_move(args: argparse.Namespace) -> int:
    import numpy as np

    from dhkin.registry import load
    from dhkin.traj.cartesian_speed import cartesian_move
    from dhkin.traj.limits import check

    robot, framed = _framed_robot(args, load(args.robot))
    fanuc = _fanuc_or_none(robot, required=args.controller)
    limits, words = _joint_limits(args, robot)
    missing = _missing_limits(robot, limits, ("velocity", "acceleration"), "move")
    if missing is not None:
        raise missing
    if args.start is not None:
        q0 = _angles(args.start, args.rad, "--start")
        if q0.shape != (robot.n,):
            raise InvalidInputError("--start", args.start, f"{robot.n} joint angles")
        if args.controller:  # the controller's joint angles (J3 from the horizontal)
            q0 = fanuc.from_controller(robot, q0)
    else:
        q0 = robot.configuration(args.start_config)
    _check_ls(args.ls, robot)
    if args.ls is not None:  # the speeds a program's L lines hold: refused before any work
        from dhkin.fanuc._ls_write import MAX_TCP_SPEED, MIN_TCP_SPEED

        if not 1000.0 * MIN_TCP_SPEED <= args.speed <= 1000.0 * MAX_TCP_SPEED:
            raise InvalidInputError("--speed", args.speed, "with --ls, a TCP speed from "
                                    f"{1000.0 * MIN_TCP_SPEED:g} to {1000.0 * MAX_TCP_SPEED:g} "
                                    "mm/s")  # fmt: skip
    for k in range(1, len(args.to)):  # a repeated point is a line of no length, no corner
        if args.to[k] == args.to[k - 1]:
            raise InvalidInputError("--to", args.to, "points each other than the one before",
                                    f"point {k + 1} repeats point {k}")  # fmt: skip
    T0 = robot.fk(q0)
    poses = np.repeat(T0[None], len(args.to), axis=0)
    poses[:, :3, 3] = np.array(args.to, dtype=float) / 1000.0  # the start's orientation kept
    angular = args.angular_speed if args.rad else math.radians(args.angular_speed)
    move = cartesian_move(robot, q0, poses, args.speed / 1000.0, angular, args.blend / 1000.0,
                          limits=limits)  # fmt: skip
    out = _output_folder(args.out)
    written = [move.trajectory.to_csv(out / "move.csv", rate=args.rate, unit="deg", robot=robot),
               move.trajectory.to_json(out / "move.json")]  # fmt: skip
    assert move.tcp_speed is not None and move.speed_ratio is not None
    ok = check(move.trajectory, limits)
    cruise = move.speed_ratio >= 0.99
    q_end = move.trajectory.evaluate(move.trajectory.duration)
    T_end = robot.fk(q_end)
    where = "the controller's world frame" if args.controller else (
        "the world frame" if framed else "the base frame")  # fmt: skip
    tip = "TCP" if framed else robot.tip_frame
    print(f"{robot.title} ({robot.name}): {tip} move, --to points in {where} [mm]"
          + ("" if fanuc is None or args.controller else
             " (--controller: in the controller's world frame)"))  # fmt: skip
    if framed:
        print(_tool_line(robot))
    ctrl = fanuc.in_controller_world(robot) if fanuc is not None else None
    for label, q, T in (("start", q0, T0), ("end", q_end, T_end)):
        print(f"{label:6s} {tip} in {where}: {_pose_text(T)}")
        print(f"       q [deg]: {_degrees_text(q)}")
        if ctrl is not None:
            print(f"       controller: {_xyzwpr_line(ctrl.fk(q))}   configuration "
                  f"{fanuc.config_string(robot, q)}")  # fmt: skip
            print(f"       controller J1..J6 [deg]: {_degrees_text(fanuc.to_controller(robot, q))}")
    miss = np.linalg.norm(T_end[:3, 3] - poses[-1, :3, 3]) * 1000.0
    print(f"       the end is {miss:.3f} mm from the last --to point")
    print(f"tip move through {len(poses)} point(s) at {args.speed:g} mm/s, blend {args.blend:g} mm "
          f"(branch {move.branch}): {move.trajectory.duration:.3f} s")  # fmt: skip
    if cruise.any():
        print(f"  at the commanded speed over {100 * cruise.mean():.0f} % of the samples "
              f"({1000 * move.tcp_speed[cruise].min():.1f} to "
              f"{1000 * move.tcp_speed[cruise].max():.1f} mm/s)")  # fmt: skip
    print(f"  peak tip speed {1000 * move.tcp_speed.max():.1f} mm/s; path deviation "
          f"{1e6 * move.max_deviation:.3f} um; joint limits: "
          f"{'within' if ok.ok else 'EXCEEDED: ' + str(ok)}")  # fmt: skip
    print(f"  limits: {_limit_words(words)}")
    for sd in move.slowdowns:
        print(f"  slower: {sd}")
    if args.ls is not None:  # the corners' joint vectors, each nearest the one before
        corners = [q0]
        for T in poses:
            corners.append(robot.ik(T, q_seed=corners[-1]))
        _write_ls(args.ls, robot, np.array(corners), motion="linear", speed=args.speed / 1000.0,
                  blend=args.blend / 1000.0)  # fmt: skip
    print(f"wrote {len(written)} files to {out}/ (joint angles of the robot's model"
          + (", then the controller's J1..J6 and TCP pose in move.csv)" if fanuc is not None
             else ")"))  # fmt: skip
    if args.ros is not None:
        print(_write_ros(move.trajectory, args.ros, args.rate, robot.joint_names))
    return 0
