"""The via states of the fastest plan's search (:mod:`dhkin.traj._fastest_search`) and the
segment plans between them.

A search holds every inner via's state in box coordinates (per joint ``r``, ``u`` in
``[−1, 1]``: velocity and acceleration as fractions of what the joint can both arrive and leave
with), each segment's synchronised duration and every joint's own shortest duration in each
segment (:class:`Vias`). A candidate state is judged first by the joints' own durations
(:meth:`Vias.step_choices`, :meth:`Vias.try_first`, :meth:`Vias.next_move`), which bound the
segment's from below, and planned whole only when it can still shorten the plan
(:meth:`Vias.try_via`).
"""

from __future__ import annotations

import numpy as np

from dhkin._validate import FloatArray
from dhkin.traj._fastest_chain import GAIN
from dhkin.traj._fastest_engine import SegmentEngine
from dhkin.traj._nativechoice import first_bounds, single_move, via_step

SAFETY = 1.0 - 1e-9
"""Via states stay this fraction inside their feasible set."""
RELEVANT = 0.8
"""A via step plans a joint for every candidate at first only where its own duration is at
least this fraction of the slowest joint's in one of the via's two segments."""
Memo = dict[tuple[str, int, int], tuple[tuple[float, ...], FloatArray]]
"""The latest row of each table of a level's pair steps (:func:`dhkin.traj._fastest_pairs._tables`),
by its part, pair and joint, with the states it was planned for."""
Lists = tuple[list[float], list[float]]
"""A via state as plain floats: its velocities [rad/s] and accelerations [rad/s²]."""


def _box(V: FloatArray, A: FloatArray, vmax: FloatArray, jmax: FloatArray,
         a_cap: FloatArray) -> FloatArray:  # fmt: skip
    """``(k, 2, n)`` the box coordinates (module) of via velocities and accelerations
    ``(k, n)``, clipped into the box; ``a_cap`` the acceleration bound."""
    u = np.clip(A / a_cap, -1.0, 1.0)
    a = u * a_cap
    r = np.clip(V / ((vmax - a * a / (2.0 * jmax)) * SAFETY), -1.0, 1.0)
    return np.stack([r, u], axis=1)


def accel_cap(vmax: FloatArray, amax: FloatArray, jmax: FloatArray) -> FloatArray:
    """``(n,)`` [rad/s²] the largest via acceleration of each joint, ``min(a_max, √(2 j v_max))``
    a little inside (:data:`SAFETY`): beyond it no velocity is feasible."""
    # √(2 j)·√v: 2·j·v overflows for limits near the float range
    return np.minimum(amax, np.sqrt(2.0 * jmax) * np.sqrt(vmax)) * SAFETY


def _physical(X: FloatArray, vmax: FloatArray, jmax: FloatArray,
              a_cap: FloatArray) -> tuple[FloatArray, FloatArray]:  # fmt: skip
    """The velocities and accelerations of box coordinates ``(…, 2, n)``: :func:`_box`
    undone."""
    a = X[..., 1, :] * a_cap
    return X[..., 0, :] * (vmax - a * a / (2.0 * jmax)) * SAFETY, a


class Vias:
    """The via states in box coordinates, their segment plans, durations and every joint's own
    duration in each segment."""

    def __init__(self, engine: SegmentEngine, w: FloatArray, vmax: FloatArray, amax: FloatArray,
                 jmax: FloatArray, V: FloatArray, A: FloatArray) -> None:  # fmt: skip
        self.engine, self.W, self.w = engine, np.ascontiguousarray(w, dtype=float), w.tolist()
        self.k, self.n = w.shape
        self.vmax, self.amax, self.jmax = vmax, amax, jmax
        self.a_cap = accel_cap(vmax, amax, jmax)
        self.limits = (vmax.tolist(), amax.tolist(), jmax.tolist(), self.a_cap.tolist())
        self._limits4 = np.stack([vmax, amax, jmax, self.a_cap])
        self.X = _box(V, A, vmax, jmax, self.a_cap)  # (k, 2, n)
        self._never = [np.inf] * self.n
        self.rows: dict[tuple[object, ...], FloatArray] = {}
        # the pair steps' tables by level (dhkin.traj._fastest_pairs), shared like rows
        self.pair_tables: dict[tuple[object, ...], Memo] = {}
        self.L = self.states(self.X)
        self.T = np.empty(self.k - 1)
        self.D = np.empty((self.k - 1, self.n))
        for i in range(self.k - 1):
            self.T[i], self.D[i] = self.seg(i, self.L[i], self.L[i + 1])
            if engine.fails_check(self.w[i], self.w[i + 1]):
                self.T[i] = np.inf  # not a start to search from

    def copy(self) -> Vias:
        """An independent copy of the states and their plans."""
        other = object.__new__(Vias)
        other.__dict__.update(self.__dict__)
        other.X, other.L = self.X.copy(), list(self.L)
        other.T, other.D = self.T.copy(), self.D.copy()
        return other

    def physical(self, X: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Velocities and accelerations of box coordinates ``(…, 2, n)``."""
        return _physical(X, self.vmax, self.jmax, self.a_cap)

    def states(self, X: FloatArray) -> list[Lists]:
        v, a = self.physical(X)
        return list(zip(v.tolist(), a.tolist(), strict=True))

    def state(self, x: FloatArray) -> Lists:
        """:meth:`states` of one via's box coordinates ``(2, n)`` (plain floats: the search's
        innermost step)."""
        r, u = x.tolist()
        vmax, _, jmax, a_cap = self.limits
        a = [ui * c for ui, c in zip(u, a_cap, strict=True)]
        v = [ri * (vm - ai * ai / (2.0 * jm)) * SAFETY
             for ri, ai, vm, jm in zip(r, a, vmax, jmax, strict=True)]  # fmt: skip
        return v, a

    def seg(self, i: int, s0: Lists, s1: Lists) -> tuple[float, list[float]]:
        """Duration [s] of segment ``i`` between two states, and each joint's own."""
        e = self.engine
        T = e.plan_lists(self.w[i], s0[0], s0[1], self.w[i + 1], s1[0], s1[1])
        if not np.isfinite(T):
            return T, self._never
        return T, e.out.independent_min_durations  # a list: the array is seldom needed

    def tables(self, states: list[tuple[FloatArray, FloatArray]]) -> tuple[FloatArray, ...]:
        """Per segment ``i``, ``(A, B, n)`` [s] every joint's own duration from each of the
        ``A`` states ``states[i]`` (velocities and accelerations, each ``(A, n)``) at via ``i``
        to each of the ``B`` states ``states[i + 1]``; every segment in one engine call."""
        n, parts = self.n, []
        for i in range(self.k - 1):
            (v0, a0), (v1, a1) = states[i], states[i + 1]
            A, B = len(v0), len(v1)
            J = np.tile(np.arange(n), A * B)
            parts.append((J, self.W[i][J], np.repeat(v0, B, axis=0).ravel(),
                          np.repeat(a0, B, axis=0).ravel(), self.W[i + 1][J],
                          np.tile(v1, (A, 1)).ravel(), np.tile(a1, (A, 1)).ravel()))  # fmt: skip
        d = self.engine.joints(*(np.concatenate(column) for column in zip(*parts, strict=True)))
        out, at = [], 0
        for i in range(self.k - 1):
            A, B = len(states[i][0]), len(states[i + 1][0])
            out.append(d[at : at + A * B * n].reshape(A, B, n))
            at += A * B * n
        return tuple(out)

    def _neighbours(self, m: int) -> tuple[FloatArray, FloatArray]:
        """What the compiled steps read of via ``m``'s neighbourhood: ``(3, n)`` [rad] the
        positions of vias ``m − 1``, ``m``, ``m + 1`` and ``(4, n)`` the velocities [rad/s] and
        accelerations [rad/s²] at ``m − 1``, then at ``m + 1``."""
        return self.W[m - 1 : m + 2], np.array([*self.L[m - 1], *self.L[m + 1]])

    def step_choices(self, m: int, cands: FloatArray, tries: int,
                     grid: tuple[int, int] | None) -> np.ndarray:  # fmt: skip
        """``(count, n)`` the choices of a via step at via ``m`` over the candidates ``cands``
        ``(C, 2, n)`` (``cands[0]`` the current state), in the order they are tried: per joint
        the index of its candidate (0 where it keeps its state). Chosen by the compiled
        :func:`dhkin.traj._nativechoice.via_step` from every joint's own durations, planned as
        the choice needs them, the rows it does not cover by ruckig.

        For the candidates of a ``grid`` step, a joint's column depends only on that joint's
        state at the neighbouring via, which seldom changes between two visits (a joint keeps
        its state where it fits): each column is remembered (:attr:`rows`, shared by every
        start's search), and only new ones are planned."""
        C, n, e = len(cands), self.n, self.engine
        t_in, t_out = np.empty((C, n)), np.empty((C, n))
        t_in[0], t_out[0] = self.D[m - 1], self.D[m]
        known = np.zeros((2, n), dtype=np.uint8)
        sides = (self.L[m - 1], self.L[m + 1])
        keys = [[(grid, m, side, j, nb[0][j], nb[1][j]) for j in range(n)]
                for side, nb in enumerate(sides)] if grid is not None else []  # fmt: skip
        for side, table in enumerate((t_in, t_out)):
            for j, key in enumerate(keys[side] if keys else ()):
                row = self.rows.get(key)
                if row is not None:
                    table[1:, j], known[side, j] = row, 1
        remembered = known.copy()
        V, A = self.physical(cands[1:])
        q, ends = self._neighbours(m)
        limits = self._limits4[:3]
        picks = np.empty((tries * (n + 1), n), dtype=np.int64)
        while True:
            count, rows = via_step(q, ends, V, A, limits, float(self.T[m - 1] + self.T[m]), GAIN,
                                   RELEVANT, tries, t_in, t_out, known, picks)  # fmt: skip
            e.joint_count += rows
            if count >= 0:
                break
            for side, table in enumerate((t_in, t_out)):  # the rows the kernel does not cover
                r, js = np.nonzero(np.isnan(table[1:]) & known[side].astype(bool))
                if len(r):
                    if side == 0:
                        found = e.ruckig_joints(js, q[0, js], ends[0, js], ends[1, js], q[1, js],
                                                 V[r, js], A[r, js])  # fmt: skip
                    else:
                        found = e.ruckig_joints(js, q[1, js], V[r, js], A[r, js], q[2, js],
                                                 ends[2, js], ends[3, js])  # fmt: skip
                    table[r + 1, js] = found
        new = known.astype(bool) & ~remembered.astype(bool)
        for side, table in enumerate((t_in, t_out)):
            for j in np.flatnonzero(new[side]).tolist() if keys else ():
                self.rows[keys[side][j]] = table[1:, j].copy()
        return picks[:count]

    def try_first(self, m: int, xs: list[FloatArray]) -> bool:
        """Keep the first of the states ``xs`` (each ``(2, n)``) at via ``m`` that shortens its
        two segments (:meth:`try_via`). A candidate whose slowest joints' own durations (the
        joints near the slowest, :data:`RELEVANT`; by the compiled
        :func:`dhkin.traj._nativechoice.first_bounds`) already leave no gain is not planned
        whole."""
        if not xs:
            return False
        V, A = self.physical(np.stack(xs))
        bound = np.empty(len(xs))
        rows = first_bounds(*self._neighbours(m), V, A, self._limits4[:3], self.D[m - 1],
                            self.D[m], RELEVANT, bound)  # fmt: skip
        self.engine.joint_count += rows
        before = self.T[m - 1] + self.T[m]
        return any(self.try_via(m, xs[c]) for c in np.flatnonzero(bound < before - GAIN).tolist())

    def next_move(self, m: int, h: float, joint: int,
                  move: int) -> tuple[int, int, FloatArray] | None:  # fmt: skip
        """The first of step 5's moves of one joint at via ``m`` from ``(joint, move)`` on that
        may shorten its two segments, with the via's box coordinates after it; None when none
        may. Moves 0 to 3 of each joint: its velocity by ``+h v_max`` and ``−h v_max`` (its
        acceleration kept), its acceleration by ``+h a_max`` and ``−h a_max`` (the velocity
        kept where it stays feasible). A move may shorten them unless the slowest joint's own
        duration in each segment, the moved joint's planned alone (compiled:
        :func:`dhkin.traj._nativechoice.single_move`), already leaves no gain."""
        x = self.X[m]
        found = single_move(*self._neighbours(m), x, self._limits4, self.D[m - 1], self.D[m],
                            float(self.T[m - 1] + self.T[m]), GAIN, SAFETY, h, joint,
                            move)  # fmt: skip
        joint, move, r, u, rows = found
        self.engine.joint_count += rows
        if joint < 0:
            return None
        x = x.copy()
        x[0, joint], x[1, joint] = r, u
        return joint, move, x

    def try_via(self, m: int, x: FloatArray, clean: bool = False) -> bool:
        """Keep state ``x`` ``(2, n)`` at via ``m`` if its two segments get shorter (``clean``:
        and each lasts its slowest joint's own duration)."""
        s = self.state(x)
        before = self.T[m - 1] + self.T[m]
        # each segment passes the exact check's range and velocity tests, checked while the
        # engine holds its plan
        t1, d1 = self.seg(m - 1, self.L[m - 1], s)
        if not t1 < before - GAIN or (clean and not _clean(t1, d1)):
            return False
        if self.engine.fails_check(self.w[m - 1], self.w[m]):
            return False
        t2, d2 = self.seg(m, s, self.L[m + 1])
        if not (t1 + t2 < before - GAIN and (not clean or _clean(t2, d2))):
            return False
        if self.engine.fails_check(self.w[m], self.w[m + 1]):
            return False
        self.X[m], self.L[m] = x, s
        self.T[m - 1], self.T[m], self.D[m - 1], self.D[m] = t1, t2, d1, d2
        return True

    def try_pair(self, m: int, x1: FloatArray, x2: FloatArray) -> bool:
        """Keep states ``x1``, ``x2`` ``(2, n)`` at vias ``m``, ``m + 1`` if their three segments
        get shorter and stay inside the position range and the velocity limits."""
        s1, s2 = self.state(x1), self.state(x2)
        before = self.T[m - 1] + self.T[m] + self.T[m + 1]
        planned, total = [], 0.0
        for i, (a, b) in zip((m - 1, m, m + 1), ((self.L[m - 1], s1), (s1, s2),
                                                 (s2, self.L[m + 2])), strict=True):  # fmt: skip
            t, d = self.seg(i, a, b)
            total += t
            if not total < before - GAIN or self.engine.fails_check(self.w[i], self.w[i + 1]):
                return False
            planned.append((t, d))
        self.X[m], self.L[m], self.X[m + 1], self.L[m + 1] = x1, s1, x2, s2
        for i, (t, d) in zip((m - 1, m, m + 1), planned, strict=True):
            self.T[i], self.D[i] = t, d
        return True

    def take(self, X: FloatArray) -> bool:
        """Keep the states ``X`` of a chain round if the whole plan gets shorter and cleanly;
        else its changed vias one at a time."""
        L = self.states(X)
        same = [np.array_equal(X[m], self.X[m]) for m in range(self.k)]
        planned = []
        for i in range(self.k - 1):
            if same[i] and same[i + 1]:  # planned and checked before
                planned.append((float(self.T[i]), self.D[i].tolist()))
                continue
            planned.append(self.seg(i, L[i], L[i + 1]))
            if self.engine.fails_check(self.w[i], self.w[i + 1]):
                planned[-1] = (np.inf, planned[-1][1])
        T = np.array([p[0] for p in planned])
        if T.sum() < self.T.sum() - GAIN and all(_clean(*p) for p in planned):
            self.X, self.L, self.T = X, L, T
            self.D = np.array([p[1] for p in planned])
            return True
        changed = False
        for m in range(1, self.k - 1):
            if not np.array_equal(X[m], self.X[m]):
                changed |= self.try_via(m, X[m].copy(), clean=True)
        return changed


def _clean(T: float, joints: list[float]) -> bool:
    """The segment lasts its slowest joint's own duration (no joint forced it longer)."""
    return max(joints) * (1.0 + 1e-9) + 1e-12 >= T
