"""Collision checks of URDF robots (``ur5``, ``panda``) on their own collision meshes.

The reference (tests/collision_reference.py) is derived without dhkin, Pinocchio or coal:
yourdfpy places the links, trimesh reads the STL files, scipy gives the hulls' facets and
decides by linear programming whether two hulls meet. The file-access checks watch the folder
outside the robot with inotify (any process's opens, the C++ mesh loader's included) and, where
strace is installed, trace a whole process for ``/etc/passwd``.
"""

from __future__ import annotations

import ctypes
import itertools
import os
import shutil
import struct
import subprocess
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin
import pytest
import trimesh
from scipy.spatial import ConvexHull

import dhkin
from collision_reference import (
    Reference,
    ball_gap,
    box_facets,
    example_robot_data_root,
    facets,
    overlap,
)
from conftest import random_q
from dhkin._meshes import MeshError
from dhkin.collision import Box, Floor, Scene, robot_geometry
from dhkin.traj import quintic

ERD = example_robot_data_root()
UR5_URDF = ERD / "robots/ur_description/urdf/ur5_robot.urdf"
PANDA_URDF = ERD / "robots/panda_description/urdf/panda.urdf"
PANDA_FINGERS = {"panda_finger_joint1": 0.001, "panda_finger_joint2": 0.0}  # as the robot holds
BASES = {"ur5": "base_link", "panda": "panda_link0"}  # the links that never move
DIST_TOL = 1e-6  # [m] coal's GJK/EPA tolerance
MARGIN = 1e-4  # [m] cases closer than this to touching are not asserted either way


@pytest.fixture(scope="module", params=["ur5", "panda"])
def case(request: pytest.FixtureRequest) -> tuple[dhkin.Robot, Reference]:
    robot = dhkin.load(request.param)
    if request.param == "ur5":
        return robot, Reference(UR5_URDF)
    return robot, Reference(PANDA_URDF, PANDA_FINGERS)


def _placed_vertices(robot: dhkin.Robot, q: np.ndarray) -> dict[str, list[np.ndarray]]:
    """dhkin's collision shapes at q, as the vertices of each (base frame) [m]."""
    geometry = robot_geometry(robot)
    data = robot.model.createData()
    gdata = pin.GeometryData(geometry.model)
    pin.updateGeometryPlacements(robot.model, data, geometry.model, gdata, q)
    out: dict[str, list[np.ndarray]] = {}
    for i, obj in enumerate(geometry.model.geometryObjects):
        shape, M = obj.geometry, gdata.oMg[i]
        if isinstance(shape, coal.ConvexBase):
            local = np.asarray(shape.points())
        else:
            assert isinstance(shape, coal.Box), type(shape)
            h = np.asarray(shape.halfSide)
            local = np.array([[a, b, c] for a in (-1, 1) for b in (-1, 1) for c in (-1, 1)]) * h
        out.setdefault(geometry.links[i], []).append(local @ M.rotation.T + M.translation)
    return out


# --------------------------------------------------------------------------- the shapes
def test_shapes_are_the_convex_hulls_of_the_urdf_collision_elements(
    case: tuple[dhkin.Robot, Reference],
) -> None:
    """Every link's shapes are the hulls of its URDF collision elements, where yourdfpy puts
    them: each hull vertex is a vertex of the mesh (or a corner of the box), and the hull of a
    link's shapes has the volume of the hull of its mesh points."""
    robot, ref = case
    geometry = robot_geometry(robot)
    assert geometry.source == "urdf <collision>"
    counts = {"ur5": (7, 1), "panda": (9, 8)}[robot.name]  # (meshes, boxes) in the URDFs
    kinds = [type(o.geometry) for o in geometry.model.geometryObjects]
    assert (sum(issubclass(k, coal.ConvexBase) for k in kinds), kinds.count(coal.Box)) == counts
    assert set(geometry.link_names) == set(ref.local)
    for q in random_q(robot, 3, seed=5):
        mine, theirs = _placed_vertices(robot, q), ref.placed(q)
        for link, pts in theirs.items():
            ours = np.vstack(mine[link])
            gap = np.linalg.norm(ours[:, None, :] - pts[None, :, :], axis=2).min(axis=1)
            assert gap.max() < 1e-9, link
            if len(mine[link]) == 1:  # one element: the same polytope
                assert ConvexHull(ours).volume == pytest.approx(ConvexHull(pts).volume, rel=1e-9)


def test_floor_contact_is_the_lowest_mesh_vertex(case: tuple[dhkin.Robot, Reference]) -> None:
    """A floor at height h: a moving link is in contact exactly when its lowest mesh vertex is
    below h, and the reported depth is how far below (with padding p, p deeper)."""
    robot, ref = case
    seen = 0
    for padding in (0.0, 0.02):
        for k, q in enumerate(random_q(robot, 12, seed=11)):
            pts = ref.placed(q)
            low = {link: p[:, 2].min() for link, p in pts.items() if link != BASES[robot.name]}
            h = float(np.median(list(low.values())))  # some links below, some above
            report = Scene([Floor(h)], padding=padding).check(robot, q)
            floor = {c.first: c.distance for c in report.contacts if c.second == "floor"}
            for link, z in low.items():
                depth = z - padding - h
                if depth < -MARGIN:
                    assert floor[link] == pytest.approx(depth, abs=DIST_TOL), (link, k)
                    seen += 1
                elif depth > MARGIN:
                    assert link not in floor, (link, k)
    assert seen >= 20


def test_box_contacts_are_the_links_whose_hull_meets_the_box(
    case: tuple[dhkin.Robot, Reference],
) -> None:
    """Boxes of 10-30 cm at random points near the arm: the links reported in contact with the
    box are those whose hull shares a point with it (linear programming), and no other (the
    base, which never moves, in the scene's fixed contacts)."""
    robot, ref = case
    rng = np.random.default_rng(3)
    hits = misses = 0
    for q in random_q(robot, 10, seed=13):
        pts = ref.placed(q)
        everything = np.vstack(list(pts.values()))
        for _ in range(3):
            T = np.eye(4)
            T[:3, 3] = everything[rng.integers(len(everything))] + rng.normal(scale=0.05, size=3)
            size = rng.uniform(0.1, 0.3, size=3)
            scene = Scene([Box("b", size, T)])
            report = scene.check(robot, q)
            contacts = (*report.contacts, *scene.fixed_contacts(robot))
            touching = {c.first for c in contacts if c.second == "b"}
            for link, p in pts.items():
                depth = overlap(facets(p), box_facets(T, size))
                if depth > MARGIN:
                    assert link in touching, link
                    hits += 1
                elif depth < -MARGIN:
                    assert link not in touching, link
                    misses += 1
    assert hits >= 10 and misses >= 10


def test_self_contacts_are_the_checked_pairs_whose_hulls_meet(
    case: tuple[dhkin.Robot, Reference],
) -> None:
    """At random configurations the self contacts reported are the checked link pairs whose
    hulls overlap, and no other (the hulls decided by linear programming, or proved far apart
    by their bounding balls)."""
    robot, ref = case
    checked = robot_geometry(robot).checked
    colliding = free = 0
    for q in random_q(robot, 20, seed=17):
        pts = ref.placed(q)
        report = Scene().check(robot, q)
        reported = {(c.first, c.second) for c in report.contacts if c.kind == "self"}
        for a, b in checked:
            if ball_gap(pts[a], pts[b]) > 2 * MARGIN:  # as far as depth < -MARGIN says: ball_gap
                assert (a, b) not in reported, (a, b, q)
                free += 1
                continue
            depth = overlap(facets(pts[a]), facets(pts[b]))
            if depth > MARGIN:
                assert (a, b) in reported, (a, b, q)
                colliding += 1
            elif depth < -MARGIN:
                assert (a, b) not in reported, (a, b, q)
                free += 1
    assert colliding >= 3 and free >= 100


def test_excluded_pairs_are_structural_or_never_meet(case: tuple[dhkin.Robot, Reference]) -> None:
    """The exclusions, checked from the URDF's tree and 300 fresh configurations: "same joint"
    links are joined by fixed (or held) joints only, "adjacent" ones by one moving joint;
    pairs "constant distance" or "out of reach" never overlap; every other pair is checked.
    On the Panda, the hand and the held fingers are one body with link 7."""
    robot, ref = case
    geometry = robot_geometry(robot)
    urdf = ref.urdf
    moving = set(ref.arm)

    def path_joints(link: str) -> list[str]:  # the joints from the root down to link
        chain = []
        while link != urdf.base_link:
            joint = next(j for j in urdf.joint_map.values() if j.child == link)
            chain.append(joint.name)
            link = joint.parent
        return chain[::-1]

    names = geometry.link_names
    for i, a in enumerate(names):
        for b in names[i + 1 :]:
            pa, pb = path_joints(a), path_joints(b)
            between = set(pa).symmetric_difference(pb) & moving
            reason = geometry.excluded.get((a, b))
            if not between:
                assert reason == "same joint", (a, b)
            elif reason == "same joint":
                raise AssertionError((a, b, between))
            elif reason == "adjacent":
                assert len(between) == 1, (a, b)
                child = urdf.joint_map[between.pop()].child
                assert {urdf.joint_map[j].child for j in pa + pb} >= {child}
    sampled = [p for p, r in geometry.excluded.items() if r not in ("same joint", "adjacent")]
    apart = lp = 0
    for q in random_q(robot, 300, seed=23):
        pts = ref.placed(q)
        for a, b in sampled:
            if ball_gap(pts[a], pts[b]) > 0:  # hulls in disjoint balls: no common point
                apart += 1
                continue
            lp += 1
            assert overlap(facets(pts[a]), facets(pts[b])) < 0, (a, b, q)
    print(f"{robot.name}: {apart} pairs apart by their balls, {lp} by linear programming")
    expected = {
        "ur5": {("wrist_2_link", "ee_link"): "constant distance"},
        "panda": {
            ("panda_link4", "panda_link6"): "out of reach",
            ("panda_link6", "panda_leftfinger"): "out of reach",
            ("panda_link6", "panda_rightfinger"): "out of reach",
        },
    }[robot.name]
    assert {p: geometry.excluded[p] for p in sampled} == expected
    if robot.name == "panda":
        for finger in ("panda_leftfinger", "panda_rightfinger"):
            assert geometry.excluded[("panda_hand", finger)] == "same joint"
        assert ("panda_link5", "panda_hand") in geometry.checked
    every = {(a, b) for i, a in enumerate(names) for b in names[i + 1 :]}
    assert set(geometry.checked) == every - set(geometry.excluded)


def test_lever_arms_bound_every_mesh_point_speed(case: tuple[dhkin.Robot, Reference]) -> None:
    """|Δp| ≤ Σ_j R_j·|Δq_j| for every collision-mesh vertex (placed by yourdfpy) and small
    random joint steps: the bound check_path integrates holds on mesh geometry."""
    robot, ref = case
    R = Scene()._bind(robot).levers
    rng = np.random.default_rng(4)
    for q in random_q(robot, 15, seed=8):
        dq = rng.normal(size=robot.n) * 1e-4
        a, b = ref.placed(q), ref.placed(q + dq)
        moved = max(np.linalg.norm(b[k] - a[k], axis=1).max() for k in a)
        assert moved <= np.abs(dq) @ R * (1 + 1e-9)


# from upright (UR5) or home (Panda) to a pose reaching below the base plane [rad]
MOVES = {
    "ur5": ([0, -np.pi / 2, 0, -np.pi / 2, 0, 0], [0.8, -0.4, 1.6, -1.2, -1.57, 0.3]),
    "panda": (None, [0.5, 1.2, 0.0, -1.2, 0.0, 2.4, 0.8]),
}


def test_check_path_on_mesh_geometry_moves_no_point_more_than_allowed(
    case: tuple[dhkin.Robot, Reference],
) -> None:
    """A quintic move reaching down: with a floor it crosses, the first contact is where the
    lowest mesh vertex first reaches the floor (801 samples of the reference); with a floor
    below it, between consecutive checked instants no mesh vertex (yourdfpy) moves more than
    the resolution or the clearance at the earlier instant."""
    robot, ref = case
    res = 0.01
    base = BASES[robot.name]
    start, end = MOVES[robot.name]
    traj = quintic(robot.configuration("home") if start is None else np.array(start), end, 2.0)
    times = np.linspace(0.0, 2.0, 801)
    lows = np.array(
        [min(p[:, 2].min() for k, p in ref.placed(traj.evaluate(t)).items() if k != base)
         for t in times]
    )  # fmt: skip
    h = 0.5 * (lows[0] + lows.min())  # the move dips below this height
    assert lows[0] - lows.min() > 0.1
    report = Scene([Floor(h)]).check_path(robot, traj, res)
    i = int(np.argmax(lows < h))
    assert report.collides and {c.second for c in report.contacts} == {"floor"}
    assert times[i - 1] <= report.time <= times[i], (times[i - 1], report.time, times[i])
    free = Scene([Floor(lows.min() - 0.05)])
    bound = free._bind(robot)
    path = free.check_path(robot, traj, res)
    assert not path.collides
    checked = path.times
    for a, b in list(itertools.pairwise(checked))[::5]:
        qa = traj.evaluate(a)
        allowed = max(res, bound.clearance(bound.distances(qa)))
        pa = ref.placed(qa)
        for t in np.linspace(a, b, 5)[1:]:
            pt = ref.placed(traj.evaluate(t))
            moved = max(np.linalg.norm(pt[k] - pa[k], axis=1).max() for k in pa)
            assert moved <= allowed * (1 + 1e-9), (a, b, t)


# ------------------------------------------------------------ one asset rule for meshes
URDF = """<robot name="r">
  <link name="base">{base}</link>
  <link name="l1"><collision><geometry><mesh filename="{mesh}"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
    <origin xyz="0 0 0.5"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>
"""


def _stl(path: Path, size: float = 0.1) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(trimesh.creation.box((size, size, size)).export(file_type="stl"))
    return path


def _robot(tmp: Path, mesh: str, base: str = "") -> Path:
    urdf = tmp / "robot" / "r.urdf"
    urdf.parent.mkdir(parents=True, exist_ok=True)
    urdf.write_text(URDF.format(mesh=mesh, base=base))
    return urdf


_IN_OPEN, _IN_ACCESS = 0x20, 0x1


@contextmanager
def opened_in(folder: Path) -> Iterator[set[str]]:
    """The names of the files in ``folder`` that any process opens or reads meanwhile
    (inotify): filled when the block ends."""
    libc = ctypes.CDLL(None, use_errno=True)
    fd = libc.inotify_init1(os.O_NONBLOCK)
    assert fd >= 0, os.strerror(ctypes.get_errno())
    assert libc.inotify_add_watch(fd, bytes(folder), _IN_OPEN | _IN_ACCESS) >= 0
    names: set[str] = set()
    try:
        yield names
    finally:
        while True:
            try:
                data = os.read(fd, 65536)
            except BlockingIOError:
                break
            offset = 0
            while offset < len(data):
                _, _, _, length = struct.unpack_from("iIII", data, offset)
                raw = data[offset + 16 : offset + 16 + length]
                names.add(raw.rstrip(b"\0").decode())
                offset += 16 + length
        os.close(fd)


def test_the_file_trace_sees_the_mesh_loader(tmp_path: Path) -> None:
    """The inotify trace is not blind: Pinocchio's C++ loader reading a mesh inside the robot's
    folder shows in it."""
    _stl(tmp_path / "robot" / "meshes" / "a.stl")
    robot = dhkin.load(_robot(tmp_path, "meshes/a.stl"))
    with opened_in(tmp_path / "robot" / "meshes") as seen:
        assert not Scene([Floor()]).check(robot, np.zeros(1)).collides
    assert "a.stl" in seen


HOSTILE = [
    "absolute path outside",
    "relative path escaping",
    "file URL outside",
    "package path escaping",
    "symlinked mesh",
    "symlinked folder",
]


@pytest.mark.parametrize("case", HOSTILE)
def test_collision_meshes_outside_the_robot_are_refused_unopened(tmp_path: Path, case: str) -> None:
    """A collision mesh that resolves outside the robot's asset folders is refused, naming the
    file and the reason, before any process opens it (the outside folder's inotify trace stays
    empty): the STL there is never read nor used as the shape."""
    outside = tmp_path / "outside"
    secret = _stl(outside / "secret.stl", size=2.0)
    robot_dir = tmp_path / "robot"
    robot_dir.mkdir()
    (robot_dir / "package.xml").write_text("<package><name>robot</name></package>")
    mesh = {
        "absolute path outside": str(secret),
        "relative path escaping": "../outside/secret.stl",
        "file URL outside": secret.as_uri(),
        "package path escaping": "package://robot/../outside/secret.stl",
        "symlinked mesh": "meshes/link.stl",
        "symlinked folder": "linked/secret.stl",
    }[case]
    if case == "symlinked mesh":
        (robot_dir / "meshes").mkdir()
        (robot_dir / "meshes" / "link.stl").symlink_to(secret)
    if case == "symlinked folder":
        (robot_dir / "linked").symlink_to(outside)
    robot = dhkin.load(_robot(tmp_path, mesh))
    with opened_in(outside) as seen, pytest.raises(MeshError) as info:
        Scene([Floor()]).check(robot, np.zeros(1))
    assert "outside the robot's asset folders" in str(info.value)
    assert Path(mesh).name in str(info.value) or "secret.stl" in str(info.value)
    assert isinstance(info.value, dhkin.DhkinError)
    assert seen == set()


@pytest.mark.skipif(shutil.which("strace") is None, reason="strace is not installed")
def test_a_collision_mesh_naming_etc_passwd_never_opens_it(tmp_path: Path) -> None:
    """A whole process traced (strace -f, every open call): a URDF whose collision mesh is
    /etc/passwd is refused by name and the file is opened 0 times (42 before)."""
    urdf = _robot(tmp_path, "/etc/passwd")
    log = tmp_path / "trace.log"
    code = (
        "import dhkin, numpy as np\n"
        "from dhkin.collision import Scene, Floor\n"
        f"robot = dhkin.load({str(urdf)!r})\n"
        "try:\n    Scene([Floor()]).check(robot, np.zeros(1))\n"
        "except dhkin.DhkinError as exc:\n    print(exc)\n"
    )
    env = {**os.environ, "PYTHONPATH": str(Path(dhkin.__file__).parents[1])}
    result = subprocess.run(
        ["strace", "-f", "-qq", "-e", "trace=open,openat,openat2", "-o", str(log),
         sys.executable, "-c", code],
        capture_output=True, text=True, env=env, timeout=120, check=False,
    )  # fmt: skip
    if result.returncode != 0 and "ptrace" in result.stderr:  # pragma: no cover - no ptrace here
        pytest.skip(f"strace cannot trace here: {result.stderr.strip()[:200]}")
    assert result.returncode == 0, result.stderr
    assert "/etc/passwd" in result.stdout and "outside the robot's asset folders" in result.stdout
    opens = [line for line in log.read_text().splitlines() if "open" in line]
    assert len(opens) > 100  # the trace saw the interpreter start
    assert [line for line in opens if "/etc/passwd" in line] == []


@pytest.mark.parametrize("variable", ["DHKIN_PACKAGE_PATH", "ROS_PACKAGE_PATH"])
def test_collision_meshes_resolve_as_visual_ones(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, variable: str
) -> None:
    """``package://`` through DHKIN_PACKAGE_PATH or ROS_PACKAGE_PATH, relative paths against
    the URDF: the shape is the hull of that STL (a 0.1 m cube on link 1, 0.5 m up)."""
    monkeypatch.delenv("DHKIN_PACKAGE_PATH", raising=False)
    monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)
    _stl(tmp_path / "ws" / "tools" / "meshes" / "cube.stl")
    _stl(tmp_path / "robot" / "meshes" / "base.stl", size=0.2)
    base = '<collision><geometry><mesh filename="meshes/base.stl"/></geometry></collision>'
    robot = dhkin.load(_robot(tmp_path, "package://tools/meshes/cube.stl", base))
    with pytest.raises(MeshError, match=r"package 'tools' is not in DHKIN_PACKAGE_PATH"):
        robot_geometry(robot)
    monkeypatch.setenv(variable, str(tmp_path / "ws"))
    robot = dhkin.load(_robot(tmp_path, "package://tools/meshes/cube.stl", base))
    geometry = robot_geometry(robot)
    assert geometry.link_names == ("base", "l1")
    for link, pts in _placed_vertices(robot, np.zeros(1)).items():
        half = {"base": 0.1, "l1": 0.05}[link]
        centre = {"base": 0.0, "l1": 0.5}[link]
        assert np.allclose(np.sort(np.abs(pts[0] - [0, 0, centre]).ravel()), half, atol=1e-7)
    # the cube on link 1 spans z = 0.45 .. 0.55: a floor at 0.44 misses it, one at 0.5 cuts
    # 5 cm into it (the base's cube is below both: fixed, decided once, not a contact)
    assert not Scene([Floor(0.44)]).check(robot, np.zeros(1)).collides
    report = Scene([Floor(0.5)]).check(robot, np.zeros(1))
    assert report.contacts[0].first == "l1"
    assert report.contacts[0].distance == pytest.approx(-0.05, abs=DIST_TOL)


@pytest.mark.parametrize(
    ("name", "content", "message", "cause"),
    [
        ("missing.stl", None, r"missing\.stl.*no such file", None),
        ("bad.stl", b"not a mesh at all", r"bad\.stl.*not an STL file", None),
        ("bad.ply", b"ply\nformat nonsense\n", r"a collision mesh cannot be loaded", Exception),
        ("flat.stl", "flat", r"flat\.stl: a flat mesh .*no convex hull can be built", None),
    ],
)
def test_a_bad_collision_mesh_names_the_file_and_the_reason(
    tmp_path: Path, name: str, content: bytes | str | None, message: str, cause: type | None
) -> None:
    """A missing, broken or flat mesh raises MeshError naming it and why (the cause, when a
    library raised, chained), never the old "needs a D-H table or <collision> elements"."""
    path = tmp_path / "robot" / name
    path.parent.mkdir(parents=True)
    if content == "flat":
        corners = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]
        square = trimesh.Trimesh(corners, [[0, 1, 2], [0, 2, 3]])
        path.write_bytes(square.export(file_type="stl"))
    elif isinstance(content, bytes):
        path.write_bytes(content)
    robot = dhkin.load(_robot(tmp_path, name))
    with pytest.raises(MeshError, match=message) as info:
        Scene().check(robot, np.zeros(1))
    assert "D-H table" not in str(info.value)
    if cause is not None:
        assert isinstance(info.value.__cause__, cause)


def test_example_robot_data_robots_name_their_meshes_and_load_nothing_else() -> None:
    """ur5 and panda keep their URDF and its path; their collision geometry comes from the
    URDF's own meshes in example-robot-data's package folder (package://example-robot-data/)."""
    for name, urdf in (("ur5", UR5_URDF), ("panda", PANDA_URDF)):
        robot = dhkin.load(name)
        assert robot.urdf == urdf.read_text()
        geometry = robot_geometry(robot)
        paths = {Path(o.meshPath) for o in geometry.model.geometryObjects if o.meshPath != "BOX"}
        assert paths and all(p.is_relative_to(ERD / "robots") and p.is_file() for p in paths)
