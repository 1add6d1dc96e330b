"""Collision checks against references that do not come from the checks themselves.

The references: the raw D-H product (where the shapes sit), closed-form distances (a capsule to
a plane, two segments by convex minimisation), witness points inside two shapes at once and
conservative lower bounds of distances (hand-derived configurations), dense sampling of a
trajectory, and point displacements measured from Pinocchio's placements (the motion bound).
"""

from __future__ import annotations

import itertools
import math

import coal
import numpy as np
import pinocchio as pin
import pytest
from scipy.optimize import minimize

import dhkin
from conftest import M710_DIR, random_q
from dhkin.collision import Box, Cylinder, Floor, Scene, Sphere, robot_geometry, usable_cores
from dhkin.errors import InvalidInputError, UnsupportedKind, UnsupportedRobotError
from dhkin.traj import hybrid_353, quintic, time_optimal_353

PAPER_ROBOT = "m710ic50_paper"
TABLE5 = np.radians(
    [
        [0, 90, 0, 0, 90, 0],
        [45, 60, -20, 0, 40, 120],
        [0, 110, -40, 0, -110, 240],
        [0, 90, -10, 0, -100, 360],
    ]
)
R_BASE = 0.099  # [m] 3 % of Σ|a| + Σ|d| = 3.298 m, rounded to the mm (the visuals' radius)
DIST_TOL = 1e-6  # [m] coal's GJK/EPA tolerance is 1e-6 on these shapes


@pytest.fixture(scope="module")
def robot() -> dhkin.Robot:
    return dhkin.load(PAPER_ROBOT)


@pytest.fixture(scope="module")
def geometry(robot: dhkin.Robot) -> dhkin.collision.RobotGeometry:
    return robot_geometry(robot)


_GEOMETRY: dict[int, dhkin.collision.RobotGeometry] = {}


def _cached_geometry(robot: dhkin.Robot) -> dhkin.collision.RobotGeometry:
    if id(robot) not in _GEOMETRY:
        _GEOMETRY[id(robot)] = robot_geometry(robot)
    return _GEOMETRY[id(robot)]


def _sdf(shape: object, M: pin.SE3, p: np.ndarray) -> float:
    """A signed distance-like function of a shape: ≤ 0 exactly inside it (closed forms)."""
    local = M.actInv(p)
    if isinstance(shape, coal.Capsule):
        z = np.clip(local[2], -shape.halfLength, shape.halfLength)
        return float(np.linalg.norm(local - [0, 0, z]) - shape.radius)
    if isinstance(shape, coal.Cylinder):
        return float(
            max(abs(local[2]) - shape.halfLength, math.hypot(local[0], local[1]) - shape.radius)
        )
    if isinstance(shape, coal.Box):
        return float(np.max(np.abs(local) - np.asarray(shape.halfSide)))
    if isinstance(shape, coal.Sphere):
        return float(np.linalg.norm(local) - shape.radius)
    return float(local[2])  # a half-space z <= 0


def _overlap_depth(a: tuple[object, pin.SE3], b: tuple[object, pin.SE3]) -> float:
    """min over points p of max(sdf_a(p), sdf_b(p)): < 0 proves a point inside both shapes."""

    def f(p: np.ndarray) -> float:
        return max(_sdf(*a, p), _sdf(*b, p))

    starts = [0.5 * (a[1].translation + b[1].translation), a[1].translation, b[1].translation]
    return min(
        minimize(
            f, x0, method="Nelder-Mead", options={"xatol": 1e-7, "fatol": 1e-9, "maxiter": 4000}
        ).fun
        for x0 in starts
    )


def _radius(k: int) -> float:
    return R_BASE * (1 - 0.35 * k / 6)


def _dh_origins(robot: dhkin.Robot, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Origins (7, 3) and z axes (7, 3) of the D-H frames 0…6, from the raw link product."""
    T = np.eye(4)
    origins, axes = [T[:3, 3].copy()], [T[:3, 2].copy()]
    for L in robot.dh.link_transforms(q):
        T = T @ L
        origins.append(T[:3, 3].copy())
        axes.append(T[:3, 2].copy())
    return np.array(origins), np.array(axes)


def _placements(robot: dhkin.Robot, gm: pin.GeometryModel, q: np.ndarray) -> list[pin.SE3]:
    data, gdata = robot.model.createData(), pin.GeometryData(gm)
    pin.updateGeometryPlacements(robot.model, data, gm, gdata, q)
    return [pin.SE3(M) for M in gdata.oMg]


def _segment(M: pin.SE3, half: float) -> tuple[np.ndarray, np.ndarray]:
    z = M.rotation[:, 2]
    return M.translation - half * z, M.translation + half * z


def _seg_seg(p0: np.ndarray, p1: np.ndarray, q0: np.ndarray, q1: np.ndarray) -> float:
    """Distance between two segments: a convex quadratic minimised over [0, 1]² (no coal)."""

    def f(x: np.ndarray) -> float:
        return float(np.sum((p0 + x[0] * (p1 - p0) - q0 - x[1] * (q1 - q0)) ** 2))

    grid = np.linspace(0, 1, 11)
    start = min(((a, b) for a in grid for b in grid), key=lambda x: f(np.array(x)))
    res = minimize(
        f,
        np.array(start),
        bounds=[(0, 1), (0, 1)],
        method="L-BFGS-B",
        options={"ftol": 1e-15, "gtol": 1e-12},
    )
    return math.sqrt(max(res.fun, 0.0))


def _surface_points(gm: pin.GeometryModel, placements: list[pin.SE3], i: int) -> np.ndarray:
    """Points on shape i's surface, among them its extreme points (ends, rims, corners) [m]."""
    shape, M = gm.geometryObjects[i].geometry, placements[i]
    ring = np.array([[math.cos(a), math.sin(a), 0.0] for a in np.linspace(0, 2 * np.pi, 13)])
    if isinstance(shape, coal.Capsule):
        h, r = shape.halfLength, shape.radius
        local = np.vstack(
            [ring * r + [0, 0, s * h] for s in (-1, 1)] + [[[0, 0, h + r]], [[0, 0, -h - r]]]
        )
    elif isinstance(shape, coal.Cylinder):
        local = np.vstack([ring * shape.radius + [0, 0, s * shape.halfLength] for s in (-1, 1)])
    else:
        hs = np.asarray(shape.halfSide)
        local = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * hs
    return local @ M.rotation.T + M.translation


# -------------------------------------------------------------------------- shapes
def test_shapes_sit_on_the_dh_frames(
    robot: dhkin.Robot, geometry: dhkin.collision.RobotGeometry
) -> None:
    """Link k's capsules run o_{k-1} → o_{k-1} + d_k·z_{k-1} → o_k of the raw D-H product, with
    radius r_k = 0.099·(1 − 0.35 k/6) m; the housing is on the joint axis."""
    gm = geometry.model
    d = robot.dh.d
    for q in random_q(robot, 5, seed=3):
        o, z = _dh_origins(robot, q)
        M = _placements(robot, gm, q)
        for i, obj in enumerate(gm.geometryObjects):
            link = geometry.links[i]
            if not link.startswith("link_"):
                continue
            k = int(link.split("_")[1])
            shape = obj.geometry
            if isinstance(shape, coal.Capsule):
                a, b = _segment(M[i], shape.halfLength)
                polyline = [o[k - 1], o[k - 1] + d[k - 1] * z[k - 1], o[k]]
                legs = [
                    (p, s) for p, s in itertools.pairwise(polyline) if np.linalg.norm(s - p) > 1e-9
                ]
                leg = legs[int(obj.name[-1])]
                assert np.allclose(
                    sorted([tuple(a), tuple(b)]), sorted(map(tuple, leg)), atol=1e-12
                )
                assert shape.radius == pytest.approx(_radius(k), abs=1e-15)
            elif obj.name.endswith("housing"):
                assert np.allclose(M[i].translation, o[k - 1], atol=1e-12)
                assert abs(abs(M[i].rotation[:, 2] @ z[k - 1]) - 1) < 1e-12
                assert shape.radius == pytest.approx(1.25 * _radius(k), abs=1e-15)


def test_floor_distance_is_the_height_of_the_lowest_point(
    robot: dhkin.Robot, geometry: dhkin.collision.RobotGeometry
) -> None:
    """Signed distance to the floor = the lowest point of any moving shape minus the floor's
    height, from closed forms: a capsule min(z0, z1) − r, a cylinder c_z − h|a_z| − R·√(1 − a_z²),
    negative below the floor."""
    h = 0.2  # the arm dips into it at some of these configurations
    scene = Scene([Floor(h)])
    gm = geometry.model
    signs = set()
    for q in random_q(robot, 40, seed=11):
        M = _placements(robot, gm, q)
        lowest = math.inf
        for i, obj in enumerate(gm.geometryObjects):
            if not geometry.moving[i]:
                continue
            s = obj.geometry
            c, a = M[i].translation, M[i].rotation[:, 2]
            if isinstance(s, coal.Capsule):
                low = c[2] - s.halfLength * abs(a[2]) - s.radius
            elif isinstance(s, coal.Cylinder):
                low = c[2] - s.halfLength * abs(a[2]) - s.radius * math.sqrt(max(0, 1 - a[2] ** 2))
            else:
                low = c[2] - np.abs(M[i].rotation[2]) @ np.asarray(s.halfSide)
            lowest = min(lowest, low - h)
        floor_d = [c.distance for c in scene.check(robot, q).contacts if c.second == "floor"]
        report = scene.check(robot, q)
        bound = scene._bind(robot)
        d = bound.distances(q)
        on_floor = [k for k, (_, b) in enumerate(bound.pair_names) if b == "floor"]
        assert float(d[on_floor].min()) == pytest.approx(lowest, abs=DIST_TOL)
        assert (lowest < 0) == any(c.second == "floor" for c in report.contacts)
        if floor_d:
            assert min(floor_d) == pytest.approx(lowest, abs=DIST_TOL)
        signs.add(lowest < 0)
    assert signs == {True, False}  # both cases were seen


def test_capsule_pairs_signed_distance_is_segment_distance_minus_radii(
    robot: dhkin.Robot, geometry: dhkin.collision.RobotGeometry
) -> None:
    """For every checked pair of two capsules: distance = segment distance − r1 − r2, signed
    (penetrating ones included), against a minimisation that does not use coal."""
    scene = Scene()
    bound = scene._bind(robot)
    gm = geometry.model
    caps = [
        k
        for k, (i, j) in enumerate(geometry.object_pairs)
        if isinstance(gm.geometryObjects[i].geometry, coal.Capsule)
        and isinstance(gm.geometryObjects[j].geometry, coal.Capsule)
    ]
    assert len(caps) >= 10
    seen_negative = False
    for q in [*random_q(robot, 6, seed=5), np.radians(WITNESSES[("link_2", "link_4")])]:
        M = _placements(robot, gm, q)
        d = bound.distances(q)
        for k in caps:
            i, j = geometry.object_pairs[k]
            si, sj = gm.geometryObjects[i].geometry, gm.geometryObjects[j].geometry
            expected = _seg_seg(*_segment(M[i], si.halfLength), *_segment(M[j], sj.halfLength))
            expected -= si.radius + sj.radius
            assert d[k] == pytest.approx(expected, abs=1e-5)
            seen_negative |= expected < -1e-3
    assert seen_negative


# ----------------------------------------------------------- configurations by hand
def test_flange_below_the_floor(robot: dhkin.Robot) -> None:
    """The tool pointing straight down, the flange placed by IK at height r6 ± 1 mm: the lowest
    point of the arm is the end cap of link 6's capsule, r6 = 0.099·0.65 m below the flange (the
    plate's face is at the flange). The floor z = 0 is hit by link 6 alone (−1 mm) at the lower
    pose and clear by +1 mm at the higher one (heights from the raw D-H product)."""
    home = robot.configuration("home")
    scene = Scene([Floor()])
    for offset, hits in ((-1e-3, True), (1e-3, False)):
        T = robot.fk(home)
        T[:3, 3] = [1.2, 0.0, _radius(6) + offset]
        q = robot.ik(T, q_seed=home)
        o, z = _dh_origins(robot, q)
        assert np.allclose(z[6], [0, 0, -1], atol=1e-9)
        lowest = o[6][2] - _radius(6)
        assert lowest == pytest.approx(offset, abs=1e-9)
        report = scene.check(robot, q)
        assert report.collides is hits
        assert (
            report.contacts == ()
            if not hits
            else ([(c.first, c.second) for c in report.contacts] == [("link_6", "floor")])
        )
        assert report.min_distance == pytest.approx(offset, abs=DIST_TOL)
        assert (report.closest.first, report.closest.second) == ("link_6", "floor")
        padded = Scene([Floor()], padding=0.002).check(robot, q)  # every shape 2 mm larger
        assert padded.collides and padded.min_distance == pytest.approx(
            offset - 0.002, abs=DIST_TOL
        )
    # q = 0: the flange hangs 0.5 m below the base plane
    q0 = np.zeros(6)
    o0, _ = _dh_origins(robot, q0)
    assert o0[6][2] < -0.5
    report = scene.check(robot, q0)
    assert ("flange", "floor") in {(c.first, c.second) for c in report.contacts}


def test_a_shallow_contact_says_its_depth(robot: dhkin.Robot) -> None:
    """Link 6 placed 20 µm into the floor (heights from the raw D-H product): the contact
    prints its depth to two significant digits, as the first contact of a sweep is printed,
    not as ``-0.0 mm``."""
    home = robot.configuration("home")
    T = robot.fk(home)
    T[:3, 3] = [1.2, 0.0, _radius(6) - 2e-5]
    q = robot.ik(T, q_seed=home)
    o, _ = _dh_origins(robot, q)
    depth_mm = (o[6][2] - _radius(6)) * 1e3
    assert depth_mm == pytest.approx(-0.02, abs=1e-6)
    (contact,) = Scene([Floor()]).check(robot, q).contacts
    assert str(contact) == f"link_6 / floor ({depth_mm:+.2g} mm)" == "link_6 / floor (-0.02 mm)"


def test_forearm_folded_into_the_upper_arm(robot: dhkin.Robot) -> None:
    """With J3 turned so that the forearm (z3) points back down the upper arm (x2), the forearm
    (1.016 m) is longer than the upper arm (0.870 m): the wrist passes the shoulder. Every pair
    reported is certified by a point found inside both shapes (closed-form inside tests, no
    coal); the neighbour with the forearm level (home) is free, by a lower bound without coal."""
    home = robot.configuration("home")
    scene = Scene()
    folded = None
    for q3 in np.radians([-90.0, 90.0]):
        q = home.copy()
        q[2] = q3
        _, z = _dh_origins(robot, q)
        T = robot.dh.link_transforms(q)
        x2 = (T[0] @ T[1])[:3, 0]
        if z[3] @ x2 < -1 + 1e-12:
            folded = q
    assert folded is not None
    report = scene.check(robot, folded)
    pairs = {(c.first, c.second) for c in report.contacts}
    assert ("link_2", "link_4") in pairs and ("link_2", "flange") in pairs
    geometry = _cached_geometry(robot)
    gm = geometry.model
    M = _placements(robot, gm, folded)
    for a, b in pairs:
        depth = min(
            _overlap_depth(
                (gm.geometryObjects[i].geometry, M[i]), (gm.geometryObjects[j].geometry, M[j])
            )
            for i, j in geometry.object_pairs
            if (geometry.links[i], geometry.links[j]) == (a, b)
        )
        assert depth < -1e-3, (a, b)
    assert _lower_bound(robot, scene, home) > 0
    assert not scene.check(robot, home).collides


def test_box_at_the_flange(robot: dhkin.Robot) -> None:
    """A 0.1 m box centred on the flange collides with the flange plate and link 6; moved 0.4 m
    out along the tool axis it is free (a lower bound without coal says so too)."""
    q = robot.configuration("check")
    T = robot.fk(q)
    at = np.eye(4)
    at[:3, 3] = T[:3, 3]
    report = Scene([Box("box", [0.1, 0.1, 0.1], at)]).check(robot, q)
    assert {("flange", "box"), ("link_6", "box")} <= {(c.first, c.second) for c in report.contacts}
    away = at.copy()
    away[:3, 3] += 0.4 * T[:3, 2]
    scene = Scene([Box("box", [0.1, 0.1, 0.1], away)])
    assert _lower_bound(robot, scene, q, obstacles_only=True) > 0
    free = scene.check(robot, q)
    assert not free.collides


def _samples(shape: object, M: pin.SE3, spacing: float) -> np.ndarray:
    """Points on the surface of a capsule, cylinder or box, no surface point farther than
    ``spacing`` [m] from one of them."""
    pts: list[np.ndarray] = []

    def ring(radius: float, z: float) -> np.ndarray:
        n = max(8, int(2 * np.pi * radius / spacing) + 1)
        a = np.linspace(0, 2 * np.pi, n, endpoint=False)
        return np.column_stack([radius * np.cos(a), radius * np.sin(a), np.full(n, z)])

    if isinstance(shape, (coal.Capsule, coal.Cylinder)):
        h, r = shape.halfLength, shape.radius
        for z in np.linspace(-h, h, max(2, int(2 * h / spacing) + 1)):
            pts.append(ring(r, z))
        if isinstance(shape, coal.Capsule):  # the half-spheres, ring by ring
            for phi in np.linspace(0, np.pi / 2, max(2, int(np.pi / 2 * r / spacing) + 1)):
                pts += [
                    ring(r * math.cos(phi), h + r * math.sin(phi)),
                    ring(r * math.cos(phi), -h - r * math.sin(phi)),
                ]
        else:  # the two discs, ring by ring
            for rr in np.linspace(0, r, max(2, int(r / spacing) + 1)):
                pts += [ring(rr, h), ring(rr, -h)]
    else:
        hs = np.asarray(shape.halfSide)
        axes = [np.linspace(-x, x, max(2, int(2 * x / spacing) + 1)) for x in hs]
        for k in range(3):
            u, v = [axes[m] for m in range(3) if m != k]
            U, V = np.meshgrid(u, v)
            for side in (-1, 1):
                face = np.zeros((U.size, 3))
                face[:, [m for m in range(3) if m != k]] = np.column_stack([U.ravel(), V.ravel()])
                face[:, k] = side * hs[k]
                pts.append(face)
    local = np.vstack(pts)
    return local @ M.rotation.T + M.translation


def _distance_to(shape: object, M: pin.SE3, p: np.ndarray) -> np.ndarray:
    """Exact distances [m] from points ``p`` outside a capsule, cylinder or box to it."""
    local = (p - M.translation) @ M.rotation
    if isinstance(shape, coal.Capsule):
        z = np.clip(local[:, 2], -shape.halfLength, shape.halfLength)
        return np.linalg.norm(local - np.column_stack([0 * z, 0 * z, z]), axis=1) - shape.radius
    if isinstance(shape, coal.Cylinder):
        radial = np.maximum(np.hypot(local[:, 0], local[:, 1]) - shape.radius, 0)
        axial = np.maximum(np.abs(local[:, 2]) - shape.halfLength, 0)
        return np.hypot(radial, axial)
    return np.linalg.norm(np.maximum(np.abs(local) - np.asarray(shape.halfSide), 0), axis=1)


def _lower_bound(
    robot: dhkin.Robot, scene: Scene, q: np.ndarray, obstacles_only: bool = False
) -> float:
    """A lower bound [m] of every checked distance at q, without coal: one shape's surface
    sampled 4 mm apart, exact closed-form distances from the samples to the other shape, minus
    the spacing (a distance to a convex set changes by at most the step). > 0 proves no contact
    (the samples lie outside the other shape, where the closed forms are exact)."""
    geometry = _cached_geometry(robot)
    gm = geometry.model
    M = _placements(robot, gm, q)
    spacing = 4e-3
    shapes = [gm.geometryObjects[i].geometry for i in range(gm.ngeoms)]
    samples = [_samples(shapes[i], M[i], spacing) for i in range(gm.ngeoms)]
    best = math.inf
    if not obstacles_only:
        for i, j in geometry.object_pairs:
            a, b = (i, j) if len(samples[i]) < len(samples[j]) else (j, i)
            best = min(best, float(_distance_to(shapes[b], M[b], samples[a]).min()))
    for o in scene.obstacles:
        assert isinstance(o, Box)
        T, box = pin.SE3(o.T_world_obstacle), coal.Box(*o.size)
        for i in range(gm.ngeoms):
            if geometry.moving[i]:
                best = min(best, float(_distance_to(box, T, samples[i]).min()))
    return best - spacing


# ---------------------------------------------------------------- the exclusion list
EXPECTED_EXCLUSIONS = {
    ("base_link", "link_1"): "adjacent",
    ("link_1", "link_2"): "adjacent",
    ("link_2", "link_3"): "adjacent",
    ("link_3", "link_4"): "adjacent",
    ("link_4", "link_5"): "adjacent",
    ("link_5", "link_6"): "adjacent",
    ("link_6", "flange"): "same joint",
    ("link_4", "link_6"): "always in contact",  # both hold the wrist centre
    ("link_5", "flange"): "constant distance",  # J6 turns the plate about its own axis
    ("link_3", "link_5"): "out of reach",
    ("link_3", "link_6"): "out of reach",
    ("link_3", "flange"): "out of reach",  # the wrist turns about a point 1.016 m away
}

# one configuration [deg] within the limits where each checked pair collides (found by a seeded
# random search; the test below checks each)
WITNESSES = {
    ("base_link", "link_2"): [64, -76, 84, -165, 95, -314],
    ("base_link", "link_3"): [132, -65, 177, -175, 104, -297],
    ("base_link", "link_4"): [-133, -44, 245, 66, -35, 116],
    ("base_link", "link_5"): [-86, 119, -134, 173, -9, 172],
    ("base_link", "link_6"): [-126, 96, 236, -314, -33, 228],
    ("base_link", "flange"): [143, 16, -55, 296, 96, -269],
    ("link_1", "link_3"): [136, -85, 223, -197, 16, -67],
    ("link_1", "link_4"): [-68, 98, 239, 90, 95, 302],
    ("link_1", "link_5"): [-23, -24, -51, -210, 60, -119],
    ("link_1", "link_6"): [150, 73, 273, -190, -71, 99],
    ("link_1", "flange"): [-37, 23, 245, 189, 58, 129],
    ("link_2", "link_4"): [-95, -18, 192, 5, 2, -190],
    ("link_2", "link_5"): [47, 107, -90, 254, 99, 65],
    ("link_2", "link_6"): [157, 132, 277, 198, -99, -21],
    ("link_2", "flange"): [127, 128, 275, 130, -104, 258],
    ("link_4", "flange"): [-43, 70, 110, 318, 123, 161],
}


def test_exclusion_list_is_the_derived_one(geometry: dhkin.collision.RobotGeometry) -> None:
    assert dict(geometry.excluded) == EXPECTED_EXCLUSIONS
    names = geometry.link_names
    every = {(a, b) for k, a in enumerate(names) for b in names[k + 1 :]}
    assert set(geometry.checked) == every - set(EXPECTED_EXCLUSIONS)
    assert set(geometry.checked) == set(WITNESSES)


def test_excluded_pairs_never_separate_or_never_meet(
    robot: dhkin.Robot, geometry: dhkin.collision.RobotGeometry
) -> None:
    """On 300 configurations other than those of the derivation: adjacent and always-in-contact
    pairs touch at every one; same-joint pairs keep their relative placement; the
    constant-distance pair keeps its distance; out-of-reach pairs stay apart, their wrist-side
    shapes within the ball about the wrist centre (the J4/J5/J6 axes' common point, the origin of
    D-H frame 4) that link 3's shapes never reach."""
    gm = pin.GeometryModel(geometry.model)
    objects: dict[str, list[int]] = {}
    for i, link in enumerate(geometry.links):
        objects.setdefault(link, []).append(i)
    index = {}
    for pair in EXPECTED_EXCLUSIONS:
        for i in objects[pair[0]]:
            for j in objects[pair[1]]:
                index[(i, j)] = gm.addCollisionPair(pin.CollisionPair(i, j)) or len(index)
    pairs = [(cp.first, cp.second) for cp in gm.collisionPairs]
    data, gdata = robot.model.createData(), pin.GeometryData(gm)
    first = None
    for q in random_q(robot, 300, seed=99):
        pin.computeCollisions(robot.model, data, gm, gdata, q, False)
        pin.computeDistances(robot.model, data, gm, gdata, q)
        o, _ = _dh_origins(robot, q)
        M = [pin.SE3(m) for m in gdata.oMg]
        touching: dict[tuple[str, str], bool] = {}
        dist: dict[tuple[str, str], float] = {}
        for k, (i, j) in enumerate(pairs):
            link_pair = (geometry.links[i], geometry.links[j])
            touching[link_pair] = (
                touching.get(link_pair, False) or gdata.collisionResults[k].isCollision()
            )
            dist[link_pair] = min(
                dist.get(link_pair, math.inf), gdata.distanceResults[k].min_distance
            )
        relative = M[objects["link_6"][0]].actInv(M[objects["flange"][0]]).homogeneous
        if first is None:
            first = (relative, dist[("link_5", "flange")])
        for pair, reason in EXPECTED_EXCLUSIONS.items():
            if reason in ("adjacent", "always in contact"):
                assert touching[pair], (pair, q)
            elif reason == "out of reach":
                assert dist[pair] > 0.3, (pair, q)
                for i in objects[pair[1]]:  # inside 0.3 m of the wrist centre
                    assert np.linalg.norm(_surface_points(gm, M, i) - o[4], axis=1).max() < 0.3
        assert np.allclose(relative, first[0], atol=1e-12)
        assert dist[("link_5", "flange")] == pytest.approx(first[1], abs=1e-5)
        assert first[1] > 0.05


def test_every_checked_pair_collides_somewhere(robot: dhkin.Robot) -> None:
    scene = Scene()
    for pair, q_deg in WITNESSES.items():
        q = np.radians(q_deg)
        assert robot.check_limits(q).ok
        report = scene.check(robot, q)
        assert pair in {(c.first, c.second) for c in report.contacts}, pair


# ----------------------------------------------------------------------------- paths
def _all_points(robot: dhkin.Robot, q: np.ndarray) -> np.ndarray:
    geometry = _cached_geometry(robot)
    M = _placements(robot, geometry.model, q)
    return np.vstack([_surface_points(geometry.model, M, i) for i in range(geometry.model.ngeoms)])


def test_lever_arms_bound_every_point_speed(robot: dhkin.Robot) -> None:
    """|Δp| ≤ Σ_j R_j·|Δq_j| for every surface point and small random joint steps (the bound
    check_path integrates), and the bound is not loose by more than 3× for J1 alone."""
    bound = Scene()._bind(robot)
    R = bound.levers
    rng = np.random.default_rng(4)
    for q in random_q(robot, 20, seed=8):
        dq = rng.normal(size=6) * 1e-4
        moved = np.linalg.norm(_all_points(robot, q + dq) - _all_points(robot, q), axis=1).max()
        assert moved <= np.abs(dq) @ R * (1 + 1e-9)
    home = robot.configuration("home")
    step = np.zeros(6)
    step[0] = 1e-4
    moved = np.linalg.norm(_all_points(robot, home + step) - _all_points(robot, home), axis=1).max()
    assert moved > R[0] * 1e-4 / 3


def test_check_path_steps_move_no_point_more_than_allowed(robot: dhkin.Robot) -> None:
    """Between consecutive checked instants of the Table 5 plan, no surface point moves more than
    the resolution, or the clearance at the earlier instant where the step used it (measured at
    intermediate times from Pinocchio's placements)."""
    res = 0.01
    scene = Scene([Floor()])
    traj = hybrid_353(TABLE5, [2.0, 2.0, 2.0])
    report = scene.check_path(robot, traj, res)
    assert not report.collides
    bound = scene._bind(robot)
    times = report.times
    assert np.all(np.diff(times) > 0) and times[0] == 0 and times[-1] == traj.duration
    for a, b in list(itertools.pairwise(times))[::13]:
        qa = traj.evaluate(a)
        allowed = max(res, bound.clearance(bound.distances(qa)))
        pa = _all_points(robot, qa)
        for t in np.linspace(a, b, 6)[1:]:
            moved = np.linalg.norm(_all_points(robot, traj.evaluate(t)) - pa, axis=1).max()
            assert moved <= allowed * (1 + 1e-9), (a, b, t)


def _dense_first_contact(
    robot: dhkin.Robot, scene: Scene, traj, t0: float, t1: float, dt: float
) -> float | None:
    times = np.arange(t0, t1, dt)
    collides, _ = scene.check_batch(robot, traj.evaluate(times))
    hits = np.flatnonzero(collides)
    return float(times[hits[0]]) if len(hits) else None


def test_check_path_finds_a_box_across_the_motion_at_the_right_time(robot: dhkin.Robot) -> None:
    """A box placed across the Table 5 motion (0.1 m above where the flange is at t = 3 s) is hit
    first at the time dense sampling (every 0.2 ms) finds, within the resolution of motion; the
    same plan with the box 1 m away is free, and dense sampling agrees."""
    res = 0.005
    traj = hybrid_353(TABLE5, [2.0, 2.0, 2.0])
    T = np.eye(4)
    T[:3, 3] = robot.fk(traj.evaluate(3.0))[:3, 3] + [0, 0, 0.1]
    scene = Scene([Floor(), Box("box", [0.2, 0.2, 0.2], T)])
    report = scene.check_path(robot, traj, res)
    assert report.collides and 0 < report.time < 3.0
    assert {c.second for c in report.contacts} == {"box"}
    assert report.time_free is not None and report.time_free < report.time
    truth = _dense_first_contact(robot, scene, traj, 0.0, 3.0, 2e-4)
    assert truth is not None
    moved = np.linalg.norm(
        _all_points(robot, traj.evaluate(truth)) - _all_points(robot, traj.evaluate(report.time)),
        axis=1,
    ).max()
    assert moved <= res
    assert scene.check(robot, traj.evaluate(report.time)).collides
    assert not scene.check(robot, traj.evaluate(report.time_free)).collides
    far = T.copy()
    far[:3, 3] += [0, 0, 1.0]
    free_scene = Scene([Floor(), Box("box", [0.2, 0.2, 0.2], far)])
    assert not free_scene.check_path(robot, traj, res).collides
    assert _dense_first_contact(robot, free_scene, traj, 0.0, traj.duration, 1e-3) is None


def test_single_joint_sweep_hits_a_sphere_where_the_circle_meets_it(robot: dhkin.Robot) -> None:
    """J1 alone turns the home pose by 90° (a quintic, 2 s). A sphere of radius ρ centred on the
    circle of the flange origin (tool down), at 60°, level with the flange, is first touched by
    the flange plate's lower rim (radius 0.9·r, wider than link 6's capsule): when the chord
    from the flange to the centre is ρ + 0.9·r, at q1 = 60° − 2·asin((ρ + 0.9·r)/(2·a)), a the
    circle's radius from the D-H product. check_path finds it within the resolution."""
    home = robot.configuration("home")
    end = home.copy()
    end[0] = np.pi / 2
    traj = quintic(home, end, 2.0)
    o, _ = _dh_origins(robot, home)
    a = math.hypot(o[6][0], o[6][1])
    start = math.atan2(o[6][1], o[6][0])  # −3 mm lateral offset: not quite on the x axis
    rho = 0.05
    angle = math.radians(60)
    centre = np.array([a * math.cos(start + angle), a * math.sin(start + angle), o[6][2]])
    scene = Scene([Sphere("ball", rho, centre)])
    expected_q1 = angle - 2 * math.asin((rho + 0.9 * R_BASE) / (2 * a))
    report = scene.check_path(robot, traj, 1e-3)
    assert report.collides
    q1 = float(report.q[0])
    R = scene._bind(robot).levers
    assert abs(q1 - expected_q1) * R[0] <= 1e-3


# ---------------------------------------------------------------- batches and IK
def test_batch_matches_single_checks(robot: dhkin.Robot) -> None:
    scene = Scene.from_toml(M710_DIR / "cell.toml")
    Q = random_q(robot, 150, seed=21)
    collides, d = scene.check_batch(robot, Q, distance=True)
    single = [scene.check(robot, q) for q in Q]
    assert np.array_equal(collides, [s.collides for s in single])
    assert np.allclose(d, [s.min_distance for s in single], atol=DIST_TOL)
    assert 0 < collides.sum() < len(Q)
    plain, nan = scene.check_batch(robot, Q, threads=min(2, usable_cores()))
    assert np.array_equal(plain, collides) and np.isnan(nan).all()
    assert not collides.flags.writeable


def test_ik_all_with_a_scene_keeps_only_free_solutions(robot: dhkin.Robot) -> None:
    """The check pose's 32 IK solutions: a sphere on the elbow (J3 axis) of the first solution
    removes the solutions of that branch, whose elbows are there too, and only those."""
    q_check = robot.configuration("check")
    T = robot.fk(q_check)
    every = robot.ik_all(T)
    o, _ = _dh_origins(robot, every[0])
    scene = Scene([Sphere("ball", 0.05, o[2])])
    kept = robot.ik_all(T, scene=scene)
    assert np.array_equal(kept, scene.filter(robot, every))
    assert not hasattr(scene, "ik_all")  # one spelling: robot.ik_all(T, scene=scene)
    elbows = np.array([_dh_origins(robot, q)[0][2] for q in every])
    at_ball = np.linalg.norm(elbows - o[2], axis=1) < 1e-9
    assert 0 < at_ball.sum() < len(every)
    assert np.array_equal(kept, every[~at_ball])
    assert not any(scene.check(robot, q).collides for q in kept)


# ------------------------------------------------------------------------ scene files
def test_cell_file_reads_as_written() -> None:
    scene = Scene.from_toml(M710_DIR / "cell.toml")
    assert [o.name for o in scene.obstacles] == ["floor", "table", "fixture", "lamp", "fence_post"]
    fixture = scene["fixture"]
    assert np.allclose(fixture.size, [0.5, 0.5, 1.0])
    assert np.allclose(fixture.T_world_obstacle[:3, 3], [-1.1, 0, 0.5])
    assert np.allclose(
        fixture.T_world_obstacle[:3, :3], pin.rpy.rpyToMatrix(0, 0, math.radians(30))
    )
    assert scene["lamp"].radius == 0.15 and scene["fence_post"].length == 2.0


def test_scene_units_and_errors(tmp_path) -> None:
    p = tmp_path / "cell.toml"
    p.write_text(
        '[units]\nlength = "mm"\n[[sphere]]\nname = "s"\nradius = 50\nxyz = [1000, 0, 0]\n'
    )
    s = Scene.from_toml(p)["s"]
    assert s.radius == pytest.approx(0.05) and np.allclose(s.T_world_obstacle[:3, 3], [1, 0, 0])
    bad = {
        '[[box]]\nname = "b"\nsizes = [1, 1, 1]\n': r"box\[0\]\.sizes.*did you mean 'size'",
        '[[box]]\nname = "b"\nsize = [1, -1, 1]\n': r"size.*edge lengths > 0",
        '[[box]]\nname = "b"\nsize = [1, 1]\n': r"box\[0\]\.size.*3 finite numbers",
        "[flor]\nheight = 0\n": r"flor.*did you mean 'floor'",
        '[units]\nlength = "inch"\n': r"units\.length.*one of m, cm, mm",
        '[[sphere]]\nname = "a"\nradius = 1\n[[box]]\nname = "a"\nsize = [1, 1, 1]\n': (
            r"unique obstacle names"
        ),
        "not = toml = at all": r"a TOML scene file",
    }
    for text, message in bad.items():
        p.write_text(text)
        with pytest.raises(InvalidInputError, match=message):
            Scene.from_toml(p)
    with pytest.raises(InvalidInputError, match="readable scene file"):
        Scene.from_toml(tmp_path / "missing.toml")


def test_bad_arguments_are_named(robot: dhkin.Robot) -> None:
    scene = Scene([Floor()])
    with pytest.raises(InvalidInputError, match=r"^q: "):
        scene.check(robot, [0, 0, 0])
    traj = hybrid_353(TABLE5, [2.0, 2.0, 2.0])
    for value in (0, -1, float("nan"), "5 mm"):
        with pytest.raises(InvalidInputError, match="resolution"):
            scene.check_path(robot, traj, value)
    with pytest.raises(InvalidInputError, match=r"resolution.*at least .* m for this trajectory"):
        scene.check_path(robot, traj, 1e-9)
    with pytest.raises(InvalidInputError, match="traj"):
        scene.check_path(robot, np.zeros((3, 6)))
    with pytest.raises(InvalidInputError, match="traj.*6 joints"):
        scene.check_path(robot, quintic([0, 0], [1, 1], 1.0))
    with pytest.raises(InvalidInputError, match="robot"):
        scene.check("m710ic50", np.zeros(6))
    with pytest.raises(InvalidInputError, match="radius"):
        Sphere("s", -1.0)
    with pytest.raises(InvalidInputError, match="T_world_cylinder"):
        Cylinder("c", 0.1, 1.0, np.ones((4, 4)))
    with pytest.raises(InvalidInputError, match="obstacles"):
        Scene(["box"])
    with pytest.raises(InvalidInputError, match="threads"):
        scene.check_batch(robot, np.zeros((2, 6)), threads=0)


def test_urdf_collision_elements_are_used(tmp_path) -> None:
    """A URDF with <collision> elements gets those shapes; one without them and without a D-H
    table is refused."""
    text = (M710_DIR / "m710ic50_paper.urdf").read_text()
    plain = tmp_path / "plain.urdf"
    plain.write_text(text)
    with pytest.raises(UnsupportedRobotError, match="collision") as info:
        Scene().check(dhkin.load(plain), np.zeros(6))
    assert info.value.kind is UnsupportedKind.NO_COLLISION_GEOMETRY
    box = (
        '<collision><origin xyz="0 0 0.1" rpy="0 0 0"/><geometry><box size="0.2 0.2 0.2"/>'
        "</geometry></collision>"
    )
    for link in ("link_2", "link_4", "link_6"):
        text = text.replace(f'<link name="{link}">', f'<link name="{link}">{box}')
    with_collision = tmp_path / "collision.urdf"
    with_collision.write_text(text)
    r = dhkin.load(with_collision)
    geometry = robot_geometry(r)
    assert geometry.source == "urdf <collision>"
    assert geometry.link_names == ("link_2", "link_4", "link_6")
    assert not Scene().check(r, np.radians([0, 90, 0, 0, 90, 0])).collides


def test_trajectory_starting_in_contact(robot: dhkin.Robot) -> None:
    scene = Scene([Floor()])
    traj = quintic(np.zeros(6), robot.configuration("home"), 2.0)
    report = scene.check_path(robot, traj)
    assert report.collides and report.time == 0.0 and report.time_free is None


def test_time_optimal_plan_touches_the_floor_of_the_cell(robot: dhkin.Robot) -> None:
    """The time-optimal 3-5-3 of Table 5 overshoots further than the 2 s plan and dips link 6
    below the floor; dense sampling finds the same first contact."""
    limits = robot.limits()
    best = time_optimal_353(TABLE5, limits)
    scene = Scene.from_toml(M710_DIR / "cell.toml")
    report = scene.check_path(robot, best)
    assert report.collides and [(c.first, c.second) for c in report.contacts] == [
        ("link_6", "floor")
    ]
    truth = _dense_first_contact(robot, scene, best, 0.0, best.duration, 2e-4)
    moved = np.linalg.norm(
        _all_points(robot, best.evaluate(truth)) - _all_points(robot, best.evaluate(report.time)),
        axis=1,
    ).max()
    assert moved <= report.resolution


def test_robot_is_placed_by_its_base_frame() -> None:
    """A robot whose base is 0.5 m above the world origin (``T_world_base``) and rotated 90°
    about z sees a floor at z = 0 as a robot at the origin sees a floor at z = −0.5 m, and a box
    at world (0, 1.2, h) where the unmoved robot sees it at (1.2, 0, h − 0.5)."""
    moved = dhkin.load(PAPER_ROBOT)
    T = np.eye(4)
    T[:3, :3] = [[0, -1, 0], [1, 0, 0], [0, 0, 1]]
    T[2, 3] = 0.5
    moved = moved.with_base(T)
    plain = dhkin.load(PAPER_ROBOT)
    box_world, box_base = np.eye(4), np.eye(4)
    box_world[:3, 3] = [0.0, 1.2, 1.0]
    box_base[:3, 3] = [1.2, 0.0, 0.5]
    for q in [*random_q(plain, 10, seed=2), plain.configuration("home")]:
        a = Scene([Floor(0.0), Box("b", [0.3, 0.3, 0.3], box_world)]).check(moved, q)
        b = Scene([Floor(-0.5), Box("b", [0.3, 0.3, 0.3], box_base)]).check(plain, q)
        assert a.collides == b.collides
        assert a.min_distance == pytest.approx(b.min_distance, abs=DIST_TOL)
        assert [(c.first, c.second) for c in a.contacts] == [
            (c.first, c.second) for c in b.contacts
        ]


def test_modified_table_shapes_follow_its_frames() -> None:
    """Craig's modified table of the Puma 560: link k's capsules run from joint k's origin along
    its x axis by a_k, then to joint k+1's origin (Pinocchio's joint placements); every link pair
    is classified, and a check runs."""
    from dhkin.dh import table_from_arrays
    from dhkin.registry import from_table

    h = math.pi / 2
    table = table_from_arrays(
        "puma560_mdh", alpha=[0, -h, 0, -h, h, -h], a=[0, 0, 0.4318, 0.0203, 0, 0],
        d=[0, 0, 0.15005, 0.4318, 0, 0], lower=[-3] * 6, upper=[3] * 6, convention="modified",
    )  # fmt: skip
    puma = from_table(table)
    geometry = robot_geometry(puma)
    gm = geometry.model
    data = puma.model.createData()
    capsules = [o for o in gm.geometryObjects if isinstance(o.geometry, coal.Capsule)]
    assert len(capsules) == 4  # a2, d3 (link 2); a3, d4 (link 3)
    for q in random_q(puma, 3, seed=1):
        pin.forwardKinematics(puma.model, data, q)
        M = _placements(puma, gm, q)
        for i, obj in enumerate(gm.geometryObjects):
            if not isinstance(obj.geometry, coal.Capsule):
                continue
            k = int(obj.parentJoint)
            o, x = data.oMi[k].translation, data.oMi[k].rotation[:, 0]
            corner = o + table.a[k] * x if k < 6 else o
            nxt = data.oMi[k + 1].translation
            ends = sorted(map(tuple, _segment(M[i], obj.geometry.halfLength)))
            legs = [sorted([tuple(o), tuple(corner)]), sorted([tuple(corner), tuple(nxt)])]
            assert any(np.allclose(ends, leg, atol=1e-12) for leg in legs), obj.name
    names = geometry.link_names
    assert len(geometry.checked) + len(geometry.excluded) == len(names) * (len(names) - 1) // 2
    assert isinstance(Scene([Floor(-1.0)]).check(puma, np.zeros(6)).collides, bool)


def test_a_scene_may_be_shared_by_threads(robot: dhkin.Robot) -> None:
    """Four threads checking through one scene get what one thread gets (each thread computes
    in buffers of its own; the batch pool is used by one call at a time)."""
    from concurrent.futures import ThreadPoolExecutor

    scene = Scene.from_toml(M710_DIR / "cell.toml")
    Q = random_q(robot, 200, seed=31)
    expected = [scene.check(robot, q).min_distance for q in Q]
    batch = scene.check_batch(robot, Q).collides

    def work(k: int) -> tuple[list[float], np.ndarray]:
        rows = Q[k::4]
        return [scene.check(robot, q).min_distance for q in rows], scene.check_batch(
            robot, Q
        ).collides

    with ThreadPoolExecutor(4) as pool:
        results = list(pool.map(work, range(4)))
    for k, (distances, collides) in enumerate(results):
        assert np.allclose(distances, expected[k::4], atol=DIST_TOL)
        assert np.array_equal(collides, batch)


def test_path_scan_gives_the_exact_clearance(robot: dhkin.Robot) -> None:
    """The branch and bound check_path uses at each instant (coal's lower bounds, exact distances
    only where a bound could be the smallest) gives what every pair's distance gives."""
    scene = Scene.from_toml(M710_DIR / "cell.toml")
    bound = scene._bind(robot)
    n_free = 0
    for q in random_q(robot, 60, seed=41):
        hit, clear, d_min, k_min = bound.scan(q)
        d = bound.distances(q)
        if hit:
            assert scene.check(robot, q).collides
            continue
        n_free += 1
        assert d_min == pytest.approx(d.min(), abs=DIST_TOL)
        assert d[k_min] == pytest.approx(d.min(), abs=DIST_TOL)
        assert clear == pytest.approx(bound.clearance(d), abs=DIST_TOL)
    assert n_free >= 10


@pytest.mark.parametrize("link_radius", [0.05, 0.2])
def test_a_custom_link_radius_sizes_the_capsules_as_it_sizes_the_visuals(
    link_radius: float,
) -> None:
    """The URDF's visual cylinders and the collision shapes of a table written with a custom
    ``link_radius``: per link, the capsule radius is the segment cylinder's radius, and the
    housing cylinder the housing visual's (the visuals are written to the micrometre)."""
    from lxml import etree

    from dhkin.registry import from_table
    from dhkin.urdf import table_to_urdf

    table = dhkin.load_table(M710_DIR / "dh.toml")
    text = table_to_urdf(table, link_radius)
    visual = {
        v.get("name"): float(v.find("geometry/cylinder").get("radius"))
        for v in etree.fromstring(text.encode()).iter("visual")
        if v.find("geometry/cylinder") is not None
    }
    geometry = robot_geometry(from_table(table, text), link_radius=link_radius)
    default = robot_geometry(from_table(table))
    assert geometry.radius == link_radius and default.radius == R_BASE
    seen = 0
    for obj, link, base in zip(
        geometry.model.geometryObjects, geometry.links, default.model.geometryObjects
    ):
        shape = obj.geometry
        if isinstance(shape, coal.Capsule):
            drawn = visual[f"{link}_segment{obj.name[-1]}"]
        elif obj.name.endswith("housing"):
            drawn = visual[f"{link}_housing"]
        elif obj.name == "flange/plate":
            drawn = visual["flange_plate"]
        else:
            continue
        seen += 1
        assert shape.radius == pytest.approx(drawn, abs=5e-7)
        # the default's shape, scaled by the same factor as the radius
        assert shape.radius == pytest.approx(base.geometry.radius * link_radius / R_BASE, rel=1e-12)
    assert seen >= 12
