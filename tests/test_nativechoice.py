"""The fastest plan's compiled choices (``dhkin.traj._nativechoice``).

``via_choices`` and ``pair_choices`` pick one grid state per joint at one via, or at two
neighbouring vias, from tables of every joint's own durations; ``via_step`` plans those tables with
the one-joint kernel as its choice needs them; ``single_move`` finds the next move of one joint
that may shorten a via's segments, ``first_bounds`` bounds a via's candidates' segments from below;
``chain_choices`` chooses over the whole chain of vias. Checked here against every choice
enumerated (the first choice is the least sum there is), against the search's earlier numpy
formulation of the same rules (ties, infinities, zero durations: the same choices to the bit), and
on malformed arrays (a TypeError or ValueError naming the argument).
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from dhkin._validate import FloatArray
from dhkin.traj._fastest_chain import (
    DESCENT_PASSES,
    JOINT_PASSES,
)
from dhkin.traj._fastest_chain import GAIN as CHAIN_GAIN
from dhkin.traj._fastest_chain import TIE as CHAIN_TIE
from dhkin.traj._fastest_pairs import shortest_choices
from dhkin.traj._nativechoice import (
    chain_choices,
    first_bounds,
    pair_choices,
    single_move,
    via_choices,
    via_step,
)
from dhkin.traj._nativejerk import shortest_duration

GAIN = 1e-12


def _via(p_in: np.ndarray, p_out: np.ndarray, current: float,
         tries: int = 3) -> list[tuple[float, float, np.ndarray]]:  # fmt: skip
    choices, durations = np.empty((tries, p_in.shape[1]), dtype=np.int64), np.empty((tries, 2))
    count = via_choices(p_in, p_out, current, GAIN, choices, durations)
    return [(float(durations[i, 0]), float(durations[i, 1]), choices[i]) for i in range(count)]


def _via_numpy(p_in: np.ndarray, p_out: np.ndarray, current: float,
               tries: int = 3) -> list[tuple[float, float, np.ndarray]]:  # fmt: skip
    """The rules in numpy: thresholds from the first table, the least second duration under
    each, the shortest sums in stable order, the tightest fit (the current row where it fits)."""
    least = float(p_in.min(axis=0).max())
    thetas = np.unique(p_in[(p_in >= least) & (p_in < current)])
    if not len(thetas):
        return []
    best_out = np.where(p_in[None] <= thetas[:, None, None], p_out[None], np.inf).min(axis=1)
    total = thetas + best_out.max(axis=1)
    out = []
    with np.errstate(divide="ignore", invalid="ignore"):
        for idx in np.argsort(total, kind="stable")[:tries]:
            th, to = thetas[idx], best_out[idx].max()
            if not th + to < current - GAIN:
                break
            fits = (p_in <= th) & (p_out <= to)
            score = np.where(fits, np.maximum((th - p_in) / th, (to - p_out) / to), np.inf)
            score[0] = np.where(fits[0], -1.0, np.inf)
            out.append((float(th), float(to), score.argmin(axis=0)))
    return out


def _pair_numpy(first: np.ndarray, middle: np.ndarray, last: np.ndarray,
                count: int) -> list[tuple[float, np.ndarray, np.ndarray]]:  # fmt: skip
    """The pair rules in numpy: running minima of the middle table over each joint's rows and
    columns sorted by its end durations, every pair of end thresholds at once, the tightest fit."""
    n = len(first)
    o1, o2 = np.argsort(first, axis=1), np.argsort(last, axis=1)
    s1, s2 = np.take_along_axis(first, o1, 1), np.take_along_axis(last, o2, 1)
    joint = np.arange(n)[:, None, None]
    running = middle[joint, o1[:, :, None], o2[:, None, :]]
    np.minimum.accumulate(running, axis=1, out=running)
    np.minimum.accumulate(running, axis=2, out=running)
    th0, th2 = np.unique(s1[np.isfinite(s1)]), np.unique(s2[np.isfinite(s2)])
    th0, th2 = th0[th0 >= s1[:, 0].max()], th2[th2 >= s2[:, 0].max()]
    if not len(th0) or not len(th2):
        return []
    rows = np.stack([np.searchsorted(r, th0, side="right") - 1 for r in s1])
    cols = np.stack([np.searchsorted(r, th2, side="right") - 1 for r in s2])
    th1 = running[joint, rows[:, :, None], cols[:, None, :]].max(axis=0)
    total = th0[:, None] + th2[None, :] + th1
    out, seen, c2 = [], set(), middle.shape[2]
    for flat in np.argsort(total.ravel(), kind="stable")[:count].tolist():
        i0, i2 = np.unravel_index(flat, total.shape)
        if not np.isfinite(total[i0, i2]):
            break
        t0, t1, t2 = float(th0[i0]), float(th1[i0, i2]), float(th2[i2])
        d0, d1, d2 = (max(t, float(np.finfo(float).tiny)) for t in (t0, t1, t2))
        fits = (first[:, :, None] <= t0) & (last[:, None, :] <= t2) & (middle <= t1)
        with np.errstate(over="ignore"):  # a duration of 0 s: only misfits overflow
            slack = np.maximum(
                np.maximum((t0 - first)[:, :, None] / d0, (t2 - last)[:, None, :] / d2),
                (t1 - middle) / d1,
            )
        best = np.where(fits, slack, np.inf).reshape(n, -1).argmin(axis=1)
        a, b = best // c2, best % c2
        if (key := a.tobytes() + b.tobytes()) not in seen:
            seen.add(key)
            out.append((float(total[i0, i2]), a, b))
    return out


def _tables(rng: np.random.Generator, *shapes: tuple[int, ...]) -> list[np.ndarray]:
    """Random duration tables with ties (few decimals), some infinities and zeros."""
    decimals = int(rng.integers(1, 6))
    out = []
    for shape in shapes:
        t = np.round(rng.uniform(0, 2, shape), decimals)
        if rng.random() < 0.25:
            t[rng.random(shape) < 0.2] = np.inf
        if rng.random() < 0.1:
            t[rng.random(shape) < 0.2] = 0.0
        out.append(t)
    return out


@pytest.mark.parametrize("seed", range(8))
def test_the_first_via_choice_is_the_least_sum_over_every_choice(seed: int) -> None:
    """Every choice of one candidate per joint (5^3 of them) enumerated: the first choice's two
    durations are the least sum of the two segments' slowest joints, and the candidates it
    gives fit under them."""
    rng = np.random.default_rng(seed)
    C, m = 5, 3
    p_in, p_out = rng.uniform(0.2, 2.0, (C, m)), rng.uniform(0.2, 2.0, (C, m))
    current = float(p_in[0].max() + p_out[0].max())
    j = np.arange(m)
    least = min(p_in[list(c), j].max() + p_out[list(c), j].max()
                for c in itertools.product(range(C), repeat=m))  # fmt: skip
    found = _via(p_in, p_out, current)
    if least >= current - GAIN:
        assert found == []
        return
    th, to, c = found[0]
    assert th + to == least
    assert p_in[c, j].max() <= th and p_out[c, j].max() <= to
    assert [a + b for a, b, _ in found] == sorted(a + b for a, b, _ in found)
    assert all(a + b < current - GAIN for a, b, _ in found)


def test_a_joint_that_fits_keeps_its_current_state() -> None:
    """Joint 1 sets neither segment: it keeps row 0 though row 2 fits too."""
    p_in = np.array([[2.0, 0.5], [1.0, 0.4], [3.0, 0.3]])
    p_out = np.array([[2.0, 0.5], [1.5, 0.4], [0.5, 0.3]])
    (th, to, c), *_ = _via(p_in, p_out, 4.0)
    assert (th, to) == (1.0, 1.5) and c.tolist() == [1, 0]


def test_no_via_choice_when_nothing_is_shorter() -> None:
    p = np.array([[1.0, 1.0], [1.0, 2.0]])
    assert _via(p, p, 2.0) == []  # the current sum, 2 s, is the least
    assert _via(np.full((3, 2), np.inf), p[[0, 0, 1]], 5.0) == []


@pytest.mark.parametrize("seed", range(10))
def test_the_via_choices_follow_the_numpy_rules_to_the_bit(seed: int) -> None:
    rng = np.random.default_rng(100 + seed)
    for _ in range(150):
        C, m = int(rng.integers(1, 12)), int(rng.integers(1, 7))
        p_in, p_out = _tables(rng, (C, m), (C, m))
        current = (float(p_in[0].max() + p_out[0].max()) if rng.random() < 0.8
                   else float(rng.uniform(0, 4)))  # fmt: skip
        tries = int(rng.integers(1, 5))
        ours, theirs = _via(p_in, p_out, current, tries), _via_numpy(p_in, p_out, current, tries)
        assert len(ours) == len(theirs)
        for (th, to, c), (th2, to2, c2) in zip(ours, theirs, strict=True):
            assert th == th2 and to == to2 and np.array_equal(c, c2)


@pytest.mark.parametrize("seed", range(10))
def test_the_pair_choices_follow_the_numpy_rules_to_the_bit(seed: int) -> None:
    """Also the order of tied sums (whole-number tables) and infinities last."""
    rng = np.random.default_rng(200 + seed)
    for _ in range(100):
        n, c1, c2 = (int(x) for x in rng.integers(1, [7, 10, 10]))
        first, middle, last = _tables(rng, (n, c1), (n, c1, c2), (n, c2))
        if seed % 3 == 0:
            first, middle, last = (np.floor(3 * t) for t in (first, middle, last))
        count = int(rng.integers(1, 6))
        _assert_the_numpy_choices(first, middle, last, count)


def _assert_the_numpy_choices(first: np.ndarray, middle: np.ndarray, last: np.ndarray,
                              count: int) -> None:  # fmt: skip
    """The compiled choices are the numpy rules', to the bit: the same sums and states."""
    ours = shortest_choices(first, middle, last, count)
    theirs = _pair_numpy(first, middle, last, count)
    assert len(ours) == len(theirs)
    for (t, a, b), (t2, a2, b2) in zip(ours, theirs, strict=True):
        assert t == t2 and np.array_equal(a, a2) and np.array_equal(b, b2)


@pytest.mark.parametrize("size", [21, 45])
def test_the_pair_choices_of_the_searchs_own_sizes_follow_the_numpy_rules(size: int) -> None:
    """Tables of the search's sizes (6 joints; the zoomed and whole grids' 21 and 45 states),
    where the choice's bounds by row and column skip most pairs of end durations: the same
    choices as every pair scored."""
    rng = np.random.default_rng(300 + size)
    for _ in range(12):
        first, middle, last = _tables(rng, (6, size), (6, size, size), (6, size))
        count = int(rng.integers(1, 6))
        _assert_the_numpy_choices(first, middle, last, count)


def test_pair_choices_need_every_joint_to_reach_a_state() -> None:
    first, last = np.array([[1.0, 2.0], [np.inf, np.inf]]), np.ones((2, 2))
    assert shortest_choices(first, np.ones((2, 2, 2)), last, 3) == []


def test_malformed_tables_are_refused_by_name() -> None:
    p, picks, durations = np.ones((4, 2)), np.empty((3, 2), dtype=np.int64), np.empty((3, 2))
    with pytest.raises(TypeError, match="p_out has the wrong shape"):
        via_choices(p, p[:3], 1.0, GAIN, picks, durations)
    with pytest.raises(TypeError, match="choices must be a C-contiguous, writable int64"):
        via_choices(p, p, 1.0, GAIN, durations, durations)
    with pytest.raises(TypeError, match="p_in must be a C-contiguous float64"):
        via_choices(np.asfortranarray(np.ones((4, 3)))[:, :2], p, 1.0, GAIN, picks, durations)
    with pytest.raises(ValueError, match="needs 1 to 64 choices"):
        via_choices(p, p, 1.0, GAIN, np.empty((65, 2), dtype=np.int64), np.empty((65, 2)))
    with pytest.raises(TypeError, match="takes p_in, p_out"):
        via_choices(p, p)  # type: ignore[call-arg]
    first, middle, last = np.ones((2, 3)), np.ones((2, 3, 4)), np.ones((2, 4))
    a, b, totals = np.empty((3, 2), dtype=np.int64), np.empty((3, 2), dtype=np.int64), np.empty(3)
    with pytest.raises(TypeError, match="last has the wrong shape"):
        pair_choices(first, middle, np.ones((2, 3)), a, b, totals)
    with pytest.raises(TypeError, match="middle has the wrong shape"):
        pair_choices(first, middle[:1], last, a, b, totals)
    with pytest.raises(TypeError, match="totals has the wrong shape"):
        pair_choices(first, middle, last, a, b, totals[:2])
    with pytest.raises(ValueError, match="needs 1 to 64 choices"):
        pair_choices(first, middle[:, :, :0], last[:, :0], a, b, totals)


def _step_case(rng: np.random.Generator, C: int, n: int) -> dict[str, np.ndarray]:
    """A via between two others, its neighbours' states and C − 1 candidate states, all inside
    the feasible set of random limits; the current state's durations in row 0."""
    limits = np.stack([rng.uniform(0.5, 3, n), rng.uniform(2, 15, n), rng.uniform(10, 100, n)])
    cap = np.minimum(limits[1], np.sqrt(2 * limits[2] * limits[0])) * 0.999

    def states(m: int) -> tuple[np.ndarray, np.ndarray]:
        a = rng.uniform(-1, 1, (m, n)) * cap
        return rng.uniform(-1, 1, (m, n)) * (limits[0] - a * a / (2 * limits[2])) * 0.999, a

    q = np.cumsum(rng.uniform(-1, 1, (3, n)), axis=0)
    (vp, vn), (ap, an) = states(2)
    V, A = states(C)
    ends = np.stack([vp, ap, vn, an])
    t_in, t_out = np.empty((C, n)), np.empty((C, n))
    for r in range(C):
        for j in range(n):
            lim = limits[:, j]
            t_in[r, j] = shortest_duration(q[0, j], vp[j], ap[j], q[1, j], V[r, j], A[r, j], *lim)
            t_out[r, j] = shortest_duration(q[1, j], V[r, j], A[r, j], q[2, j], vn[j], an[j],
                                            *lim)  # fmt: skip
    return {"q": q, "ends": ends, "V": V[1:].copy(), "A": A[1:].copy(), "limits": limits,
            "t_in": t_in, "t_out": t_out}  # fmt: skip


def _step_case_tables(case: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """The case's tables recomputed by the kernel from its candidates ``V``, ``A`` (row 0 as
    it is)."""
    q, e, lim = case["q"], case["ends"], case["limits"]
    t_in, t_out = case["t_in"].copy(), case["t_out"].copy()
    for r, (v, a) in enumerate(zip(case["V"], case["A"], strict=True), start=1):
        for j in range(q.shape[1]):
            t_in[r, j] = shortest_duration(q[0, j], e[0, j], e[1, j], q[1, j], v[j], a[j],
                                           *lim[:, j])  # fmt: skip
            t_out[r, j] = shortest_duration(q[1, j], v[j], a[j], q[2, j], e[2, j], e[3, j],
                                            *lim[:, j])  # fmt: skip
    return t_in, t_out


def _step_numpy(case: dict[str, np.ndarray], relevant: float, tries: int) -> list[np.ndarray]:
    """The via step's choices by the numpy rules: the joints near the slowest planned at first,
    the choice made again with a kept joint that does not fit planned too."""
    t_in, t_out = case["t_in"], case["t_out"]
    d_in, d_out = t_in[0], t_out[0]
    current = float(d_in.max() + d_out.max())
    planned = (d_in >= relevant * d_in.max()) | (d_out >= relevant * d_out.max())
    out = []
    while True:
        js = np.flatnonzero(planned)
        again = False
        for th, to, c in _via_numpy(t_in[:, js], t_out[:, js], current, tries):
            new = ~planned & ((d_in > th) | (d_out > to))
            if new.any():
                planned, again = planned | new, True
                break
            pick = np.zeros(len(d_in), dtype=np.int64)
            pick[js] = c
            out.append(pick)
        if not again:
            return out


def _step(case: dict[str, np.ndarray], relevant: float,
          tries: int) -> tuple[list[np.ndarray], int, np.ndarray, np.ndarray]:  # fmt: skip
    C, n = case["t_in"].shape
    t_in, t_out = np.full((C, n), -1.0), np.full((C, n), -1.0)
    t_in[0], t_out[0] = case["t_in"][0], case["t_out"][0]
    known, picks = np.zeros((2, n), dtype=np.uint8), np.empty((tries * (n + 1), n), np.int64)
    current = float(t_in[0].max() + t_out[0].max())
    count, rows = via_step(case["q"], case["ends"], case["V"], case["A"], case["limits"],
                           current, GAIN, relevant, tries, t_in, t_out, known, picks)  # fmt: skip
    assert count >= 0
    return list(picks[:count]), rows, known, np.stack([t_in, t_out])


@pytest.mark.parametrize("seed", range(6))
def test_the_via_step_plans_what_its_choice_needs_and_chooses_by_the_numpy_rules(
    seed: int,
) -> None:
    """The choices of the compiled step are those of the numpy rules over tables of every
    joint; each column it planned is the kernel's, the others untouched, and its rows are
    counted."""
    rng = np.random.default_rng(300 + seed)
    for _ in range(20):
        C, n = int(rng.integers(2, 12)), int(rng.integers(1, 7))
        case = _step_case(rng, C, n)
        relevant, tries = float(rng.choice([0.0, 0.8, 0.95, 1.0])), int(rng.integers(1, 4))
        picks, rows, known, tables = _step(case, relevant, tries)
        expected = _step_numpy(case, relevant, tries)
        assert len(picks) == len(expected)
        for ours, theirs in zip(picks, expected, strict=True):
            assert np.array_equal(ours, theirs)
        assert rows == (C - 1) * int(known.sum())
        for side, name in enumerate(("t_in", "t_out")):
            cols = known[side].astype(bool)
            assert np.array_equal(tables[side][1:, cols], case[name][1:, cols])
            assert (tables[side][1:, ~cols] == -1.0).all()
        if relevant == 0.0:
            assert known.all()  # every joint planned at once


def test_the_via_step_hands_back_the_rows_the_kernel_does_not_cover() -> None:
    """A candidate that must brake: the step stops with −1, its column marked known and NaN
    where the kernel has no answer; once the caller fills it, the step chooses."""
    rng = np.random.default_rng(9)
    case = _step_case(rng, 4, 2)
    lim = case["limits"]
    case["V"][1, 0], case["A"][1, 0] = 0.99 * lim[0, 0], 0.5 * lim[1, 0]
    C, n = case["t_in"].shape
    t_in, t_out = np.empty((C, n)), np.empty((C, n))
    t_in[0], t_out[0] = case["t_in"][0], case["t_out"][0]
    known, picks = np.zeros((2, n), dtype=np.uint8), np.empty((9, n), dtype=np.int64)
    args = (case["q"], case["ends"], case["V"], case["A"], lim, 1e9, GAIN, 0.0, 3)
    count, _ = via_step(*args, t_in, t_out, known, picks)
    assert count == -1 and known.all()
    assert np.isnan(t_in[2, 0]) and np.isnan(t_out[2, 0])
    t_in[2, 0], t_out[2, 0] = 5.0, 5.0  # what ruckig would say, say
    count, rows = via_step(*args, t_in, t_out, known, picks)
    assert count >= 1 and rows == 0  # nothing planned again


def test_a_malformed_via_step_is_refused_by_name() -> None:
    rng = np.random.default_rng(2)
    case = _step_case(rng, 3, 2)
    t = np.empty((3, 2))
    known, picks = np.zeros((2, 2), dtype=np.uint8), np.empty((9, 2), dtype=np.int64)
    args = [case["q"], case["ends"], case["V"], case["A"], case["limits"], 1.0, GAIN, 0.8, 3,
            t, t.copy(), known, picks]  # fmt: skip
    for index, bad, error, message in (
        (0, case["q"][:2], TypeError, "q has the wrong shape"),
        (3, case["A"][:1], TypeError, "A has the wrong shape"),
        (9, t[:2], TypeError, "t_in has the wrong shape"),
        (11, known.astype(bool), TypeError, "known must be a C-contiguous, writable uint8"),
        (12, picks[:, :1], TypeError, "picks"),
        (8, 0, ValueError, "needs 1 to 64 tries"),
        (5, "x", TypeError, "via_step: current must be a real number, not str"),
    ):
        changed = list(args)
        changed[index] = bad
        with pytest.raises(error, match=message):
            via_step(*changed)
    with pytest.raises(TypeError, match="takes 13 arguments"):
        via_step(*args[:5])


@pytest.mark.parametrize("relevant", [0.0, 0.8, 1.0])
def test_first_bounds_are_the_relevant_joints_longest_durations(relevant: float) -> None:
    """Per candidate, the sum of the two segments' longest own durations (the kernel's) over
    the joints near the slowest of the current state's; a candidate the kernel cannot judge
    (its state must brake) gets −inf, to be planned whole."""
    rng = np.random.default_rng(11)
    for _ in range(20):
        C, n = int(rng.integers(2, 8)), int(rng.integers(1, 7))
        case = _step_case(rng, C, n)
        lim = case["limits"]
        if rng.random() < 0.3:
            case["V"][0, 0], case["A"][0, 0] = 0.99 * lim[0, 0], 0.5 * lim[1, 0]
        d_in, d_out = case["t_in"][0].copy(), case["t_out"][0].copy()
        bounds = np.empty(C - 1)
        rows = first_bounds(case["q"], case["ends"], case["V"], case["A"], lim, d_in, d_out,
                            relevant, bounds)  # fmt: skip
        js = np.flatnonzero((d_in >= relevant * d_in.max()) | (d_out >= relevant * d_out.max()))
        assert rows == (C - 1) * 2 * len(js)
        t_in, t_out = _step_case_tables(case)
        expected = t_in[1:, js].max(axis=1) + t_out[1:, js].max(axis=1)
        expected[np.isnan(expected)] = -np.inf
        np.testing.assert_array_equal(bounds, expected)


SAFETY = 1.0 - 1e-9


Move = tuple[int, int, float, float]
"""A joint's move: the joint, the move (0 to 3) and the box coordinates it leads to."""


def _moves_python(case: dict[str, np.ndarray], x: np.ndarray, d_in: np.ndarray,
                  d_out: np.ndarray, total: float, h: float) -> list[Move]:  # fmt: skip
    """Every move that may gain, in order, by the rules in plain Python floats: each joint's
    velocity by ±h v_max, then its acceleration by ±h a_max; one may gain unless its joint's
    own durations (the kernel's), with the other joints' known, leave no gain."""
    vmax, amax, jmax, cap_a = (row.tolist() for row in case["limits4"])
    q, e, n = case["q"], case["ends"], len(d_in)
    out = []
    for j in range(n):
        rest_in = max(d_in.tolist()[:j] + d_in.tolist()[j + 1 :], default=0.0)
        rest_out = max(d_out.tolist()[:j] + d_out.tolist()[j + 1 :], default=0.0)
        if not rest_in + rest_out < total - GAIN:
            continue
        r0, u0 = float(x[0, j]), float(x[1, j])
        a0 = u0 * cap_a[j]
        v0 = r0 * (vmax[j] - a0 * a0 / (2.0 * jmax[j])) * SAFETY
        for move, (part, sign) in enumerate(((0, 1.0), (0, -1.0), (1, 1.0), (1, -1.0))):
            v, a = v0, a0
            if part == 0:
                v += sign * h * vmax[j]
            else:
                a = min(max(a + sign * h * amax[j], -cap_a[j]), cap_a[j])
            cap = (vmax[j] - a * a / (2.0 * jmax[j])) * SAFETY
            r, u = min(max(v / cap, -1.0), 1.0), a / cap_a[j]
            if r == r0 and u == u0:
                continue
            a2 = u * cap_a[j]
            v2 = r * (vmax[j] - a2 * a2 / (2.0 * jmax[j])) * SAFETY
            lim = (vmax[j], amax[j], jmax[j])
            d = shortest_duration(q[0, j], e[0, j], e[1, j], q[1, j], v2, a2, *lim)
            first = max([*d_in.tolist()[:j], d, *d_in.tolist()[j + 1 :]])
            if not first + rest_out < total - GAIN:
                continue
            d2 = shortest_duration(q[1, j], v2, a2, q[2, j], e[2, j], e[3, j], *lim)
            if first + max(rest_out, d2) < total - GAIN:
                out.append((j, move, r, u))
    return out


def _walk(case: dict[str, np.ndarray], x: np.ndarray, d_in: np.ndarray, d_out: np.ndarray,
          total: float, h: float) -> list[Move]:  # fmt: skip
    """Every move single_move gives, asked again from the one after each."""
    out, joint, move = [], 0, 0
    while True:
        j, mv, r, u, _ = single_move(case["q"], case["ends"], x, case["limits4"], d_in, d_out,
                                     total, GAIN, SAFETY, h, joint, move)  # fmt: skip
        if j < 0:
            return out
        out.append((j, mv, r, u))
        joint, move = j, mv + 1


@pytest.mark.parametrize("seed", range(6))
def test_single_moves_are_the_python_rules_to_the_bit(seed: int) -> None:
    rng = np.random.default_rng(400 + seed)
    for _ in range(30):
        n = int(rng.integers(1, 7))
        case = _step_case(rng, 2, n)
        lim = case["limits"]
        cap_a = np.minimum(lim[1], np.sqrt(2 * lim[2]) * np.sqrt(lim[0])) * SAFETY
        case["limits4"] = np.vstack([lim, cap_a])
        x = rng.uniform(-1, 1, (2, n))
        x[:, rng.random(n) < 0.2] = 1.0  # at the box's edge: some moves change nothing
        d_in, d_out = case["t_in"][0].copy(), case["t_out"][0].copy()
        total = float(d_in.max() + d_out.max()) * float(rng.choice([0.9, 1.0, 1.2, 3.0]))
        h = float(rng.choice([0.25, 0.06, 1e-3]))
        assert _walk(case, x, d_in, d_out, total, h) == _moves_python(case, x, d_in, d_out,
                                                                      total, h)  # fmt: skip


def test_a_single_move_the_kernel_cannot_judge_is_given_as_one_that_may() -> None:
    """A joint whose moved state the kernel does not cover (its neighbour must brake): the move
    is given, to be planned whole (ruckig's durations judge it)."""
    rng = np.random.default_rng(5)
    case = _step_case(rng, 2, 1)
    lim = case["limits"]
    case["limits4"] = np.vstack([lim, np.minimum(lim[1], np.sqrt(2 * lim[2] * lim[0]))])
    case["ends"][:2, 0] = 0.99 * lim[0, 0], 0.5 * lim[1, 0]  # the previous via's: must brake
    x, d = np.zeros((2, 1)), np.array([10.0])
    j, move, _, _, rows = single_move(case["q"], case["ends"], x, case["limits4"], d, d, 0.1,
                                      GAIN, SAFETY, 0.25, 0, 0)  # fmt: skip
    assert (j, move, rows) == (0, 0, 1)  # though nothing may gain below 0.1 s


def test_a_malformed_single_move_is_refused_by_name() -> None:
    rng = np.random.default_rng(6)
    case = _step_case(rng, 2, 3)
    limits4 = np.vstack([case["limits"], case["limits"][1]])
    d = np.ones(3)
    args = [case["q"], case["ends"], np.zeros((2, 3)), limits4, d, d, 5.0, GAIN, SAFETY, 0.1, 0, 0]
    for index, bad, error, message in (
        (0, case["q"][:2], TypeError, "q has the wrong shape"),
        (3, limits4[:3], TypeError, "limits has the wrong shape"),
        (5, d[:2], TypeError, "d_out has the wrong shape"),
        (11, 5, ValueError, "expected a joint of 0 or more and a move from 0 to 4"),
        (10, -1, ValueError, "starts at joint -1"),
        (9, "x", TypeError, "single_move: h must be a real number, not str"),
    ):
        changed = list(args)
        changed[index] = bad
        with pytest.raises(error, match=message):
            single_move(*changed)
    with pytest.raises(TypeError, match="takes 12 arguments"):
        single_move(*args[:4])


# ---------------------------------------------------------------- the whole chain, by numpy
CHAIN_DESCENT, CHAIN_JOINT = DESCENT_PASSES, JOINT_PASSES


def _reach_next(reach: np.ndarray, tab: FloatArray, budget: float) -> np.ndarray:
    """The candidates of the next via a joint reaches from ``reach`` within ``budget``."""
    return np.asarray(((tab <= budget) & reach[:, None, :]).any(axis=0))


def _back(tab: list[FloatArray], T: FloatArray) -> list[np.ndarray]:
    """Per via ``m`` and joint, the candidates from which the end is reachable within ``T[m:]``."""
    back = [np.ones((tab[-1].shape[1], tab[-1].shape[2]), dtype=bool)]
    for i in range(len(tab) - 1, -1, -1):
        back.append(((tab[i] <= T[i]) & back[-1][None, :, :]).any(axis=1))
    return back[::-1]


def _descent_numpy(tab: list[FloatArray], T: FloatArray) -> FloatArray:
    """Segment budgets ``T`` (met by the current chains) lowered one at a time, or two
    neighbouring ones traded, while every joint keeps a chain of candidates within them."""
    T = T.copy()
    segments = len(tab)
    for _ in range(CHAIN_DESCENT):
        improved = False
        back = _back(tab, T)  # valid for the segments after the one being changed
        reach = np.ones((tab[0].shape[0], tab[0].shape[2]), dtype=bool)
        for i in range(segments):
            cell = reach[:, None, :] & back[i + 1][None]
            least = np.where(cell, tab[i], np.inf).min(axis=(0, 1)).max()
            if least < T[i] - CHAIN_GAIN:
                T[i], improved = least, True
            if i + 1 < segments:
                into = np.where(reach[:, None, :], tab[i], np.inf).min(axis=0)  # (B, n)
                onward = np.where(back[i + 2][None], tab[i + 1], np.inf).min(axis=1)  # (B, n)
                thetas = np.unique(into[np.isfinite(into)])
                thetas = thetas[thetas <= T[i] + CHAIN_GAIN]
                if len(thetas):
                    need = np.where(into[None] <= thetas[:, None, None], onward[None], np.inf)
                    second = need.min(axis=1).max(axis=1)
                    b = int(np.argmin(thetas + second))
                    if thetas[b] + second[b] < T[i] + T[i + 1] - CHAIN_GAIN:
                        T[i], T[i + 1], improved = thetas[b], second[b], True
            reach = _reach_next(reach, tab[i], T[i])
        if not improved:
            break
    return T


def _within_numpy(tab: list[FloatArray], T: FloatArray) -> np.ndarray:
    """Per joint a chain of candidates within the budgets ``T``, using them most tightly."""
    segments, n = len(tab), tab[0].shape[2]
    reach = [np.ones((tab[0].shape[0], n), dtype=bool)]
    for i in range(segments):
        reach.append(_reach_next(reach[-1], tab[i], T[i]))
    chosen = np.zeros((segments + 1, n), dtype=int)
    for j in range(n):
        b = 0
        for i in range(segments - 1, -1, -1):
            fits = np.flatnonzero(reach[i][:, j] & (tab[i][:, b, j] <= T[i]))
            b = int(fits[np.argmax(tab[i][fits, b, j])])
            chosen[i, j] = b
    return chosen


def _joints_numpy(tab: list[FloatArray], chosen: np.ndarray) -> bool:
    """One joint at a time, its best chain given the others (dynamic programming); ``chosen``
    is updated in place. True if the total got shorter."""
    segments, n = len(tab), tab[0].shape[2]
    J = np.arange(n)

    def durations() -> FloatArray:  # (segments, n)
        return np.array([tab[i][chosen[i], chosen[i + 1], J] for i in range(segments)])

    current = durations().max(axis=1).sum()
    start = current
    for _ in range(CHAIN_JOINT):
        changed = False
        for j in range(n):
            d = durations()
            others = np.delete(d, j, axis=1).max(axis=1) if n > 1 else np.zeros(segments)
            cost_to = np.zeros(1)
            back = []
            for i in range(segments):
                own = tab[i][:, :, j]
                cost = np.maximum(others[i], own)
                if np.isfinite(others[i]):  # tight where it does not set the duration
                    cost = cost + CHAIN_TIE * np.maximum(others[i] - own, 0.0)
                total = cost_to[:, None] + cost
                back.append(total.argmin(axis=0))
                cost_to = total.min(axis=0)
            path = [0]
            for i in range(segments - 1, -1, -1):
                path.append(int(back[i][path[-1]]))
            before = chosen[:, j].copy()
            chosen[:, j] = path[::-1]
            value = durations().max(axis=1).sum()
            if value < current - CHAIN_GAIN:
                current, changed = value, True
            else:
                chosen[:, j] = before
        if not changed:
            break
    return bool(current < start - CHAIN_GAIN)


def _chain_numpy(tab: list[np.ndarray]) -> tuple[int, np.ndarray]:
    """A chain round's choice by the numpy rules: the flags and the chains."""
    chosen = np.zeros((len(tab) + 1, tab[0].shape[2]), dtype=np.int64)
    T0 = np.array([t[0, 0].max() for t in tab])
    budgets = _descent_numpy(tab, T0)
    lowered = budgets.sum() < T0.sum() - CHAIN_GAIN
    if lowered:
        chosen = _within_numpy(tab, budgets).astype(np.int64)
    improved = _joints_numpy(tab, chosen)
    return int(lowered) | 2 * int(improved), chosen


def _chain_tables(rng: np.random.Generator, k: int, n: int) -> list[np.ndarray]:
    sizes = [1] + [int(rng.integers(1, 7)) for _ in range(k - 2)] + [1]
    decimals = int(rng.integers(1, 4))
    tab = [np.round(rng.uniform(0.2, 2, (sizes[i], sizes[i + 1], n)), decimals)
           for i in range(k - 1)]  # fmt: skip
    if rng.random() < 0.2:
        for t in tab:
            t[rng.random(t.shape) < 0.1] = np.inf
    return tab


@pytest.mark.parametrize("seed", range(8))
def test_the_chain_choices_follow_the_numpy_rules_to_the_bit(seed: int) -> None:
    """Also over more than 8 and 128 segments (numpy sums those in partial sums)."""
    rng = np.random.default_rng(500 + seed)
    for k in [*rng.integers(2, 9, 40).tolist(), 12, 30, 140]:
        tab = _chain_tables(rng, k, int(rng.integers(1, 7)))
        flags, expected = _chain_numpy(tab)
        chosen = np.zeros_like(expected)
        assert chain_choices(tuple(tab), CHAIN_GAIN, CHAIN_TIE, CHAIN_DESCENT, CHAIN_JOINT,
                             chosen) == flags  # fmt: skip
        if flags:
            assert np.array_equal(chosen, expected)


def test_the_chosen_chains_are_no_longer_than_the_current_ones() -> None:
    """Whatever it reports, the chains it leaves are valid candidates and no longer in total
    than every via's first (the current state), shorter when it reports a gain."""
    rng = np.random.default_rng(7)
    for _ in range(100):
        k, n = int(rng.integers(3, 8)), int(rng.integers(1, 5))
        tab = _chain_tables(rng, k, n)
        chosen = np.zeros((k, n), dtype=np.int64)
        flags = chain_choices(tuple(tab), CHAIN_GAIN, CHAIN_TIE, CHAIN_DESCENT, CHAIN_JOINT,
                              chosen)  # fmt: skip
        J = np.arange(n)
        total = sum(t[chosen[i], chosen[i + 1], J].max() for i, t in enumerate(tab))
        start = sum(t[0, 0].max() for t in tab)
        assert all(chosen[i].min() >= 0 and chosen[i].max() < len(t) for i, t in enumerate(tab))
        assert total <= start
        if flags & 2:
            assert total < start


def test_a_malformed_chain_is_refused_by_name() -> None:
    tab = (np.ones((1, 2, 3)), np.ones((2, 1, 3)))
    chosen = np.zeros((3, 3), dtype=np.int64)
    for tables, out, error, message in (
        ((np.ones((1, 2, 3)), np.ones((3, 1, 3))), chosen, TypeError, "wrong shape"),
        ((np.ones((1, 2, 3)), np.ones((2, 1, 2))), chosen, TypeError, "wrong shape"),
        (tab, chosen[:2], TypeError, "chosen has the wrong shape"),
        (tab, np.full((3, 3), 2, dtype=np.int64), ValueError, r"chosen\[0, 0\] is 2"),
        ((), chosen, TypeError, "tables must be a tuple of at least one array"),
        ([*tab], chosen, TypeError, "tables must be a tuple"),
        ((np.ones((1, 0, 3)), np.ones((0, 1, 3))), chosen, ValueError, "no candidate"),
    ):
        with pytest.raises(error, match=message):
            chain_choices(tables, CHAIN_GAIN, CHAIN_TIE, 1, 1, out)
    with pytest.raises(ValueError, match="descent_passes must be 0 or more"):
        chain_choices(tab, CHAIN_GAIN, CHAIN_TIE, -1, 1, chosen)
    with pytest.raises(TypeError, match="takes tables"):
        chain_choices(tab, CHAIN_GAIN)  # type: ignore[call-arg]
