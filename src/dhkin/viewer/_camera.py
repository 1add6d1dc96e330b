"""Framing: where the camera stands to see a set of points whole, from the front right and
above, and the points of a robot framed (the corners of its visuals' bounding boxes)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin

from dhkin._validate import FloatArray
from dhkin.viewer._shapes import _CUBE_CORNERS

# Framing: the camera (three.js PerspectiveCamera; meshcat's 75° vertical field of view narrowed
# to this, which distorts less), seen from the front right and above, like a person standing
# beside the robot. The fit assumes a window at least as wide as it is tall (the horizontal field
# is then at least the vertical one).
CAMERA_FOV_DEG = 45.0
CAMERA_DIRECTION = (1.0, -0.9, 0.55)  # from the target towards the camera, world frame (z up)
FRAME_MARGIN = 1.1  # the framed box fills 1 / 1.1 of the view's height (or width)
# [m] the smallest extent framed: a robot with no extent (no visual, every joint origin at one
# point) is seen from where a cube of this edge fills the view
FRAME_MIN_EXTENT = 0.2


def camera_pose(P: FloatArray) -> tuple[FloatArray, FloatArray]:
    """``(camera, target)`` [m] from which the points ``P`` (k, 3) [m] are seen whole: the target
    in their middle, the camera towards :data:`CAMERA_DIRECTION` from it, at the distance at which
    all of them fit in the view with :data:`FRAME_MARGIN` to spare (a vertical field of view of
    :data:`CAMERA_FOV_DEG`, a window at least as wide as it is tall); what is framed spans at
    least :data:`FRAME_MIN_EXTENT` [m]."""
    lo, hi = P.min(axis=0), P.max(axis=0)
    if float(np.max(hi - lo)) < FRAME_MIN_EXTENT:  # a point, a segment: a small cube about it
        P = np.vstack([P, (lo + hi) / 2 + FRAME_MIN_EXTENT * (_CUBE_CORNERS - 0.5)])
    back = np.asarray(CAMERA_DIRECTION, dtype=float)
    back /= np.linalg.norm(back)
    right = np.cross([0.0, 0.0, 1.0], back)
    right /= np.linalg.norm(right)
    up = np.cross(back, right)
    half = np.arctan(np.tan(np.radians(CAMERA_FOV_DEG) / 2) / FRAME_MARGIN)
    depth = P @ back

    def planes(axis: FloatArray) -> tuple[float, float]:
        # the two sides of the view along ``axis`` are planes through the camera C with
        # normals ±axis·cos(half) + back·sin(half); each touches the furthest point:
        # n·C = max n·P gives C's coordinate along axis and its distance along back
        h_pos = float(np.max(P @ (axis * np.cos(half) + back * np.sin(half))))
        h_neg = float(np.max(P @ (-axis * np.cos(half) + back * np.sin(half))))
        return (h_pos - h_neg) / (2 * np.cos(half)), (h_pos + h_neg) / (2 * np.sin(half))

    (x, b_x), (y, b_y) = planes(right), planes(up)
    b = max(b_x, b_y)  # far enough back for both directions

    def centred(axis: FloatArray, guess: float) -> float:
        # the side with room to spare: the offset along axis that makes the outermost
        # points' angles equal on both sides (their difference falls as the offset grows)
        lateral = P @ axis

        def imbalance(c: float) -> float:
            slope = (lateral - c) / (b - depth)
            return float(slope.max() + slope.min())

        lo, hi = guess - (b - depth.min()), guess + (b - depth.min())
        for _ in range(60):
            mid = (lo + hi) / 2
            lo, hi = (mid, hi) if imbalance(mid) > 0 else (lo, mid)
        return (lo + hi) / 2

    if b_x < b:
        x = centred(right, x)
    if b_y < b:
        y = centred(up, y)
    camera = right * x + up * y + back * b
    target = camera - back * (b - float(depth.min() + depth.max()) / 2)
    return camera, target


def visual_corners(robot: Any, visual: Any, data: Any, geometries: list[FloatArray],
                   q: FloatArray, joints: int | None = None) -> FloatArray:  # fmt: skip
    """Corners ``(8k, 3)`` [m] of the bounding boxes of the visual geometries of ``robot`` (its
    Pinocchio ``visual`` model, the poses ``geometries`` of its objects at ``q`` [rad], base
    frame) in the world frame; with ``joints``, only of the geometries on the base and the first
    ``joints`` joints. A robot with no visual of a bounded box gives its joint origins (from
    ``data``, Pinocchio data of its model)."""
    corners = []
    for obj, M in zip(visual.geometryObjects, geometries):
        if joints is not None and obj.parentJoint > joints:
            continue
        geometry = obj.geometry
        geometry.computeLocalAABB()
        lo, hi = np.asarray(geometry.aabb_local.min_), np.asarray(geometry.aabb_local.max_)
        if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
            continue
        scale = np.asarray(obj.meshScale, dtype=float).ravel()
        local = (lo + _CUBE_CORNERS * (hi - lo)) * scale
        corners.append(local @ M[:3, :3].T + M[:3, 3])
    if not corners:  # no visual with a bounded box: the joint origins
        pin.forwardKinematics(robot.model, data, q)
        P = np.array([M.translation for M in data.oMi])
    else:
        P = np.concatenate(corners)
    T = robot.T_world_base  # the model's placements are in the base frame
    return P @ T[:3, :3].T + T[:3, 3]
