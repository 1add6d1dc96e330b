"""``dhkin check-ls`` and :meth:`dhkin.fanuc.TPProgram.check`: a TP program checked before it
runs.

The programs here are written by hand in the documented ``.ls`` format (not by dhkin's writer),
each with one fault. Independent references: the complete IK set and its configurations for the
wrong-configuration position; the J1 rate a straight line asks for at its closest approach to the
J1 axis (``v / r``, by hand); the smallest time any profile within the speed limits needs
(``|Δq| / v_max``); forward kinematics of the positions against the page's flange in Chromium.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

import dhkin
from browser import FLOAT32, browser_page, flange_in_page, wait_for_robot
from conftest import run_cli
from dhkin import fanuc
from dhkin.cli import EXIT_CHECK_FAILED, EXIT_OK
from dhkin.fanuc._ls_check import ProgramCheck


def _ls(name: str, positions: list[tuple[int, str, tuple[float, ...]]], motions: list[str]) -> str:
    """A program as FANUC's documented ASCII form writes it: ``/PROG``, ``/ATTR``, numbered
    ``/MN`` lines, ``/POS`` entries (Cartesian with ``CONFIG``, or joint), ``/END``."""
    mn = "".join(f"{i + 1:4d}:{m} ;\n" for i, m in enumerate(motions))
    pos = ""
    for n, config, v in positions:
        if config == "joint":
            body = (
                f"\tJ1= {v[0]:9.3f} deg,\tJ2= {v[1]:9.3f} deg,\tJ3= {v[2]:9.3f} deg,\n"
                f"\tJ4= {v[3]:9.3f} deg,\tJ5= {v[4]:9.3f} deg,\tJ6= {v[5]:9.3f} deg\n"
            )
            pos += f"P[{n}]{{\n   GP1:\n\tUF : 0, UT : 1,\n{body}}};\n"
        else:
            pos += (
                f"P[{n}]{{\n   GP1:\n\tUF : 0, UT : 1,\t\tCONFIG : '{config}',\n"
                f"\tX = {v[0]:9.3f}  mm,\tY = {v[1]:9.3f}  mm,\tZ = {v[2]:9.3f}  mm,\n"
                f"\tW = {v[3]:9.3f} deg,\tP = {v[4]:9.3f} deg,\tR = {v[5]:9.3f} deg\n}};\n"
            )
    return (f"/PROG  {name}\n/ATTR\nOWNER\t\t= MNEDITOR;\nCOMMENT\t\t= \"by hand\";\n"
            f"DEFAULT_GROUP\t= 1,*,*,*,*;\n/MN\n{mn}/POS\n{pos}/END\n")  # fmt: skip


@pytest.fixture(scope="module")
def m710() -> dhkin.Robot:
    return dhkin.load("m710ic50")


def _write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / f"{name.lower()}.ls"
    path.write_text(text)
    return path


# ------------------------------------------------------------------ programs that hold
def test_the_table5_program_dhkin_writes_holds_and_plays_where_its_positions_are(
    tmp_path: Path, m710: dhkin.Robot
) -> None:
    # the program holds the waypoints at the plan's durations, whatever the method: one is enough
    plan = run_cli("plan", "--method", "cubic", "--ls", str(tmp_path / "t5.ls"), "--out",
                   str(tmp_path / "p"), "--no-plots")  # fmt: skip
    assert plan.returncode == 0, plan.stderr
    page = tmp_path / "t5.html"
    result = run_cli("check-ls", str(tmp_path / "t5.ls"), "--html", str(page))
    assert result.returncode == EXIT_OK, result.stdout + result.stderr
    assert "every position, motion and limit holds" in result.stdout
    program = fanuc.read_ls(tmp_path / "t5.ls")
    report = program.check(m710)
    assert report.ok and report.trajectory is not None
    # the motion passes every position at the end of its line: the segments' ends
    ends = report.trajectory.breakpoints
    assert ends.tolist() == pytest.approx([0.0, 2.0, 4.0, 6.0], abs=1e-12)
    # the page plays the robot through them: its flange at each end is FK of the position,
    # whose joint values come from the file's numbers (degrees, the controller's J3)
    with browser_page() as tab:
        tab.goto(page.as_uri())
        wait_for_robot(tab, 1)
        for t, n in zip(ends, sorted(program.positions)):
            joints = np.radians(program.positions[n].joints)
            q = fanuc.from_controller(m710, joints)
            drawn = flange_in_page(tab, float(t))
            assert np.abs(drawn - m710.fk(q)).max() < 10 * FLOAT32, (t, n)


# ------------------------------------------------------------------ one fault each
def test_an_unreachable_position_is_named_with_its_line(tmp_path: Path) -> None:
    text = _ls("REACH", [(1, "N U T, 0, 0, 0", (1166, 0, 865, 180, 0, 0)),
                         (2, "N U T, 0, 0, 0", (3000, 0, 865, 180, 0, 0))],
               ["J P[1] 100% FINE", "L P[2] 500mm/sec FINE"])  # fmt: skip
    path = _write(tmp_path, "REACH", text)
    result = run_cli("check-ls", str(path))
    assert result.returncode == EXIT_CHECK_FAILED, result.stdout + result.stderr
    assert "P[2] (line " in result.stdout and "out of reach" in result.stdout
    report = fanuc.read_ls(path).check(dhkin.load("m710ic50"))
    bad = [p for p in report.positions if not p.ok]
    assert [p.number for p in bad] == [2] and bad[0].q is None
    # 3 m out is beyond the arm: no IK branch at all, checked without the configuration
    assert "out of reach" in bad[0].problem
    # the line to it cannot be modelled, and says why
    assert any("P[2]" in m.problem for m in report.motions)


def test_a_wrong_configuration_is_named_with_the_configurations_that_reach(
    tmp_path: Path, m710: dhkin.Robot
) -> None:
    q = np.radians([20, 40, -10, 30, -60, 10])
    xyzwpr = fanuc.pose_to_xyzwpr(fanuc.in_controller_world(m710).fk(q))
    # the configurations of every in-limit solution of that pose, from the complete IK set
    reach = {fanuc.config_string(m710, row) for row in m710.ik_all(m710.fk(q))}
    wrong = "N D T, 0, 0, 0"
    assert wrong not in reach and "N U T, 0, 0, 0" in reach
    text = _ls("CONF", [(1, "joint", (0, 0, 0, 0, -90, 0)),
                        (2, wrong, tuple(np.round(xyzwpr, 3)))],
               ["J P[1] 100% FINE", "J P[2] 50% FINE"])  # fmt: skip
    path = _write(tmp_path, "CONF", text)
    result = run_cli("check-ls", str(path))
    assert result.returncode == EXIT_CHECK_FAILED
    report = fanuc.read_ls(path).check(m710)
    (bad,) = [p for p in report.positions if not p.ok]
    assert bad.number == 2 and wrong.split(",")[0] in bad.problem
    # the message lists configurations that do reach it
    assert any(c.split(",")[0] in bad.problem for c in reach)
    assert "P[2]" in result.stdout and "N D T" in result.stdout


def test_an_l_move_faster_than_j1_allows_is_where_the_controller_slows_down(
    tmp_path: Path, m710: dhkin.Robot
) -> None:
    # a line 400 mm from the J1 axis, tool down, at 2 m/s: at its closest point J1 must turn
    # at v / r = 2.0 / 0.4 = 5 rad/s, above its 175 deg/s (3.05 rad/s)
    v, r = 2.0, 0.4
    j1 = m710.limits().velocity[0]
    assert v / r > j1
    text = _ls("FAST", [(1, "N U T, 0, 0, 0", (400, -400, 435, 180, 0, 0)),
                        (2, "N U T, 0, 0, 0", (400, 400, 435, 180, 0, 0))],
               ["J P[1] 100% FINE", "L P[2] 2000mm/sec FINE"])  # fmt: skip
    path = _write(tmp_path, "FAST", text)
    result = run_cli("check-ls", str(path))
    assert result.returncode == EXIT_CHECK_FAILED
    assert "2000 mm/s cannot be held" in result.stdout and "velocity of J1" in result.stdout
    report = fanuc.read_ls(path).check(m710)
    assert all(p.ok for p in report.positions)
    line = report.motions[1]
    assert not line.ok and line.slowdowns
    slow = [s for s in line.slowdowns if s.cause == "velocity"]
    assert slow and all(s.joint == 0 for s in slow)
    # no profile can do better than J1's limit at the closest point: the speed there is at
    # most j1 · r, a share j1 · r / v of the commanded speed
    assert min(s.min_ratio for s in slow) <= j1 * r / v + 1e-9
    # and the slowed motion itself is within every joint limit
    assert report.limits is not None and report.limits.ok


def test_a_joint_move_shorter_than_the_joints_allow_says_what_they_need(
    tmp_path: Path, m710: dhkin.Robot
) -> None:
    a, b = (0, 0, 0, 0, -90, 0), (90, 0, 0, 0, -90, 0)
    text = _ls("QUICK", [(1, "joint", a), (2, "joint", b)],
               ["J P[1] 100% FINE", "J P[2] 0.20sec FINE"])  # fmt: skip
    path = _write(tmp_path, "QUICK", text)
    result = run_cli("check-ls", str(path))
    assert result.returncode == EXIT_CHECK_FAILED
    assert "the controller will take longer" in result.stdout
    line = fanuc.read_ls(path).check(m710).motions[1]
    # any motion within J1's speed limit needs at least 90° / v_max
    assert line.duration >= math.radians(90) / m710.limits().velocity[0]
    assert "asks 0.200 s" in line.problem


def test_opaque_instructions_are_listed_and_a_scene_contact_fails_the_program(
    tmp_path: Path,
) -> None:
    positions = [(1, "joint", (0, 0, 0, 0, -90, 0)), (2, "joint", (0, 60, 0, 0, -90, 0))]
    motions = ["J P[1] 100% FINE", "WAIT   1.00(sec)", "DO[1]=ON", "J P[2] 2.00sec FINE"]
    text = _ls("CELL", positions, motions)
    path = _write(tmp_path, "CELL", text)
    scene = tmp_path / "cell.toml"
    # a box where the arm reaches at J2 = 60°: the forearm comes down in front of the robot
    scene.write_text('[units]\nlength = "m"\n\n[[box]]\nname = "wall"\n'
                     "size = [0.2, 2.0, 2.0]\nxyz = [1.6, 0.0, 0.8]\n")  # fmt: skip
    result = run_cli("check-ls", str(path), "--scene", str(scene))
    assert result.returncode == EXIT_CHECK_FAILED, result.stdout + result.stderr
    assert "not modelled, line" in result.stdout and "WAIT" in result.stdout
    assert "DO[1]=ON" in result.stdout and "collision: " in result.stdout
    from dhkin.collision import Scene

    report = fanuc.read_ls(path).check(dhkin.load("m710ic50"), scene=Scene.from_toml(scene))
    assert report.collision is not None and report.collision.collides
    assert any(c.kind == "obstacle" and c.second == "wall" for c in report.collision.contacts)
    # it first touches after the start, on the line to P[2] (the start itself is free)
    assert 0.0 < report.collision.time <= report.trajectory.duration
    # without the scene the same program holds
    assert run_cli("check-ls", str(path)).returncode == EXIT_OK


def test_a_line_that_arrives_in_another_configuration_than_its_position_says(
    tmp_path: Path, m710: dhkin.Robot
) -> None:
    """A straight line keeps its start's configuration: a target taught as ``F U T`` (the wrist
    flipped) cannot be reached by ``L`` from an ``N U T`` start, though the position itself is
    reachable in its own configuration."""
    text = _ls("FLIP", [(1, "N U T, 0, 0, 0", (1166, 0, 865, 180, 0, 0)),
                        (2, "F U T, 0, 0, 0", (1166, 100, 865, 180, 0, 0))],
               ["J P[1] 100% FINE", "L P[2] 200mm/sec FINE"])  # fmt: skip
    path = _write(tmp_path, "FLIP", text)
    report = fanuc.read_ls(path).check(m710)
    assert all(p.ok for p in report.positions)  # each position has its own solution
    # the two positions are different solutions: flipped and not, by the controller's J5 sign
    q1, q2 = (p.q for p in report.positions)
    assert fanuc.configuration(m710, q1) != fanuc.configuration(m710, q2)
    line = report.motions[1]
    assert "arrives in configuration 'N U T" in line.problem and "'F U T, 0, 0, 0'" in line.problem
    assert run_cli("check-ls", str(path)).returncode == EXIT_CHECK_FAILED


@pytest.mark.parametrize(
    ("robot", "options", "error", "match"),
    [
        ("m710ic50", {}, dhkin.InvalidInputError, r"robot: got 'm710ic50', expected a Robot"),
        (None, {}, dhkin.InvalidInputError, r"robot: got None, expected a Robot with FANUC"),
        ("ur5", {}, dhkin.UnsupportedRobotError, r"ur5.*no FANUC controller conventions"),
        ("m710", {"scene": "cell.toml"}, dhkin.InvalidInputError, r"scene: got 'cell.toml'"),
        ("m710", {"resolution": -1.0}, dhkin.InvalidInputError, r"resolution: got -1.0"),
        ("m710", {"resolution": float("nan")}, dhkin.InvalidInputError, r"resolution: got nan"),
        ("m710", {"limits": "fast"}, dhkin.InvalidInputError, r"limits: got 'fast'"),
    ],
)
def test_bad_arguments_are_refused_before_anything_is_solved(
    tmp_path: Path, m710: dhkin.Robot, robot: object, options: dict, error: type, match: str
) -> None:
    text = _ls("ARGS", [(1, "joint", (0, 0, 0, 0, -90, 0))], ["J P[1] 100% FINE"])
    program = fanuc.read_ls(_write(tmp_path, "ARGS", text))
    given = {"m710": m710, "ur5": dhkin.load("ur5")}.get(robot, robot)  # type: ignore[call-overload]
    with pytest.raises(error, match=match):
        program.check(given, **options)


def test_a_blended_tool_move_that_move_writes_holds_in_check_ls(tmp_path: Path) -> None:
    """``dhkin move --blend --tool … --ls`` then ``check-ls`` of that program with the same
    tool: the program holds (status 0). A whole-move slow-down set by a joint's jerk at the
    blended corners is reported with that limit and joint, not blamed on the speed limits; the
    limit it names is the one the slowed move reaches (its exact peak, at 1.0)."""
    from dhkin.traj import cartesian_move, check

    tool = ["--tool", "10", "20", "200", "5", "-10", "15"]
    to = ["--to", "1500", "0", "435", "--to", "1500", "300", "435", "--to", "1200", "300", "600"]
    ls = tmp_path / "blend.ls"
    start = ["--start", "0", "0", "0", "0", "-90", "0"]
    res = run_cli("move", "--controller", *start, *to, "--blend", "50", *tool, "--ls", str(ls),
                  "--out", str(tmp_path / "m"))  # fmt: skip
    assert res.returncode == EXIT_OK, res.stderr
    assert "uniform (jerk of J1)" in res.stdout
    checked = run_cli("check-ls", str(ls), *tool)
    assert checked.returncode == EXIT_OK, checked.stdout
    assert "every position, motion and limit holds" in checked.stdout
    # the same move in Python: the slow-down's limit is the slowed move's binding one
    robot = dhkin.load("m710ic50").with_tool(fanuc.xyzwpr_to_pose([10, 20, 200, 5, -10, 15]))
    cell = fanuc.in_controller_world(robot)
    q0 = fanuc.from_controller(robot, np.radians([0, 0, 0, 0, -90, 0]))
    poses = np.repeat(cell.fk(q0)[None], 3, axis=0)
    poses[:, :3, 3] = np.array([[1500, 0, 435], [1500, 300, 435], [1200, 300, 600]]) / 1000
    move = cartesian_move(cell, q0, poses, 0.5, blend=0.05)  # TCP poses, the world frame
    uniform = [sd for sd in move.slowdowns if sd.cause == "uniform"]
    assert len(uniform) == 1 and uniform[0].limit == "jerk" and uniform[0].joint == 0
    worst = check(move.trajectory, robot.limits()).worst
    assert (worst.order, worst.index) == (3, 0) and worst.ratio == pytest.approx(1.0, abs=1e-3)


def test_a_line_to_where_the_tcp_already_is_passes_at_once(tmp_path: Path) -> None:
    """A hand-written program with an ``L`` line to the position it is at (P[2] = P[1]) inside
    a blended run: that line is no motion and holds (0 s); the run's other lines are modelled
    as a move without it, whose length is the one real line's (400 mm at 500 mm/s: at least
    0.8 s)."""
    a, b = (1166, 0, 865, 180, 0, 0), (1166, 400, 865, 180, 0, 0)
    motions = ["J P[1] 100% FINE", "L P[2] 500mm/sec CNT50", "L P[3] 500mm/sec FINE"]

    def check_both(name: str, positions: list, exit_code: int) -> ProgramCheck:
        """The program checked by ``dhkin check-ls`` (its exit code) and by the API."""
        path = _write(tmp_path, name, _ls(name, positions, motions))
        result = run_cli("check-ls", str(path))
        assert result.returncode == exit_code, result.stdout + result.stderr
        return fanuc.read_ls(path).check(dhkin.load("m710ic50"))

    n = "N U T, 0, 0, 0"
    report = check_both("STILL", [(1, n, a), (2, n, a), (3, n, b)], EXIT_OK)
    assert [m.ok for m in report.motions] == [True, True, True]
    assert report.motions[1].duration == 0.0 and report.motions[2].duration >= 0.8
    # the same position in another configuration (the wrist flipped) is no such line: a
    # linear move cannot change the configuration, and check-ls says so
    report = check_both("FLIP", [(1, n, a), (2, n, b), (3, "F U T, 0, 0, 0", b)],
                        EXIT_CHECK_FAILED)  # fmt: skip
    said = report.motions[2].problem
    assert not report.ok and "arrives in configuration 'N U T, 0, 0, 0'" in said
    # dhkin move refuses a repeated point instead of writing such a line
    res = run_cli("move", "--to", "1200", "0", "1300", "--to", "1200", "0", "1300",
                  "--out", str(tmp_path / "m"))  # fmt: skip
    assert res.returncode == 2 and "point 2 repeats point 1" in res.stderr
    assert not (tmp_path / "m").exists()


def test_check_ls_prints_no_rounding_residue_as_minus_zero(tmp_path: Path) -> None:
    """The default tool's W P R (the identity's pitch came out as -0.0) and the controller
    angles of a position on the x axis print as 0."""
    text = _ls("MZ", [(1, "N U T, 0, 0, 0", (1166, 0, 865, 180, 0, 0)),
                      (2, "N U T, 0, 0, 0", (1166, 200, 865, 180, 0, 0))],
               ["J P[1] 100% FINE", "L P[2] 500mm/sec FINE"])  # fmt: skip
    result = run_cli("check-ls", str(_write(tmp_path, "MZ", text)))
    assert result.returncode == EXIT_OK, result.stdout + result.stderr
    numbers = re.findall(r"-?\d+\.\d+", result.stdout)
    assert numbers and not [v for v in numbers if float(v) == 0.0 and v.startswith("-")]
