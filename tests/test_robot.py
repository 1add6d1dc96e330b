"""Robot: FK against the raw D-H product, Jacobians against finite differences, singularities."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import dhkin
from conftest import FK_ATOL, assert_pose_close, random_q
from dhkin.paper import TABLE2
from memory_cap import run_capped
from reference import (
    THETA3_FOLDED,
    THETA3_SHOULDER,
    THETA3_STRETCHED,
    chain_urdf,
    elementary_product,
)


def test_table2_from_pinocchio(m710: dhkin.Robot) -> None:
    T = m710.fk(m710.configuration("check"))
    assert np.abs(T - TABLE2).max() < 5e-4


def test_fk_equals_independent_dh_product(m710: dhkin.Robot) -> None:
    q = random_q(m710, 1000, seed=10)
    worst = max(np.abs(m710.fk(qi) - elementary_product(m710.dh, qi)).max() for qi in q)
    assert worst < 1e-12


def test_batch_fk_equals_single_pinocchio_fk(m710: dhkin.Robot, ur5: dhkin.Robot) -> None:
    for robot in (m710, ur5):
        q = random_q(robot, 200, seed=11)
        batch = robot.fk(q)
        assert batch.shape == (200, 4, 4)
        assert_pose_close(batch, np.stack([robot.fk(qi) for qi in q]))
    assert m710.fk(np.zeros((0, 6))).shape == (0, 4, 4)


def test_fk_of_another_frame(m710: dhkin.Robot) -> None:
    q = m710.configuration("home")
    T3 = m710.fk(q, frame="link_3")
    # link_3's frame is D-H frame 2 rotated by q3: the product of the first two rows times Rz(q3)
    links = m710.dh.link_transforms(q)
    c, s = math.cos(q[2]), math.sin(q[2])
    Rz = np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])
    assert_pose_close(T3, links[0] @ links[1] @ Rz)
    with pytest.raises(dhkin.UnknownFrameError, match="unknown frame 'nope'.*flange"):
        m710.fk(q, frame="nope")


def _fd_jacobian(robot: dhkin.Robot, q: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """Central differences of the tip pose: linear rows from positions, angular from log(R+ R-ᵀ)."""
    J = np.zeros((6, robot.n))
    for i in range(robot.n):
        dq = np.zeros(robot.n)
        dq[i] = h
        Tp, Tm = robot.fk(q + dq), robot.fk(q - dq)
        J[:3, i] = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
        J[3:, i] = pin.log3(Tp[:3, :3] @ Tm[:3, :3].T) / (2 * h)
    return J


@pytest.mark.parametrize("name", ["m710", "ur5", "panda"])
def test_jacobian_matches_finite_differences(name: str, request: pytest.FixtureRequest) -> None:
    robot = request.getfixturevalue(name)
    worst = 0.0
    for q in random_q(robot, 50, seed=12):
        J = robot.jacobian(q)
        assert J.shape == (6, robot.n)
        worst = max(worst, np.abs(J - _fd_jacobian(robot, q)).max())
    assert worst <= 1e-6


def test_batch_jacobian_and_manipulability(m710: dhkin.Robot) -> None:
    q = random_q(m710, 5, seed=13)
    Js = m710.jacobian(q)
    assert Js.shape == (5, 6, 6)
    for qi, Ji in zip(q, Js):  # the batch kernel against Pinocchio's single Jacobian
        np.testing.assert_allclose(Ji, m710.jacobian(qi), rtol=0, atol=FK_ATOL)
        assert m710.manipulability(qi) == pytest.approx(
            math.sqrt(np.linalg.det(Ji @ Ji.T)), rel=1e-9
        )


# ---- singularities: configurations derived by hand from Table 1 --------------------------------


def _sigma_min(robot: dhkin.Robot, q: np.ndarray) -> float:
    return float(np.linalg.svd(robot.jacobian(q), compute_uv=False)[-1])


@pytest.mark.parametrize(
    ("q_deg", "kind"),
    [
        ((10, 70, 40, 20, 0, 30), "wrist"),
        ((10, 70, math.degrees(THETA3_STRETCHED), 20, 50, 30), "elbow"),
        ((10, 70, math.degrees(THETA3_FOLDED), 20, 50, 30), "elbow"),
        ((10, 90, math.degrees(THETA3_SHOULDER), 20, 50, 30), "shoulder"),
    ],
)
def test_singularity_kinds(m710: dhkin.Robot, q_deg: tuple[float, ...], kind: str) -> None:
    q = np.radians(q_deg)
    assert m710.check_limits(q).ok
    report = m710.singularities(q)
    assert report.kinds == (kind,)
    assert report.measures[kind] < 1e-9
    # the independent check: the Jacobian really loses rank there
    assert _sigma_min(m710, q) < 1e-9
    assert report.manipulability < 1e-9 and report.condition_number > 1e8
    # and 3 degrees away on the joint that causes it, it no longer does
    joint = {"wrist": 4, "elbow": 2, "shoulder": 2}[kind]
    q_off = q.copy()
    q_off[joint] += math.radians(3)
    assert m710.singularities(q_off).kinds == ()
    assert _sigma_min(m710, q_off) > 1e-3


def test_a_path_s_check_of_kinds_is_the_report_s(m710: dhkin.Robot, ur5: dhkin.Robot,
                                                 panda: dhkin.Robot) -> None:  # fmt: skip
    """The kinds a Cartesian move checks at each sample (without the Jacobian where the arm's
    structure decides) are those of the whole report: at random configurations, at three of
    the singular ones above (wrist, elbow, shoulder) and 10⁻⁵ rad beside them, for tolerances
    around their measures."""
    from dhkin._robot_axes import singular_kinds

    wrist, elbow, shoulder = (10, 70, 40, 20, 0, 30), math.degrees(THETA3_STRETCHED), \
        math.degrees(THETA3_SHOULDER)  # fmt: skip
    singular = [np.radians(q) for q in (wrist, (10, 70, elbow, 20, 50, 30),
                                        (10, 90, shoulder, 20, 50, 30))]  # fmt: skip
    cases = [*random_q(m710, 200, seed=5), *singular, *(q + 1e-5 for q in singular)]
    seen = set()
    for q in cases:
        for tol in (1e-9, 1e-5, 1e-3, 0.3):
            kinds = m710.singularities(q, tol=tol).kinds
            assert singular_kinds(m710, q, tol) == kinds, (q, tol)
            seen.update(kinds)
    assert seen == {"wrist", "elbow", "shoulder"}
    for robot in (ur5, panda):  # no structure to read: the smallest singular value decides
        for q in [robot.configuration("home"), *random_q(robot, 20, seed=6)]:
            for tol in (1e-3, 0.3):
                assert singular_kinds(robot, q, tol) == robot.singularities(q, tol=tol).kinds
    with pytest.raises(dhkin.InvalidInputError, match="^tol: got -1"):
        singular_kinds(m710, np.zeros(6), -1.0)


def test_named_configurations_are_regular(m710: dhkin.Robot) -> None:
    for name in ("home", "check"):
        q = m710.configuration(name)
        assert m710.check_limits(q).ok
        assert m710.singularities(q).kinds == ()
        assert _sigma_min(m710, q) > 1e-2
    # q = 0 is not home: docs/paper.md#the-zero-joint-vector-is-not-home
    assert m710.singularities(np.zeros(6)).kinds == ("wrist",)


def test_structure_of_the_arm(m710: dhkin.Robot, ur5: dhkin.Robot, panda: dhkin.Robot) -> None:
    s = m710.structure
    assert s.spherical_wrist and s.parallel_23
    assert s.lateral_offset == pytest.approx(-0.003, abs=1e-12)  # d2 + d3
    assert not ur5.structure.spherical_wrist
    assert panda.structure is None  # 7 joints
    assert ur5.singularities(ur5.configuration("home")).kinds == ("unclassified",)


def test_wrist_center_is_the_dh_frame_4_origin(m710: dhkin.Robot) -> None:
    for q in random_q(m710, 20, seed=14):
        links = m710.dh.link_transforms(q)
        T04 = links[0] @ links[1] @ links[2] @ links[3]
        np.testing.assert_allclose(m710.wrist_center(q), T04[:3, 3], atol=1e-12)


def test_check_limits_names_joint_and_excess(m710: dhkin.Robot) -> None:
    q = np.radians([0, 150, 0, 0, -130, 0])
    report = m710.check_limits(q)
    assert not report.ok and not report
    assert [v.joint for v in report.violations] == ["J2", "J5"]
    assert report.violations[0].overshoot == pytest.approx(math.radians(15))
    assert report.violations[1].overshoot == pytest.approx(math.radians(5))
    assert "J2 = 150.0000 deg is 15.0000 deg above upper limit 135.0000 deg" in str(report)
    # fk still computes it: geometry allows it
    assert_pose_close(m710.fk(q), elementary_product(m710.dh, q))
    assert m710.check_limits(q, tol=math.radians(20)).ok
    mask = m710.within_limits(np.stack([q, m710.configuration("home")]))
    assert mask.tolist() == [False, True]


@pytest.mark.parametrize(
    ("q", "match"),
    [
        (
            [0.0] * 5,
            r"q: got \[0\.0, 0\.0, 0\.0, 0\.0, 0\.0\], expected a finite joint vector of "
            r"shape \(6,\).* \(shape is \(5,\)\)",
        ),
        (np.zeros((2, 7)), r"shape is \(2, 7\)"),
        (np.zeros((2, 3, 6)), r"shape is \(2, 3, 6\)"),
        ([0, 0, np.nan, 0, 0, 0], "contains NaN or inf"),
        ([0, 0, np.inf, 0, 0, 0], "contains NaN or inf"),
        ("0 0 0 0 0 0", "a string is not a number"),
        ([0, 0, "x", 0, 0, 0], "not numeric"),
        (None, "not numeric|shape is"),
    ],
)
def test_bad_q_raises_typed_error(m710: dhkin.Robot, q: object, match: str) -> None:
    for method in (m710.fk, m710.jacobian, m710.check_limits, m710.singularities):
        with pytest.raises(dhkin.InvalidInputError, match=match):
            method(q)


def test_unknown_configuration_lists_known(m710: dhkin.Robot) -> None:
    with pytest.raises(dhkin.InvalidInputError, match="expected one of check, home"):
        m710.configuration("ready")


def test_other_robots_keep_their_frames(ur5: dhkin.Robot, panda: dhkin.Robot) -> None:
    assert ur5.tip_frame == "tool0" and ur5.n == 6
    assert panda.tip_frame == "panda_hand_tcp" and panda.n == 7
    assert panda.joint_names == tuple(f"panda_joint{i}" for i in range(1, 8))
    assert panda.check_limits(panda.configuration("home")).ok
    # cross-check: fk equals Pinocchio's own framePlacement on a fresh data
    for robot in (ur5, panda):
        q = random_q(robot, 1, seed=15)[0]
        data = robot.model.createData()
        pin.forwardKinematics(robot.model, data, q)
        oMf = pin.updateFramePlacement(robot.model, data, robot.model.getFrameId(robot.tip_frame))
        assert_pose_close(robot.fk(q), oMf.homogeneous)


# ---- one source of truth, read-only -----------------------------------------------------------
def test_limits_names_and_configurations_are_read_only(m710: dhkin.Robot) -> None:
    for array in (m710.lower, m710.upper, m710.velocity_limit, m710.configurations["home"]):
        with pytest.raises(ValueError, match="read-only"):
            array[0] = 0.0
    for attribute in ("lower", "upper", "velocity_limit", "joint_names", "configurations", "dh"):
        with pytest.raises(AttributeError):
            setattr(m710, attribute, None)
    with pytest.raises(TypeError):
        m710.configurations["ready"] = np.zeros(6)  # type: ignore[index]
    q = m710.configuration("home")  # a copy, free to change
    q[0] = 1.0
    assert m710.configuration("home")[0] == 0.0
    # and they are the table's own numbers, the ones the closed-form IK uses
    np.testing.assert_array_equal(m710.lower, m710.dh.lower)
    np.testing.assert_array_equal(m710.upper, m710.dh.upper)
    np.testing.assert_array_equal(m710.velocity_limit, m710.dh.velocity)


def _shifted_table(table: dhkin.DHTable, **row2: float) -> dhkin.DHTable:
    from dataclasses import replace

    joints = list(table.joints)
    joints[1] = replace(joints[1], **row2)
    return replace(table, joints=tuple(joints))


def test_a_urdf_that_disagrees_with_its_table_is_refused(m710: dhkin.Robot) -> None:
    """Batched FK (the table) and single FK (Pinocchio) would otherwise give two answers."""
    from dhkin.registry import from_table

    other = dhkin.table_to_urdf(_shifted_table(m710.dh, d=-0.17))  # d2 off by 10 mm
    # what the two paths give for such a pair: the flange 10 mm apart
    model = pin.buildModelFromXML(other)
    data = model.createData()
    q = m710.configuration("check")
    pin.framesForwardKinematics(model, data, q)
    gap = np.linalg.norm(data.oMf[model.getFrameId("flange")].translation - m710.dh.fk(q)[:3, 3])
    assert gap == pytest.approx(0.01, abs=1e-9)
    with pytest.raises(dhkin.InvalidInputError, match=r"flange pose .* differ by 0\.01"):
        from_table(m710.dh, urdf=other)
    with pytest.raises(dhkin.InvalidInputError, match=r"J2 upper limits \[rad\] 2\.0"):
        from_table(m710.dh, urdf=dhkin.table_to_urdf(_shifted_table(m710.dh, upper=2.0)))
    with pytest.raises(dhkin.InvalidInputError, match=r"J2 velocity limits \[rad/s\] 1\.0"):
        from_table(m710.dh, urdf=dhkin.table_to_urdf(_shifted_table(m710.dh, velocity=1.0)))


def test_a_model_built_on_first_use_is_checked_against_its_table(m710: dhkin.Robot) -> None:
    """A function for the model (what the loaders give a D-H robot) is called on first use:
    the tip's FK, Jacobian, limits and singularities come from the table before that, and a
    model that disagrees with the table is refused then, as one given built is at once."""
    from dhkin.robot import Robot

    calls: list[int] = []

    def wrong() -> pin.Model:
        calls.append(1)
        return pin.buildModelFromXML(dhkin.table_to_urdf(_shifted_table(m710.dh, d=-0.17)))

    robot = Robot("lazy", wrong, "flange", dh=m710.dh)
    q = m710.configuration("check")
    np.testing.assert_array_equal(robot.fk(q), m710.fk(q))
    np.testing.assert_array_equal(robot.jacobian(q), m710.jacobian(q))
    assert robot.check_limits(q).ok and robot.structure == m710.structure
    assert robot.singularities(q).kinds == m710.singularities(q).kinds
    assert calls == []  # none of these needed the model
    tool = robot.with_tool(np.eye(4))
    for _ in range(2):  # refused on each use, never half-built
        with pytest.raises(dhkin.InvalidInputError, match=r"flange pose .* differ by 0\.01"):
            _ = tool.model
    assert calls == [1, 1]
    with pytest.raises(dhkin.InvalidInputError, match=r"flange pose .* differ by 0\.01"):
        Robot("eager", wrong(), "flange", dh=m710.dh)
    right = Robot("lazy", lambda: pin.buildModelFromXML(m710.urdf), "flange", dh=m710.dh)
    assert right.with_tool(np.eye(4)).model is right.model  # one model for the robot's copies
    assert right.frame_names == m710.frame_names


def test_unknown_speed_is_nan_in_the_robot_and_after_a_urdf_round_trip(tmp_path: Path) -> None:
    from dhkin.dh import table_from_arrays
    from dhkin.registry import from_table, from_urdf

    table = table_from_arrays(
        "nospeed", alpha=[1.2, 0.0], a=[0.3, 0.2], d=[0.1, 0.0], lower=[-2, -2], upper=[2, 2],
        velocity=[1.5, np.nan],
    )  # fmt: skip
    robot = from_table(table)
    assert robot.velocity_limit[0] == 1.5 and np.isnan(robot.velocity_limit[1])
    urdf = dhkin.write_urdf(table, tmp_path / "nospeed.urdf")
    assert 'velocity="10"' in urdf.read_text()  # the file needs a number: a placeholder
    again = from_urdf(urdf)
    assert again.velocity_limit[0] == 1.5 and np.isnan(again.velocity_limit[1])


# ---- 1-joint robots, tolerances, complex input --------------------------------------------------
def test_one_joint_robot_jacobian_and_singularity_report() -> None:
    from dhkin.dh import table_from_arrays
    from dhkin.registry import from_table

    robot = from_table(table_from_arrays("arm1", [0.0], [0.5], [0.2], [-3.0], [3.0]))
    q = np.array([0.7])
    J = robot.jacobian(q)
    assert J.shape == (6, 1)  # was (6,)
    # a link of 0.5 m turning about z: v = ω × r, ω = z
    np.testing.assert_allclose(J[:, 0], [-0.5 * math.sin(0.7), 0.5 * math.cos(0.7), 0, 0, 0, 1],
                               atol=1e-15)  # fmt: skip
    np.testing.assert_allclose(J, _fd_jacobian(robot, q), atol=1e-8)
    assert robot.jacobian(np.stack([q, q])).shape == (2, 6, 1)
    report = robot.singularities(q)
    assert report.singular_values == pytest.approx([math.sqrt(1.25)])
    assert report.kinds == () and robot.manipulability(q) == pytest.approx(math.sqrt(1.25))


@pytest.mark.parametrize("tol", [np.nan, -1e-3, "x", None, True, np.inf, [0.1], 1j])
def test_bad_tolerances_are_refused(m710: dhkin.Robot, tol: object) -> None:
    q = np.radians([0, 150, 0, 0, 0, 0])  # J2 out of range and a wrist singularity
    for method in (m710.check_limits, m710.within_limits, m710.singularities):
        with pytest.raises(dhkin.InvalidInputError, match=r"tol: got .*, expected a finite number"):
            method(q, tol=tol)  # type: ignore[operator]


def test_complex_bool_and_object_joint_vectors_are_refused(m710: dhkin.Robot) -> None:
    q = m710.configuration("check")
    assert not np.allclose(m710.fk(q + 1.0), m710.fk(q))  # the imaginary part matters
    cases = [
        (q + 1j, "complex numbers are not accepted"),
        (q.astype(complex), "complex numbers are not accepted"),
        ([True, False, True, False, True, False], "booleans are not numbers"),
        ([1.0, True, 0, 0, 0, 0], "booleans are not numbers"),
        (q.astype(object), "not numeric"),
        ([2**70] * 6, "not numeric"),
    ]
    deep: list = [0.0]
    for _ in range(100_000):
        deep = [deep]
    cases.append((deep, "not numeric"))
    for value, match in cases:
        for method in (m710.fk, m710.jacobian, m710.check_limits, m710.singularities,
                       m710.manipulability, m710.within_limits, m710.wrist_center):  # fmt: skip
            with pytest.raises(dhkin.InvalidInputError, match=match):
                method(value)


@settings(max_examples=40, deadline=None, derandomize=True)
@given(
    n=st.integers(1, 8),
    convention=st.sampled_from(["standard", "modified"]),
    seed=st.integers(0, 2**32 - 1),
)
def test_batched_and_single_fk_agree_for_random_tables(n: int, convention: str, seed: int) -> None:
    """Both FK paths serve the flange; for any table they give the elementary D-H product."""
    from dhkin.dh import table_from_arrays
    from dhkin.registry import from_table

    rng = np.random.default_rng(seed)
    table = table_from_arrays(
        "random", alpha=rng.uniform(-np.pi, np.pi, n), a=rng.uniform(-1, 1, n),
        d=rng.uniform(-1, 1, n), lower=-rng.uniform(0.1, 6, n), upper=rng.uniform(0.1, 6, n),
        convention=convention, theta_offset=rng.uniform(-np.pi, np.pi, n),  # type: ignore[arg-type]
    )  # fmt: skip
    robot = from_table(table)
    q = rng.uniform(robot.lower, robot.upper, size=(5, n))
    batch = robot.fk(q)
    for qi, Ti in zip(q, batch):
        assert_pose_close(Ti, elementary_product(table, qi))
        assert_pose_close(robot.fk(qi), elementary_product(table, qi))


def test_a_urdf_with_a_prismatic_joint_is_not_classified_as_6r() -> None:
    import warnings

    from dhkin.robot import Robot

    links = "".join(f'<link name="l{i}"/>' for i in range(7))
    joints = "".join(
        f'<joint name="j{i}" type="{"prismatic" if i == 3 else "revolute"}">'
        f'<parent link="l{i - 1}"/><child link="l{i}"/><origin xyz="0 0 0.1"/>'
        f'<axis xyz="0 {i % 2} {1 - i % 2}"/>'
        '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
        for i in range(1, 7)
    )
    model = pin.buildModelFromXML(f'<robot name="p">{links}{joints}</robot>')
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no division by the zero angular axis of J3
        robot = Robot("p", model, "l6")
    assert robot.structure is None
    # at q = 0 the J2, J4 and J6 axes are one line (the z axis): rank deficient
    assert robot.singularities(np.zeros(6)).kinds == ("unclassified",)
    T = np.eye(4)
    T[2, 3] = 0.6  # six 0.1 m offsets along z
    assert_pose_close(robot.fk(np.zeros(6)), T)


@pytest.mark.parametrize(
    "q",
    [[np.nan] * 6, [np.inf, -np.inf, 0, 0, 0, 0], [0, 0, -np.inf, 0, 0, 0], [1e308] * 5 + [np.nan]],
)
def test_the_fast_joint_vector_check_refuses_what_the_full_one_does(
    m710: dhkin.Robot, q: list[float]
) -> None:
    """One float64 joint vector takes a short path (an exact sum); it must refuse the same."""
    with pytest.raises(dhkin.InvalidInputError, match="contains NaN or inf"):
        m710.fk(np.array(q))
    huge = np.full(6, 1e308)  # finite, though its sum overflows: computed, not refused
    assert np.all(np.isfinite(m710.fk(huge)[:3, :3]))


# ------------------------------------------------------------------ the size of a model
def test_a_model_beyond_the_joint_cap_is_refused_before_any_data(tmp_path: Path) -> None:
    """A Robot built from a Pinocchio model directly (not through a loader) meets the same cap:
    the 1000-joint model is refused before a Data is made, in a child capped at 3 GiB (its Data
    would take more than 23 GiB)."""
    path = tmp_path / "chain1000.urdf"
    path.write_text(chain_urdf(1000))
    out = run_capped(f"""
        import json, pinocchio, dhkin
        from dhkin.robot import Robot

        model = pinocchio.buildModelFromXML(open({str(path)!r}).read())  # no Data: cheap
        try:
            Robot("big", model, "l1000")
            print(json.dumps(None))
        except dhkin.InvalidInputError as exc:
            print(json.dumps(str(exc)))
    """)
    assert out.returncode == 0, out.stderr[-3000:]
    assert json.loads(out.stdout.splitlines()[-1]) == (
        "model: got '1000 joints (1000 degrees of freedom)', expected a model of at most 64 "
        "joints and degrees of freedom (dhkin.dh.MAX_JOINTS)"
    )


def test_a_model_of_too_many_frames_is_refused() -> None:
    from dhkin.robot import Robot
    from dhkin.urdf import MAX_FRAMES

    model = pin.buildModelFromXML(chain_urdf(6, fixed=1100))  # Pinocchio itself has no cap
    assert model.nframes > MAX_FRAMES
    with pytest.raises(dhkin.InvalidInputError,
                       match=rf"^model: got '{model.nframes} frames', expected a model of at "
                             rf"most {MAX_FRAMES} frames$"):  # fmt: skip
        Robot("frames", model, "l6")


def test_every_data_of_a_robot_passes_the_memory_check(monkeypatch: pytest.MonkeyPatch) -> None:
    """Construction builds the building thread's Pinocchio Data, and each other thread builds its
    own on its first call, through the memory check: with (pretended) 1 kB available, both are
    refused with its error, naming the size."""
    import threading

    from dhkin import _memory
    from dhkin.robot import Robot

    model = pin.buildModelFromXML(chain_urdf(6))
    robot = Robot("chain", model, "l6")
    monkeypatch.setattr(_memory, "SMALL", 0)
    monkeypatch.setattr(_memory, "available_bytes", lambda: 1000)
    message = r"Pinocchio's Data of a model of 6 degrees of freedom needs about"
    with pytest.raises(dhkin.InsufficientMemoryError, match=message):
        Robot("chain", model, "l6")
    with pytest.raises(dhkin.InsufficientMemoryError, match=message):
        dhkin.load("m710ic50_paper")
    errors: list[BaseException] = []

    def first_call() -> None:
        try:
            robot.fk(np.zeros(6))
        except dhkin.InsufficientMemoryError as exc:
            errors.append(exc)

    thread = threading.Thread(target=first_call)
    thread.start()
    thread.join()
    assert len(errors) == 1 and re.search(message, str(errors[0]))
    # this thread's Data was built with the robot: its calls need no other
    np.testing.assert_allclose(robot.fk(np.zeros(6))[:3, 3], [0.6, 0, 0], atol=1e-15)


# ------------------------------------------------------------------ base and tool setters
@pytest.mark.parametrize("setter", ["with_base", "with_tool"])
def test_none_is_not_an_identity_transform(m710: dhkin.Robot, setter: str) -> None:
    """``with_tool(None)`` meant "no tool" without a word; the identity must be asked for."""
    argument = "T_world_base" if setter == "with_base" else "T_flange_tcp"
    framed = m710.with_base(_shifted()).with_tool(_shifted())
    message = (rf"^{argument}: got None, expected a finite homogeneous transform of shape "
               r"\(4, 4\) \(None is not a transform: np\.eye\(4\) ")  # fmt: skip
    with pytest.raises(dhkin.InvalidInputError, match=message):
        getattr(framed, setter)(None)
    cleared = getattr(framed, setter)(np.eye(4))  # asked for explicitly: the identity
    q = m710.configuration("check")
    T_base_flange = m710.fk(q)
    expected = T_base_flange @ _shifted() if setter == "with_base" else _shifted() @ T_base_flange
    assert_pose_close(cleared.fk(q), expected)


def _shifted() -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = (0.1, -0.2, 0.3)
    return T
