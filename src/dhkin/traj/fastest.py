"""The fastest jerk-limited motion through joint waypoints, moving through the vias.

A planner that stops at every via wastes most of a short motion accelerating and braking. Here the
robot passes each via with a velocity and an acceleration of its own choosing; each segment
between two waypoints is the time-optimal, time-synchronised, jerk-limited (seven-phase) motion
from one via state to the next, computed by ruckig (its community version plans state to state:
the choice of the via states is this module's). Every jerk-limited motion through the vias splits
into such segments, each no shorter than ruckig's for its two boundary states, so the fastest
motion is a search over the via velocities and accelerations, with one ruckig plan per segment as
its exact inner solve (:mod:`dhkin.traj._fastest_search`: from heuristic starts, steps per via
over a grid of via states and local steps, rounds over the whole chain of vias, exploiting that a
segment lasts as long as its slowest joint's own shortest motion, steps over two neighbouring
vias at once that are exact over a grid of their states, and a last polish by moves of one
joint at a time).

Every via state is kept inside the set from which a jerk-limited motion can both arrive and leave
within the limits: ``|a| ≤ a_max`` and ``|v| + a²/(2 j_max) ≤ v_max`` (a joint that passes at
``v`` with acceleration ``a`` reaches at least ``|v| + a²/(2 j)`` on one side of the via).

Beside the plan, a certificate: the duration of the plan that stops at every via (the same
engine, every via at rest), never shorter than the plan, and a lower bound that no motion through
the waypoints within the limits can beat: the sum over the segments of the largest, over the
joints, of the least time the joint needs for its own distance ``D = |Δq|`` of the segment.
Proof, for one joint and one segment of duration ``T``; the distance covered is at most the
integral of an upper bound on ``|q̇|``:

* at every instant ``|q̇| ≤ v_max``, so ``D ≤ v_max T`` whatever the velocities and accelerations
  at the segment's ends (for an inner segment, ``T ≥ D / v_max`` is all one can say: passing both
  vias at ``v_max`` with no acceleration is a feasible via state, and cruising reaches it);
* a segment that starts at rest (the first): ``|q̈(t)| ≤ min(j_max t, a_max)``, so
  ``|q̇(t)| ≤ min(v_max, r(t))`` with ``r(t) = ∫₀ᵗ min(j_max s, a_max) ds``, and
  ``D ≤ F(T) = ∫₀ᵀ min(v_max, r(t)) dt``; a segment that ends at rest (the last) is the same read
  backwards in time (the limits are symmetric);
* a segment that starts and ends at rest (two waypoints): ``|q̇(t)| ≤ min(v_max, r(t), r(T − t))``,
  which is ``min(v_max, r(min(t, T − t)))`` since ``r`` increases: ``D ≤ 2 F(T / 2)``.

``F`` increases strictly, so each condition gives the joint a least duration; the segment lasts at
least the largest over its joints, and the motion at least the sum over its segments. ``F`` is
evaluated in closed form and inverted in closed form on its three pieces, taken a relative 1e-12
below and kept only where ``F`` there is short of the distance (elsewhere, by bisection from
below), so the bound is never above the true least duration.

The result is represented exactly: every phase of every joint is a cubic in time (constant jerk),
and the segments' phases are merged into one piecewise-cubic :class:`Trajectory`, so
:func:`~dhkin.traj.limits.check` sees the true peaks. The plan is checked exactly (position range,
velocity, acceleration, jerk); a segment that fails (a synchronised profile overshooting a
velocity limit, or a joint leaving its range) has the states of its vias shrunk towards rest until
it passes, and at rest every segment is ruckig's rest-to-rest motion.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from dhkin._validate import FloatArray, real_number, whole_number
from dhkin.errors import InvalidInputError, PlanningError
from dhkin.limits import POSITION_TOL, JointLimits
from dhkin.tolerances import LIMIT_CHECK_RTOL
from dhkin.traj._fastest_bound import lower_bound
from dhkin.traj._fastest_engine import MERGE_TOL, SegmentEngine
from dhkin.traj._fastest_search import restart, search
from dhkin.traj.polynomial import waypoints_array
from dhkin.traj.trajectory import Trajectory

RESTART_SEED = 0
"""The seed of the restarts' random steps: the same input gives the same plan."""
AUTO_RESTARTS = 1
"""How many restarts :func:`fastest_plan` runs by default from :data:`AUTO_FROM` to
:data:`AUTO_UNTIL` distinct waypoints (none outside them; :func:`auto_restarts`), each the same
as a restart asked for by ``restarts``, with the pair steps' later rounds. On 100 random sets of
10 waypoints one restart left 1 plan more than 0.2 % above the best known (0.30 % above it),
one without the later rounds 2 (0.84 %), the search alone 14, at 221 ms against 187 ms at the
median and 402 ms against 315 ms for the slowest (one run each); on the benchmark's 4 sets of 20
waypoints it leaves none (the worst 0.12 % above the best known, against 0.27 %), for 30 % more
time. Without the later rounds the restart was the default while they took the slowest plans of
10 waypoints past half a second (568 ms, before the kernel's faster batches)."""
AUTO_FROM = 7
"""The fewest distinct waypoints the default restart runs for: below, a plan is meant to take
milliseconds (50 ms at 4 to 6 waypoints) and a restart takes it twice as long (111 against
54 ms at the median on 100 random sets of 6, one run each). The search alone is within 0.2 % of
the best known on every one of the benchmark's 20 sets each of 4 and 6, and on 100 and 92 of
100 random sets of 4 and 6 (five seeds; with one restart 98 of 100 of 6)."""
AUTO_UNTIL = 50
"""The most distinct waypoints the default restart runs for: beyond, a plan takes seconds and a
restart about as long again (the benchmark's four sets of 50 were within 0.2 % without it)."""
DEFAULT_TOL = 1e-2
"""The search stops when its steps are below this fraction of each joint's via states."""


@dataclass(frozen=True)
class FastestPlan:
    """What :func:`fastest_plan` found.

    Attributes:
        trajectory: the plan (``method="fastest"``), piecewise cubic, exact.
        via_velocity: ``(k, n)`` [rad/s] the velocity at each waypoint (0 at both ends).
        via_acceleration: ``(k, n)`` [rad/s²] the acceleration at each waypoint (0 at both ends).
        segment_durations: ``(k − 1,)`` [s].
        stop_duration: [s] the stop-at-vias plan's duration (the same engine, every via at rest).
        start_duration: [s] the best heuristic start's duration, before the search.
        evaluations: how many whole segment plans (synchronised ruckig calls, every joint)
            the whole call made.
        joint_evaluations: how many single joints' own shortest durations it planned apart
            (each one degree of freedom: the compiled kernel's row, or ruckig's first step
            where the kernel leaves it): with :attr:`evaluations`, the search's cost.
        sweeps: how many sweeps over the vias and chain rounds the search made.
        repairs: how many times a failing segment's vias were shrunk towards rest.
        planning_time: [s] wall time of the whole call.
        lower_bound: [s] no motion through the waypoints within the velocity, acceleration and
            jerk limits is shorter: per segment, the longest over the joints of the least time
            the joint needs for its own distance (at most ``v_max`` at every instant; from rest
            in the first segment, to rest in the last; proved in the module docstring).
            ``lower_bound ≤ duration ≤ stop_duration``.
        repeated: the indices of the waypoints equal to the one before them: the same point,
            passed once (their via state is the previous one's, the segment before them lasts
            0 s).
        restarts: how many perturbed restarts the search ran (``restarts``, or by default
            :func:`auto_restarts` of the distinct waypoints).
    """

    trajectory: Trajectory
    via_velocity: FloatArray
    via_acceleration: FloatArray
    segment_durations: FloatArray
    stop_duration: float
    start_duration: float
    evaluations: int
    sweeps: int
    repairs: int
    planning_time: float
    lower_bound: float = 0.0
    repeated: tuple[int, ...] = ()
    joint_evaluations: int = 0
    restarts: int = 0

    @property
    def duration(self) -> float:
        """[s] total duration of the plan."""
        return self.trajectory.duration

    @property
    def gap(self) -> float:
        """The plan is at most this fraction longer than the fastest possible motion:
        ``duration / lower_bound − 1``."""
        return self.duration / self.lower_bound - 1.0 if self.lower_bound > 0 else 0.0

    def certificate(self) -> str:
        """The plan's duration beside what certifies it, as the command line and the demo print
        it: ``1.8501 s (stop at every waypoint 2.7844 s, lower bound 1.7740 s: at most 4.29 %
        above the fastest possible)``."""
        bound = (f"lower bound {self.lower_bound:.4f} s: at most {100 * self.gap:.2f} % above "
                 "the fastest possible" if self.lower_bound > 0 else "no lower bound")  # fmt: skip
        return f"{self.duration:.4f} s (stop at every waypoint {self.stop_duration:.4f} s, {bound})"


_Engine = SegmentEngine  # the name the package has used


def auto_restarts(k: int) -> int:
    """The restarts :func:`fastest_plan` runs when it is not told how many, for ``k`` distinct
    waypoints: :data:`AUTO_RESTARTS` from :data:`AUTO_FROM` to :data:`AUTO_UNTIL`, else 0.

    Measured on 100 random sets of 10 waypoints (the benchmark's generator, five seeds), the
    default restart leaves 1 plan more than 0.2 % above the best known where the search alone
    leaves 14 (:data:`AUTO_RESTARTS`)."""
    return AUTO_RESTARTS if AUTO_FROM <= k <= AUTO_UNTIL else 0


def _limits_of(limits: Any, n: int) -> tuple[FloatArray, FloatArray, FloatArray]:
    if not isinstance(limits, JointLimits):
        raise InvalidInputError("limits", type(limits).__name__, "a JointLimits")
    if limits.n_joints != n:
        raise InvalidInputError("limits", f"{limits.n_joints} joints", f"limits for {n} joints")
    missing = [name for name in ("velocity", "acceleration", "jerk")
               if getattr(limits, name) is None]  # fmt: skip
    if missing:
        raise InvalidInputError(
            "limits", limits, "velocity, acceleration and jerk limits (a jerk-limited plan)",
            f"no {', '.join(missing)} limit",
        )  # fmt: skip
    assert limits.velocity is not None and limits.acceleration is not None
    assert limits.jerk is not None
    return limits.velocity, limits.acceleration, limits.jerk


def stop_at_vias(waypoints: Any, limits: JointLimits) -> Trajectory:
    """The jerk-limited, time-optimal motion within ``limits`` that stops at every one of
    ``waypoints`` [rad] (ruckig's segments from rest to rest), exact: the reference
    :func:`fastest_through` improves on."""
    w = waypoints_array(waypoints)
    _limits_of(limits, w.shape[1])
    zero = np.zeros_like(w)
    return _assemble(_Engine(limits), w, zero, zero, "stop_at_vias")[0]


def _assemble(engine: _Engine, w: FloatArray, V: FloatArray, A: FloatArray,
              method: str) -> tuple[Trajectory, FloatArray, FloatArray]:  # fmt: skip
    """The exact trajectory through the via states, each piece's waypoint segment index, and
    the segments' durations ``(k − 1,)`` [s]."""
    breaks, coeffs, owner = [np.zeros(1)], [], []
    durations = np.zeros(len(w) - 1)
    t0 = 0.0
    for i in range(len(w) - 1):
        T = durations[i] = engine.plan(w[i], V[i], A[i], w[i + 1], V[i + 1], A[i + 1])
        if not np.isfinite(T):
            raise PlanningError(f"no jerk-limited segment from waypoint {i} to {i + 1}")
        if T <= MERGE_TOL:
            continue  # a repeated waypoint passed at rest
        cuts, c = engine.pieces()
        breaks.append(t0 + cuts[1:])
        coeffs.append(c)
        owner.append(np.full(len(c), i))
        t0 += cuts[-1]
    if not coeffs:
        raise InvalidInputError("waypoints", w.tolist(), "waypoints that are not all the same")
    b = np.concatenate(breaks)
    c6 = np.zeros((len(b) - 1, 6, w.shape[1]))
    c6[:, :4, :] = np.concatenate(coeffs)
    return Trajectory.trusted(b, c6, method), np.concatenate(owner), durations


def _within_range(w: FloatArray, limits: JointLimits) -> None:
    if limits.lower is None or limits.upper is None:
        return
    bad = (w < limits.lower - 1e-12) | (w > limits.upper + 1e-12)
    if np.any(bad):
        row, col = np.argwhere(bad)[0]
        raise InvalidInputError(
            f"waypoints[{row}][{col}]", float(w[row, col]),
            f"a position within the joint range [{limits.lower[col]:.6g}, "
            f"{limits.upper[col]:.6g}] rad",
        )  # fmt: skip


def fastest_plan(
    waypoints: Any,
    limits: JointLimits,
    tol: float = DEFAULT_TOL,
    max_sweeps: int = 200,
    restarts: int | None = None,
) -> FastestPlan:
    """The shortest jerk-limited motion found through ``waypoints``, with its via states and a
    report of the search (see the module docstring for the method).

    Args:
        waypoints: ``(k, n)`` joint positions [rad], k ≥ 2; the plan starts at the first and ends
            at the last at rest, and passes through every one. A waypoint equal to the one
            before it is that point again: it is passed once, as if given once (not stopped at),
            and :attr:`FastestPlan.repeated` says which.
        limits: velocity [rad/s], acceleration [rad/s²] and jerk [rad/s³] limits (all three
            needed); with a position range [rad], the waypoints must lie in it and the plan stays
            in it.
        tol: the search's smallest step, as a fraction of each joint's feasible via velocities
            and accelerations (its last polish goes on to a tenth of it; see
            :mod:`dhkin.traj._fastest_search`).
        max_sweeps: the most sweeps over the vias of each of the search's steps, and apart the
            most chain rounds (0: the stop-at-vias plan).
        restarts: after the search, this many perturbed restarts from the best plan so far
            (every inner via's state moved at random, from a fixed seed, then searched again:
            from five waypoints by the pair steps, as the search there, below by steps over one
            via at a time; :func:`dhkin.traj._fastest_search.restart`), each
            kept if its checked plan is shorter: a shorter plan on many sets, at the cost of
            about one more search each. ``None`` (the default): :func:`auto_restarts`, one
            restart from 7 to 50 distinct waypoints, none at 2 to 6 or beyond 50;
            :attr:`FastestPlan.restarts` says how many ran.

    Raises:
        InvalidInputError: bad waypoints (a waypoint outside the range names its row and column)
            or limits (a missing velocity, acceleration or jerk limit), ``tol``, ``max_sweeps``
            or ``restarts``.
        PlanningError: the segment engine finds no motion for a segment (not expected for states
            within the limits).
    """
    started = time.perf_counter()
    w = np.ascontiguousarray(waypoints_array(waypoints))
    k, n = w.shape
    vmax, amax, jmax = _limits_of(limits, n)
    _within_range(w, limits)
    tol_value = real_number(tol, "tol", "a fraction in (0, 1)", 0.0, strict=True, maximum=1.0)
    if tol_value == 1.0:  # the range is open at both ends
        raise InvalidInputError("tol", tol, "a fraction in (0, 1)")
    whole_number(max_sweeps, "max_sweeps", "a whole number ≥ 0", minimum=0)
    if restarts is not None:
        whole_number(restarts, "restarts", "a whole number ≥ 0 (or None: the default)",
                     minimum=0)  # fmt: skip
    if np.all(w == w[0]):
        raise InvalidInputError("waypoints", waypoints, "waypoints that are not all the same")
    new = np.concatenate([[True], np.any(w[1:] != w[:-1], axis=1)])  # not a repeat
    if not np.all(new):  # plan the distinct points; a repeat shares its point's instant
        plan = fastest_plan(w[new], limits, tol, max_sweeps, restarts)
        owner = np.cumsum(new) - 1  # the distinct point each waypoint is
        durations = np.zeros(k - 1)
        durations[new[1:]] = plan.segment_durations
        return FastestPlan(
            trajectory=plan.trajectory,
            via_velocity=plan.via_velocity[owner],
            via_acceleration=plan.via_acceleration[owner],
            segment_durations=durations,
            stop_duration=plan.stop_duration,
            start_duration=plan.start_duration,
            evaluations=plan.evaluations,
            joint_evaluations=plan.joint_evaluations,
            sweeps=plan.sweeps,
            repairs=plan.repairs,
            planning_time=time.perf_counter() - started,
            lower_bound=plan.lower_bound,
            repeated=tuple(int(i) for i in np.flatnonzero(~new)),
            restarts=plan.restarts,
        )
    engine = _Engine(limits)
    w_lists = w.tolist()
    zero = [0.0] * n
    T = np.array([engine.plan_lists(w_lists[i], zero, zero, w_lists[i + 1], zero, zero)
                  for i in range(k - 1)])  # fmt: skip
    if not np.all(np.isfinite(T)):
        i = int(np.flatnonzero(~np.isfinite(T))[0])
        raise PlanningError(f"no jerk-limited rest-to-rest segment from waypoint {i} to {i + 1}")
    stop_duration = float(T.sum())
    found = search(engine, w, vmax, amax, jmax, float(tol_value), int(max_sweeps), T)
    traj, durations, V, A, repairs = _repaired(engine, w, found.velocity, found.acceleration,
                                               limits)  # fmt: skip
    sweeps = found.sweeps
    for V2, A2 in found.others:  # longer as searched; kept if shorter once checked
        other = _repaired(engine, w, V2, A2, limits)
        if other[0].duration < traj.duration - 1e-12:
            traj, durations, V, A, repairs = other
    rng = np.random.default_rng(RESTART_SEED)
    count = auto_restarts(k) if restarts is None else restarts
    count = count if k > 2 and max_sweeps > 0 else 0
    for _ in range(count):
        V2, A2 = restart(engine, w, vmax, amax, jmax, float(tol_value), int(max_sweeps), V, A,
                         rng, found.tables)  # fmt: skip
        other = _repaired(engine, w, V2.copy(), A2.copy(), limits)
        if other[0].duration < traj.duration - 1e-12:
            traj, durations, V, A, repairs = other
    return FastestPlan(
        trajectory=traj,
        via_velocity=V,
        via_acceleration=A,
        segment_durations=durations,
        stop_duration=stop_duration,
        start_duration=found.start_duration,
        evaluations=engine.count,
        joint_evaluations=engine.joint_count,
        sweeps=sweeps,
        repairs=repairs,
        planning_time=time.perf_counter() - started,
        lower_bound=lower_bound(w, vmax, amax, jmax),
        restarts=count,
    )


def _repaired(engine: _Engine, w: FloatArray, V: FloatArray, A: FloatArray,
              limits: JointLimits
              ) -> tuple[Trajectory, FloatArray, FloatArray, FloatArray, int]:  # fmt: skip
    """The exact plan through the via states ``V``, ``A`` (changed in place) and its segment
    durations [s]: the vias of a segment that fails its exact check are shrunk towards rest
    until every segment passes; with how many rounds that took."""
    k = len(w)
    assert limits.velocity is not None and limits.acceleration is not None
    repairs = 0
    while True:
        traj, owner, durations = _assemble(engine, w, V, A, "fastest")
        failing = _failing_segments(traj, owner, limits)
        if not failing:
            return traj, durations, V, A, repairs
        if not (np.any(V[1:-1]) or np.any(A[1:-1])):
            raise PlanningError(
                f"the stop-at-vias plan fails its exact check on segment(s) {sorted(failing)}"
            )
        for i in failing:
            for m in (i, i + 1):
                if 0 < m < k - 1:
                    V[m] *= 0.5
                    A[m] *= 0.5
                    V[m] = np.where(np.abs(V[m]) < 1e-3 * limits.velocity, 0.0, V[m])
                    A[m] = np.where(np.abs(A[m]) < 1e-3 * limits.acceleration, 0.0, A[m])
        repairs += 1


def _failing_segments(traj: Trajectory, owner: FloatArray, limits: JointLimits) -> set[int]:
    """The waypoint segments whose cubic pieces pass a limit (exact extremes in closed form: the
    velocity's at the root of the acceleration, the position's at the roots of the velocity)."""
    c = traj.coefficients[:, :4, :]  # (P, 4, n)
    h = traj.durations[:, None]  # (P, 1)
    c0, c1, c2, c3 = c[:, 0], c[:, 1], c[:, 2], c[:, 3]
    assert limits.velocity is not None and limits.acceleration is not None
    assert limits.jerk is not None
    rtol = LIMIT_CHECK_RTOL / 2  # stricter than check(): its tolerance stays unused
    bad = np.abs(6 * c3) > limits.jerk * (1 + rtol)
    a0, a1 = 2 * c2, 2 * c2 + 6 * c3 * h
    bad |= np.maximum(np.abs(a0), np.abs(a1)) > limits.acceleration * (1 + rtol)
    with np.errstate(divide="ignore", invalid="ignore"):
        tau = np.where(c3 != 0, -c2 / (3 * c3), 0.0)
    tau = np.clip(tau, 0.0, h)
    v_peak = np.maximum.reduce([np.abs(c1), np.abs(c1 + 2 * c2 * h + 3 * c3 * h * h),
                                np.abs(c1 + 2 * c2 * tau + 3 * c3 * tau * tau)])  # fmt: skip
    bad |= v_peak > limits.velocity * (1 + rtol)
    if limits.lower is not None and limits.upper is not None:
        A_, B_, C_ = 3 * c3, 2 * c2, c1  # roots of the velocity
        with np.errstate(divide="ignore", invalid="ignore"):
            disc = np.sqrt(np.maximum(B_ * B_ - 4 * A_ * C_, 0.0))
            roots = [np.where(A_ != 0, (-B_ + disc) / (2 * A_), np.where(B_ != 0, -C_ / B_, 0)),
                     np.where(A_ != 0, (-B_ - disc) / (2 * A_), 0.0)]  # fmt: skip
        values = [c0, c0 + c1 * h + c2 * h**2 + c3 * h**3]
        for r in roots:
            r = np.clip(np.nan_to_num(r), 0.0, h)
            values.append(c0 + c1 * r + c2 * r * r + c3 * r**3)
        lo, hi = np.minimum.reduce(values), np.maximum.reduce(values)
        bad |= (lo < limits.lower - POSITION_TOL / 2) | (hi > limits.upper + POSITION_TOL / 2)
    return {int(owner[p]) for p in np.flatnonzero(bad.any(axis=1))}


def fastest_through(
    waypoints: Any, limits: JointLimits, tol: float = DEFAULT_TOL, max_sweeps: int = 200,
    restarts: int | None = None,
) -> Trajectory:  # fmt: skip
    """The shortest jerk-limited trajectory found through ``waypoints`` [rad] within ``limits``:
    at rest at both ends, through every waypoint (a repeated one passed once), continuous in
    position, velocity and acceleration, within every limit at every instant (checked exactly).
    See :func:`fastest_plan` for the arguments (``tol``, ``max_sweeps``, ``restarts``) and for
    the via states and search report."""
    return fastest_plan(waypoints, limits, tol, max_sweeps, restarts).trajectory
