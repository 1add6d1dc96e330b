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
from dhkin.traj._fastest_pairs import WHOLE_GRID, box_grid, pair_step, shortest_choices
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
    total, a, b = found[0]
    assert total == pytest.approx(_brute(first, middle, last), rel=1e-15)
    # the choice it returns gives that sum, and the others are no shorter, in order
    j = np.arange(n)
    assert first[j, a].max() + middle[j, a, b].max() + last[j, b].max() <= total * (1 + 1e-15)
    assert [t for t, _, _ in found] == sorted(t for t, _, _ in found)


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
    moved, _ = pair_step(vias, 1, grid, grid)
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


def test_the_search_with_pair_steps_is_never_longer_than_without(
    m710: dhkin.Robot, monkeypatch: pytest.MonkeyPatch
) -> None:
    """On random sets of 4 to 7 waypoints the plan is no longer than the plan the search gives
    without its pair steps, and it passes the exact check."""
    limits = m710.limits()
    rng = np.random.default_rng(11)
    lo, hi = m710.lower, m710.upper
    sets = [rng.uniform(0.6 * lo + 0.4 * hi, 0.4 * lo + 0.6 * hi, size=(k, m710.n))
            for k in (4, 5, 7)]  # fmt: skip
    with_pairs = [fastest_plan(w, limits) for w in sets]
    monkeypatch.setattr(search_module, "pair_levels", lambda vias, budget: 0)
    without = [fastest_plan(w, limits) for w in sets]
    for a, b in zip(with_pairs, without, strict=True):
        assert a.duration <= b.duration
        assert check(a.trajectory, limits).ok
    assert any(a.duration < b.duration * (1 - 1e-3) for a, b in zip(with_pairs, without))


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
    monkeypatch.setattr(fastest_module, "PATTERN_MAX_WAYPOINTS", 0)  # the search's plans alone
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
