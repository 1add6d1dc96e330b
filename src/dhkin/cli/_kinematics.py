"""``dhkin fk`` and ``dhkin ik``: the pose of joint angles, the joint angles of a pose."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from dhkin.cli._args import _angles, _fanuc_or_none, _framed_robot, _robot_and_q
from dhkin.cli._text import _degrees_text, _tidy, _tool_line, _xyzwpr_line
from dhkin.errors import InvalidInputError

if TYPE_CHECKING:
    import argparse

    import numpy as np


def _cmd_fk(args: argparse.Namespace) -> int:
    import numpy as np

    from dhkin.geometry import rpy_from_rotation

    robot, q = _robot_and_q(args)
    robot, framed = _framed_robot(args, robot)
    fanuc = _fanuc_or_none(robot, required=args.controller)
    if args.controller and args.config is None:  # the angles given are the controller's
        q = fanuc.from_controller(robot, q)
    T = robot.fk(q, frame=args.frame)
    T = np.where(np.abs(T) < 5e-13, 0.0, T)  # no "-0.000000" in the printout
    frame = args.frame or robot.tip_frame
    if framed and args.frame is None:
        frame = "tcp"
    pose_name = f"T_world_{frame}" if framed else f"T_base_{frame}"
    config = fanuc.config_string(robot, q) if fanuc is not None else None
    q_ctrl = fanuc.to_controller(robot, q) if fanuc is not None else None
    rpy = np.array(rpy_from_rotation(T[:3, :3]))
    limits = robot.check_limits(q)
    report = robot.singularities(q) if args.frame is None else None
    if args.json:
        out = {
            "robot": robot.name,
            "frame": frame,
            "q_rad": q.tolist(),
            pose_name: T.tolist(),
            "position_m": T[:3, 3].tolist(),
            "rpy_rad": rpy.tolist(),
            "within_limits": limits.ok,
            "limit_violations": [
                {"joint": v.joint, "value_rad": v.value, "excess_rad": v.overshoot}
                for v in limits.violations
            ],
        }
        if report is not None:
            out["manipulability"] = report.manipulability
            out["singularities"] = list(report.kinds)
        if fanuc is not None and q_ctrl is not None:
            out["controller_q_rad"] = q_ctrl.tolist()
            out["configuration"] = config
            if args.controller:
                out["xyzwpr_mm_deg"] = fanuc.pose_to_xyzwpr(T).tolist()
        import json

        print(json.dumps(out, indent=2))
        return 0
    where = "the controller's world frame" if args.controller else (
        "the world frame" if framed else "the base frame")  # fmt: skip
    print(f"{robot.title} ({robot.name}): frame {frame!r} in {where}")
    if framed:
        print(_tool_line(robot))
    print("q [deg]: " + _degrees_text(q))
    if q_ctrl is not None:
        print("controller J1..J6 [deg]: " + _degrees_text(q_ctrl))
        print(f"configuration: {config}")
    if args.controller:
        print(_xyzwpr_line(T))
    print(f"{pose_name} (rotation, translation [m]):")
    for row in _tidy(T):
        print("  " + "  ".join(f"{v: .6f}" for v in row))
    x, y, z = _tidy(T[:3, 3] * 1000.0)
    print(f"position [mm]: x {x:.3f}  y {y:.3f}  z {z:.3f}")
    r, p, w = _tidy(np.degrees(rpy))
    print(
        f"orientation [deg], R = Rz(yaw)·Ry(pitch)·Rx(roll): roll {r:.4f}  pitch {p:.4f}"
        f"  yaw {w:.4f}"
    )
    print(f"joint limits: {limits}")
    if report is not None:
        kinds = ", ".join(report.kinds) or "none"
        print(f"manipulability: {report.manipulability:.6g}   singular: {kinds}")
    return 0


def _target_pose(args: argparse.Namespace, robot: Any) -> np.ndarray:
    import numpy as np

    from dhkin.geometry import rotation_from_rpy

    given = [x for x in ("xyz", "config", "from_q") if getattr(args, x) is not None]
    if len(given) != 1:
        raise InvalidInputError(
            "pose",
            given or None,
            "exactly one of --xyz (with --rpy or --matrix), --config, --from-q",
        )
    if args.config is not None:
        return robot.fk(robot.configuration(args.config))
    if args.from_q is not None:
        q = _angles(args.from_q, args.rad, "--from-q")
        if q.shape != (robot.n,):
            raise InvalidInputError("--from-q", args.from_q, f"{robot.n} joint angles")
        if args.controller:  # the controller's joint angles
            from dhkin.fanuc import from_controller

            q = from_controller(robot, q)
        return robot.fk(q)
    p = np.array(args.xyz, dtype=float) / (1.0 if args.m else 1000.0)
    if (args.rpy is None) == (args.matrix is None):
        raise InvalidInputError("orientation", None, "one of --rpy R P Y or --matrix (9 numbers)")
    if args.rpy is not None:
        roll, pitch, yaw = _angles(args.rpy, args.rad, "--rpy")
        R = rotation_from_rpy(roll, pitch, yaw)
    else:
        R = np.array(args.matrix, dtype=float).reshape(3, 3)
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, p
    return T


def _cmd_ik(args: argparse.Namespace) -> int:
    import numpy as np

    from dhkin.errors import NotConvergedError
    from dhkin.geometry import rpy_from_rotation
    from dhkin.ik import flag_names
    from dhkin.registry import load

    robot, framed = _framed_robot(args, load(args.robot))
    fanuc = _fanuc_or_none(robot, required=args.controller or args.fanuc_config is not None)
    T = _target_pose(args, robot)
    near = None
    if args.near is not None:
        near = _angles(args.near, args.rad, "--near")
        if args.controller and near.shape == (robot.n,):
            near = fanuc.from_controller(robot, near)
    if args.numeric:
        try:
            res = robot.ik_numeric(T, q_seed=near)
        except NotConvergedError as exc:  # no solution: print the table without a row
            res = exc.result
        rows = res.q[None, :] if res.success else np.zeros((0, robot.n))
        names = ["numeric"] * len(rows)
        flags = [f"residual {res.position_error:.2e} m, {res.rotation_error:.2e} rad"] * len(rows)
        n_branches = None
    else:
        sol = _cli_advice(lambda: robot.ik_solutions(T, q_seed=near))
        rows, names = sol.q, list(sol.branch_names)
        flags = [", ".join(flag_names(f)) for f in sol.flags]
        n_branches = sol.n_branches
    configs = [fanuc.config_string(robot, q) for q in rows] if fanuc is not None else []
    if fanuc is not None and not args.numeric:
        # the names read off the arm (as the configuration letters are), so that the two
        # columns never contradict each other whatever the table's axis senses
        letters = [fanuc.parse_config(c) for c in configs]
        names = [
            f"{'front' if c.top else 'back'}/{'up' if c.up else 'down'}/"
            f"{'flip' if c.flip else 'noflip'}"
            for c in letters
        ]
    if args.fanuc_config is not None:
        from dhkin.fanuc import parse_config

        want = str(parse_config(args.fanuc_config))
        keep = [i for i, c in enumerate(configs) if c == want]
        if not keep and len(rows):
            from dhkin.errors import ConfigurationError

            raise ConfigurationError(want, tuple(dict.fromkeys(configs)))
        rows = rows[keep] if len(keep) else rows[:0]
        names, flags, configs = [names[i] for i in keep], [flags[i] for i in keep], [
            configs[i] for i in keep]  # fmt: skip
    pick = None
    if near is not None and len(rows):
        pick = int(np.argmin(np.linalg.norm(rows - near, axis=1)))
    if args.json:
        out = {
            "robot": robot.name,
            ("T_world_tcp" if framed else "T_base_flange"): T.tolist(),
            "n_branches": n_branches,
            "solutions_rad": rows.tolist(),
            "branches": names,
            "flags": flags,
            "nearest_index": pick,
        }
        if fanuc is not None:
            out["configurations"] = configs
            out["controller_solutions_rad"] = fanuc.to_controller(robot, rows).tolist()
        # strict JSON: a NaN or an infinity is not JSON, and the solvers never return one, so
        # one here is a defect to report (ValueError), not a value to write
        import json

        print(json.dumps(out, indent=2, allow_nan=False))
        return 0 if len(rows) else 1
    x, y, z = _tidy(T[:3, 3] * 1000.0)
    r, p, w = _tidy(np.degrees(rpy_from_rotation(T[:3, :3])))
    what = "TCP pose in the controller's world frame" if args.controller else (
        "TCP pose in the world frame" if framed else f"{robot.tip_frame} pose")  # fmt: skip
    print(f"{robot.title} ({robot.name}): target {what}")
    if framed:
        print("  " + _tool_line(robot))
    if args.controller:
        print("  " + _xyzwpr_line(T))
    print(f"  position [mm]: x {x:.3f}  y {y:.3f}  z {z:.3f}")
    print(
        f"  orientation [deg], R = Rz(yaw)·Ry(pitch)·Rx(roll): roll {r:.4f}  pitch {p:.4f}"
        f"  yaw {w:.4f}"
    )
    if not len(rows):
        why = "out of reach" if n_branches == 0 else "reachable only outside the joint limits"
        if args.numeric:
            why = "numeric IK did not converge"
        print(f"no solution: {why}")
        return 1
    reach = ""
    if n_branches is not None:
        from dhkin.ik import GeneralIK

        reach = (f" ({n_branches} real solution(s) reach the pose, limits aside; a 6R arm has at "
                 "most 16)" if isinstance(robot.ik_solver, GeneralIK)
                 else f" ({n_branches} of 8 branches reach the pose)")  # fmt: skip
    print(f"{len(rows)} solution(s) within the joint limits{reach}; angles in degrees:")
    labels = [n if len(n) <= 9 else f"q{i}" for i, n in enumerate(robot.joint_names, start=1)]
    if args.controller:
        print("  (angles: the controller's J1..J6, J3 from the horizontal)")
    header = "    #  branch           " + (" configuration     " if fanuc is not None else "")
    print(header + "".join(f"{n:>10}" for n in labels) + "  flags")
    shown = fanuc.to_controller(robot, rows) if args.controller else rows
    for i, (q, name, flag) in enumerate(zip(shown, names, flags), start=1):
        mark = "*" if pick is not None and i - 1 == pick else " "
        deg = np.degrees(q)
        cells = "".join(f"{v:10.4f}" for v in np.where(np.abs(deg) < 5e-5, 0.0, deg))
        conf = f" {configs[i - 1]:<18}" if fanuc is not None else ""
        print(f"  {mark}{i:2d}  {name:<17}{conf}{cells}  {flag}")
    if pick is not None:
        print(f"* nearest to --near (joint distance {np.linalg.norm(rows[pick] - near):.6f} rad)")
    return 0


def _cli_advice(call: Any) -> Any:
    """``call()``, with an unsupported robot's advice given as the command's flag."""
    from dhkin.errors import UnsupportedKind, UnsupportedRobotError

    try:
        return call()
    except UnsupportedRobotError as exc:
        if exc.kind is not UnsupportedKind.NO_CLOSED_FORM:
            raise
        reason = exc.reason.replace("use ik_numeric", "use --numeric (damped least squares)")
        raise UnsupportedRobotError(exc.robot, exc.kind, reason) from exc
