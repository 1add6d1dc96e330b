"""FANUC TP programs (``.ls``): written by ``dhkin plan --ls`` / ``dhkin move --ls`` and
:func:`dhkin.fanuc.write_ls`, read back by :func:`dhkin.fanuc.read_ls`.

Independent references: a small regex reader of this file (not read_ls) for the ``/POS`` entries
and the motion lines; forward kinematics of the written values (through ``from_controller`` and
the controller's world frame) against the plan's waypoints and poses; the paper's Table 5.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import dhkin
from conftest import run_cli
from dhkin import fanuc
from dhkin.errors import InvalidInputError, UnsupportedRobotError
from dhkin.paper import TABLE5_DEG, TABLE5_DURATIONS

HALF_UNIT = 0.0005 + 1e-9  # the largest rounding error of a value written with 3 decimals


# ------------------------------------------------------------------ an independent reader
def _sections(text: str) -> dict[str, list[str]]:
    out: dict[str, list[str]] = {}
    current = ""
    for line in text.splitlines():
        if line.startswith("/"):
            current = line.split()[0]
            out[current] = []
        elif current:
            out[current].append(line)
    return out


def _one(pattern: str, text: str) -> str:
    m = re.search(pattern, text)
    assert m is not None, (pattern, text)
    return m.group(1)


def _regex_positions(text: str) -> dict[int, dict[str, Any]]:
    """P[n] → {"J": [deg…]} or {"xyzwpr": [...], "config": str, "UF": n, "UT": n}."""
    body = "\n".join(_sections(text)["/POS"])
    found = {}
    for m in re.finditer(r"P\[(\d+)\]\{(.*?)\};", body, re.S):
        block = m.group(2)
        entry: dict[str, Any] = {
            "UF": int(_one(r"UF : (\d+)", block)),
            "UT": int(_one(r"UT : (\d+)", block)),
        }
        joints = re.findall(r"J(\d)=\s*(-?\d+\.\d{3}) deg", block)
        if joints:
            entry["J"] = [float(v) for _, v in sorted(joints)]
        else:
            entry["config"] = _one(r"CONFIG : '([^']*)'", block)
            entry["xyzwpr"] = [float(_one(rf"\b{a} =\s*(-?\d+\.\d{{3}})", block)) for a in "XYZWPR"]
        found[int(m.group(1))] = entry
    return found


def _regex_motions(text: str) -> list[tuple[str, int, str, str]]:
    """(kind, position, speed as written, termination) of each motion line, in order."""
    lines = _sections(text)["/MN"]
    out = []
    for line in lines:
        m = re.match(r"^\s*\d+:([JL]) P\[(\d+)\] (\S+) (FINE|CNT\d+) ;$", line)
        if m:
            out.append((m.group(1), int(m.group(2)), m.group(3), m.group(4)))
        else:
            assert re.match(r"^\s*\d+:  \S.* ;$", line), line  # every other line an instruction
    return out


@pytest.fixture(scope="module")
def paper() -> dhkin.Robot:
    return dhkin.load("m710ic50_paper")


@pytest.fixture(scope="module")
def m710() -> dhkin.Robot:
    return dhkin.load("m710ic50")


# ------------------------------------------------------------------ the joint plan of Table 5
def test_dhkin_plan_writes_table5_as_a_tp_program(tmp_path: Path, paper: dhkin.Robot) -> None:
    waypoints = tmp_path / "table5.csv"
    waypoints.write_text("\n".join(",".join(f"{v:g}" for v in row) for row in TABLE5_DEG))
    ls = tmp_path / "table5.ls"
    res = run_cli(
        "plan",
        "--waypoints",
        str(waypoints),
        "--method",
        "quintic",
        "--ls",
        str(ls),
        "--out",
        str(tmp_path / "plan"),
    )
    assert res.returncode == 0, res.stderr
    assert f"wrote TP program TABLE5 to {ls} (4 positions, CNT 100, 100 at the vias)" in res.stdout
    text = ls.read_text()
    assert text.startswith("/PROG  TABLE5\n/ATTR\n") and text.endswith("/END\n")
    assert [s for s in _sections(text)] == ["/PROG", "/ATTR", "/MN", "/POS", "/END"]
    # the independent reader: the controller's angles (J3 from the horizontal), 3 decimals
    want = np.degrees(fanuc.to_controller(paper, np.radians(TABLE5_DEG)))
    regex = _regex_positions(text)
    assert sorted(regex) == [1, 2, 3, 4]
    for i in range(4):
        assert regex[i + 1]["UF"] == 0 and regex[i + 1]["UT"] == 1
        np.testing.assert_allclose(regex[i + 1]["J"], want[i], atol=HALF_UNIT)
    assert want[1, 2] == pytest.approx(-20 - (90 - 60))  # row 2: J3 = q3 − J2, J2 = 90° − q2
    t = [f"{d:.2f}sec" for d in TABLE5_DURATIONS]
    assert _regex_motions(text) == [
        ("J", 1, "10%", "FINE"),
        ("J", 2, t[0], "CNT100"),
        ("J", 3, t[1], "CNT100"),
        ("J", 4, t[2], "FINE"),
    ]
    # read_ls gives the same, typed
    program = fanuc.read_ls(ls)
    assert program.name == "TABLE5" and program.attributes["LINE_COUNT"] == str(
        len([line for line in _sections(text)["/MN"] if line.strip()])
    )
    for n, p in program.positions.items():
        assert p.is_joint and p.joints == tuple(regex[n]["J"])
    speeds = [(m.kind, m.position, m.speed, m.unit, m.termination, m.cnt) for m in program.motions]
    assert speeds == [
        ("J", 1, 10.0, "%", "FINE", None),
        ("J", 2, 2.0, "sec", "CNT", 100),
        ("J", 3, 2.0, "sec", "CNT", 100),
        ("J", 4, 2.0, "sec", "FINE", None),
    ]
    # FK of the program's positions (from_controller) is the plan's at its waypoints
    q_back = np.array([program.q(paper, n) for n in range(1, 5)])
    np.testing.assert_allclose(paper.fk(q_back), paper.fk(np.radians(TABLE5_DEG)), atol=1e-9)
    # the frames the program stands for are written out, and kept by the reader
    texts = [i.text for i in program.unmodelled]
    assert texts == [
        "! TABLE5 by dhkin",
        "! UTOOL 1: X 0.000 Y 0.000 Z 0.000 W 0.000 P 0.000 R 0.000",
        "! UFRAME 0: world frame",
        "UFRAME_NUM=0",
        "UTOOL_NUM=1",
    ]


def test_the_reported_rounding_error_is_the_measured_one(
    tmp_path: Path, paper: dhkin.Robot
) -> None:
    """Waypoints off the 0.001° grid: the joint and TCP errors write_ls reports are those FK of
    the written values (read by the regex reader) measures, and below the 3-decimal bound."""
    rng = np.random.default_rng(7)
    q = np.radians(TABLE5_DEG + rng.uniform(-0.5, 0.5, TABLE5_DEG.shape))
    out = fanuc.write_ls(tmp_path / "rough_t5.ls", paper, q, durations=[1.234, 2.0, 3.3333])
    regex = _regex_positions((tmp_path / "rough_t5.ls").read_text())
    q_written = fanuc.from_controller(paper, np.radians([regex[n]["J"] for n in (1, 2, 3, 4)]))
    joint = np.abs(q_written - q).max()
    tcp = np.linalg.norm(paper.fk(q_written)[:, :3, 3] - paper.fk(q)[:, :3, 3], axis=1).max()
    assert out.joint_error == pytest.approx(joint, rel=1e-9, abs=1e-15)
    assert out.tcp_error == pytest.approx(tcp, rel=1e-9, abs=1e-15)
    # J3 carries the rounding of J2 and J3 (J2/J3 interaction): at most two half units
    assert 0 < math.degrees(out.joint_error) <= 2 * HALF_UNIT
    assert 0 < out.tcp_error < 1e-4  # [m] below 0.1 mm on a 2 m arm at 0.001°
    # rounded up, never shorter than planned: 1.234 s is written 1.24sec, 3.3333 s 3.34sec
    assert out.time_error == pytest.approx(0.0067, abs=1e-9)
    assert [m.speed_text for m in out.program.motions[1:]] == ["1.24sec", "2.00sec", "3.34sec"]


# ------------------------------------------------------------------ a Cartesian move with a blend
def test_dhkin_move_writes_a_blended_linear_program(tmp_path: Path, m710: dhkin.Robot) -> None:
    ls = tmp_path / "corner_1.ls"
    start = ["12.3456", "10.1", "-15.77", "20.2", "-60.05", "33.3"]
    res = run_cli(
        "move",
        "--start",
        *start,
        "--to",
        "1300",
        "200",
        "700",
        "--to",
        "1300",
        "-250",
        "700",
        "--speed",
        "250",
        "--blend",
        "60",
        "--ls",
        str(ls),
        "--out",
        str(tmp_path / "move"),
    )
    assert res.returncode == 0, res.stderr
    text = ls.read_text()
    regex = _regex_positions(text)
    cell = fanuc.in_controller_world(m710)
    q0 = np.radians([float(v) for v in start])
    # P[1]: the start's TCP in the controller's world frame; P[2], P[3]: the --to points (base
    # frame, mm), which the world frame sees 565 mm lower, orientation the start's
    v0 = fanuc.pose_to_xyzwpr(cell.fk(q0))
    np.testing.assert_allclose(regex[1]["xyzwpr"], v0, atol=HALF_UNIT)
    for n, y in ((2, 200.0), (3, -250.0)):
        np.testing.assert_allclose(regex[n]["xyzwpr"][:3], [1300, y, 700 - 565], atol=HALF_UNIT)
        np.testing.assert_allclose(regex[n]["xyzwpr"][3:], v0[3:], atol=HALF_UNIT)
    assert all(regex[n]["config"] == fanuc.config_string(m710, q0) for n in regex)
    # the blend's CNT: 60 mm of the 0.5 · min(segment) mm a corner has
    p = np.array([v0[:3], [1300, 200, 135], [1300, -250, 135]])
    room = 0.5 * min(np.linalg.norm(p[1] - p[0]), np.linalg.norm(p[2] - p[1]))
    cnt = round(100 * 60 / room)
    assert 0 < cnt < 100
    assert _regex_motions(text) == [
        ("J", 1, "10%", "FINE"),
        ("L", 2, "250mm/sec", f"CNT{cnt}"),
        ("L", 3, "250mm/sec", "FINE"),
    ]
    # read back: the positions within the rounding, the configuration solved back to the joints
    program = fanuc.read_ls(ls)
    for n, entry in regex.items():
        assert program.positions[n].xyzwpr == tuple(entry["xyzwpr"])
        assert program.positions[n].config == entry["config"]
    q_back = program.q(m710, 1)
    assert fanuc.config_string(m710, q_back) == fanuc.config_string(m710, q0)
    T_base = program.pose(m710, 2)  # the base frame: the --to point as given
    np.testing.assert_allclose(T_base[:3, 3], [1.3, 0.2, 0.7], atol=1e-9)
    L = program.motions[1]
    assert (L.kind, L.speed, L.unit, L.termination, L.cnt) == ("L", 250.0, "mm/sec", "CNT", cnt)
    m = re.search(r"rounded to 0.001: joints within (\S+) deg, TCP within (\S+) mm", res.stdout)
    assert m is not None and float(m.group(2)) < 1e-3 and float(m.group(1)) < 1e-2
    # the start's joints, solved back from its rounded pose, are within the reported error
    # (printed to 2 digits) and it is no larger than the 3-decimal rounding makes it
    assert 0 < math.degrees(np.abs(q_back - q0).max()) <= float(m.group(1)) * 1.05


def test_a_tool_is_written_as_the_utool_it_stands_for(tmp_path: Path, m710: dhkin.Robot) -> None:
    tool = fanuc.xyzwpr_to_pose([10, -20, 250, 0, 30, 90])
    robot = m710.with_tool(tool)
    q = np.radians([[0, 10, -10, 0, -60, 0], [20, 15, -5, 10, -50, 30]])
    out = fanuc.write_ls(tmp_path / "tool_3.ls", robot, q, motion="linear", speed=0.1, utool=3)
    text = (tmp_path / "tool_3.ls").read_text()
    assert "! UTOOL 3: X 10.000 Y -20.000 Z 250.000 W 0.000 P 30.000 R 90.000 ;" in text
    assert "UTOOL_NUM=3 ;" in text
    regex = _regex_positions(text)
    np.testing.assert_allclose(
        regex[2]["xyzwpr"],
        fanuc.pose_to_xyzwpr(fanuc.in_controller_world(robot).fk(q[1])),
        atol=HALF_UNIT,
    )
    assert out.program.positions[2].utool == 3 and out.cnt == ()
    # the program's poses, in the base frame, are the TCP's (within the rounding)
    np.testing.assert_allclose(out.program.pose(robot, 2)[:3, 3], robot.fk(q[1])[:3, 3], atol=1e-6)


# ------------------------------------------------------------------ refusals
@pytest.mark.parametrize(
    ("name", "why"),
    [
        ("1abc.ls", "the name is '1ABC'"),
        ("my-prog.ls", "the name is 'MY-PROG'"),
        (f"{'A' * 37}.ls", "36 characters at most"),
        ("table5.txt", "a file name ending in .ls"),
    ],
)
def test_a_bad_program_name_is_refused(
    tmp_path: Path, paper: dhkin.Robot, name: str, why: str
) -> None:
    q = np.radians(TABLE5_DEG[:2])
    with pytest.raises(InvalidInputError, match=re.escape(why)) as info:
        fanuc.write_ls(tmp_path / name, paper, q, durations=[2.0])
    assert info.value.argument == "path" and not (tmp_path / name).exists()
    res = run_cli("plan", "--ls", str(tmp_path / name), "--out", str(tmp_path / "p"))
    assert res.returncode != 0 and "--ls" in res.stderr and not (tmp_path / "p").exists()


@pytest.mark.parametrize(
    ("argument", "value", "why"),
    [
        ("speed", "0.25", "a string is not a number"),
        ("speed", True, "booleans are not numbers here"),
        ("speed", [0.25], "shape is (1,)"),
        ("speed", 1e308, "from 0.0005 to 10 m/s"),
        ("blend", "0", "a string is not a number"),
        ("blend", True, "booleans are not numbers here"),
        ("approach", True, "booleans are not numbers here"),
        ("approach", 0.5, "1…100"),
        ("utool", 2.0, "a float, not a whole number"),
        ("cnt", np.bool_(True), "booleans are not numbers here"),
    ],
)
def test_a_programs_numbers_are_real_numbers_in_range(
    tmp_path: Path, m710: dhkin.Robot, argument: str, value: Any, why: str
) -> None:
    """Each number a program is written with passes the package's one number check: strings,
    booleans and arrays are refused with the argument named, not turned into ``True`` mm/s or a
    TypeError."""
    home = m710.configuration("home")
    q = np.stack([home, home + np.array([0.2, 0, 0, 0, 0, 0])])
    kwargs: dict[str, Any] = (
        {"motion": "linear", "speed": 0.25} if argument in ("speed", "blend") else
        {"durations": [1.0]}
    )  # fmt: skip
    kwargs[argument] = value
    path = tmp_path / "p.ls"
    with pytest.raises(InvalidInputError, match=re.escape(why)) as info:
        fanuc.write_ls(path, m710, q, **kwargs)
    assert info.value.argument == argument and not path.exists()


def test_numpy_numbers_are_written_as_the_numbers_they_hold(
    tmp_path: Path, m710: dhkin.Robot
) -> None:
    """A NumPy integer frame number and a NumPy float speed, read back by the regex reader."""
    home = m710.configuration("home")
    q = np.stack([home, home + np.array([0.2, 0, 0, 0, 0, 0])])
    path = tmp_path / "p.ls"
    out = fanuc.write_ls(path, m710, q, motion="linear", speed=np.float32(0.25),
                         utool=np.int64(3))  # fmt: skip
    text = path.read_text()
    assert all(entry["UT"] == 3 for entry in _regex_positions(text).values())
    assert [m[2] for m in _regex_motions(text)][1:] == ["250mm/sec"]
    assert out.speed_error == 0.25 - float(np.float32(0.25))  # float32's 0.25 is exact: 0
    # whole mm/s: a speed that rounds is reported, as written less given
    out = fanuc.write_ls(path, m710, q, motion="linear", speed=0.0006)
    assert [m[2] for m in _regex_motions(path.read_text())][1:] == ["1mm/sec"]
    assert out.speed_error == pytest.approx(0.0004, abs=1e-15)
    res = run_cli("move", "--to", "1166", "0", "1400", "--speed", "0.6", "--ls", str(path),
                  "--out", str(tmp_path / "m"), "--rate", "1")  # fmt: skip
    assert res.returncode == 0 and "speed 1 mm/s for the 0.6 planned" in res.stdout


def test_move_refuses_a_speed_its_program_cannot_hold_before_planning(tmp_path: Path) -> None:
    """``dhkin move --ls`` at more than the fastest speed an L line is written with: refused
    before the move is planned, in the option's own unit, nothing written."""
    out, ls = tmp_path / "m", tmp_path / "fast.ls"
    for speed in ("12000", "0.4"):  # [mm/s] above and below what an L line holds
        res = run_cli("move", "--to", "1300", "0", "700", "--speed", speed, "--ls", str(ls),
                      "--out", str(out))  # fmt: skip
        assert res.returncode == 2 and res.stdout == ""
        assert res.stderr == (
            f"dhkin: error: --speed: got {float(speed)!r}, expected with --ls, a TCP speed from "
            "0.5 to 10000 mm/s\n"
        )
        assert not out.exists() and not ls.exists()
    # without --ls the speed is the planner's to reach or refuse (the joints' limits decide)
    res = run_cli("move", "--to", "1300", "0", "700", "--speed", "12000", "--out", str(out))
    assert res.returncode == 0, res.stderr


def test_a_program_of_the_time_optimal_plan_has_its_times(tmp_path: Path,
                                                          paper: dhkin.Robot) -> None:  # fmt: skip
    """``dhkin plan --method time_optimal_353 --ls``: the J lines carry that plan's times at the
    waypoints (rounded up to 0.01 s), not ``--durations``, which the plan ignores. Checked by
    the regex reader against the plan computed here and by ``check-ls``, whose own model of
    each line holds them; the fastest plan, which passes its vias moving, writes the given
    durations and says why."""
    from dhkin.traj import time_optimal_353

    ls = tmp_path / "to.ls"
    res = run_cli("plan", "--method", "time_optimal_353", "--durations", "1", "--ls", str(ls),
                  "--no-plots", "--out", str(tmp_path / "p"))  # fmt: skip
    assert res.returncode == 0, res.stderr
    w = np.radians(TABLE5_DEG)
    plan = time_optimal_353(w, paper.limits())
    q = plan.evaluate(plan.breakpoints)
    at = [float(plan.breakpoints[np.abs(q - p).max(axis=1).argmin()]) for p in w]
    want = [f"{math.ceil(round(d / 0.01, 6)) * 0.01:.2f}sec" for d in np.diff(at)]
    assert [m[2] for m in _regex_motions(ls.read_text())][1:] == want
    assert "the time_optimal_353 plan's times at the waypoints" in res.stdout
    check = run_cli("check-ls", str(ls), "--robot", "m710ic50_paper")
    assert check.returncode == 0 and "every position, motion and limit holds" in check.stdout
    res = run_cli("plan", "--method", "fastest", "--ls", str(tmp_path / "f.ls"), "--no-plots",
                  "--out", str(tmp_path / "f"))  # fmt: skip
    assert res.returncode == 0, res.stderr
    assert "the given durations (--durations); a J line's time cannot carry" in res.stdout
    assert [m[2] for m in _regex_motions((tmp_path / "f.ls").read_text())][1:] == ["2.00sec"] * 3


def test_a_robot_without_fanuc_conventions_is_refused(tmp_path: Path) -> None:
    ur5 = dhkin.load("ur5")
    with pytest.raises(UnsupportedRobotError):
        fanuc.write_ls(tmp_path / "ur.ls", ur5, np.zeros((2, 6)), durations=[1.0])


def _written(tmp_path: Path, paper: dhkin.Robot) -> tuple[Path, list[str]]:
    path = tmp_path / "base.ls"
    fanuc.write_ls(path, paper, np.radians(TABLE5_DEG), durations=TABLE5_DURATIONS)
    return path, path.read_text().splitlines()


def _line_of(lines: list[str], start: str) -> int:
    return next(i for i, line in enumerate(lines) if line.strip().startswith(start))


@pytest.mark.parametrize(
    ("find", "replace", "message"),
    [
        ("7:J P[2]", "   7:J P[2] fast CNT100 ;", "expected a motion line"),
        ("7:J P[2]", "   7:C P[2] 2.00sec CNT100 ;", "C and A motions are not modelled"),
        ("7:J P[2]", "   7:J P[2] 2.00sec CNT150 ;", "CNT150 is above CNT100"),
        ("7:J P[2]", "   7:J P[9] 2.00sec CNT100 ;", "a position given in /POS"),
        ("J4=", "\tJ4=    0.000 deg,\tQ =   1.000 mm,", "unknown field 'Q =   1.000 mm'"),
        ("GP1:", "   GP2:", "only group 1"),
        ("UF : 0", "\tUF : 0,", "UF and UT are both needed"),
        ("/POS", "/FOO", "an unknown section"),
    ],
)
def test_unknown_or_malformed_constructs_are_refused_with_file_and_line(
    tmp_path: Path, paper: dhkin.Robot, find: str, replace: str, message: str
) -> None:
    path, lines = _written(tmp_path, paper)
    i = _line_of(lines, find)
    lines[i] = replace
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(InvalidInputError, match=re.escape(message)) as info:
        fanuc.read_ls(path)
    line = info.value.argument.rpartition("line ")[2]
    assert info.value.argument.startswith(f"{path}, line ")
    # the line named is the one changed (or, in /POS, where its position starts)
    assert int(line) == i + 1 or lines[int(line) - 1].startswith("P[")


def test_a_position_not_closed_and_a_missing_end_are_refused(
    tmp_path: Path, paper: dhkin.Robot
) -> None:
    path, lines = _written(tmp_path, paper)
    path.write_text("\n".join([*lines[:-2], "/END"]) + "\n")  # drop the last "};"
    with pytest.raises(InvalidInputError, match=r"line \d+: .*P\[4\] is not closed"):
        fanuc.read_ls(path)
    path.write_text("\n".join(lines[:-1]) + "\n")
    with pytest.raises(InvalidInputError, match="a /END section"):
        fanuc.read_ls(path)
    with pytest.raises(InvalidInputError, match="path: .*a readable .ls file"):
        fanuc.read_ls(tmp_path / "none.ls")


# ------------------------------------------------------------------ what is not modelled is kept
CONTROLLER_STYLE = """\
/PROG  PICK_1\tMacro
/ATTR
OWNER\t\t= MNEDITOR;
COMMENT\t\t= "pick";
LINE_COUNT\t= 9;
TCD:  STACK_SIZE\t= 0,
      TASK_PRIORITY\t= 50;
DEFAULT_GROUP\t= 1,*,*,*,*;
/MN
   1:  UTOOL_NUM=2 ;
   2:J P[1:home] 100% CNT0 ACC100    ;
   3:  DO[101]=ON ;
   4:  WAIT   0.50(sec) ;
   5:L P[2] 2000mm/sec CNT100 Wjnt    ;
   6:  R[3:count]=R[3:count]+1    ;
   7:  CALL GRIP_CLOSE    ;
   8:L PR[5] R[1]mm/sec FINE    ;
   9:  ! done ;
/POS
P[1:"home"]{
   GP1:
\tUF : 0, UT : 2,
\tJ1=     0.000 deg,\tJ2=     0.000 deg,\tJ3=     0.000 deg,
\tJ4=     0.000 deg,\tJ5=   -90.000 deg,\tJ6=     0.000 deg
};
P[2]{
   GP1:
\tUF : 0, UT : 2,\t\tCONFIG : 'N U T, 0, 0, 0',
\tX =  1230.365  mm,\tY =   -88.208  mm,\tZ =   676.258  mm,
\tW =   177.600 deg,\tP =     2.907 deg,\tR =    50.828 deg
};
/END
"""


def test_instructions_it_does_not_model_are_kept_in_order(
    tmp_path: Path, m710: dhkin.Robot
) -> None:
    path = tmp_path / "pick_1.ls"
    path.write_text(CONTROLLER_STYLE)
    program = fanuc.read_ls(path)
    assert program.name == "PICK_1" and program.attributes["COMMENT"] == '"pick"'
    assert program.attributes["TCD"].startswith("STACK_SIZE")
    assert [(i.number, i.text) for i in program.unmodelled] == [
        (1, "UTOOL_NUM=2"),
        (3, "DO[101]=ON"),
        (4, "WAIT   0.50(sec)"),
        (6, "R[3:count]=R[3:count]+1"),
        (7, "CALL GRIP_CLOSE"),
        (9, "! done"),
    ]
    assert [b.number for b in program.body] == list(range(1, 10))  # nothing dropped
    j, lin, reg = program.motions
    assert (j.position, j.speed, j.unit, j.cnt, j.options) == (1, 100.0, "%", 0, "ACC100")
    assert (lin.speed, lin.unit, lin.options) == (2000.0, "mm/sec", "Wjnt")
    assert reg.register and reg.position == 5 and reg.speed is None and reg.unit == "mm/sec"
    assert reg.speed_text == "R[1]mm/sec" and reg.termination == "FINE"
    home = program.positions[1]
    assert home.comment == "home" and home.utool == 2 and home.joints == (0, 0, 0, 0, -90, 0)
    np.testing.assert_allclose(program.q(m710, 1), m710.configuration("home"), atol=1e-12)
    # a Cartesian position back in dhkin's terms: solved for its CONFIG, FK gives its pose
    q2 = program.q(m710, 2)
    assert fanuc.config_string(m710, q2) == "N U T, 0, 0, 0"
    written = program.positions[2].xyzwpr
    assert written is not None
    seen = fanuc.pose_to_xyzwpr(fanuc.in_controller_world(m710).fk(q2))
    np.testing.assert_allclose(seen, np.array(written), atol=1e-9)
