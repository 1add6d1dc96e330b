"""The local pattern search over the via states: the fastest plan's second opinion on short
waypoint lists (:data:`PATTERN_MAX_WAYPOINTS`).

The structured search (:mod:`dhkin.traj._fastest_search`) finds the shorter plan on most sets,
but not on all: on some short ones this search, which moves one via's state at a time, stops in
a better minimum (the benchmark's 4-point pick-and-place set). Both are cheap for a few
waypoints, so both run and the shorter plan is kept; beyond :data:`PATTERN_MAX_WAYPOINTS` the
structured search alone runs (its cost is linear in the number of waypoints, this one's is not).

1. the first :data:`STARTS` of the structured search's heuristic starts (each joint's via
   velocity a fraction of the slower of its two neighbouring average speeds in the common
   direction, 0 where the joint turns back or stands still; the accelerations at 0);
2. a local pattern search: one joint's via velocity or acceleration, or a whole via's velocity or
   acceleration vector, is moved by a step; a move changes only the two segments around its via,
   which are planned only when the joints' own durations (the moved joint's alone, or every
   joint's in one unsynchronised call) leave a gain; the move is kept if the total gets shorter;
   a via's step is halved when none of its moves helps, and a via that improves wakes its
   converged neighbours. Each start is searched coarsely (steps down to :data:`COARSE_TOL` of
   each limit), the best one then down to ``tol``.
"""

from __future__ import annotations

import numpy as np

from dhkin._validate import FloatArray
from dhkin.traj._fastest_engine import SegmentEngine
from dhkin.traj._fastest_search import heuristic_starts
from dhkin.traj._fastest_vias import SAFETY, accel_cap, joint_may_gain

PATTERN_MAX_WAYPOINTS = 12
"""Up to this many waypoints the pattern search runs beside the structured one."""
STARTS = 1
"""How many of the heuristic starts (in the order of their fractions) are searched: on the
benchmark's sets, more starts searched coarsely led to a worse one refined, never a better."""
COARSE_TOL = 0.06
"""The coarse search from each start stops at steps below this fraction of the limits."""


def _project(v: FloatArray, a: FloatArray, vmax: FloatArray, amax: FloatArray,
             jmax: FloatArray) -> tuple[FloatArray, FloatArray]:  # fmt: skip
    """The nearest via state in ``|a| ≤ a_max``, ``|v| + a²/(2 j) ≤ v_max`` (a first, then v)."""
    a_cap = accel_cap(vmax, amax, jmax)
    a = np.clip(a, -a_cap, a_cap)
    v_cap = (vmax - a * a / (2.0 * jmax)) * SAFETY
    return np.clip(v, -v_cap, v_cap), a


def _vector_may_gain(engine: SegmentEngine, w: FloatArray, m: int, V: FloatArray, A: FloatArray,
                     before: float) -> bool:  # fmt: skip
    """Whether via ``m``'s new state can shorten the two segments around it, judged by every
    joint's own durations (one unsynchronised engine call)."""
    n = w.shape[1]
    J = np.arange(n)
    d = engine.joints(np.concatenate([J, J]), w[m - 1 : m + 1].ravel(), V[m - 1 : m + 1].ravel(),
                      A[m - 1 : m + 1].ravel(), w[m : m + 2].ravel(), V[m : m + 2].ravel(),
                      A[m : m + 2].ravel())  # fmt: skip
    return bool(d[:n].max() + d[n:].max() < before - 1e-12)


def pattern_search(engine: SegmentEngine, w: FloatArray, rest: FloatArray, vmax: FloatArray,
                   amax: FloatArray, jmax: FloatArray, tol: float,
                   max_sweeps: int) -> tuple[FloatArray, FloatArray, int]:  # fmt: skip
    """Via states ``(V, A)`` ``(k, n)`` [rad/s, rad/s²] through the waypoints ``w`` [rad] found
    by the pattern search, and the sweeps it made.

    Args:
        engine: the segment planner (its count of plans goes on).
        w: ``(k, n)`` distinct consecutive waypoints [rad], k ≥ 3.
        rest: ``(k − 1,)`` [s] the rest-to-rest segment durations.
        vmax: velocity limits [rad/s].
        amax: acceleration limits [rad/s²].
        jmax: jerk limits [rad/s³].
        tol: the smallest step, as a fraction of each joint's limits.
        max_sweeps: the most sweeps of each search (from a start, then the refinement).
    """
    k, n = w.shape
    w_lists = w.tolist()

    def seg(i: int, V: FloatArray, A: FloatArray) -> float:
        return engine.plan_lists(w_lists[i], V[i].tolist(), A[i].tolist(), w_lists[i + 1],
                                 V[i + 1].tolist(), A[i + 1].tolist())  # fmt: skip

    def joints(T: float) -> list[float]:  # every joint's own duration in the last plan
        return list(engine.out.independent_min_durations) if np.isfinite(T) else [np.inf] * n

    starts: list[FloatArray] = []  # the structured search's heuristic starts, each once
    for V0 in heuristic_starts(w, rest, vmax, amax, jmax)[:STARTS]:
        if not any(np.array_equal(V0, s) for s in starts):
            starts.append(V0)
    vmax_l, amax_l, jmax_l = vmax.tolist(), amax.tolist(), jmax.tolist()
    a_cap = accel_cap(vmax, amax, jmax).tolist()

    def search(V: FloatArray, A: FloatArray, tol: float) -> tuple[float, int]:
        T = np.empty(k - 1)
        D = []  # per segment, every joint's own duration
        for i in range(k - 1):
            T[i] = seg(i, V, A)
            D.append(joints(T[i]))
        sweeps = 0
        step = np.full(k, 0.25)
        step[[0, -1]] = 0.0
        while np.any(step >= tol) and sweeps < max_sweeps:
            for m in map(int, np.flatnonzero(step >= tol)):
                improved = False
                for kind in range(2 * n + 2):
                    for sign in (1.0, -1.0):
                        if kind < 2 * n:  # one joint's velocity or acceleration: scalars
                            j = kind % n
                            v_old, a_old = float(V[m, j]), float(A[m, j])
                            v, a = v_old, a_old
                            if kind < n:
                                v += sign * step[m] * vmax_l[j]
                            else:
                                a = min(max(a + sign * step[m] * amax_l[j], -a_cap[j]), a_cap[j])
                            cap = (vmax_l[j] - a * a / (2.0 * jmax_l[j])) * SAFETY
                            v = min(max(v, -cap), cap)
                            if v == v_old and a == a_old:
                                continue
                            V[m, j], A[m, j] = v, a
                        else:  # the whole via's velocity or acceleration vector, scaled
                            vs_old, as_old = V[m].copy(), A[m].copy()
                            if kind == 2 * n:
                                V[m] *= 1.0 + sign * step[m]
                            else:
                                A[m] *= 1.0 + sign * step[m]
                            V[m], A[m] = _project(V[m], A[m], vmax, amax, jmax)
                            if np.array_equal(V[m], vs_old) and np.array_equal(A[m], as_old):
                                continue
                        before = T[m - 1] + T[m]
                        if kind < 2 * n and not joint_may_gain(
                            engine, j, (w_lists[m - 1][j], w_lists[m][j], w_lists[m + 1][j]),
                            (float(V[m - 1, j]), float(A[m - 1, j])), (v, a),
                            (float(V[m + 1, j]), float(A[m + 1, j])), D[m - 1], D[m], before,
                        ):  # fmt: skip
                            V[m, j], A[m, j] = v_old, a_old
                            continue
                        if kind >= 2 * n and not _vector_may_gain(engine, w, m, V, A, before):
                            V[m], A[m] = vs_old, as_old
                            continue
                        t_in = seg(m - 1, V, A)
                        d_in = joints(t_in)
                        t_out = seg(m, V, A)
                        if t_in + t_out < before - 1e-12:
                            T[m - 1], T[m] = t_in, t_out
                            D[m - 1], D[m] = d_in, joints(t_out)
                            improved = True
                            break
                        if kind < 2 * n:
                            V[m, j], A[m, j] = v_old, a_old
                        else:
                            V[m], A[m] = vs_old, as_old
                if improved:
                    for neighbour in (m - 1, m + 1):
                        if 0 < neighbour < k - 1 and step[neighbour] < tol:
                            step[neighbour] = step[m]
                else:
                    step[m] /= 2.0
            sweeps += 1
        return float(T.sum()), sweeps

    coarse = max(tol, COARSE_TOL)
    results = []
    sweeps = 0
    for V0 in starts:
        A0 = np.zeros((k, n))
        total, count = search(V0, A0, coarse)
        sweeps += count
        results.append((total, V0, A0))
    _, V, A = min(results, key=lambda r: r[0])
    if coarse > tol:
        sweeps += search(V, A, tol)[1]
    return V, A, sweeps
