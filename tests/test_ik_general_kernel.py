"""The general 6R solver's compiled kernel (src/dhkin/ik/_general.h) against its numpy code.

The kernel finds the first reading's roots in θ2 another way (the determinant's harmonics and
the Aberth iteration, where numpy takes LAPACK's QZ) and decides by the same criteria whether
the reading is complete on its own; when it says so, its rows must be the numpy code's rows
(both readings solved and merged, nothing left to the kernel), and when it cannot vouch for a
pose it must say so rather than give a shorter list. The numpy code itself is checked against
a numeric search and Pinocchio in tests/test_ik_general.py.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import dhkin
from dhkin.dh import DHTable, table_from_arrays
from dhkin.ik import _general_readings as readings
from dhkin.ik import _native as K
from dhkin.ik import general
from dhkin.ik.general import GeneralIK
from dhkin.ik.results import UNCLASSIFIED_SINGULAR
from dhkin.registry import from_table
from dhkin.tolerances import DUPLICATE_TOL
from general_arms import (
    LIMITS,
    SIXTEEN_A,
    SIXTEEN_ALPHA,
    SIXTEEN_D,
    SIXTEEN_Q,
    TABLES,
    crx,
    crx_elbow_singular,
    numeric_search,
    published_example,
    wrap,
)

PI = math.pi
#: the kernel's reasons for leaving a pose to numpy (_general.h's GN_* codes)
REASONS = set(range(1, 10))
#: [rad] the kernel's rows and numpy's are the same rows: each is polished onto the pose from
#: its own candidate (they differ by ~1e-12 where the Jacobian is less well conditioned), and
#: rows this close are one row to the solver (tolerances.DUPLICATE_TOL)
SAME_ROW = DUPLICATE_TOL
#: the share of random poses the kernel solves, at least (measured on 300 poses: 1.00 on the
#: random arms and the Jaco, 0.99 on the CRX, whose poses have close root pairs more often)
CERTAIN_SHARE = 0.7


def _numpy_rows(ik: GeneralIK, T: np.ndarray) -> np.ndarray:
    rows, _ = ik._canonical(T, ik.readings[:2])
    return rows


def _same_rows(a: np.ndarray, b: np.ndarray) -> bool:
    """``a`` and ``b`` ``(n, 6)`` list the same rows: as many, each within SAME_ROW (wrapped)
    of one of the other's (matched, not in order: a joint at ±π may round to either side)."""
    if a.shape != b.shape:
        return False
    if not len(a):
        return True
    d = np.abs(wrap(a[:, None, :] - b[None, :, :])).max(axis=2)
    return bool(d.min(axis=1).max() <= SAME_ROW and d.min(axis=0).max() <= SAME_ROW)


@pytest.fixture(scope="module", params=list(TABLES))
def arm(request: pytest.FixtureRequest) -> tuple[DHTable, dhkin.Robot]:
    table = TABLES[request.param]()
    return table, from_table(table)


def test_the_kernel_s_rows_are_numpy_s(arm: tuple[DHTable, dhkin.Robot]) -> None:
    """On 60 random poses: where the kernel answers, its rows (count and values), their
    placement in the limits and their singular-value bounds agree with numpy's (the first
    reading alone, or both merged where the first is not complete on its own); elsewhere it
    names a reason."""
    table, robot = arm
    ik = robot.ik_solver
    assert isinstance(ik, GeneralIK)
    qs = np.random.default_rng(31).uniform(-PI, PI, size=(60, 6))
    certain = 0
    for q in qs:
        T = table.fk(q)
        fast = ik._compiled(T)
        if not isinstance(fast, tuple):
            assert fast in REASONS
            continue
        certain += 1
        rows, bound, placed, alone = fast
        assert alone or placed is None  # merged rows are placed by numpy
        expected = _numpy_rows(ik, T)
        assert _same_rows(rows, expected)
        assert np.abs(wrap(rows - q)).max(axis=1).min() < 1e-9  # the pose's own joints
        sigma = ik._smallest_sv(rows)
        assert np.all(bound <= sigma * (1 + 1e-9)) and np.all(sigma <= math.sqrt(6) * bound)
        if placed is None:
            continue
        assert np.all(bound > readings._CONDITIONED)  # alone only away from singular rows
        variants = ik._all_variants(rows)  # numpy's placement of the kernel's rows
        assert all(v is not None and len(v) == 1 for v in variants)
        np.testing.assert_array_equal(placed, np.vstack(variants))
    assert certain >= CERTAIN_SHARE * len(qs)


def _near_singular(ik: GeneralIK, table: DHTable, low: float, high: float, count: int
                   ) -> list[np.ndarray]:  # fmt: skip
    """Up to ``count`` poses of ``table`` made from random joint vectors whose Jacobian's
    smallest singular value (:meth:`GeneralIK._smallest_sv`) lies in ``[low, high)``, found
    among 20 000 (seeded)."""
    qs = np.random.default_rng(5).uniform(-PI, PI, size=(20_000, 6))
    sigma = ik._smallest_sv(qs)
    picked = qs[(sigma >= low) & (sigma < high)][:count]
    return [np.ascontiguousarray(table.fk(q)) for q in picked]


def test_a_first_reading_that_is_not_complete_is_merged_with_the_next(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Where the kernel's first reading is certain but not complete on its own (no such pose
    is known above _CONDITIONED: every row a reading certifies is a solution, and the count is
    even; the poses here are made so, a little away from a singular configuration), its rows
    are merged with the second reading's, as the numpy code merges them: alone and in a batch
    whose kernel says so of these poses."""
    merged = 0
    batch_kernel = K.general_batch

    def not_complete(*args: object) -> None:  # the kernel says: certain, not complete
        batch_kernel(*args)
        count = args[7]
        assert isinstance(count, np.ndarray)
        count[:] = -1 - count

    for name in ("random1", "random2", "random3"):
        table = TABLES[name]()
        ik = from_table(table).ik_solver
        assert isinstance(ik, GeneralIK)
        poses, firsts = [], []
        for T in _near_singular(ik, table, 3e-5, 1e-3, 6):
            first = K.general_rows(*ik._kernel_args[0], T)
            assert isinstance(first, tuple) and first[3]  # complete on its own, in fact
            poses.append(T)
            firsts.append(first)
        with monkeypatch.context() as m:
            m.setattr(readings, "_CONDITIONED", np.inf)  # numpy: both readings, always
            expected = [_numpy_rows(ik, T) for T in poses]
        for T, first, rows in zip(poses, firsts, expected):
            fast = ik._merged(T, first[0], first[1])
            assert isinstance(fast, tuple) and not fast[3]
            assert _same_rows(fast[0], rows)
            merged += 1
        with monkeypatch.context() as m:
            m.setattr(general.K, "general_batch", not_complete)
            batch = ik.batch(np.stack(poses))
        for i, rows in enumerate(expected):
            assert _same_rows(batch.q[i][batch.valid[i]], rows)
    assert merged == 18


def test_a_first_reading_near_a_singular_row_loses_none(
    arm: tuple[DHTable, dhkin.Robot], monkeypatch: pytest.MonkeyPatch
) -> None:
    """Poses of each arm near a singular configuration (the Jacobian's smallest singular value
    between 2e-5 and 1e-3 at the joint vector they are made from, above _CONDITIONED): the
    kernel's first reading is certain and complete on its own, its rows are both readings'
    rows merged (numpy's, with the merge forced), and a many-start numeric search finds no
    other."""
    table, robot = arm
    ik = robot.ik_solver
    assert isinstance(ik, GeneralIK)
    made = _near_singular(ik, table, 2e-5, 1e-4, 3) + _near_singular(ik, table, 1e-4, 1e-3, 3)
    assert len(made) == 6
    poses, alone = [], []
    for T in made:
        first = K.general_rows(*ik._kernel_args[0], T)
        if isinstance(first, int):  # not certain (numpy's): one CRX pose of the six
            continue
        assert first[3], first  # certain, and complete on its own
        poses.append(T)
        alone.append(first[0])
    assert len(poses) >= 5
    monkeypatch.setattr(readings, "_CONDITIONED", np.inf)  # never complete: both, always
    for T, rows in zip(poses, alone):
        assert _same_rows(rows, _numpy_rows(ik, T))
        found = numeric_search(table, T, starts=100)
        assert len(found)  # the pose's own joint vector, at least
        # its rows near a singular configuration stop where a pose error of 1e-9 lets them:
        # up to 1e-4 rad from the solution there
        assert all(np.abs(wrap(rows - r)).max(axis=1).min() < 1e-4 for r in found)


def test_solutions_that_share_the_eliminated_angle_are_split() -> None:
    """CRX poses whose second reading's solutions all come in pairs sharing θ2 (the numpy
    code's QZ finds each pair as one double eigenvalue and splits it through M's null space):
    the kernel finds the double roots on det M, splits each the same way, and its rows of that
    reading are numpy's; the first reading's, complete, are the same rows."""
    from dhkin.ik import _resultant

    table = TABLES["crx"]()
    ik = from_table(table).ik_solver
    assert isinstance(ik, GeneralIK)
    qs = np.random.default_rng(5).uniform(-PI, PI, size=(300, 6))
    second_alone = ik.readings[1]
    for k in (48, 91, 152, 154, 261, 276):  # of these 300 random poses, all such poses
        T = np.ascontiguousarray(table.fk(qs[k]))
        pen = _resultant.pencil(second_alone.transforms(ik.chain.loop(T)))
        theta2 = np.array([c[0] for c in _resultant.candidates(pen)[0]])
        shared = np.abs(wrap(theta2[:, None] - theta2[None, :])) < 1e-7
        assert shared.sum() == 2 * len(theta2), k  # each shares θ2 with exactly one other
        second = K.general_rows(*ik._kernel_args[1], T)
        assert isinstance(second, tuple) and len(second[0]) == len(theta2), (k, second)
        numpy_second, _ = ik._canonical(T, (second_alone,))
        assert _same_rows(second[0], numpy_second), k
        first = K.general_rows(*ik._kernel_args[0], T)
        assert isinstance(first, tuple) and first[3], k  # certain and complete
        assert _same_rows(first[0], numpy_second), k


def test_the_published_pose_with_sixteen_real_solutions_is_the_kernel_s() -> None:
    """Manocha and Canny's 16-solution pose (tests/test_ik_general.py): the kernel answers it
    from the first reading alone, certain and complete, and the second reading the solver
    would merge gives the same 16 rows."""
    table, T = published_example()
    ik = from_table(table).ik_solver
    assert isinstance(ik, GeneralIK)
    first = K.general_rows(*ik._kernel_args[0], T)
    second = K.general_rows(*ik._kernel_args[1], T)
    assert isinstance(first, tuple) and first[3] and len(first[0]) == 16
    assert isinstance(second, tuple) and _same_rows(second[0], first[0])
    assert _same_rows(first[0], _numpy_rows(ik, T))


def test_a_pose_with_sixteen_real_solutions_is_the_kernel_s() -> None:
    """The constructed 16-solution pose (tests/test_ik_general.py): the kernel gives the 16
    rows in every reading, and they are the numeric search's 16."""
    table = table_from_arrays("sixteen", SIXTEEN_ALPHA, SIXTEEN_A, SIXTEEN_D, *LIMITS)
    ik = from_table(table).ik_solver
    assert isinstance(ik, GeneralIK)
    T = np.ascontiguousarray(table.fk(np.array(SIXTEEN_Q)))
    found = numeric_search(table, T, starts=600)
    assert len(found) == 16
    C, scale, _, _, *rest = ik._kernel_args[0]
    for form in ik.readings:
        out = K.general_rows(C, scale, np.array(form.joints, dtype=np.int64), form.backwards,
                             *rest, T)  # fmt: skip
        assert isinstance(out, tuple), (form.label(), out)
        rows = out[0]
        assert len(rows) == 16
        assert all(np.abs(wrap(rows - r)).max(axis=1).min() < 1e-6 for r in found)


def test_a_singular_pose_is_left_to_numpy_and_flagged() -> None:
    """The CRX stretched out at its elbow singularity: the kernel does not vouch for it (a row
    near a singular configuration), numpy solves it, and the row is flagged."""
    table = crx()
    robot = from_table(table)
    ik = robot.ik_solver
    assert isinstance(ik, GeneralIK)
    q = crx_elbow_singular(ik)
    T = robot.fk(q)
    assert ik._compiled(T) in REASONS
    sol = robot.ik_solutions(T, q_seed=q)
    row = int(np.abs(wrap(sol.q - q)).max(axis=1).argmin())
    assert np.abs(wrap(sol.q[row] - q)).max() < 1e-6
    assert sol.flags[row] & UNCLASSIFIED_SINGULAR


def test_flags_the_bound_cannot_settle_are_computed_exactly() -> None:
    """With sing_tol above the kernel's bound for some rows, each row's flag is numpy's exact
    test (smallest singular value below sing_tol), not the bound's guess."""
    table = TABLES["random2"]()
    robot = from_table(table)
    base = robot.ik_solver
    assert isinstance(base, GeneralIK)
    ik = GeneralIK(base.classification, base.lower, base.upper, sing_tol=0.05)
    qs = np.random.default_rng(7).uniform(-PI, PI, size=(30, 6))
    unsettled = 0
    for q in qs:
        T = table.fk(q)
        fast = ik._compiled(T)
        if not isinstance(fast, tuple):
            continue
        rows, bound, placed, _ = fast
        unsettled += int((bound < 0.05).any())
        assert placed is None or (bound >= 0.05).all()
        sol = ik.solutions(T)
        exact = ik._smallest_sv(rows) < 0.05
        assert list(sol.flags != 0) == list(exact[sol.branch])
    assert unsettled > 0  # the case is met


def test_the_kernel_refuses_malformed_arguments() -> None:
    """Typed errors for what its callers would never pass: the wrong arity, shape or dtype, a
    joints list that is no permutation, a scale that is not > 0; a pose that is not rigid is a
    code, not a crash (the caller's check then says what is wrong)."""
    ik = from_table(TABLES["random1"]()).ik_solver
    assert isinstance(ik, GeneralIK)
    C, scale, joints, backwards, ortho, lo, hi, ltol, stol = ik._kernel_args[0]
    T = np.ascontiguousarray(ik.chain.fk(np.zeros(6)))
    with pytest.raises(TypeError, match="takes 10 arguments"):
        K.general_rows(C, scale)
    with pytest.raises(TypeError, match="C has the wrong shape"):
        K.general_rows(C[:6], scale, joints, backwards, ortho, lo, hi, ltol, stol, T)
    with pytest.raises(TypeError, match="joints must be"):
        K.general_rows(C, scale, joints.astype(float), backwards, ortho, lo, hi, ltol, stol, T)
    with pytest.raises(ValueError, match="permutation"):
        K.general_rows(C, scale, np.zeros(6, dtype=np.int64), backwards, ortho, lo, hi, ltol,
                       stol, T)  # fmt: skip
    with pytest.raises(ValueError, match="scale"):
        K.general_rows(C, -1.0, joints, backwards, ortho, lo, hi, ltol, stol, T)
    bent = T.copy()
    bent[0, 0] += 0.1
    assert K.general_rows(C, scale, joints, backwards, ortho, lo, hi, ltol, stol, bent) == (
        K.GN_NOT_RIGID
    )
    with pytest.raises(dhkin.InvalidInputError, match="T"):
        ik.solutions(bent)
    nan = T.copy()
    nan[1, 3] = np.nan
    with pytest.raises(dhkin.InvalidInputError, match="T"):
        ik.all(nan)


def test_a_batch_is_the_poses_solved_one_by_one() -> None:
    """ik_batch over the cores (the kernel's first reading of every pose in threads): each
    pose's valid rows are its canonical rows solved alone, the same on one thread as on all,
    and each slot stays on one solution along a path."""
    table = TABLES["jaco"]()
    robot = from_table(table)
    ik = robot.ik_solver
    assert isinstance(ik, GeneralIK)
    rng = np.random.default_rng(4)
    q0 = rng.uniform(-2, 2, 6)
    path = q0 + np.linspace(0, 1, 40)[:, None] * rng.uniform(-0.5, 0.5, 6)
    Ts = np.ascontiguousarray(table.fk(path))
    batch = ik.batch(Ts, q_seed=q0)
    for i, T in enumerate(Ts):
        alone, _ = ik._solve_pose(T, None)
        assert _same_rows(batch.q[i][batch.valid[i]], alone)
    assert np.abs(wrap(batch.q[:, 0] - path)).max() < 1e-9  # the seed's slot follows it
    args = ik._kernel_args[0][:4]
    outs = []
    for threads in (1, 0):
        rows = np.empty((len(Ts), K.GN_MAX, 6))
        sv = np.empty((len(Ts), K.GN_MAX))
        count = np.empty(len(Ts), dtype=np.int64)
        K.general_batch(*args, Ts, rows, sv, count, threads)
        outs.append([rows[i, :c] for i, c in enumerate(count) if c > 0])
        assert (count >= 0).sum() >= 30
    assert all(np.array_equal(a, b) for a, b in zip(*outs))
    assert len(outs[0]) == len(outs[1])


def test_a_pose_beyond_the_arm_s_length_has_no_row_and_no_warning() -> None:
    """1 km and 1e300 m away: no row (ik says out of reach), no overflow warning on the way,
    in ik_all, ik and ik_batch alike; a pose within the length is still solved."""
    import warnings

    table = TABLES["random1"]()
    robot = from_table(table)
    near = robot.fk(np.full(6, 0.3))
    for where in ([1e3, 0.0, 0.0], [1e300, -1e300, 4e6]):
        T = near.copy()
        T[:3, 3] = where
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            assert len(robot.ik_all(T)) == 0
            batch = robot.ik_batch(np.stack([T, near]))
            with pytest.raises(dhkin.UnreachableError) as caught:
                robot.ik(T, q_seed=np.zeros(6))
        assert caught.value.reason.value == "out_of_reach"
        assert not batch.valid[0].any() and batch.valid[1].any()


def _reference_slots(previous: np.ndarray, rows: np.ndarray) -> list[int]:
    """The slot rule written out plainly: each row takes the slot of the nearest row of
    ``previous`` (NaN: empty; wrapped max-joint distance), nearest pairs first; the free slots
    in order for the rest."""
    pairs = sorted(
        (float(np.abs(wrap(r - p)).max()), i * 16 + b)
        for i, r in enumerate(rows)
        for b, p in enumerate(previous)
        if not np.isnan(p).any()
    )
    slots = [-1] * len(rows)
    taken: set[int] = set()
    for _, flat in pairs:
        i, b = divmod(flat, 16)
        if slots[i] < 0 and b not in taken:
            slots[i], _ = b, taken.add(b)
    free = iter(b for b in range(16) if b not in taken)
    return [s if s >= 0 else next(free) for s in slots]


def test_the_batch_s_slots_and_variants_follow_the_rule() -> None:
    """general_assign against the rule written out here: on random row sets of 0 to 16 rows
    after random previous rows (some slots empty), every row lands in its slot, flagged as
    given, placed at its 2π variant nearest to (−π, π] within limits of more than a turn, or
    left as it is with in_limits False where a joint has no variant in the limits."""
    rng = np.random.default_rng(12)
    n = 200
    lower, upper = (
        np.array([-4.0, -1.0, -PI, -7.0, 0.5, -PI]),
        np.array([4.0, 1.0, PI, 7.0, 2.5, PI]),
    )
    rows = rng.uniform(-PI, PI, size=(n, 16, 6))
    count = rng.integers(0, 17, size=n).astype(np.int64)
    row_flags = rng.integers(0, 2, size=(n, 16)).astype(np.uint8) * UNCLASSIFIED_SINGULAR
    previous = rng.uniform(-PI, PI, size=(16, 6))
    previous[rng.random(16) < 0.3] = np.nan
    Q = np.full((n, 16, 6), np.nan)
    valid = np.zeros((n, 16), dtype=bool)
    in_limits = np.zeros((n, 16), dtype=bool)
    flags = np.zeros((n, 16), dtype=np.uint8)
    K.general_assign(rows, count, row_flags, previous, lower, upper, 1e-9, Q, valid, in_limits,
                     flags)  # fmt: skip
    prev = previous.copy()
    for i in range(n):
        r = rows[i, : count[i]]
        slots = _reference_slots(prev, r)
        assert sorted(np.flatnonzero(valid[i])) == sorted(slots)
        prev = np.full((16, 6), np.nan)
        for k, b in enumerate(slots):
            prev[b] = r[k]
            assert flags[i, b] == row_flags[i, k]
            variants = [r[k, j] + 2 * PI * np.arange(-3, 4) for j in range(6)]
            ok = [
                v[(v >= lower[j] - 1e-9) & (v <= upper[j] + 1e-9)] for j, v in enumerate(variants)
            ]
            assert in_limits[i, b] == all(len(o) for o in ok)
            if in_limits[i, b]:
                nearest = [o[np.argmin(np.abs(o - wrap(r[k, j])))] for j, o in enumerate(ok)]
                np.testing.assert_allclose(Q[i, b], np.clip(nearest, lower, upper), atol=1e-12)
            else:
                np.testing.assert_array_equal(Q[i, b], r[k])
    with pytest.raises(ValueError, match="count"):
        K.general_assign(rows, count + 17, row_flags, previous, lower, upper, 1e-9, Q, valid,
                         in_limits, flags)  # fmt: skip
