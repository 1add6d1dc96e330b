"""Joint limits on the command line: ``--velocity`` / ``--acceleration`` / ``--jerk`` for a robot
whose file lacks them, what a user is told when one is missing, and where ``move`` starts and
ends. Run in-process through ``dhkin.cli.main``."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

import dhkin
from conftest import M710_DIR
from dhkin import cli
from dhkin.cli import _limits
from dhkin.errors import InvalidInputError, MissingLimitError

UR5_JOINTS = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint",
              "wrist_2_joint", "wrist_3_joint")  # fmt: skip


def _run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    status = cli.main(list(argv))
    captured = capsys.readouterr()
    return status, captured.out, captured.err


@pytest.fixture
def three(tmp_path: Path) -> Path:
    path = tmp_path / "three.csv"
    path.write_text("0,-90,90,-90,-90,0\n40,-70,80,-100,-90,30\n80,-90,100,-80,-90,60\n")
    return path


def test_fastest_on_a_urdf_robot_names_the_missing_limits_and_the_flags(
    tmp_path: Path, three: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """It said ``trajectories: got [], expected one or more trajectories``."""
    status, out, err = _run(capsys, "plan", "--robot", "ur5", "--method", "fastest",
                            "--waypoints", str(three), "--out", str(tmp_path / "o"))  # fmt: skip
    assert status == cli.EXIT_BAD_INPUT and out == ""
    assert err.count("\n") == 1 and "trajectories" not in err
    assert err.startswith("dhkin: error: --method fastest (the fastest jerk-limited plan) needs "
                          "velocity, acceleration and jerk limits, and ur5 gives no acceleration "
                          "and no jerk limit for J1 (shoulder_pan_joint), ")  # fmt: skip
    for k, name in enumerate(UR5_JOINTS, start=1):
        assert f"J{k} ({name})" in err
    assert "--acceleration A --jerk J [deg/s^2, deg/s^3]" in err
    assert "one value for all joints or 6, one per joint" in err
    assert "dhkin.limits.JointLimits" in err
    assert not (tmp_path / "o").exists()  # refused before anything was made


def test_the_default_plan_says_why_fastest_is_left_out(
    tmp_path: Path, three: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    status, out, err = _run(capsys, "plan", "--robot", "ur5", "--waypoints", str(three),
                            "--rate", "10", "--out", str(tmp_path / "o"), "--no-plots")  # fmt: skip
    assert status == 0, err
    assert "  fastest: not planned: it needs velocity, acceleration and jerk limits" in out
    assert "  time_optimal_353: not planned: the 3-5-3 needs exactly 4 waypoints" in out
    assert "velocity: given, acceleration: not given, jerk: not given" in out
    assert {p.name for p in (tmp_path / "o").glob("*_at_limits.json")} == {
        "cubic_at_limits.json", "quintic_at_limits.json"}  # fmt: skip


def test_limits_given_in_degrees_bind_the_time_scaled_plan(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A 50 deg/s^2 acceleration limit for every joint, and speeds and jerks too high to bind:
    the time-scaled cubic, read back from its JSON and sampled here, peaks at 50 deg/s^2."""
    status, out, err = _run(capsys, "plan", "--no-plots", "--method", "cubic", "--velocity", "1000",
                            "--acceleration", "50", "--jerk", "1e6", "--rate", "10",
                            "--out", str(tmp_path / "o"))  # fmt: skip
    assert status == 0, err
    assert (
        "velocity: given on the command line, overriding the robot's given values, "
        "acceleration: given on the command line, overriding the robot's assumed values, "
        "jerk: given on the command line, overriding the robot's assumed values"
    ) in out
    data = json.loads((tmp_path / "o" / "cubic_at_limits.json").read_text())
    b, c = np.array(data["breakpoints"]), np.array(data["coefficients"])
    # the second derivative of each segment's polynomial, at its ends and densely inside
    peak = 0.0
    for k in range(len(c)):
        tau = np.linspace(0.0, b[k + 1] - b[k], 2001)
        acc = sum(i * (i - 1) * c[k, i][None, :] * tau[:, None] ** (i - 2)
                  for i in range(2, c.shape[1]))  # fmt: skip
        peak = max(peak, float(np.abs(acc).max()))
    assert peak == pytest.approx(50.0 * math.pi / 180.0, rel=1e-9)


def test_one_limit_per_joint(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    args = ["plan", "--no-plots", "--method", "cubic", "--rate", "10", "--out", str(tmp_path / "o")]
    status, out, err = _run(capsys, *args, "--acceleration", "10", "20", "30", "40", "50", "60")
    assert status == 0, err
    assert "acceleration: given on the command line" in out


@pytest.mark.parametrize(
    ("flag", "values"),
    [("--acceleration", ["1", "2"]), ("--acceleration", ["0"]), ("--jerk", ["-5"]),
     ("--velocity", ["nan"]), ("--velocity", ["inf"]), ("--jerk", ["fast"]),
     ("--acceleration", ["1"] * 7)],
)  # fmt: skip
def test_bad_limits_are_refused_naming_the_flag_and_its_unit(
    flag: str, values: list[str], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    unit = {"--velocity": "deg/s", "--acceleration": "deg/s^2", "--jerk": "deg/s^3"}[flag]
    for command in (["plan", "--method", "cubic"], ["move", "--to", "1500", "0", "1000"]):
        status, _, err = _run(capsys, *command, flag, *values, "--out", str(tmp_path / "o"))
        assert status == cli.EXIT_BAD_INPUT
        assert err.startswith(f"dhkin: error: {flag}: got {values!r}, expected one ")
        assert f"or 6 (one per joint), finite and > 0 [{unit}]" in err


def test_a_limit_missing_for_one_joint_is_named(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A user's table that gives no acceleration for J3 only: the message names J3 alone."""
    text = (M710_DIR / "dh.toml").read_text().replace('name = "m710ic50_paper"', 'name = "mine"')
    blocks = text.split("[[joint]]")
    blocks[3] = re.sub(r"^acceleration = .*\n", "", blocks[3], count=1, flags=re.M)
    table = tmp_path / "mine.toml"
    table.write_text("[[joint]]".join(blocks))
    assert (
        np.isnan(dhkin.load(table).dh.acceleration).tolist() == [False, False, True] + [False] * 3
    )
    status, _, err = _run(capsys, "plan", "--robot", str(table), "--method", "fastest",
                          "--out", str(tmp_path / "o"), "--no-plots")  # fmt: skip
    assert status == cli.EXIT_BAD_INPUT
    assert "mine gives no acceleration limit for J3: give them with --acceleration A" in err
    status, out, err = _run(
        capsys,
        "plan",
        "--no-plots",
        "--robot",
        str(table),
        "--method",
        "fastest",
        "--acceleration",
        "400",
        "--rate",
        "10",
        "--out",
        str(tmp_path / "o"),
    )
    assert status == 0, err
    assert "acceleration: given on the command line" in out  # the robot gave none usable


def test_missing_limit_error_carries_what_is_missing() -> None:
    exc = MissingLimitError("ur5", {"acceleration": ("J1", "J2"), "jerk": ("J1", "J2")},
                            "move", "give them", "--acceleration",
                            ("velocity", "acceleration", "jerk"))  # fmt: skip
    assert isinstance(exc, InvalidInputError)
    assert exc.argument == "--acceleration" and exc.robot == "ur5"
    assert exc.missing == {"acceleration": ("J1", "J2"), "jerk": ("J1", "J2")}
    assert str(exc) == ("move needs velocity, acceleration and jerk limits, and ur5 gives no "
                        "acceleration and no jerk limit for J1, J2: give them")  # fmt: skip
    apart = MissingLimitError("r", {"velocity": ("J3",), "jerk": ("J1",)}, "x", "y")
    assert str(apart) == ("x needs velocity and jerk limits, and r gives no velocity limit for "
                          "J3; no jerk limit for J1: y")  # fmt: skip


UR5_START = ["10", "-100", "80", "-70", "-90", "20"]  # deg, away from its singularities


def test_move_of_a_urdf_robot_takes_its_limits_on_the_command_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], ur5: dhkin.Robot
) -> None:
    q0 = np.radians([float(v) for v in UR5_START])
    x, y, z = ur5.fk(q0)[:3, 3] * 1000.0 + [0.0, 50.0, -50.0]
    move = ["move", "--robot", "ur5", "--start", *UR5_START, "--to", f"{x}", f"{y}", f"{z}",
            "--speed", "200", "--out", str(tmp_path / "m")]  # fmt: skip
    status, _, err = _run(capsys, *move)
    assert status == cli.EXIT_BAD_INPUT
    assert err.startswith("dhkin: error: move needs velocity and acceleration limits, and ur5 "
                          "gives no acceleration limit for J1 (shoulder_pan_joint), ")  # fmt: skip
    assert "give them with --acceleration A [deg/s^2]" in err
    status, out, err = _run(capsys, *move, "--acceleration", "200", "--jerk", "2000")
    assert status == 0, err
    assert "joint limits: within" in out
    assert ("  limits: velocity: given, acceleration: given on the command line, jerk: given on "
            "the command line") in out  # fmt: skip
    assert "the end is 0.000 mm from the last --to point" in out
    assert "controller" not in out  # no controller section: the base frame only
    start = next(line for line in out.splitlines() if line.startswith("start"))
    assert start.startswith("start  tool0 in the base frame: x ")


def test_move_prints_where_the_tip_starts_and_ends_in_both_frames(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A target meant in the controller's world frame but sent without ``--controller``: the
    report shows the end 565 mm below where the controller would put it, in both terms."""
    robot = dhkin.load("m710ic50")
    status, out, err = _run(capsys, "move", "--robot", "m710ic50", "--to", "1500", "0", "1000",
                            "--out", str(tmp_path / "m"))  # fmt: skip
    assert status == 0, err
    lines = out.splitlines()
    assert lines[0] == ("FANUC M-710iC/50 (m710ic50): flange move, --to points in the base frame "
                        "[mm] (--controller: in the controller's world frame)")  # fmt: skip
    end = lines.index(next(line for line in lines if line.startswith("end")))
    assert lines[end].startswith("end    flange in the base frame: x 1500.000  y 0.000  "
                                 "z 1000.000 mm")  # fmt: skip
    z_world = 1000.0 - 1000.0 * fanuc_world_height(robot)
    assert f"controller: X 1500.000  Y 0.000  Z {z_world:.3f} mm" in lines[end + 2]
    assert "configuration N U T, 0, 0, 0" in lines[end + 2]


def fanuc_world_height(robot: dhkin.Robot) -> float:
    """The controller's world frame above the base [m], from the robot file's own numbers."""
    from dhkin import fanuc

    return float(fanuc.world_frame(robot)[2, 3])


def test_the_guide_builds_in_python_the_limits_the_flags_give() -> None:
    """The Python block of the command-line guide and ``--acceleration 300 300 400 600 600 600
    --jerk 4000`` on the UR5: the same limits, as the plans use them."""
    text = (Path(__file__).parents[1] / "docs" / "guide" / "cli.md").read_text()
    blocks = re.findall(r"^```python\n(.*?)^```", text, re.S | re.M)
    assert len(blocks) == 1
    namespace: dict[str, object] = {}
    exec(compile(blocks[0], "cli.md", "exec"), namespace)
    guide = namespace["limits"]
    args = cli.build_parser().parse_args(
        ["plan", "--robot", "ur5", "--acceleration", "300", "300", "400", "600", "600", "600",
         "--jerk", "4000"]
    )  # fmt: skip
    flags, _ = _limits._joint_limits(args, dhkin.load("ur5"))
    for name in ("velocity", "acceleration", "jerk", "lower", "upper"):
        np.testing.assert_allclose(getattr(flags, name), getattr(guide, name), rtol=1e-15)
