"""The CSV of a FANUC robot's plan or move carries the controller's view beside the model's joint
angles: J1..J6 as the controller counts them (J3 from the horizontal) and the TCP pose in its
world frame as X Y Z W P R. Checked independently: the controller's values recomputed from the
joint columns with the documented formulas, the robot file read with tomllib, the pose from
Pinocchio's forward kinematics and the rotation rebuilt as ``Rz(R) · Ry(P) · Rx(W)``."""

from __future__ import annotations

import csv
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import dhkin
from conftest import run_cli
from dhkin.errors import InvalidInputError
from dhkin.traj import hybrid_353

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

ROBOTS = Path(dhkin.__file__).parent / "robots"
CONTROLLER = ["J1_ctrl_deg", "J2_ctrl_deg", "J3_ctrl_deg", "J4_ctrl_deg", "J5_ctrl_deg",
              "J6_ctrl_deg", "X_ctrl_world_mm", "Y_ctrl_world_mm", "Z_ctrl_world_mm",
              "W_ctrl_world_deg", "P_ctrl_world_deg", "R_ctrl_world_deg"]  # fmt: skip
TABLE5 = np.radians(
    [[0, 90, 0, 0, 90, 0], [45, 60, -20, 0, 40, 120], [0, 110, -40, 0, -110, 240],
     [0, 90, -10, 0, -100, 360]]
)  # fmt: skip


def _read(path: Path) -> tuple[list[str], np.ndarray]:
    with path.open(newline="") as handle:
        rows = list(csv.reader(handle))
    return rows[0], np.array(rows[1:], dtype=float)


def _rot(axis: int, angle: np.ndarray) -> np.ndarray:
    """Rotations about the fixed x (0), y (1) or z (2) axis by ``angle`` [rad], ``(k, 3, 3)``."""
    c, s = np.cos(angle), np.sin(angle)
    R = np.zeros((len(angle), 3, 3))
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    R[:, axis, axis] = 1.0
    R[:, i, i], R[:, j, j], R[:, i, j], R[:, j, i] = c, c, -s, s
    return R


def expected_controller(name: str, q_deg: np.ndarray, tool: np.ndarray | None = None,
                        ) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """The controller's joints [deg] and the TCP pose in its world frame (``(k, 4, 4)`` [m]) of
    the model joints ``q_deg``, from the robot file's ``[controller]`` and Pinocchio."""
    c = tomllib.loads((ROBOTS / name / "dh.toml").read_text())["controller"]
    a = np.array(c["axis_sign"]) * (q_deg - np.array(c["axis_zero"]))
    assert c["j2_j3_interaction"] and c["world_rpy"] == [0, 0, 0]
    a[:, 2] -= a[:, 1]  # the J2/J3 interaction: J3 from the horizontal
    robot = dhkin.load(name)
    model = robot.model
    data = model.createData()
    fid = model.getFrameId("flange")
    T = np.empty((len(q_deg), 4, 4))
    for k, q in enumerate(np.radians(q_deg)):
        pin.forwardKinematics(model, data, q)
        T[k] = pin.updateFramePlacement(model, data, fid).homogeneous
    T[:, :3, 3] -= np.array(c["world_xyz"]) / 1000.0  # the world frame: axes parallel
    return a, T if tool is None else T @ tool


def check_columns(header: list[str], rows: np.ndarray, name: str,
                  tool: np.ndarray | None = None) -> float:  # fmt: skip
    """The controller columns of a CSV against :func:`expected_controller`; the worst position
    error [mm]."""
    assert header[25:] == CONTROLLER and len(header) == 37
    joints, T = expected_controller(name, rows[:, 1:7], tool)
    ctrl = rows[:, 25:]
    np.testing.assert_allclose(ctrl[:, :6], joints, rtol=0, atol=1e-9)
    np.testing.assert_allclose(ctrl[:, 6:9], T[:, :3, 3] * 1000.0, rtol=0, atol=1e-7)
    w, p, r = np.radians(ctrl[:, 9:].T)
    assert np.all(np.abs(ctrl[:, 10]) <= 90.0) and np.all(np.abs(ctrl[:, [9, 11]]) <= 180.0)
    R = _rot(2, r) @ _rot(1, p) @ _rot(0, w)  # the pendant's W P R: fixed x, then y, then z
    np.testing.assert_allclose(R, T[:, :3, :3], rtol=0, atol=1e-9)
    return float(np.abs(ctrl[:, 6:9] - T[:, :3, 3] * 1000.0).max())


def test_plan_csv_has_the_controller_s_columns_after_the_joints(tmp_path: Path) -> None:
    out = tmp_path / "o"
    result = run_cli(
        "plan", "--no-plots", "--method", "hybrid_353", "--rate", "50", "--out", str(out)
    )
    assert result.returncode == 0, result.stderr
    for file in ("hybrid_353.csv", "hybrid_353_at_limits.csv"):
        header, rows = _read(out / file)
        assert header[:2] == ["t [s]", "J1 position [deg]"] and header[24] == "J6 jerk [deg/s^3]"
        check_columns(header, rows, "m710ic50_paper")
    # the columns of the joints as before: the file without the robot is their prefix
    plain = (
        hybrid_353(TABLE5, [2.0, 2.0, 2.0])
        .with_joint_names(dhkin.load("m710ic50_paper").joint_names)
        .to_csv(tmp_path / "plain.csv", 50, "deg")
    )
    before = [line.split(",") for line in plain.read_text().splitlines()]
    after = [line.split(",") for line in (out / "hybrid_353.csv").read_text().splitlines()]
    assert [row[:25] for row in after] == before


def test_move_csv_has_the_controller_s_view_of_the_tcp(tmp_path: Path) -> None:
    out = tmp_path / "m"
    result = run_cli("move", "--to", "1166", "403", "1425", "--to", "1166", "0", "1300",
                     "--blend", "40", "--tool", "0", "0", "200", "0", "0", "0",
                     "--out", str(out))  # fmt: skip
    assert result.returncode == 0, result.stderr
    header, rows = _read(out / "move.csv")
    tool = np.eye(4)
    tool[2, 3] = 0.2
    assert check_columns(header, rows, "m710ic50", tool) < 1e-7
    # at the end, the TCP is at the last --to point (in the base frame: 565 mm below the world)
    np.testing.assert_allclose(rows[-1, 31:34], [1166, 0, 1300 - 565], atol=1e-3)


def test_a_robot_without_fanuc_conventions_keeps_the_joint_columns_only(tmp_path: Path) -> None:
    ur5 = dhkin.load("ur5")
    traj = hybrid_353(np.zeros((4, 6)) + np.arange(4)[:, None] * 0.1, [1.0, 1.0, 1.0])
    header, _ = _read(traj.to_csv(tmp_path / "u.csv", 10, robot=ur5))
    assert len(header) == 25 and not any("ctrl" in h for h in header)
    result = run_cli("plan", "--no-plots", "--robot", "ur5", "--method", "cubic",
                     "--velocity", "90", "--waypoints", "table5", "--out",
                     str(tmp_path / "p"))  # fmt: skip
    assert result.returncode == 0, result.stderr
    header, _ = _read(tmp_path / "p" / "cubic.csv")
    assert len(header) == 25


@pytest.mark.parametrize(("robot", "why"), [("nope", "a dhkin Robot"), (3, "a dhkin Robot")])
def test_to_csv_refuses_what_is_no_robot(tmp_path: Path, robot: object, why: str) -> None:
    traj = hybrid_353(TABLE5, [2.0, 2.0, 2.0])
    with pytest.raises(InvalidInputError, match=f"^robot: got .*expected {why}"):
        traj.to_csv(tmp_path / "x.csv", robot=robot)
    assert not (tmp_path / "x.csv").exists()


def test_to_csv_refuses_a_robot_of_other_joints(tmp_path: Path) -> None:
    traj = hybrid_353(TABLE5[:, :5], [2.0, 2.0, 2.0])
    with pytest.raises(InvalidInputError, match="^robot: got 'm710ic50', expected a robot of 5 "):
        traj.to_csv(tmp_path / "x.csv", robot=dhkin.load("m710ic50"))
