"""Hostile values through the public surfaces where sizes, counts and solvers meet user numbers.

Run as a script (``python tests/fuzz_surfaces.py``; the suite runs it under an address-space cap,
see ``test_fuzz_surfaces.py``), it calls each surface with every value of its pool, a value at a
time, the others left at sensible defaults, and prints one JSON line: how many calls ran, how
many returned, how many raised a :class:`~dhkin.errors.DhkinError`, and every call that raised
anything else (a *raw* exception) or returned a non-finite number where a number was promised.

The surfaces: the closed-form IK (``ik_all``, ``ik``, ``ik_solutions``, ``ik_batch``) and numeric
IK of a D-H FANUC and of UR5 at poses from 1e-300 m to 1.7e308 m, with NaN and infinity and
non-rotations; Cartesian moves (``cartesian_line``, ``cartesian_move``) at hostile speeds,
durations, rates and blends; a trajectory's sample grids; the planners at hostile limits;
collision checks at hostile thread counts and resolutions; Monte-Carlo workspace counts;
``solve_dls``'s parameters; a TP program's speed, blend and frame numbers and a figure's
indices. The pools are fixed: a run is reproducible and its figures comparable.
"""

from __future__ import annotations

import dataclasses
import json
import math
import sys
import time
import warnings
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

import numpy as np

import dhkin
from dhkin.collision import Box, Scene, robot_geometry
from dhkin.errors import DhkinError
from dhkin.ik.numeric import solve_dls
from dhkin.limits import JointLimits
from dhkin.traj import cubic_through, fastest_through, quintic_through, time_optimal_353
from dhkin.traj.cartesian import cartesian_line
from dhkin.traj.cartesian_speed import cartesian_move
from dhkin.traj.trajectory import Trajectory

NAN, INF = math.nan, math.inf
NUMBERS = [NAN, INF, -INF, 0.0, -0.0, -1.0, 5e-324, 1e-300, 1e-9, 1e9, 1e12, 1e300, 1.7e308]
SIZES = [-1, 0, 1.5, True, 2**31, 2**62, 2**64, "3", None]
SCALES = [0.0, 1e-300, 1e-3, 1.0, 1e3, 1e154, 1.34e154, 1e200, 1e300, 1.7e308]


class Tally:
    """Counts of the calls and every call that misbehaved."""

    def __init__(self) -> None:
        self.calls = self.returned = self.typed = 0
        self.raw: list[str] = []
        self.non_finite: list[str] = []
        self.warned: list[str] = []

    def call(self, name: str, finite: Callable[[Any], bool], f: Callable[..., Any],
             *args: Any, **kwargs: Any) -> None:  # fmt: skip
        """``f(*args, **kwargs)``, counted; ``finite(result)`` must hold of what it returns."""
        self.calls += 1
        with warnings.catch_warnings(record=True) as seen:
            warnings.simplefilter("always")
            try:
                result = f(*args, **kwargs)
            except DhkinError:
                self.typed += 1
                return
            except Exception as exc:  # what this harness exists to find
                self.raw.append(f"{name}: {type(exc).__name__}: {str(exc)[:160]}")
                return
            finally:  # numpy's overflow and division warnings: a hostile number got too deep
                self.warned += [f"{name}: {w.message} ({Path(w.filename).name}:{w.lineno})"
                                for w in seen
                                if issubclass(w.category, RuntimeWarning)]  # fmt: skip
        self.returned += 1
        try:
            ok = finite(result)
        except Exception as exc:
            self.raw.append(f"{name}: checking the result raised {type(exc).__name__}: {exc}")
            return
        if not ok:
            self.non_finite.append(name)

    def summary(self, seconds: float) -> dict[str, Any]:
        return {"calls": self.calls, "returned": self.returned, "typed": self.typed,
                "raw": self.raw, "non_finite": self.non_finite, "warned": self.warned,
                "seconds": round(seconds, 1)}  # fmt: skip


def finite_array(x: Any) -> bool:
    return bool(np.all(np.isfinite(np.asarray(x, dtype=float))))


def finite_fields(x: Any, allowed_nan: Iterable[str] = ()) -> bool:
    """Every float array or number among a dataclass's fields is finite (``allowed_nan`` aside:
    fields documented as NaN where not computed)."""
    for f in dataclasses.fields(x):
        if f.name in allowed_nan:
            continue
        v = getattr(x, f.name)
        if isinstance(v, float) and not math.isfinite(v):
            return False
        if isinstance(v, np.ndarray) and v.dtype.kind == "f" and not np.all(np.isfinite(v)):
            return False
        if isinstance(v, Trajectory) and not finite_trajectory(v):
            return False
    return True


def finite_trajectory(traj: Trajectory) -> bool:
    t = np.linspace(0.0, traj.duration, 7)
    return math.isfinite(traj.duration) and all(finite_array(traj.evaluate(t, d)) for d in range(4))


def poses(robot: dhkin.Robot) -> list[tuple[str, np.ndarray]]:
    """Targets: the home pose moved out to every scale along a few directions, and broken ones."""
    T0 = robot.fk(robot.configuration("home") if "home" in robot.configurations
                  else np.zeros(robot.n))  # fmt: skip
    out = []
    for s in SCALES:
        for d in ([1, 0, 0], [0, 0, -1], [1, 1, 1]):
            T = T0.copy()
            T[:3, 3] = np.asarray(d, float) * s
            out.append((f"translation {s:g}·{d}", T))
    for bad in (NAN, INF, -INF):
        T = T0.copy()
        T[0, 3] = bad
        out.append((f"translation x = {bad}", T))
        T = T0.copy()
        T[1, 1] = bad
        out.append((f"rotation entry {bad}", T))
    T = T0.copy()
    T[:3, :3] *= 2.0
    out.append(("rotation scaled by 2", T))
    T = T0.copy()
    T[:3, :3] = 0.0
    out.append(("rotation zero", T))
    return out


def q_of(r: Any) -> bool:
    return finite_array(r.q)


def anything(r: Any) -> bool:
    return True


def fuzz_ik(t: Tally, robot: dhkin.Robot) -> None:
    seed = np.zeros(robot.n)
    targets = poses(robot)
    for label, T in targets:
        name = f"{robot.name} {label}"
        t.call(f"ik_all {name}", finite_array, robot.ik_all, T, seed)
        t.call(f"ik {name}", finite_array, robot.ik, T, seed)
        t.call(f"ik_solutions {name}", q_of, robot.ik_solutions, T, seed)
        t.call(f"ik_numeric {name}", q_of, robot.ik_numeric, T, seed, max_iterations=20,
               restarts=1)  # fmt: skip
    stack = np.stack([T for _, T in targets])
    t.call(f"ik_batch {robot.name}", lambda b: finite_array(b.q[b.valid]), robot.ik_batch, stack)
    for value in [*NUMBERS, [1e300] * robot.n, [NAN] * robot.n]:
        t.call(f"ik_all {robot.name} seed {value}", finite_array, robot.ik_all, targets[3][1],
               value)  # fmt: skip


def fuzz_cartesian(t: Tally, robot: dhkin.Robot) -> None:
    home = robot.configuration("home")
    T_end = robot.fk(home)
    T_end[:3, 3] += [0.0, 0.2, -0.2]
    corners = np.repeat(robot.fk(home)[None], 2, axis=0)
    corners[:, :3, 3] += [[0.0, 0.2, 0.0], [0.0, 0.2, -0.2]]
    for v in NUMBERS:
        t.call(f"cartesian_line speed={v}", finite_fields, cartesian_line, robot, home, T_end,
               speed=v)  # fmt: skip
        t.call(f"cartesian_line duration={v}", finite_fields, cartesian_line, robot, home, T_end,
               duration=v)  # fmt: skip
        t.call(f"cartesian_line samples_per_second={v}", finite_fields, cartesian_line, robot,
               home, T_end, duration=1.0, samples_per_second=v)  # fmt: skip
        for key in ("speed", "angular_speed", "blend", "rate", "samples_per_second",
                    "tcp_acceleration"):  # fmt: skip
            kwargs = {"speed": 0.5, key: v}
            t.call(f"cartesian_move {key}={v}", finite_fields, cartesian_move, robot, home,
                   corners, **kwargs)  # fmt: skip


def fuzz_trajectories(t: Tally, robot: dhkin.Robot) -> None:
    limits = robot.limits()
    W = np.radians([[0, 90, 0, 0, 90, 0], [30, 60, 10, 20, 45, 60], [0, 90, 0, 0, 90, 0]])
    traj = cubic_through(W, 1.0)
    for v in NUMBERS:
        t.call(f"times rate={v}", finite_array, traj.times, v)
        t.call(f"sample_at_rate rate={v}", finite_fields, traj.sample_at_rate, v)
        t.call(f"cubic_through durations={v}", finite_trajectory, cubic_through, W, v)
        t.call(f"quintic_through durations={v}", finite_trajectory, quintic_through, W, v)
        t.call(f"evaluate t={v}", finite_array, traj.evaluate, v)
        for which in ("velocity", "acceleration", "jerk"):
            given = {"velocity": limits.velocity, "acceleration": limits.acceleration,
                     "jerk": limits.jerk, which: np.full(6, v)}  # fmt: skip
            t.call(f"time_optimal_353 {which}={v}", finite_trajectory,
                   lambda g: time_optimal_353(W, JointLimits(**g)), given)  # fmt: skip
            t.call(f"fastest_through {which}={v}", finite_trajectory,
                   lambda g: fastest_through(W, JointLimits(**g)), given)  # fmt: skip
    plain = JointLimits(limits.velocity, limits.acceleration, limits.jerk)
    for scale in SCALES:
        with np.errstate(over="ignore"):
            far = W * scale
        t.call(f"fastest_through waypoints x{scale:g}", finite_trajectory, fastest_through, far,
               plain)  # fmt: skip


def fuzz_collision(t: Tally, robot: dhkin.Robot) -> None:
    scene = Scene([Box("box", (0.3, 0.3, 0.3), _at(1.2, 0.0, 0.5))])
    home = robot.configuration("home")
    Q = np.tile(home, (4, 1))
    traj = cubic_through([home, home + np.array([0.3, 0, 0, 0, 0, 0])], 1.0)
    for n in [*SIZES, 3, 1000, 10**6]:
        t.call(f"check_batch threads={n!r}", lambda r: finite_fields(r, {"min_distance"}),
               scene.check_batch, robot, Q, threads=n)  # fmt: skip
    for v in NUMBERS:
        t.call(f"check_path resolution={v}", anything, scene.check_path, robot, traj, v)
        t.call(f"Box size {v}", anything, Box, "b", (v, 0.1, 0.1))
        t.call(f"check q={v}", finite_fields, scene.check, robot, np.full(6, v))


def _at(x: float, y: float, z: float) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


def fuzz_workspace(t: Tally, robot: dhkin.Robot) -> None:
    from dhkin import workspace

    for n in [*SIZES, 10]:
        t.call(f"reach_statistics n={n!r}", finite_fields, workspace.reach_statistics, robot, n)
        t.call(f"sample_positions n={n!r}", finite_array, workspace.sample_positions, robot, n)
        t.call(f"reach_statistics seed={n!r}", finite_fields, workspace.reach_statistics, robot,
               10, n)  # fmt: skip
    for v in NUMBERS:
        t.call(f"reachability_map voxel={v}", anything, workspace.reachability_map, robot, v, 4)


def fuzz_programs(t: Tally, robot: dhkin.Robot) -> None:
    """A TP program's numbers (the speed, blend, approach and frame numbers) and a figure's joint
    and derivative indices: every hostile value is refused with a typed error or written."""
    import tempfile

    from dhkin import plots
    from dhkin.fanuc import write_ls

    home = robot.configuration("home")
    Q = np.stack([home, home + np.array([0.3, 0, 0, 0, 0, 0])])
    others = ["0.1", [0.1], 1j, np.float32(0.1), np.int64(2), np.bool_(True)]
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "fuzz.ls"
        for v in [*NUMBERS, *SIZES, *others]:
            t.call(f"write_ls speed={v!r}", anything, write_ls, path, robot, Q, motion="linear",
                   speed=v)  # fmt: skip
            t.call(f"write_ls blend={v!r}", anything, write_ls, path, robot, Q, motion="linear",
                   speed=0.1, blend=v)  # fmt: skip
            for key in ("approach", "utool", "uframe", "cnt"):
                t.call(f"write_ls {key}={v!r}", anything, write_ls, path, robot, Q,
                       durations=[1.0], **{key: v})  # fmt: skip
    traj = cubic_through(Q, 1.0)
    for n in [*SIZES, *others]:
        t.call(f"plot_joint joint={n!r}", anything, plots.plot_joint, traj, n)
        t.call(f"plot_joints order={n!r}", anything, plots.plot_joints, traj, n)
    for v in [*NUMBERS, *others]:
        t.call(f"robot_geometry padding={v!r}", anything, robot_geometry, robot, v)


def fuzz_solve_dls(t: Tally, robot: dhkin.Robot) -> None:
    model = robot.model
    fid = model.getFrameId(robot.tip_frame)
    T = robot.fk(robot.configuration("home"), frame=robot.tip_frame)
    q0 = np.zeros(6)
    for key in ("position_tol", "rotation_tol", "damping", "max_step"):
        for v in NUMBERS:
            kwargs = {key: v, "restarts": 1, "max_iterations": 30}
            t.call(f"solve_dls {key}={v}", q_of, solve_dls, model, fid, T, q0, **kwargs)
    for key in ("max_iterations", "restarts", "stall_iterations", "seed"):
        for n in SIZES:
            t.call(f"solve_dls {key}={n!r}", q_of, solve_dls, model, fid, T, q0, **{key: n})


def main() -> int:
    start = time.perf_counter()
    tally = Tally()
    m710, ur5 = dhkin.load("m710ic50"), dhkin.load("ur5")
    for robot in (m710, ur5):
        fuzz_ik(tally, robot)
    fuzz_cartesian(tally, m710)
    fuzz_trajectories(tally, m710)
    fuzz_collision(tally, m710)
    fuzz_workspace(tally, m710)
    fuzz_solve_dls(tally, m710)
    fuzz_programs(tally, m710)
    print(json.dumps(tally.summary(time.perf_counter() - start)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
