"""The general 6R solver's part of bench_ik.py: every solution of arms outside the two families.

For three random D-H tables (seeds 1, 2, 3: a, d uniform in ±0.5 m, α and offsets uniform), the
Kinova Jaco² 6-DOF (60° wrist) and the FANUC CRX-10iA (the tables of tests/general_arms.py),
on the flange poses of random joint vectors (seed 11):

* ``GeneralIK.all`` per pose, median and mean of the poses: every real solution (the compiled
  kernel's first reading, numpy's readings where it leaves the pose; ``kernel``: the share of
  poses it answered), and the same solver with the kernel left out (numpy alone) on the same
  poses, each pose timed as the best of 3 calls; ``batch``: ``GeneralIK.batch`` of all the
  poses at once (the kernel over the cores), per pose;
* the anchor, measured on the same poses in the same run: dhkin's numeric solver
  (``solve_dls``, damped least squares) from ``--starts`` random starts per pose, the way to
  find all solutions without a closed form; its distinct converged rows are also the
  completeness check: how many of them the closed form does not list (must be 0);
* rows per pose (min / median / max) and the worst FK residual of a row (Pinocchio's frames).

If the ``ik_geo`` package is importable its general 6R solver (``Robot.gen_six_dof``, a search
in one joint) is timed on the same poses, with the median number of its rows per pose that
reach the pose to 1e-9 and to 1e-4 (Pinocchio's frames). It is not a dependency of dhkin:
``pip install --target DIR ik-geo`` and put DIR on ``PYTHONPATH`` for the run.
"""

from __future__ import annotations

import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))


def _tables() -> dict:
    from general_arms import TABLES  # the arms the tests check

    return {name: make() for name, make in TABLES.items()}


def _wrap(q: np.ndarray) -> np.ndarray:
    return np.angle(np.exp(1j * np.asarray(q)))


def _numeric_all(robot, T: np.ndarray, starts: int) -> np.ndarray:
    """Distinct rows damped least squares reaches from ``starts`` random starts."""
    from dhkin.ik.numeric import solve_dls

    rng = np.random.default_rng(0)
    fid = robot.model.getFrameId("flange")
    found: list[np.ndarray] = []
    for q in rng.uniform(-math.pi, math.pi, size=(starts, 6)):
        res = solve_dls(robot.model, fid, T, q, restarts=0, max_iterations=100)
        if res.success:
            r = _wrap(res.q)
            if not any(np.abs(_wrap(r - s)).max() < 1e-6 for s in found):
                found.append(r)
    return np.array(found).reshape(-1, 6)


def _residual(robot, rows: np.ndarray, T: np.ndarray) -> float:
    data = robot.model.createData()
    fid = robot.model.getFrameId("flange")
    worst = 0.0
    for q in rows:
        pin.framesForwardKinematics(robot.model, data, q)
        worst = max(worst, float(np.abs(data.oMf[fid].homogeneous - T).max()))
    return worst


def _ik_geo(table):
    """ik_geo's general 6R solver (``Robot.gen_six_dof``, product of exponentials) of the
    chain of ``table`` and the tip's rotation at q = 0, or None when it is not installed."""
    try:
        from ik_geo import Robot as GeoRobot
    except ImportError:
        return None
    from dhkin.ik.classify import chain_geometry
    from dhkin.registry import from_table

    g = chain_geometry(from_table(table).model, "flange", table.name)
    # offsets between consecutive axis points, from the base origin to the tip (7 × 3)
    pts = np.vstack([np.zeros(3), g.points, g.T_base_tip0[:3, 3]])
    return GeoRobot.gen_six_dof(g.axes.tolist(), np.diff(pts, axis=0).tolist()), g.T_base_tip0


def run(n: int, starts: int) -> None:
    """Print the section for ``n`` poses per arm, the anchor from ``starts`` starts per pose."""
    from dhkin.ik.general import GeneralIK
    from dhkin.registry import from_table

    print(f"\nGeneral 6R (GeneralIK): {n} poses per arm; times per pose, median / mean; "
          f"anchor: solve_dls from {starts} starts per pose")  # fmt: skip
    print(f"{'arm':<12}{'rows min/med/max':>18}{'missed':>8}{'worst FK':>10}{'kernel':>8}"
          f"{'GeneralIK':>18}{'batch':>9}{'numpy alone':>18}{'numeric':>10}{'ratio':>8}"
          "  ik_geo (median rows a pose)")  # fmt: skip
    for name, table in _tables().items():
        robot = from_table(table)
        ik = robot.ik_solver
        assert isinstance(ik, GeneralIK), name
        rng = np.random.default_rng(11)
        Q = rng.uniform(-math.pi, math.pi, size=(n, 6))
        poses = table.fk(Q)
        counts, times, alone, missed, worst, anchor = [], [], [], 0, 0.0, []
        answered = sum(isinstance(ik._compiled(T), tuple) for T in poses)
        numpy_only = _numpy_only(ik)
        for T, q in zip(poses, Q):
            times.append(_best_of(3, ik.all, T))
            alone.append(_best_of(3, numpy_only.all, T))
            rows = ik.all(T)
            np.testing.assert_array_equal(rows, ik.all(T))  # deterministic
            counts.append(len(rows))
            assert np.abs(_wrap(rows - q)).max(axis=1).min() < 1e-6, (name, q)
            worst = max(worst, _residual(robot, rows, T))
            t = time.perf_counter()
            found = _numeric_all(robot, T, starts)
            anchor.append(time.perf_counter() - t)
            missed += sum(np.abs(_wrap(rows - r)).max(axis=1).min() >= 1e-6 for r in found)
        geo = _ik_geo(table)
        geo_time = "-"
        if geo is not None:
            solver, M = geo
            t = time.perf_counter()
            # its rotations are given (and its forward kinematics returns them) transposed
            answers = [solver.get_ik((T[:3, :3] @ M[:3, :3].T).T.tolist(), T[:3, 3].tolist())
                       for T in poses]  # fmt: skip
            geo_time = f"{(time.perf_counter() - t) / n * 1e3:.2f} ms"
            res = [
                [_residual(robot, np.array([q]), T) for q, _ in a] for a, T in zip(answers, poses)
            ]
            exact = statistics.median(sum(r <= 1e-9 for r in rs) for rs in res)
            close = statistics.median(sum(r <= 1e-4 for r in rs) for rs in res)
            geo_time += f" ({exact:g} rows to 1e-9, {close:g} to 1e-4)"
        batch = min(_best_of(1, ik.batch, np.ascontiguousarray(poses)) for _ in range(3)) / n
        med, num = statistics.median(times), statistics.median(anchor)
        both = f"{med * 1e6:.0f} / {statistics.mean(times) * 1e6:.0f} us"
        slow = f"{statistics.median(alone) * 1e6:.0f} / {statistics.mean(alone) * 1e6:.0f} us"
        print(f"{name:<12}{min(counts):>6}/{statistics.median(counts):>4g}/{max(counts):<4}"
              f"{missed:>10}{worst:>10.1e}{answered / n:>8.0%}{both:>18}"
              f"{batch * 1e6:>6.0f} us{slow:>18}"
              f"{num * 1e3:>7.0f} ms{num / med:>7.0f}x   {geo_time}")  # fmt: skip


def _best_of(k: int, f, *args) -> float:
    """The shortest of ``k`` timed calls of ``f(*args)`` [s]."""
    best = math.inf
    for _ in range(k):
        t = time.perf_counter()
        f(*args)
        best = min(best, time.perf_counter() - t)
    return best


def _numpy_only(ik):
    """A copy of the solver ``ik`` that leaves every pose to its numpy code (its compiled
    kernel answers as if it could vouch for none)."""
    import copy

    other = copy.copy(ik)
    other._compiled = lambda T: 0
    return other
