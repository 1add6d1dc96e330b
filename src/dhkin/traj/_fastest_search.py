"""The search over the via states of the fastest plan.

The plan's duration is the sum of its segments', each ruckig's time-optimal, synchronised motion
between two via states; a via state only touches the two segments around it, so every local
change is scored by planning those two segments alone. A segment lasts at least the longest of
its joints' own shortest durations (ruckig reports them, one per joint, each depending on that
joint's two boundary states alone), and exactly that when the other joints can stretch their
motion to it. That structure makes cheap steps possible: one segment plan gives every joint's
duration for its own candidate state at once.

Via states are searched in normalised coordinates inside the set from which a joint can both
arrive and leave within its limits, ``|a| ≤ a_max`` and ``|v| + a²/(2 j) ≤ v_max``: per joint,
``u ∈ [−1, 1]`` is the acceleration as a fraction of ``min(a_max, √(2 j v_max))`` and
``r ∈ [−1, 1]`` the velocity as a fraction of ``v_max − a²/(2 j)``; every point of that box is a
feasible via state.

1. starts: each joint's via velocity a fraction (½, 1, 1½, 2) of the slower of its two
   neighbouring average speeds of the stop-at-vias plan, in the common direction (0 where the
   joint turns back or stands still), the accelerations 0; and every via at rest. The best one
   is merged with the others by a chain round (step 4) whose candidates at each via are every
   start's state there and a :data:`MERGE_GRID` grid over the box.
2. via steps over a grid: for one via, every joint is given each state of a grid over its box,
   and each joint then takes its own grid state: the choice
   minimising the sum of the two segments' longest joint durations is exact over the grid (one
   threshold on the first segment, the best second segment under it); a joint that does not set
   a duration keeps its state where it can. Sweeps over the vias until none improves (a via is
   stepped again only when it or a neighbour changed). Each start is searched once per grid
   of :data:`GRIDS`: grids of different sizes lead a start into different minima, and neither
   is better on every set.
3. local via steps, with a step ``h`` per via from :data:`FIRST_STEP` down to
   :data:`COARSE_STEP`: the same exact choice over ``(r, u) + h·{0, ±e_r, ±e_u}``, then the whole
   via's velocities or accelerations scaled by ``1 ± h``; a via's step halves when nothing helps,
   and a via that improves wakes its converged neighbours. Steps 2 and 3 run on the best
   :data:`STARTS` starts; a start that the grid led to the durations of another is dropped.
4. chain rounds (:mod:`dhkin.traj._fastest_chain`) on the best :data:`FINISHED` of them,
   ``h`` from :data:`CHAIN_STEP` halving down to ``tol``, at
   most :data:`CHAIN_ROUNDS` rounds at each: moves of tied joints over several vias together,
   which no single via's step makes; then step 3 again from :data:`COARSE_STEP` down to ``tol``.
5. the shortest is polished by physical moves scored by the synchronised durations themselves
   (where a joint that has to stretch its motion cannot, the structure above misjudges a
   segment): one joint's velocity by ``± h v_max`` or acceleration by ``± h a_max``, then the
   whole via's velocity or acceleration vector scaled by ``1 ± h``, ``h`` from
   :data:`POLISH_STEP` per via down to ``tol ·`` :data:`POLISH_TOL`.
6. from four waypoints, pair steps (:mod:`dhkin.traj._fastest_pairs`) from
   the best start of step 1 as it is: two neighbouring vias at once, exact over a grid of
   their states, first over the whole box, then on finer grids around the current states;
   then steps 3 (from :data:`COARSE_STEP`) and 5 from where they end; then rounds of the finer
   zoomed levels (:data:`ROUND_ZOOMS`) and steps 3 and 5 again (step 5 from
   :data:`ROUND_POLISH_STEP`), until a round gains less than :data:`ROUND_GAIN` of the plan's
   duration or after :data:`PAIR_ROUNDS`. A pair
   step leaves a minimum that steps over one via at a time stop in; a polish moves the vias off
   the pair steps' grids, and the grids around the new states can find more.

From :data:`PAIRS_ALONE` waypoints on step 6 is the whole search. Measured on 60
random sets each of 6 and of 10 waypoints (three seeds, against the shortest plan any variant of
this search or a differential evolution found before the restarts by step 6, which found
shorter ones), with steps 1 to 5 beside it the plan ended more
than 0.2 % above the best known on 6 and 9 of the 60, step 6 alone with its rounds on 2 and 5,
in about 70 % of the time; step 6 alone without the rounds on 7 and 12. On 8 random sets each
of 13, 20, 30 and 50 waypoints, steps 1 to 5 with the cheaper settings they had there before
(two starts, one grid, one finished) ended more than 0.2 % above step 6 alone on 30 of the 32
(by up to 1.5 %, 0.7 to 0.8 % at the median); step 6 alone ended within 0.06 % of the shortest
plan that any variant (0, 2 or 10 rounds, or 4 restarts by steps 2 to 5) found; four restarts
by step 6 (:func:`restart`) find more. Steps 2 to 5 (and step 1's merge; its starts are built
at every size) run only at three waypoints (one inner via: no pair to step) and at four.

At four waypoints steps 2 to 5 run beside step 6 (without its rounds), on the best start alone
(:data:`STARTS_FOUR`), on one grid (:data:`GRIDS_FOUR`), and only it is finished
(:data:`FINISHED_FOUR`); the shorter plan is the search's, the other is returned too (the exact
check may shorten a plan's vias: the caller keeps the shorter checked plan). Step 6 alone is not
enough there: it ends 0.4 % above the best known on Table 5, where steps 2 to 5 end within
0.1 %; together they stayed within 0.2 % of the best known on all 60 random sets of four.

A joint's own duration depends on its two states alone, so a candidate is first judged by the
joints' own durations, planned by the compiled kernel inside the compiled steps
(:mod:`dhkin.traj._nativechoice`; for a move of one joint, that joint's alone, the others' known):
only one that can shorten the plan is planned whole. Every change is checked by planning its
segments; it is kept only if the sum gets shorter, the changed segments stay inside the position
range and within the velocity limits (checked exactly, as the plan's exact check does: ruckig's
synchronised profiles can pass them, and a shrunk via costs more), and, for a chain
round's moves, every changed segment lasts its longest joint's own duration. Every sweep and round
is linear in the number of vias and their number is bounded, so the cost grows linearly with the
waypoints. The search is deterministic.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dhkin._validate import FloatArray
from dhkin.traj._fastest_chain import GAIN, chain_round
from dhkin.traj._fastest_engine import SegmentEngine
from dhkin.traj._fastest_pairs import ZOOMS, box_grid, pair_levels, whole_tables
from dhkin.traj._fastest_vias import SAFETY, Memo, Vias, _box, _physical, accel_cap

GRID = (9, 5)
"""The grid of step 2 over each joint's box: velocity fractions by acceleration fractions."""
COARSE_GRID = (7, 3)
"""Step 2's second grid, and a restart's (:func:`restart`)."""
GRIDS = (GRID, COARSE_GRID)
"""The grids of step 2: each start is searched from its grid steps over each."""
FRACTIONS = (0.5, 1.0, 1.5, 2.0)
"""Step 1: the via velocities as fractions of the neighbouring average speeds."""
STARTS = 5
"""Step 1: how many of the starts are searched (every one of them)."""
STARTS_FOUR = 1
"""How many starts steps 2 to 5 search at four waypoints (module)."""
GRIDS_FOUR = (GRID,)
""":data:`GRIDS` at four waypoints."""
FINISHED_FOUR = 1
""":data:`FINISHED` at four waypoints."""
MERGE_GRID = (5, 3)
"""The grid of the first chain round, over every start's via states and this grid at once."""
FIRST_STEP = 0.25
"""Step 3's first step, in the box's coordinates."""
COARSE_STEP = 0.06
"""Step 3 on each start stops below this step; step 5 goes on from it."""
CHAIN_STEP = 0.12
"""Step 4's first step."""
CHAIN_ROUNDS = 2
"""Step 4: the most chain rounds at one step before it halves."""
POLISH_STEP = 0.25
"""Step 5's first step, a fraction of the limits."""
POLISH_TOL = 0.1
"""Step 5 goes on to steps of this fraction of ``tol``."""
PAIRS_ALONE = 5
"""From this many waypoints on, step 6 is the search from the best start of step 1: steps 2 to 5
(and step 1's merge) run only at three and four waypoints."""
PAIR_ROUNDS = 5
"""Step 6: the most rounds of its zoomed levels and steps 3 and 5 after the first."""
ROUND_GAIN = 1e-5
"""Step 6: a round that shortens the plan by less than this fraction of its duration is the
last (on many waypoints some via nearly always gains a little: on two sets of 50 the rounds ran
5 and 4 times without it, 3 and 4 with it, for plans 0.0003 % and 0 % longer)."""
ROUND_ZOOMS = ZOOMS[1:]
"""Step 6: the zoomed levels of its later rounds (the finer ones)."""
ROUND_POLISH_STEP = COARSE_STEP
"""Step 6: the first step of step 5 in its later rounds."""
RESTART_STEP = 0.2
"""A restart's normal step of every inner via's box coordinates (:func:`restart`)."""
FINISHED = 2
"""How many of the best searched starts steps 4 and 5 finish; the shortest is the plan."""
_AXES = np.array([[0, 0], [1, 0], [-1, 0], [0, 1], [0, -1]], dtype=float)
CHAIN_PATTERN = _AXES
"""Step 4's candidates around each via state, in steps."""


@dataclass
class SearchResult:
    """What :func:`search` found: the via states ``(k, n)`` [rad/s], [rad/s²], the best start's
    duration before the search [s], the number of sweeps and rounds, the via states of the
    other plan of step 6, longer as searched (the exact check may shorten the better one
    more: the caller checks both), and the pair steps' tables over the whole box
    (:func:`~dhkin.traj._fastest_pairs.whole_tables`, for the restarts)."""

    velocity: FloatArray
    acceleration: FloatArray
    start_duration: float
    sweeps: int
    others: tuple[tuple[FloatArray, FloatArray], ...] = ()
    tables: Memo | None = None


def via_step(vias: Vias, m: int, cands: FloatArray, tries: int = 3,
             grid: tuple[int, int] | None = None) -> bool:  # fmt: skip
    """Each joint of via ``m`` takes its best of ``cands`` ``(C, 2, n)`` (``cands[0]`` the
    current state; module, step 2).

    Only the joints near the slowest one of a segment (:data:`RELEVANT` of its own duration)
    are planned for every candidate at first, the others kept where they are; a choice that a
    kept joint does not fit is made again with that joint planned too, so the choice is the one
    every joint's plans would give (:meth:`Vias.step_choices`). The choices are planned whole
    in order until one shortens the plan."""
    joints = np.arange(vias.n)
    for pick in vias.step_choices(m, cands, tries, grid):
        if vias.try_via(m, cands[pick, :, joints].T.copy()):
            return True
    return False


def _scaled(vias: Vias, m: int, h: float) -> bool:
    """The whole via's velocities, then accelerations, scaled by ``1 ± h``."""
    x = vias.X[m]
    factors = np.array([1.0 + h, 1.0 - h])[:, None]
    xs = np.repeat(x[None], 4, axis=0)  # velocities by 1 + h, 1 − h, then accelerations
    xs[:2, 0] = np.clip(x[0] * factors, -1.0, 1.0)
    xs[2:, 1] = np.clip(x[1] * factors, -1.0, 1.0)
    return vias.try_first(m, _changed(xs, x))


def _changed(xs: FloatArray, x: FloatArray) -> list[FloatArray]:
    """The candidates of ``xs`` ``(C, 2, n)`` that differ from the via's state ``x``, in order."""
    return [xs[c] for c in np.flatnonzero(np.any(xs != x[None], axis=(1, 2))).tolist()]


def _single(vias: Vias, m: int, h: float) -> bool:
    """Physical moves (step 5): one joint's velocity by ``± h v_max`` (its acceleration kept),
    or its acceleration by ``± h a_max`` (the velocity kept where it stays feasible), then the
    whole via's velocity or acceleration vector scaled by ``1 ± h``; True if any move helped."""
    improved, joint, move = False, 0, 0
    while True:  # the next move that may gain (Vias.next_move), planned whole
        found = vias.next_move(m, h, joint, move)
        if found is None:
            break
        joint, move, x = found
        if vias.try_via(m, x):
            improved, joint, move = True, joint + 1, 0  # the next joint, from the new state
        else:
            move += 1
    # the whole via's velocities by 1 + h, 1 − h (accelerations kept), then its accelerations
    v0, a0 = (np.array(c) for c in vias.L[m])
    factors = np.array([1.0 + h, 1.0 - h])[:, None]
    v = np.concatenate([v0 * factors, np.repeat(v0[None], 2, axis=0)])
    a = np.concatenate([np.repeat(a0[None], 2, axis=0),
                        np.clip(a0 * factors, -vias.a_cap, vias.a_cap)])  # fmt: skip
    u = a / vias.a_cap
    cap = (vias.vmax - a * a / (2.0 * vias.jmax)) * SAFETY
    xs = np.stack([np.clip(v / cap, -1.0, 1.0), u], axis=1)
    return vias.try_first(m, _changed(xs, vias.X[m])) or improved


def _local(vias: Vias, first: float, last: float, budget: int, single: bool = False) -> int:
    """Steps 3 and 5 (module): each via's step from ``first`` halving to below ``last``;
    returns the sweeps made."""
    k = vias.k
    h = np.full(k, first)
    h[[0, -1]] = 0.0
    sweeps = 0
    while np.any(h >= last) and sweeps < budget:
        sweeps += 1
        for m in map(int, np.flatnonzero(h >= last)):
            if single:
                ok = _single(vias, m, h[m])
            else:
                around = np.clip(vias.X[m][None] + h[m] * _AXES[:, :, None], -1.0, 1.0)
                ok = via_step(vias, m, around) or _scaled(vias, m, h[m])
            if ok:
                wake = [nb for nb in (m - 1, m + 1) if 0 < nb < k - 1 and h[nb] < last]
                h[wake] = h[m]
            else:
                h[m] /= 2.0
    return sweeps


def _grid_steps(vias: Vias, budget: int, shape: tuple[int, int]) -> int:
    """Step 2 (module): sweeps of grid steps until no via improves; returns the sweeps made."""
    k, n = vias.k, vias.n
    grid = box_grid(shape, n)
    active = np.zeros(k, dtype=bool)
    active[1:-1] = True
    sweeps = 0
    while active.any() and sweeps < budget:
        sweeps += 1
        for m in map(int, np.flatnonzero(active)):
            if via_step(vias, m, np.concatenate([vias.X[m][None], grid]), grid=shape):
                active[[m - 1, m + 1]] = True  # its neighbours' segments changed
            else:
                active[m] = False
        active[[0, -1]] = False
    return sweeps


def heuristic_starts(w: FloatArray, rest: FloatArray, vmax: FloatArray, amax: FloatArray,
            jmax: FloatArray) -> list[FloatArray]:  # fmt: skip
    """Step 1 (module): the via velocities ``(k, n)`` of each start."""
    d = np.diff(w, axis=0)
    speed = np.abs(d) / np.where(rest > 0, rest, np.inf)[:, None]  # average speeds
    same = np.sign(d[:-1]) * np.sign(d[1:]) > 0  # the joint keeps its direction
    base = np.where(same, np.sign(d[1:]) * np.minimum(speed[:-1], speed[1:]), 0.0)
    cap = vmax * SAFETY
    out = []
    for fraction in FRACTIONS:  # (and at rest: the last start, always in the range)
        V = np.zeros_like(w)
        V[1:-1] = np.clip(fraction * base, -cap, cap)
        out.append(V)
    return out


def _finish(vias: Vias, tol: float, max_sweeps: int) -> int:
    """Steps 4 and 5 (module); returns the rounds and sweeps made."""
    k = vias.k
    h, rounds = CHAIN_STEP, 0
    while h >= tol and rounds < max_sweeps:
        for _ in range(CHAIN_ROUNDS):
            rounds += 1
            cands = [vias.X[0][None]]
            cands += [np.clip(vias.X[m][None] + h * CHAIN_PATTERN[:, :, None], -1.0, 1.0)
                      for m in range(1, k - 1)]  # fmt: skip
            cands.append(vias.X[-1][None])
            if not chain_round(vias, cands):
                break
        h /= 2.0
    sweeps = rounds
    if tol < COARSE_STEP:
        sweeps += _local(vias, COARSE_STEP, tol, max_sweeps)
    return sweeps


def _pair_search(vias: Vias, tol: float, max_sweeps: int, rounds: int) -> int:
    """Step 6 (module): the pair steps' levels, then steps 3 and 5; then at most ``rounds``
    rounds of the finer zoomed levels and steps 3 and 5 again, until a round gains less than
    :data:`ROUND_GAIN` of the plan's duration (and at least :data:`GAIN`, for plans of
    microseconds); returns the sweeps made."""
    sweeps = 0
    for round_ in range(rounds + 1):
        before = float(vias.T.sum())
        first = round_ == 0
        sweeps += pair_levels(vias, max_sweeps, whole=first, zooms=ZOOMS if first else ROUND_ZOOMS)
        sweeps += _local(vias, COARSE_STEP, tol, max_sweeps)
        sweeps += _local(vias, POLISH_STEP if first else ROUND_POLISH_STEP, tol * POLISH_TOL,
                         max_sweeps, single=True)  # fmt: skip
        if not vias.T.sum() < before - max(GAIN, ROUND_GAIN * before):
            break
    return sweeps


def search(engine: SegmentEngine, w: FloatArray, vmax: FloatArray, amax: FloatArray,
           jmax: FloatArray, tol: float, max_sweeps: int,
           rest: FloatArray) -> SearchResult:  # fmt: skip
    """The via states of the shortest plan found through the distinct waypoints ``w`` ``(k, n)``
    [rad], k ≥ 2, within ``vmax`` [rad/s], ``amax`` [rad/s²], ``jmax`` [rad/s³]; ``rest`` the
    stop-at-vias segment durations [s], ``tol`` the smallest step (a fraction of each joint's
    box), ``max_sweeps`` the most sweeps of each step and the most chain rounds."""
    k, _n = w.shape
    zero = np.zeros_like(w)
    if k == 2 or max_sweeps == 0:
        return SearchResult(zero, zero.copy(), float(rest.sum()), 0)
    starts = [Vias(engine, w, vmax, amax, jmax, V, zero)
              for V in [*heuristic_starts(w, rest, vmax, amax, jmax), zero]]  # fmt: skip
    for v in starts[1:]:
        v.rows = starts[0].rows  # one memory of grid steps' columns
    starts.sort(key=lambda v: float(v.T.sum()))  # stable: ties keep the fractions' order
    start_duration = float(starts[0].T.sum())
    if k >= PAIRS_ALONE:  # step 6 alone, from the best start
        vias = starts[0]
        sweeps = _pair_search(vias, tol, max_sweeps, PAIR_ROUNDS)
        V, A = vias.physical(vias.X)
        return SearchResult(V, A, start_duration, sweeps, tables=whole_tables(vias))
    paired = starts[0].copy() if k >= 4 else None  # step 6, from the best start
    sweeps = 0
    # the best start is finite (the rest start always is): merged with the others
    grid = box_grid(MERGE_GRID, w.shape[1])
    cands = [starts[0].X[0][None]]
    for m in range(1, k - 1):
        own = np.stack([v.X[m] for v in starts if np.isfinite(v.T.sum())])
        cands.append(np.concatenate([own, grid]))
    cands.append(starts[0].X[-1][None])
    chain_round(starts[0], cands)
    sweeps += 1
    searched: list[Vias] = []
    gridded: list[float] = []  # each searched start's duration after its grid steps
    four = k == 4
    count = STARTS_FOUR if four else STARTS
    chosen = [v for v in starts if np.isfinite(v.T.sum())][:count]
    grids = GRIDS_FOUR if four else GRIDS
    for vias, shape in [(v.copy() if g else v, shape) for v in chosen
                        for g, shape in enumerate(grids)]:  # fmt: skip
        sweeps += _grid_steps(vias, max_sweeps, shape)
        if any(abs(vias.T.sum() - other) < 1e-9 for other in gridded):
            continue  # the grid led it where another start went (the same durations)
        gridded.append(float(vias.T.sum()))
        searched.append(vias)
        sweeps += _local(vias, FIRST_STEP, max(COARSE_STEP, tol), max_sweeps)
    searched.sort(key=lambda v: float(v.T.sum()))
    finished = searched[: FINISHED_FOUR if four else FINISHED]
    for vias in finished:
        sweeps += _finish(vias, tol, max_sweeps)
    vias = min(finished, key=lambda v: float(v.T.sum()))
    sweeps += _local(vias, POLISH_STEP, tol * POLISH_TOL, max_sweeps, single=True)
    others = []
    if paired is not None:  # step 6 beside steps 1 to 5; the shorter first
        sweeps += _pair_search(paired, tol, max_sweeps, 0)
        if paired.T.sum() < vias.T.sum():
            vias, paired = paired, vias
        others.append(paired.physical(paired.X))
    V, A = vias.physical(vias.X)
    return SearchResult(V, A, start_duration, sweeps, tuple(others))


def restart(engine: SegmentEngine, w: FloatArray, vmax: FloatArray, amax: FloatArray,
            jmax: FloatArray, tol: float, max_sweeps: int, V: FloatArray, A: FloatArray,
            rng: np.random.Generator,
            tables: Memo | None = None) -> tuple[FloatArray, FloatArray]:  # fmt: skip
    """A perturbed restart from the via states ``V``, ``A`` ``(k, n)`` [rad/s], [rad/s²]: every
    inner via's box coordinates moved by a normal step of :data:`RESTART_STEP` (drawn from
    ``rng``), then searched from there: from :data:`PAIRS_ALONE` waypoints on by step 6 with
    its rounds, as the search itself does there, reusing and adding to ``tables`` (the search's
    and the earlier restarts' pair-step tables over the whole box,
    :func:`~dhkin.traj._fastest_pairs.whole_tables`; the same plan as without them: on 6 random
    sets each of 6 and 10 waypoints with two restarts, 13 % fewer joint plans in all); below, by
    steps 2 to 5 alone (one grid, :data:`COARSE_GRID`; the search at four waypoints runs step 6
    beside them). Returns the via states it ends in (their plan may be longer than the one it
    started from).

    The pair steps' restart is the one that pays: on 7 random sets of 6 and 10 waypoints where
    the search ended 0.2 to 0.4 % above the best known, four restarts by steps 2 to 5 left 4 of
    them above 0.2 %, four by step 6 none (five ended shorter than the best known)."""
    a_cap = accel_cap(vmax, amax, jmax)
    X = _box(V, A, vmax, jmax, a_cap)
    X[1:-1] = np.clip(X[1:-1] + RESTART_STEP * rng.standard_normal(X[1:-1].shape), -1.0, 1.0)
    vias = Vias(engine, w, vmax, amax, jmax, *_physical(X, vmax, jmax, a_cap))
    if not np.isfinite(vias.T.sum()):
        return V, A
    if len(w) >= PAIRS_ALONE:
        whole_tables(vias, tables)
        _pair_search(vias, tol, max_sweeps, PAIR_ROUNDS)
        return vias.physical(vias.X)
    _grid_steps(vias, max_sweeps, COARSE_GRID)
    _local(vias, FIRST_STEP, max(COARSE_STEP, tol), max_sweeps)
    _finish(vias, tol, max_sweeps)
    _local(vias, POLISH_STEP, tol * POLISH_TOL, max_sweeps, single=True)
    return vias.physical(vias.X)
