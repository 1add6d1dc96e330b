"""Rounds over the whole chain of vias for the fastest plan's search.

Every via's joints get a few candidate states around their current one; a table of every joint's
own shortest duration for every pair of candidates of two neighbouring vias (all pairs, joints
and segments planned in one engine call) is searched over the whole chain: a descent over the
segments' time budgets (lowering one budget, or trading two neighbouring ones, while every joint
still has a chain of candidates within them: this moves tied joints of several vias together),
then one joint at a time, its best chain by dynamic programming given the others. Each pass over
the chain costs time linear in the number of vias: the budgets are swept from the first segment
to the last, what the first ones allow carried forward and what the later ones allow computed
once per pass. The search over the tables is compiled
(:func:`dhkin.traj._nativechoice.chain_choices`).
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from dhkin._validate import FloatArray
from dhkin.traj._nativechoice import chain_choices


class Vias(Protocol):
    """What a chain round needs of the search's via states (:class:`dhkin.traj._fastest_vias.
    Vias`): their count ``k``, the joints ``n``, box coordinates ``X`` ``(k, 2, n)``, the
    velocities and accelerations of box coordinates, every joint's own durations in every
    segment for every pair of candidate states, and keeping new states if they shorten the
    plan."""

    k: int
    n: int
    X: FloatArray

    def physical(self, X: FloatArray) -> tuple[FloatArray, FloatArray]: ...

    def tables(self, states: list[tuple[FloatArray, FloatArray]]) -> tuple[FloatArray, ...]: ...

    def take(self, X: FloatArray) -> bool: ...


GAIN = 1e-12
"""[s] the least improvement kept."""
TIE = 1e-7
"""Weight of the tightness among joints that do not set a segment's duration."""
DESCENT_PASSES = 12
"""The most passes of the budget descent over the chain."""
JOINT_PASSES = 6
"""The most passes of the per-joint dynamic programming over the joints."""


def chain_round(vias: Vias, cands: list[FloatArray]) -> bool:
    """One round over the whole chain with candidates ``cands[m]`` ``(C, 2, n)`` per via (the
    current state first; one candidate at both ends). True if the plan got shorter."""
    k, n = vias.k, vias.n
    tables = vias.tables([vias.physical(c) for c in cands])  # each (C_i, C_i+1, n)
    chosen = np.zeros((k, n), dtype=np.int64)  # index 0: the current state
    if not chain_choices(tables, GAIN, TIE, DESCENT_PASSES, JOINT_PASSES, chosen):
        return False
    J = np.arange(n)
    X = vias.X.copy()
    for m in range(1, k - 1):
        X[m] = cands[m][chosen[m], :, J].T
    return vias.take(X)
