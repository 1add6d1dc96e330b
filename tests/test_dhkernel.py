"""The compiled D-H product (FK, tip positions, Jacobians) against Pinocchio's frames.

The reference is a Pinocchio model built here, joint by joint, from elementary rotations and
translations of each D-H row (no dhkin code: not the URDF writer, not the link product), so the
kernels are checked against an independent implementation for both conventions, with offsets,
on random tables and joint vectors (inside and far outside the limits).
"""

from __future__ import annotations

import copy
import math
import tracemalloc

import numpy as np
import pinocchio as pin
import pytest

import dhkin
from conftest import assert_pose_close
from dhkin import _dhnative, _memory
from dhkin.dh import table_from_arrays
from dhkin.errors import InsufficientMemoryError, InvalidInputError
from dhkin.registry import from_table
from dhkin.tolerances import BATCH_ATOL
from reference import random_joints, random_table, reference_model, rot_x, rot_z, translation

WORLD_ALIGNED = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


CASES = [(seed, convention) for convention in ("standard", "modified") for seed in range(12)]


@pytest.mark.parametrize(("seed", "convention"), CASES)
def test_fk_and_jacobian_equal_pinocchio_frames(seed: int, convention: str) -> None:
    table = random_table(seed, convention)
    model, fid = reference_model(table)
    data = model.createData()
    robot = from_table(table)
    Q = random_joints(table, 40, seed + 100)
    T_table, T_robot, J_robot = table.fk(Q), robot.fk(Q), robot.jacobian(Q)
    P = table._chain.positions(Q)
    for k, q in enumerate(Q):
        pin.framesForwardKinematics(model, data, q)
        T_ref = data.oMf[fid].homogeneous
        J_ref = pin.computeFrameJacobian(model, data, q, fid, WORLD_ALIGNED).reshape(6, table.n)
        assert_pose_close(T_table[k], T_ref)
        assert_pose_close(T_robot[k], T_ref)
        assert_pose_close(table.fk(q), T_ref)
        assert_pose_close(robot.fk(q), T_ref)
        assert_pose_close(P[k], T_ref[:3, 3])
        assert_pose_close(J_robot[k], J_ref)
        assert_pose_close(robot.jacobian(q), J_ref)
        # the axes the Jacobian's columns are built from: directions its angular rows, points o
        # with u × (p_tip - o) its linear rows
        u, o = table._chain.axes(q)
        assert_pose_close(u.T, J_ref[3:])
        assert_pose_close(np.cross(u, T_ref[:3, 3] - o).T, J_ref[:3])


@pytest.mark.parametrize("convention", ["standard", "modified"])
def test_the_compiled_axes_are_the_numpy_products(convention: str) -> None:
    """The compiled ``axes`` and the NumPy fallback a build without the kernels takes."""
    table = random_table(5, convention)
    chain = table._chain
    assert chain._single is not None
    fallback = copy.copy(chain)
    fallback._single = None
    for q in random_joints(table, 50, 9):
        for a, b in zip(chain.axes(q), fallback.axes(q), strict=True):
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-14)


def test_the_m710_tip_equals_its_pinocchio_model(m710: dhkin.Robot) -> None:
    """The robot's own (URDF-built) model, Jacobian and placement, against the kernels."""
    data, fid = m710.model.createData(), m710.model.getFrameId("flange")
    Q = random_joints(m710.dh, 200, 7)
    T, J = m710.fk(Q), m710.jacobian(Q)
    for k, q in enumerate(Q):
        pin.framesForwardKinematics(m710.model, data, q)
        assert_pose_close(T[k], data.oMf[fid].homogeneous)
        assert_pose_close(J[k], pin.computeFrameJacobian(m710.model, data, q, fid, WORLD_ALIGNED))
    assert m710.manipulability(Q[0]) == pytest.approx(
        math.sqrt(np.linalg.det(J[0] @ J[0].T)), rel=1e-9
    )


def test_any_layout_gives_the_same_answer_through_the_one_kernel_layout(m710: dhkin.Robot) -> None:
    """Fortran-ordered, strided, read-only and integer batches: the same numbers; the compiled
    kernels read one layout only (C-contiguous float64) and refuse the others themselves, so these
    reached them converted."""
    Q = random_joints(m710.dh, 300, 3)
    expected_T, expected_J = m710.fk(Q), m710.jacobian(Q)
    readonly = Q.copy()
    readonly.setflags(write=False)
    wide = np.zeros((300, 12))
    wide[:, ::2] = Q
    for layout in (np.asfortranarray(Q), wide[:, ::2], readonly, Q[::-1][::-1]):
        np.testing.assert_array_equal(m710.fk(layout), expected_T)
        np.testing.assert_array_equal(m710.jacobian(layout), expected_J)
        one = m710.dh.fk(layout[5])  # the one-q kernel
        np.testing.assert_allclose(one, expected_T[5], rtol=0, atol=BATCH_ATOL)
    np.testing.assert_array_equal(m710.fk(np.zeros((2, 6), dtype=int)), m710.fk(np.zeros((2, 6))))
    chain = m710.dh._chain
    for name, tail in (("fk", (4, 4)), ("jacobian", (6, 6)), ("positions", (3,))):
        with pytest.raises(TypeError, match="Q must be a C-contiguous"):
            getattr(_dhnative, name)(
                chain.P, False, np.asfortranarray(Q), np.empty((300, *tail)), 1
            )


@pytest.mark.parametrize("call", ["fk", "jacobian"])
def test_a_non_finite_joint_vector_in_a_batch_is_refused(m710: dhkin.Robot, call: str) -> None:
    fn = getattr(m710, call)
    Q = random_joints(m710.dh, 100_000, 1)
    Q[70_001, 3] = np.nan  # in the second block
    with pytest.raises(InvalidInputError, match=r"q: .*contains NaN or inf"):
        fn(Q)
    with pytest.raises(InvalidInputError, match=r"q: .*contains NaN or inf"):
        fn([0, 0, 0, 0, np.inf, 0])
    with pytest.raises(InvalidInputError, match=r"shape \(6,\) or \(N, 6\).*shape is \(3, 5\)"):
        fn(np.zeros((3, 5)))
    with pytest.raises(InvalidInputError, match=r"q: .*complex"):
        fn(np.zeros(6, dtype=complex))


def test_empty_batches(m710: dhkin.Robot, ur5: dhkin.Robot) -> None:
    for robot in (m710, ur5):
        assert robot.fk(np.zeros((0, 6))).shape == (0, 4, 4)
        assert robot.jacobian(np.zeros((0, 6))).shape == (0, 6, 6)
    assert m710.dh.fk(np.zeros((0, 6))).shape == (0, 4, 4)


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_pinocchio_batches_fill_one_array(name: str, request: pytest.FixtureRequest) -> None:
    """Robots without a D-H table: the batch equals Pinocchio one q at a time, any layout."""
    robot = request.getfixturevalue(name)
    rng = np.random.default_rng(4)
    Q = np.asfortranarray(rng.uniform(robot.lower, robot.upper, (30, robot.n)))
    T, J = robot.fk(Q), robot.jacobian(Q)
    data, fid = robot.model.createData(), robot.model.getFrameId(robot.tip_frame)
    for k, q in enumerate(np.ascontiguousarray(Q)):
        pin.framesForwardKinematics(robot.model, data, q)
        assert_pose_close(T[k], data.oMf[fid].homogeneous)
        assert_pose_close(J[k], pin.computeFrameJacobian(robot.model, data, q, fid, WORLD_ALIGNED))
    assert robot.fk(Q[0]) is not robot.fk(Q[0])  # a new array each call, not Pinocchio's buffer
    first = robot.fk(Q[0])
    robot.fk(Q[1])
    assert_pose_close(first, T[0])


def _peak(fn: object, *args: object) -> tuple[int, object]:
    tracemalloc.start()
    try:
        result = fn(*args)  # type: ignore[operator]
        return tracemalloc.get_traced_memory()[1], result
    finally:
        tracemalloc.stop()


@pytest.mark.parametrize(
    ("name", "call", "count"),
    [("m710ic50", "fk", 200_000), ("m710ic50", "jacobian", 100_000),
     ("ur5", "fk", 4000), ("ur5", "jacobian", 4000)],
)  # fmt: skip
def test_batches_peak_at_their_output(name: str, call: str, count: int) -> None:
    """The peak of the numpy allocations during a batch stays within 1.5 × the result (it used
    to concatenate blocks or stack per-q copies: ≥ 2 ×)."""
    robot = dhkin.load(name)
    Q = np.random.default_rng(0).uniform(robot.lower, robot.upper, (count, robot.n))
    getattr(robot, call)(Q[:2])  # load the kernel first
    peak, result = _peak(getattr(robot, call), Q)
    assert isinstance(result, np.ndarray)
    assert peak <= 1.5 * result.nbytes, (peak, result.nbytes)


@pytest.mark.parametrize("name", ["m710ic50", "ur5"])
def test_a_batch_that_cannot_fit_is_refused_before_allocating(
    name: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    robot = dhkin.load(name)
    Q = np.zeros((1000, robot.n))
    monkeypatch.setattr(_memory, "available_bytes", lambda: 100_000)  # limit 80 000 bytes
    monkeypatch.setattr(_memory, "SMALL", 0)  # check even requests this small
    with pytest.raises(InsufficientMemoryError, match=r"q: .*1000 poses .*needs about"):
        robot.fk(Q)
    with pytest.raises(InsufficientMemoryError, match=r"q: .*1000 Jacobians .*needs about"):
        robot.jacobian(Q)
    robot.fk(Q[:100])  # 12.8 kB fits
    if robot.dh is not None:
        with pytest.raises(InsufficientMemoryError, match=r"q: .*1000 poses"):
            robot.dh.fk(Q)


def test_link_transforms_are_the_kernel_links_and_the_elementary_product() -> None:
    table = random_table(3, "modified")
    q = random_joints(table, 1, 0)[0]
    L = table.link_transforms(q)
    T = np.eye(4)
    for j, Lk, qk in zip(table.joints, L, q):
        theta = qk + j.theta_offset
        elementary = rot_x(j.alpha) @ translation(j.a, 0, 0) @ rot_z(theta) @ translation(0, 0, j.d)
        assert_pose_close(Lk, elementary)
        T = T @ Lk
    assert_pose_close(T, table.fk(q))


def test_angles_beyond_the_reduction_range_use_libm() -> None:
    """Joint values of millions of radians (the compiled cosine hands over to libm's beyond
    4e6 rad): still Pinocchio's frames. Zero offsets, so that θ = q exactly in both."""
    table = table_from_arrays(
        "far", [0.4, -1.3, 2.0], [0.3, 0.0, -0.7], [0.1, 0.5, 0.0], [-3] * 3, [3] * 3
    )
    model, fid = reference_model(table)
    data = model.createData()
    Q = np.array([[3.9e6, 4.1e6, -5e6], [1e9, -2.5e8, 7.0], [-4.0e6, 4.0e6, 1e12]])
    T, J = table.fk(Q), from_table(table).jacobian(Q)
    for k, q in enumerate(Q):
        pin.framesForwardKinematics(model, data, q)
        assert_pose_close(T[k], data.oMf[fid].homogeneous)
        assert_pose_close(table.fk(q), T[k])
        assert_pose_close(J[k], pin.computeFrameJacobian(model, data, q, fid, WORLD_ALIGNED))


def test_the_compiled_cosine_and_sine_are_libms_to_rounding() -> None:
    rng = np.random.default_rng(9)
    near_quarters = np.arange(-200, 200) * (math.pi / 2)
    x = np.concatenate([
        rng.uniform(-7, 7, 20_000), rng.uniform(-4e6, 4e6, 5_000),
        near_quarters, near_quarters + 1e-9, near_quarters - 3e-13, [0.0, -0.0, math.pi / 4],
    ])  # fmt: skip
    cos_sin = np.empty((len(x), 2))
    _dhnative.cos_sin(x, cos_sin)
    assert np.abs(cos_sin[:, 0] - np.cos(x)).max() <= 4.5e-16
    assert np.abs(cos_sin[:, 1] - np.sin(x)).max() <= 4.5e-16
