"""A robot's shapes and a scene's obstacles bound in one Pinocchio GeometryModel (coal checks
the pairs), the lever arms that bound a path's motion, and the cache of a robot's shapes."""

from __future__ import annotations

import math
import os
import threading
import weakref
from collections.abc import Iterable
from typing import TYPE_CHECKING, Any

import coal
import numpy as np
import pinocchio as pin

from dhkin._collision_geometry import RobotGeometry, cold_start, geometry_data, robot_geometry
from dhkin._validate import FloatArray, whole_number
from dhkin.collision.reports import CollisionReport, Contact

if TYPE_CHECKING:
    from dhkin.collision.scene import Scene
    from dhkin.robot import Robot


class _Bound:
    """A robot's shapes and a scene's obstacles in one Pinocchio GeometryModel, with the pairs
    to check, the lever arms of check_path and per-thread buffers.

    It holds the robot's Pinocchio model, never the robot: a scene keys its bounds weakly by
    robot, and an entry that referred to its own key would keep the robot alive for good.
    """

    def __init__(self, scene: Scene, robot: Robot, geometry: RobotGeometry) -> None:
        self.model = model = robot.model
        gm = pin.GeometryModel(geometry.model)
        n_robot = gm.ngeoms
        T_base_world = np.linalg.inv(robot.T_world_base)
        obstacles = scene.placed(robot)
        for obstacle in obstacles:
            M = pin.SE3(T_base_world @ obstacle.T_world_obstacle)
            gm.addGeometryObject(
                pin.GeometryObject(f"obstacle/{obstacle.name}", 0, M, obstacle.shape())
            )
        self.names = [*geometry.links, *(o.name for o in obstacles)]
        pairs: list[tuple[int, int]] = list(geometry.object_pairs)
        kinds = ["self"] * len(pairs)
        fixed = geometry_data(gm)
        pin.updateGeometryPlacements(
            model,
            model.createData(),
            gm,
            fixed,
            np.clip(np.zeros(model.nq), robot.lower, robot.upper),
        )
        self.fixed_contacts: list[Contact] = []
        for k in range(len(obstacles)):
            j = n_robot + k
            for i in range(n_robot):
                if geometry.moving[i]:
                    pairs.append((i, j))
                    kinds.append("obstacle")
                else:  # a shape that never moves: decided once, here
                    d = _pair_distance(gm, fixed, i, j)
                    if d <= 0:
                        self.fixed_contacts.append(
                            Contact(self.names[i], self.names[j], "obstacle", d)
                        )
        for i, j in pairs:
            gm.addCollisionPair(pin.CollisionPair(i, j))
        self.geometry_model = gm
        self.kinds = kinds
        self.pair_names = [(self.names[i], self.names[j]) for i, j in pairs]
        self.levers = _lever_arms(model, gm, n_robot)
        # the clearance: an obstacle's distance, half a pair of links' (both may move)
        self.scale = np.where(np.array(kinds) == "self", 0.5, 1.0)
        self._local = threading.local()
        self._pool: Any = None

    def buffers(self) -> tuple[Any, Any]:
        local = self._local
        if not hasattr(local, "data"):
            local.data = self.model.createData()
            local.gdata = geometry_data(self.geometry_model)
        return local.data, local.gdata

    def pool(self) -> Any:
        """The one ``GeometryPool`` of check_batch, one buffer per usable core (built on first
        use; the caller holds the scene's lock)."""
        if self._pool is None:  # (GeometryPool.resize is not used: it crashes in Pinocchio 4.1)
            pool = pin.GeometryPool(self.model, self.geometry_model, usable_cores())
            for gdata in pool.getGeometryDatas():
                cold_start(gdata)
            self._pool = pool
        return self._pool

    def collide(self, q: FloatArray, stop: bool = False) -> tuple[bool, list[int]]:
        data, gdata = self.buffers()
        hit = pin.computeCollisions(self.model, data, self.geometry_model, gdata, q, stop)
        if not hit:
            return False, []
        return True, [k for k, r in enumerate(gdata.collisionResults) if r.isCollision()]

    def scan(self, q: FloatArray) -> tuple[bool, float, float, int]:
        """One collision pass at q, then exact distances only for the pairs whose lower bound
        (which coal's collision test computes anyway) could make them the closest.

        Returns whether anything collides, and if not the clearance (:meth:`clearance`), the
        smallest distance [m] and its pair index: the same as from every pair's distance.
        """
        data, gdata = self.buffers()
        gm = self.geometry_model
        if pin.computeCollisions(self.model, data, gm, gdata, q, False):
            return True, -math.inf, -math.inf, -1
        results = gdata.collisionResults
        if not len(results):
            return False, math.inf, math.inf, -1
        lb = np.fromiter((r.distance_lower_bound for r in results), float, len(results))
        exact: dict[int, float] = {}

        def distance(k: int) -> float:
            if k not in exact:
                exact[k] = float(pin.computeDistance(gm, gdata, k).min_distance)
            return exact[k]

        d_min, k_min = math.inf, -1
        for k in np.argsort(lb):  # branch and bound: a pair whose bound is above the best so
            if lb[k] >= d_min:  # far cannot be closer
                break
            if distance(int(k)) < d_min:
                d_min, k_min = exact[int(k)], int(k)
        scaled = lb * self.scale
        clear = math.inf
        for k in np.argsort(scaled):
            if scaled[k] >= clear:
                break
            clear = min(clear, float(self.scale[k]) * distance(int(k)))
        return d_min < 0, clear, d_min, k_min

    def distances(self, q: FloatArray) -> FloatArray:
        data, gdata = self.buffers()
        pin.computeDistances(self.model, data, self.geometry_model, gdata, q)
        return np.array([r.min_distance for r in gdata.distanceResults])

    def contacts(self, pair_ids: Iterable[int], d: FloatArray | None) -> tuple[Contact, ...]:
        """One Contact per link pair among ``pair_ids`` (the deepest of its shapes)."""
        best: dict[tuple[str, str], Contact] = {}
        for k in pair_ids:
            a, b = self.pair_names[k]
            dist = math.nan if d is None else float(d[k])
            old = best.get((a, b))
            if old is None or dist < old.distance:
                best[(a, b)] = Contact(a, b, self.kinds[k], dist)
        return tuple(best.values())

    def report(self, q: FloatArray, distance: bool) -> CollisionReport:
        if distance:  # free: the closest pair by branch and bound, no other distance needed
            hit, _, d_min, k = self.scan(q)
            if not hit:
                if k < 0:
                    return CollisionReport(False, (), math.inf, None)
                a, b = self.pair_names[k]
                return CollisionReport(False, (), d_min, Contact(a, b, self.kinds[k], d_min))
        hit, ids = self.collide(q)
        if not distance:
            return CollisionReport(hit, self.contacts(ids, None), math.nan, None)
        d = self.distances(q)
        if not len(d):
            return CollisionReport(hit, self.contacts(ids, None), math.inf, None)
        k = int(np.argmin(d))
        # the collision test decides `collides`; a penetration the distance sees is a contact too
        ids = sorted(set(ids) | {int(i) for i in np.flatnonzero(d < 0)})
        closest = self.contacts([k], d)[0]
        return CollisionReport(bool(ids), self.contacts(ids, d), float(d[k]), closest)

    def clearance(self, d: FloatArray) -> float:
        """How far every robot point may move before any pair can touch [m]: an obstacle's
        distance, half a pair of links' (both may move)."""
        if not len(d):
            return math.inf
        return float(np.min(d * self.scale))


def _pair_distance(gm: Any, gdata: Any, i: int, j: int) -> float:
    request, result = coal.DistanceRequest(), coal.DistanceResult()
    Mi, Mj = gdata.oMg[i], gdata.oMg[j]
    return float(
        coal.distance(
            gm.geometryObjects[i].geometry,
            coal.Transform3s(Mi.rotation, Mi.translation),
            gm.geometryObjects[j].geometry,
            coal.Transform3s(Mj.rotation, Mj.translation),
            request,
            result,
        )
    )


def _lever_arms(model: pin.Model, gm: Any, n_robot: int) -> FloatArray:
    """``R_j`` [m]: an upper bound, over every configuration, of the distance from joint j's
    axis of any point of a shape that joint j moves.

    A point of a shape on joint k is at most ``Σ_{i=j+1..k} |t_i| + e`` from joint j's origin
    (a point of its axis), with ``t_i`` the fixed offset of joint i in its parent's frame and
    ``e`` the point's distance from joint k's origin (the shape's bounding sphere), whatever the
    joint angles in between (triangle inequality).
    """
    nj = model.njoints
    extent = np.zeros(nj)
    for i in range(n_robot):
        obj = gm.geometryObjects[i]
        shape = obj.geometry
        shape.computeLocalAABB()
        centre = obj.placement.act(np.asarray(shape.aabb_center, dtype=float))
        k = int(obj.parentJoint)
        extent[k] = max(extent[k], float(np.linalg.norm(centre) + shape.aabb_radius))
    offset = np.array([np.linalg.norm(model.jointPlacements[i].translation) for i in range(nj)])
    R = np.zeros(nj)
    for k in range(1, nj):
        if extent[k] == 0:
            continue
        reach, j = extent[k], k
        while j > 0:  # joint k, then up the chain: each joint's bound grows by the offsets below
            R[j] = max(R[j], reach)
            reach += offset[j]
            j = int(model.parents[j])
    levers = np.zeros(model.nv)
    for j in range(1, nj):
        levers[model.joints[j].idx_v : model.joints[j].idx_v + model.joints[j].nv] = R[j]
    return levers


def usable_cores() -> int:
    """How many cores this process may run on (its CPU affinity where the system tells)."""
    try:
        return max(len(os.sched_getaffinity(0)), 1)
    except (AttributeError, OSError):  # pragma: no cover - systems without affinity
        return max(os.cpu_count() or 1, 1)


def _thread_count(threads: Any) -> int:
    cores = usable_cores()
    return whole_number(
        threads,
        "threads",
        f"a whole number of threads from 1 to {cores} (the cores this process may use)",
        minimum=1,
        maximum=cores,
    )


def _geometry(robot: Robot, padding: float) -> RobotGeometry:
    """The robot's shapes, built once per Pinocchio model, limits and padding: a robot and its
    :meth:`~dhkin.robot.Robot.with_tool` / ``with_base`` variants share them (the shapes do not
    depend on the tool or the mount), and they go when the model does."""
    key = (padding, robot.lower.tobytes(), robot.upper.tobytes())
    with _GEOMETRY_LOCK:
        cache = _GEOMETRY.setdefault(robot.model, {})
        if key not in cache:
            cache[key] = robot_geometry(robot, padding)
        return cache[key]


_GEOMETRY: weakref.WeakKeyDictionary[Any, dict[tuple[float, bytes, bytes], RobotGeometry]] = (
    weakref.WeakKeyDictionary()
)
_GEOMETRY_LOCK = threading.Lock()
