"""The fastest jerk-limited motion through waypoints, against ruckig, sampling and the boundary
conditions (not against its own outputs)."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from ruckig import InputParameter, Result, Ruckig, RuckigError
from ruckig import Trajectory as RuckigTrajectory

import dhkin
from conftest import run_cli
from dhkin.errors import InvalidInputError
from dhkin.limits import POSITION_TOL, JointLimits
from dhkin.paper import TABLE5_DEG
from dhkin.traj import (
    FastestPlan,
    Trajectory,
    check,
    fastest_plan,
    fastest_through,
    stop_at_vias,
)
from dhkin.traj.compare import compare_methods
from dhkin.traj.timing import time_optimal_353

PAPER_ROBOT = "m710ic50_paper"
REFERENCE_GLOBAL_SEARCH = 1.85  # [s] Table 5, a slow global search over via states (ruckig)
BEST_KNOWN_TABLE5 = 1.8479  # [s] Table 5, the shortest plan known (ruckig segments, checked)


@pytest.fixture(scope="module")
def paper_limits() -> JointLimits:
    return dhkin.load(PAPER_ROBOT).limits()


@pytest.fixture(scope="module")
def table5_plan(paper_limits: JointLimits):  # type: ignore[no-untyped-def]
    return fastest_plan(np.radians(TABLE5_DEG), paper_limits)


def ruckig_segment(q0, v0, a0, q1, v1, a1, limits: JointLimits) -> RuckigTrajectory:  # type: ignore[no-untyped-def]
    """ruckig's own segment between two states, planned here independently of the package."""
    n = len(q0)
    inp = InputParameter(n)
    inp.max_velocity, inp.max_acceleration = limits.velocity.tolist(), limits.acceleration.tolist()
    inp.max_jerk = limits.jerk.tolist()
    inp.current_position, inp.current_velocity = list(q0), list(v0)
    inp.current_acceleration = list(a0)
    inp.target_position, inp.target_velocity, inp.target_acceleration = list(q1), list(v1), list(a1)
    out = RuckigTrajectory(n)
    assert Ruckig(n).calculate(inp, out) in (Result.Working, Result.Finished)
    return out


def ruckig_stop_duration(w: np.ndarray, limits: JointLimits) -> float:
    zero = np.zeros(w.shape[1])
    return sum(
        ruckig_segment(a, zero, zero, b, zero, zero, limits).duration
        for a, b in itertools.pairwise(w)
    )


def assert_boundary_and_continuity(traj: Trajectory, w: np.ndarray, ends: np.ndarray) -> None:
    # through every waypoint at the segment ends, at rest at both ends
    np.testing.assert_allclose(traj.evaluate(np.clip(ends, 0, traj.duration)), w, atol=1e-9, rtol=0)
    for t in (0.0, traj.duration):
        _q, v, a = traj.state(t)
        np.testing.assert_allclose(v, 0.0, atol=1e-9)
        np.testing.assert_allclose(a, 0.0, atol=1e-9)
    # position, velocity and acceleration continuous at every breakpoint (left vs right limits)
    c, h = traj.coefficients, traj.durations
    for order in range(3):
        d = traj.derivative_coefficients(order)
        left = np.einsum("mi,min->mn", h[:-1, None] ** np.arange(6), d[:-1])
        right = d[1:, 0]
        scale = max(1.0, float(np.abs(right).max()))
        assert np.abs(left - right).max() < 1e-9 * scale, order
    assert c.shape[1] == 6 and np.all(c[:, 4:] == 0)  # cubic pieces: the jerk is piecewise constant


def test_table5_beats_stop_at_vias_and_the_time_optimal_353(
    table5_plan, paper_limits: JointLimits
) -> None:  # type: ignore[no-untyped-def]
    w = np.radians(TABLE5_DEG)
    traj = table5_plan.trajectory
    assert traj.method == "fastest"
    stop = ruckig_stop_duration(w, paper_limits)  # independent: ruckig directly
    t353 = time_optimal_353(w, paper_limits)
    assert stop == pytest.approx(2.784, abs=1e-3)
    assert table5_plan.stop_duration == pytest.approx(stop, rel=1e-12)
    assert traj.duration < 0.7 * stop and traj.duration < 0.5 * t353.duration
    # within 1 % of the slow global search over the via states
    assert traj.duration < 1.01 * REFERENCE_GLOBAL_SEARCH
    assert check(traj, paper_limits).ok


def test_table5_is_within_half_a_percent_of_the_best_plan_known(table5_plan) -> None:  # type: ignore[no-untyped-def]
    assert table5_plan.duration < 1.005 * BEST_KNOWN_TABLE5


def test_table5_certificate_brackets_the_plan(table5_plan, paper_limits: JointLimits) -> None:  # type: ignore[no-untyped-def]
    """The lower bound is below the plan and close to it; the bound of each inner segment is at
    least its longest joint distance over the joint's speed limit (computed here)."""
    w = np.radians(TABLE5_DEG)
    assert table5_plan.lower_bound <= table5_plan.duration <= table5_plan.stop_duration
    assert table5_plan.lower_bound == pytest.approx(1.774, abs=1e-3)
    cruise = (np.abs(np.diff(w, axis=0)) / paper_limits.velocity).max(axis=1).sum()
    assert table5_plan.lower_bound >= cruise
    assert 0 < table5_plan.gap == pytest.approx(table5_plan.duration / 1.774 - 1, abs=1e-3)


@pytest.mark.parametrize("halves", [1, 2])
def test_the_bounds_least_times_invert_the_reach_from_below(halves: int) -> None:
    """The least time of each joint's distance (the certificate's pieces) is ``F``'s inverse
    from below: ``halves · F(T / halves)`` falls short of the distance, and 1e-9 longer does
    not (on limits and distances over six decades each); at limits and distances over the whole
    float range it is still short of the distance wherever it is finite and positive (0, no
    bound, where ``F`` itself overflows), and 0 for no distance."""
    from dhkin.traj._fastest_bound import _least_time, _reach

    rng = np.random.default_rng(5 + halves)
    m = 20_000
    V, A, J = (10 ** rng.uniform(lo, lo + 6, m) for lo in (-3, -3, -2))
    D = 10 ** rng.uniform(-6, 3, m)
    T = _least_time(D, V, A, J, halves)
    assert np.all(halves * _reach(T / halves, V, A, J) < D)
    assert np.all(halves * _reach(T * (1 + 1e-9) / halves, V, A, J) >= D)
    V, A, J, D = (10 ** rng.uniform(-300, 300, m) for _ in range(4))
    D[:50] = 0.0
    with np.errstate(all="ignore"):
        T = _least_time(D, V, A, J, halves)
        reached = halves * _reach(T / halves, V, A, J)
    assert np.all(T[:50] == 0.0) and not np.any(np.isnan(T)) and np.all(T >= 0)
    # 0 s (no bound) where F itself overflows into NaN, else short of the distance
    sure = np.isfinite(T) & (T > 0)
    assert sure.sum() > 5_000  # not vacuous: about half the rows are finite, positive bounds
    assert np.all(reached[sure] < D[sure])


@pytest.mark.parametrize("distance", [1e-3, 0.05, 0.3, 1.0, 3.0, 10.0])
def test_the_lower_bound_is_below_ruckig_s_optimum_from_rest_to_rest(
    distance: float, paper_limits: JointLimits
) -> None:
    """Two waypoints: ruckig's rest-to-rest motion is the shortest there is (per joint, and the
    synchronised one lasts the slowest joint's); the bound is below it, and close for a long
    move (cruising dominates)."""
    limits = JointLimits.create(paper_limits.velocity, paper_limits.acceleration,
                                paper_limits.jerk)  # no range: long moves too  # fmt: skip
    w = np.zeros((2, 6))
    w[1] = distance * np.array([1.0, -0.7, 0.4, 1.3, -0.2, 2.0])
    plan = fastest_plan(w, limits)
    exact = ruckig_stop_duration(w, limits)
    assert plan.lower_bound <= exact
    if distance >= 3.0:
        assert plan.lower_bound > 0.99 * exact


def test_the_same_input_gives_the_same_plan(paper_limits: JointLimits) -> None:
    w = np.radians(TABLE5_DEG)
    a, b = fastest_plan(w, paper_limits), fastest_plan(w, paper_limits)
    np.testing.assert_array_equal(a.trajectory.breakpoints, b.trajectory.breakpoints)
    np.testing.assert_array_equal(a.trajectory.coefficients, b.trajectory.coefficients)
    assert a.evaluations == b.evaluations
    assert a.joint_evaluations == b.joint_evaluations > 0


def test_table5_boundary_conditions_and_continuity(table5_plan) -> None:  # type: ignore[no-untyped-def]
    ends = np.concatenate([[0.0], np.cumsum(table5_plan.segment_durations)])
    assert_boundary_and_continuity(table5_plan.trajectory, np.radians(TABLE5_DEG), ends)


def test_table5_segments_are_ruckig_s_between_the_reported_via_states(
    table5_plan, paper_limits: JointLimits
) -> None:  # type: ignore[no-untyped-def]
    """The exact cubic pieces reproduce ruckig's own evaluation of each segment."""
    w = np.radians(TABLE5_DEG)
    V, A, traj = table5_plan.via_velocity, table5_plan.via_acceleration, table5_plan.trajectory
    t0 = 0.0
    for i in range(len(w) - 1):
        seg = ruckig_segment(w[i], V[i], A[i], w[i + 1], V[i + 1], A[i + 1], paper_limits)
        assert seg.duration == pytest.approx(table5_plan.segment_durations[i], abs=1e-12)
        for tau in np.linspace(0.0, seg.duration, 97):
            p, v, a = (np.array(x) for x in seg.at_time(tau))
            q, qd, qdd = traj.state(min(t0 + tau, traj.duration))
            np.testing.assert_allclose(q, p, atol=1e-9)
            np.testing.assert_allclose(qd, v, atol=1e-8)
            np.testing.assert_allclose(qdd, a, atol=1e-7)
        t0 += seg.duration


def test_table5_dense_sampling_agrees_with_the_exact_check(
    table5_plan, paper_limits: JointLimits
) -> None:  # type: ignore[no-untyped-def]
    s = table5_plan.trajectory.sample_at_rate(20_000.0)
    assert np.abs(s.qd).max(axis=0).max() > 0
    for values, limit in ((s.qd, paper_limits.velocity), (s.qdd, paper_limits.acceleration),
                          (s.qddd, paper_limits.jerk)):  # fmt: skip
        assert np.all(np.abs(values).max(axis=0) <= limit * (1 + 1e-9))
    # J6 ends on its upper limit (360°): inside within the one range tolerance
    assert np.all(s.q >= paper_limits.lower - POSITION_TOL)
    assert np.all(s.q <= paper_limits.upper + POSITION_TOL)
    # some limit is reached: the motion is at the limits, not merely within them
    worst = max(np.abs(s.qdd).max(axis=0) / paper_limits.acceleration)
    assert worst > 0.999


def test_table5_is_a_local_optimum_against_random_via_perturbations(
    table5_plan, paper_limits: JointLimits
) -> None:  # type: ignore[no-untyped-def]
    """No nearby via state (inside the feasible set) is shorter by more than 0.5 %, measured with
    ruckig directly."""
    w = np.radians(TABLE5_DEG)
    vmax, amax, jmax = paper_limits.velocity, paper_limits.acceleration, paper_limits.jerk
    rng = np.random.default_rng(7)
    best = table5_plan.duration
    checked = 0
    for _ in range(40):
        V = table5_plan.via_velocity.copy()
        A = table5_plan.via_acceleration.copy()
        V[1:-1] += rng.normal(0, 0.03, V[1:-1].shape) * vmax
        A[1:-1] += rng.normal(0, 0.03, A[1:-1].shape) * amax
        A = np.clip(A, -amax, amax)
        cap = vmax - A * A / (2 * jmax)
        if np.any(cap <= 0):
            continue
        V = np.clip(V, -cap, cap)
        try:
            total = sum(
                ruckig_segment(
                    w[i], V[i], A[i], w[i + 1], V[i + 1], A[i + 1], paper_limits
                ).duration
                for i in range(len(w) - 1)
            )
        except RuckigError:  # a state ruckig cannot plan from: not a shorter motion
            continue
        checked += 1
        assert total > 0.995 * best
    assert checked >= 20


@settings(max_examples=25, deadline=None, derandomize=True)
@given(
    k=st.integers(2, 6),
    n=st.integers(1, 3),
    seed=st.integers(0, 2**32 - 1),
)
def test_random_waypoints_pass_every_condition(k: int, n: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    w = rng.uniform(-2.0, 2.0, size=(k, n))
    if rng.random() < 0.3 and k > 2:
        w[1] = w[0]  # a repeated waypoint
    if np.all(w == w[0]):
        w[-1] += 0.5
    limits = JointLimits.create(
        rng.uniform(0.5, 3.0, n), rng.uniform(1.0, 10.0, n), rng.uniform(5.0, 100.0, n),
        np.full(n, -2.2), np.full(n, 2.2),
    )  # fmt: skip
    plan = fastest_plan(w, limits)
    assert check(plan.trajectory, limits).ok
    ends = np.concatenate([[0.0], np.cumsum(plan.segment_durations)])
    assert_boundary_and_continuity(plan.trajectory, w, ends)
    assert plan.duration <= ruckig_stop_duration(w, limits) * (1 + 1e-12)


@pytest.mark.parametrize("search_sees_the_range", [True, False])
def test_a_via_next_to_the_range_end_stays_inside(
    search_sees_the_range: bool, monkeypatch: pytest.MonkeyPatch
) -> None:
    """J1 passes a via just short of its range end fast; the segment after it is long (J2 moves
    far), and ruckig's synchronised profile would carry J1 past the end. The search keeps no
    segment that leaves the range, so it needs no repair; blind to the range, its plan fails the
    exact check, which finds it, and the via's state is shrunk towards rest until the plan stays
    inside."""
    from dhkin.traj._fastest_engine import SegmentEngine

    if not search_sees_the_range:
        monkeypatch.setattr(SegmentEngine, "leaves_range", lambda self, q0, q1: False)
    limits = JointLimits.create([2.0, 1.0], [5.0, 2.0], [50.0, 20.0], [-1.0, -5.0], [1.0, 15.0])
    w = np.array([[-1.0, 0.0], [0.98, 0.5], [1.0, 10.0]])
    plan = fastest_plan(w, limits)
    if search_sees_the_range:
        assert plan.repairs == 0
    else:
        assert plan.repairs >= 1
    assert check(plan.trajectory, limits).ok
    s = plan.trajectory.sample_at_rate(20_000.0)
    assert s.q[:, 0].max() <= 1.0 + 1e-9
    assert plan.duration <= ruckig_stop_duration(w, limits) * (1 + 1e-12)


def test_the_range_check_of_a_segment_agrees_with_dense_sampling(paper_limits: JointLimits) -> None:
    """The segment engine's range check against ruckig's own evaluation sampled at 20 kHz, on
    random via states next to the range ends (ruckig's reported position extrema miss some
    excursions, so the check computes its own)."""
    from dhkin.traj._fastest_engine import SegmentEngine

    engine = SegmentEngine(paper_limits)
    lo, hi = paper_limits.lower, paper_limits.upper
    vmax, amax, jmax = paper_limits.velocity, paper_limits.acceleration, paper_limits.jerk
    rng = np.random.default_rng(3)
    outside = inside = 0
    for _ in range(150):
        q0, q1 = (lo + rng.uniform(0.02, 0.98, 6) * (hi - lo) for _ in range(2))
        a0, a1 = (rng.uniform(-0.9, 0.9, 6) * np.minimum(amax, np.sqrt(2 * jmax * vmax))
                  for _ in range(2))  # fmt: skip
        v0, v1 = (rng.uniform(-0.9, 0.9, 6) * (vmax - a * a / (2 * jmax)) for a in (a0, a1))
        T = engine.plan(q0, v0, a0, q1, v1, a1)
        if not np.isfinite(T):
            continue
        leaves = engine.leaves_range(q0.tolist(), q1.tolist())
        margin = POSITION_TOL / 4  # the engine's: inside the exact check's tolerance
        # the 20 kHz grid, evaluated by ruckig where it can matter: every 10th sample, then all
        # samples within 10 of one that is within 2·v_max·(10 samples) of a range end (a joint
        # moves less than that between a sample and its nearest tenth: no sample beyond the
        # thresholds below is left out)
        grid = np.linspace(0.0, T, int(T * 20_000) + 2)
        coarse = np.unique(np.append(np.arange(0, len(grid), 10), len(grid) - 1))
        qc = np.array([engine.out.at_time(t)[0] for t in grid[coarse]])
        reach = 2.0 * vmax * 10 * (grid[1] - grid[0]) + margin + 1e-6
        near = coarse[((qc > hi - reach) | (qc < lo + reach)).any(axis=1)]
        fine = np.unique(np.clip((near[:, None] + np.arange(-10, 11)).ravel(), 0, len(grid) - 1))
        q = np.vstack([qc, np.array([engine.out.at_time(t)[0] for t in grid[fine]]).reshape(-1, 6)])
        sampled = bool(np.any(q < lo - margin) or np.any(q > hi + margin))
        if sampled:  # never misses an excursion
            assert leaves
        if leaves:  # nor sees one that is not there (samples 50 us apart: within 1e-6 rad)
            assert np.any(q < lo - margin + 1e-6) or np.any(q > hi + margin - 1e-6)
        outside += leaves
        inside += not leaves
    assert outside >= 10 and inside >= 10


# A segment of the M-710iC/50 between two via states a search once kept (positions [rad],
# velocities [rad/s], accelerations [rad/s²] at each end): J6 enters on the edge of its feasible
# set, |v| + a²/(2 j_max) = v_max, and ruckig stretches it to the slower joints' duration
_EDGE_SEGMENT = (
    [-0.6218913749263023, 0.3130028438131375, 0.6511020610706173, -0.08281646024469658,
     0.6009637227405127, 1.0130187773084582],
    [-0.8151233016382456, -0.10765545338443307, -0.16479406962720694, 0.0864712468743958,
     -3.6160805875088022, -5.428684101525179],
    [7.635815469839375, -7.442962659634019, 3.0012334084970234, -2.9682528215904633,
     -1.2092881865738925, -15.417075223714233],
    [0.41901093545088675, 0.547451976294381, 0.9855072518199823, 0.4224181141257724,
     -0.928959187946515, -1.0702055678163527],
    [2.973539260426425, 0.8371125658353855, -0.7649199026097574, 0.9036247535020071,
     0.13078648279158786, 1.6638125726190263],
    [-3.5124751161261374, 7.406741005744168, -0.3054326187936009, 3.872449273989916,
     -1.636246172108399, 15.489797095959823],
)  # fmt: skip


def _sampled_speed(engine, rate: float = 20_000.0) -> np.ndarray:  # type: ignore[no-untyped-def]
    """``(n,)`` [rad/s] each joint's largest speed in the engine's last segment, by ruckig's own
    evaluation at ``rate`` [Hz]."""
    T = float(engine.out.duration)
    grid = np.linspace(0.0, T, int(T * rate) + 2)
    return np.abs(np.array([engine.out.at_time(t)[1] for t in grid])).max(axis=0)


def test_ruckig_s_synchronised_profile_can_pass_the_velocity_limit_and_the_search_sees_it(
    paper_limits: JointLimits,
) -> None:
    """From a via state on the edge of its feasible set, ruckig's time-synchronised profile runs
    J6's first phase at less than its jerk limit, and its velocity passes ``v_max`` by 0.37 %
    before the acceleration turns (ruckig's own samples at 20 kHz). The segment engine's
    velocity check finds it, so the search keeps no such segment: a plan through it failed the
    exact check and was shrunk towards rest, 5 to 6 % longer."""
    from dhkin.traj._fastest_engine import SegmentEngine

    engine = SegmentEngine(paper_limits)
    q0, v0, a0, q1, v1, a1 = (np.array(x) for x in _EDGE_SEGMENT)
    vmax, jmax = paper_limits.velocity, paper_limits.jerk
    assert abs(v0[5]) + a0[5] ** 2 / (2 * jmax[5]) == pytest.approx(vmax[5], rel=1e-9)
    assert np.isfinite(engine.plan(q0, v0, a0, q1, v1, a1))
    speed = _sampled_speed(engine)
    assert speed[5] > vmax[5] * 1.003  # ruckig's plan itself passes the limit
    assert np.all(speed[:5] <= vmax[:5] * (1 + 1e-12))
    assert engine.exceeds_velocity()
    assert engine.fails_check(q0.tolist(), q1.tolist())
    assert not engine.leaves_range(q0.tolist(), q1.tolist())  # it is the velocity, not the range


def _exact_speed(engine) -> np.ndarray:  # type: ignore[no-untyped-def]
    """``(n,)`` [rad/s] each joint's largest speed in the engine's last segment, in closed form
    from its cubic pieces (what the plan's exact check reads): at each piece's ends and where
    its acceleration crosses zero."""
    cuts, c = engine.pieces()
    h = np.diff(cuts)[:, None]
    c1, c2, c3 = c[:, 1], c[:, 2], c[:, 3]
    with np.errstate(divide="ignore", invalid="ignore"):
        tau = np.clip(np.where(c3 != 0, -c2 / (3 * c3), 0.0), 0.0, h)
    ends = [c1, c1 + 2 * c2 * h + 3 * c3 * h * h, c1 + 2 * c2 * tau + 3 * c3 * tau * tau]
    return np.abs(np.array(ends)).max(axis=(0, 1))


def test_the_velocity_check_of_a_segment_agrees_with_the_exact_check_and_sampling(
    paper_limits: JointLimits,
) -> None:
    """The segment engine's velocity check against the largest speed of the segment's cubic
    pieces in closed form (what the plan's exact check reads) and ruckig's own evaluation sampled
    at 20 kHz, on random perturbations of the segment above: the targets moved, J6's entry
    acceleration scaled and its velocity put on the edge of the feasible set, at the search's
    margin inside it, or 1 % inside (about a third of them pass the limit)."""
    from dhkin.traj._fastest_engine import SegmentEngine

    engine = SegmentEngine(paper_limits)
    vmax, jmax = paper_limits.velocity, paper_limits.jerk
    rng = np.random.default_rng(5)
    passed = kept = 0
    for _ in range(150):
        q0, v0, a0, q1, v1, a1 = (np.array(x) for x in _EDGE_SEGMENT)
        q1 = q1 + rng.normal(0.0, 0.05, 6)
        a0[5] *= rng.uniform(0.8, 1.0)
        edge = rng.choice([1.0, 1.0 - 1e-9, 0.99])
        v0[5] = np.sign(v0[5]) * edge * (vmax[5] - a0[5] ** 2 / (2 * jmax[5]))
        if not np.isfinite(engine.plan(q0, v0, a0, q1, v1, a1)):
            continue
        exceeds = engine.exceeds_velocity()
        exact = _exact_speed(engine) / vmax - 1.0  # relative excess
        sampled = _sampled_speed(engine) / vmax - 1.0
        # the check is the exact check's, a little stricter (its margin is 2.5e-10)
        if np.any(exact > 5e-10):
            assert exceeds
        if np.all(exact <= 1e-10):
            assert not exceeds
        # samples 50 us apart miss a peak by at most j dt² / 8 (below 1e-7 of v_max here)
        assert np.all(sampled <= exact + 1e-12) and np.all(exact <= sampled + 1e-7)
        passed += bool(np.any(exact > 1e-6))
        kept += bool(np.all(exact <= 0.0))
    assert passed >= 20 and kept >= 20


def test_the_velocity_check_reads_only_the_phases_of_the_last_plan(
    paper_limits: JointLimits,
) -> None:
    """Ruckig reuses its output: a brake of one phase after a plan with a brake of two leaves the
    unused second phase's velocity from the earlier plan (here 2.9 v_max). The check reads only
    the phases that last, and says what a fresh engine says: the plan stays within the limit."""
    from dhkin.traj._fastest_engine import SegmentEngine

    engine, fresh = SegmentEngine(paper_limits), SegmentEngine(paper_limits)
    vmax, amax = paper_limits.velocity, paper_limits.acceleration
    q0, q1, zero = np.zeros(6), np.full(6, 0.5), np.zeros(6)
    fast = zero.copy()
    fast[0] = -3.0 * vmax[0]  # far outside: a brake of two phases
    engine.plan(q0, fast, zero, q1, zero, zero)
    brake = engine.out.profiles[0][0].brake
    assert brake.t[0] > 0 and brake.t[1] > 0
    pushed = zero.copy()
    pushed[0] = 1.05 * amax[0]  # above a_max at rest: a brake of one phase
    for e in (engine, fresh):
        assert np.isfinite(e.plan(q0, zero, pushed, q1, zero, zero))
    brake = engine.out.profiles[0][0].brake
    assert brake.t[0] > 0 and brake.t[1] == 0 and abs(brake.v[1]) > 2.0 * vmax[0]  # stale
    assert np.all(_sampled_speed(engine) <= vmax)
    assert not engine.exceeds_velocity()
    assert not fresh.exceeds_velocity()


_SWEEP = np.radians([[0.0] * 6, [10.0] * 6, [20.0] * 6, [30.0] * 6, [40.0] * 6])


@pytest.fixture(scope="module")
def sweep_plan(paper_limits: JointLimits) -> FastestPlan:
    """The fastest plan through the five distinct points of a straight sweep, planned once for
    every case below."""
    return fastest_plan(_SWEEP, paper_limits)


@pytest.mark.parametrize("where", ["middle", "start", "end", "three times"])
def test_a_repeated_waypoint_is_passed_once_not_stopped_at(
    where: str, paper_limits: JointLimits, sweep_plan: FastestPlan
) -> None:
    """Two equal consecutive waypoints are one point passed once: the plan is the one without
    the repeat. It used to stop there (on a straight sweep: 1.079 s instead of 0.783 s), as if
    the zero-length segment between them had to be travelled from rest to rest."""
    at = {"middle": [2], "start": [0], "end": [4], "three times": [2, 2]}[where]
    w = np.insert(_SWEEP, at, _SWEEP[at], axis=0)
    plan = fastest_plan(w, paper_limits)
    once = sweep_plan
    np.testing.assert_array_equal(plan.trajectory.breakpoints, once.trajectory.breakpoints)
    np.testing.assert_array_equal(plan.trajectory.coefficients, once.trajectory.coefficients)
    repeats = [i for i in range(1, len(w)) if np.array_equal(w[i], w[i - 1])]
    assert plan.repeated == tuple(repeats)
    # independently: within the limits, through every waypoint at the reported times (the
    # repeat at the same instant as its twin), continuous, at rest at both ends
    assert check(plan.trajectory, paper_limits).ok
    ends = np.concatenate([[0.0], np.cumsum(plan.segment_durations)])
    assert_boundary_and_continuity(plan.trajectory, w, ends)
    for i in repeats:
        assert plan.segment_durations[i - 1] == 0.0
        np.testing.assert_array_equal(plan.via_velocity[i], plan.via_velocity[i - 1])
        if 1 < i < len(w) - 1:  # a repeat of an inner via is passed moving, as the via is
            _, v, _ = plan.trajectory.state(ends[i])
            np.testing.assert_allclose(v, plan.via_velocity[i], atol=1e-9)
            assert np.abs(v).min() > 0.5  # [rad/s] not a stop
    assert plan.duration < stop_at_vias(w, paper_limits).duration


def test_two_waypoints_are_ruckig_s_rest_to_rest_motion(paper_limits: JointLimits) -> None:
    w = np.radians([[0, 90, 0, 0, 90, 0], [30, 60, 10, -40, 20, 90]])
    traj = fastest_through(w, paper_limits)
    assert traj.duration == pytest.approx(ruckig_stop_duration(w, paper_limits), rel=1e-12)
    assert stop_at_vias(w, paper_limits).duration == pytest.approx(traj.duration, rel=1e-12)


def test_the_exact_trajectory_survives_json(table5_plan, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    traj = table5_plan.trajectory
    back = Trajectory.from_dict(traj.to_dict())
    t = np.linspace(0, traj.duration, 333)
    np.testing.assert_array_equal(back.evaluate(t, 1), traj.evaluate(t, 1))
    path = traj.to_csv(tmp_path / "fastest.csv", rate=100.0)
    assert path.read_text().startswith("t [s],q1 position [rad]")


def test_compare_methods_lists_it_beside_the_time_optimal_353(paper_limits: JointLimits) -> None:
    result = compare_methods(np.radians(TABLE5_DEG), 2.0, paper_limits)
    assert set(result.scaled) >= {"cubic", "quintic", "hybrid_353", "time_optimal_353", "fastest"}
    assert result.scaled["fastest"].duration < result.scaled["time_optimal_353"].duration
    assert ("fastest", "scaled") in result.metrics
    assert min(result.metrics[("fastest", "scaled")].continuity) >= 2


def test_without_a_jerk_limit_compare_leaves_it_out() -> None:
    limits = JointLimits.create(1.0, 2.0, None, n_joints=2)
    result = compare_methods([[0, 0], [1, 1], [2, 0], [3, 1]], 2.0, limits)
    assert "fastest" not in result.scaled
    assert result.fastest is None


def test_compare_methods_keeps_the_fastest_plan_with_its_restarts(
    paper_limits: JointLimits,
) -> None:
    """The plan it lists is the FastestPlan it keeps (its certificate beside it), searched with
    ``fastest_restarts`` restarts; a bad count is refused by name before anything is planned."""
    w = np.radians(TABLE5_DEG)
    result = compare_methods(w, 2.0, paper_limits, (), time_optimal=False, fastest_restarts=4)
    assert result.fastest is not None
    assert result.scaled["fastest"].duration == result.fastest.duration
    again = fastest_plan(w, paper_limits, restarts=4)
    np.testing.assert_array_equal(result.fastest.trajectory.coefficients,
                                  again.trajectory.coefficients)  # fmt: skip
    assert result.fastest.lower_bound <= result.fastest.duration <= result.fastest.stop_duration
    for bad in (-1, 1.0, True, "2"):
        with pytest.raises(InvalidInputError, match="fastest_restarts"):
            compare_methods(w, 2.0, paper_limits, fastest_restarts=bad)


@pytest.mark.parametrize(
    ("waypoints", "limits", "match"),
    [
        ([[0.0], [1.0]], JointLimits.create(1.0, 2.0, None, n_joints=1), "no jerk limit"),
        ([[0.0], [1.0]], JointLimits.create(None, 2.0, 3.0, n_joints=1), "no velocity limit"),
        ([[0.0], [0.0]], JointLimits.create(1.0, 2.0, 3.0, n_joints=1), "not all the same"),
        ([[0.0, 0.0], [1.0, 1.0]], JointLimits.create(1.0, 2.0, 3.0, n_joints=1), "1 joints"),
        ([[0.0], [1.5]], JointLimits.create(1.0, 2.0, 3.0, -1.0, 1.0, n_joints=1),
         r"waypoints\[1\]\[0\].*joint range"),
        ([[0.0], [np.nan]], JointLimits.create(1.0, 2.0, 3.0, n_joints=1), "finite"),
        ([[0.0], [1.0]], "fast", "a JointLimits"),
    ],
)  # fmt: skip
def test_bad_input_is_refused_with_a_message(waypoints, limits, match: str) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(InvalidInputError, match=match):
        fastest_through(waypoints, limits)


@pytest.mark.parametrize(("kwargs", "match"), [({"tol": 0.0}, "tol"), ({"tol": 2}, "tol"),
                                              ({"max_sweeps": -1}, "max_sweeps"),
                                              ({"max_sweeps": 1.5}, "max_sweeps"),
                                              ({"restarts": -1}, "restarts"),
                                              ({"restarts": True}, "restarts"),
                                              ({"restarts": 2.0}, "restarts")])  # fmt: skip
def test_bad_search_settings_are_refused(kwargs: dict, match: str) -> None:  # type: ignore[type-arg]
    limits = JointLimits.create(1.0, 2.0, 3.0, n_joints=1)
    with pytest.raises(InvalidInputError, match=match):
        fastest_plan([[0.0], [1.0], [2.0]], limits, **kwargs)


def test_cli_plan_method_fastest(tmp_path: Path) -> None:
    out = tmp_path / "plan"
    result = run_cli("plan", "--method", "fastest", "--out", str(out))
    assert result.returncode == 0, result.stderr
    row = next(line for line in result.stdout.splitlines() if line.startswith("fastest "))
    assert 1.8 < float(row.split()[1]) < 1.9
    assert ">=C2" in row
    data = Trajectory.from_dict(
        __import__("json").loads((out / "fastest_at_limits.json").read_text())
    )
    assert check(data, dhkin.load(PAPER_ROBOT).limits()).ok
    assert (out / "comparison_at_limits_J2.png").stat().st_size > 1000


def test_a_state_ruckig_refuses_is_an_infinitely_long_segment(paper_limits: JointLimits) -> None:
    """ruckig raises (RuckigError, not a RuntimeError) for some states on the acceleration limit;
    the engine turns that into ``inf``, which the search never accepts."""
    from dhkin.traj.fastest import _Engine

    engine = _Engine(paper_limits)
    a = paper_limits.acceleration
    q0 = np.array([0.785398, 1.047198, -0.349066, 0.0, 0.698132, 2.094395])
    v0 = np.array([0.862633, 0.160056, -0.734232, -0.247899, -3.817908, 3.921247])
    a0 = np.array([-7.208195, 7.604435, -0.175541, -0.021265, -a[4], -a[5]])
    q1 = np.array([0.0, 1.919862, -0.698132, 0.0, -1.919862, 4.18879])
    v1 = np.array([-1.413508, -0.008594, 1.303015, -0.008675, -1.870544, 6.195896])
    a1 = np.array([7.268646, -a[1], 7.420925, -0.034006, a[4], -0.085011])
    with pytest.raises(RuckigError):  # ruckig itself refuses it
        ruckig_segment(q0, v0, a0, q1, v1, a1, paper_limits)
    assert engine.plan(q0, v0, a0, q1, v1, a1) == np.inf


@pytest.mark.parametrize(
    "deg",
    [
        [[0, 90, 0, 0, 90, 0], [60, 70, -10, 0, 60, 60], [60, 100, -30, 0, 40, 60],
         [-40, 80, 0, 20, 70, -30]],
        [[0, 90, 0, 0, 90, 0], [20, 80, -10, 10, 70, 30], [40, 95, -20, -10, 60, 60],
         [60, 80, -10, 10, 70, 90], [80, 95, -20, -10, 60, 120], [60, 110, -40, 0, 40, 90],
         [30, 100, -30, 20, 50, 45], [0, 90, 0, 0, 90, 0]],
    ],
    ids=["pick-place", "weave-8"],
)  # fmt: skip
def test_the_benchmark_sets_are_well_below_stop_at_vias(deg, paper_limits: JointLimits) -> None:  # type: ignore[no-untyped-def]
    w = np.radians(deg)
    plan = fastest_plan(w, paper_limits)
    assert check(plan.trajectory, paper_limits).ok
    ends = np.concatenate([[0.0], np.cumsum(plan.segment_durations)])
    assert_boundary_and_continuity(plan.trajectory, w, ends)
    assert plan.duration < 0.8 * ruckig_stop_duration(w, paper_limits)


def test_a_joint_planned_alone_has_the_duration_the_whole_segment_reports(
    paper_limits: JointLimits,
) -> None:
    """The search judges moves by each joint's own shortest duration, planned alone (the
    kernel's one row) or many joints of many candidates in one call (``joints``): by the
    compiled kernel, the numbers a synchronised ruckig plan of the whole segment reports for
    them to 1e-9 (an implementation of its own); by the engine's ruckig path (the rows the
    kernel leaves to it), bit for bit; on random via states (a planner of its own, built here)."""
    from dhkin.traj._fastest_engine import SegmentEngine
    from dhkin.traj._nativejerk import shortest_duration

    engine = SegmentEngine(paper_limits)
    otg, inp, out = Ruckig(6), InputParameter(6), RuckigTrajectory(6)
    inp.max_velocity = paper_limits.velocity.tolist()
    inp.max_acceleration = paper_limits.acceleration.tolist()
    inp.max_jerk = paper_limits.jerk.tolist()
    vmax, amax, jmax = paper_limits.velocity, paper_limits.acceleration, paper_limits.jerk
    rng = np.random.default_rng(5)
    rows, expected = [], []
    for _ in range(40):
        q0, q1 = (rng.uniform(-2.0, 2.0, 6) for _ in range(2))
        a0, a1 = (rng.uniform(-1, 1, 6) * np.minimum(amax, np.sqrt(2 * jmax * vmax)) * 0.999
                  for _ in range(2))  # fmt: skip
        v0, v1 = (rng.uniform(-1, 1, 6) * (vmax - a * a / (2 * jmax)) * 0.999 for a in (a0, a1))
        inp.current_position, inp.current_velocity, inp.current_acceleration = q0, v0, a0
        inp.target_position, inp.target_velocity, inp.target_acceleration = q1, v1, a1
        assert otg.calculate(inp, out) in (Result.Working, Result.Finished)
        whole = list(out.independent_min_durations)
        assert max(whole) <= out.duration
        for j in rng.permutation(6)[:3].tolist():  # a few joints of each, in any order
            state = (q0[j], v0[j], a0[j], q1[j], v1[j], a1[j])
            alone = shortest_duration(*state, vmax[j], amax[j], jmax[j])
            assert alone == pytest.approx(whole[j], rel=1e-9)
            assert engine._ruckig_joint(j, *state) == whole[j]
            rows.append((j, *state))
            expected.append(whole[j])
    js, *columns = (np.array(c) for c in zip(*rows, strict=True))
    together = engine.joints(js.astype(int), *columns)
    np.testing.assert_allclose(together, expected, rtol=1e-9)
    np.testing.assert_array_equal(engine.ruckig_joints(js.astype(int), *columns), expected)
    assert engine.joint_count == len(rows)  # joints counts its rows, ruckig's paths not


@pytest.mark.parametrize(("seed", "k"), [(1, 4), (17, 6)])  # (17, 6) needs a kept joint planned
def test_judging_by_the_joints_own_durations_changes_no_plan(
    seed: int, k: int, paper_limits: JointLimits, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The search plans a candidate whole only when its joints' own durations leave a gain
    (a segment lasts at least its slowest joint's), a via step plans at first only the joints
    near the slowest, the others kept, and a grid step's columns are remembered. All only spare
    plans: with every joint planned, every candidate planned whole and nothing remembered, the
    plan is the same, bit for bit."""
    import dhkin.traj._fastest_search as search
    import dhkin.traj._fastest_vias as vias_module
    from dhkin.traj._fastest_vias import Vias

    rng = np.random.default_rng(seed)
    lo, hi = paper_limits.lower, paper_limits.upper
    w = np.clip(rng.uniform(0.6 * lo + 0.4 * hi - 0.5, 0.4 * lo + 0.6 * hi + 0.5, size=(k, 6)),
                lo, hi)  # fmt: skip
    quick = fastest_plan(w, paper_limits)
    monkeypatch.setattr(vias_module, "RELEVANT", 0.0)  # every joint planned
    moves = vias_module.single_move  # every move of one joint planned whole
    monkeypatch.setattr(vias_module, "single_move", lambda *a: moves(*a[:6], np.inf, *a[7:]))
    monkeypatch.setattr(Vias, "try_first",
                        lambda self, m, xs: any(self.try_via(m, x) for x in xs))  # fmt: skip
    step = search.via_step  # and every grid step's columns planned anew
    monkeypatch.setattr(search, "via_step", lambda *args, grid=None: step(*args))
    full = fastest_plan(w, paper_limits)
    np.testing.assert_array_equal(full.trajectory.breakpoints, quick.trajectory.breakpoints)
    np.testing.assert_array_equal(full.trajectory.coefficients, quick.trajectory.coefficients)
    assert full.evaluations > quick.evaluations


def test_by_default_one_restart_runs_from_seven_to_fifty_distinct_waypoints(
    paper_limits: JointLimits, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Without ``restarts`` the plan runs :func:`~dhkin.traj.fastest.auto_restarts`: one restart
    from 7 to 50 distinct waypoints, none at 6 (a repeated waypoint does not count) or at 51, and
    :attr:`FastestPlan.restarts` says so; it is the restart ``restarts=1`` runs (the same plan).
    On this set of 10 the default restart shortens the plan by more than 0.3 % (measured
    0.41 %) and the plan passes the exact check."""
    import dhkin.traj.fastest as fastest_module

    calls: list[int] = []
    real = fastest_module.restart

    def spied(*args, **kwargs):  # type: ignore[no-untyped-def]
        calls.append(len(args[1]))  # the waypoints it restarts through
        return real(*args, **kwargs)

    monkeypatch.setattr(fastest_module, "restart", spied)
    lo, hi = paper_limits.lower, paper_limits.upper
    assert lo is not None and hi is not None

    def waypoints(seed: int, k: int) -> np.ndarray:
        rng = np.random.default_rng(seed)
        return np.clip(rng.uniform(0.6 * lo + 0.4 * hi - 0.5, 0.4 * lo + 0.6 * hi + 0.5,
                                   size=(k, 6)), lo, hi)  # fmt: skip

    w = waypoints(8, 10)
    plan = fastest_plan(w, paper_limits)
    assert calls == [10] and plan.restarts == 1
    assert check(plan.trajectory, paper_limits).ok
    calls.clear()
    alone = fastest_plan(w, paper_limits, restarts=0)
    assert calls == [] and alone.restarts == 0
    assert plan.duration < alone.duration * (1 - 3e-3)
    one = fastest_plan(w, paper_limits, restarts=1)
    assert one.duration == plan.duration and one.restarts == 1
    np.testing.assert_array_equal(one.trajectory.coefficients, plan.trajectory.coefficients)
    calls.clear()
    asked = fastest_plan(w, paper_limits, restarts=2)
    assert calls == [10, 10] and asked.restarts == 2
    six = waypoints(1, 6)
    for w6 in (six, np.insert(six, 3, six[3], axis=0)):  # 7 rows, 6 distinct waypoints
        calls.clear()
        assert fastest_plan(w6, paper_limits).restarts == 0 and calls == []
    calls.clear()
    seven = fastest_plan(waypoints(1, 7), paper_limits)
    assert seven.restarts == 1 and calls == [7]
    calls.clear()
    many = fastest_plan(waypoints(1, 51), paper_limits)
    assert many.restarts == 0 and calls == []
    assert [fastest_module.auto_restarts(k) for k in (2, 6, 7, 50, 51)] == [0, 0, 1, 1, 0]


def test_restarts_shorten_the_plan_or_keep_it(paper_limits: JointLimits) -> None:
    """Perturbed restarts after the search keep a new plan only when its exactly checked
    duration is shorter: never longer than without them, within every limit, still through
    every waypoint, and the same plan again for the same input (their random steps are seeded).
    On Table 5 eight of them reach 1.8489 s, 0.06 % below the search alone's 1.8501 s (the first
    four gain nothing there, the fifth 0.002 % and the seventh the rest; the benchmark's global
    search finds 1.8496 s)."""
    w = np.radians(TABLE5_DEG)
    alone = fastest_plan(w, paper_limits)
    plan = fastest_plan(w, paper_limits, restarts=8)
    assert plan.duration < alone.duration * (1 - 5e-4)
    assert plan.lower_bound <= plan.duration
    assert check(plan.trajectory, paper_limits).ok
    ends = np.concatenate([[0.0], np.cumsum(plan.segment_durations)])
    assert_boundary_and_continuity(plan.trajectory, w, ends)
    again = fastest_plan(w, paper_limits, restarts=8)
    np.testing.assert_array_equal(again.trajectory.coefficients, plan.trajectory.coefficients)
    assert plan.evaluations > alone.evaluations
    rng = np.random.default_rng(7)  # a set whose first restart ends longer: it is not kept
    lo, hi = paper_limits.lower, paper_limits.upper
    w = np.clip(rng.uniform(0.6 * lo + 0.4 * hi - 0.5, 0.4 * lo + 0.6 * hi + 0.5, size=(5, 6)),
                lo, hi)  # fmt: skip
    restarted = fastest_through(w, paper_limits, restarts=1)
    assert restarted.duration <= fastest_plan(w, paper_limits).duration
    assert check(restarted, paper_limits).ok
