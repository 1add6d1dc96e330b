"""The fastest plan's pair steps (``dhkin.traj._fastest_pairs``): the choice over two vias'
grids is the exact optimum (against enumerating every choice), a step never lengthens the plan
and keeps every via state feasible, and the search with them is never longer than without."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

import dhkin
import dhkin.traj._fastest_search as search_module
from dhkin.traj import check, fastest_plan
from dhkin.traj._fastest_engine import SegmentEngine
from dhkin.traj._fastest_pairs import (
    WHOLE_GRID,
    box_grid,
    pair_step,
    shortest_choices,
)
from dhkin.traj._fastest_vias import Vias


def _brute(first: np.ndarray, middle: np.ndarray, last: np.ndarray) -> float:
    """The shortest sum over every choice of one row and one column per joint, enumerated."""
    n, c1, c2 = middle.shape
    cells = list(itertools.product(range(c1), range(c2)))
    best = np.inf
    for choice in itertools.product(cells, repeat=n):
        a = [c[0] for c in choice]
        b = [c[1] for c in choice]
        total = (max(first[j, a[j]] for j in range(n)) + max(middle[j, a[j], b[j]]
                 for j in range(n)) + max(last[j, b[j]] for j in range(n)))  # fmt: skip
        best = min(best, total)
    return best


@pytest.mark.parametrize("seed", range(12))
def test_the_choice_over_two_grids_is_the_enumerated_optimum(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n, c1, c2 = 3, 3, 2  # 6^3 = 216 choices enumerated
    first = rng.uniform(0.5, 2.0, (n, c1))
    middle = rng.uniform(0.5, 2.0, (n, c1, c2))
    last = rng.uniform(0.5, 2.0, (n, c2))
    if seed % 3 == 0:  # some states a joint cannot reach from its neighbour
        middle[rng.integers(n), rng.integers(c1), rng.integers(c2)] = np.inf
        first[rng.integers(n), rng.integers(c1)] = np.inf
    found = shortest_choices(first, middle, last, 5)
    total, a0, b0 = found[0]
    assert total == pytest.approx(_brute(first, middle, last), rel=1e-15)
    # each choice it returns gives at most its sum, the first exactly; the others are no
    # shorter, in order, and no choice is listed twice
    j = np.arange(n)
    for listed, a, b in found:
        actual = first[j, a].max() + middle[j, a, b].max() + last[j, b].max()
        assert actual <= listed * (1 + 1e-15)
    exact = first[j, a0].max() + middle[j, a0, b0].max() + last[j, b0].max()
    assert exact == pytest.approx(total, rel=1e-15)
    assert [t for t, _, _ in found] == sorted(t for t, _, _ in found)
    keys = {(tuple(a), tuple(b)) for _, a, b in found}
    assert len(keys) == len(found) > 1


def _vias(w: np.ndarray, limits: dhkin.JointLimits) -> Vias:
    zero = np.zeros_like(w)
    engine = SegmentEngine(limits)
    assert limits.velocity is not None and limits.acceleration is not None
    assert limits.jerk is not None
    return Vias(engine, w, limits.velocity, limits.acceleration, limits.jerk, zero, zero)


def test_a_pair_step_shortens_the_plan_and_keeps_the_states_feasible(m710: dhkin.Robot) -> None:
    """From rest at every via, one step over the whole box shortens the three segments; the
    durations it keeps are ruckig's for the states it keeps, which lie in the feasible set
    ``|a| ≤ a_max``, ``|v| + a²/(2 j) ≤ v_max``."""
    limits = m710.limits()
    rng = np.random.default_rng(7)
    lo, hi = m710.lower, m710.upper
    w = rng.uniform(0.6 * lo + 0.4 * hi, 0.4 * lo + 0.6 * hi, size=(5, m710.n))
    vias = _vias(w, limits)
    before = vias.T.copy()
    grid = box_grid(WHOLE_GRID, m710.n)
    moved = pair_step(vias, 1, grid, grid)
    assert moved and vias.T[:3].sum() < before[:3].sum() and vias.T[3] == before[3]
    V, A = vias.physical(vias.X)
    assert limits.acceleration is not None and limits.velocity is not None
    assert limits.jerk is not None
    assert np.all(np.abs(A) <= limits.acceleration)
    assert np.all(np.abs(V) + A**2 / (2 * limits.jerk) <= limits.velocity)
    engine = SegmentEngine(limits)
    for i in range(4):
        planned = engine.plan(w[i], V[i], A[i], w[i + 1], V[i + 1], A[i + 1])
        assert planned == vias.T[i]


def test_the_plan_is_the_shortest_of_the_search_s_plans_and_the_pair_steps_give_one(
    m710: dhkin.Robot, monkeypatch: pytest.MonkeyPatch
) -> None:
    """At four waypoints the search hands over two plans (the one-via search's and the pair
    steps'); the plan is no longer than either once checked, and passes the exact check; on
    some set the pair steps' plan is the shorter by more than 0.1 %. From five waypoints on the
    pair steps are the whole search, at every size: one plan, theirs."""
    import dhkin.traj.fastest as fastest_module

    limits = m710.limits()
    rng = np.random.default_rng(11)
    lo, hi = m710.lower, m710.upper
    sets = [rng.uniform(0.6 * lo + 0.4 * hi, 0.4 * lo + 0.6 * hi, size=(k, m710.n))
            for k in (4, 4, 4, 5, 7, 14)]  # fmt: skip
    found: list[search_module.SearchResult] = []
    paired: list[Vias] = []
    real_search, real_levels = fastest_module.search, search_module.pair_levels

    def kept(*args, **kwargs):  # type: ignore[no-untyped-def]
        found.append(real_search(*args, **kwargs))
        return found[-1]

    def spied(vias: Vias, budget: int, **kwargs) -> int:  # type: ignore[no-untyped-def]
        paired.append(vias)
        return real_levels(vias, budget, **kwargs)

    monkeypatch.setattr(fastest_module, "search", kept)
    monkeypatch.setattr(search_module, "pair_levels", spied)
    gained = False
    for w in sets:
        plan = fastest_plan(w, limits, restarts=0)  # the search's plans alone
        assert check(plan.trajectory, limits).ok
        result, pairs = found[-1], paired[-1]
        V_pairs = pairs.physical(pairs.X)[0]
        if len(w) >= search_module.PAIRS_ALONE:
            assert result.others == ()
            assert np.array_equal(result.velocity, V_pairs)
            continue
        assert len(result.others) == 1  # the one-via search's and the pair steps'
        plans = ((result.velocity, result.acceleration), *result.others)
        durations = [fastest_module._repaired(SegmentEngine(limits), w, V.copy(), A.copy(),
                                              limits)[0].duration for V, A in plans]  # fmt: skip
        assert plan.duration <= min(durations) + 1e-12
        which = [np.array_equal(V, V_pairs) for V, _ in plans]
        assert sum(which) == 1  # one of the two is the pair steps' plan
        pair_duration, one_via = durations[which.index(True)], durations[which.index(False)]
        gained |= pair_duration < one_via * (1 - 1e-3)
    assert gained


def test_the_pair_steps_go_on_in_rounds_while_a_round_gains(
    m710: dhkin.Robot, monkeypatch: pytest.MonkeyPatch
) -> None:
    """From five waypoints the pair steps' zoomed levels run again after each polish, until a
    round gains less than ``ROUND_GAIN`` of the plan's duration (or after ``PAIR_ROUNDS``): each
    round but the last shortens the plan by more, the last by less, only the first searches the
    whole box, and the later ones only the finer zoomed levels."""
    limits = m710.limits()
    rng = np.random.default_rng(20240)
    lo, hi = m710.lower, m710.upper
    real_levels = search_module.pair_levels
    rounds: list[tuple[bool, float]] = []  # (whole box, the plan's duration before)
    zooms: list[tuple[float, ...]] = []

    def spied(vias: Vias, budget: int, whole: bool = True, **kwargs) -> int:  # type: ignore[no-untyped-def]
        rounds.append((whole, float(vias.T.sum())))
        zooms.append(kwargs["zooms"])
        return real_levels(vias, budget, whole=whole, **kwargs)

    monkeypatch.setattr(search_module, "pair_levels", spied)
    several = False
    for _ in range(3):
        rounds.clear()
        zooms.clear()
        w = rng.uniform(0.6 * lo + 0.4 * hi - 0.5, 0.4 * lo + 0.6 * hi + 0.5, size=(6, m710.n))
        plan = fastest_plan(np.clip(w, lo, hi), limits)
        assert [whole for whole, _ in rounds] == [True] + [False] * (len(rounds) - 1)
        later = [search_module.ROUND_ZOOMS] * (len(rounds) - 1)
        assert zooms == [search_module.ZOOMS, *later]  # the later rounds: the finer levels
        assert len(search_module.ROUND_ZOOMS) < len(search_module.ZOOMS)
        assert len(rounds) <= search_module.PAIR_ROUNDS + 1
        before = [t for _, t in rounds] + [float(plan.segment_durations.sum())]
        gains = -np.diff(before)
        enough = search_module.ROUND_GAIN * np.array(before[:-1])
        assert np.all(gains[:-1] >= enough[:-1])  # every round that led to another gained so much
        if len(rounds) <= search_module.PAIR_ROUNDS:  # the last less (the check may shorten it)
            assert gains[-1] < enough[-1] + 1e-9
        several |= len(rounds) >= 3
    assert several


def test_the_plan_keeps_the_shorter_of_the_search_s_plans_once_checked(
    m710: dhkin.Robot, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The search returns its other plan beside the shorter one (the exact check may shorten a
    plan's vias): ``fastest_plan`` checks both and keeps the shorter. Here the search's answer
    is swapped for rest at every via, its plan put aside as the other one, and the plan is
    still the searched one."""
    import dhkin.traj.fastest as fastest_module

    limits = m710.limits()
    rng = np.random.default_rng(3)
    lo, hi = m710.lower, m710.upper
    w = rng.uniform(0.6 * lo + 0.4 * hi, 0.4 * lo + 0.6 * hi, size=(5, m710.n))
    plan = fastest_plan(w, limits)
    real = fastest_module.search

    def swapped(*args, **kwargs):  # type: ignore[no-untyped-def]
        found = real(*args, **kwargs)
        zero = np.zeros_like(found.velocity)
        return search_module.SearchResult(zero, zero, found.start_duration, found.sweeps,
                                          ((found.velocity, found.acceleration),))  # fmt: skip

    monkeypatch.setattr(fastest_module, "search", swapped)
    again = fastest_plan(w, limits)
    assert again.duration < 0.9 * again.stop_duration
    assert again.duration == plan.duration and check(again.trajectory, limits).ok


def test_beyond_twelve_waypoints_the_pair_steps_beat_stepping_one_via_at_a_time(
    m710: dhkin.Robot, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The pair steps are the search at every size from five waypoints: on random sets of 16
    waypoints their plan is never longer than the one-via search's (steps 1 to 5 of
    ``dhkin.traj._fastest_search`` with the settings they have at 5 to 12 waypoints; beyond 12
    they ran before with cheaper ones), and on one of
    two it is more than 0.2 % shorter (measured: 0.1 to 0.7 % on six sets of 16 and 20; against
    that search's old cheaper settings 0.7 to 0.8 % at the median on sets of 13 to 50, up to
    1.5 %). Both plans pass the exact check."""
    limits = m710.limits()
    rng = np.random.default_rng(20)
    lo, hi = m710.lower, m710.upper
    sets = [np.clip(rng.uniform(0.6 * lo + 0.4 * hi - 0.5, 0.4 * lo + 0.6 * hi + 0.5,
                                size=(16, m710.n)), lo, hi) for _ in range(2)]  # fmt: skip
    paired = [fastest_plan(w, limits) for w in sets]
    # the one-via search alone: never the pair steps alone, and beside it they do nothing
    monkeypatch.setattr(search_module, "PAIRS_ALONE", 10**6)
    monkeypatch.setattr(search_module, "_pair_search", lambda vias, *args: 0)
    one_via = [fastest_plan(w, limits) for w in sets]
    for a, b in zip(paired, one_via, strict=True):
        assert check(a.trajectory, limits).ok and check(b.trajectory, limits).ok
        assert a.duration <= b.duration
    assert any(a.duration < b.duration * (1 - 2e-3) for a, b in zip(paired, one_via, strict=True))


def test_from_five_waypoints_a_restart_is_the_pair_steps_search(
    m710: dhkin.Robot, monkeypatch: pytest.MonkeyPatch
) -> None:
    """From five waypoints ``restarts`` search again by the pair steps with their rounds, as the
    search itself does there (one call of step 6 per restart beside the search's own); at four
    by steps 2 to 5 (only the search's own call). On this set of 6 waypoints two restarts
    shorten the plan by more than 0.3 % (measured 0.39 %), where two restarts by steps 2 to 5
    gained nothing (on 60 random sets each of 6 and 10 waypoints four pair-step restarts left
    none above 0.2 % of the best known, four by steps 2 to 5 left 3 and 6); the plan passes the
    exact check and is the same again."""
    limits = m710.limits()
    lo, hi = m710.lower, m710.upper
    rng = np.random.default_rng(34)
    w = np.clip(rng.uniform(0.6 * lo + 0.4 * hi - 0.5, 0.4 * lo + 0.6 * hi + 0.5,
                            size=(6, m710.n)), lo, hi)  # fmt: skip
    alone = fastest_plan(w, limits)
    calls: list[int] = []
    real = search_module._pair_search

    def spied(vias: Vias, tol: float, max_sweeps: int, rounds: int) -> int:
        calls.append(rounds)
        return real(vias, tol, max_sweeps, rounds)

    monkeypatch.setattr(search_module, "_pair_search", spied)
    plan = fastest_plan(w, limits, restarts=2)
    assert calls == [search_module.PAIR_ROUNDS] * 3
    assert plan.duration < alone.duration * (1 - 3e-3)
    assert check(plan.trajectory, limits).ok
    again = fastest_plan(w, limits, restarts=2)
    np.testing.assert_array_equal(again.trajectory.coefficients, plan.trajectory.coefficients)
    calls.clear()
    fastest_plan(w[:4], limits, restarts=2)
    assert calls == [0]  # the search's pair steps beside steps 2 to 5; the restarts by those


def test_a_restart_reuses_the_searchs_whole_box_tables_and_ends_where_it_would_alone(
    m710: dhkin.Robot,
) -> None:
    """A restart given the search's pair-step tables over the whole box ends in the same via
    states, to the bit, as one that plans every table itself, with fewer joint plans: the rows
    it takes from them are the ones it would have planned (each keyed by what it depends on)."""
    from dhkin.traj.fastest import DEFAULT_TOL

    limits = m710.limits()
    assert limits.velocity is not None and limits.acceleration is not None
    assert limits.jerk is not None
    vmax, amax, jmax = limits.velocity, limits.acceleration, limits.jerk
    rng = np.random.default_rng(34)
    lo, hi = m710.lower, m710.upper
    w = np.clip(rng.uniform(0.6 * lo + 0.4 * hi - 0.5, 0.4 * lo + 0.6 * hi + 0.5,
                            size=(6, m710.n)), lo, hi)  # fmt: skip
    engine = SegmentEngine(limits)
    zero = np.zeros(m710.n)
    rest = np.array([engine.plan(w[i], zero, zero, w[i + 1], zero, zero) for i in range(5)])
    found = search_module.search(engine, w, vmax, amax, jmax, DEFAULT_TOL, 200, rest)
    assert found.tables  # the search's whole-box level planned its tables
    ends, counts = [], []
    for tables in (None, found.tables):
        before = engine.joint_count
        ends.append(search_module.restart(engine, w, vmax, amax, jmax, DEFAULT_TOL, 200,
                                          found.velocity, found.acceleration,
                                          np.random.default_rng(0), tables))  # fmt: skip
        counts.append(engine.joint_count - before)
    for alone, reused in zip(*ends, strict=True):
        np.testing.assert_array_equal(reused, alone)
    assert counts[1] < counts[0]


def test_the_rounds_stop_once_one_gains_less_than_round_gain(
    m710: dhkin.Robot, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The rounds' stopping rule itself: with ``ROUND_GAIN`` raised to 1e-3, the rounds on a set
    of 6 waypoints stop after the first round that gains less than 1e-3 of the plan's duration,
    sooner than with no relative threshold (where they go on while any round gains), and every
    round before it gained at least that much."""
    limits = m710.limits()
    rng = np.random.default_rng(20240)
    lo, hi = m710.lower, m710.upper
    w = np.clip(rng.uniform(0.6 * lo + 0.4 * hi - 0.5, 0.4 * lo + 0.6 * hi + 0.5,
                            size=(6, m710.n)), lo, hi)  # fmt: skip
    real_levels = search_module.pair_levels
    before: list[float] = []

    def spied(vias: Vias, budget: int, **kwargs) -> int:  # type: ignore[no-untyped-def]
        before.append(float(vias.T.sum()))
        return real_levels(vias, budget, **kwargs)

    monkeypatch.setattr(search_module, "pair_levels", spied)
    counts = []
    for threshold in (0.0, 1e-3):
        monkeypatch.setattr(search_module, "ROUND_GAIN", threshold)
        before.clear()
        plan = fastest_plan(w, limits)
        assert check(plan.trajectory, limits).ok
        durations = [*before, float(plan.segment_durations.sum())]
        gains = -np.diff(durations)
        counts.append(len(before))
        if threshold > 0:
            assert np.all(gains[:-1] >= threshold * np.array(durations[:-2]))
            assert gains[-1] < threshold * durations[-2] + 1e-9
    assert counts[1] < counts[0]
