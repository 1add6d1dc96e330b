"""The compiled one-joint kernel (src/dhkin/traj/_nativejerk.c) against ruckig, the independent
reference: the least time of a jerk-limited motion between two states of one joint, for states
inside the set the fastest plan's search uses (|a| ≤ A, |v| + a²/(2J) ≤ V)."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

import dhkin
from dhkin.traj._fastest_engine import SegmentEngine
from dhkin.traj._nativejerk import shortest_duration, shortest_durations

SAFETY = 1 - 1e-9


def _ruckig(rows: np.ndarray) -> np.ndarray:
    """ruckig's own shortest duration of each row (p0, v0, a0, p1, v1, a1, V, A, J), one call a
    row (a batch fails whole when one row fails); NaN where ruckig refuses."""
    from ruckig import InputParameter, Result, Ruckig, RuckigError, Trajectory

    otg, inp, out = Ruckig(1), InputParameter(1), Trajectory(1)
    found = np.full(len(rows), np.nan)
    for i, (p0, v0, a0, p1, v1, a1, V, A, J) in enumerate(rows.tolist()):
        inp.max_velocity, inp.max_acceleration, inp.max_jerk = [V], [A], [J]
        inp.current_position, inp.current_velocity, inp.current_acceleration = [p0], [v0], [a0]
        inp.target_position, inp.target_velocity, inp.target_acceleration = [p1], [v1], [a1]
        try:
            if otg.calculate(inp, out) in (Result.Working, Result.Finished):
                found[i] = out.independent_min_durations[0]
        except RuckigError:
            pass
    return found


def _states(rng: np.random.Generator, m: int, V: np.ndarray, A: np.ndarray,
            J: np.ndarray) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """Velocities and accelerations inside the feasible set: some at rest, some on its edge
    (|v| + a²/(2J) = V, or |a| at its cap), the rest anywhere in it."""
    cap = np.minimum(A, np.sqrt(2 * J * V)) * SAFETY
    u = rng.uniform(-1, 1, m)
    r = rng.uniform(-1, 1, m)
    u = np.where(rng.random(m) < 0.1, np.sign(u), u)
    u = np.where(rng.random(m) < 0.1, 0.0, u)
    r = np.where(rng.random(m) < 0.1, np.sign(r), r)
    a = u * cap
    v = r * (V - a * a / (2 * J)) * SAFETY
    rest = rng.random(m) < 0.1
    return np.where(rest, 0.0, v), np.where(rest, 0.0, a)


def _rows(seed: int, m: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    V, A, J = rng.uniform(0.3, 4, m), rng.uniform(0.5, 15, m), rng.uniform(2, 100, m)
    v0, a0 = _states(rng, m, V, A, J)
    v1, a1 = _states(rng, m, V, A, J)
    p0 = rng.uniform(-3, 3, m)
    # distances from 1e-4 rad to 3 rad, and some moves back to the same position
    p1 = p0 + rng.uniform(-3, 3, m) * 10.0 ** rng.uniform(-4, 0, m)
    p1 = np.where(rng.random(m) < 0.03, p0, p1)
    return np.column_stack([p0, v0, a0, p1, v1, a1, V, A, J])


def _kernel(rows: np.ndarray) -> np.ndarray:
    out = np.empty(len(rows))
    p0, v0, a0, p1, v1, a1, V, A, J = (np.ascontiguousarray(c) for c in rows.T)
    shortest_durations(p0, v0, a0, p1, v1, a1, V, A, J, out)
    return out


@pytest.mark.parametrize("seed", range(4))
def test_the_shortest_duration_is_ruckig_s(seed: int) -> None:
    """On 3000 random rows each (limits, states, distances over four decades) the kernel's
    duration is ruckig's to 1e-9, on every row ruckig plans; it covers every row."""
    rows = _rows(seed, 3000)
    mine, theirs = _kernel(rows), _ruckig(rows)
    assert not np.isnan(mine).any()
    planned = ~np.isnan(theirs)
    assert planned.mean() > 0.99
    np.testing.assert_allclose(mine[planned], theirs[planned], rtol=1e-9, atol=1e-12)


def test_the_states_of_the_fastest_plan_s_search(m710: dhkin.Robot) -> None:
    """Single joints the search plans for Table 5 (4000 of about 45 000): the kernel's
    duration is ruckig's to 1e-9, except the same moving state at both ends (a joint that does
    not move between two waypoints, passed at the same speed), which it leaves to ruckig; the
    engine's answer for every row is ruckig's."""
    seen: list[np.ndarray] = []
    real = SegmentEngine.joints

    def kept(self: SegmentEngine, js: np.ndarray, *states: np.ndarray) -> np.ndarray:
        q0, v0, a0, q1, v1, a1 = states
        seen.append(np.column_stack([q0, v0, a0, q1, v1, a1, self.vmax[js], self._amax[js],
                                     self._jmax[js]]))  # fmt: skip
        return real(self, js, *states)

    from dhkin.traj.fastest import fastest_plan

    w = np.radians([[0, 90, 0, 0, 90, 0], [45, 60, -20, 0, 40, 120], [0, 110, -40, 0, -110, 240],
                    [0, 90, -10, 0, -100, 360]])  # fmt: skip
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(SegmentEngine, "joints", kept)
        fastest_plan(w, m710.limits())
    every = np.concatenate(seen)
    assert len(every) > 20_000
    pick = np.random.default_rng(0).choice(len(every), 4000, replace=False)
    rows = every[pick]
    mine, theirs = _kernel(rows), _ruckig(rows)
    same = np.all(rows[:, :3] == rows[:, 3:6], axis=1) & np.any(rows[:, 1:3] != 0, axis=1)
    assert 0 < same.sum() < 20
    np.testing.assert_array_equal(np.isnan(mine), same)
    np.testing.assert_allclose(mine[~same], theirs[~same], rtol=1e-9, atol=1e-12)
    engine = SegmentEngine(m710.limits())
    joint = np.array([int(np.flatnonzero(engine.vmax == V)[0]) for V in rows[:, 6]])
    q0, v0, a0, q1, v1, a1 = (np.ascontiguousarray(c) for c in rows[:, :6].T)
    found = engine.joints(joint, q0, v0, a0, q1, v1, a1)
    np.testing.assert_allclose(found, theirs, rtol=1e-9, atol=1e-12)


def test_one_row_is_the_batch_s() -> None:
    rows = _rows(7, 200)
    batch = _kernel(rows)
    one = np.array([shortest_duration(*row) for row in rows.tolist()])
    np.testing.assert_array_equal(one, batch)


def test_simple_cases_in_closed_form() -> None:
    """Rest to rest over D with the velocity and acceleration limits reached: D/V + V/A + A/J;
    with neither reached: (32 D / J)^(1/3); staying at rest: 0."""
    V, A, J = 1.0, 2.0, 10.0
    assert shortest_duration(0.0, 0.0, 0.0, 5.0, 0.0, 0.0, V, A, J) == pytest.approx(
        5.0 / V + V / A + A / J, rel=1e-12)  # fmt: skip
    D = 1e-3  # too short for either limit: 4 jerk phases of (D / 2J)^(1/3)
    assert shortest_duration(0.0, 0.0, 0.0, D, 0.0, 0.0, V, A, J) == pytest.approx(
        (32 * D / J) ** (1 / 3), rel=1e-12)  # fmt: skip
    assert shortest_duration(0.3, 0.0, 0.0, 0.3, 0.0, 0.0, V, A, J) == 0.0  # stays at rest


@pytest.mark.parametrize(
    "row",
    [
        (0.0, 0.0, 2.5, 1.0, 0.0, 0.0, 1.0, 2.0, 10.0),  # |a| above A
        (0.0, 0.9, 2.0, 1.0, 0.0, 0.0, 1.0, 2.0, 10.0),  # v + a²/(2J) above V: must brake
        (0.0, 1.5, 0.0, 1.0, 0.0, 0.0, 1.0, 2.0, 10.0),  # above V
        (0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 2.0, 10.0),  # no velocity limit given
        (0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, -2.0, 10.0),
        (0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 2.0, math.inf),
        (math.nan, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 2.0, 10.0),
        (0.0, 0.0, 0.0, math.inf, 0.0, 0.0, 1.0, 2.0, 10.0),
        (0.5, 0.3, 0.0, 0.5, 0.3, 0.0, 1.0, 2.0, 10.0),  # the same moving state: ruckig's
    ],
)
def test_rows_outside_what_it_covers_are_nan(row: tuple[float, ...]) -> None:
    assert math.isnan(shortest_duration(*row))


def test_the_engine_plans_the_rows_it_does_not_cover_with_ruckig(m710: dhkin.Robot) -> None:
    """A state that must brake (|v| + a²/(2J) above V) is planned by ruckig, the others by the
    kernel, in one call: each row's duration is ruckig's."""
    limits = m710.limits()
    assert limits.velocity is not None and limits.acceleration is not None
    engine = SegmentEngine(limits)
    js = np.array([0, 1, 2])
    vmax = limits.velocity[js]
    v0 = np.array([0.2, 0.99, -0.3]) * vmax
    a0 = np.array([0.0, 0.5, 0.0]) * limits.acceleration[js]  # joint 1 must brake first
    z = np.zeros(3)
    q1 = np.array([0.5, 0.4, -0.6])
    found = engine.joints(js, z, v0, a0, q1, z, z)
    assert limits.jerk is not None
    rows = np.column_stack([z, v0, a0, q1, z, z, vmax, limits.acceleration[js],
                            limits.jerk[js]])  # fmt: skip
    assert math.isnan(shortest_duration(*rows[1]))
    np.testing.assert_allclose(found, _ruckig(rows), rtol=1e-9)
    assert engine.joint_count == 3


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda a: a.astype(np.float32), "must be a C-contiguous"),
        (lambda a: a[::2], "must be a C-contiguous"),
        (lambda a: a[:-1], "wrong shape"),
        (lambda a: a.reshape(2, -1), "must be a C-contiguous"),
        (lambda a: a.tolist(), "must be a numpy array"),
    ],
)
def test_malformed_arrays_are_refused(change: Callable[[np.ndarray], Any], message: str) -> None:
    rows = [np.ascontiguousarray(c) for c in _rows(1, 8).T]
    many: Any = shortest_durations  # called with what its signature refuses
    one: Any = shortest_duration
    out = np.empty(8)
    for i in range(9):
        args = list(rows)
        args[i] = change(args[i])
        with pytest.raises(TypeError, match=message):
            many(*args, out)
    ro = np.empty(8)
    ro.flags.writeable = False
    with pytest.raises(TypeError, match="writable"):
        many(*rows, ro)
    with pytest.raises(TypeError, match="10 arrays"):
        many(*rows)
    with pytest.raises(TypeError, match="9 numbers"):
        one(1.0, 2.0)
