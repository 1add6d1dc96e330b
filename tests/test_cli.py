"""The dhkin command's commands, run in-process through ``dhkin.cli.main`` (the installed entry
point once as a subprocess, as users run it)."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import dhkin
from conftest import M710_DIR, PAPER_ROBOT, run_cli
from dhkin.cli import main
from dhkin.paper import TABLE2

run = run_cli  # in-process: what the command prints and returns, without a start-up each


def test_entry_point_is_installed() -> None:
    exe = Path(sys.executable).with_name("dhkin")
    result = subprocess.run([str(exe), "--version"], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0 and result.stdout.strip() == f"dhkin {dhkin.__version__}"


def test_fk_human_output_reproduces_table2() -> None:
    result = run("fk", "--robot", PAPER_ROBOT, "30", "120", "30", "30", "30", "30")
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    assert lines[0].startswith(f"FANUC M-710iC/50 (paper table) ({PAPER_ROBOT}): frame 'flange'")
    start = lines.index("T_base_flange (rotation, translation [m]):") + 1
    matrix = np.array([[float(v) for v in line.split()] for line in lines[start : start + 4]])
    assert np.abs(matrix - TABLE2).max() < 5e-4
    assert "position [mm]: x 164.707  y 149.076  z 2371.685" in result.stdout
    assert "joint limits: all joints within limits" in result.stdout
    assert "singular: none" in result.stdout


def test_fk_json_equals_the_api(m710: dhkin.Robot) -> None:
    result = run(
        "fk", "--robot", PAPER_ROBOT, "--json", "--rad", "0.1", "1.2", "-0.3", "0.4", "0.5", "-2"
    )
    assert result.returncode == 0, result.stderr
    out = json.loads(result.stdout)
    q = np.array([0.1, 1.2, -0.3, 0.4, 0.5, -2])
    np.testing.assert_allclose(out["T_base_flange"], m710.fk(q), atol=1e-12)
    assert out["within_limits"] is True and out["singularities"] == []


def test_fk_named_configuration_and_limit_report() -> None:
    result = run("fk", "--robot", PAPER_ROBOT, "--config", "home", "--json")
    assert json.loads(result.stdout)["q_rad"] == pytest.approx(np.radians([0, 90, 0, 0, 90, 0]))
    result = run("fk", "--robot", PAPER_ROBOT, "0", "150", "0", "0", "90", "0")
    assert result.returncode == 0
    assert "J2 = 150.0000 deg is 15.0000 deg above upper limit 135.0000 deg" in result.stdout


def test_fk_other_robot() -> None:
    result = run("fk", "--robot", "ur5", "--config", "home", "--json")
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout)["frame"] == "tool0"


def test_urdf_command_writes_the_committed_file(tmp_path: Path) -> None:
    out = tmp_path / "m.urdf"
    result = run("urdf", str(M710_DIR / "dh.toml"), "-o", str(out))
    assert result.returncode == 0, result.stderr
    assert out.read_bytes() == (M710_DIR / f"{PAPER_ROBOT}.urdf").read_bytes()
    stdout = run("urdf", str(M710_DIR / "dh.toml"))
    assert stdout.stdout.encode() == out.read_bytes()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("fk", "1", "2", "3"), "q: got ['1', '2', '3'], expected 6 joint angles in deg"),
        (("fk", "1", "2", "3", "4", "5", "x"), "expected numbers (joint angles)"),
        (("fk", "--robot", "r2d2", "0"), "unknown robot 'r2d2'; known robots are m710ic50"),
        (("fk",), "expected 6 joint angles (deg) or --config NAME (known: check, home)"),
        (("fk", "--config", "ready"), "configuration: got 'ready', expected one of check, home"),
        (("fk", "--frame", "hand", "--config", "home"), "unknown frame 'hand'"),
        (("urdf", "missing.toml"), "missing.toml: file: missing, expected a readable file"),
        (("teleport",), "invalid choice: 'teleport'"),
    ],
)
def test_errors_are_one_line_without_traceback(
    args: tuple[str, ...], message: str, tmp_path: Path
) -> None:
    result = run(*args, cwd=tmp_path)
    assert result.returncode == 2
    assert result.stdout == ""
    assert result.stderr.count("\n") == 1 and result.stderr.startswith("dhkin: error: ")
    assert message in result.stderr
    assert "Traceback" not in result.stderr


def test_bad_table_field_on_the_command_line(tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text((M710_DIR / "dh.toml").read_text().replace('length = "mm"', 'length = "in"'))
    result = run("urdf", str(bad), "-o", str(tmp_path / "out.urdf"))
    assert result.returncode == 2
    assert "units.length: got 'in', expected one of m, cm, mm" in result.stderr
    assert not (tmp_path / "out.urdf").exists()


def test_ik_lists_every_solution_with_branches(m710: dhkin.Robot) -> None:
    result = run(
        "ik", "--robot", PAPER_ROBOT, "--config", "check", "--near", "30", "120", "30", "30", "30",
        "30",
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert (
        "32 solution(s) within the joint limits (8 of 8 branches reach the pose)" in result.stdout
    )
    rows = [line for line in result.stdout.splitlines() if re.match(r"\s*\*?\s*\d+\s+\w+/", line)]
    assert len(rows) == 32
    marked = [line for line in rows if line.lstrip().startswith("*")]
    assert len(marked) == 1 and "front/up/noflip" in marked[0]
    assert [float(v) for v in marked[0].split()[-6:]] == [30.0, 120.0, 30.0, 30.0, 30.0, 30.0]


def test_ik_json_from_position_and_rpy(m710: dhkin.Robot) -> None:
    result = run(
        "ik", "--robot", PAPER_ROBOT, "--xyz", "1166", "3", "1425", "--rpy", "180", "0", "180",
        "--json",
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    out = json.loads(result.stdout)
    T = np.array(out["T_base_flange"])
    np.testing.assert_allclose(T[:3, 3], [1.166, 0.003, 1.425])
    for q in out["solutions_rad"]:
        np.testing.assert_allclose(m710.fk(q), T, atol=1e-9)
    assert out["n_branches"] == 8 and len(out["branches"]) == len(out["solutions_rad"])


def test_ik_out_of_reach_and_numeric() -> None:
    result = run("ik", "--xyz", "3", "0", "0", "--m", "--rpy", "0", "0", "0")
    assert result.returncode == 1
    assert "no solution: out of reach" in result.stdout
    result = run(
        "ik", "--robot", "ur5", "--numeric", "--from-q", "10", "20", "30", "40", "50", "60"
    )
    assert result.returncode == 0, result.stderr
    assert "numeric" in result.stdout and "residual" in result.stdout
    result = run("ik", "--robot", "panda", "--config", "home")
    assert result.returncode == 2 and "closed-form IK needs 6 revolute joints" in result.stderr


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("ik",), "pose: got None, expected exactly one of --xyz"),
        (("ik", "--xyz", "1", "2", "3"), "orientation: missing|expected one of --rpy"),
        (("ik", "--config", "check", "--xyz", "1", "2", "3"), "expected exactly one of"),
        (("ik", "--xyz", "1", "2", "3", "--matrix", *["2"] * 9), "not orthonormal"),
    ],
)
def test_ik_bad_input(args: tuple[str, ...], message: str) -> None:
    result = run(*args)
    assert result.returncode == 2
    assert re.search(message, result.stderr), result.stderr
    assert "Traceback" not in result.stderr


def test_plan_writes_metrics_plots_and_csv(tmp_path: Path) -> None:
    result = run("plan", "--out", str(tmp_path / "out"), "--rate", "50")
    assert result.returncode == 0, result.stderr
    assert "4 waypoints, durations 2, 2, 2 s; joint 2" in result.stdout
    assert "time_optimal_353" in result.stdout and "C1,C1" in result.stdout
    files = {p.name for p in (tmp_path / "out").iterdir()}
    expected = {"cubic.csv", "hybrid_353.json", "hybrid_353_J2.png", "comparison_J2.png",
                "time_optimal_353_at_limits.csv", "time_optimal_353_at_limits.json"}  # fmt: skip
    assert expected <= files
    png = (tmp_path / "out" / "comparison_J2.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 20_000
    header = (tmp_path / "out" / "cubic.csv").read_text().splitlines()[0]
    assert "J2 velocity [deg/s]" in header
    # --no-plots: the same files but the figures, byte for byte, and says so
    bare = run("plan", "--out", str(tmp_path / "bare"), "--rate", "50", "--no-plots")
    assert bare.returncode == 0, bare.stderr
    kept = {p.name for p in (tmp_path / "bare").iterdir()}
    assert kept == {name for name in files if not name.endswith(".png")}
    assert {name for name in files if name.endswith(".png")} != set()
    for name in kept:
        assert (tmp_path / "bare" / name).read_bytes() == (tmp_path / "out" / name).read_bytes()
    assert (
        f"wrote {len(kept)} files" in bare.stdout and f"wrote {len(files)} files" in result.stdout
    )
    assert bare.stdout.split("\nwrote")[0] == result.stdout.split("\nwrote")[0]  # same report


def test_plots_are_a_yes_or_no(tmp_path: Path, m710: dhkin.Robot) -> None:
    from dhkin.plots import write_comparison
    from dhkin.traj.compare import compare_methods

    result = compare_methods(np.radians([[0.0] * 6, [10.0] * 6]), [1.0], m710.limits(),
                             ("cubic",), fastest=False, time_optimal=False)  # fmt: skip
    (tmp_path / "o").mkdir()
    written = write_comparison(result, tmp_path / "o", 1, plots=False)
    assert sorted(p.name for p in written) == ["cubic.csv", "cubic.json", "cubic_at_limits.csv",
                                              "cubic_at_limits.json"]  # fmt: skip
    (tmp_path / "p").mkdir()
    with pytest.raises(dhkin.InvalidInputError, match="plots: got 1, expected True or False"):
        write_comparison(result, tmp_path / "p", 1, plots=1)  # type: ignore[arg-type]
    with pytest.raises(dhkin.InvalidInputError, match="all_joints: got True"):
        write_comparison(result, tmp_path / "p", 1, all_joints=True, plots=False)
    assert list((tmp_path / "p").iterdir()) == []  # refused before any file


def test_plan_from_a_file_and_bad_files(tmp_path: Path) -> None:
    path = tmp_path / "w.csv"
    path.write_text("# two points [deg]\nJ1,J2,J3,J4,J5,J6\n0,90,0,0,90,0\n30,60,10,0,45,90\n")
    result = run("plan", "--waypoints", str(path), "--method", "quintic", "--durations", "1.5",
                 "--out", str(tmp_path / "o"))  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert "2 waypoints, durations 1.5 s" in result.stdout
    path.write_text("0,90,0\n")
    result = run("plan", "--waypoints", str(path), "--out", str(tmp_path / "o"))
    assert result.returncode == 2 and "6 angles per row" in result.stderr
    result = run("plan", "--durations", "2", "0", "2", "--out", str(tmp_path / "o"))
    assert result.returncode == 2 and "durations: got" in result.stderr
    result = run("plan", "--durations", "2", "2", "--out", str(tmp_path / "o"))
    assert result.returncode == 2 and "expected 3 finite segment duration(s)" in result.stderr
    assert "Traceback" not in result.stderr


def test_demo_runs_the_whole_job_and_streams_it_live(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The whole job, with ``--live --hold 0``: the summary, the files, the URL, the streaming
    step, then exit 0. The stream's real-time pacing is the viewer's (tests/test_viewer.py, and
    the demo in a subprocess in tests/test_cli_wording.py); here its frames go out as fast as
    they can."""
    from dhkin.viewer import Viewer

    stream = Viewer.stream
    monkeypatch.setattr(Viewer, "stream", lambda self, traj, rate=60.0, speed=1.0, realtime=True:
                        stream(self, traj, rate, speed, realtime=False))  # fmt: skip
    out = tmp_path / "demo"
    result = run("demo", "--out", str(out), "--live", "--hold", "0")
    assert result.returncode == 0, result.stderr
    text = result.stdout
    assert "reproduces Table 2 within 4.1e-04" in text
    assert "IK of that pose: 32 solutions within the joint limits on 8 branches" in text
    assert "Table 4: rows 11, 13 reach the pose; the other 14 do not" in text
    assert "time_optimal_353 4.151 s" in text
    # the fastest plan's certificate: its duration between the lower bound and stopping at every
    # waypoint (ruckig's rest-to-rest plans, checked against ruckig itself in test_cli_fastest)
    fastest = float(re.search(r"fastest (\d+\.\d+) s", text).group(1))  # type: ignore[union-attr]
    cert = re.search(r"fastest: (\d+\.\d{4}) s \(stop at every waypoint (\d+\.\d+) s, lower "
                     r"bound (\d+\.\d+) s: at most (\d+\.\d+) % above the fastest possible\)",
                     text)  # fmt: skip
    assert cert is not None, text
    duration, stop, bound, gap = (float(x) for x in cert.groups())
    assert duration == pytest.approx(fastest, abs=5e-4)  # the same plan as the durations line
    assert bound < duration < stop
    assert gap == pytest.approx(100 * (duration / bound - 1), abs=0.01)
    # the limit check includes the joint range (Table 5 stays inside it)
    assert "out of range [deg]" in text and "hybrid_353: within limits" in text
    assert "[4/5] writing plots" in result.stderr and "done in" in result.stderr
    files = {p.name for p in out.iterdir()}
    assert {"playback.html", "comparison_J2.png", "time_optimal_353_at_limits.csv", "cubic.json",
            "quintic_J2.png", "hybrid_353.csv", "comparison_at_limits_J2.png"} <= files  # fmt: skip
    html = (out / "playback.html").read_text()
    assert html.lstrip().startswith("<!DOCTYPE html>") and "MeshCat" in html
    assert re.search(r"live viewer: http://127\.0\.0\.1:\d+/static/", result.stdout)
    assert "[5/5] streaming" in result.stderr


def test_help_documents_the_exit_codes() -> None:
    result = run("--help")
    assert result.returncode == 0
    text = result.stdout
    assert "exit status:" in text
    for code in ("0 ", "1 ", "2 ", "3 ", "4 ", "130"):
        assert re.search(rf"^\s+{code.strip()}\s+\S", text, re.M), code
    assert "no solution" in text and "bad input" in text and "I/O error" in text
    assert "interrupted" in text


def test_readme_documents_the_same_exit_codes() -> None:
    from dhkin.cli import EXIT_CODES

    readme = (M710_DIR.parents[3] / "README.md").read_text()
    rows = re.findall(r"^\| (\d+) \| ", readme, re.M)
    assert sorted(map(int, rows)) == sorted(EXIT_CODES)


def test_progress_bar_redraws_a_bounded_number_of_times(monkeypatch: pytest.MonkeyPatch) -> None:
    import io

    from dhkin.cli._progress import _Bar

    class Terminal(io.StringIO):
        def isatty(self) -> bool:
            return True

    monkeypatch.setattr(sys, "stderr", Terminal())
    bar = _Bar("sampling")
    for done in range(1, 100_001):
        bar(done, 100_000)
    err = sys.stderr.getvalue()
    assert err.count("\r") <= 1001 and err.endswith("100000/100000\n")
    monkeypatch.setattr(sys, "stderr", Terminal())
    _Bar("empty")(0, 0)  # no division by zero for an empty job
    assert sys.stderr.getvalue().endswith("[##############################] 0/0\n")


def test_plan_reports_a_position_range_violation(tmp_path: Path, m710: dhkin.Robot) -> None:
    """In-range waypoints whose 3-5-3 leaves J5's and J2's range: `plan` said "within limits"."""
    from dhkin.traj import hybrid_353

    deg = [[0, 90, 0, 0, 90, 0], [0, 130, 0, 0, 120, 0], [0, 60, 0, 0, -120, 0],
           [0, 90, 0, 0, 90, 0]]  # fmt: skip
    path = tmp_path / "w.csv"
    path.write_text("\n".join(",".join(str(v) for v in row) for row in deg) + "\n")
    result = run("plan", "--no-plots", "--waypoints", str(path), "--durations", "4", "4", "4",
                 "--out", str(tmp_path / "o"), "--rate", "20")  # fmt: skip
    assert result.returncode == 0, result.stderr
    out = result.stdout
    assert "hybrid_353: within limits" not in out and "hybrid_353: EXCEEDS" in out
    assert "hybrid_353: not time-scaled" in out and "time_optimal_353: not time-scaled" in out
    # the printed extremes are the plan's own, by dense sampling
    traj = hybrid_353(np.radians(deg), [4, 4, 4])
    q = np.degrees(traj.evaluate(np.linspace(0, traj.duration, 400_001)))
    j5 = re.search(r"J5 position \S+ rad \((\S+) deg\).*past its lower limit", out)
    j2 = re.search(r"J2 position \S+ rad \((\S+) deg\).*past its upper limit", out)
    assert j5 and j2, out
    assert float(j5.group(1)) == pytest.approx(q[:, 4].min(), abs=0.006)
    assert float(j2.group(1)) == pytest.approx(q[:, 1].max(), abs=0.006)
    # the table's last column says how far past the range (J2 tabulated)
    row = next(line for line in out.splitlines() if line.startswith("hybrid_353 "))
    assert float(row.split()[-1]) == pytest.approx(q[:, 1].max() - 135, abs=0.001)


def test_plan_parses_every_row_as_numbers(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Rows with a letter were skipped: `1.5e1,…` vanished and 5 rows were planned as 4."""
    path = tmp_path / "w.csv"
    rows = ["0,90,0,0,90,0", "1.5e1,60,10,0,45,90", "30;70;-10;0;40;120  # a comment",
            "2E1,80,0,0,60,0", "0,90,0,0,90,0"]  # fmt: skip
    bom = "\ufeff"  # a UTF-8 byte-order mark, as spreadsheet programs write it
    path.write_text(bom + "J1,J2,J3,J4,J5,J6\n" + "\n".join(rows) + "\n", encoding="utf-8")
    result = run("plan", "--waypoints", str(path), "--method", "cubic", "--durations", "1",
                 "--out", str(tmp_path / "o"), "--rate", "10", "--no-plots")  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert "5 waypoints, durations 1, 1, 1, 1 s" in result.stdout
    csv = (tmp_path / "o" / "cubic.csv").read_text().splitlines()
    at_1s = [float(v) for v in csv[1 + 10].split(",")]  # t = 1 s: the second waypoint
    assert at_1s[0] == pytest.approx(1.0) and at_1s[1] == pytest.approx(15.0)
    bad = [
        ("0,90,0,0,90,0\nnan,60,10,0,45,90\n", r"line 2, column 1: got 'nan'"),
        ("0,90,0,0,90,0\n0,inf,10,0,45,90\n", r"line 2, column 2: got 'inf'"),
        ("0,90,0,0,90,0\nJ1,J2,J3,J4,J5,J6\n0,90,0,0,90,0\n", "line 2, column 1: got 'J1'"),
        ("0,90,0,0,90,0\n1,2x,3,4,5,6\n", "line 2, column 2: got '2x'"),
        ("J1,2,3,4,5,6\n0,90,0,0,90,0\n", "line 1, column 1: got 'J1'"),
        ("0,90,0,0,90,0\n0,90,0,0,90\n", "line 2: got .*6 angles"),
        ("0,90,0,0,90,0\n0,,0,0,90,0\n", "line 2, column 2: got ''"),
    ]
    path.write_bytes(b"\xff\xfe0,90\n")
    result = run("plan", "--no-plots", "--waypoints", str(path), "--out", str(tmp_path / "o"))
    assert result.returncode == 2 and "UTF-8" in result.stderr
    assert "Traceback" not in result.stderr
    for text, message in bad:  # in-process: each fails before planning, with one message
        path.write_text(text)
        assert (
            main(["plan", "--no-plots", "--waypoints", str(path), "--out", str(tmp_path / "o")])
            == 2
        )
        err = capsys.readouterr().err
        assert re.search(message, err), (text, err)


def test_plan_one_duration_for_every_segment(tmp_path: Path) -> None:
    result = run("plan", "--durations", "2", "--method", "quintic", "--out", str(tmp_path / "o"),
                 "--rate", "10", "--no-plots")  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert "4 waypoints, durations 2, 2, 2 s" in result.stdout


def test_plan_for_a_table_without_rate_limits(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A user's table with joint ranges but no speeds: `plan` raised on robot.limits()."""
    text = "\n".join(
        line
        for line in (M710_DIR / "dh.toml").read_text().splitlines()
        if not line.startswith(("velocity =", "acceleration =", "jerk ="))
    )
    table = tmp_path / "norates.toml"
    table.write_text(text)
    code = main(
        ["plan", "--no-plots", "--robot", str(table), "--out", str(tmp_path / "o"), "--rate", "10"]
    )
    out = capsys.readouterr().out
    assert code == 0, out
    assert "hybrid_353: within limits" in out  # the range is still checked
    assert "none: the robot gives no velocity, acceleration or jerk limit" in out


@pytest.mark.parametrize(
    "args",
    [
        ("fk", "90", "0", "0", "0", "-90", "0"),
        ("fk", "--controller", "90", "0", "0", "0", "-90", "0"),
        ("ik", "--from-q", "0", "0", "0", "0", "-90", "0"),
        ("ik", "--from-q", "-90", "0", "0", "0", "-90", "0"),
    ],
)
def test_no_rounding_residue_is_printed_as_minus_zero(args: tuple[str, ...]) -> None:
    # J1 = ±90 deg puts residue of about 1e-17 in x, the rotation and the pitch, and J5 = -90
    # deg in y and the yaw: each printed "-0.000" (check-ls: its test file)
    result = run(*args)
    assert result.returncode == 0, result.stderr
    numbers = re.findall(r"-?\d+\.\d+", result.stdout)
    assert numbers and not [v for v in numbers if float(v) == 0.0 and v.startswith("-")]
