"""What ``dhkin plan`` plans, and how many waypoints it plans in about a minute."""

from __future__ import annotations

from typing import Any

PLAN_METHODS = ("cubic", "quintic", "hybrid_353", "time_optimal_353", "fastest")
"""What ``dhkin plan --method`` plans: three planners at the given durations (each also
time-scaled onto the limits) and two that find their own durations at the limits."""

PLAN_SECONDS = 60.0
"""[s] About the longest one method of ``dhkin plan`` may be expected to take: more waypoints
than its cap (:func:`waypoint_cap`) are refused before any planning."""

SECONDS_PER_WAYPOINT = {"cubic": 0.004, "quintic": 0.015, "fastest": 0.06}
"""[s] The measured cost of one waypoint with each method in ``dhkin plan`` (a 2-core AMD EPYC
virtual machine, 1 000 random waypoints of the M-710iC/50): planning, exact limit checks, time
scaling and their metrics (the quintic's exact peaks need polynomial roots of higher degree).
The whole ``dhkin plan --method fastest`` (its search by the pair steps from 5 waypoints on,
linear in the waypoints) measured 29 ms per waypoint at 10 (with the default's restart then,
one without the pair steps' later rounds), 40 to 45 at 100 (the tests' waypoints
and the benchmark's kind) and 45 at 1 000, beside the command's 0.55 s start; its search alone
38, 35 and 40 ms per waypoint at 100, 200 and 1 000 (the benchmark's random sets); 60 ms bounds
them. The 3-5-3 and its time optimum take exactly 4 waypoints."""

RESTART_SHARE = 1.0
"""The cost of one restart of ``--method fastest`` (``--restarts``) as a share of its search's:
each restart searches again from a perturbed plan; measured 0.8 of the search at 100 random
waypoints (12.2 and 17.6 s against 6.8 s for one and two restarts) and 0.6 to 0.8 at 10; at 6
waypoints four restarts took 5.6 times the search alone (the benchmark's median), 1.15 a
restart (4.9 times once a restart reused the search's tables), but a few waypoints cost far less
than :data:`SECONDS_PER_WAYPOINT` bounds."""

SECONDS_PER_CSV_VALUE = 1.6e-6
"""[s] The measured cost of one number in the CSV files (a row holds ``1 + 4n`` of them; the
plots and JSON beside them included): a cubic's 2 000 s at 100 Hz, 200 001 rows of 25, take
about 7 s to write."""


def waypoint_cost(method: str, durations: Any, rate: float, n_joints: int,
                  restarts: int = 0) -> float | None:  # fmt: skip
    """[s] What one waypoint of ``dhkin plan --method method`` costs, with segments of
    ``durations`` [s], CSV files at ``rate`` [Hz] and, for ``fastest``, ``restarts`` restarts
    (``None``: not counted, no cap): :data:`SECONDS_PER_WAYPOINT` (for ``fastest`` times
    ``1 + restarts ·`` :data:`RESTART_SHARE`), plus for the methods planned at the given
    durations the CSV rows of its segment in the two files (the plan and its time scaling) at
    :data:`SECONDS_PER_CSV_VALUE`."""
    if method not in SECONDS_PER_WAYPOINT:
        return None
    cost = SECONDS_PER_WAYPOINT[method]
    if method == "fastest":
        cost *= 1 + restarts * RESTART_SHARE
    if method in ("cubic", "quintic"):
        import numpy as np

        mean = float(np.mean(durations)) if np.size(durations) else 0.0
        cost += 2 * mean * rate * (1 + 4 * n_joints) * SECONDS_PER_CSV_VALUE
    return cost


def waypoint_cap(method: str, durations: Any, rate: float, n_joints: int,
                 restarts: int = 0) -> int | None:  # fmt: skip
    """The most waypoints ``dhkin plan --method method`` plans in about :data:`PLAN_SECONDS`
    (``None``: no cap): at :func:`waypoint_cost` each (the same arguments), rounded down to two
    significant digits, and at least 2. At the default 2 s per segment and 100 Hz, for 6
    joints: cubic 3 000, quintic 1 900, fastest 1 000 (with 4 restarts 200)."""
    cost = waypoint_cost(method, durations, rate, n_joints, restarts)
    if cost is None:
        return None
    cap = int(PLAN_SECONDS / cost)
    digits = max(len(str(cap)) - 2, 0)
    return max(cap // 10**digits * 10**digits, 2)
