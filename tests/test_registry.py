"""load(): names, files, and the errors for everything else."""

from __future__ import annotations

import shutil
from pathlib import Path

import example_robot_data
import numpy as np
import pinocchio as pin
import pytest

import dhkin
from conftest import M710_DIR, assert_pose_close, random_q


def test_known_names() -> None:
    assert dhkin.robot_names() == ("m710ic50", "ur5", "panda")


def test_unknown_name_lists_the_known_ones() -> None:
    with pytest.raises(
        dhkin.UnknownRobotError, match="unknown robot 'm710'; known robots are m710ic50, ur5, panda"
    ) as info:
        dhkin.load("m710")
    assert info.value.known == ("m710ic50", "ur5", "panda")
    assert isinstance(info.value, dhkin.DhkinError) and isinstance(info.value, LookupError)


def test_bad_argument_types() -> None:
    with pytest.raises(dhkin.InvalidInputError, match="name_or_path: got 42"):
        dhkin.load(42)  # type: ignore[arg-type]


def test_load_from_table_and_urdf_paths(tmp_path: Path, m710: dhkin.Robot) -> None:
    shutil.copy(M710_DIR / "dh.toml", tmp_path / "mine.toml")
    shutil.copy(M710_DIR / "m710ic50.urdf", tmp_path / "mine.urdf")
    from_table = dhkin.load(tmp_path / "mine.toml")
    from_urdf = dhkin.load(str(tmp_path / "mine.urdf"))
    assert from_urdf.tip_frame == "flange" and from_urdf.dh is None
    for q in random_q(m710, 20, seed=20):
        assert_pose_close(from_table.fk(q), m710.fk(q))
        assert_pose_close(from_urdf.fk(q), m710.fk(q))
    (tmp_path / "x.txt").write_text("hello")
    with pytest.raises(dhkin.DHTableError, match=r"expected a \.toml D-H table or a \.urdf file"):
        dhkin.load(tmp_path / "x.txt")
    (tmp_path / "broken.urdf").write_text("<robot name='x'><link></robot>")
    with pytest.raises(dhkin.InvalidInputError, match="a URDF that Pinocchio can parse"):
        dhkin.load(tmp_path / "broken.urdf")


def test_panda_reduction_keeps_the_arm_kinematics(panda: dhkin.Robot) -> None:
    """The 7-joint Panda equals example-robot-data's 9-joint model with the fingers held."""
    full = example_robot_data.load("panda")
    data = full.model.createData()
    fid = full.model.getFrameId("panda_hand_tcp")
    fingers = np.array(full.q0)[7:]
    for q in random_q(panda, 20, seed=21):
        pin.framesForwardKinematics(full.model, data, np.concatenate([q, fingers]))
        assert_pose_close(panda.fk(q), data.oMf[fid].homogeneous)
