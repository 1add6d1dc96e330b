"""Rounds over the whole chain of vias for the fastest plan's search.

Every via's joints get a few candidate states around their current one; a table of every joint's
own shortest duration for every pair of candidates of two neighbouring vias (all pairs and joints
of a segment planned in one unsynchronised call) is searched over the whole chain: a descent over
the segments' time budgets (lowering one budget, or trading two neighbouring ones, while every
joint still has a chain of candidates within them: this moves tied joints of several vias
together), then one joint at a time, its best chain by dynamic programming given the others. Each
pass over the chain costs time linear in the number of vias: the budgets are swept from the first
segment to the last, what the first ones allow carried forward and what the later ones allow
computed once per pass.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from dhkin._validate import FloatArray


class Vias(Protocol):
    """What a chain round needs of the search's via states (:class:`dhkin.traj._fastest_vias.
    Vias`): their count ``k``, the joints ``n``, box coordinates ``X`` ``(k, 2, n)``, the
    velocities and accelerations of box coordinates, every joint's own durations in a segment
    for every pair of candidate states, and keeping new states if they shorten the plan."""

    k: int
    n: int
    X: FloatArray

    def physical(self, X: FloatArray) -> tuple[FloatArray, FloatArray]: ...

    def table(self, i: int, v0: FloatArray, a0: FloatArray, v1: FloatArray,
              a1: FloatArray) -> FloatArray: ...  # fmt: skip

    def take(self, X: FloatArray) -> bool: ...


GAIN = 1e-12
"""[s] the least improvement kept."""
TIE = 1e-7
"""Weight of the tightness among joints that do not set a segment's duration."""
DESCENT_PASSES = 12
"""The most passes of the budget descent over the chain."""
JOINT_PASSES = 6
"""The most passes of the per-joint dynamic programming over the joints."""


def _step(reach: np.ndarray, tab: FloatArray, budget: float) -> np.ndarray:
    """The candidates of the next via a joint reaches from ``reach`` within ``budget``."""
    return np.asarray(((tab <= budget) & reach[:, None, :]).any(axis=0))


def _backwards(tab: list[FloatArray], T: FloatArray) -> list[np.ndarray]:
    """Per via ``m`` and joint, the candidates from which the end is reachable within ``T[m:]``."""
    back = [np.ones((tab[-1].shape[1], tab[-1].shape[2]), dtype=bool)]
    for i in range(len(tab) - 1, -1, -1):
        back.append(((tab[i] <= T[i]) & back[-1][None, :, :]).any(axis=1))
    return back[::-1]


def budget_descent(tab: list[FloatArray], T: FloatArray) -> FloatArray:
    """Segment budgets ``T`` (met by the current chains) lowered one at a time, or two
    neighbouring ones traded, while every joint keeps a chain of candidates within them."""
    T = T.copy()
    segments = len(tab)
    for _ in range(DESCENT_PASSES):
        improved = False
        back = _backwards(tab, T)  # valid for the segments after the one being changed
        reach = np.ones((tab[0].shape[0], tab[0].shape[2]), dtype=bool)
        for i in range(segments):
            cell = reach[:, None, :] & back[i + 1][None]
            least = np.where(cell, tab[i], np.inf).min(axis=(0, 1)).max()
            if least < T[i] - GAIN:
                T[i], improved = least, True
            if i + 1 < segments:
                into = np.where(reach[:, None, :], tab[i], np.inf).min(axis=0)  # (B, n)
                onward = np.where(back[i + 2][None], tab[i + 1], np.inf).min(axis=1)  # (B, n)
                thetas = np.unique(into[np.isfinite(into)])
                thetas = thetas[thetas <= T[i] + GAIN]
                if len(thetas):
                    need = np.where(into[None] <= thetas[:, None, None], onward[None], np.inf)
                    second = need.min(axis=1).max(axis=1)
                    b = int(np.argmin(thetas + second))
                    if thetas[b] + second[b] < T[i] + T[i + 1] - GAIN:
                        T[i], T[i + 1], improved = thetas[b], second[b], True
            reach = _step(reach, tab[i], T[i])
        if not improved:
            break
    return T


def chains_within(tab: list[FloatArray], T: FloatArray) -> np.ndarray:
    """Per joint a chain of candidates within the budgets ``T``, using them most tightly."""
    segments, n = len(tab), tab[0].shape[2]
    reach = [np.ones((tab[0].shape[0], n), dtype=bool)]
    for i in range(segments):
        reach.append(_step(reach[-1], tab[i], T[i]))
    chosen = np.zeros((segments + 1, n), dtype=int)
    for j in range(n):
        b = 0
        for i in range(segments - 1, -1, -1):
            fits = np.flatnonzero(reach[i][:, j] & (tab[i][:, b, j] <= T[i]))
            b = int(fits[np.argmax(tab[i][fits, b, j])])
            chosen[i, j] = b
    return chosen


def joint_chains(tab: list[FloatArray], chosen: np.ndarray) -> bool:
    """One joint at a time, its best chain given the others (dynamic programming); ``chosen``
    is updated in place. True if the total got shorter."""
    segments, n = len(tab), tab[0].shape[2]
    J = np.arange(n)

    def durations() -> FloatArray:  # (segments, n)
        return np.array([tab[i][chosen[i], chosen[i + 1], J] for i in range(segments)])

    current = durations().max(axis=1).sum()
    start = current
    for _ in range(JOINT_PASSES):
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
                    cost = cost + TIE * np.maximum(others[i] - own, 0.0)
                total = cost_to[:, None] + cost
                back.append(total.argmin(axis=0))
                cost_to = total.min(axis=0)
            path = [0]
            for i in range(segments - 1, -1, -1):
                path.append(int(back[i][path[-1]]))
            before = chosen[:, j].copy()
            chosen[:, j] = path[::-1]
            value = durations().max(axis=1).sum()
            if value < current - GAIN:
                current, changed = value, True
            else:
                chosen[:, j] = before
        if not changed:
            break
    return bool(current < start - GAIN)


def chain_round(vias: Vias, cands: list[FloatArray]) -> bool:
    """One round over the whole chain with candidates ``cands[m]`` ``(C, 2, n)`` per via (the
    current state first; one candidate at both ends). True if the plan got shorter."""
    k, n = vias.k, vias.n
    states = [vias.physical(c) for c in cands]  # each (C, n) velocities, accelerations
    tab = [vias.table(i, *states[i], *states[i + 1]) for i in range(k - 1)]
    chosen = np.zeros((k, n), dtype=int)  # index 0: the current state
    T0 = np.array([t[0, 0].max() for t in tab])
    budgets = budget_descent(tab, T0)
    lowered = budgets.sum() < T0.sum() - GAIN
    if lowered:
        chosen = chains_within(tab, budgets)
    if not (joint_chains(tab, chosen) or lowered):
        return False
    J = np.arange(n)
    X = vias.X.copy()
    for m in range(1, k - 1):
        X[m] = cands[m][chosen[m], :, J].T
    return vias.take(X)
