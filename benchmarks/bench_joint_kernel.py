"""One joint's shortest jerk-limited motion between two states: dhkin's kernel beside ruckig.

Run:  pip install -e ".[bench]" && python benchmarks/bench_joint_kernel.py

The fastest plan's search (``fastest_plan``) spends most of its engine work on single joints'
own shortest durations. dhkin computes them with its compiled kernel (``dhkin.traj._nativejerk``);
ruckig's community version gives the same number as a degree of freedom's independent minimum
duration (one unsynchronised call over many degrees of freedom: its first step alone). Both are
timed here in the same process on the same rows, in two sets:

* the rows the search of one ``fastest_plan`` asks for (Table 5 and a 6-waypoint random set);
* random rows: limits, states inside the feasible set (|a| <= A, |v| + a^2/(2J) <= V), distances
  over four decades.

Reported: ns per row for each (dhkin on one thread, as ruckig runs, and on every core, as the
search runs it; ruckig: its call alone, and with the list conversions its Python API needs), the
ratios of ruckig's call to dhkin's, and the largest relative difference of the durations.
"""

from __future__ import annotations

import os
import time

import numpy as np
from ruckig import InputParameter, Ruckig, Synchronization, Trajectory

import dhkin
from dhkin.paper import TABLE5_DEG
from dhkin.traj._fastest_engine import SegmentEngine
from dhkin.traj._nativejerk import shortest_durations
from dhkin.traj.fastest import fastest_plan


def _pair_rows(q: np.ndarray, ends: np.ndarray, V1: np.ndarray, A1: np.ndarray, V2: np.ndarray,
               A2: np.ndarray, need: np.ndarray, lim: np.ndarray) -> np.ndarray:  # fmt: skip
    """``(9, m)`` the rows of a pair step's tables (``SegmentEngine.pair_joints``) of the joints
    ``need`` marks: from the fixed state to each grid state at the first via, from each there to
    each at the second, from each there to the fixed state."""
    c1, c2 = len(V1), len(V2)
    out = []
    for j in range(q.shape[1]):
        V, A, J = lim[:, j]
        parts = []
        if need[0, j]:
            parts.append(([q[0, j]] * c1, [ends[0, j]] * c1, [ends[1, j]] * c1, [q[1, j]] * c1,
                          V1[:, j], A1[:, j]))  # fmt: skip
        if need[1, j]:
            m = c1 * c2
            parts.append(([q[1, j]] * m, np.repeat(V1[:, j], c2), np.repeat(A1[:, j], c2),
                          [q[2, j]] * m, np.tile(V2[:, j], c1), np.tile(A2[:, j], c1)))  # fmt: skip
        if need[2, j]:
            parts.append(([q[2, j]] * c2, V2[:, j], A2[:, j], [q[3, j]] * c2, [ends[2, j]] * c2,
                          [ends[3, j]] * c2))  # fmt: skip
        for part in parts:
            cols = [np.asarray(c, dtype=float) for c in part]
            m = len(cols[0])
            out.append(np.stack([*cols, np.full(m, V), np.full(m, A), np.full(m, J)]))
    return np.concatenate(out, axis=1) if out else np.empty((9, 0))


def search_rows() -> np.ndarray:
    """``(9, m)`` the rows (p0, v0, a0, p1, v1, a1, V, A, J) two searches ask for, in batches
    and in their pair steps' tables."""
    robot = dhkin.load("m710ic50_paper")
    limits = robot.limits()
    rows = []
    real, real_pairs = SegmentEngine.joints, SegmentEngine.pair_joints

    def kept(self: SegmentEngine, js: np.ndarray, *states: np.ndarray) -> np.ndarray:
        rows.append(np.stack([*states, self.vmax[js], self._amax[js], self._jmax[js]]))
        return real(self, js, *states)

    def kept_pairs(self: SegmentEngine, q: np.ndarray, ends: np.ndarray,
                   *grids: np.ndarray) -> None:  # fmt: skip
        V1, A1, V2, A2, need = grids[:5]
        rows.append(_pair_rows(q, ends, V1, A1, V2, A2, need, self._limits3))
        real_pairs(self, q, ends, *grids)

    SegmentEngine.joints = kept  # type: ignore[method-assign]
    SegmentEngine.pair_joints = kept_pairs  # type: ignore[method-assign]
    try:
        rng = np.random.default_rng(3)
        lo, hi = robot.lower, robot.upper
        w6 = np.clip(rng.uniform(0.6 * lo + 0.4 * hi - 0.5, 0.4 * lo + 0.6 * hi + 0.5,
                                 size=(6, robot.n)), lo, hi)  # fmt: skip
        for w in (np.radians(TABLE5_DEG), w6):
            fastest_plan(w, limits)
    finally:
        SegmentEngine.joints = real  # type: ignore[method-assign]
        SegmentEngine.pair_joints = real_pairs  # type: ignore[method-assign]
    return np.concatenate(rows, axis=1)


def random_rows(m: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    V, A, J = rng.uniform(0.3, 4, m), rng.uniform(0.5, 15, m), rng.uniform(2, 100, m)
    cap = np.minimum(A, np.sqrt(2 * J * V)) * (1 - 1e-9)
    states = []
    for _ in range(2):
        a = rng.uniform(-1, 1, m) * cap
        states.append((rng.uniform(-1, 1, m) * (V - a * a / (2 * J)) * (1 - 1e-9), a))
    p0 = rng.uniform(-3, 3, m)
    p1 = p0 + rng.uniform(-3, 3, m) * 10.0 ** rng.uniform(-4, 0, m)
    (v0, a0), (v1, a1) = states
    return np.stack([p0, v0, a0, p1, v1, a1, V, A, J])


def compare(name: str, rows: np.ndarray, repeats: int = 5) -> None:
    m = rows.shape[1]
    cols = [np.ascontiguousarray(r) for r in rows]
    out = np.empty(m)
    mine, alone = np.inf, np.inf
    for threads in ("1", None):  # one thread (as ruckig), then every core (dhkin's default)
        if threads is None:
            os.environ.pop("DHKIN_NUM_THREADS", None)
        else:
            os.environ["DHKIN_NUM_THREADS"] = threads
        for _ in range(repeats):
            t = time.perf_counter()
            shortest_durations(*cols, out)
            spent = time.perf_counter() - t
            if threads is None:
                mine = min(mine, spent)
            else:
                alone = min(alone, spent)
    otg, inp, traj = Ruckig(m), InputParameter(m), Trajectory(m)
    inp.synchronization = Synchronization.No
    call, whole = np.inf, np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        lists = [c.tolist() for c in cols]
        inp.current_position, inp.current_velocity, inp.current_acceleration = lists[:3]
        inp.target_position, inp.target_velocity, inp.target_acceleration = lists[3:6]
        inp.max_velocity, inp.max_acceleration, inp.max_jerk = lists[6:]
        t1 = time.perf_counter()
        otg.calculate(inp, traj)
        t2 = time.perf_counter()
        theirs = np.array(traj.independent_min_durations)
        t3 = time.perf_counter()
        call, whole = min(call, t2 - t1), min(whole, t3 - t0)
    same = np.isnan(out)  # the rows the kernel leaves to ruckig (the engine asks it for them)
    diff = np.abs(out[~same] - theirs[~same])
    rel = np.where(diff > 0, diff / np.where(theirs[~same] > 0, theirs[~same], 1.0), 0.0)
    print(f"{name:34s} {m:8d} {alone / m * 1e9:8.0f} {mine / m * 1e9:8.0f} {call / m * 1e9:9.0f}"
          f" {whole / m * 1e9:10.0f} {call / alone:7.2f} {call / mine:7.2f} {rel.max():11.1e}"
          f" {same.sum():6d}")  # fmt: skip


def main() -> None:
    cores = os.cpu_count()
    print(f"one joint's shortest duration, ns per row (ruckig: one unsynchronised call; dhkin on "
          f"one thread and on every core, {cores} here)")  # fmt: skip
    print(f"{'rows':34s} {'count':>8s} {'dhkin 1':>8s} {'dhkin':>8s} {'ruckig':>9s} "
          f"{'+ lists':>10s} {'ratio 1':>7s} {'ratio':>7s} {'max rel diff':>11s} "
          f"{'left':>6s}")  # fmt: skip
    compare("a fastest_plan search's (T5, 6 wp)", search_rows())
    compare("random, feasible states", random_rows(200_000))
    print("(ratio: ruckig's call / dhkin's, on one thread and on every core; + lists: ruckig "
          "with its list conversions; left: rows the kernel leaves to ruckig, the same moving "
          "state at both ends)")  # fmt: skip


if __name__ == "__main__":
    main()
