"""Joint trajectories: dhkin's 3-5-3 and its time optimum, side by side with ruckig.

Run:  pip install -e ".[bench]" && python benchmarks/bench_traj.py [--quick] [--fastest-only]

Same waypoints (the paper's Table 5) and the same limits (the M-710iC/50's speed limits and the
assumed acceleration and jerk limits of robots/m710ic50_paper/dh.toml) for both. Ruckig's community
version plans state to state, so it is given the three segments in turn:

* "stop at vias": at rest at every waypoint (time-optimal, jerk-limited);
* "through 3-5-3 via states": the positions, velocities and accelerations that dhkin's
  time-optimal 3-5-3 has at the two vias, so both pass through the same states.

toppra re-times the *path* of the time-optimal 3-5-3 (a spline through 200 of its samples) under
the velocity and acceleration limits; it has no jerk limit, so its duration is a lower bound for
that path.

Reported: time per plan, 1 kHz sampling of a plan, ``time_optimal_353``, and the total motion
duration each method yields. Ratios are ruckig / dhkin (> 1: dhkin faster or shorter).

Then ``fastest_through`` (jerk-limited, moving through the vias, via states optimised; ruckig's
segments) beside ruckig stop-at-vias and ``time_optimal_353`` on Table 5 and two waypoint sets of
ours (4 and 8 points), the exact limit check of every result, its planning time for k = 4, 10, 50,
100 and 200 random waypoints (and per waypoint: it should stay flat, the search's cost being
linear in k), and a tip line at 0.5 m/s (``cartesian_line(..., speed=0.5)``): its speed
profile, path deviation and slow-downs.

Last, ``fastest_plan`` against an independent global search written here (``independent_search``:
scipy's differential evolution over every via's velocity and acceleration, inside the via-feasible
set, each candidate's segments planned by ruckig directly; the best one re-checked by sampling
every segment at 2 kHz): Table 5 and 20 random sets of 4, 6 and 10 waypoints (fixed seed), the
ratio of the two durations, the planning time and segment plans per plan, and the plan's
certificate (its lower bound); and the best known, which also counts a wider search
(``wider_search``: the planner itself with the one-via search beside the pair steps on other
grids, more starts and more of them finished, the pair steps with more rounds or finer grids,
and with four restarts). A random set's planning time is the least of three runs. Then random
sets of 20 and 50 waypoints against the wider search alone (no independent search converges
there), each planned once.
``--restarts N``: the plans with ``fastest_plan(..., restarts=N)`` (without it, its default: one
restart from 7 to 50 waypoints). ``--quick``: 5 sets a size and
a smaller search (about two minutes); the default run takes about 15 minutes.
``--fastest-only``: only this comparison.
"""

from __future__ import annotations

import argparse
import itertools
import statistics
import time

import numpy as np

import dhkin
from dhkin.paper import TABLE5_DEG
from dhkin.traj import check, fastest_plan, hybrid_353, time_optimal_353
from dhkin.traj.cartesian import cartesian_line
from dhkin.traj.cartesian_speed import cartesian_move
from timing import median_time

REFERENCE_TABLE5 = 1.85  # [s] a slow global search over via states with ruckig segments
PICK_PLACE_DEG = np.array(
    [
        [0.0, 90.0, 0.0, 0.0, 90.0, 0.0],
        [60.0, 70.0, -10.0, 0.0, 60.0, 60.0],
        [60.0, 100.0, -30.0, 0.0, 40.0, 60.0],
        [-40.0, 80.0, 0.0, 20.0, 70.0, -30.0],
    ]
)
WEAVE_DEG = np.array(
    [
        [0.0, 90.0, 0.0, 0.0, 90.0, 0.0],
        [20.0, 80.0, -10.0, 10.0, 70.0, 30.0],
        [40.0, 95.0, -20.0, -10.0, 60.0, 60.0],
        [60.0, 80.0, -10.0, 10.0, 70.0, 90.0],
        [80.0, 95.0, -20.0, -10.0, 60.0, 120.0],
        [60.0, 110.0, -40.0, 0.0, 40.0, 90.0],
        [30.0, 100.0, -30.0, 20.0, 50.0, 45.0],
        [0.0, 90.0, 0.0, 0.0, 90.0, 0.0],
    ]
)


def main() -> None:
    from ruckig import InputParameter, Result, Ruckig
    from ruckig import Trajectory as RuckigTrajectory

    robot = dhkin.load("m710ic50_paper")
    limits = robot.limits()
    w = np.radians(TABLE5_DEG)
    n = w.shape[1]

    best = time_optimal_353(w, limits)
    assert check(best, limits).ok
    vias = [best.state(t) for t in best.breakpoints]

    otg = Ruckig(n)
    inp = InputParameter(n)
    inp.max_velocity = limits.velocity.tolist()
    inp.max_acceleration = limits.acceleration.tolist()
    inp.max_jerk = limits.jerk.tolist()
    out = RuckigTrajectory(n)

    def ruckig_plan(states) -> float:
        total = 0.0
        for (q0, v0, a0), (q1, v1, a1) in itertools.pairwise(states):
            inp.current_position, inp.current_velocity = q0.tolist(), v0.tolist()
            inp.current_acceleration = a0.tolist()
            inp.target_position, inp.target_velocity = q1.tolist(), v1.tolist()
            inp.target_acceleration = a1.tolist()
            result = otg.calculate(inp, out)
            if result not in (Result.Working, Result.Finished):
                raise RuntimeError(f"ruckig: {result}")
            total += out.duration
        return total

    import toppra
    import toppra.algorithm
    import toppra.constraint

    toppra.setup_logging("WARNING")
    ss = np.linspace(0.0, best.duration, 200)
    path = toppra.SplineInterpolator(ss, best.evaluate(ss))
    constraints = [
        toppra.constraint.JointVelocityConstraint(np.column_stack([-limits.velocity,
                                                                   limits.velocity])),
        toppra.constraint.JointAccelerationConstraint(np.column_stack([-limits.acceleration,
                                                                       limits.acceleration])),
    ]  # fmt: skip

    def toppra_plan() -> float:
        grid = np.linspace(0.0, best.duration, 1001)
        algo = toppra.algorithm.TOPPRA(constraints, path, gridpoints=grid,
                                       parametrizer="ParametrizeConstAccel")  # fmt: skip
        return float(algo.compute_trajectory().duration)

    t_toppra = toppra_plan()

    zero = np.zeros(n)
    stop_states = [(q, zero, zero) for q in w]
    t_ruckig_stop = ruckig_plan(stop_states)
    t_ruckig_via = ruckig_plan(vias)

    plan = median_time(lambda: hybrid_353(w, [2.0, 2.0, 2.0]), 20_000)
    traj = hybrid_353(w, [2.0, 2.0, 2.0])
    sample = median_time(lambda: traj.sample_at_rate(1000.0), 200)
    optimal = median_time(lambda: time_optimal_353(w, limits), 50)  # fmt: skip
    r_stop = median_time(lambda: ruckig_plan(stop_states), 2_000)
    r_via = median_time(lambda: ruckig_plan(vias), 2_000)
    tp = median_time(toppra_plan, 5)

    print("Table 5 waypoints, 6 joints, M-710iC/50 limits (acceleration and jerk assumed)\n")
    print(f"{'time per plan':52s} {'us':>10s}")
    print(f"{'dhkin hybrid_353 (given durations)':52s} {plan * 1e6:10.2f}")
    print(f"{'dhkin sample_at_rate(1 kHz), 6 s, q/qd/qdd/qddd':52s} {sample * 1e6:10.2f}")
    print(f"{'dhkin time_optimal_353':52s} {optimal * 1e6:10.2f}")
    print(f"{'ruckig, 3 segments, stop at vias':52s} {r_stop * 1e6:10.2f}")
    print(f"{'ruckig, 3 segments, through the 3-5-3 via states':52s} {r_via * 1e6:10.2f}")
    print(f"{'toppra, path of the 3-5-3, 1001 grid points':52s} {tp * 1e6:10.2f}")
    print(f"\nratio ruckig (through vias) / dhkin hybrid_353 plan: {r_via / plan:.2f}")
    print(f"\n{'motion duration under the same limits':52s} {'s':>10s}")
    print(f"{'dhkin time_optimal_353 (C2, jerk-limited)':52s} {best.duration:10.4f}")
    print(f"{'ruckig, stop at vias (jerk-limited)':52s} {t_ruckig_stop:10.4f}")
    print(f"{'ruckig, through the 3-5-3 via states':52s} {t_ruckig_via:10.4f}")
    print(f"{'toppra along the 3-5-3 path (no jerk limit)':52s} {t_toppra:10.4f}")
    print(f"durations: 3-5-3 segments {np.round(best.durations, 4).tolist()}")
    fastest_section(robot, ruckig_plan)


def fastest_section(robot: dhkin.Robot, ruckig_plan) -> None:  # type: ignore[no-untyped-def]
    limits = robot.limits()
    n = robot.n
    zero = np.zeros(n)
    print("\nfastest_through: jerk-limited, through the vias, same limits")
    print(f"{'waypoints':22s} {'fastest [s]':>12s} {'ruckig stop [s]':>16s} "
          f"{'3-5-3 opt [s]':>14s} {'plan [ms]':>10s} {'exact check':>12s}")  # fmt: skip
    for name, deg in (("Table 5", TABLE5_DEG), ("pick-place (4)", PICK_PLACE_DEG),
                      ("weave (8)", WEAVE_DEG)):  # fmt: skip
        w = np.radians(deg)
        plan = fastest_plan(w, limits)
        ok = check(plan.trajectory, limits).ok
        stop = ruckig_plan([(q, zero, zero) for q in w])
        t353 = "-"
        if len(w) == 4:
            best = time_optimal_353(w, limits)
            t353 = f"{best.duration:.3f}"
        ms = median_time(lambda w=w: fastest_plan(w, limits), 3, rounds=3) * 1e3
        print(f"{name:22s} {plan.duration:12.3f} {stop:16.3f} {t353:>14s} {ms:10.1f} "
              f"{'ok' if ok else 'FAILS':>12s}")  # fmt: skip
    print(f"(Table 5 reference: {REFERENCE_TABLE5} s by a slow global search over via states)")

    print("\nplanning time against the number of waypoints (random, 6 joints)")
    rng = np.random.default_rng(0)
    lo, hi = robot.lower, robot.upper
    previous = None
    for k in (4, 10, 50, 100, 200):
        w = rng.uniform(0.6 * lo + 0.4 * hi - 0.5, 0.4 * lo + 0.6 * hi + 0.5, size=(k, n))
        w = np.clip(w, lo, hi)
        plan = fastest_plan(w, limits)
        ok = check(plan.trajectory, limits).ok
        sec = median_time(lambda w=w: fastest_plan(w, limits), 1, rounds=3 if k <= 50 else 1)
        growth = (
            "" if previous is None else f"  x{sec / previous[1]:.1f} for x{k / previous[0]:.1f} k"
        )
        previous = (k, sec)
        print(f"  k = {k:3d}: {sec * 1e3:9.1f} ms ({sec / k * 1e3:5.1f} ms a waypoint), "
              f"{plan.evaluations:6d} segment plans, "
              f"{plan.duration:7.3f} s vs stop-at-vias {plan.stop_duration:7.3f} s, "
              f"check {'ok' if ok else 'FAILS'}{growth}")  # fmt: skip

    print("\ntip line at 0.5 m/s (cartesian_line(robot, q_home, T_end, speed=0.5))")
    q0 = robot.configuration("home")
    T1 = robot.fk(q0)
    T1[:3, 3] += [-0.3, 0.5, -0.4]
    move = cartesian_line(robot, q0, T1, speed=0.5)
    assert move.tcp_speed is not None and move.speed_ratio is not None
    length = float(np.linalg.norm(T1[:3, 3] - robot.fk(q0)[:3, 3]))
    cruise = move.speed_ratio >= 0.99
    print(f"  length {length:.3f} m, duration {move.trajectory.duration:.3f} s "
          f"(at 0.5 m/s throughout: {length / 0.5:.3f} s), exact check "
          f"{'ok' if check(move.trajectory, limits).ok else 'FAILS'}")  # fmt: skip
    print(f"  tip speed while cruising: {move.tcp_speed[cruise].min():.4f}…"
          f"{move.tcp_speed[cruise].max():.4f} m/s over {cruise.mean() * 100:.0f} % of the "
          f"samples; path deviation {move.max_deviation * 1e6:.3f} um, orientation error "
          f"{move.max_orientation_error:.2e} rad")  # fmt: skip
    for sd in move.slowdowns:
        print(f"  slower: {sd}")
    print(
        "\nsquare polyline, 0.4 m sides, 0.5 m/s (cartesian_move, sharp corners vs CNT-like blend)"
    )
    P = np.repeat(robot.fk(q0)[None], 3, axis=0)
    P[:, :3, 3] += [[0, 0.4, 0], [0, 0.4, -0.4], [0, 0, -0.4]]
    for blend in (0.0, 0.05, 0.1):
        sq = cartesian_move(robot, q0, P, 0.5, blend=blend)
        print(f"  blend {blend:4.2f} m: {sq.trajectory.duration:.3f} s, corners passed at "
              f"{np.round(sq.corner_deviation * 1e3, 1).tolist()} mm, path deviation "
              f"{sq.max_deviation * 1e6:.2f} um, exact check "
              f"{'ok' if check(sq.trajectory, limits).ok else 'FAILS'}")  # fmt: skip
    print("  0.5 m/s line, tip speed samples:")
    for frac in np.linspace(0, 1, 11):
        i = int(frac * (len(move.t) - 1))
        print(f"    t = {move.t[i]:6.3f} s  tip speed {move.tcp_speed[i]:.4f} m/s")


class _Segments:
    """Ruckig's segment between two states, called directly (the reference's own engine)."""

    def __init__(self, limits) -> None:  # type: ignore[no-untyped-def]
        from ruckig import InputParameter, Result, Ruckig, RuckigError
        from ruckig import Trajectory as RuckigTrajectory

        n = limits.n_joints
        self.otg, self.inp, self.out = Ruckig(n), InputParameter(n), RuckigTrajectory(n)
        self.inp.max_velocity = limits.velocity.tolist()
        self.inp.max_acceleration = limits.acceleration.tolist()
        self.inp.max_jerk = limits.jerk.tolist()
        self.ok, self.refused = (Result.Working, Result.Finished), (RuckigError, RuntimeError)

    def duration(self, q0, v0, a0, q1, v1, a1) -> float:  # type: ignore[no-untyped-def]
        inp = self.inp
        inp.current_position, inp.current_velocity, inp.current_acceleration = q0, v0, a0
        inp.target_position, inp.target_velocity, inp.target_acceleration = q1, v1, a1
        try:
            result = self.otg.calculate(inp, self.out)
        except self.refused:
            return np.inf
        return self.out.duration if result in self.ok else np.inf


def independent_search(w: np.ndarray, limits, evaluations: int, seed: int = 0):  # type: ignore[no-untyped-def]
    """The shortest sum of ruckig segments found by differential evolution over the inner via
    states (about ``evaluations`` candidates), each coordinate in [-1, 1]: the acceleration a
    fraction of min(a_max, sqrt(2 j v_max)), the velocity a fraction of v_max - a^2/(2 j). Returns
    the duration [s], the via velocities and accelerations and whether sampling passes."""
    from scipy.optimize import differential_evolution

    k, n = w.shape
    vmax, amax, jmax = limits.velocity, limits.acceleration, limits.jerk
    a_cap = np.minimum(amax, np.sqrt(2 * jmax * vmax)) * (1 - 1e-9)
    seg = _Segments(limits)
    wl = w.tolist()

    def states(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        x = x.reshape(k - 2, 2, n)
        V, A = np.zeros((k, n)), np.zeros((k, n))
        A[1:-1] = x[:, 1] * a_cap
        V[1:-1] = x[:, 0] * (vmax - A[1:-1] ** 2 / (2 * jmax)) * (1 - 1e-9)
        return V, A

    def total(x: np.ndarray) -> float:
        V, A = states(x)
        Vl, Al = V.tolist(), A.tolist()
        t = 0.0
        for i in range(k - 1):
            t += seg.duration(wl[i], Vl[i], Al[i], wl[i + 1], Vl[i + 1], Al[i + 1])
        return t if np.isfinite(t) else 1e6

    if k == 2:
        V = A = np.zeros((2, n))
        return total(np.zeros(0)), V, A, sampled_ok(w, V, A, limits)
    dim = 2 * n * (k - 2)
    pop = max(5, min(15, 600 // dim))
    result = differential_evolution(
        total, [(-1.0, 1.0)] * dim, popsize=pop, maxiter=max(10, evaluations // (pop * dim) - 1),
        seed=seed, polish=False, tol=0, init="sobol", mutation=(0.5, 1.0), recombination=0.9,
    )  # fmt: skip
    V, A = states(result.x)
    return float(result.fun), V, A, sampled_ok(w, V, A, limits)


def sampled_ok(w: np.ndarray, V: np.ndarray, A: np.ndarray, limits, rate: float = 2000.0) -> bool:  # type: ignore[no-untyped-def]
    """Every segment sampled at ``rate`` [Hz] (ruckig's own evaluation) within the velocity,
    acceleration and position limits, the jerk from the sampled acceleration's differences."""
    seg = _Segments(limits)
    for i in range(len(w) - 1):
        T = seg.duration(w[i].tolist(), V[i].tolist(), A[i].tolist(), w[i + 1].tolist(),
                         V[i + 1].tolist(), A[i + 1].tolist())  # fmt: skip
        if not np.isfinite(T):
            return False
        t = np.linspace(0.0, T, max(3, int(T * rate) + 1))
        q, qd, qdd = (np.array(x) for x in zip(*(seg.out.at_time(ti)[:3] for ti in t), strict=True))
        jerk = np.abs(np.diff(qdd, axis=0)) / np.diff(t)[:, None]
        if np.any(np.abs(qd) > limits.velocity * (1 + 1e-9)) or np.any(
            np.abs(qdd) > limits.acceleration * (1 + 1e-9)
        ) or np.any(jerk > limits.jerk * (1 + 1e-6)):  # fmt: skip
            return False
        if limits.lower is not None and (np.any(q < limits.lower - 1e-9)
                                         or np.any(q > limits.upper + 1e-9)):  # fmt: skip
            return False
    return True


PAIRS_NEVER_ALONE = 10**6
"""``PAIRS_ALONE`` beyond any set's size: the one-via search runs beside the pair steps."""
_BESIDE = {"PAIRS_ALONE": PAIRS_NEVER_ALONE}
WIDER = (
    {**_BESIDE, "GRIDS": ((9, 5),)}, {**_BESIDE, "GRIDS": ((7, 3),)},
    {**_BESIDE, "GRIDS": ((9, 5), (7, 3), (5, 5))},
    {**_BESIDE, "STARTS": 8, "FRACTIONS": (0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 2.0)},
    {**_BESIDE, "FINISHED": 5},
    {"PAIR_ROUNDS": 10, "ROUND_ZOOMS": (0.25, 0.08, 0.03)}, {"pairs.ZOOM_GRID": (7, 7)},
)  # fmt: skip
"""The wider search's settings of ``dhkin.traj._fastest_search`` (``pairs.``: of
``dhkin.traj._fastest_pairs``), one run each: the one-via search beside the pair steps at every
size (``PAIRS_ALONE`` past any set's size) with other grids, more starts, more of them finished;
the pair steps with more rounds, or on finer grids."""


def wider_search(w: np.ndarray, limits, restarted: float | None = None) -> float:  # type: ignore[no-untyped-def]
    """The shortest plan [s] of ``fastest_plan`` run again with each of :data:`WIDER`'s search
    settings and with four restarts: not independent of the planner, but the minima its own
    variants find, which the default settings should not miss by much. ``restarted``: the
    duration [s] of the plan with four restarts where the caller has it (not planned again)."""
    import dhkin.traj._fastest_pairs as pairs
    import dhkin.traj._fastest_search as search

    best = np.inf
    for wider in WIDER:
        settings = [(pairs, name[6:], value) if name.startswith("pairs.") else (search, name, value)
                    for name, value in wider.items()]  # fmt: skip
        if "PAIRS_ALONE" in wider:  # the one-via search at four waypoints as beyond
            settings += [(search, f"{name}_FOUR", wider.get(name, getattr(search, name)))
                         for name in ("STARTS", "GRIDS", "FINISHED")]  # fmt: skip
        saved = [(module, attr, getattr(module, attr)) for module, attr, _ in settings]
        try:
            for module, attr, value in settings:
                setattr(module, attr, value)
            best = min(best, fastest_plan(w, limits).duration)
        finally:
            for module, attr, value in saved:
                setattr(module, attr, value)
    if restarted is None:  # not planned by the caller already
        restarted = fastest_plan(w, limits, restarts=4).duration
    return min(best, restarted)


def _restarted(plan, restarts: int | None) -> float | None:  # type: ignore[no-untyped-def]
    """The duration [s] of ``plan`` if it is the wider search's own run with four restarts
    (``restarts`` 4: the same deterministic plan, not planned twice), else None."""
    return plan.duration if restarts == 4 else None


def _cost_columns(ratios: list[float], times: list[float], specs: tuple[str, str],
                  evals: list[int], joint_evals: list[int]) -> str:  # fmt: skip
    """The table columns the benchmark's comparisons share: how many of the ``ratios`` to the
    best known are within 0.2 %, the median and largest of ``times`` (formatted by ``specs``),
    and the median segment plans and joint plans."""
    within = sum(r <= 1.002 for r in ratios)
    return (f"{within:>6d} of {len(ratios):<3d} {statistics.median(times):{specs[0]}} "
            f"{max(times):{specs[1]}} {statistics.median(evals):14.0f} "
            f"{statistics.median(joint_evals):12.0f}")  # fmt: skip


def checked_plan(w: np.ndarray, limits, restarts: int | None, runs: int = 1):  # type: ignore[no-untyped-def]
    """``fastest_plan(w, limits, restarts=restarts)`` and its least planning time [s] over
    ``runs`` runs, after its exact check and its certificate (lower bound ≤ duration ≤ stop at
    vias) are asserted."""
    seconds = []
    for _ in range(runs):
        started = time.perf_counter()
        plan = fastest_plan(w, limits, restarts=restarts)
        seconds.append(time.perf_counter() - started)
    assert check(plan.trajectory, limits).ok
    assert plan.lower_bound <= plan.duration <= plan.stop_duration * (1 + 1e-12)
    return plan, min(seconds)


def global_search_section(robot: dhkin.Robot, quick: bool, restarts: int | None = None) -> None:
    limits = robot.limits()
    n = robot.n
    sets_per_size = 5 if quick else 20
    budget = {4: 6_000, 6: 4_000, 10: 2_500} if quick else {4: 30_000, 6: 20_000, 10: 8_000}
    asked = "its default" if restarts is None else restarts
    print(f"\nfastest_plan (restarts={asked}) against an independent global search "
          "(differential evolution over the via states, ruckig segments, best candidate sampled "
          "at 2 kHz)")  # fmt: skip
    w5 = np.radians(TABLE5_DEG)
    plan = fastest_plan(w5, limits, restarts=restarts)
    ref, _, _, ok = independent_search(w5, limits, budget[4] * 2)
    print(f"  Table 5: fastest_plan {plan.duration:.4f} s ({plan.planning_time * 1e3:.0f} ms, "
          f"{plan.evaluations} segment plans, {plan.joint_evaluations} joint plans); "
          f"independent search {ref:.4f} s"
          f"{'' if ok else ' (fails sampling)'}; ratio {plan.duration / ref:.4f}; wider search "
          f"{wider_search(w5, limits, _restarted(plan, restarts)):.4f} s; lower bound "
          f"{plan.lower_bound:.4f} s, stop at vias {plan.stop_duration:.4f} s")  # fmt: skip
    rng = np.random.default_rng(20_240)
    lo, hi = robot.lower, robot.upper
    print(f"\n  {sets_per_size} random sets a size (6 joints, seed 20240)")
    print(f"  {'k':>3s} {'ratio to search: min':>21s} {'median':>8s} {'max':>8s} "
          f"{'to best known: max':>19s} {'within 0.2 %':>13s} {'plan ms: median':>16s} "
          f"{'max':>7s} "
          f"{'segment plans':>14s} {'joint plans':>12s} {'gap to bound':>13s} "
          f"{'search s':>9s}")  # fmt: skip
    for k in (4, 6, 10):
        ratios, best_ratios, ms, evals, gaps, search_s = [], [], [], [], [], []
        joint_evals: list[int] = []
        for _ in range(sets_per_size):
            w = np.clip(rng.uniform(0.6 * lo + 0.4 * hi - 0.5, 0.4 * lo + 0.6 * hi + 0.5,
                                    size=(k, n)), lo, hi)  # fmt: skip
            # the least of three runs: the same plan, the machine's noise
            plan, seconds = checked_plan(w, limits, restarts, runs=3)
            ms.append(seconds * 1e3)
            started = time.perf_counter()
            ref, _, _, ok = independent_search(w, limits, budget[k])
            search_s.append(time.perf_counter() - started)
            ratios.append(plan.duration / ref)
            wider = wider_search(w, limits, _restarted(plan, restarts))
            best = min(plan.duration, ref, wider) if ok else plan.duration
            best_ratios.append(plan.duration / best)
            evals.append(plan.evaluations)
            joint_evals.append(plan.joint_evaluations)
            gaps.append(plan.gap)
        print(f"  {k:3d} {min(ratios):21.4f} {statistics.median(ratios):8.4f} {max(ratios):8.4f} "
              f"{max(best_ratios):19.4f} "
              f"{_cost_columns(best_ratios, ms, ('16.1f', '7.1f'), evals, joint_evals)} "
              f"{statistics.median(gaps):13.3f} "
              f"{statistics.median(search_s):9.1f}", flush=True)  # fmt: skip
    print("  (ratio < 1: fastest_plan shorter than the search; best known: the shortest of the "
          "plan, the search if it passes its check, and the wider search (fastest_plan with "
          "other grids, more starts, more finished, more pair rounds, finer pair grids, four "
          "restarts); within 0.2 %: sets whose "
          "plan is within 0.2 % of the best known; gap: duration / lower bound - 1, "
          "median)")  # fmt: skip
    many_waypoints_section(robot, quick, restarts)


def many_waypoints_section(robot: dhkin.Robot, quick: bool,
                           restarts: int | None = None) -> None:  # fmt: skip
    """``fastest_plan`` on random sets of 20 and 50 waypoints against the wider search alone:
    differential evolution over 2 × 6 × 48 via coordinates does not converge in any budget worth
    running, so this best known is the planner's own variants (not independent)."""
    limits = robot.limits()
    sizes, sets_per_size = ((20,), 2) if quick else ((20, 50), 4)
    rng = np.random.default_rng(20_241)
    lo, hi = robot.lower, robot.upper
    print(f"\n  {sets_per_size} random sets of {' and '.join(map(str, sizes))} waypoints "
          "(seed 20241), against the wider search alone")  # fmt: skip
    print(f"  {'k':>3s} {'to best known: median':>22s} {'max':>8s} {'within 0.2 %':>13s} "
          f"{'plan s: median':>15s} {'max':>6s} {'segment plans':>14s} {'joint plans':>12s} "
          f"{'wider s':>8s}")  # fmt: skip
    for k in sizes:
        ratios, seconds, evals, joint_evals, wider_s = [], [], [], [], []
        for _ in range(sets_per_size):
            w = np.clip(rng.uniform(0.6 * lo + 0.4 * hi - 0.5, 0.4 * lo + 0.6 * hi + 0.5,
                                    size=(k, robot.n)), lo, hi)  # fmt: skip
            plan, planned_s = checked_plan(w, limits, restarts)
            seconds.append(planned_s)
            started = time.perf_counter()
            best = min(plan.duration, wider_search(w, limits, _restarted(plan, restarts)))
            wider_s.append(time.perf_counter() - started)
            ratios.append(plan.duration / best)
            evals.append(plan.evaluations)
            joint_evals.append(plan.joint_evaluations)
        print(f"  {k:3d} {statistics.median(ratios):22.4f} {max(ratios):8.4f} "
              f"{_cost_columns(ratios, seconds, ('15.2f', '6.2f'), evals, joint_evals)} "
              f"{statistics.median(wider_s):8.1f}", flush=True)  # fmt: skip


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer sets, a smaller search")
    parser.add_argument("--fastest-only", action="store_true",
                        help="only fastest_plan against the independent search")  # fmt: skip
    parser.add_argument("--restarts", type=int, default=None,
                        help="fastest_plan's restarts in that comparison (default: its own "
                        "default)")  # fmt: skip
    args = parser.parse_args()
    if not args.fastest_only:
        main()
    global_search_section(dhkin.load("m710ic50_paper"), args.quick, args.restarts)
