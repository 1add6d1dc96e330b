"""Tip moves at a commanded speed, measured independently: the tip's positions and speeds from
forward kinematics of the joint trajectory (finite differences), distances to the commanded
lines, the exact limit check and the singularity measures."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import dhkin
from conftest import run_cli
from dhkin.errors import InvalidInputError, MissingLimitError
from dhkin.limits import JointLimits
from dhkin.traj import Trajectory, check
from dhkin.traj._cartesian_report import AT_LIMIT, NEAR_SINGULAR_TOL
from dhkin.traj.cartesian import cartesian_line
from dhkin.traj.cartesian_speed import CartesianMove, cartesian_move

RATE = 1000.0  # [Hz] the finite-difference sampling of the tip


def tip_samples(robot: dhkin.Robot, move: CartesianMove) -> tuple[np.ndarray, np.ndarray]:
    """Times, tip positions (FK) and the tip speed by central differences, at RATE."""
    traj = move.trajectory
    t = np.arange(0.0, traj.duration, 1.0 / RATE)
    T = robot.fk(traj.evaluate(t))
    return t, T


def fd_speed(t: np.ndarray, p: np.ndarray) -> np.ndarray:
    return np.linalg.norm(np.gradient(p, t, axis=0), axis=1)


def distance_to_segment(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ab = b - a
    u = np.clip((p - a) @ ab / (ab @ ab), 0.0, 1.0)
    return np.linalg.norm(p - (a + u[:, None] * ab), axis=1)


@pytest.fixture(scope="module")
def line(m710: dhkin.Robot):  # type: ignore[no-untyped-def]
    q0 = m710.configuration("home")
    T0 = m710.fk(q0)
    T1 = T0.copy()
    T1[:3, 3] += [-0.3, 0.5, -0.4]
    return q0, T0, T1, cartesian_line(m710, q0, T1, speed=0.5)


def test_a_line_at_half_a_metre_per_second(m710: dhkin.Robot, line) -> None:  # type: ignore[no-untyped-def]
    _, T0, T1, move = line
    assert isinstance(move, CartesianMove) and move.trajectory.method == "cartesian_move"
    limits = m710.limits()
    assert check(move.trajectory, limits).ok
    t, T = tip_samples(m710, move)
    p = T[:, :3, 3]
    v = fd_speed(t, p)
    length = float(np.linalg.norm(T1[:3, 3] - T0[:3, 3]))
    # never faster than commanded; at the commanded speed over the middle of the move
    assert v.max() <= 0.5 * 1.002
    middle = (t > 0.25 * t[-1]) & (t < 0.75 * t[-1])
    np.testing.assert_allclose(v[middle], 0.5, rtol=2e-3)
    # the duration: no shorter than the line at 0.5 m/s, plus start and stop ramps of < 0.2 s each
    assert length / 0.5 < move.trajectory.duration < length / 0.5 + 0.4
    # on the line (dense FK, not the samples the plan was built from) and at its ends, at rest
    assert distance_to_segment(p, T0[:3, 3], T1[:3, 3]).max() < 1e-6
    np.testing.assert_allclose(m710.fk(move.trajectory.evaluate(0.0)), T0, atol=1e-9)
    np.testing.assert_allclose(m710.fk(move.trajectory.evaluate(move.trajectory.duration)), T1,
                               atol=1e-9)  # fmt: skip
    np.testing.assert_allclose(move.trajectory.evaluate(0.0, 1), 0.0, atol=1e-12)
    np.testing.assert_allclose(move.trajectory.evaluate(move.trajectory.duration, 1), 0.0,
                               atol=1e-12)  # fmt: skip
    # the orientation does not change (the same at both ends)
    angles = [np.linalg.norm(pin.log3(T0[:3, :3].T @ R)) for R in T[::50, :3, :3]]
    assert max(angles) < 1e-6
    assert move.max_deviation < 1e-6 and move.max_orientation_error < 1e-6


def test_the_reported_speed_profile_and_slow_downs_match_the_tip(m710: dhkin.Robot, line) -> None:  # type: ignore[no-untyped-def]
    _, _, _, move = line
    traj = move.trajectory
    # the reported tip speed at the sample times against finite differences of FK
    h = 1e-5
    inner = (move.t > h) & (move.t < traj.duration - h)
    t = move.t[inner]
    fd = np.linalg.norm(m710.fk(traj.evaluate(t + h))[:, :3, 3]
                        - m710.fk(traj.evaluate(t - h))[:, :3, 3], axis=1) / (2 * h)  # fmt: skip
    np.testing.assert_allclose(move.tcp_speed[inner], fd, atol=1e-4)
    # slower than commanded only in the start and stop ramps, and the report covers them
    ts, T = tip_samples(m710, move)
    v = fd_speed(ts, T[:, :3, 3])
    slow = ts[v < 0.98 * 0.5]
    assert len(move.slowdowns) >= 2
    assert move.slowdowns[0].t_start == 0.0 and move.slowdowns[-1].t_end == traj.duration
    covered = np.zeros(len(slow), dtype=bool)
    for sd in move.slowdowns:
        covered |= (slow >= sd.t_start - 0.011) & (slow <= sd.t_end + 0.011)
        assert sd.t_end < 0.3 or sd.t_start > traj.duration - 0.3  # only near the ends
    assert covered.all()


def relaxed(limits: JointLimits, joint: int, factor: float) -> JointLimits:
    acc, jerk = limits.acceleration.copy(), limits.jerk.copy()
    acc[joint] *= factor
    jerk[joint] *= factor
    return JointLimits.create(limits.velocity, acc, jerk, limits.lower, limits.upper)


def test_too_fast_a_line_is_slowed_by_the_joint_it_names(m710: dhkin.Robot) -> None:
    """At 3 m/s the tip never reaches its speed: the report puts the ramps down to J3. Causally
    checked: relaxing J3's acceleration and jerk limits shortens the move, relaxing J5's does
    not."""
    q0 = m710.configuration("home")
    T1 = m710.fk(q0)
    T1[:3, 3] += [0.0, 1.2, -0.3]
    limits = m710.limits()
    move = cartesian_move(m710, q0, T1, 3.0)
    assert check(move.trajectory, limits).ok
    t, T = tip_samples(m710, move)
    assert fd_speed(t, T[:, :3, 3]).max() < 0.8 * 3.0  # the joints do not allow 3 m/s here
    causes = {(sd.cause, sd.joint) for sd in move.slowdowns}
    assert causes == {("start", 2), ("stop", 2)}
    faster = cartesian_move(m710, q0, T1, 3.0, limits=relaxed(limits, 2, 2.0))
    same = cartesian_move(m710, q0, T1, 3.0, limits=relaxed(limits, 4, 2.0))
    assert faster.trajectory.duration < 0.95 * move.trajectory.duration
    assert same.trajectory.duration == pytest.approx(move.trajectory.duration, rel=0.02)


def test_near_the_wrist_singularity_the_tip_slows_for_j4(m710: dhkin.Robot) -> None:
    qa = np.radians([0, 90, 0, 30, 20, 0])
    T1 = m710.fk(np.radians([0, 90, 0, 30, -20, 0]))
    T1[:3, 3] += [0.0, 0.01, 0.0]  # just beside the singular line
    move = cartesian_move(m710, qa, T1, 0.5)
    assert check(move.trajectory, m710.limits()).ok
    wrist = [sd for sd in move.slowdowns if sd.singularity == "wrist"]
    assert wrist and any(sd.joint == 3 for sd in wrist)
    # independently: the wrist measure is small there, and J4 spins at its speed limit
    sd = next(sd for sd in wrist if sd.cause == "velocity" and sd.joint == 3)
    tm = 0.5 * (sd.t_start + sd.t_end)
    q = move.trajectory.evaluate(tm)
    assert m710.singularities(q).measures["wrist"] < NEAR_SINGULAR_TOL
    assert abs(move.trajectory.evaluate(tm, 1)[3]) > AT_LIMIT * m710.limits().velocity[3]
    # the tip stays on the line even there
    _, T = tip_samples(m710, move)
    a, b = m710.fk(qa)[:3, 3], T1[:3, 3]
    assert distance_to_segment(T[:, :3, 3], a, b).max() < 1e-5


@pytest.fixture(scope="module")
def square(m710: dhkin.Robot):  # type: ignore[no-untyped-def]
    q0 = m710.configuration("home")
    T0 = m710.fk(q0)
    P = np.repeat(T0[None], 3, axis=0)
    P[0, :3, 3] += [0, 0.4, 0]
    P[1, :3, 3] += [0, 0.4, -0.4]
    P[2, :3, 3] += [0, 0, -0.4]
    sharp = cartesian_move(m710, q0, P, 0.5)
    blended = cartesian_move(m710, q0, P, 0.5, blend=0.1)
    return q0, np.concatenate([T0[None], P]), sharp, blended


def test_a_polyline_stops_at_sharp_corners_and_rounds_blended_ones(
    m710: dhkin.Robot, square
) -> None:  # type: ignore[no-untyped-def]
    _, corners, sharp, blended = square
    limits = m710.limits()
    assert check(sharp.trajectory, limits).ok and check(blended.trajectory, limits).ok
    pts = corners[:, :3, 3]

    def polyline_distance(p: np.ndarray) -> np.ndarray:
        return np.min([distance_to_segment(p, pts[i], pts[i + 1]) for i in range(3)], axis=0)

    # without blend: on the polyline, through each corner, at rest there
    t, T = tip_samples(m710, sharp)
    p = T[:, :3, 3]
    assert polyline_distance(p).max() < 1e-6
    v = fd_speed(t, p)
    for c in pts[1:3]:
        near = np.linalg.norm(p - c, axis=1)
        assert near.min() < 1e-6
        assert v[np.argmin(near)] < 0.01
    # with a 0.1 m blend: the corners are cut by the reported distance, at most the radius
    t, T = tip_samples(m710, blended)
    p = T[:, :3, 3]
    for i, c in enumerate(pts[1:3]):
        passing = np.linalg.norm(p - c, axis=1).min()
        assert passing == pytest.approx(blended.corner_deviation[i], abs=2e-4)
        assert 0.0 < passing < 0.1
    assert polyline_distance(p).max() < blended.corner_deviation.max() + 1e-4
    # ... and the move is shorter, keeping more of its speed through the corners
    assert blended.trajectory.duration < sharp.trajectory.duration
    v = fd_speed(t, p)
    corner_time = t[np.argmin(np.linalg.norm(p - pts[1], axis=1))]
    assert v[np.argmin(np.abs(t - corner_time))] > 0.1
    assert blended.max_deviation < 1e-4


def test_a_pure_rotation_runs_at_the_angular_speed(m710: dhkin.Robot) -> None:
    q0 = m710.configuration("home")
    T0 = m710.fk(q0)
    T1 = T0.copy()
    T1[:3, :3] = T0[:3, :3] @ pin.exp3(np.array([0.0, 0.0, 0.8]))
    move = cartesian_move(m710, q0, T1, 0.5, angular_speed=1.0)
    assert check(move.trajectory, m710.limits()).ok
    t, T = tip_samples(m710, move)
    assert np.linalg.norm(T[:, :3, 3] - T0[:3, 3], axis=1).max() < 1e-6  # the tip stays put
    angle = np.array([np.linalg.norm(pin.log3(T0[:3, :3].T @ R)) for R in T[:, :3, :3]])
    w = np.gradient(angle, t)
    assert w.max() <= 1.0 * 1.002
    middle = (t > 0.4 * t[-1]) & (t < 0.6 * t[-1])
    np.testing.assert_allclose(w[middle], 1.0, rtol=3e-3)
    assert move.trajectory.duration > 0.8


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"speed": 0.0}, "speed"),
        ({"speed": -1.0}, "speed"),
        ({"speed": 0.5, "blend": -0.1}, "blend"),
        ({"speed": 0.5, "angular_speed": 0.0}, "angular_speed"),
        ({"speed": 0.5, "rate": np.nan}, "rate"),
        ({"speed": 0.5, "limits": JointLimits.create(1.0, None, None, n_joints=6)},
         "acceleration"),
    ],
)  # fmt: skip
def test_bad_arguments_are_refused(m710: dhkin.Robot, kwargs: dict, match: str) -> None:  # type: ignore[type-arg]
    q0 = m710.configuration("home")
    T1 = m710.fk(q0)
    T1[:3, 3] += [0.0, 0.1, 0.0]
    with pytest.raises(InvalidInputError, match=match):
        cartesian_move(m710, q0, T1, **kwargs)


def test_cartesian_line_speed_arguments(m710: dhkin.Robot) -> None:
    q0 = m710.configuration("home")
    T1 = m710.fk(q0)
    T1[:3, 3] += [0.0, 0.1, 0.0]
    with pytest.raises(InvalidInputError, match="no duration"):
        cartesian_line(m710, q0, T1, 2.0, speed=0.5)
    with pytest.raises(InvalidInputError, match="speed"):
        cartesian_line(m710, q0, T1, angular_speed=1.0)
    with pytest.raises(InvalidInputError, match="poses"):
        cartesian_move(m710, q0, np.eye(3), 0.5)
    with pytest.raises(InvalidInputError, match="poses"):
        cartesian_move(m710, q0, "P[2]", 0.5)
    with pytest.raises(InvalidInputError, match="poses"):
        cartesian_move(m710, q0, np.zeros((2, 2, 4, 4)), 0.5)
    with pytest.raises(InvalidInputError, match="poses"):
        cartesian_move(m710, q0, m710.fk(q0), 0.5)  # the start pose itself: nothing to move


def test_a_looser_acceleration_limit_gives_no_longer_move(m710: dhkin.Robot) -> None:
    """The jerk window is chosen from the joints' speeds, not set to ``a_max / j_max``: with
    the window tied to the limit, 50 times the acceleration made a 0.2 m/s line 2.8 times as
    long (2.781 s → 7.675 s). Each move passes the exact check of the limits it was timed
    with; a higher limit costs at most the granularity of the windows tried (0.1 %)."""
    given = m710.limits()
    q0 = m710.configuration("home")
    line = m710.fk(q0)[None].copy()
    line[0, :3, 3] = [1.2, 0.0, 0.9]
    corners = np.repeat(m710.fk(q0)[None], 3, axis=0)
    corners[:, :3, 3] = [[1.3, 0.0, 1.0], [1.3, 0.3, 1.0], [1.0, 0.3, 1.2]]
    for poses, speed, blend in ((line, 0.2, 0.0), (corners, 0.5, 0.05)):
        durations = []
        for scale in (1.0, 2.0, 50.0):
            limits = JointLimits.create(given.velocity, given.acceleration * scale, given.jerk,
                                        given.lower, given.upper)  # fmt: skip
            move = cartesian_move(m710, q0, poses, speed, blend=blend, limits=limits)
            assert check(move.trajectory, limits).ok
            durations.append(move.trajectory.duration)
        assert max(durations[1:]) <= durations[0] * 1.001, durations


def test_a_urdf_robot_s_timed_line_takes_the_limits_it_lacks(ur5: dhkin.Robot) -> None:
    """UR5's URDF gives no acceleration limit: ``cartesian_line(..., speed=)`` names ``limits``,
    and with ``limits=`` the line is timed under them, within every one and on the line."""
    q0 = np.radians([0.0, -90.0, 90.0, -90.0, -90.0, 0.0])
    T1 = ur5.fk(q0).copy()
    T1[:3, 3] += [0.1, 0.0, 0.0]
    with pytest.raises(
        MissingLimitError,
        match="^a timed Cartesian move needs velocity and "
        "acceleration limits, and ur5 gives no acceleration limit for J1 ",
    ) as info:
        cartesian_line(ur5, q0, T1, speed=0.25)
    assert info.value.argument == "limits" and list(info.value.missing) == ["acceleration"]
    assert "limits=dhkin.limits.JointLimits" in str(info.value)
    given = ur5.limits()
    limits = JointLimits.create(given.velocity, 4.0, 40.0, given.lower, given.upper)
    move = cartesian_line(ur5, q0, T1, speed=0.25, limits=limits)
    assert check(move.trajectory, limits).ok
    traj = move.trajectory
    T_end = ur5.fk(traj.evaluate(traj.duration))  # forward kinematics of what was planned
    np.testing.assert_allclose(T_end, T1, atol=1e-9)
    _, T = tip_samples(ur5, move)
    p = T[:, :3, 3] - ur5.fk(q0)[:3, 3]
    assert np.abs(p[:, 1:]).max() < 1e-6  # on the x line
    with pytest.raises(InvalidInputError, match="^limits: got"):
        cartesian_line(ur5, q0, T1, 2.0, limits=limits)


def test_a_tip_acceleration_limit_holds_along_the_path(m710: dhkin.Robot, line) -> None:  # type: ignore[no-untyped-def]
    q0, _, T1, fast = line
    move = cartesian_move(m710, q0, T1, 0.5, tcp_acceleration=1.0)
    assert check(move.trajectory, m710.limits()).ok
    t, T = tip_samples(m710, move)
    v = fd_speed(t, T[:, :3, 3])
    accel = np.gradient(v, t)
    assert np.abs(accel[5:-5]).max() <= 1.0 * 1.03  # [m/s²], finite differences of FK
    assert move.trajectory.duration > fast.trajectory.duration
    # at 1 m/s² the tip needs at least 0.5 s to reach 0.5 m/s and 0.5 s to stop
    length = float(np.linalg.norm(T1[:3, 3] - T[0, :3, 3]))
    assert move.trajectory.duration >= length / 0.5 + 0.5 - 1e-6


def test_cli_move_at_500_mm_per_second(m710: dhkin.Robot, tmp_path: Path) -> None:
    out = tmp_path / "move"
    result = run_cli("move", "--robot", "m710ic50_paper", "--to", "866", "503", "1025", "--speed",
                     "500", "--out", str(out))  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert "at 500 mm/s" in result.stdout and "joint limits: within" in result.stdout
    assert "slower: t = 0.000" in result.stdout
    traj = Trajectory.from_dict(json.loads((out / "move.json").read_text()))
    assert check(traj, m710.limits()).ok
    np.testing.assert_allclose(traj.evaluate(0.0), m710.configuration("home"), atol=1e-12)
    end = m710.fk(traj.evaluate(traj.duration))
    np.testing.assert_allclose(end[:3, 3], [0.866, 0.503, 1.025], atol=1e-9)
    np.testing.assert_allclose(end[:3, :3], m710.fk(m710.configuration("home"))[:3, :3],
                               atol=1e-9)  # fmt: skip
    t = np.arange(0.0, traj.duration, 1e-3)
    v = fd_speed(t, m710.fk(traj.evaluate(t))[:, :3, 3])
    assert v.max() <= 0.5 * 1.002 and np.median(v) == pytest.approx(0.5, rel=2e-3)
    header = (out / "move.csv").read_text().splitlines()[0]
    assert header.startswith("t [s],J1 position [deg],J2 position [deg]")


def test_cli_move_refuses_bad_input_and_reports_an_unreachable_line(tmp_path: Path) -> None:
    result = run_cli("move", "--to", "1166", "403", "1425", "--speed", "-1", "--out",
                     str(tmp_path / "a"))  # fmt: skip
    assert result.returncode == 2 and "--speed" in result.stderr
    result = run_cli("move", "--to", "5000", "0", "0", "--out", str(tmp_path / "b"))
    assert result.returncode == 1 and "leaves the workspace" in result.stderr
    assert "Traceback" not in result.stderr


def test_cli_move_moves_the_tcp_of_the_given_tool(tmp_path: Path) -> None:
    """``--tool`` and ``--base``: the targets are TCP positions in the world frame; the end
    configuration puts that TCP (independently composed here) at the target, and the path stays
    on the TCP's line, not the flange's."""
    from dhkin.fanuc import xyzwpr_to_pose

    out = tmp_path / "move"
    result = run_cli("move", "--robot", "m710ic50_paper", "--tool", "0", "0", "250", "0", "0",
                     "0", "--base", "100", "-50", "300", "0", "0", "30", "--to", "900", "700",
                     "1100", "--out", str(out))  # fmt: skip
    assert result.returncode == 0, result.stderr
    paper = dhkin.load("m710ic50_paper")
    T_flange_tcp = np.eye(4)
    T_flange_tcp[2, 3] = 0.25
    T_world_base = xyzwpr_to_pose([100, -50, 300, 0, 0, 30])
    traj = Trajectory.from_dict(json.loads((out / "move.json").read_text()))
    t = np.linspace(0.0, traj.duration, 101)
    T_world_tcp = T_world_base @ paper.fk(traj.evaluate(t)) @ T_flange_tcp
    p = T_world_tcp[:, :3, 3]
    np.testing.assert_allclose(p[-1], [0.9, 0.7, 1.1], atol=1e-9)
    line = p[-1] - p[0]
    off = p - p[0] - np.outer((p - p[0]) @ line / (line @ line), line)
    assert np.abs(off).max() < 1e-6  # [m] the TCP moved straight


def test_a_line_s_timing_arguments_are_refused_by_the_one_missing_or_extra(
    m710: dhkin.Robot,
) -> None:
    """``limits`` belongs to the timed line: without ``speed`` the error names what is wrong,
    the missing ``speed`` (with ``angular_speed``) or the extra ``limits`` (with ``duration``)."""
    q0 = m710.configuration("check")
    T1 = m710.fk(q0).copy()
    T1[:3, 3] += [0.0, 0.1, 0.0]
    limits = m710.limits()
    cases = [({"angular_speed": 1.0, "limits": limits}, "speed"),
             ({"duration": 1.0, "limits": limits}, "limits"),
             ({"speed": 0.2, "duration": 1.0}, "duration")]  # fmt: skip
    for kwargs, argument in cases:
        with pytest.raises(InvalidInputError) as info:
            cartesian_line(m710, q0, T1, **kwargs)
        assert info.value.argument == argument, (kwargs, str(info.value))


def test_a_repeated_pose_keeps_the_blend_of_the_corner_it_sits_on(m710: dhkin.Robot) -> None:
    """``poses`` A, A, B: the repeated A is no corner (a line of no length), so the corner at A
    is blended as for A, B; its entry in ``corner_deviation`` is 0 and the corner's own the
    same. Before, both corners around it were taken as stops and the blend dropped."""
    q0 = m710.configuration("check")
    A = m710.fk(q0).copy()
    A[:3, 3] += [0.0, 0.3, 0.0]
    B = A.copy()
    B[:3, 3] += [-0.2, 0.0, 0.0]
    once = cartesian_move(m710, q0, np.stack([A, B]), 0.5, blend=0.05)
    twice = cartesian_move(m710, q0, np.stack([A, A, B]), 0.5, blend=0.05)
    assert once.corner_deviation is not None and once.corner_deviation[0] > 0.01
    assert twice.corner_deviation is not None
    np.testing.assert_array_equal(twice.corner_deviation, [once.corner_deviation[0], 0.0])
    assert twice.trajectory.duration == once.trajectory.duration
    t = np.linspace(0.0, once.trajectory.duration, 101)
    np.testing.assert_array_equal(twice.trajectory.evaluate(t), once.trajectory.evaluate(t))
    assert check(twice.trajectory, m710.limits()).ok
