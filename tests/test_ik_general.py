"""The general 6R solver (dhkin.ik.general): every real solution of any six-revolute arm.

Checked against things independent of it: the D-H product and Pinocchio's frames (every row
reaches the pose), and a many-start numeric search written here on the D-H product alone
(every solution it finds is among the rows; the joint vector the pose was made from always is).
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

import dhkin
from conftest import pin_residual, run_cli
from dhkin.dh import DHTable, table_from_arrays
from dhkin.errors import UnreachableError, UnreachableReason
from dhkin.ik import _resultant
from dhkin.ik._loop import Chain, Formulation
from dhkin.ik.general import GeneralIK, GeneralIKSolutions
from dhkin.ik.results import UNCLASSIFIED_SINGULAR, flag_names
from dhkin.registry import from_table
from general_arms import (
    LIMITS,
    PI,
    PUBLISHED_HAND,
    PUBLISHED_Q,
    REACH_TOL,
    SAME,
    SIXTEEN_A,
    SIXTEEN_ALPHA,
    SIXTEEN_D,
    SIXTEEN_Q,
    TABLES,
    contains,
    crx,
    crx_elbow_singular,
    jaco,
    numeric_search,
    published_example,
    random_table,
    wrap,
)


@pytest.fixture(scope="module", params=list(TABLES))
def arm(request: pytest.FixtureRequest) -> tuple[DHTable, dhkin.Robot]:
    table = TABLES[request.param]()
    return table, from_table(table)


def test_the_equations_hold_exactly_in_every_reading() -> None:
    """The coefficients read off by sampling give the 14 Raghavan–Roth equations exactly, at the
    solution and at arbitrary angles (both sides computed from the loop directly)."""
    table = random_table(7)
    robot = from_table(table)
    g = GeneralIK.from_model(robot.model, "flange", *LIMITS).classification.geometry
    chain = Chain.from_axes(g.axes, g.points, g.T_base_tip0)
    rng = np.random.default_rng(0)
    q = rng.uniform(-PI, PI, 6)
    K = chain.loop(table.fk(q))

    for form in Formulation.all():
        Kf = form.transforms(K)
        eqs = _resultant.equations(Kf)
        theta = np.array(form.signs) * q[list(form.joints)]
        left = _left(eqs, theta[2:5])
        right = eqs.Q @ _nu(theta[:2])
        assert np.abs(left - right).max() < 1e-13, form.label()
        # both sides at arbitrary angles change as the loop says (the constant cancels)
        t, t0 = rng.uniform(-PI, PI, 3), rng.uniform(-PI, PI, 3)
        change = eqs.norm * (_left(eqs, t) - _left(eqs, t0))
        assert np.abs(change - (_direct(Kf, t) - _direct(Kf, t0))).max() < 1e-12, form.label()
        s2, s20 = rng.uniform(-PI, PI, 2), rng.uniform(-PI, PI, 2)
        change = eqs.norm * (eqs.Q @ (_nu(s2) - _nu(s20)))
        assert np.abs(change - (_direct_right(Kf, s2) - _direct_right(Kf, s20))).max() < 1e-12


def _basis(t: float) -> np.ndarray:
    return np.array([1.0, math.cos(t), math.sin(t)])


def _left(eqs: _resultant.Equations, t: np.ndarray) -> np.ndarray:
    return eqs.P @ _basis(t[0]) @ np.kron(_basis(t[1]), _basis(t[2]))


def _nu(t: np.ndarray) -> np.ndarray:
    return np.kron(_basis(t[0]), _basis(t[1]))[1:]


def _quantities(M: np.ndarray) -> np.ndarray:
    p, u = M[:3, 3], M[:3, 2]
    pp, pu = p @ p, p @ u
    return np.concatenate([p, u, [pp, pu], np.cross(p, u), pp * u - 2 * pu * p])


def _direct(Kf: np.ndarray, t: np.ndarray) -> np.ndarray:
    """The 14 quantities of Z(t0)·K2·Z(t1)·K3·Z(t2)·K4 (the left side) from the matrices."""
    M = np.eye(4)
    for angle, Kp in zip(t, Kf[2:5]):
        M[:3, :3] = M[:3, :3] @ _rz(angle)
        M = M @ Kp
    return _quantities(M)


def _direct_right(Kf: np.ndarray, t: np.ndarray) -> np.ndarray:
    """The 14 quantities of (Z(t0)·K0·Z(t1)·K1)⁻¹·K5⁻¹ (the right side)."""
    M = np.eye(4)
    for angle, Kp in zip(t, Kf[:2]):
        M[:3, :3] = M[:3, :3] @ _rz(angle)
        M = M @ Kp
    return _quantities(np.linalg.inv(Kf[5] @ M))


def _rz(t: float) -> np.ndarray:
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


POSES = 6  # reachable poses per arm (FK of random joint vectors)


def test_the_chain_s_kinematics_are_pinocchio_s(arm: tuple[DHTable, dhkin.Robot]) -> None:
    """The loop chain's tip poses and Jacobians, many rows at once (what the polish and the
    singularity flags use), against Pinocchio's frames and its LOCAL_WORLD_ALIGNED Jacobian
    of the flange, one row at a time; and the polish of perturbed rows reaches the pose."""
    from dhkin.ik._loop import polish_many

    _, robot = arm
    ik = robot.ik_solver
    assert isinstance(ik, GeneralIK)
    rng = np.random.default_rng(5)
    Q = rng.uniform(-PI, PI, size=(16, 6))
    T, J = ik.chain.jacobians(Q)
    for q, Tq, Jq in zip(Q, T, J):
        np.testing.assert_allclose(Tq, robot.fk(q), atol=1e-13)
        np.testing.assert_allclose(Jq, robot.jacobian(q), atol=1e-12)
    target = T[0]
    start = np.array([Q[0] + 1e-4 * rng.standard_normal(6), Q[0] + 1e-3, Q[1]])
    polished, poses, kept = polish_many(ik.chain, start, target, steps=8, give_up=1e-1)
    assert kept.tolist() == [True, True, False]  # Q[1]'s pose is far from the target
    for q, pose in zip(polished[:2], poses[:2]):
        np.testing.assert_allclose(robot.fk(q), target, atol=1e-12)
        np.testing.assert_allclose(pose, ik.chain.fk(q), rtol=0, atol=1e-14)


def test_every_solution_is_found(arm: tuple[DHTable, dhkin.Robot]) -> None:
    table, robot = arm
    assert isinstance(robot.ik_solver, GeneralIK)
    rng = np.random.default_rng(11)
    counts = []
    for q0 in rng.uniform(-PI, PI, size=(POSES, 6)):
        T = table.fk(q0)
        rows = robot.ik_all(T)
        counts.append(len(rows))
        assert 1 <= len(rows) <= 16
        assert contains(rows, q0), "the joint vector the pose was made from is missing"
        assert np.abs(table.fk(rows) - T).max() <= REACH_TOL
        assert pin_residual(robot, rows, T) <= REACH_TOL
        assert (
            np.abs(wrap(rows[:, None] - rows[None]))
            .max(axis=2)[~np.eye(len(rows), dtype=bool)]
            .min(initial=9)
            > SAME
        )
        for r in numeric_search(table, T):
            assert contains(rows, r), f"the numeric search found {r}, the closed form did not"
    assert max(counts) >= 4  # these arms have poses with several solutions


def test_a_pose_with_sixteen_real_solutions() -> None:
    table = table_from_arrays("sixteen", SIXTEEN_ALPHA, SIXTEEN_A, SIXTEEN_D, *LIMITS)
    robot = from_table(table)
    T = table.fk(np.array(SIXTEEN_Q))
    sol = robot.ik_solutions(T)
    assert sol.n_branches == 16 and len(sol) == 16
    assert pin_residual(robot, sol.q, T) <= REACH_TOL
    found = numeric_search(table, T, starts=600)
    assert len(found) == 16
    assert all(contains(sol.q, r) for r in found)


def test_the_published_pose_with_sixteen_real_solutions() -> None:
    """Manocha and Canny's example: the hand pose as printed (its rotation made orthonormal,
    a change of 8.5e-5), 16 rows reaching it, each within 0.03 deg of one of the paper's 16
    and the paper's each within 0.03 deg of one of them (measured: 0.016; the table is rounded
    to 0.01 deg and the pose to 1e-4), and a many-start numeric search finds the same 16."""
    table, T = published_example()
    robot = from_table(table)
    assert isinstance(robot.ik_solver, GeneralIK)
    assert np.abs(T - np.array(PUBLISHED_HAND)).max() < 1e-4
    sol = robot.ik_solutions(T)
    assert sol.n_branches == 16 and len(sol) == 16
    assert pin_residual(robot, sol.q, T) <= REACH_TOL
    d = np.degrees(np.abs(wrap(sol.q[:, None, :] - np.radians(PUBLISHED_Q)[None])).max(axis=2))
    assert d.min(axis=0).max() < 0.03 and d.min(axis=1).max() < 0.03
    found = numeric_search(table, T, starts=600)
    assert len(found) == 16 and all(contains(sol.q, r) for r in found)


CRX_FILE = """\
[robot]
name = "crx10ia"
convention = "modified"

[units]
length = "mm"
angle = "deg"

[configurations]
home = [10, 20, -30, 40, 50, 60]
""" + "".join(
    f'[[joint]]\nname = "J{i}"\nalpha = {al}\na = {a}\nd = {d}\nlower = -180\nupper = 180\n'
    for i, (al, a, d) in enumerate(
        [(0, 0, 0), (-90, 0, 0), (180, 540, 0), (-90, 0, -540), (90, 0, 150), (-90, 0, -160)],
        start=1,
    )
)  # the CRX-10iA of crx(), as a user writes its robot file (mm, degrees)


def test_the_ik_command_solves_a_general_arm_from_its_robot_file(tmp_path: Path) -> None:
    """``dhkin ik --robot crx.toml --config home``: every printed row, read back from its
    4 decimals of degrees, reaches the pose by the D-H product of crx(); the rows are the
    numeric search's solutions, the count is said as solutions of a 6R arm, not of 8 branches."""
    (tmp_path / "crx.toml").write_text(CRX_FILE)
    result = run_cli("ik", "--robot", str(tmp_path / "crx.toml"), "--config", "home")
    assert result.returncode == 0, result.stderr
    table = crx()
    T = table.fk(np.radians([10, 20, -30, 40, 50, 60]))
    rows = np.radians([[float(x) for x in line.split()[3:9]]
                       for line in result.stdout.splitlines()
                       if re.match(r"^\s+\d+\s+solution \d+\s", line)])  # fmt: skip
    found = numeric_search(table, T)
    assert len(rows) == len(found) >= 4
    assert all(contains(rows, r) for r in found)  # read at 4 decimals: SAME is 1e-6 rad
    assert np.abs(table.fk(rows) - T).max() <= 1e-5  # 5e-5 deg per joint, 1.3 m of arm
    assert (f"{len(rows)} solution(s) within the joint limits ({len(rows)} real solution(s) "
            "reach the pose, limits aside; a 6R arm has at most 16)") in result.stdout  # fmt: skip
    assert "of 8 branches" not in result.stdout


def _numpy_only(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every pose solved by the numpy code (GeneralIK._canonical), the compiled kernel left out
    (as if it had found no reading certain: 0 is no row list)."""
    monkeypatch.setattr(GeneralIK, "_compiled", lambda self, T: 0)


def test_a_pose_left_to_its_first_reading_loses_no_row(
    arm: tuple[DHTable, dhkin.Robot], monkeypatch: pytest.MonkeyPatch
) -> None:
    """The rows of a pose that its first reading alone solves are those of both readings
    merged: on random poses, on poses of joints at multiples of 90° (continua of solutions on
    the special arms) and on poses 1e-7 rad from those (the numpy code's decision; the
    compiled kernel's is checked against it below)."""
    from dhkin.ik import _general_readings as readings

    _numpy_only(monkeypatch)
    _, robot = arm
    ik = robot.ik_solver
    assert isinstance(ik, GeneralIK)
    rng = np.random.default_rng(123)
    special = rng.integers(-2, 3, size=(12, 6)) * (PI / 2)
    qs = np.vstack([rng.uniform(-PI, PI, size=(24, 6)), special,
                    special + 1e-7 * rng.standard_normal(special.shape)])  # fmt: skip
    poses = [robot.fk(q) for q in qs]
    calls = []
    collect = GeneralIK._collect

    def counted(self: GeneralIK, *args: object, **kwargs: object) -> bool:
        calls.append(1)
        return collect(self, *args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(GeneralIK, "_collect", counted)
    alone = [ik._solve_pose(T, None)[0] for T in poses]
    calls.clear()
    for T in poses[:24]:
        ik._solve_pose(T, None)
    assert len(calls) <= 26  # most random poses are solved by their first reading alone
    monkeypatch.setattr(readings, "_CONDITIONED", np.inf)  # never complete: both, always
    both = [ik._solve_pose(T, None)[0] for T in poses]
    for a, b in zip(alone, both):
        np.testing.assert_array_equal(a, b)


def test_an_eigenvalue_problem_lapack_does_not_converge_on_is_not_a_crash(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """LAPACK's QZ failing on a reading (it did once at a CRX pose of right angles) makes that
    reading solve the nearby poses instead, as a degenerate one does: every row is found; and
    failing on every reading and nearby pose is a typed error, never an empty answer."""
    from dhkin.ik import _resultant

    table = crx()
    robot = from_table(table)
    ik = robot.ik_solver
    assert isinstance(ik, GeneralIK)
    q = np.array([0.3, -0.7, 1.1, 0.4, -0.9, 2.0])
    T = robot.fk(q)
    _numpy_only(monkeypatch)  # LAPACK is the numpy code's
    expected = ik._solve_pose(T, None)[0]
    dggev = _resultant._DGGEV
    calls = []

    def failing_first(*args: object, **kwargs: object) -> tuple[object, ...]:
        calls.append(1)
        out = dggev(*args, **kwargs)
        return (*out[:-1], 4) if len(calls) == 1 else out  # info 4: QZ did not converge

    monkeypatch.setattr(_resultant, "_DGGEV", failing_first)
    rows = ik._solve_pose(T, None)[0]
    assert len(calls) > 1 and len(rows) == len(expected)
    np.testing.assert_allclose(rows, expected, atol=1e-9)
    assert contains(rows, q)
    # failing everywhere (every reading, every nearby pose): a typed error, not "no solution"
    monkeypatch.setattr(_resultant, "_DGGEV", lambda *a, **k: (*dggev(*a, **k)[:-1], 4))
    with pytest.raises(UnreachableError) as caught:
        robot.ik_all(T)
    assert caught.value.reason is UnreachableReason.NOT_CONVERGED
    assert "LAPACK did not converge" in str(caught.value)


def test_the_robot_api_keeps_the_contract() -> None:
    """ik_all, ik_solutions, ik and ik_batch on a general arm: 2π variants in the limits,
    branch names, the nearest row, the batch's slots, the typed failures."""
    table = jaco()
    wide = table_from_arrays(
        "jaco_wide", table.alpha, table.a, table.d, [-2 * PI] * 6, [2 * PI] * 6
    )
    robot = from_table(wide)
    narrow = from_table(table)
    q0 = np.array([0.3, -1.1, 0.9, 2.0, -0.7, 1.2])
    T = robot.fk(q0)
    canonical = narrow.ik_all(T)
    sol = robot.ik_solutions(T)
    assert isinstance(sol, GeneralIKSolutions)
    assert sol.n_branches == len(canonical)
    assert len(sol) == 2**6 * len(canonical)  # every angle has two variants in ±2π
    assert np.all(sol.q >= -2 * PI) and np.all(sol.q <= 2 * PI)
    assert np.abs(table.fk(np.asarray(sol.q)) - T).max() <= REACH_TOL
    assert set(sol.branch_names) == {f"solution {b}" for b in range(sol.n_branches)}
    assert all(names == () for names in sol.flag_names)
    np.testing.assert_allclose(robot.ik(T, q_seed=q0 + 0.01), q0, atol=1e-9)
    batch = narrow.ik_batch(np.stack([T, narrow.fk(q0 + 0.001)]), q_seed=q0)
    assert batch.q.shape == (2, 16, 6)
    assert batch.valid[:, 0].all()  # the seed's own solution, followed along the batch
    np.testing.assert_allclose(batch.q[0, 0], q0, atol=1e-9)
    np.testing.assert_allclose(batch.q[1, 0], q0 + 0.001, atol=1e-9)
    assert batch.valid.sum(axis=1)[0] == len(canonical)
    far = np.eye(4)
    far[:3, 3] = (5.0, 0.0, 0.0)
    assert robot.ik_all(far).shape == (0, 6)
    with pytest.raises(dhkin.UnreachableError) as info:
        robot.ik(far, q_seed=q0)
    assert info.value.reason is UnreachableReason.OUT_OF_REACH
    with pytest.raises(dhkin.InvalidInputError, match="T"):
        robot.ik_all(np.zeros((4, 4)))
    with pytest.raises(dhkin.InvalidInputError, match="q_seed"):
        robot.ik_solutions(T, q_seed=[0, 0])


def test_limits_filter_the_rows() -> None:
    table = crx()
    q0 = np.array([0.4, 0.3, -0.5, 1.0, 0.8, -0.2])
    boxed = table_from_arrays(
        "crx_boxed", table.alpha, table.a, table.d, q0 - 0.1, q0 + 0.1, convention="modified"
    )
    robot = from_table(boxed)
    T = robot.fk(q0)
    sol = robot.ik_solutions(T)
    assert len(sol) == 1 and sol.n_branches > 1
    np.testing.assert_allclose(sol.q[0], q0, atol=1e-9)
    with pytest.raises(dhkin.UnreachableError) as info:
        robot.ik(table.fk(q0 + np.array([2.0, 0, 0, 0, 0, 0])), q_seed=q0)
    assert info.value.reason is UnreachableReason.OUTSIDE_LIMITS


def test_a_singular_row_is_flagged() -> None:
    """The CRX stretched out (J3 at its elbow singularity): the row is flagged."""
    table = crx()
    robot = from_table(table)
    ik = robot.ik_solver
    assert isinstance(ik, GeneralIK)
    q = crx_elbow_singular(ik)
    sol = robot.ik_solutions(robot.fk(q), q_seed=q)
    assert contains(np.asarray(sol.q), q)
    row = int(np.abs(wrap(sol.q - q)).max(axis=1).argmin())
    assert sol.flags[row] & UNCLASSIFIED_SINGULAR
    assert "unclassified_singular" in flag_names(int(sol.flags[row]))


def test_chains_that_are_not_6r_keep_the_numeric_advice() -> None:
    with pytest.raises(dhkin.UnsupportedRobotError, match="use ik_numeric"):
        dhkin.load("panda").ik_all(np.eye(4))


def test_bad_construction_is_refused_with_typed_errors() -> None:
    table = jaco()
    five = table_from_arrays("five", table.alpha[:5], table.a[:5], table.d[:5], [-1] * 5, [1] * 5)
    with pytest.raises(dhkin.UnsupportedRobotError, match="6 revolute joints; the table has 5"):
        GeneralIK.from_table(five)
    with pytest.raises(dhkin.InvalidInputError, match="sing_tol"):
        GeneralIK.from_table(table, sing_tol=-1.0)
    robot = from_table(table)
    with pytest.raises(dhkin.InvalidInputError, match="lower <= upper"):
        GeneralIK.from_model(robot.model, "flange", [1.0] * 6, [0.0] * 6)
    ik = GeneralIK.from_table(table)
    assert ik.table is table and ik.branch_name(np.zeros(6), 3) == "solution 3"
    assert len(ik.readings) == 12


@pytest.mark.parametrize("name", ["jaco", "crx"])
def test_named_angles_are_solved(name: str) -> None:
    """Joint vectors made of 0, ±90° and 180° (home and drawing poses): a joint at π is an
    infinite root of the half-angle polynomial, and such poses of special arms can make the
    elimination degenerate (dependent equations, several solutions sharing a joint angle).
    Where the arm is not singular the vector is among the rows; where it is (the solutions
    may form a continuum), it is with the seed, and that row is flagged."""
    table = TABLES[name]()
    robot = from_table(table)
    rng = np.random.default_rng(5)
    named = np.array([0.0, PI / 2, -PI / 2, PI])
    for q0 in rng.choice(named, size=(40, 6)):
        T = table.fk(q0)
        sigma = np.linalg.svd(robot.jacobian(q0), compute_uv=False)[-1]
        if sigma > 1e-6:
            rows = robot.ik_all(T)
            assert contains(rows, q0), q0
            assert np.abs(table.fk(rows) - T).max() <= REACH_TOL
        else:
            sol = robot.ik_solutions(T, q_seed=q0)
            assert contains(np.asarray(sol.q), q0), q0
            row = int(np.abs(wrap(sol.q - q0)).max(axis=1).argmin())
            assert sol.flags[row] & UNCLASSIFIED_SINGULAR


def test_a_batch_along_a_path_keeps_each_slot_on_one_solution() -> None:
    """Poses 1 mm apart along a line: each slot's rows change by little from pose to pose (the
    slots follow the solutions), the first slot is the seed's, and a Cartesian line of the
    planner follows it."""
    from dhkin.traj.cartesian import cartesian_line, line_poses

    table = crx()
    robot = from_table(table)
    q0 = np.array([0.4, 0.3, -0.5, 1.0, 0.8, -0.2])
    T0 = robot.fk(q0)
    T1 = T0.copy()
    T1[:3, 3] += (0.05, 0.03, -0.04)
    poses = line_poses(T0, T1, np.linspace(0.0, 1.0, 71))
    batch = robot.ik_batch(poses, q_seed=q0)
    np.testing.assert_allclose(batch.q[0, 0], q0, atol=1e-9)
    both = batch.valid[1:] & batch.valid[:-1]
    jumps = np.abs(wrap(batch.q[1:] - batch.q[:-1])).max(axis=2)[both]
    assert jumps.max() < 0.05
    path = cartesian_line(robot, q0, T1, 1.0)
    assert np.abs(table.fk(path.q[-1]) - T1).max() <= REACH_TOL
