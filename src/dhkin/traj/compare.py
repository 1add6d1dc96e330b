"""The planners compared, as a function: each method through the caller's waypoints at given
durations, then at its limits.

Used by ``dhkin plan``, ``dhkin demo`` and the trajectory notebook (which pass the paper's
Table 5, :data:`dhkin.paper.TABLE5_DEG`, or the user's own waypoints).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from dhkin._validate import FloatArray, whole_number
from dhkin.errors import InvalidInputError, JointRangeError
from dhkin.traj.fastest import FastestPlan, fastest_plan
from dhkin.traj.limits import JointLimits, LimitCheck, check
from dhkin.traj.metrics import Metrics, metrics
from dhkin.traj.polynomial import (
    cubic_through,
    durations_array,
    hybrid_353,
    quintic_through,
    waypoints_array,
)
from dhkin.traj.timing import scale_to_limits, time_optimal_353
from dhkin.traj.trajectory import Trajectory

METHOD_NAMES = ("cubic", "quintic", "hybrid_353")
AT_LIMITS_NAMES = ("time_optimal_353", "fastest")
"""The planners that have no durations to be given: they find their own, at the limits."""
_PLANNERS = {"cubic": cubic_through, "quintic": quintic_through, "hybrid_353": hybrid_353}


@dataclass(frozen=True)
class Comparison:
    """Every method through the same waypoints.

    Attributes:
        waypoints: ``(k, n)`` [rad].
        durations: the segment durations used for :attr:`planned` [s].
        planned: method → trajectory at those durations.
        planned_checks: method → the limit check of the planned trajectory.
        scaled: method → the trajectory uniformly time-scaled onto the limits, plus
            ``"time_optimal_353"`` and ``"fastest"`` (:func:`~dhkin.traj.fastest.fastest_through`,
            when velocity, acceleration and jerk are all limited); methods whose path leaves the
            joint range are missing here and listed in :attr:`unscalable`.
        metrics: ``(method, "planned" | "scaled")`` → :class:`~dhkin.traj.metrics.Metrics`.
        limits: the limits used.
        unscalable: method → the :class:`~dhkin.traj.limits.JointRangeError` that says which
            joint leaves its range and by how much (no time scaling fixes that).
        fastest: the fastest plan with its certificate (:class:`~dhkin.traj.fastest.
            FastestPlan`: the stop-at-every-waypoint duration, a lower bound, the planning time
            and segment plans), when :attr:`scaled` holds ``"fastest"``; else ``None``.
    """

    waypoints: FloatArray
    durations: FloatArray
    planned: dict[str, Trajectory]
    planned_checks: dict[str, LimitCheck]
    scaled: dict[str, Trajectory]
    metrics: dict[tuple[str, str], Metrics]
    limits: JointLimits
    unscalable: dict[str, JointRangeError] = field(default_factory=dict)
    fastest: FastestPlan | None = None


def compare_methods(
    waypoints: Any,
    durations: Any,
    limits: JointLimits,
    methods: tuple[str, ...] = METHOD_NAMES,
    joint_names: tuple[str, ...] | None = None,
    fastest: bool = True,
    *,
    time_optimal: bool = True,
    fastest_restarts: int | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> Comparison:
    """Plan ``waypoints`` [rad] with each of ``methods`` at ``durations`` [s], check them against
    ``limits`` and time-scale them onto them.

    The 3-5-3 needs exactly 4 points; with other counts it (and the time optimum) is skipped.
    ``joint_names`` label the trajectories' joints. A plan that leaves the joint range is kept
    in :attr:`Comparison.planned` (its check says so) but not time-scaled: it is recorded in
    :attr:`Comparison.unscalable` instead. Without any velocity, acceleration or jerk limit
    nothing is time-scaled. With ``time_optimal`` (and 4 waypoints) the time-optimal 3-5-3 is
    added to :attr:`Comparison.scaled`; with ``fastest`` (and velocity, acceleration and jerk
    limits) the fastest jerk-limited plan through the vias is (when the waypoints lie in the
    joint range), searched with ``fastest_restarts`` restarts
    (:func:`~dhkin.traj.fastest.fastest_plan`'s ``restarts``; None, the default: its default)
    and kept with its certificate in :attr:`Comparison.fastest`. Only what is asked is planned:
    ``methods=("cubic",), fastest=False, time_optimal=False`` plans the cubic and its time
    scaling, nothing else.

    ``progress``, if given, is called as ``progress(done, total)`` after each step (a method
    planned and checked, a plan time-scaled, the time optimum, the fastest plan), ``total``
    being the number of steps of this call.
    """
    w = waypoints_array(waypoints)
    if not isinstance(limits, JointLimits) or limits.n_joints != w.shape[1]:
        raise InvalidInputError("limits", limits, f"a JointLimits for {w.shape[1]} joints")
    unknown = [m for m in methods if m not in _PLANNERS]
    if unknown:
        raise InvalidInputError("methods", unknown, f"names among {', '.join(_PLANNERS)}")
    d = durations_array(durations, len(w) - 1)
    if fastest_restarts is not None:
        whole_number(fastest_restarts, "fastest_restarts", "a whole number ≥ 0 (or None: the "
                     "default)", minimum=0)  # fmt: skip
    methods = tuple(m for m in methods if m != "hybrid_353" or len(w) == 4)
    inside = (
        limits.lower is None
        or limits.upper is None
        or bool(np.all((w >= limits.lower) & (w <= limits.upper)))
    )
    rates = bool(limits.by_order())
    time_optimal = time_optimal and len(w) == 4 and rates
    fastest = fastest and len(limits.by_order()) == 3 and inside
    total = len(methods) * (2 if rates else 1) + int(time_optimal) + int(fastest)
    done = 0

    def step() -> None:
        nonlocal done
        done += 1
        if progress is not None:
            progress(done, total)

    planned, checks, scaled, table = {}, {}, {}, {}
    unscalable: dict[str, JointRangeError] = {}
    for name in methods:
        traj = _PLANNERS[name](w, d)
        if joint_names is not None:
            traj = traj.with_joint_names(joint_names)
        planned[name], checks[name] = traj, check(traj, limits)
        table[(name, "planned")] = metrics(traj, w, limits=limits)
        step()
        if not rates:
            continue  # no velocity, acceleration or jerk limit: nothing to scale onto
        try:
            scaled[name] = scale_to_limits(traj, limits).trajectory
        except JointRangeError as exc:
            unscalable[name] = exc
        else:
            table[(name, "scaled")] = metrics(scaled[name], w, limits=limits)
        step()
    if time_optimal:
        try:
            best = time_optimal_353(w, limits)
        except JointRangeError as exc:
            unscalable["time_optimal_353"] = exc
        else:
            if joint_names is not None:
                best = best.with_joint_names(joint_names)
            scaled["time_optimal_353"] = best
            table[("time_optimal_353", "scaled")] = metrics(best, w, limits=limits)
        step()
    best_plan = None
    if fastest:
        best_plan = fastest_plan(w, limits, restarts=fastest_restarts)
        quick = best_plan.trajectory
        if joint_names is not None:
            quick = quick.with_joint_names(joint_names)
        scaled["fastest"] = quick
        table[("fastest", "scaled")] = metrics(quick, w, limits=limits)
        step()
    return Comparison(w, d, planned, checks, scaled, table, limits, unscalable, best_plan)
