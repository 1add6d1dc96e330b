"""``dhkin plan`` on many waypoints: only what was asked is planned, progress is shown on a
pipe, and what would not finish in about a minute is refused before it starts, naming
``--waypoints``, the count and the cap. In-process through ``dhkin.cli.main``."""

from __future__ import annotations

import csv
import re
from pathlib import Path

import numpy as np
import pytest

import dhkin
from dhkin import cli
from dhkin.traj import compare
from dhkin.traj.compare import compare_methods

PROGRESS = re.compile(r"^(planning|writing): \d+ % \(\d+/\d+\)$")


def _waypoints(tmp_path: Path, robot: dhkin.Robot, k: int) -> tuple[Path, np.ndarray]:
    """``k`` waypoints [deg] in the middle half of each joint's range, as a CSV file."""
    lo, hi = np.degrees(robot.lower), np.degrees(robot.upper)
    rng = np.random.default_rng(7)
    w = (lo + hi) / 2 + (hi - lo) / 4 * rng.uniform(-1.0, 1.0, (k, robot.n))
    path = tmp_path / f"w{k}.csv"
    with path.open("w", newline="") as handle:
        csv.writer(handle).writerows(w.tolist())
    return path, w


@pytest.fixture
def unasked(monkeypatch: pytest.MonkeyPatch) -> None:
    """The planners that find their own durations fail the test if they are run."""

    def refuse(*args: object, **kwargs: object) -> None:
        raise AssertionError("a planner that was not asked for ran")

    monkeypatch.setattr(compare, "fastest_plan", refuse)
    monkeypatch.setattr(compare, "time_optimal_353", refuse)


def test_cubic_on_1000_waypoints_plans_the_cubic_only_with_progress_on_a_pipe(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], m710: dhkin.Robot, unasked: None
) -> None:
    path, w = _waypoints(tmp_path, m710, 1000)
    out = tmp_path / "o"
    status = cli.main(["plan", "--method", "cubic", "--waypoints", str(path), "--rate", "1",
                       "--out", str(out)])  # fmt: skip
    captured = capsys.readouterr()
    assert status == 0, captured.err
    assert "1000 waypoints, durations 2 s each (999 segments); joint 2" in captured.out
    assert "fastest" not in captured.out and "time_optimal_353" not in captured.out
    # progress: plain lines on a stream that is not a terminal, ending at 100 %
    lines = captured.err.splitlines()
    assert "\r" not in captured.err and lines and all(PROGRESS.match(x) for x in lines), lines
    assert "planning: 100 % (2/2)" in lines and lines[-1] == "writing: 100 % (7/7)"
    assert {p.name for p in out.iterdir()} == {
        "cubic.csv", "cubic.json", "cubic_J2.png", "cubic_at_limits.csv",
        "cubic_at_limits.json", "comparison_J2.png", "comparison_at_limits_J2.png"}  # fmt: skip
    # every waypoint planned: at rest on waypoint k at t = 2k s (1 Hz rows, read back here)
    with (out / "cubic.csv").open(newline="") as handle:
        rows = np.array(list(csv.reader(handle))[1:], dtype=float)
    np.testing.assert_allclose(rows[::2, 0], 2.0 * np.arange(1000))
    np.testing.assert_allclose(rows[::2, 1:7], w, atol=1e-9)


def test_fastest_over_its_cap_is_refused_before_planning(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], m710: dhkin.Robot, unasked: None
) -> None:
    cap = cli.waypoint_cap("fastest", [2.0], 100.0, 6)
    assert cap == 1000
    path, _ = _waypoints(tmp_path, m710, cap + 500)
    status = cli.main(["plan", "--method", "fastest", "--waypoints", str(path),
                       "--out", str(tmp_path / "o")])  # fmt: skip
    err = capsys.readouterr().err
    assert status == cli.EXIT_BAD_INPUT and err.count("\n") == 1
    assert err.startswith(
        f"dhkin: error: --waypoints: got '{path}', expected at most 1000 "
        "waypoints for --method fastest (1500 waypoints would take about "
    )
    assert "s per waypoint (measured: planning, exact checks, time scaling)" in err
    assert "plan the path in parts of at most that many" in err
    assert not (tmp_path / "o").exists()


def test_cubic_cap_follows_the_rate_and_refuses_naming_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], m710: dhkin.Robot, unasked: None
) -> None:
    at_default = cli.waypoint_cap("cubic", [2.0], 100.0, 6)
    assert at_default == 3000  # as documented
    assert cli.waypoint_cap("quintic", [2.0], 100.0, 6) == 1900
    assert cli.waypoint_cap("cubic", [2.0], 10.0, 6) > at_default  # fewer CSV rows
    assert cli.waypoint_cap("cubic", [2.0], 1000.0, 6) < at_default
    assert cli.waypoint_cap("hybrid_353", [2.0], 100.0, 6) is None  # exactly 4 anyway
    path, _ = _waypoints(tmp_path, m710, 300)
    status = cli.main(["plan", "--method", "cubic", "--waypoints", str(path), "--rate", "5000",
                       "--out", str(tmp_path / "o")])  # fmt: skip
    err = capsys.readouterr().err
    cap = cli.waypoint_cap("cubic", [2.0], 5000.0, 6)
    assert status == cli.EXIT_BAD_INPUT and cap < 300
    assert f"expected at most {cap} waypoints for --method cubic (300 waypoints" in err
    assert "CSV rows at 5000 Hz" in err and "or with a lower --rate" in err


def test_all_leaves_out_what_is_over_its_cap_and_says_why(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], m710: dhkin.Robot,
    monkeypatch: pytest.MonkeyPatch, unasked: None,
) -> None:  # fmt: skip
    monkeypatch.setitem(cli.SECONDS_PER_WAYPOINT, "fastest", 6.0)  # a cap of 10
    path, _ = _waypoints(tmp_path, m710, 12)
    status = cli.main(["plan", "--no-plots", "--waypoints", str(path), "--rate", "5",
                       "--out", str(tmp_path / "o"), "--restarts", "0"])  # fmt: skip
    out = capsys.readouterr().out
    assert status == 0
    assert ("  fastest: not planned: 12 waypoints would take about 1 min at about 6 s per "
            "waypoint (measured: planning, exact checks, time scaling), more than the 10 it "
            "plans in about a minute") in out  # fmt: skip
    # by default 12 waypoints get one restart: it counts as one more search
    status = cli.main(["plan", "--no-plots", "--waypoints", str(path), "--rate", "5",
                       "--out", str(tmp_path / "o2")])  # fmt: skip
    out = capsys.readouterr().out
    assert status == 0
    assert ("  fastest: not planned: 12 waypoints would take about 2 min at about 12 s per "
            "waypoint (measured: planning, exact checks, time scaling, with 1 restart), more "
            "than the 5 it plans in about a minute") in out  # fmt: skip
    for name in ("cubic", "quintic"):  # planned, checked and time-scaled all the same
        assert re.search(rf"^  {name}: (within limits|EXCEEDS)", out, re.M)
        assert len(re.findall(rf"^{name} +\d", out, re.M)) == 2


def test_compare_methods_plans_only_what_is_asked_and_reports_each_step(
    m710: dhkin.Robot, unasked: None
) -> None:
    w = np.radians([[0, 90, 0, 0, 90, 0], [30, 60, -10, 0, 45, 90], [0, 90, 0, 0, 90, 0],
                    [10, 80, 5, 0, 60, 30]])  # fmt: skip
    steps: list[tuple[int, int]] = []
    result = compare_methods(
        w,
        2.0,
        m710.limits(),
        ("quintic",),
        fastest=False,
        time_optimal=False,
        progress=lambda d, t: steps.append((d, t)),
    )
    assert list(result.planned) == ["quintic"] and list(result.scaled) == ["quintic"]
    assert steps == [(1, 2), (2, 2)]
