"""The compiled one-joint kernel (src/dhkin/traj/_nativejerk.c) against ruckig, the independent
reference: the least time of a jerk-limited motion between two states of one joint, for states
inside the set the fastest plan's search uses (|a| ≤ A, |v| + a²/(2J) ≤ V)."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

import dhkin
from dhkin.traj._fastest_engine import SegmentEngine
from dhkin.traj._nativejerk import pair_durations, shortest_duration, shortest_durations

SAFETY = 1 - 1e-9


def _ruckig(rows: np.ndarray) -> np.ndarray:
    """ruckig's own shortest duration of each row (p0, v0, a0, p1, v1, a1, V, A, J), one call a
    row (a batch fails whole when one row fails); NaN where ruckig refuses."""
    from ruckig import InputParameter, Result, Ruckig, RuckigError, Trajectory

    otg, inp, out = Ruckig(1), InputParameter(1), Trajectory(1)
    found = np.full(len(rows), np.nan)
    for i, (p0, v0, a0, p1, v1, a1, V, A, J) in enumerate(rows.tolist()):
        inp.max_velocity, inp.max_acceleration, inp.max_jerk = [V], [A], [J]
        inp.current_position, inp.current_velocity, inp.current_acceleration = [p0], [v0], [a0]
        inp.target_position, inp.target_velocity, inp.target_acceleration = [p1], [v1], [a1]
        try:
            if otg.calculate(inp, out) in (Result.Working, Result.Finished):
                found[i] = out.independent_min_durations[0]
        except RuckigError:
            pass
    return found


def _states(rng: np.random.Generator, m: int, V: np.ndarray, A: np.ndarray,
            J: np.ndarray) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """Velocities and accelerations inside the feasible set: some at rest, some on its edge
    (|v| + a²/(2J) = V, or |a| at its cap), the rest anywhere in it."""
    cap = np.minimum(A, np.sqrt(2 * J * V)) * SAFETY
    u = rng.uniform(-1, 1, m)
    r = rng.uniform(-1, 1, m)
    u = np.where(rng.random(m) < 0.1, np.sign(u), u)
    u = np.where(rng.random(m) < 0.1, 0.0, u)
    r = np.where(rng.random(m) < 0.1, np.sign(r), r)
    a = u * cap
    v = r * (V - a * a / (2 * J)) * SAFETY
    rest = rng.random(m) < 0.1
    return np.where(rest, 0.0, v), np.where(rest, 0.0, a)


def _rows(seed: int, m: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    V, A, J = rng.uniform(0.3, 4, m), rng.uniform(0.5, 15, m), rng.uniform(2, 100, m)
    v0, a0 = _states(rng, m, V, A, J)
    v1, a1 = _states(rng, m, V, A, J)
    p0 = rng.uniform(-3, 3, m)
    # distances from 1e-4 rad to 3 rad, and some moves back to the same position
    p1 = p0 + rng.uniform(-3, 3, m) * 10.0 ** rng.uniform(-4, 0, m)
    p1 = np.where(rng.random(m) < 0.03, p0, p1)
    return np.column_stack([p0, v0, a0, p1, v1, a1, V, A, J])


def _kernel(rows: np.ndarray) -> np.ndarray:
    out = np.empty(len(rows))
    p0, v0, a0, p1, v1, a1, V, A, J = (np.ascontiguousarray(c) for c in rows.T)
    shortest_durations(p0, v0, a0, p1, v1, a1, V, A, J, out)
    return out


def _pair_rows(q: np.ndarray, ends: np.ndarray, V1: np.ndarray, A1: np.ndarray, V2: np.ndarray,
               A2: np.ndarray, need: np.ndarray,
               limits: np.ndarray) -> list[np.ndarray]:  # fmt: skip
    """The rows (p0, v0, a0, p1, v1, a1, V, A, J) of a pair step's three tables, of the joints
    ``need`` marks in each part, in the tables' order (joint, then grid state at the first via,
    then at the second): built one by one, as the tables' definition reads."""
    n, c1, c2 = q.shape[1], len(V1), len(V2)
    parts: list[list[list[float]]] = [[], [], []]
    for j in range(n):
        lim = limits[:, j].tolist()
        if need[0, j]:
            parts[0] += [[q[0, j], ends[0, j], ends[1, j], q[1, j], V1[c, j], A1[c, j], *lim]
                         for c in range(c1)]  # fmt: skip
        if need[1, j]:
            parts[1] += [[q[1, j], V1[a, j], A1[a, j], q[2, j], V2[b, j], A2[b, j], *lim]
                         for a in range(c1) for b in range(c2)]  # fmt: skip
        if need[2, j]:
            parts[2] += [[q[2, j], V2[b, j], A2[b, j], q[3, j], ends[2, j], ends[3, j], *lim]
                         for b in range(c2)]  # fmt: skip
    return [np.array(rows, dtype=float).reshape(-1, 9) for rows in parts]


@pytest.mark.parametrize("seed", range(4))
def test_the_shortest_duration_is_ruckig_s(seed: int) -> None:
    """On 3000 random rows each (limits, states, distances over four decades) the kernel's
    duration is ruckig's to 1e-9, on every row ruckig plans; it covers every row."""
    rows = _rows(seed, 3000)
    mine, theirs = _kernel(rows), _ruckig(rows)
    assert not np.isnan(mine).any()
    planned = ~np.isnan(theirs)
    assert planned.mean() > 0.99
    np.testing.assert_allclose(mine[planned], theirs[planned], rtol=1e-9, atol=1e-12)


def test_the_states_of_the_fastest_plan_s_search(m710: dhkin.Robot) -> None:
    """Single joints the search plans for Table 5 (4000 of about 45 000), in batches and in
    its pair steps' tables: the kernel's duration is ruckig's to 1e-9, except the same moving
    state at both ends (a joint that does not move between two waypoints, passed at the same
    speed), which it leaves to ruckig; the engine's answer for every row is ruckig's."""
    seen: list[np.ndarray] = []
    real, real_pairs = SegmentEngine.joints, SegmentEngine.pair_joints

    def kept(self: SegmentEngine, js: np.ndarray, *states: np.ndarray) -> np.ndarray:
        q0, v0, a0, q1, v1, a1 = states
        seen.append(np.column_stack([q0, v0, a0, q1, v1, a1, self.vmax[js], self._amax[js],
                                     self._jmax[js]]))  # fmt: skip
        return real(self, js, *states)

    def kept_pairs(
        self: SegmentEngine, q: np.ndarray, ends: np.ndarray, *grids: np.ndarray
    ) -> None:
        V1, A1, V2, A2, need = grids[:5]
        seen.extend(_pair_rows(q, ends, V1, A1, V2, A2, need, self._limits3))
        real_pairs(self, q, ends, *grids)

    from dhkin.traj.fastest import fastest_plan

    w = np.radians([[0, 90, 0, 0, 90, 0], [45, 60, -20, 0, 40, 120], [0, 110, -40, 0, -110, 240],
                    [0, 90, -10, 0, -100, 360]])  # fmt: skip
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(SegmentEngine, "joints", kept)
        patch.setattr(SegmentEngine, "pair_joints", kept_pairs)
        fastest_plan(w, m710.limits())
    every = np.concatenate(seen)
    assert len(every) > 20_000
    pick = np.random.default_rng(0).choice(len(every), 4000, replace=False)
    rows = every[pick]
    mine, theirs = _kernel(rows), _ruckig(rows)
    same = np.all(rows[:, :3] == rows[:, 3:6], axis=1) & np.any(rows[:, 1:3] != 0, axis=1)
    assert 0 < same.sum() < 20
    np.testing.assert_array_equal(np.isnan(mine), same)
    np.testing.assert_allclose(mine[~same], theirs[~same], rtol=1e-9, atol=1e-12)
    engine = SegmentEngine(m710.limits())
    joint = np.array([int(np.flatnonzero(engine.vmax == V)[0]) for V in rows[:, 6]])
    q0, v0, a0, q1, v1, a1 = (np.ascontiguousarray(c) for c in rows[:, :6].T)
    found = engine.joints(joint, q0, v0, a0, q1, v1, a1)
    np.testing.assert_allclose(found, theirs, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize(
    "row",
    [
        (0, 0, 0, 0.5, -1, 1e-9, 1, 2, 10),  # an end on the boundary |v| + a²/(2J) = V
        (0, -1, 0, 0, -1, 1e-10, 1, 2, 10),
        (0, 1.0000000005, 0, 0.5, 1, 0, 1, 2, 10),  # accepted just beyond it
        (0, 1, 1e-6, 0.5, 1, 0, 1, 2, 10),
        (2.690121016408357, -0.8465102227520105, -6.2443463204917485e-09, 2.5385844307086027,
         0.7640901708448633, 3.769194668135259, 0.8465102227520105, 5.805116250649747,
         86.18551018570328),
        (0, 0.5, 1e-9, 0, 0.5, 0, 1, 2, 10),  # nearly the same moving state: away and back
        (0, -1, 1e-10, 0, -1, 0, 1, 2, 10),
        (5, 0, -1, 5.00000000001, 0, -1, 1000, 1, 0.001),
        (0, -9.053904871495835e-08, 0.008949043222887998, -1.2334432997497589e-11,
         -4.85657524086755e-07, -0.004393430281549939, 8.080735329976912e-07,
         0.008949043231837041, 60.17512869865801),  # tiny scales
        (0, 0, -0.001, -539.1642590007979, 0, -0.001, 1, 0.001, 0.001),  # a long move
        (0, -12.391065669024744, -0.014572043801927437, -292.76120591638755, 45.876573243432844,
         0.011848096813422472, 68.71449891290962, 0.02928675904831421, 0.0017487860838142218),
        (-269.9076844834587, -112.3646322906812, 0.0061180300991144285, -269.9076844834587,
         81.10229321672846, -0.0012627678734702958, 122.95529882984123, 0.007461759189635847,
         0.2748286600888749),  # both plateaus, thousands of seconds
    ],
)  # fmt: skip
def test_rows_a_review_found(row: tuple[float, ...]) -> None:
    """Rows on or near the feasible set's boundary, nearly the same moving state at both ends,
    tiny and huge scales: ruckig's duration (an earlier kernel lost, or missed, each)."""
    rows = np.array([row], dtype=float)
    np.testing.assert_allclose(_kernel(rows), _ruckig(rows), rtol=1e-9)


SCALES = [(2.0**-10, 2.0**-15), (2.0**10, 2.0**15), (2.0**-20, 2.0**5), (2.0**20, 2.0**-30),
          (2.0**30, 2.0**30), (2.0**-30, 2.0**-20)]  # fmt: skip


@pytest.mark.parametrize(("time", "length"), SCALES)
def test_a_rescaled_problem_takes_the_rescaled_time(time: float, length: float) -> None:
    """Positions scaled by ``length`` and time by ``time`` (velocity by length / time, the
    acceleration and jerk by length / time², length / time³; powers of two, so exactly): the
    duration is ``time`` times the original, on 3000 random rows; nothing to do with ruckig."""
    rows = _rows(11, 3000)
    scale = np.array([length, length / time, length / time**2] * 2
                     + [length / time, length / time**2, length / time**3])  # fmt: skip
    base = _kernel(rows)
    assert not np.isnan(base).any()
    np.testing.assert_allclose(_kernel(rows * scale), base * time, rtol=1e-9)


def test_states_on_the_boundary_are_covered_and_no_slower_than_ruckig() -> None:
    """States exactly on |v| + a²/(2J) = V (ruckig refuses some and is slower than the optimum
    on others): the kernel gives every row a duration, none longer than ruckig's where ruckig
    plans (the kernel's profile is checked by integration, ruckig's is one more valid one),
    but the same moving state at both ends, which it leaves to ruckig."""
    rng = np.random.default_rng(4)
    m = 2000
    rows = _rows(5, m)
    V, J = rows[:, 6], rows[:, 8]
    for first in (1, 4):  # velocity columns: on the boundary, either sign
        a = rows[:, first + 1]
        rows[:, first] = rng.choice([-1.0, 1.0], m) * (V - a * a / (2 * J))
    mine, theirs = _kernel(rows), _ruckig(rows)
    same = np.all(rows[:, :3] == rows[:, 3:6], axis=1)  # left to ruckig (the engine asks it)
    np.testing.assert_array_equal(np.isnan(mine), same)
    planned = ~np.isnan(theirs) & ~same
    assert np.all(mine[planned] <= theirs[planned] * (1 + 1e-9))
    assert np.mean(np.isclose(mine[planned], theirs[planned], rtol=1e-9)) > 0.5


def test_one_row_is_the_batch_s() -> None:
    rows = _rows(7, 200)
    batch = _kernel(rows)
    one = np.array([shortest_duration(*row) for row in rows.tolist()])
    np.testing.assert_array_equal(one, batch)


@pytest.mark.parametrize("threads", ["1", "2", "5"])
@pytest.mark.parametrize("size", [256, 257, 2898, 5000])
def test_a_batch_over_threads_is_the_rows_one_at_a_time(
    threads: str, size: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A batch runs over ``DHKIN_NUM_THREADS`` threads in chunks of 256 rows (256 rows: on the
    calling thread alone; 257: a chunk of 256 and one of 1; 2 898: the search's typical batch;
    5 000: the last chunk short): every row the same as alone, NaN rows included."""
    rows = _rows(8, size)
    rows[::97, 2] = rows[::97, 7] * 2  # an acceleration beyond its limit: NaN
    monkeypatch.setenv("DHKIN_NUM_THREADS", threads)
    batch = _kernel(rows)
    one = np.array([shortest_duration(*row) for row in rows.tolist()])
    np.testing.assert_array_equal(one, batch)
    assert np.isnan(batch[::97]).all() and np.isfinite(batch).mean() > 0.9


def test_simple_cases_in_closed_form() -> None:
    """Rest to rest over D with the velocity and acceleration limits reached: D/V + V/A + A/J;
    with neither reached: (32 D / J)^(1/3); staying at rest: 0."""
    V, A, J = 1.0, 2.0, 10.0
    assert shortest_duration(0.0, 0.0, 0.0, 5.0, 0.0, 0.0, V, A, J) == pytest.approx(
        5.0 / V + V / A + A / J, rel=1e-12)  # fmt: skip
    D = 1e-3  # too short for either limit: 4 jerk phases of (D / 2J)^(1/3)
    assert shortest_duration(0.0, 0.0, 0.0, D, 0.0, 0.0, V, A, J) == pytest.approx(
        (32 * D / J) ** (1 / 3), rel=1e-12)  # fmt: skip
    assert shortest_duration(0.3, 0.0, 0.0, 0.3, 0.0, 0.0, V, A, J) == 0.0  # stays at rest


@pytest.mark.parametrize(
    "row",
    [
        (0.0, 0.0, 2.5, 1.0, 0.0, 0.0, 1.0, 2.0, 10.0),  # |a| above A
        (0.0, 0.9, 2.0, 1.0, 0.0, 0.0, 1.0, 2.0, 10.0),  # v + a²/(2J) above V: must brake
        (0.0, 1.5, 0.0, 1.0, 0.0, 0.0, 1.0, 2.0, 10.0),  # above V
        (0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 2.0, 10.0),  # no velocity limit given
        (0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, -2.0, 10.0),
        (0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 2.0, math.inf),
        (math.nan, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 2.0, 10.0),
        (0.0, 0.0, 0.0, math.inf, 0.0, 0.0, 1.0, 2.0, 10.0),
        (0.5, 0.3, 0.0, 0.5, 0.3, 0.0, 1.0, 2.0, 10.0),  # the same moving state: ruckig's
    ],
)
def test_rows_outside_what_it_covers_are_nan(row: tuple[float, ...]) -> None:
    assert math.isnan(shortest_duration(*row))


def test_the_engine_plans_the_rows_it_does_not_cover_with_ruckig(m710: dhkin.Robot) -> None:
    """A state that must brake (|v| + a²/(2J) above V) is planned by ruckig, the others by the
    kernel, in one call: each row's duration is ruckig's."""
    limits = m710.limits()
    assert limits.velocity is not None and limits.acceleration is not None
    engine = SegmentEngine(limits)
    js = np.array([0, 1, 2])
    vmax = limits.velocity[js]
    v0 = np.array([0.2, 0.99, -0.3]) * vmax
    a0 = np.array([0.0, 0.5, 0.0]) * limits.acceleration[js]  # joint 1 must brake first
    z = np.zeros(3)
    q1 = np.array([0.5, 0.4, -0.6])
    found = engine.joints(js, z, v0, a0, q1, z, z)
    assert limits.jerk is not None
    rows = np.column_stack([z, v0, a0, q1, z, z, vmax, limits.acceleration[js],
                            limits.jerk[js]])  # fmt: skip
    assert math.isnan(shortest_duration(*rows[1]))
    np.testing.assert_allclose(found, _ruckig(rows), rtol=1e-9)
    assert engine.joint_count == 3


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda a: a.astype(np.float32), "must be a C-contiguous"),
        (lambda a: a[::2], "must be a C-contiguous"),
        (lambda a: a[:-1], "wrong shape"),
        (lambda a: a.reshape(2, -1), "must be a C-contiguous"),
        (lambda a: a.tolist(), "must be a numpy array"),
    ],
)
def test_malformed_arrays_are_refused(change: Callable[[np.ndarray], Any], message: str) -> None:
    rows = [np.ascontiguousarray(c) for c in _rows(1, 8).T]
    many: Any = shortest_durations  # called with what its signature refuses
    one: Any = shortest_duration
    out = np.empty(8)
    for i in range(9):
        args = list(rows)
        args[i] = change(args[i])
        with pytest.raises(TypeError, match=message):
            many(*args, out)
    ro = np.empty(8)
    ro.flags.writeable = False
    with pytest.raises(TypeError, match="writable"):
        many(*rows, ro)
    with pytest.raises(TypeError, match="10 arrays"):
        many(*rows)
    with pytest.raises(TypeError, match="9 numbers"):
        one(1.0, 2.0)
    for i, name in enumerate(("p0", "v0", "a0", "p1", "v1", "a1", "V", "A", "J")):
        numbers: list[object] = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 1.0, 1.0]
        numbers[i] = "1"
        with pytest.raises(TypeError, match=f"^shortest_duration: {name} must be a real number, "
                                            "not str$"):  # fmt: skip
            one(*numbers)


def _pair_input(seed: int, n: int, c1: int, c2: int) -> tuple[np.ndarray, ...]:
    """A pair step's input of ``n`` joints: positions ``(4, n)`` [rad], fixed end states
    ``(4, n)``, grid states ``(c1, n)`` and ``(c2, n)`` inside the feasible set, limits
    ``(3, n)``."""
    rng = np.random.default_rng(seed)
    lim = np.stack([rng.uniform(0.3, 4, n), rng.uniform(0.5, 15, n), rng.uniform(2, 100, n)])
    q = rng.uniform(-3, 3, (4, n))
    q[2, 0] = q[1, 0]  # a joint that does not move between the two vias

    def states(c: int) -> tuple[np.ndarray, np.ndarray]:
        v, a = zip(*(_states(rng, c, *lim[:, j]) for j in range(n)), strict=True)
        return np.ascontiguousarray(np.array(v).T), np.ascontiguousarray(np.array(a).T)

    (v0, a0), (V1, A1), (V2, A2), (v3, a3) = states(1), states(c1), states(c2), states(1)
    ends = np.concatenate([v0, a0, v3, a3])
    return q, ends, V1, A1, V2, A2, lim


@pytest.mark.parametrize("threads", ["1", "2", "5"])
@pytest.mark.parametrize(("n", "c1", "c2"), [(6, 21, 21), (6, 45, 21), (2, 3, 7), (1, 1, 1)])
def test_a_pair_step_s_tables_are_their_rows_planned_one_by_one(
    threads: str, n: int, c1: int, c2: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The tables of the joints marked in each part are the batch kernel's durations of their
    rows, built one by one from the tables' definition (grids of different sizes, so a swapped
    index shows; over 1, 2 and 5 threads), bit for bit; the unmarked joints' rows are left as
    they were, and the count is the rows planned."""
    monkeypatch.setenv("DHKIN_NUM_THREADS", threads)
    q, ends, V1, A1, V2, A2, lim = _pair_input(n + c1 + c2, n, c1, c2)
    need = np.ones((3, n), dtype=np.uint8)
    if n > 1:
        need[0, 1] = need[1, 0] = need[2, n - 1] = 0
    tables = [np.full((n, c1), -7.0), np.full((n, c1, c2), -7.0), np.full((n, c2), -7.0)]
    count = pair_durations(q, ends, V1, A1, V2, A2, need, lim, *tables)
    rows = _pair_rows(q, ends, V1, A1, V2, A2, need, lim)
    assert count == sum(len(r) for r in rows)
    for part, (table, part_rows) in enumerate(zip(tables, rows, strict=True)):
        marked = need[part].astype(bool)
        np.testing.assert_array_equal(table[marked].ravel(), _kernel(part_rows))
        assert (table[~marked] == -7.0).all()
    assert np.isfinite(np.concatenate([t.ravel() for t in tables])).all()
    nothing = [np.full_like(t, -7.0) for t in tables]
    assert pair_durations(q, ends, V1, A1, V2, A2, np.zeros_like(need), lim, *nothing) == 0
    assert all((t == -7.0).all() for t in nothing)


def test_the_engine_s_pair_tables_plan_what_the_kernel_does_not_cover_with_ruckig(
    m710: dhkin.Robot,
) -> None:
    """States that must brake (|v| + a²/(2J) above V) leave their rows to ruckig and the rest
    to the kernel: a fixed end state at the first via (joint 1's first table), a grid state at
    the first via (joint 2's row 1 of its first table and of its middle one) and one at the
    second (joint 3's column 2 of its middle table and of its last one). Every marked row's
    duration is ruckig's, the count is every row."""
    limits = m710.limits()
    engine = SegmentEngine(limits)
    q, ends, V1, A1, V2, A2, _ = _pair_input(3, 6, 5, 4)
    lim = engine._limits3
    for j in range(6):  # the grid states inside this robot's feasible set
        for X in (V1, A1, V2, A2, ends):
            X[:, j] *= 0.2
    ends[0, 1], ends[1, 1] = 0.99 * lim[0, 1], 0.5 * lim[1, 1]  # joint 1 must brake first
    V1[1, 2], A1[1, 2] = 0.99 * lim[0, 2], 0.5 * lim[1, 2]
    V2[2, 3], A2[2, 3] = -0.99 * lim[0, 3], -0.5 * lim[1, 3]
    need = np.ones((3, 6), dtype=np.uint8)
    need[2, 4] = 0
    tables = [np.full((6, 5), -7.0), np.full((6, 5, 4), -7.0), np.full((6, 4), -7.0)]
    engine.pair_joints(q, ends, V1, A1, V2, A2, need, *tables)
    rows = _pair_rows(q, ends, V1, A1, V2, A2, need, lim)
    missed = [np.isnan(_kernel(r)) for r in rows]  # where the kernel leaves rows to ruckig
    expected_first = np.zeros((6, 5), dtype=bool)
    expected_first[1] = True
    expected_first[2, 1] = True
    expected_middle = np.zeros((6, 5, 4), dtype=bool)
    expected_middle[2, 1, :] = expected_middle[3, :, 2] = True
    expected_last = np.zeros((5, 4), dtype=bool)  # joint 4 not marked: rows of 0, 1, 2, 3, 5
    expected_last[3, 2] = True
    np.testing.assert_array_equal(missed[0], expected_first.ravel())
    np.testing.assert_array_equal(missed[1], expected_middle.ravel())
    np.testing.assert_array_equal(missed[2], expected_last.ravel())
    for part, (table, part_rows) in enumerate(zip(tables, rows, strict=True)):
        np.testing.assert_allclose(table[need[part].astype(bool)].ravel(), _ruckig(part_rows),
                                   rtol=1e-9, atol=1e-12)  # fmt: skip
    assert tables[2][4].tolist() == [-7.0] * 4
    assert engine.joint_count == sum(len(r) for r in rows)


def test_a_malformed_pair_step_is_refused_by_name() -> None:
    q, ends, V1, A1, V2, A2, lim = _pair_input(4, 3, 5, 4)
    need = np.ones((3, 3), dtype=np.uint8)
    good: list[Any] = [q, ends, V1, A1, V2, A2, need, lim, np.zeros((3, 5)), np.zeros((3, 5, 4)),
                       np.zeros((3, 4))]  # fmt: skip
    names = ("q", "ends", "V1", "A1", "V2", "A2", "need", "limits", "first", "middle", "last")
    call: Any = pair_durations  # called with what its signature refuses
    for i, name in enumerate(names):
        # one row fewer where the rows are fixed (positions, ends, marks, limits), else one
        # joint or state fewer
        shorter = np.ascontiguousarray(good[i][:-1] if i in (0, 1, 6, 7) else good[i][..., :-1])
        other = good[i].astype(np.float32 if i != 6 else np.int64)
        for bad, why in ((shorter, "has the wrong shape"), (other, "must be a C-contiguous")):
            args = list(good)
            args[i] = bad
            with pytest.raises(TypeError, match=f"^pair_durations: {name} {why}"):
                call(*args)
    ro = np.zeros((3, 4))
    ro.flags.writeable = False
    with pytest.raises(TypeError, match="last must be a C-contiguous, writable"):
        call(*good[:10], ro)
    with pytest.raises(TypeError, match="11 arrays"):
        call(*good[:10])
    with pytest.raises(TypeError, match="^pair_durations: ends "):  # the first of two named
        call(good[0], good[1][:-1].copy(), good[2][:-1].copy(), *good[3:])
