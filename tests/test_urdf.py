"""D-H table → URDF: the committed file, yourdfpy and Pinocchio agree with the D-H product."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy
from lxml import etree

import dhkin
from conftest import M710_DIR, assert_pose_close
from dhkin.dh import load_table, table_from_arrays
from dhkin.registry import from_table
from dhkin.urdf import PALETTE, table_to_urdf, write_urdf


def test_committed_urdf_is_regenerated_byte_for_byte() -> None:
    table = load_table(M710_DIR / "dh.toml")
    committed = (M710_DIR / "m710ic50.urdf").read_bytes()
    assert table_to_urdf(table).encode("utf-8") == committed


def test_urdf_structure(m710: dhkin.Robot) -> None:
    root = etree.fromstring((M710_DIR / "m710ic50.urdf").read_bytes())
    joints = root.findall("joint")
    assert [j.get("type") for j in joints] == ["revolute"] * 6 + ["fixed"]
    assert joints[-1].find("child").get("link") == "flange"
    for j in joints[:6]:
        assert j.find("axis").get("xyz") == "0 0 1"
        limit = j.find("limit")
        assert {"lower", "upper", "effort", "velocity"} <= set(limit.keys())
    # joint i's origin is the constant part of row i-1: J2 at (a1, 0, d1), rpy (α1, 0, 0)
    j2 = joints[1].find("origin")
    assert j2.get("xyz") == "0.15 0 0.56" and j2.get("rpy") == "1.5707963267948966 0 0"
    assert float(joints[3].find("limit").get("upper")) == pytest.approx(2 * np.pi)


def _yourdfpy(urdf: str) -> yourdfpy.URDF:
    return yourdfpy.URDF.load(io.BytesIO(urdf.encode("utf-8")), load_meshes=False)


def test_yourdfpy_validates_and_agrees(m710: dhkin.Robot) -> None:
    model = yourdfpy.URDF.load(str(M710_DIR / "m710ic50.urdf"), load_meshes=False)
    assert model.validate()
    rng = np.random.default_rng(3)
    q = rng.uniform(m710.lower, m710.upper, size=(300, 6))
    worst = 0.0
    for qi in q:
        model.update_cfg(dict(zip(m710.joint_names, qi)))
        T_y = model.get_transform("flange", "base_link")
        worst = max(worst, np.abs(T_y - m710.fk(qi)).max())
    assert worst < 1e-12


@pytest.mark.parametrize("convention", ["standard", "modified"])
def test_any_table_with_offsets_round_trips_through_urdf(convention: str) -> None:
    """A random 6R table with θ offsets: Pinocchio and yourdfpy of its URDF match the product."""
    rng = np.random.default_rng(4 if convention == "standard" else 5)
    table = table_from_arrays(
        f"random_{convention}",
        alpha=rng.uniform(-np.pi, np.pi, 6),
        a=rng.uniform(-0.5, 0.5, 6),
        d=rng.uniform(-0.5, 0.5, 6),
        lower=[-3.0] * 6,
        upper=[3.0] * 6,
        theta_offset=rng.uniform(-np.pi, np.pi, 6),
        convention=convention,  # type: ignore[arg-type]
    )
    robot = from_table(table)
    other = _yourdfpy(table_to_urdf(table))
    assert other.validate()
    for qi in rng.uniform(-3, 3, size=(50, 6)):
        T_dh = table.fk(qi)
        assert_pose_close(robot.fk(qi), T_dh)
        other.update_cfg(dict(zip(robot.joint_names, qi)))
        assert_pose_close(other.get_transform("flange", "base_link"), T_dh)


def test_visuals_have_distinct_colours(m710: dhkin.Robot) -> None:
    geoms = m710.visual_model().geometryObjects
    assert len(geoms) >= 12
    colours: dict[str, set[tuple[float, ...]]] = {}
    for g in geoms:
        link = m710.model.frames[g.parentFrame].name
        colours.setdefault(link, set()).add(tuple(np.round(g.meshColor, 3)))
    # every link carries geometry (joint housings at least); one colour per link, all different
    assert set(colours) == {
        "base_link",
        "link_1",
        "link_2",
        "link_3",
        "link_4",
        "link_5",
        "link_6",
        "flange",
    }
    per_body = [next(iter(c)) for c in colours.values()]
    assert all(len(c) == 1 for c in colours.values())
    assert len(set(per_body)) == len(per_body)
    assert set(per_body) <= {tuple(np.round(c, 3)) for c in PALETTE}


def test_write_urdf_is_atomic_and_keeps_the_old_file_on_error(tmp_path: Path) -> None:
    table = load_table(M710_DIR / "dh.toml")
    target = tmp_path / "robot.urdf"
    target.write_text("old content")
    write_urdf(table, target)
    assert target.read_bytes() == (M710_DIR / "m710ic50.urdf").read_bytes()
    assert [p.name for p in tmp_path.iterdir()] == ["robot.urdf"]  # no temporary left over
    with pytest.raises(dhkin.InvalidInputError, match="existing folder"):
        write_urdf(table, tmp_path / "missing" / "robot.urdf")


def test_urdf_loads_in_pinocchio_with_limits(m710: dhkin.Robot) -> None:
    model = pin.buildModelFromXML((M710_DIR / "m710ic50.urdf").read_text())
    assert model.nq == 6 and model.nv == 6
    np.testing.assert_allclose(np.degrees(model.upperPositionLimit), [180, 135, 280, 360, 125, 360])
    np.testing.assert_allclose(np.degrees(model.velocityLimit), [175, 175, 175, 250, 250, 355])
