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
from dhkin.ik import _native as K
from dhkin.ik.general import GeneralIK
from dhkin.ik.results import UNCLASSIFIED_SINGULAR
from dhkin.registry import from_table
from dhkin.tolerances import DUPLICATE_TOL
from test_ik_general import (
    LIMITS,
    SIXTEEN_A,
    SIXTEEN_ALPHA,
    SIXTEEN_D,
    SIXTEEN_Q,
    TABLES,
    _crx,
    _refine_singular,
    _wrap,
    numeric_search,
)

PI = math.pi
#: the kernel's reasons for leaving a pose to numpy (_general.h's GN_* codes)
REASONS = set(range(1, 11))
#: [rad] the kernel's rows and numpy's are the same rows: each is polished onto the pose from
#: its own candidate (they differ by ~1e-12 where the Jacobian is less well conditioned), and
#: rows this close are one row to the solver (tolerances.DUPLICATE_TOL)
SAME_ROW = DUPLICATE_TOL
#: the share of random poses the kernel solves on its own, at least (measured: 0.94 to 0.96 on
#: the random arms and the Jaco, 0.78 on the CRX, whose poses have close root pairs more often)
CERTAIN_SHARE = 0.7


def _numpy_rows(ik: GeneralIK, T: np.ndarray) -> np.ndarray:
    rows, _ = ik._canonical(T, ik.readings[:2])
    return rows


@pytest.fixture(scope="module", params=list(TABLES))
def arm(request: pytest.FixtureRequest) -> tuple[DHTable, dhkin.Robot]:
    table = TABLES[request.param]()
    return table, from_table(table)


def test_the_kernel_s_rows_are_numpy_s(arm: tuple[DHTable, dhkin.Robot]) -> None:
    """On 60 random poses: where the kernel answers, its rows (count and values), their
    placement in the limits and their singular-value bounds agree with numpy's; elsewhere it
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
        rows, bound, placed = fast
        expected = _numpy_rows(ik, T)
        assert rows.shape == expected.shape
        assert np.abs(_wrap(rows - expected)).max(initial=0.0) <= SAME_ROW
        assert np.abs(_wrap(rows - q)).max(axis=1).min() < 1e-9  # the pose's own joints
        sigma = ik._smallest_sv(rows)
        assert np.all(bound <= sigma * (1 + 1e-9)) and np.all(sigma <= math.sqrt(6) * bound)
        assert np.all(bound > 1e-3)  # complete only away from singular rows (_CONDITIONED)
        variants = ik._all_variants(expected)
        assert placed is not None and all(v is not None and len(v) == 1 for v in variants)
        np.testing.assert_allclose(placed, np.vstack(variants), rtol=0, atol=SAME_ROW)
    assert certain >= CERTAIN_SHARE * len(qs)


def test_a_pose_with_sixteen_real_solutions_is_the_kernel_s() -> None:
    """The published 16-solution pose: the kernel gives the 16 rows in every reading, and they
    are the numeric search's 16."""
    table = table_from_arrays("sixteen", SIXTEEN_ALPHA, SIXTEEN_A, SIXTEEN_D, *LIMITS)
    ik = from_table(table).ik_solver
    assert isinstance(ik, GeneralIK)
    T = np.ascontiguousarray(table.fk(np.array(SIXTEEN_Q)))
    found = numeric_search(table, T, starts=600)
    assert len(found) == 16
    C, scale, _, _, *rest = ik._kernel_args
    for form in ik.readings:
        out = K.general_rows(C, scale, np.array(form.joints, dtype=np.int64), form.backwards,
                             *rest, T)  # fmt: skip
        assert isinstance(out, tuple), (form.label(), out)
        rows = out[0]
        assert len(rows) == 16
        assert all(np.abs(_wrap(rows - r)).max(axis=1).min() < 1e-6 for r in found)


def test_a_singular_pose_is_left_to_numpy_and_flagged() -> None:
    """The CRX stretched out at its elbow singularity: the kernel does not vouch for it (a row
    near a singular configuration), numpy solves it, and the row is flagged."""
    table = _crx()
    robot = from_table(table)
    ik = robot.ik_solver
    assert isinstance(ik, GeneralIK)
    q = np.array([0.2, 0.4, 0.0, 0.3, 0.6, 0.1])
    grid = np.linspace(-PI, PI, 3601)
    sigma = []
    for q3 in grid:
        q[2] = q3
        sigma.append(np.linalg.svd(ik.chain.jacobian(q)[1], compute_uv=False)[-1])
    q[2] = grid[int(np.argmin(sigma))]
    q[2] = _refine_singular(ik, q)
    T = robot.fk(q)
    assert ik._compiled(T) in REASONS
    sol = robot.ik_solutions(T, q_seed=q)
    row = int(np.abs(_wrap(sol.q - q)).max(axis=1).argmin())
    assert np.abs(_wrap(sol.q[row] - q)).max() < 1e-6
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
        rows, bound, placed = fast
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
    C, scale, joints, backwards, ortho, lo, hi, ltol, stol = ik._kernel_args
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
