"""A URDF robot's collision shapes, derived without dhkin, Pinocchio or coal.

yourdfpy reads the URDF and places every link (its own forward kinematics); trimesh reads the
STL collision meshes; a ``<box>`` is its eight corners. What a link's collision element should
be, as dhkin checks it, is the convex hull of those points. Two such hulls (or a hull and a box
obstacle) intersect exactly when a linear programme (scipy's HiGHS) finds a point inside both;
the programme's optimum, the largest ``t`` with ``n·x + t ≤ b`` for every facet of both, is the
depth of the deepest common point (``t > 0``: they overlap, ``t < 0``: they are apart). A hull
meets the floor ``z = h`` exactly when its lowest vertex is below ``h``, by ``h − min z``.
"""

from __future__ import annotations

import io
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import trimesh
import yourdfpy
from lxml import etree
from scipy.optimize import linprog
from scipy.spatial import ConvexHull

PACKAGE = "package://example-robot-data/"


def example_robot_data_root() -> Path:
    """``<prefix>/share/example-robot-data``, as example-robot-data itself finds its models."""
    from example_robot_data.robots_loader import getModelPath

    return Path(getModelPath("ur_description")).resolve().parent


class Reference:
    """The collision points of every link of a URDF, placed by yourdfpy.

    Args:
        urdf_path: the URDF file.
        held: values [rad or m] of joints the robot holds fixed (the Panda's fingers, each where
            the robot holds it: the URDF's ``<mimic>`` of the second finger is dropped).
    """

    def __init__(self, urdf_path: Path, held: Mapping[str, float] | None = None) -> None:
        self.held = dict(held or {})
        root = etree.fromstring(urdf_path.read_bytes())
        for joint in root.iter("joint"):  # a held joint is where it is held, mimic or not
            mimic = joint.find("mimic")
            if joint.get("name") in self.held and mimic is not None:
                joint.remove(mimic)
        self.urdf = yourdfpy.URDF.load(
            io.BytesIO(etree.tostring(root)), load_meshes=False, build_collision_scene_graph=False,
            load_collision_meshes=False,
        )  # fmt: skip
        self.arm = [j for j in self.urdf.actuated_joint_names if j not in self.held]
        self.local: dict[str, np.ndarray] = {}  # link -> (k, 3) points in the link frame
        for name, link in self.urdf.link_map.items():
            points = [_element_points(c) for c in link.collisions]
            if points:
                self.local[name] = np.vstack(points)

    def placed(self, q: np.ndarray) -> dict[str, np.ndarray]:
        """Every link's collision points in the base frame [m] at the arm joints ``q``."""
        cfg = {**dict(zip(self.arm, map(float, q))), **self.held}
        self.urdf.update_cfg(cfg)
        base = self.urdf.base_link
        out = {}
        for name, pts in self.local.items():
            T = self.urdf.get_transform(name, base)
            out[name] = pts @ T[:3, :3].T + T[:3, 3]
        return out

    def transform(self, q: np.ndarray, frame: str) -> np.ndarray:
        """``T_base_frame`` (4×4) at ``q``."""
        self.urdf.update_cfg({**dict(zip(self.arm, map(float, q))), **self.held})
        return np.asarray(self.urdf.get_transform(frame, self.urdf.base_link))


def _element_points(collision: yourdfpy.Collision) -> np.ndarray:
    origin = np.eye(4) if collision.origin is None else np.asarray(collision.origin)
    geometry = collision.geometry
    if geometry.mesh is not None:
        name = geometry.mesh.filename
        assert name.startswith(PACKAGE), name
        mesh = trimesh.load(str(example_robot_data_root() / name[len(PACKAGE) :]), force="mesh")
        pts = np.asarray(mesh.vertices, dtype=float)
        if geometry.mesh.scale is not None:
            pts = pts * np.asarray(geometry.mesh.scale, dtype=float)
    elif geometry.box is not None:
        half = np.asarray(geometry.box.size, dtype=float) / 2
        pts = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
    else:  # pragma: no cover - the robots tested have meshes and boxes only
        raise AssertionError(f"no reference for {geometry}")
    return pts @ origin[:3, :3].T + origin[:3, 3]


def facets(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``A, b`` with unit rows: the hull of ``points`` is ``{x : A x ≤ b}``."""
    eq = ConvexHull(points).equations  # n·x + offset ≤ 0 inside, n unit
    return eq[:, :3], -eq[:, 3]


def box_facets(T_base_box: np.ndarray, size: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``A, b`` of a box of edge lengths ``size`` centred at ``T_base_box``."""
    R, c = T_base_box[:3, :3], T_base_box[:3, 3]
    A = np.vstack([R.T, -R.T])
    half = np.concatenate([size, size]) / 2
    return A, A @ c + half


def ball_gap(a: np.ndarray, b: np.ndarray) -> float:
    """The gap [m] between two point sets' balls (each centred at its mean, through its
    farthest point), a lower bound of the distance between their hulls: where it is > 0 the
    hulls share no point and :func:`overlap` of them is < 0 (a common point with ``t ≥ 0``
    would lie in both); :func:`overlap` < −m, in turn, says no more than a distance > 2 m
    (midway between the hulls' nearest points, at distance d, no facet of either is crossed by
    more than d / 2, so ``t ≥ −d / 2``)."""
    ca, cb = a.mean(axis=0), b.mean(axis=0)
    ra = np.linalg.norm(a - ca, axis=1).max()
    rb = np.linalg.norm(b - cb, axis=1).max()
    return float(np.linalg.norm(ca - cb) - ra - rb)


def overlap(a: tuple[np.ndarray, np.ndarray], b: tuple[np.ndarray, np.ndarray]) -> float:
    """The depth [m] of the deepest point common to two polytopes ``A x ≤ b`` (> 0: they
    overlap; < 0: they are apart)."""
    A = np.vstack([a[0], b[0]])
    rhs = np.concatenate([a[1], b[1]])
    # maximise t subject to A x + t ≤ rhs; x free, t ≤ 1 m keeps it bounded
    res = linprog(
        c=[0, 0, 0, -1], A_ub=np.hstack([A, np.ones((len(A), 1))]), b_ub=rhs,
        bounds=[(None, None)] * 3 + [(None, 1.0)], method="highs",
    )  # fmt: skip
    assert res.status == 0, res.message
    return float(-res.fun)
