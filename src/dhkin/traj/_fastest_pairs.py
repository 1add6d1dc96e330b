"""Steps over two neighbouring vias at once, exact over a grid of their states: the fastest plan's
search out of the minima that steps over one via at a time stop in.

Moving vias ``m`` and ``m + 1`` changes three segments: ``m − 1`` (from the fixed state at via
``m − 1``), ``m`` (between the two) and ``m + 1`` (to the fixed state at ``m + 2``). Each
segment lasts at least the longest of its joints' own shortest durations, and each joint's own
duration depends on that joint's two boundary states alone. So with grids of ``C₁`` and ``C₂``
states per joint at the two vias, every joint's own durations are tables: ``C₁`` values in the
first segment, ``C₁ × C₂`` in the second, ``C₂`` in the third (the rows a step needs planned in
one engine call). The choice of a grid state per joint and via that minimises the sum of the three
segments' longest own durations is then exact:

* the first and last segments' durations ``θ₀``, ``θ₂`` can only be values of their tables;
* for each joint, sorted by its own duration in the first segment (rows) and in the third
  (columns), the running minimum of its second-segment table over rows and columns gives the
  shortest second segment it allows under any ``(θ₀, θ₂)``; the largest of these over the
  joints is ``θ₁``;
* every pair ``(θ₀, θ₂)`` is scored at once, and each joint then takes the grid states that fit
  under the chosen durations most tightly (a joint far below a segment's duration has to
  stretch its motion, which it cannot always do).

The choice is planned whole (synchronised) and kept only if the three segments get shorter and
stay inside the position range and the velocity limits
(:meth:`~dhkin.traj._fastest_vias.Vias.try_pair`).

:func:`pair_levels` sweeps these steps over the vias on a grid over each joint's whole box (its
second-segment tables do not depend on the vias' current states and are computed once per
pair), then on grids centred on the current states, of the half-widths :data:`ZOOMS` (in box
coordinates, where the whole box is ``[−1, 1]``).
"""

from __future__ import annotations

import functools

import numpy as np

from dhkin._validate import FloatArray
from dhkin.traj._fastest_chain import GAIN
from dhkin.traj._fastest_vias import Memo, Vias
from dhkin.traj._nativechoice import pair_choices

WHOLE_GRID = (9, 5)
"""Velocity fractions by acceleration fractions of the first level's grid, over the whole box."""
ZOOM_GRID = (7, 3)
"""The grid of the later levels, centred on the current state (the centre is a grid point):
velocity fractions by acceleration fractions. Finer in velocity and coarser in acceleration than
the 5 × 5 grid it replaced, it finds shorter plans with fewer joint plans. The search alone, on
the 60 random sets each of 4, 6 and 10 waypoints it was tuned on: 0, 4 and 8 plans more than
0.2 % above the best known (the shortest plan any variant tried found), against 2, 7 and 15 (the
mean ratio 1.00065 against 1.00110 at 6 waypoints, 1.00115 against 1.00163 at 10), with 15, 24
and 31 % fewer joint plans. On 40 sets each held out from the tuning (two other seeds): 0, 4 and
6 against 0, 6 and 13, with 27 % fewer joint plans at 6 and at 10; with four restarts, none of
the 100 sets of 10 of both (the 5 × 5 grid's four restarts: 1 of the 40 held out). Of the other
grids tried, (9, 3) and (11, 3) did a little worse for more joint plans, (5, 3) worse for
fewer, and (3, 5) and (7, 1) much worse."""
ZOOMS = (0.25, 0.08, 0.03)
"""The later levels' half-widths, in box coordinates."""

LEVEL_SWEEPS = 3
"""The most sweeps of each level (a level's later sweeps gain little)."""
TRIES = 3
"""How many of the shortest choices a step plans whole before it gives up (fewer where they
coincide)."""


@functools.lru_cache(maxsize=64)
def box_grid(shape: tuple[int, int], n: int) -> FloatArray:
    """``(C, 2, n)`` a grid over every joint's box: velocity fractions by acceleration ones
    (read-only: one array per shape and joint count, built once; a plan asks for it at every
    zoomed step, and building it cost 6 % of a plan of 6 waypoints)."""
    r, u = np.meshgrid(np.linspace(-1, 1, shape[0]), np.linspace(-1, 1, shape[1]), indexing="ij")
    grid = np.repeat(np.stack([r.ravel(), u.ravel()], axis=1)[:, :, None], n, axis=2)
    grid.flags.writeable = False
    return grid


def _zoomed(x: FloatArray, half: float, shape: tuple[int, int]) -> FloatArray:
    """``(C, 2, n)`` a grid of half-width ``half`` centred on each joint's state ``x`` ``(2, n)``,
    clipped into the box."""
    grid = half * box_grid(shape, x.shape[1])
    grid += x[None]
    return np.clip(grid, -1.0, 1.0, out=grid)


def _tables(vias: Vias, m: int, g1: FloatArray, g2: FloatArray, memo: Memo,
            zoomed: bool) -> tuple[FloatArray, FloatArray, FloatArray]:  # fmt: skip
    """Every joint's own durations [s] in the three segments around vias ``m``, ``m + 1`` for
    the grid states ``g1``, ``g2`` ``(C, 2, n)``: ``(n, C₁)``, ``(n, C₁, C₂)`` and ``(n, C₂)``.

    A joint's row of each table depends only on that joint's states at the ends of its segment:
    the fixed via's and the grid's, which is the same at every step over the whole box and, on a
    ``zoomed`` level, a function of the joint's state at the via. So each joint's row is taken
    from ``memo`` when those states are the ones it was planned for (a pair is stepped again
    when a neighbouring pair moved, which seldom changes every joint), and the rows missing
    from it are planned in one engine call
    (:meth:`dhkin.traj._fastest_engine.SegmentEngine.pair_joints`, where the compiled kernel
    builds each row from the grids: building them in numpy cost 11 to 17 % of the CPU time of 20
    random plans of 6 waypoints). The memo keeps the latest row of each part, pair and joint
    alone, so its size is bounded by the waypoints': at 1 000 random waypoints it held 198 MB
    where keeping every row held 486 MB (the process's peak 310 MB against 637 MB), for the
    same plans (on 180 random sets of 4, 6 and 10 waypoints, with 0.07 to 0.5 % more joint
    plans: on 20 sets of 6 and of 10, 2 % of the hits had been rows of older states)."""
    n, X, c1, c2 = vias.n, vias.X, len(g1), len(g2)
    first, middle, last = np.empty((n, c1)), np.empty((n, c1, c2)), np.empty((n, c2))
    x0, x1, x2, x3 = (X[i].T.tolist() for i in (m - 1, m, m + 1, m + 2))  # per joint (r, u)
    need: list[list[int]] = [[], [], []]
    keys: list[list[tuple[tuple[str, int, int], tuple[float, ...]]]] = [[], [], []]
    for j in range(n):
        here = (*x1[j], *x2[j]) if zoomed else ()
        own = ((("first", m, j), (*x0[j], *here[:2])), (("middle", m, j), here),
               (("last", m, j), (*here[2:], *x3[j])))  # fmt: skip
        for part, (key, table) in enumerate(zip(own, (first, middle, last), strict=True)):
            kept = memo.get(key[0])
            if kept is None or kept[0] != key[1]:
                need[part].append(j)
                keys[part].append(key)
            else:
                table[j] = kept[1]
    if not any(need):
        return first, middle, last
    V1, A1 = vias.physical(g1)
    V2, A2 = vias.physical(g2)
    marks = np.zeros((3, n), dtype=np.uint8)
    for part, js in enumerate(need):
        marks[part, js] = 1
    q, ends = vias.W[m - 1 : m + 3], np.array([*vias.L[m - 1], *vias.L[m + 2]])
    vias.engine.pair_joints(q, ends, V1, A1, V2, A2, marks, first, middle, last)
    for part, table in enumerate((first, middle, last)):
        for j, (slot, states) in zip(need[part], keys[part], strict=True):
            memo[slot] = (states, table[j].copy())  # a copy: a view would keep the table
    return first, middle, last


def shortest_choices(first: FloatArray, middle: FloatArray, last: FloatArray,
                     count: int) -> list[tuple[float, np.ndarray, np.ndarray]]:  # fmt: skip
    """Choices of one row ``a_j`` and one column ``b_j`` per joint ``j`` (each ``(n,)``), with
    the sum of three segments' durations [s] each allows, every segment lasting its slowest
    joint's: ``max_j first[j, a_j] + max_j middle[j, a_j, b_j] + max_j last[j, b_j]``; shortest
    first (module; the tables ``(n, C₁)``, ``(n, C₁, C₂)``, ``(n, C₂)`` [s], ``inf`` where a
    joint cannot move). The first is the least sum over every choice (exact); the others are the
    best choices under the next of the ``count`` pairs of first and last durations with the
    shortest sums, each choice listed once (neighbouring pairs often give every joint the same
    grid states; the sum given is the pair's, an upper bound of its choice's). Chosen by the
    compiled :func:`dhkin.traj._nativechoice.pair_choices`."""
    n = len(first)
    a, b = np.empty((count, n), dtype=np.int64), np.empty((count, n), dtype=np.int64)
    totals = np.empty(count)
    f, mid, la = (np.ascontiguousarray(t, dtype=float) for t in (first, middle, last))
    kept = pair_choices(f, mid, la, a, b, totals)
    return [(float(totals[i]), a[i], b[i]) for i in range(kept)]


def pair_step(vias: Vias, m: int, g1: FloatArray, g2: FloatArray, memo: Memo | None = None,
              zoomed: bool = True) -> bool:  # fmt: skip
    """Vias ``m`` and ``m + 1`` moved together to their best grid states ``g1``, ``g2``
    ``(C, 2, n)`` (module); True if the plan got shorter. ``memo``: the level's tables
    (:func:`_tables`; ``zoomed`` False where the grids do not depend on the via states)."""
    first, middle, last = _tables(vias, m, g1, g2, {} if memo is None else memo, zoomed)
    before = float(vias.T[m - 1] + vias.T[m] + vias.T[m + 1])
    columns = np.arange(vias.n)
    for total, a, b in shortest_choices(first, middle, last, TRIES):
        if not total < before - GAIN:
            break
        if vias.try_pair(m, g1[a, :, columns].T, g2[b, :, columns].T):
            return True
    return False


def _level_tables(vias: Vias, shape: tuple[int, int], half: float | None) -> Memo:
    """The tables of ``vias``' level on grids of ``shape`` (``half`` None: over the whole box),
    kept for the later rounds."""
    return vias.pair_tables.setdefault((shape, half), {})


def whole_tables(vias: Vias, shared: Memo | None = None) -> Memo:
    """The tables of ``vias``' level over the whole box (empty before it ran), made ``shared``
    first if given: another search's through the same waypoints within the same limits (a
    restart reusing its search's, :func:`dhkin.traj._fastest_search.restart`). Every row is keyed
    by the states it depends on, and the middle segment's rows over the whole box depend on the
    waypoints alone, so a search given them plans only its new neighbouring states' rows."""
    if shared is not None:
        vias.pair_tables[(WHOLE_GRID, None)] = shared
    return _level_tables(vias, WHOLE_GRID, None)


def _sweeps(vias: Vias, shape: tuple[int, int], half: float | None, budget: int) -> int:
    """Pair steps over the vias until none improves (``half`` None: over the whole box);
    returns the sweeps made."""
    k = vias.k
    whole = box_grid(shape, vias.n) if half is None else None
    memo = _level_tables(vias, shape, half)
    active = np.zeros(k, dtype=bool)
    active[1 : k - 2] = True  # the first via of each pair
    sweeps = 0
    while active.any() and sweeps < budget:
        sweeps += 1
        for m in map(int, np.flatnonzero(active)):
            if whole is not None:
                moved = pair_step(vias, m, whole, whole, memo, zoomed=False)
            else:
                assert half is not None
                g1, g2 = _zoomed(vias.X[m], half, shape), _zoomed(vias.X[m + 1], half, shape)
                moved = pair_step(vias, m, g1, g2, memo)
            if moved:  # the pairs that share a changed segment
                active[max(m - 2, 1) : min(m + 3, k - 2)] = True
            else:
                active[m] = False
    return sweeps


def pair_levels(vias: Vias, budget: int, whole: bool = True,
                zooms: tuple[float, ...] = ZOOMS) -> int:  # fmt: skip
    """:func:`_sweeps` over the whole box (``whole``), then on each of ``zooms`` (module);
    returns the sweeps made. Nothing to do below four waypoints (no pair of inner vias)."""
    if vias.k < 4:
        return 0
    budget = min(budget, LEVEL_SWEEPS)
    sweeps = _sweeps(vias, WHOLE_GRID, None, budget) if whole else 0
    for half in zooms:
        sweeps += _sweeps(vias, ZOOM_GRID, half, budget)
    return sweeps
