"""``dhkin plan --scene`` and the playback page with a scene, run as a user runs them."""

from __future__ import annotations

import base64
import re
from pathlib import Path

import numpy as np

import dhkin
from conftest import M710_DIR
from conftest import run_cli as run
from dhkin.collision import Scene
from dhkin.paper import TABLE5_DEG
from dhkin.traj import time_optimal_353

PAPER_ROBOT = "m710ic50_paper"
CELL = M710_DIR / "cell.toml"


def test_plan_reports_collisions_beside_limits(tmp_path: Path) -> None:
    """Every plan gets a line: the 2 s plans are free (with their clearance), the time-optimal
    3-5-3 dips link 6 into the floor, as the API says."""
    out = run(
        "plan",
        "--no-plots",
        "--robot",
        PAPER_ROBOT,
        "--scene",
        str(CELL),
        "--out",
        str(tmp_path / "p"),
    )
    assert out.returncode == 0, out.stderr
    text = out.stdout
    assert "collisions (self and floor, table, fixture, lamp, fence_post" in text
    assert re.search(
        r"^  hybrid_353: no collision along the path \(clearance \d+\.\d mm", text, re.M
    )
    hit = re.search(
        r"time_optimal_353 \(time-scaled\): COLLIDES at t = (\d+\.\d+) s: "
        r"link_6 / floor",
        text,
    )
    assert hit
    robot = dhkin.load(PAPER_ROBOT)
    limits = robot.limits()
    best = time_optimal_353(np.radians(TABLE5_DEG), limits)
    report = Scene.from_toml(CELL).check_path(robot, best, 0.005)
    assert float(hit.group(1)) == round(report.time, 4)


def test_plan_refuses_a_bad_scene(tmp_path: Path) -> None:
    bad = tmp_path / "cell.toml"
    bad.write_text('[[box]]\nname = "b"\nsizes = [1, 1, 1]\n')
    out = run("plan", "--scene", str(bad), "--out", str(tmp_path / "p"))
    assert out.returncode == 2
    assert "did you mean 'size'" in out.stderr and "Traceback" not in out.stderr
    out = run("plan", "--scene", str(tmp_path), "--out", str(tmp_path / "p"))
    assert out.returncode == 2 and "--scene" in out.stderr
    out = run("plan", "--scene", str(CELL), "--resolution", "0", "--out", str(tmp_path / "p"))
    assert out.returncode == 2 and "--resolution" in out.stderr


def test_playback_page_draws_the_scene_and_the_contact(tmp_path: Path) -> None:
    """The exported page holds the obstacles and, for a colliding plan, the red marks of the
    colliding links and a triad at the first contact."""
    from dhkin.viewer import export_html

    robot = dhkin.load(PAPER_ROBOT)
    limits = robot.limits()
    best = time_optimal_353(np.radians(TABLE5_DEG), limits)
    page = export_html(robot, best, tmp_path / "plan.html", scene=Scene.from_toml(CELL))
    blobs = re.findall(r"base64,([A-Za-z0-9+/=]+)", page.read_text())
    commands = b"".join(base64.b64decode(b) for b in blobs)  # meshcat's msgpack commands
    for name in (
        "scene/floor",
        "scene/table",
        "scene/fence_post",
        "contacts/link_6/capsule0",
        "frames/contact",
    ):
        assert f"/dhkin/{name}".encode() in commands, name
