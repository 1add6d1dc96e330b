"""What a browser shows on opening the viewer: the robot (and its path) framed, on the floor.

Measured in headless Chromium from the page's own scene: the three.js bounding boxes of every
robot mesh (and the flange trace) projected through the page's camera, and the grid it draws, which
lies in the plane the robot stands on (its base frame's z = 0 plane), under its base link.
"""

from __future__ import annotations

import io
import os
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from PIL import Image

import dhkin
from browser import FLOAT32, browser_page, settled_flange, wait_for_camera, wait_for_robot
from dhkin.paper import TABLE5_DEG
from dhkin.traj import time_optimal_353
from dhkin.viewer import Viewer, export_html

DOCS = Path(__file__).resolve().parents[1] / "docs"
PAPER_ROBOT = "m710ic50_paper"

# In the page: the corners of every mesh's bounding box (and the trace's points) in normalised
# device coordinates of the page's camera, their height above the grid (of the base link's
# visuals apart), and the grid's height in the robot's base frame.
_MEASURE = """([withTrace, baseVisuals]) => {
    viewer.scene.updateMatrixWorld(true);
    const camera = viewer.camera;
    camera.updateMatrixWorld(true);
    const robot = viewer.scene_tree.find(['meshcat', 'dhkin', 'robot']).object;
    const grid = viewer.scene_tree.find(['meshcat', 'dhkin', 'grid']).object;
    const gridWorld = grid.getWorldPosition(robot.position.clone());
    const gridY = gridWorld.y;
    const gridInBase = robot.worldToLocal(gridWorld.clone()).z;  // the base frame is z up
    const ndc = [], heights = [], baseHeights = [];
    const add = (v, matrix, onBase) => {
        const w = v.clone().applyMatrix4(matrix);
        heights.push(w.y - gridY);  // three.js world is y up
        if (onBase) baseHeights.push(w.y - gridY);
        const p = w.clone().project(camera);
        ndc.push([p.x, p.y, p.z]);
    };
    const visuals = viewer.scene_tree.find(['meshcat', 'dhkin', 'robot', 'visuals']).object;
    robot.traverse(o => {
        if (!o.isMesh) return;
        let link = o;
        while (link.parent !== visuals && link.parent !== null) link = link.parent;
        const onBase = baseVisuals.includes(link.name);
        o.geometry.computeBoundingBox();
        const b = o.geometry.boundingBox;
        for (const x of [b.min.x, b.max.x]) for (const y of [b.min.y, b.max.y])
            for (const z of [b.min.z, b.max.z])
                add(new b.min.constructor(x, y, z), o.matrixWorld, onBase);
    });
    const robotCount = ndc.length;
    if (withTrace) {
        const t = viewer.scene_tree.find(['meshcat', 'dhkin', 'traces', 'flange', '<object>']);
        const pos = t.object.geometry.attributes.position;
        for (let i = 0; i < pos.count; i += 1)
            add(new robot.position.constructor(pos.getX(i), pos.getY(i), pos.getZ(i)),
                t.object.matrixWorld);
    }
    return {ndc: ndc, heights: heights, robotCount: robotCount, aspect: camera.aspect,
            baseHeights: baseHeights, gridInBase: gridInBase,
            gridCentreNdc: gridWorld.clone().project(camera).toArray()};
}"""


def _framed(measured: dict[str, Any]) -> None:
    ndc = np.array(measured["ndc"])
    assert len(ndc) >= 8
    assert np.all(ndc[:, 2] < 1.0), "something is behind the camera or past its far plane"
    lo, hi = ndc[:, :2].min(axis=0), ndc[:, :2].max(axis=0)
    assert np.all(lo >= -1.0) and np.all(hi <= 1.0), f"out of the view: {lo}, {hi}"
    centre, half = (lo + hi) / 2, (hi - lo) / 2
    assert np.all(np.abs(centre) < 0.05), f"off centre: {centre}"
    # it fills the height, or the width of a square window (the fit does not assume a wider
    # one): the page's camera has the window's aspect ratio
    fill = max(half[0] * measured["aspect"], half[1])
    assert 0.85 < fill <= 1.0, f"too small in the view: half extents {half}"


def _on_the_floor(measured: dict[str, Any], below: float = 1e-4) -> None:
    """The grid is the base frame's z = 0 plane, and the base link's visuals reach down to it
    (to ``below`` [m] under it: ur5's base mesh dips 3 mm below its base plane)."""
    assert measured["gridInBase"] == pytest.approx(0.0, abs=1e-6), "the grid is off the base plane"
    base = np.array(measured["baseHeights"])
    assert len(base) >= 8, "no visual on the base link"
    assert -below - 1e-6 <= base.min() <= 1e-4, "the base link does not stand on the grid"


def _base_visuals(robot: dhkin.Robot) -> list[str]:
    """The page's node names of the visuals on the robot's base link (parent joint 0)."""
    return [o.name for o in robot.visual_model().geometryObjects if o.parentJoint == 0]


@pytest.fixture(scope="module")
def paper_robot() -> dhkin.Robot:
    return dhkin.load(PAPER_ROBOT)


def test_live_viewer_frames_the_robot_on_open(paper_robot: dhkin.Robot) -> None:
    n_visuals = len(paper_robot.visual_model().geometryObjects)
    with Viewer(paper_robot) as viewer, browser_page() as page:
        page.goto(viewer.url)
        wait_for_robot(page, n_visuals)
        wait_for_camera(page, viewer)
        page.wait_for_timeout(300)  # let the framed scene render
        measured = page.evaluate(_MEASURE, [False, _base_visuals(paper_robot)])
        png = page.screenshot()
    assert measured["aspect"] == pytest.approx(800 / 600)
    _framed(measured)
    _on_the_floor(measured)
    if os.environ.get("DHKIN_UPDATE_DOCS"):
        (DOCS / "viewer-open.png").write_bytes(png)


def test_exported_page_frames_the_robot_and_its_path(paper_robot: dhkin.Robot,
                                                     tmp_path: Path) -> None:  # fmt: skip
    limits = paper_robot.limits()
    plan = time_optimal_353(np.radians(TABLE5_DEG), limits)  # fmt: skip
    path = export_html(paper_robot, plan, tmp_path / "plan.html")
    with browser_page() as page:
        page.route("http*://**", lambda route: route.abort())
        page.goto(path.as_uri())
        wait_for_robot(page, len(paper_robot.visual_model().geometryObjects))
        page.evaluate("() => { viewer.animator.pause(); viewer.animator.seek(0); }")
        page.wait_for_timeout(300)
        measured = page.evaluate(_MEASURE, [True, _base_visuals(paper_robot)])
        drawn_rows = _grid_rows(page)
    _framed(measured)
    _on_the_floor(measured)
    # in the picture, the floor's lines run in front of the base, not only towards the horizon
    # (whole 20 m lines with an end behind the camera vanish in SwiftShader; so did the floor)
    base_row = (1 - measured["gridCentreNdc"][1]) / 2 * 600
    assert drawn_rows.max() > base_row + 40, (base_row, drawn_rows.min(), drawn_rows.max())
    assert drawn_rows.min() < base_row - 40


_HIDE_GRID = """() => {
    viewer.scene_tree.find(['meshcat', 'dhkin', 'grid']).object.visible = false;
    viewer.set_dirty();
}"""


def _grid_rows(page: Any) -> np.ndarray:
    """The rows [px] of the picture where the grid is drawn: what changes when it is hidden."""
    with_grid = np.asarray(Image.open(io.BytesIO(page.screenshot())).convert("RGB"), dtype=int)
    page.evaluate(_HIDE_GRID)
    page.wait_for_timeout(300)
    without = np.asarray(Image.open(io.BytesIO(page.screenshot())).convert("RGB"), dtype=int)
    rows = np.flatnonzero((np.abs(with_grid - without).sum(axis=2) > 24).any(axis=1))
    assert rows.size, "the grid is not drawn"
    return rows


def test_mesh_robot_is_framed_too() -> None:
    """example-robot-data's UR5 (meshes, no D-H table, its own tool0 frame) is framed and stands
    on the grid (its base mesh reaches 3.0 mm below its base plane), and a pose shown then
    reaches the page (one page: its meshes take seconds to load)."""
    ur5 = dhkin.load("ur5")
    q = ur5.configuration("home") + 0.4
    with Viewer(ur5) as viewer, browser_page() as page:
        page.goto(viewer.url)
        wait_for_robot(page, len(ur5.visual_model().geometryObjects))
        wait_for_camera(page, viewer)
        measured = page.evaluate(_MEASURE, [False, _base_visuals(ur5)])
        viewer.show(q)
        np.testing.assert_allclose(settled_flange(page, ur5.fk(q)), ur5.fk(q), atol=FLOAT32)
    _framed(measured)
    _on_the_floor(measured, below=0.0031)
