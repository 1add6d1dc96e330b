"""Workspace analysis: Monte Carlo flange positions, reach statistics, a reachability map.

* :func:`sample_positions`: flange positions [m] of joint vectors drawn uniformly in the limit
  box, through a compiled position-only D-H product (a million samples in a fraction of a second).
* :func:`reach_statistics`: maximum reach, z range, and the radius of the reach sphere about the
  J2 axis (the largest distance of the flange from the J2 axis's shoulder point), streamed chunk
  by chunk, at most :data:`MAX_STATISTICS_SAMPLES` samples.
* :func:`reachability_map`: per voxel, the fraction of a fixed set of flange orientations that
  the closed-form IK reaches within the joint limits (the dexterous workspace where it is 1).

Randomness is chunked: chunk k of the samples uses ``SeedSequence(seed).spawn(...)[k]``, so the
result for a seed is the same whether the chunks run here or on a ``dask.distributed`` cluster
(pass ``client=``), which runs them with a bounded number of chunks in flight.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np

from dhkin import _memory
from dhkin._validate import FloatArray, positive_scalar, whole_number
from dhkin.dh import DHTable, link_transform
from dhkin.errors import InvalidInputError, UnsupportedKind, UnsupportedRobotError
from dhkin.robot import Robot

__all__ = [
    "ReachStatistics",
    "ReachabilityMap",
    "orientation_set",
    "reach_statistics",
    "reachability_map",
    "sample_positions",
]

CHUNK = 1 << 17  # samples per chunk (fixed: it defines the random stream of a seed)
MAX_IN_FLIGHT = 8  # chunks submitted to a cluster at once


def _table(robot: Robot) -> DHTable:
    if robot.dh is None or robot.tip_frame != "flange":
        raise UnsupportedRobotError(
            robot.name, UnsupportedKind.NO_DH_TABLE, "workspace sampling needs a D-H robot"
        )
    return robot.dh


def _chunk_q(table: DHTable, seed_seq: np.random.SeedSequence, size: int) -> FloatArray:
    rng = np.random.default_rng(seed_seq)
    return rng.uniform(table.lower, table.upper, size=(size, table.n))


def _chunk_positions(table: DHTable, seq: np.random.SeedSequence, size: int
                     ) -> tuple[FloatArray, FloatArray]:  # fmt: skip
    """Joint vectors ``(size, n)`` of one chunk and their flange positions ``(size, 3)``."""
    Q = _chunk_q(table, seq, size)
    p = np.empty((size, 3))
    table._chain.positions_into(Q, p)  # the compiled D-H product shared with fk
    return Q, p


def _sample_chunk(
    table: DHTable,
    seq: np.random.SeedSequence,
    size: int,
    frames: tuple[FloatArray, FloatArray] | None = None,
) -> FloatArray:
    """One chunk of flange positions (runs locally or on a dask worker); with ``frames`` =
    ``(T_world_base, T_flange_tcp)``, TCP positions in the world frame (the same joint samples)."""
    if frames is None:
        return _chunk_positions(table, seq, size)[1]
    T_world_base, T_flange_tcp = frames
    T = table._chain.fk(_chunk_q(table, seq, size))  # T_base_flange, (size, 4, 4)
    p = np.einsum("nij,j->ni", T[:, :3, :3], T_flange_tcp[:3, 3]) + T[:, :3, 3]
    return np.asarray(p @ T_world_base[:3, :3].T + T_world_base[:3, 3], dtype=np.float64)


MAX_SAMPLES = 1 << 62  # a bound far beyond any machine; keeps counts in int64
POSITION_BYTES = 3 * _memory.FLOAT  # one flange position of sample_positions()'s result
TASK_BYTES = 1024  # one chunk's task and SeedSequence, held until the run ends (measured ~700)


def _count(n: Any) -> int:
    return whole_number(n, "n", "a whole number of samples, 1 … 2**62", 1, MAX_SAMPLES)


def _seed(seed: Any) -> int:
    return whole_number(seed, "seed", "a whole number ≥ 0 (the random stream)", minimum=0)


def _chunks(n: int, seed: Any) -> list[tuple[int, int, np.random.SeedSequence]]:
    seed = _seed(seed)
    count = max(1, math.ceil(n / CHUNK))
    _memory.require(count * TASK_BYTES, "n", n, f"the bookkeeping of {count} chunks")
    seqs = np.random.SeedSequence(seed).spawn(count)
    return [(k * CHUNK, min(CHUNK, n - k * CHUNK), seqs[k]) for k in range(count)]


Progress = Callable[[int, int], None]


def _run(
    tasks: list[tuple[Any, ...]], fn: Callable[..., FloatArray], client: Any,
    progress: Progress | None,
) -> Iterator[tuple[int, FloatArray]]:  # fmt: skip
    """Yield ``(index, result)`` of ``fn(*task)`` for every task, locally or on ``client``."""
    total = len(tasks)
    if client is None:
        for i, task in enumerate(tasks):
            yield i, fn(*task)
            if progress:
                progress(i + 1, total)
        return
    from distributed import as_completed

    pending = iter(enumerate(tasks))
    futures = {}
    for i, task in itertools.islice(pending, MAX_IN_FLIGHT):  # a bounded window in flight
        futures[client.submit(fn, *task, pure=False)] = i
    queue = as_completed(list(futures))
    for done, future in enumerate(queue, start=1):
        i = futures.pop(future)
        yield i, future.result()
        future.release()
        if progress:
            progress(done, total)
        nxt = next(pending, None)
        if nxt is not None:
            f = client.submit(fn, *nxt[1], pure=False)
            futures[f] = nxt[0]
            queue.add(f)


def sample_positions(robot: Robot, n: int, seed: int = 0, client: Any = None,
                     progress: Callable[[int, int], None] | None = None) -> FloatArray:  # fmt: skip
    """``n`` Monte Carlo TCP positions [m], ``(n, 3)``, joints uniform in their limits.

    The positions are those of the robot's TCP in its world frame (``robot.fk(q)[:3, 3]``:
    the flange in the base frame for a robot without tool and base), for the same joint samples
    whatever the tool. (:func:`reach_statistics` and :func:`reachability_map` describe the arm
    itself: flange positions in the base frame.)

    Args:
        robot: a D-H robot.
        n: number of samples.
        seed: the random stream (the same result locally and on a cluster).
        client: a ``dask.distributed.Client`` to run the chunks on, or ``None``.
        progress: called as ``progress(done, total)`` after each chunk.

    Raises:
        InvalidInputError: ``n`` or ``seed`` is not a whole number in range.
        InsufficientMemoryError: the ``(n, 3)`` result does not fit in the available memory
            (:func:`reach_statistics` reduces the same samples chunk by chunk, for any ``n``).
    """
    n = _count(n)
    table = _table(robot)
    chunks = _chunks(n, seed)
    peak = n * POSITION_BYTES + min(n, CHUNK) * (table.n + 3) * _memory.FLOAT
    _memory.require(peak, "n", n, f"{n} flange positions")
    out = np.empty((n, 3))
    eye = np.eye(4)
    framed = not (
        np.array_equal(robot.T_world_base, eye) and np.array_equal(robot.T_flange_tcp, eye)
    )
    if framed:  # the chunk's poses (16 floats a sample) on top
        _memory.require(peak + min(n, CHUNK) * 16 * _memory.FLOAT, "n", n, f"{n} TCP positions")
    frames = (np.array(robot.T_world_base), np.array(robot.T_flange_tcp)) if framed else None
    tasks = [(table, seq, size, frames) for _, size, seq in chunks]
    for i, result in _run(tasks, _sample_chunk, client, progress):
        start = chunks[i][0]
        out[start : start + len(result)] = result
    return out


@dataclass(frozen=True)
class ReachStatistics:
    """Reach figures of a Monte Carlo sample (SI units).

    Attributes:
        n: samples.
        max_reach: largest ``|p|`` from the base origin [m].
        z_min, z_max: flange height range [m].
        radius_min, radius_max: smallest and largest horizontal distance from the J1 axis [m].
        shoulder_sphere: largest distance of the flange from the J2 axis's shoulder point [m]
            (for standard D-H the origin of frame 1, ``Rz(q1)·(a1, 0, d1)``).
    """

    n: int
    max_reach: float
    z_min: float
    z_max: float
    radius_min: float
    radius_max: float
    shoulder_sphere: float

    def table(self) -> str:
        """The figures for people, in millimetres."""
        rows = [
            ("samples", f"{self.n}"),
            ("max reach from the base origin [mm]", f"{1000 * self.max_reach:.1f}"),
            ("z range [mm]", f"{1000 * self.z_min:.1f} … {1000 * self.z_max:.1f}"),
            (
                "horizontal radius from J1 [mm]",
                f"{1000 * self.radius_min:.1f} … {1000 * self.radius_max:.1f}",
            ),
            ("reach sphere about the J2 axis [mm]", f"{1000 * self.shoulder_sphere:.1f}"),
        ]
        return "\n".join(f"{k:40s} {v}" for k, v in rows)


def _shoulder_points(table: DHTable, q1: FloatArray) -> FloatArray:
    """A point [m] on the J2 axis for each J1 angle ``q1`` (k,): where the table's first row (and,
    for modified D-H, the twist and length of the second) leave the J2 joint frame."""
    j = table.joints
    T = link_transform(j[0].alpha, j[0].a, j[0].d, q1 + j[0].theta_offset, table.convention)
    if table.convention == "modified":
        T = T @ link_transform(j[1].alpha, j[1].a, 0.0, 0.0, "modified")
    return T[:, :3, 3]


def _stats_chunk(table: DHTable, seq: np.random.SeedSequence, size: int) -> FloatArray:
    Q, p = _chunk_positions(table, seq, size)
    c = _shoulder_points(table, Q[:, 0])
    r = np.hypot(p[:, 0], p[:, 1])
    return np.array([
        np.linalg.norm(p, axis=1).max(), p[:, 2].min(), p[:, 2].max(), r.min(), r.max(),
        np.linalg.norm(p - c, axis=1).max(),
    ])  # fmt: skip


# The most samples reach_statistics takes: at about a microsecond a sample on one core (measured
# 0.8 µs for the M-710iC/50), 2**30 run for a quarter of an hour; the extremes it reports have
# long stopped moving by then. More would run for hours: runs with other seeds combine instead.
MAX_STATISTICS_SAMPLES = 1 << 30
STATS_SAMPLE_FLOATS = 48  # floats a sample of a chunk holds at its peak, beyond its joint vector
PART_BYTES = 6 * _memory.FLOAT  # the six figures kept from each chunk


def _statistics_run(robot: Robot, n: Any, seed: Any) -> tuple[int, DHTable]:
    """The count and the table of a :func:`reach_statistics` run, after checking that it fits in
    memory and in :data:`MAX_STATISTICS_SAMPLES`."""
    n, _ = _count(n), _seed(seed)
    table = _table(robot)
    count = max(1, math.ceil(n / CHUNK))
    peak = count * (TASK_BYTES + PART_BYTES) + min(n, CHUNK) * (table.n + STATS_SAMPLE_FLOATS) \
        * _memory.FLOAT  # fmt: skip
    _memory.require(peak, "n", n, f"the statistics of {n} samples in {count} chunks")
    if n > MAX_STATISTICS_SAMPLES:
        raise InvalidInputError(
            "n",
            n,
            f"a whole number of samples, 1 … {MAX_STATISTICS_SAMPLES} (2**30)",
            f"{n:.3g} samples would run for about {n * 1e-6 / 3600:.3g} h at a microsecond "
            "each; the figures stop moving long before: combine runs with other seeds for more",
        )
    return n, table


def check_statistics(robot: Robot, n: int, seed: int = 0) -> None:
    """Raise what :func:`reach_statistics` would raise for ``robot``, ``n`` samples and
    ``seed``, without the work (before sampling anything else with the same count)."""
    _statistics_run(robot, n, seed)


def reach_statistics(robot: Robot, n: int, seed: int = 0, client: Any = None,
                     progress: Progress | None = None) -> ReachStatistics:  # fmt: skip
    """:class:`ReachStatistics` of ``n`` samples (the same samples as :func:`sample_positions`).

    The samples are reduced chunk by chunk (:data:`CHUNK` at a time): the memory used does not
    grow with ``n``, the time does (about a microsecond a sample on one core).

    Args:
        robot: a D-H robot.
        n: number of samples, at most :data:`MAX_STATISTICS_SAMPLES` (2**30, about a quarter of
            an hour on one core); for more, combine the statistics of runs with other seeds (the
            maximum of the maxima, the minimum of the minima).
        seed: the random stream (the same result locally and on a cluster).
        client: a ``dask.distributed.Client`` to run the chunks on, or ``None``.
        progress: called as ``progress(done, total)`` after each chunk.

    Raises:
        InvalidInputError: ``n`` or ``seed`` is not a whole number in range (``n`` above
            :data:`MAX_STATISTICS_SAMPLES` included, with the reason).
        InsufficientMemoryError: the bookkeeping of the chunks, or one chunk, does not fit in
            the available memory.
        UnsupportedRobotError: the robot has no D-H table.
    """
    n, table = _statistics_run(robot, n, seed)
    tasks = [(table, seq, size) for _, size, seq in _chunks(n, seed)]
    parts = np.array([r for _, r in _run(tasks, _stats_chunk, client, progress)])
    return ReachStatistics(n, parts[:, 0].max(), parts[:, 1].min(), parts[:, 2].max(),
                           parts[:, 3].min(), parts[:, 4].max(), parts[:, 5].max())  # fmt: skip


# ------------------------------------------------------------------ reachability map
def orientation_set(count: int = 32) -> FloatArray:
    """``count`` flange orientations ``(count, 3, 3)``: tool z axes on a Fibonacci sphere, each
    with a fixed twist (deterministic).

    Raises:
        InvalidInputError: ``count`` is not a whole number ≥ 1.
        InsufficientMemoryError: the set does not fit in the available memory.
    """
    count = _orientation_count(count)
    i = np.arange(count) + 0.5
    z = 1.0 - 2.0 * i / count
    phi = np.pi * (1.0 + 5.0**0.5) * i
    r = np.sqrt(1.0 - z * z)
    axes = np.column_stack([r * np.cos(phi), r * np.sin(phi), z])
    out = np.empty((count, 3, 3))
    for k, zk in enumerate(axes):
        helper = np.array([1.0, 0.0, 0.0]) if abs(zk[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        x = np.cross(helper, zk)
        x /= np.linalg.norm(x)
        out[k] = np.column_stack([x, np.cross(zk, x), zk])
    return out


@dataclass(frozen=True)
class ReachabilityMap:
    """Per voxel, the fraction of the orientation set reachable within the joint limits.

    Attributes:
        centers: voxel centres ``(v, 3)`` [m].
        fraction: ``(v,)`` in [0, 1].
        voxel: edge length [m].
        n_orientations: size of the orientation set.
    """

    centers: FloatArray
    fraction: FloatArray
    voxel: float
    n_orientations: int

    @property
    def dexterous(self) -> FloatArray:
        """Centres [m] of the voxels where every orientation is reachable."""
        return self.centers[self.fraction >= 1.0]


def _reach_chunk(table: DHTable, centers: FloatArray, rotations: FloatArray) -> FloatArray:
    from dhkin.registry import from_table

    # the closed form the robot itself solves with: the spherical-wrist, three-parallel-axes or
    # general 6R solver (the task carries the table, which a worker process can unpickle)
    solver = from_table(table).ik_solver
    m = len(rotations)
    T = np.zeros((len(centers) * m, 4, 4))
    T[:, :3, :3] = np.tile(rotations, (len(centers), 1, 1))
    T[:, :3, 3] = np.repeat(centers, m, axis=0)
    T[:, 3, 3] = 1.0
    reach = solver.batch(T).in_limits.any(axis=1)
    return reach.reshape(len(centers), m).mean(axis=1)


GRID_POINT_BYTES = 112  # peak per grid point: meshgrid, stacked copy, distances, kept centres
POSES_PER_TASK = 8192  # poses per IK batch task (256 voxels of 32 orientations)


def _orientation_count(n_orientations: Any) -> int:
    n = whole_number(n_orientations, "n_orientations", "a whole number ≥ 1", minimum=1)
    _memory.require(float(n) * 9 * _memory.FLOAT * 4, "n_orientations", n, f"{n} orientations")
    return n


def _grid(table: DHTable, voxel: float, n_orientations: int) -> tuple[FloatArray, FloatArray]:
    """The axis of the grid in x and y, and in z [m], after checking that the map fits."""
    j = table.joints  # a bound on the reach about the shoulder (the class of the closed form)
    arm = (abs(j[0].a) + abs(j[1].a) + math.hypot(j[2].a, j[3].d) + abs(j[5].d)
           + abs(j[1].d + j[2].d))  # fmt: skip
    if voxel > 2 * arm:
        raise InvalidInputError(
            "voxel",
            voxel,
            f"a length [m] at most the reach's diameter, "
            f"{2 * arm:.4g} m (one voxel would hold the whole workspace)",
        )
    reach = arm + voxel
    cells = 2 * reach / voxel  # ≥ 2; a huge count (a tiny voxel) is refused as memory below
    per_axis = math.floor(cells + 0.5) + 1 if cells < 2.0**40 else math.inf
    points = float(per_axis) ** 3 if math.isfinite(per_axis) else math.inf
    size = max(1, POSES_PER_TASK // n_orientations)
    task = min(size, points) * n_orientations * (16 + 8) * _memory.FLOAT  # poses and solutions
    grid = f"a grid of {points:.3g} voxels" if points < 1e30 else "a grid of more than 1e30 voxels"
    _memory.require(points * GRID_POINT_BYTES + task, "voxel", voxel, grid)
    axis = np.arange(-reach, reach + voxel / 2, voxel)
    return axis, axis + j[0].d


def check_reachability(robot: Robot, voxel: float, n_orientations: int = 32) -> None:
    """Raise what :func:`reachability_map` would raise for ``robot``, ``voxel`` (edge [m]) and
    ``n_orientations`` (per voxel), without the work."""
    voxel = positive_scalar(voxel, "voxel", "m")
    n_orientations = _orientation_count(n_orientations)
    table = _table(robot)
    robot.ik_solver  # noqa: B018 - raises UnsupportedRobotError for robots outside the class
    _grid(table, voxel, n_orientations)


def reachability_map(robot: Robot, voxel: float = 0.2, n_orientations: int = 32,
                     client: Any = None, progress: Callable[[int, int], None] | None = None,
                     ) -> ReachabilityMap:  # fmt: skip
    """The reachability map of ``robot`` on a grid of ``voxel`` [m] over the reach sphere's
    bounding box, ``n_orientations`` per voxel; ``client`` and ``progress`` as in
    :func:`sample_positions`.

    Raises:
        InvalidInputError: ``voxel`` is not a finite length > 0 [m], or ``n_orientations`` is not
            a whole number ≥ 1.
        InsufficientMemoryError: the grid (about ``(2·reach / voxel)³`` points) does not fit in
            the available memory; checked before any work.
    """
    voxel = positive_scalar(voxel, "voxel", "m")
    n_orientations = _orientation_count(n_orientations)
    table = _table(robot)
    robot.ik_solver  # noqa: B018 - raises UnsupportedRobotError early for robots outside the class
    axis, zaxis = _grid(table, voxel, n_orientations)
    d1 = table.joints[0].d
    reach = -axis[0]
    g = np.stack(np.meshgrid(axis, axis, zaxis, indexing="ij"), axis=-1).reshape(-1, 3)
    g = g[np.linalg.norm(g - [0.0, 0.0, d1], axis=1) <= reach]
    rotations = orientation_set(n_orientations)
    size = max(1, POSES_PER_TASK // n_orientations)
    tasks = [(table, g[i : i + size], rotations) for i in range(0, len(g), size)]
    fraction = np.empty(len(g))
    for i, result in _run(tasks, _reach_chunk, client, progress):
        fraction[i * size : i * size + len(result)] = result
    return ReachabilityMap(g, fraction, voxel, n_orientations)
