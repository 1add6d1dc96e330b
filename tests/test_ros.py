"""Trajectories as ROS 2 ``trajectory_msgs/msg/JointTrajectory`` messages: the YAML read back by
an independent parser (PyYAML, what ``ros2 topic pub`` reads it with), its schema checked
strictly, every point against the plan, every via instant present, bad input refused; and the
journeys ``dhkin plan --ros`` and ``dhkin move --ros``."""

from __future__ import annotations

import itertools
import json
import math
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

import dhkin
from conftest import run_cli
from dhkin.errors import InvalidInputError
from dhkin.traj import Trajectory, _ros, hybrid_353, quintic_through, scale_to_limits
from dhkin.traj._ros import nanoseconds

TABLE5 = np.radians(
    [[0, 90, 0, 0, 90, 0], [45, 60, -20, 0, 40, 120], [0, 110, -40, 0, -110, 240],
     [0, 90, -10, 0, -100, 360]]
)  # fmt: skip
POINT_KEYS = {"positions", "velocities", "accelerations", "time_from_start"}
HEADER = {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""}


def read_yaml(text: str) -> Any:
    """YAML read by libyaml (PyYAML's C parser, safe loader): the same data as
    ``yaml.safe_load``, parsed by a reader that is not dhkin's writer, in a tenth of the time."""
    return yaml.load(text, Loader=yaml.CSafeLoader)


def _ns(t: float) -> int:
    """``t`` [s] in nanoseconds, rounded from its exact value (independently of dhkin)."""
    return round(Fraction(t) * 10**9)


def _is_int(x: Any) -> bool:
    return type(x) is int


def check_message(msg: Any, names: tuple[str, ...], duration: float) -> list[int]:
    """The schema of a JointTrajectory, strictly; the times of its points [ns]."""
    assert isinstance(msg, dict) and set(msg) == {"header", "joint_names", "points"}
    assert msg["header"] == HEADER and _is_int(msg["header"]["stamp"]["sec"])
    assert _is_int(msg["header"]["stamp"]["nanosec"]) and type(msg["header"]["frame_id"]) is str
    assert msg["joint_names"] == list(names) and all(type(n) is str for n in msg["joint_names"])
    times = []
    for point in msg["points"]:
        assert isinstance(point, dict) and set(point) == POINT_KEYS
        for key in ("positions", "velocities", "accelerations"):
            values = point[key]
            assert type(values) is list and len(values) == len(names)
            assert all(type(v) is float and math.isfinite(v) for v in values), values
        time = point["time_from_start"]
        assert set(time) == {"sec", "nanosec"}
        assert _is_int(time["sec"]) and _is_int(time["nanosec"])
        assert time["sec"] >= 0 and 0 <= time["nanosec"] < 10**9
        times.append(time["sec"] * 10**9 + time["nanosec"])
    assert times[0] == 0 and times[-1] == _ns(duration)
    assert all(b > a for a, b in itertools.pairwise(times)), "times strictly increasing"
    return times


def max_error(msg: dict[str, Any], traj: Trajectory) -> float:
    """The largest difference of a point from the plan's state at its time, relative to the
    largest value of its kind (positions, velocities, accelerations)."""
    ns = [p["time_from_start"]["sec"] * 10**9 + p["time_from_start"]["nanosec"]
          for p in msg["points"]]  # fmt: skip
    t = np.array([float(Fraction(n, 10**9)) for n in ns])  # the nearest double
    assert t[-1] - traj.duration <= 0.5e-9
    t[-1] = traj.duration  # the end, whose time may be rounded up past it
    worst = 0.0
    for key, expected in zip(("positions", "velocities", "accelerations"), traj.state(t)):
        got = np.array([p[key] for p in msg["points"]])
        scale = max(1.0, float(np.abs(expected).max()))
        worst = max(worst, float(np.abs(got - expected).max()) / scale)
    return worst


def grid_ns(duration: float, rate: float) -> set[int]:
    """The times of a grid at ``rate`` [ns]: k / rate from 0 and the end (exact fractions)."""
    step = Fraction(rate)
    count = math.floor(Fraction(duration) * step + Fraction(1, 10**9))
    out = {round(Fraction(k) / step * 10**9) for k in range(count + 1)}
    return out | {_ns(duration)}


@pytest.mark.parametrize("rate", [100.0, 300.0, 250.0, 7.0])
def test_the_yaml_is_the_message_and_every_point_is_the_plan(tmp_path: Path, rate: float) -> None:
    traj = hybrid_353(TABLE5, [2.0, 2.0, 2.0])
    names = ("joint_1", "joint_2", "joint_3", "joint_4", "joint_5", "joint_6")
    path = traj.to_ros_yaml(tmp_path / "plan.yaml", rate, names)
    assert path == tmp_path / "plan.yaml"
    msg = read_yaml(path.read_text())
    assert msg == traj.to_ros(rate, names)  # the plain data, read back float for float
    times = check_message(msg, names, traj.duration)
    vias = {_ns(b) for b in traj.breakpoints}
    assert vias <= set(times)  # every via instant, exactly
    assert set(times) == grid_ns(traj.duration, rate) | vias  # the grid, nothing else
    assert max_error(msg, traj) <= 1e-15
    # the vias of the 3-5-3 at whole seconds: the point there is the waypoint
    at = {t: i for i, t in enumerate(times)}
    for b, w in zip(traj.breakpoints, TABLE5):
        np.testing.assert_allclose(msg["points"][at[_ns(b)]]["positions"], w, rtol=0,
                                   atol=1e-15)  # fmt: skip


def test_a_time_scaled_plan_keeps_its_vias_off_the_grid(m710: dhkin.Robot) -> None:
    """Breakpoints at no whole nanosecond (time-scaled): each rounded once, a grid point on the
    same nanosecond dropped, no time twice."""
    traj = scale_to_limits(quintic_through(TABLE5, [2.0, 1.5, 2.5]), m710.limits()).trajectory
    assert any(b * 1e9 != round(b * 1e9) for b in traj.breakpoints)
    msg = traj.to_ros(100.0)
    times = check_message(msg, traj.joint_names, traj.duration)
    vias = {_ns(b) for b in traj.breakpoints}
    assert vias <= set(times) and set(times) == grid_ns(traj.duration, 100.0) | vias
    assert max_error(msg, traj) <= 1e-15
    # a grid point a nanosecond from a via would be a second point there: there is none
    assert len(times) == len(set(times))


def test_a_many_segment_plan_at_a_coarse_rate_has_every_breakpoint() -> None:
    rng = np.random.default_rng(3)
    w = rng.uniform(-1, 1, size=(40, 6))
    traj = quintic_through(w, rng.uniform(0.01, 0.3, size=39))
    msg = traj.to_ros(2.0, header=False)
    assert "header" not in msg
    msg["header"] = HEADER
    times = check_message(msg, traj.joint_names, traj.duration)
    assert {_ns(b) for b in traj.breakpoints} <= set(times)
    assert len(times) == len({_ns(b) for b in traj.breakpoints} | grid_ns(traj.duration, 2.0))
    assert max_error(msg, traj) <= 1e-15


def test_floats_read_back_exactly_whatever_their_form(tmp_path: Path) -> None:
    """``repr`` gives ``1e-05``, which YAML 1.1 reads as a string: written ``1.0e-05``."""
    values = [1e-05, 1e16, -1e-7, 5e-324, 1.7976931348623157e308, 0.1, -2.5e-300, 123456789.0]
    traj = Trajectory([0.0, 1.0], [[values]], joint_names=tuple(f"j{i}" for i in range(8)))
    msg = read_yaml(traj.to_ros_yaml(tmp_path / "x.yaml", 1.0).read_text())
    check_message(msg, traj.joint_names, 1.0)
    for point in msg["points"]:
        assert point["positions"] == values and point["velocities"] == [0.0] * 8
    plain = traj.to_ros(1.0)
    plain["points"][0]["velocities"][3] = -0.0  # the sign of a zero too
    back = read_yaml(_ros.to_yaml(plain))
    assert back == plain and math.copysign(1.0, back["points"][0]["velocities"][3]) == -1.0


def test_joint_names_are_quoted_and_default_to_the_trajectory_s(tmp_path: Path) -> None:
    odd = ("a: b", "- c", "'d'", '"e"', "f #g", "ü\\n")
    traj = hybrid_353(TABLE5, [1.0, 1.0, 1.0]).with_joint_names(odd)
    msg = read_yaml(traj.to_ros_yaml(tmp_path / "n.yaml", 10.0).read_text())
    assert msg["joint_names"] == list(odd)
    assert traj.to_ros(10.0)["joint_names"] == list(odd)


@pytest.mark.parametrize(
    ("time", "ns"),
    [(0.0, 0), (0.1, 100_000_000), (0.1 + 0.2, 300_000_000), (1.5e-9, 1), (2.5e-9, 3),
     (1 / 1024, 976_562), (3 / 1024, 2_929_688),  # exact halves: to the even nanosecond
     (2.000000000499999, 2_000_000_000), (2.0000000005000003, 2_000_000_001),
     (1e9 + 0.5, 10**18 + 500_000_000), (6.0, 6_000_000_000)],
)  # fmt: skip
def test_a_time_is_split_by_one_rounding(time: float, ns: int) -> None:
    assert nanoseconds(time) == ns == _ns(time)


def test_nanoseconds_agree_with_exact_rounding_of_random_times() -> None:
    rng = np.random.default_rng(7)
    times = np.concatenate([rng.uniform(0, 10, 2000), rng.uniform(0, 1e-6, 2000),
                            np.arange(2000) / 300.0])  # fmt: skip
    assert all(nanoseconds(float(t)) == _ns(float(t)) for t in times)


@pytest.mark.parametrize(
    ("kwargs", "argument"),
    [({"rate": 0.0}, "rate"), ({"rate": -100.0}, "rate"), ({"rate": math.nan}, "rate"),
     ({"rate": math.inf}, "rate"), ({"rate": "100"}, "rate"),
     ({"rate": 100.0, "joint_names": ("a", "b")}, "joint_names"),
     ({"rate": 100.0, "joint_names": ("a", "b", "c", "d", "e", 6)}, "joint_names"),
     ({"rate": 100.0, "joint_names": ("a", "a", "c", "d", "e", "f")}, "joint_names"),
     ({"rate": 100.0, "joint_names": "abcdef"}, "joint_names"),
     ({"rate": 100.0, "header": "yes"}, "header")],
)  # fmt: skip
def test_bad_input_is_refused_by_name(tmp_path: Path, kwargs: dict[str, Any],
                                      argument: str) -> None:  # fmt: skip
    traj = hybrid_353(TABLE5, [2.0, 2.0, 2.0])
    for call in (traj.to_ros, lambda **k: traj.to_ros_yaml(tmp_path / "x.yaml", **k)):
        with pytest.raises(InvalidInputError, match=f"^{argument}: got ") as info:
            call(**kwargs)
        assert info.value.argument == argument and "expected" in str(info.value)
    assert not (tmp_path / "x.yaml").exists()
    with pytest.raises(InvalidInputError, match="^rate: got 1000000000000.0, .*more than 10000000"):
        traj.to_ros(1e12)
    with pytest.raises(InvalidInputError, match="^path: "):
        traj.to_ros_yaml(b"x.yaml", 100.0)  # type: ignore[arg-type]


def test_breakpoints_within_a_nanosecond_share_one_point() -> None:
    """The fastest plan has phases shorter than a nanosecond; each time appears once."""
    traj = Trajectory([0.0, 1e-10, 0.5, 0.5 + 3e-10, 1.0], np.ones((4, 1, 2)))
    msg = traj.to_ros(10.0)
    times = check_message(msg, traj.joint_names, 1.0)
    assert times == [100_000_000 * k for k in range(11)]


# ------------------------------------------------------------------ the command line
def test_plan_writes_the_ros_trajectory_of_its_one_method(tmp_path: Path,
                                                          m710: dhkin.Robot) -> None:  # fmt: skip
    path = tmp_path / "plan.yaml"
    result = run_cli("plan", "--method", "hybrid_353", "--ros", str(path), "--rate", "50",
                     "--out", str(tmp_path / "o"))  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert (f"wrote the ROS 2 JointTrajectory (301 points: 50 Hz and the 4 breakpoints, 6 s) to "
            f"{path} (at the given durations" in result.stdout)  # fmt: skip
    msg = read_yaml(path.read_text())
    traj = Trajectory.from_dict(json.loads((tmp_path / "o" / "hybrid_353.json").read_text()))
    times = check_message(msg, m710.joint_names, traj.duration)
    assert {0, 2 * 10**9, 4 * 10**9, 6 * 10**9} <= set(times)
    assert len(times) == 301 and max_error(msg, traj) <= 1e-15
    for k, w in enumerate(TABLE5):  # the waypoints at the vias, in the robot's joint angles
        np.testing.assert_allclose(msg["points"][100 * k]["positions"], w, rtol=0, atol=1e-15)


def test_plan_with_ros_and_several_methods_is_refused_before_planning(tmp_path: Path) -> None:
    result = run_cli("plan", "--ros", str(tmp_path / "p.yaml"), "--out", str(tmp_path / "o"))
    assert result.returncode == 2 and result.stdout == ""
    assert result.stderr.startswith(
        f"dhkin: error: --ros: got '{tmp_path / 'p.yaml'}', expected "
        "one plan to write: --ros with one --method (5 to plan"
    )
    assert not (tmp_path / "o").exists() and not (tmp_path / "p.yaml").exists()
    result = run_cli("plan", "--method", "cubic", "--ros", str(tmp_path / "no" / "p.yaml"),
                     "--out", str(tmp_path / "o"))  # fmt: skip
    assert result.returncode == 2 and "--ros" in result.stderr and "no folder" in result.stderr
    assert not (tmp_path / "o").exists()


def test_plan_fastest_writes_its_plan_at_the_limits(tmp_path: Path) -> None:
    path = tmp_path / "fast.yaml"
    result = run_cli("plan", "--no-plots", "--method", "fastest", "--ros", str(path), "--out",
                     str(tmp_path / "o"))  # fmt: skip
    assert result.returncode == 0, result.stderr
    traj = Trajectory.from_dict(json.loads((tmp_path / "o" / "fastest_at_limits.json")
                                           .read_text()))  # fmt: skip
    msg = read_yaml(path.read_text())
    times = check_message(msg, traj.joint_names, traj.duration)
    assert {_ns(b) for b in traj.breakpoints} <= set(times) and max_error(msg, traj) <= 1e-15


def test_move_writes_its_ros_trajectory(tmp_path: Path) -> None:
    path = tmp_path / "move.yaml"
    result = run_cli("move", "--to", "1166", "403", "1425", "--to", "1166", "0", "1425",
                     "--blend", "50", "--ros", str(path), "--out", str(tmp_path / "m"))  # fmt: skip
    assert result.returncode == 0, result.stderr
    traj = Trajectory.from_dict(json.loads((tmp_path / "m" / "move.json").read_text()))
    msg = read_yaml(path.read_text())
    robot = dhkin.load("m710ic50")
    times = check_message(msg, robot.joint_names, traj.duration)
    vias = {_ns(b) for b in traj.breakpoints}
    assert vias <= set(times) and set(times) == grid_ns(traj.duration, 100.0) | vias
    assert max_error(msg, traj) <= 1e-15
    assert f"({len(times)} points: 100 Hz and the {len(traj.breakpoints)} breakpoints" in (
        result.stdout)  # fmt: skip


def _hermite_midpoints(msg: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """The times [s] halfway between consecutive points and the positions there of the quintic
    that matches position, velocity and acceleration at both points (what a
    joint_trajectory_controller's spline interpolation follows when all three are given)."""
    t = np.array([p["time_from_start"]["sec"] + p["time_from_start"]["nanosec"] * 1e-9
                  for p in msg["points"]])  # fmt: skip
    q, v, a = (np.array([p[k] for p in msg["points"]])
               for k in ("positions", "velocities", "accelerations"))  # fmt: skip
    h = np.diff(t)[:, None]
    # the quintic's coefficients c3, c4, c5 in local time from the end conditions
    d0 = q[1:] - q[:-1] - v[:-1] * h - a[:-1] * h**2 / 2
    d1 = v[1:] - v[:-1] - a[:-1] * h
    d2 = a[1:] - a[:-1]
    c3 = (20 * d0 - 8 * d1 * h + d2 * h**2) / (2 * h**3)
    c4 = (-30 * d0 + 14 * d1 * h - 2 * d2 * h**2) / (2 * h**4)
    c5 = (12 * d0 - 6 * d1 * h + d2 * h**2) / (2 * h**5)
    s = h / 2
    mid = q[:-1] + v[:-1] * s + a[:-1] * s**2 / 2 + c3 * s**3 + c4 * s**4 + c5 * s**5
    return t[:-1] + h[:, 0] / 2, mid


def test_a_controller_s_quintic_between_the_points_is_the_plan_itself() -> None:
    """Every interval between two points lies within one segment of the plan (each breakpoint is
    a point), so the quintic a controller fits to the two ends is the plan's own polynomial: a
    coarse rate loses nothing. Without the breakpoints (the bare grid) it does not hold."""
    traj = quintic_through(TABLE5, [2.0, 2.0, 2.0]).scaled(0.9)  # vias at 1.8 and 3.6 s
    times, mid = _hermite_midpoints(traj.to_ros(3.0))
    assert np.abs(mid - traj.evaluate(times)).max() < 1e-12
    bare = traj.to_ros(3.0)
    vias = {_ns(b) for b in traj.breakpoints[1:-1]}
    bare["points"] = [p for p in bare["points"] if p["time_from_start"]["sec"] * 10**9
                      + p["time_from_start"]["nanosec"] not in vias]  # fmt: skip
    times, mid = _hermite_midpoints(bare)
    assert np.abs(mid - traj.evaluate(times)).max() > 5e-4  # 0.86 mrad, 0.05 deg
