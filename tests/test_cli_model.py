"""The fk and urdf commands on robot files that are wrong, strange or small."""

from __future__ import annotations

from pathlib import Path

import pytest

from conftest import M710_DIR
from conftest import run_cli as run

ONE_JOINT = """
[robot]
name = "arm1"
convention = "standard"
[[joint]]
alpha = 0
a = 0.5
d = 0.2
lower = -3
upper = 3
"""


@pytest.mark.parametrize("radius", ["nan", "-1", "0"])
def test_urdf_refuses_a_bad_link_radius(tmp_path: Path, radius: str) -> None:
    out = tmp_path / "robot.urdf"
    result = run("urdf", str(M710_DIR / "dh.toml"), "-o", str(out),
                 f"--link-radius={radius}")  # fmt: skip
    assert result.returncode == 2
    assert result.stderr.startswith(
        f"dhkin: error: argument --link-radius: got {radius!r}, "
        "expected a finite radius >= 1e-06 [m]"
    )
    assert len(result.stderr.splitlines()) == 1 and not out.exists()


def test_urdf_names_a_typo_in_the_table(tmp_path: Path) -> None:
    table = tmp_path / "t.toml"
    table.write_text(ONE_JOINT.replace("d = 0.2", "d = 0.2\ntheta_ofset = 1"))
    result = run("urdf", str(table))
    assert result.returncode == 2 and result.stdout == ""
    assert (
        "joint[0].theta_ofset" in result.stderr and "did you mean 'theta_offset'" in result.stderr
    )


def test_fk_of_a_one_joint_robot_reports_its_singularities(tmp_path: Path) -> None:
    table = tmp_path / "arm1.toml"
    table.write_text(ONE_JOINT)
    result = run("fk", "--robot", str(table), "--rad", "0", "--json")
    assert result.returncode == 0, result.stderr  # the (6,) Jacobian crashed the report
    assert '"manipulability": 1.118033988749895' in result.stdout  # |(0.5, 0, 0) × z, z| = √1.25
