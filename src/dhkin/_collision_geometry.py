"""Collision geometry of a robot: convex shapes per link and the link pairs that are not checked.

Where the shapes come from (:func:`robot_geometry`):

* a robot whose URDF has ``<collision>`` elements (``ur5``, ``panda``, a URDF file): those
  elements. Their mesh files are resolved and checked as every file a model names is
  (:mod:`dhkin._meshes`: relative paths, ``package://`` through ``DHKIN_PACKAGE_PATH``,
  ``ROS_PACKAGE_PATH`` and example-robot-data, nothing outside the robot's asset folders), then
  loaded by Pinocchio; each mesh becomes its **convex hull** (coal's Qhull), the primitives
  (box, cylinder, sphere) stay as they are, and ``padding`` is coal's swept-sphere radius of
  every shape (the shape grown by that margin in every direction). Convex shapes because coal's
  GJK/EPA then give the signed distance, the penetration depth included, that the checks report
  and ``check_path`` steps by; two meshes (BVHs) in contact give 0, not their depth, and on the
  UR5 the meshes are 18× slower to test and 170× slower to measure than their hulls (0.77 ms
  against 43 µs for a yes/no check of 300 random configurations, 16.6 ms against 97 µs for every
  distance, per configuration). A hull holds its mesh, so a contact is never missed; where a
  link is concave it reports contact early (up to 38 mm from the UR5 upper arm's and forearm's
  meshes, in the hollow between the tube and the joint housings; the Panda's collision meshes
  are convex already);
* otherwise a robot built from a D-H table: capsules along its links, cylinders at its joints,
  a box for the base and a plate for the flange, beside its visuals and from the same numbers
  (:mod:`dhkin._collision_capsules`); ``padding`` [m] is added to every radius and half-size.

Which link pairs are not checked (:attr:`RobotGeometry.excluded`, with the reason) is derived, not
listed by hand:

* ``"same joint"``: two links moved by the same joint (the flange and link 6) never move relative
  to each other;
* ``"adjacent"``: a joint's parent and child links; the parent's last offset ends on the joint
  axis inside the child's housing, so the two touch at every configuration;
* ``"always in contact"``: any other pair found in contact at every one of
  :data:`EXCLUSION_SAMPLES` configurations drawn uniformly within the joint limits (seed 0, plus
  the named configurations): on the M-710iC/50, links 4 and 6, which both hold the wrist centre
  (link 5 has no offset), so that a check of that pair would report a collision everywhere;
* ``"constant distance"``: a pair apart, at the same distance at
  :data:`CONSTANT_DISTANCE_SAMPLES` sampled configurations: it moves only in ways its shapes are
  symmetric to (link 5 and the flange plate, which J6 turns about its own axis);
* ``"out of reach"``: a pair whose downstream link turns about a point fixed in the upstream
  one (every joint axis between them passes through it: the wrist centre for link 3 against
  links 5, 6 and the flange), inside a ball about that point that the upstream link's shapes
  do not meet.

Every other pair of links is checked, each pair of their shapes. The tests show both directions:
an excluded pair is in contact at thousands of other configurations (or structurally adjacent),
and every checked pair of the M-710iC/50 collides at some configuration within the limits.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

import coal
import numpy as np
import pinocchio as pin

from dhkin._collision_capsules import dh_shapes
from dhkin._meshes import UrdfGeometry
from dhkin._validate import FloatArray, real_number
from dhkin.errors import MeshError, UnsupportedKind, UnsupportedRobotError
from dhkin.geometry import axes_from_jacobian

if TYPE_CHECKING:
    from dhkin.robot import Robot

EXCLUSION_SAMPLES = 1000  # configurations sampled to find the pairs in contact everywhere
CONSTANT_DISTANCE_SAMPLES = 64  # configurations sampled to find the pairs at a fixed distance
# [m] coal's GJK distances of curved shapes scatter by ~1e-7 m (its tolerance is 1e-6): a pair
# whose distance varies less than this over the samples does not move relative to the other
CONSTANT_DISTANCE_TOL = 1e-5
_EXCLUSION_SEED = 0
# a collision mesh thinner than this, relative to its size (the smallest over the largest
# singular value of its centred vertices), is refused as flat
FLAT_MESH_RTOL = 1e-6
MAX_PADDING = 10.0  # [m]: a margin beyond any arm's reach, where the shapes' sizes stay finite


def padding_margin(value: Any) -> float:
    """``value`` as a safety margin [m]: a finite real number from 0 to :data:`MAX_PADDING`."""
    expected = f"a finite margin from 0 to {MAX_PADDING:g} [m]"
    return real_number(value, "padding", expected, minimum=0.0, maximum=MAX_PADDING)


LinkPair = tuple[str, str]


@dataclass(frozen=True)
class RobotGeometry:
    """The collision shapes of one robot and the link pairs checked.

    Attributes:
        model: Pinocchio ``GeometryModel`` of the robot's shapes (no pairs: a scene adds its own).
        links: the link name of each geometry object, in the model's order.
        moving: per object, whether its placement changes with q (a shape on the base, or one
            turning about its own axis of symmetry on the J1 axis, does not move).
        source: ``"urdf <collision>"`` (meshes as their convex hulls) or ``"D-H capsules"``.
        radius: the base radius ``r`` of the D-H shapes [m] (NaN for URDF shapes).
        padding: margin added to every shape [m].
        checked: link pairs (in model order) whose shapes are checked against each other.
        excluded: link pair → reason (``"same joint"``, ``"adjacent"``, ``"always in contact"``).
        object_pairs: the object index pairs of the checked link pairs.
    """

    model: Any
    links: tuple[str, ...]
    moving: tuple[bool, ...]
    source: str
    radius: float
    padding: float
    checked: tuple[LinkPair, ...]
    excluded: Mapping[LinkPair, str]
    object_pairs: tuple[tuple[int, int], ...]

    @property
    def link_names(self) -> tuple[str, ...]:
        """Every link that has a shape, in model order."""
        return tuple(dict.fromkeys(self.links))


def _urdf_loader(robot: Robot) -> UrdfGeometry | None:
    """The loader of the robot's URDF geometry (the one it was loaded with), or ``None``."""
    loader = getattr(robot, "_visual_loader", None)
    if isinstance(loader, UrdfGeometry):
        return loader
    return UrdfGeometry(robot.model, robot.urdf) if robot.urdf else None


def _convex(obj: Any) -> Any:
    """The convex shape of a URDF collision object: the convex hull of a mesh (coal's Qhull),
    else a copy of its primitive (so that padding one model pads no other)."""
    shape = obj.geometry
    if not isinstance(shape, coal.BVHModelBase):
        return shape.clone()
    # Qhull is given only solids: on points within ~3e-8 (relative) of a plane coal 3.0 crashes
    points = np.asarray(shape.vertices(), dtype=float)
    if len(points) >= 4:
        spread = np.linalg.svd(points - points.mean(axis=0), compute_uv=False)
    if len(points) < 4 or not spread[2] > FLAT_MESH_RTOL * spread[0]:
        raise MeshError(
            obj.meshPath,
            "a flat mesh (its vertices lie in a plane or on a line): no convex hull can be built"
            " of it; give the link a solid collision mesh or a primitive",
        )
    try:
        shape.buildConvexHull(True, "Qt")
    except (RuntimeError, ValueError) as exc:
        detail = " ".join(str(exc).split())
        raise MeshError(obj.meshPath, f"no convex hull can be built of it ({detail})") from exc
    return shape.convex


def _urdf_shapes(robot: Robot, padding: float) -> tuple[pin.GeometryModel, list[str]] | None:
    """The URDF's ``<collision>`` shapes, meshes as their convex hulls, padded; ``None`` when the
    robot has no URDF or its URDF has no ``<collision>`` element.

    Raises:
        MeshError: a collision mesh is outside the robot's asset folders, missing, not a mesh,
            or cannot be loaded (the file and the reason are named).
    """
    loader = _urdf_loader(robot)
    if loader is None or loader.count("collision") == 0:
        return None
    loaded = loader.build("collision")
    geom = pin.GeometryModel()
    for obj in loaded.geometryObjects:
        shape = _convex(obj)
        if padding > 0:
            shape.setSweptSphereRadius(padding)
        convex = obj.copy()
        convex.geometry = shape
        geom.addGeometryObject(convex)
    links = [robot.model.frames[o.parentFrame].name for o in geom.geometryObjects]
    return geom, links


def geometry_data(geom: pin.GeometryModel) -> pin.GeometryData:
    """A ``GeometryData`` of ``geom`` whose answers do not depend on earlier calls.

    Pinocchio's requests start each GJK from the last call's result (a cached guess): the
    distances then differ by up to the solver's tolerance (~1e-6 m) with what was checked
    before. Every request here starts from coal's default guess instead.
    """
    gdata = pin.GeometryData(geom)
    cold_start(gdata)
    return gdata


def cold_start(gdata: pin.GeometryData) -> None:
    """Make every request of ``gdata`` start GJK from coal's default guess (no warm start)."""
    with warnings.catch_warnings():  # coal deprecates the flag that Pinocchio sets
        warnings.simplefilter("ignore", DeprecationWarning)
        for requests in (gdata.collisionRequests, gdata.distanceRequests):
            for request in requests:
                request.gjk_initial_guess = coal.GJKInitialGuess.DefaultGuess
                if hasattr(request, "enable_cached_gjk_guess"):
                    request.enable_cached_gjk_guess = False


def _samples(robot: Robot, count: int) -> FloatArray:
    rng = np.random.default_rng(_EXCLUSION_SEED)
    lo, hi = (
        np.clip(robot.lower, -2 * np.pi, 2 * np.pi),
        np.clip(robot.upper, -2 * np.pi, 2 * np.pi),
    )
    q = rng.uniform(lo, hi, size=(count, robot.n))
    named = [np.clip(v, robot.lower, robot.upper) for v in robot.configurations.values()]
    return np.vstack([q, *named]) if named else q


def _moving(robot: Robot, geom: pin.GeometryModel, samples: FloatArray) -> list[bool]:
    """Whether each object's placement (its axis, for shapes symmetric about z) changes with q."""
    data = robot.model.createData()
    gdata = geometry_data(geom)
    ref: list[FloatArray] = []
    moving = [False] * geom.ngeoms
    for i, q in enumerate(samples[:64]):
        pin.updateGeometryPlacements(robot.model, data, geom, gdata, q)
        for g, M in enumerate(gdata.oMg):
            shape = geom.geometryObjects[g].geometry
            symmetric = isinstance(shape, (coal.Capsule, coal.Cylinder, coal.Cone, coal.Sphere))
            key = (
                np.concatenate([M.translation, M.rotation[:, 2]])
                if symmetric
                else M.homogeneous.ravel()
            )
            if i == 0:
                ref.append(key)
            elif np.abs(key - ref[g]).max() > 1e-9:
                moving[g] = True
    return moving


def _parent_link(model: pin.Model, link: str) -> str | None:
    """The URDF parent link of ``link`` (through its joint, movable or fixed), or None."""
    if not model.existFrame(link, pin.FrameType.BODY):
        return None
    joint_frame = model.frames[model.frames[model.getFrameId(link, pin.FrameType.BODY)].parentFrame]
    if joint_frame.type not in (pin.FrameType.JOINT, pin.FrameType.FIXED_JOINT):
        return None
    parent = model.frames[joint_frame.parentFrame]
    return str(parent.name) if parent.type == pin.FrameType.BODY else None


def _ancestors(model: pin.Model, joint: int) -> list[int]:
    chain = []
    while joint > 0:
        chain.append(joint)
        joint = int(model.parents[joint])
    return chain


def _bound_radius(M: pin.SE3, shape: Any, c: Any) -> float:
    """An upper bound of the distance [m] from ``c`` of the points of ``shape`` placed at ``M``."""
    shape.computeLocalAABB()
    centre = M.act(np.asarray(shape.aabb_center, dtype=float))
    return float(np.linalg.norm(centre - c) + shape.aabb_radius)


def _out_of_reach(
    robot: Robot, geom: pin.GeometryModel, objects: Mapping[str, list[int]], a: str, b: str
) -> bool:
    """Whether link ``b`` turns inside a ball that link ``a``'s shapes never reach.

    When every joint between the two links has its axis through one point ``c`` (a spherical
    wrist: J4, J5, J6 through the wrist centre), ``c`` is fixed relative to the upstream link and
    every point of the downstream link keeps its distance to ``c``; so the downstream link stays
    in the ball about ``c`` through its farthest point. If that ball is apart from the upstream
    link's shapes, the two can never touch.
    """
    model = robot.model
    ja = int(geom.geometryObjects[objects[a][0]].parentJoint)
    jb = int(geom.geometryObjects[objects[b][0]].parentJoint)
    if ja in _ancestors(model, jb):
        up, down, j_up, j_down = a, b, ja, jb
    elif jb in _ancestors(model, ja):
        up, down, j_up, j_down = b, a, jb, ja
    else:
        return False
    between = [j for j in _ancestors(model, j_down) if j not in _ancestors(model, j_up)]
    data = model.createData()
    q = np.clip(np.zeros(model.nq), robot.lower, robot.upper)
    J = pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    cols = J[:, [model.joints[j].idx_v for j in between]]
    if np.any(np.linalg.norm(cols[3:], axis=0) < 1e-12):
        return False  # a prismatic joint: no fixed point
    u, p = axes_from_jacobian(cols)
    # the point nearest to every axis (least squares), and whether it lies on all of them
    A = sum(np.eye(3) - np.outer(ui, ui) for ui in u)
    rhs = sum((np.eye(3) - np.outer(ui, ui)) @ pi for ui, pi in zip(u, p))
    c, *_ = np.linalg.lstsq(A, rhs, rcond=None)
    if max(np.linalg.norm(np.cross(ui, c - pi)) for ui, pi in zip(u, p)) > 1e-9:
        return False
    gdata = geometry_data(geom)
    pin.updateGeometryPlacements(model, data, geom, gdata, q)
    rho = max(
        _bound_radius(gdata.oMg[i], geom.geometryObjects[i].geometry, c) for i in objects[down]
    )
    ball = coal.Sphere(rho)
    request, result = coal.DistanceRequest(), coal.DistanceResult()
    for i in objects[up]:
        result.clear()
        M = gdata.oMg[i]
        coal.distance(
            geom.geometryObjects[i].geometry,
            coal.Transform3s(M.rotation, M.translation),
            ball,
            coal.Transform3s(np.eye(3), c),
            request,
            result,
        )
        if not result.min_distance > 0:
            return False
    return True


def _sampled_exclusions(
    robot: Robot,
    geom: pin.GeometryModel,
    links: list[str],
    objects: Mapping[str, list[int]],
    candidates: list[LinkPair],
    samples: FloatArray,
) -> list[tuple[LinkPair, str]]:
    """The candidate pairs in contact at every sample, and those whose distance never changes.

    A pair at the same distance (within :data:`CONSTANT_DISTANCE_TOL`) at
    :data:`CONSTANT_DISTANCE_SAMPLES` random configurations moves only in ways its shapes are
    symmetric to (the distance is an analytic function of q: constant on random samples means
    constant): if apart, it never collides.
    """
    model = robot.model
    probe = pin.GeometryModel(geom)
    pairs = [(i, j) for a, b in candidates for i in objects[a] for j in objects[b]]
    for i, j in pairs:
        probe.addCollisionPair(pin.CollisionPair(i, j))
    owner = np.array([candidates.index((links[i], links[j])) for i, j in pairs])
    data, gdata = model.createData(), geometry_data(probe)
    always = np.ones(len(candidates), dtype=bool)
    for q in samples:
        pin.computeCollisions(model, data, probe, gdata, q, False)
        hit = np.array([r.isCollision() for r in gdata.collisionResults])
        touching = np.zeros(len(candidates), dtype=bool)
        np.logical_or.at(touching, owner, hit)
        always &= touching
        if not always.any():
            break
    distances = np.empty((CONSTANT_DISTANCE_SAMPLES, len(candidates)))
    for s, q in enumerate(samples[:CONSTANT_DISTANCE_SAMPLES]):
        pin.computeDistances(model, data, probe, gdata, q)
        d = np.array([r.min_distance for r in gdata.distanceResults])
        link_d = np.full(len(candidates), np.inf)
        np.minimum.at(link_d, owner, d)
        distances[s] = link_d
    constant = (np.ptp(distances, axis=0) < CONSTANT_DISTANCE_TOL) & (distances[0] > 0)
    found: list[tuple[LinkPair, str]] = []
    for c, pair in enumerate(candidates):
        if always[c]:
            found.append((pair, "always in contact"))
        elif constant[c]:
            found.append((pair, "constant distance"))
        elif _out_of_reach(robot, geom, objects, *pair):
            found.append((pair, "out of reach"))
    return found


def robot_geometry(
    robot: Robot, padding: float = 0.0, link_radius: float | None = None
) -> RobotGeometry:
    """The collision shapes of ``robot`` and the derived exclusions (see the module docstring).

    Args:
        robot: a robot with a D-H table, or with ``<collision>`` elements in its URDF.
        padding: safety margin added to every shape [m], from 0 to :data:`MAX_PADDING` (10 m).
        link_radius: the base radius ``r`` [m] of the D-H shapes, as given to
            :func:`~dhkin.urdf.table_to_urdf` for the robot's visuals (the same rule,
            :func:`~dhkin.urdf.link_radii`, sizes both); default that function's. Unused for
            shapes from a URDF's ``<collision>`` elements.

    Raises:
        UnsupportedRobotError: the robot has neither.
        InvalidInputError: a bad ``padding`` or ``link_radius``.
        MeshError: a collision mesh of the URDF is outside the robot's asset folders, missing,
            not a mesh, or cannot be loaded or made convex (the file and the reason are named).
    """
    padding = padding_margin(padding)
    urdf = _urdf_shapes(robot, padding)
    radius = float("nan")
    if urdf is not None:
        geom, links = urdf
        source = "urdf <collision>"
    elif robot.dh is not None:
        geom, links, radius = dh_shapes(robot, padding, link_radius)
        source = "D-H capsules"
    else:
        raise UnsupportedRobotError(
            robot.name,
            UnsupportedKind.NO_COLLISION_GEOMETRY,
            "collision geometry needs a D-H table or <collision> elements in the URDF",
        )
    model = robot.model
    joint_of = {link: int(geom.geometryObjects[i].parentJoint) for i, link in enumerate(links)}
    names = list(dict.fromkeys(links))
    objects = {name: [i for i, link in enumerate(links) if link == name] for name in names}
    excluded: dict[LinkPair, str] = {}
    candidates: list[LinkPair] = []
    for a_i, a in enumerate(names):
        for b in names[a_i + 1 :]:
            if joint_of[a] == joint_of[b]:
                excluded[(a, b)] = "same joint"
            elif _parent_link(model, b) == a or _parent_link(model, a) == b:
                excluded[(a, b)] = "adjacent"
            else:
                candidates.append((a, b))
    samples = _samples(robot, EXCLUSION_SAMPLES)
    if candidates:
        for pair, reason in _sampled_exclusions(robot, geom, links, objects, candidates, samples):
            excluded[pair] = reason
    checked = tuple(p for p in candidates if p not in excluded)
    object_pairs = tuple((i, j) for a, b in checked for i in objects[a] for j in objects[b])
    return RobotGeometry(
        model=geom,
        links=tuple(links),
        moving=tuple(_moving(robot, geom, samples)),
        source=source,
        radius=radius,
        padding=padding,
        checked=checked,
        excluded=MappingProxyType(excluded),
        object_pairs=object_pairs,
    )
