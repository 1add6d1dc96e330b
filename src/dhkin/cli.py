"""The ``dhkin`` command.

Angles on the command line are in degrees unless ``--rad`` is given; lengths are printed in
millimetres for people and in metres in ``--json`` output. Every error prints one line
(``dhkin: error: …``) and exits with status 2; nothing prints a traceback.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NoReturn

import numpy as np

from dhkin import __version__
from dhkin.errors import DhkinError, InvalidInputError

EXIT_ERROR = 2


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # one line, exit 2, like every other error
        self.exit(EXIT_ERROR, f"dhkin: error: {message}\n")


def _angles(values: Sequence[str], rad: bool, argument: str = "q") -> np.ndarray:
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


def _cmd_fk(args: argparse.Namespace) -> int:
    from dhkin.transforms import rpy_from_matrix

    robot, q = _robot_and_q(args)
    T = robot.fk(q, frame=args.frame)
    T = np.where(np.abs(T) < 5e-13, 0.0, T)  # no "-0.000000" in the printout
    frame = args.frame or robot.tip_frame
    rpy = np.array(rpy_from_matrix(T[:3, :3]))
    limits = robot.check_limits(q)
    report = robot.singularities(q) if args.frame is None else None
    if args.json:
        out = {
            "robot": robot.name,
            "frame": frame,
            "q_rad": q.tolist(),
            f"T_base_{frame}": T.tolist(),
            "position_m": T[:3, 3].tolist(),
            "rpy_rad": rpy.tolist(),
            "within_limits": limits.ok,
            "limit_violations": [
                {"joint": v.joint, "value_rad": v.value, "excess_rad": v.excess}
                for v in limits.violations
            ],
        }
        if report is not None:
            out["manipulability"] = report.manipulability
            out["singularities"] = list(report.kinds)
        print(json.dumps(out, indent=2))
        return 0
    print(f"{robot.title} ({robot.name}): frame {frame!r} in the base frame")
    print("q [deg]: " + "  ".join(f"{v:.4f}" for v in np.degrees(q)))
    print(f"T_base_{frame} (rotation, translation [m]):")
    for row in T:
        print("  " + "  ".join(f"{v: .6f}" for v in row))
    x, y, z = T[:3, 3] * 1000.0
    print(f"position [mm]: x {x:.3f}  y {y:.3f}  z {z:.3f}")
    r, p, w = np.degrees(rpy)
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
    from dhkin.transforms import matrix_from_rpy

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
        return robot.fk(q)
    p = np.array(args.xyz, dtype=float) / (1.0 if args.m else 1000.0)
    if (args.rpy is None) == (args.matrix is None):
        raise InvalidInputError("orientation", None, "one of --rpy R P Y or --matrix (9 numbers)")
    if args.rpy is not None:
        roll, pitch, yaw = _angles(args.rpy, args.rad, "--rpy")
        R = matrix_from_rpy(roll, pitch, yaw)
    else:
        R = np.array(args.matrix, dtype=float).reshape(3, 3)
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, p
    return T


def _cmd_ik(args: argparse.Namespace) -> int:
    from dhkin.ik import flag_names
    from dhkin.registry import load
    from dhkin.transforms import rpy_from_matrix

    robot = load(args.robot)
    T = _target_pose(args, robot)
    near = None
    if args.near is not None:
        near = _angles(args.near, args.rad, "--near")
    if args.numeric:
        res = robot.ik_numeric(T, q0=near)
        rows = res.q[None, :] if res.success else np.zeros((0, robot.n))
        names = ["numeric"] * len(rows)
        flags = [f"residual {res.position_error:.2e} m, {res.rotation_error:.2e} rad"] * len(rows)
        n_branches = None
    else:
        sol = robot.ik_solutions(T, q_seed=near)
        rows, names = sol.q, list(sol.branch_names)
        flags = [", ".join(flag_names(f)) for f in sol.flags]
        n_branches = sol.n_branches
    pick = None
    if near is not None and len(rows):
        pick = int(np.argmin(np.linalg.norm(rows - near, axis=1)))
    if args.json:
        out = {
            "robot": robot.name,
            "T_base_flange": T.tolist(),
            "n_branches": n_branches,
            "solutions_rad": rows.tolist(),
            "branches": names,
            "flags": flags,
            "nearest_index": pick,
        }
        print(json.dumps(out, indent=2))
        return 0 if len(rows) else 1
    x, y, z = T[:3, 3] * 1000.0
    r, p, w = np.degrees(rpy_from_matrix(T[:3, :3]))
    print(f"{robot.title} ({robot.name}): target flange pose")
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
    reach = f" ({n_branches} of 8 branches reach the pose)" if n_branches is not None else ""
    print(f"{len(rows)} solution(s) within the joint limits{reach}; angles in degrees:")
    labels = [n if len(n) <= 9 else f"q{i}" for i, n in enumerate(robot.joint_names, start=1)]
    header = "    #  branch             " + "".join(f"{n:>10}" for n in labels)
    print(header + "  flags")
    for i, (q, name, flag) in enumerate(zip(rows, names, flags), start=1):
        mark = "*" if pick is not None and i - 1 == pick else " "
        deg = np.degrees(q)
        cells = "".join(f"{v:10.4f}" for v in np.where(np.abs(deg) < 5e-5, 0.0, deg))
        print(f"  {mark}{i:2d}  {name:<17}{cells}  {flag}")
    if pick is not None:
        print(f"* nearest to --near (joint distance {np.linalg.norm(rows[pick] - near):.6f} rad)")
    return 0


MAX_WAYPOINT_FILE = 10_000_000  # [bytes]


def _read_waypoints(spec: str) -> np.ndarray:
    """Waypoints [deg] from ``table5`` or a CSV file.

    One row per point, numbers separated by ``,`` or ``;``; ``#`` starts a comment; blank lines
    are skipped; a UTF-8 byte-order mark is ignored. A header (a row with no number in it) is
    allowed only as the first row. Every other row must hold finite numbers, all rows the same
    count: the file is planned completely or refused, naming the row and column.
    """
    from dhkin.paper import TABLE5_DEG

    if spec == "table5":
        return TABLE5_DEG.copy()
    expected = "'table5' or a readable CSV file of joint angles [deg]"
    try:
        with open(spec, "rb") as handle:
            raw = handle.read(MAX_WAYPOINT_FILE + 1)
    except (OSError, ValueError) as exc:
        raise InvalidInputError("--waypoints", spec, expected, str(exc)) from exc
    if len(raw) > MAX_WAYPOINT_FILE:
        raise InvalidInputError("--waypoints", spec, expected,
                                f"larger than {MAX_WAYPOINT_FILE} bytes")  # fmt: skip
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise InvalidInputError("--waypoints", spec, "a UTF-8 text file", str(exc)) from exc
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


def _cmd_plan(args: argparse.Namespace) -> int:
    from dhkin.paper import TABLE5_DURATIONS
    from dhkin.plots import write_comparison
    from dhkin.registry import load
    from dhkin.traj.compare import compare_methods
    from dhkin.traj.metrics import comparison_table

    robot = load(args.robot)
    w = np.radians(_read_waypoints(args.waypoints))
    if w.shape[1] != robot.n:
        raise InvalidInputError("--waypoints", args.waypoints, f"{robot.n} angles per row")
    joint = args.joint - 1
    if not 0 <= joint < robot.n:
        raise InvalidInputError("--joint", args.joint, f"a joint number 1…{robot.n}")
    if args.durations is None:
        durations: Any = TABLE5_DURATIONS[0]
    elif len(args.durations) == 1:
        durations = args.durations[0]  # one duration for every segment
    else:
        durations = args.durations
    methods = ("cubic", "quintic", "hybrid_353") if args.method == "all" else (args.method,)
    limits = robot.limits()
    result = compare_methods(w, durations, limits, methods, robot.joint_names)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    written = write_comparison(result, out, joint, rate=args.rate)
    dur = ", ".join(f"{d:g}" for d in result.durations)
    print(f"{len(w)} waypoints, durations {dur} s; joint {joint + 1} (peaks in deg, continuity at "
          "each via: C1 = acceleration jumps, C2 = acceleration continuous)")  # fmt: skip
    planned = [result.metrics[(m, "planned")] for m in result.planned]
    print(comparison_table(planned, joint))
    for name, chk in result.planned_checks.items():
        if chk.ok:
            print(f"  {name}: within limits")
        else:
            print(f"  {name}: EXCEEDS:")
            for p in chk.violations:
                print(f"    {p}")
    print("\ntime-scaled onto the limits (shortest plan of each method; "
          f"acceleration: {_source_word(limits.sources.get('acceleration', ''))}, "
          f"jerk: {_source_word(limits.sources.get('jerk', ''))}):")  # fmt: skip
    scaled = [result.metrics[(m, "scaled")] for m in result.scaled]
    if not limits.by_order():
        print("  none: the robot gives no velocity, acceleration or jerk limit")
    if scaled:
        print(comparison_table(scaled, joint))
        print("(|j| is the peak within segments; where the continuity is C1 the acceleration "
              "jumps at the via, an unbounded jerk)")  # fmt: skip
    for name, exc in result.unscalable.items():
        print(f"  {name}: not time-scaled: {exc}")
    print(f"\nwrote {len(written)} files to {out}/")
    return 0


def _source_word(source: str) -> str:
    """``"assumed"``, ``"not given"`` or ``"given"`` for a limit's source text."""
    for word in ("assumed", "not given"):
        if source.startswith(word):
            return word
    return "given" if source else "not given"


def _cmd_demo(args: argparse.Namespace) -> int:
    from dhkin.demo import run_demo

    run_demo(args.out, live=args.live, hold=args.hold)
    return 0


class _Bar:
    """A one-line progress bar on stderr."""

    def __init__(self, label: str) -> None:
        self.label = label

    def __call__(self, done: int, total: int) -> None:
        width = 30
        filled = int(width * done / total)
        end = "\n" if done == total else ""
        sys.stderr.write(f"\r{self.label} [{'#' * filled}{'.' * (width - filled)}] "
                         f"{done}/{total}{end}")  # fmt: skip
        sys.stderr.flush()


def _cmd_workspace(args: argparse.Namespace) -> int:
    import time

    from dhkin import workspace
    from dhkin.plots import plot_reachability, plot_workspace, save_png
    from dhkin.registry import load

    robot = load(args.robot)
    client = None
    if args.scheduler:
        try:
            from distributed import Client
        except ImportError as exc:
            raise InvalidInputError("--scheduler", args.scheduler,
                                    "dask.distributed installed: pip install 'dhkin[distributed]'"
                                    ) from exc  # fmt: skip
        try:
            client = Client(args.scheduler, timeout=args.timeout)
        except (OSError, TimeoutError) as exc:
            raise InvalidInputError("--scheduler", args.scheduler,
                                    "the address of a running dask scheduler") from exc  # fmt: skip
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    try:
        t = time.perf_counter()
        points = workspace.sample(robot, args.n, args.seed, client, _Bar("sampling    "))
        t_sample = time.perf_counter() - t
        stats = workspace.reach_statistics(robot, args.n, args.seed, client)
        rmap = workspace.reachability_map(robot, args.voxel, args.orientations, client,
                                          _Bar("reachability"))  # fmt: skip
    finally:
        if client is not None:
            client.close()
    files = [
        save_png(
            plot_workspace(points, f"{robot.title}: workspace, {args.n} samples"),
            out / "workspace.png",
        ),
        save_png(
            plot_reachability(rmap.centers, rmap.fraction, rmap.voxel), out / "reachability.png"
        ),
    ]
    print(stats.table())
    print(f"{'sampling time [s]':40s} {t_sample:.3f}")
    print(f"{'voxels (reachable / dexterous)':40s} {int((rmap.fraction > 0).sum())} / "
          f"{len(rmap.dexterous)} of {len(rmap.centers)}, {rmap.voxel * 1000:.0f} mm, "
          f"{rmap.n_orientations} orientations")  # fmt: skip
    print(f"wrote {', '.join(str(f) for f in files)}")
    return 0


def _cmd_urdf(args: argparse.Namespace) -> int:
    from dhkin.dh import load_table
    from dhkin.urdf import table_to_urdf, write_urdf

    table = load_table(args.table)
    if args.output is None:
        sys.stdout.write(table_to_urdf(table, args.link_radius))
        return 0
    path = write_urdf(table, args.output, args.link_radius)
    print(f"wrote {path} ({table.n} joints, {table.convention} D-H, tip frame 'flange')")
    return 0


def _cmd_robots(args: argparse.Namespace) -> int:
    from dhkin.registry import robot_names

    for name in robot_names():
        print(name)
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``dhkin`` command."""
    parser = _Parser(prog="dhkin", description="D-H tables, URDF and kinematics of serial robots.")
    parser.add_argument("--version", action="version", version=f"dhkin {__version__}")
    sub = parser.add_subparsers(
        dest="command", required=True, metavar="COMMAND", parser_class=_Parser
    )

    p = sub.add_parser("fk", help="forward kinematics: the tip pose for joint angles")
    p.add_argument("q", nargs="*", help="joint angles, degrees unless --rad")
    p.add_argument(
        "--robot", default="m710ic50", help="robot name or .toml/.urdf path (default m710ic50)"
    )
    p.add_argument("--config", help="a named configuration instead of angles (e.g. home, check)")
    p.add_argument("--frame", help="frame to report (default the robot's tip frame)")
    p.add_argument("--rad", action="store_true", help="angles are in radians")
    p.add_argument("--json", action="store_true", help="machine-readable output (SI units)")
    p.set_defaults(func=_cmd_fk)

    p = sub.add_parser("ik", help="inverse kinematics: every joint solution of a flange pose")
    p.add_argument("--robot", default="m710ic50", help="robot name or .toml/.urdf path")
    p.add_argument(
        "--xyz",
        nargs=3,
        type=float,
        metavar=("X", "Y", "Z"),
        help="flange position, mm (or m with --m)",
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
    p.add_argument("--json", action="store_true", help="machine-readable output (SI units)")
    p.set_defaults(func=_cmd_ik)

    p = sub.add_parser("demo", help="the whole job on the embedded M-710iC/50")
    p.add_argument("--out", default="dhkin-demo", help="output folder (default ./dhkin-demo)")
    p.add_argument("--live", action="store_true", help="also stream the plan to a browser viewer")
    p.add_argument(
        "--hold",
        type=float,
        default=0.0,
        help="with --live, keep the viewer open this long after streaming [s]",
    )
    p.set_defaults(func=_cmd_demo)

    p = sub.add_parser("workspace", help="Monte Carlo workspace, reach statistics, reachability")
    p.add_argument("--robot", default="m710ic50", help="robot name or .toml path (D-H robots)")
    p.add_argument("--n", type=int, default=1_000_000, help="number of samples")
    p.add_argument("--seed", type=int, default=0, help="random seed")
    p.add_argument("--voxel", type=float, default=0.15, help="reachability voxel edge [m]")
    p.add_argument("--orientations", type=int, default=32, help="orientations per voxel")
    p.add_argument("--scheduler", help="address of a dask scheduler (tcp://host:port)")
    p.add_argument("--timeout", type=float, default=10.0, help="scheduler connect timeout [s]")
    p.add_argument("--out", default="dhkin-workspace", help="output folder")
    p.set_defaults(func=_cmd_workspace)

    p = sub.add_parser("plan", help="joint trajectories through waypoints: metrics, plots, CSV")
    p.add_argument("--robot", default="m710ic50", help="robot name or .toml/.urdf path")
    p.add_argument(
        "--waypoints",
        default="table5",
        help="CSV of joint angles in degrees, one row per point (a header only as the first "
        "row), or 'table5' (default)",
    )
    p.add_argument("--method", default="all", choices=["all", "cubic", "quintic", "hybrid_353"])
    p.add_argument(
        "--durations",
        nargs="+",
        type=float,
        help="segment durations [s], one per segment or one for all (default 2 s each, as "
        "chosen for Table 5)",
    )
    p.add_argument("--joint", type=int, default=2, help="joint to plot and tabulate (1-based)")
    p.add_argument("--rate", type=float, default=100.0, help="CSV sample rate [Hz]")
    p.add_argument("--out", default="dhkin-plan", help="output folder")
    p.set_defaults(func=_cmd_plan)

    p = sub.add_parser("urdf", help="write the URDF of a D-H table file")
    p.add_argument("table", type=Path, help="D-H table (.toml)")
    p.add_argument("-o", "--output", type=Path, help="output file (default: standard output)")
    p.add_argument(
        "--link-radius", type=float, default=None, help="radius of the visual link cylinders [m]"
    )
    p.set_defaults(func=_cmd_urdf)

    p = sub.add_parser("robots", help="list the robots known by name")
    p.set_defaults(func=_cmd_robots)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``dhkin`` command; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except DhkinError as exc:
        print(f"dhkin: error: {exc}", file=sys.stderr)
        return EXIT_ERROR
    except KeyboardInterrupt:
        print("dhkin: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # `dhkin fk ... | head`: the reader left; not an error of ours
        sys.stderr.close()
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
