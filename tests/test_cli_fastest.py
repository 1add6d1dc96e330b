"""``dhkin plan --method fastest``: the plan's certificate as the report prints it, and
``--restarts``, checked against what the command wrote (read back with the csv module), ruckig's
own rest-to-rest plans and the library's plan. In-process through ``dhkin.cli.main``."""

from __future__ import annotations

import csv
import itertools
import re
from pathlib import Path

import numpy as np
import pytest

import dhkin
from dhkin import cli
from dhkin.traj.fastest import fastest_plan

CERTIFICATE = re.compile(
    r"^  fastest: (?P<duration>[\d.]+) s \(stop at every waypoint (?P<stop>[\d.]+) s, lower "
    r"bound (?P<bound>[\d.]+) s: at most (?P<gap>[\d.]+) % above the fastest possible\); "
    r"searched with (?P<segments>\d+) segment plans and (?P<joints>\d+) joint plans, "
    r"(?P<restarts>\d+) restarts?$",
    re.M,
)


def _six_waypoints(tmp_path: Path, robot: dhkin.Robot) -> tuple[Path, np.ndarray]:
    """A random set of 6 waypoints [rad] (the set on which two restarts gain 0.39 %,
    tests/test_fastest_pairs.py) and its CSV file in degrees."""
    return _random_waypoints(tmp_path / "six.csv", robot, 34, 6)


def _random_waypoints(path: Path, robot: dhkin.Robot, seed: int,
                      k: int) -> tuple[Path, np.ndarray]:  # fmt: skip
    """``k`` random waypoints [rad] from ``seed`` (the benchmark's generator), written to the
    CSV file ``path`` in degrees, and read back as the command reads them."""
    lo, hi = robot.lower, robot.upper
    rng = np.random.default_rng(seed)
    w = np.clip(rng.uniform(0.6 * lo + 0.4 * hi - 0.5, 0.4 * lo + 0.6 * hi + 0.5,
                            size=(k, robot.n)), lo, hi)  # fmt: skip
    with path.open("w", newline="") as handle:
        csv.writer(handle).writerows(np.degrees(w).tolist())
    with path.open(newline="") as handle:  # what the command reads: the degrees written
        w = np.radians(np.array(list(csv.reader(handle)), dtype=float))
    return path, w


def _rest_to_rest(w: np.ndarray, limits: dhkin.JointLimits) -> float:
    """[s] ruckig's time-optimal motions from rest to rest between the waypoints, summed: the
    stop-at-every-waypoint plan, planned here without the library."""
    from ruckig import InputParameter, Result, Ruckig, Trajectory

    n = w.shape[1]
    otg, total = Ruckig(n), 0.0
    for q0, q1 in itertools.pairwise(w):
        inp = InputParameter(n)
        inp.current_position, inp.target_position = q0.tolist(), q1.tolist()
        inp.current_velocity = inp.current_acceleration = [0.0] * n
        inp.target_velocity = inp.target_acceleration = [0.0] * n
        inp.max_velocity = limits.velocity.tolist()
        inp.max_acceleration = limits.acceleration.tolist()
        inp.max_jerk = limits.jerk.tolist()
        traj = Trajectory(n)
        assert otg.calculate(inp, traj) == Result.Working
        total += traj.duration
    return total


def test_the_report_carries_the_certificate_and_restarts_shorten_the_plan(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], m710: dhkin.Robot
) -> None:
    """The journey of a user who wants the fastest plan and to know how good it is: the
    certificate line agrees with the CSV written, with ruckig's rest-to-rest plans and with
    the library's plan; ``--restarts 2`` writes the shorter plan it reports."""
    path, w = _six_waypoints(tmp_path, m710)
    limits = m710.limits()
    stop = _rest_to_rest(w, limits)
    reported = {}
    for restarts in (0, 2):
        out_dir = tmp_path / f"r{restarts}"
        status = cli.main(["plan", "--method", "fastest", "--waypoints", str(path), "--no-plots",
                           "--restarts", str(restarts), "--out", str(out_dir)])  # fmt: skip
        out = capsys.readouterr().out
        assert status == 0
        found = CERTIFICATE.search(out)
        assert found is not None, out
        line = {k: float(v) for k, v in found.groupdict().items()}
        assert line["restarts"] == restarts
        assert line["bound"] <= line["duration"] <= line["stop"]
        assert line["stop"] == pytest.approx(stop, abs=5e-5)  # printed to 0.1 ms
        assert line["gap"] == pytest.approx(100 * (line["duration"] / line["bound"] - 1), abs=0.01)
        with (out_dir / "fastest_at_limits.csv").open(newline="") as handle:
            rows = np.array(list(csv.reader(handle))[1:], dtype=float)
        assert rows[-1, 0] == pytest.approx(line["duration"], abs=5e-5)  # the plan written
        np.testing.assert_allclose(np.radians(rows[[0, -1], 1:7]), w[[0, -1]], atol=1e-9)
        plan = fastest_plan(w, limits, restarts=restarts)  # what the library plans
        assert line["duration"] == pytest.approx(plan.duration, abs=5e-5)
        assert (line["segments"], line["joints"]) == (plan.evaluations, plan.joint_evaluations)
        reported[restarts] = line["duration"]
    assert reported[2] < reported[0] * (1 - 3e-3)  # measured 0.39 % shorter


def test_without_restarts_the_report_says_how_many_the_default_ran(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], m710: dhkin.Robot
) -> None:
    """Without ``--restarts`` the command plans as the library does by default: one restart at
    10 waypoints (none at 6), which its certificate line reports beside the plan it wrote."""
    path, w = _random_waypoints(tmp_path / "ten.csv", m710, 8, 10)
    six, _ = _six_waypoints(tmp_path, m710)
    for source, restarts in ((path, 1), (six, 0)):
        out_dir = tmp_path / source.stem
        status = cli.main(["plan", "--method", "fastest", "--waypoints", str(source),
                           "--no-plots", "--out", str(out_dir)])  # fmt: skip
        out = capsys.readouterr().out
        assert status == 0
        found = CERTIFICATE.search(out)
        assert found is not None, out
        assert int(found["restarts"]) == restarts
    plan = fastest_plan(w, m710.limits())
    assert plan.restarts == 1
    with (tmp_path / "ten" / "fastest_at_limits.csv").open(newline="") as handle:
        rows = np.array(list(csv.reader(handle))[1:], dtype=float)
    assert rows[-1, 0] == pytest.approx(plan.duration, abs=5e-5)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--restarts", "-1"], "argument --restarts: got '-1', expected a whole number >= 0"),
        (["--restarts", "2.0"], "argument --restarts: got '2.0', expected a whole number >= 0"),
        (["--restarts", "many"], "argument --restarts: got 'many', expected a whole number >= 0"),
        (["--restarts", "1_0"], "argument --restarts: got '1_0', expected a whole number >= 0"),
        (["--restarts", "+3"], "argument --restarts: got '+3', expected a whole number >= 0"),
        (["--restarts", "2", "--method", "cubic", "quintic"],
         "--restarts: got 2, expected --restarts with --method fastest (or all): the restarts "
         "are the fastest plan's search (--method cubic quintic)"),
        (["--restarts", "100000", "--method", "fastest"],
         "--waypoints: got 'table5', expected at most 2 waypoints for --method fastest (4 "
         "waypoints would take about 400 min at about 6000 s per waypoint (measured: planning, "
         "exact checks, time scaling, with 100000 restarts); plan with at most 249 --restarts "
         "for 4 waypoints, or the path in parts of at most that many)"),
    ],
)  # fmt: skip
def test_bad_restarts_are_refused_before_planning(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str], message: str
) -> None:
    status = cli.main(["plan", *args, "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert status == cli.EXIT_BAD_INPUT
    assert err == f"dhkin: error: {message}\n"
    assert not (tmp_path / "o").exists()


def test_the_cap_of_the_fastest_plan_shrinks_with_its_restarts() -> None:
    """Each restart counts as one more search (measured 0.8 of one at 100 waypoints); the
    refusal's most restarts that fit is the last count whose cap holds the waypoints."""
    caps = [cli.waypoint_cap("fastest", [2.0], 100.0, 6, restarts) for restarts in (0, 1, 4)]
    assert caps == [1000, 500, 200]
    assert cli.waypoint_cap("fastest", [2.0], 100.0, 6, 249) == 4
    assert cli.waypoint_cap("fastest", [2.0], 100.0, 6, 250) == 3
    assert cli.waypoint_cap("cubic", [2.0], 100.0, 6, 4) == cli.waypoint_cap(
        "cubic", [2.0], 100.0, 6
    )  # the restarts are the fastest plan's alone
