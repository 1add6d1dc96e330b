"""What the command says to a new user: defaults in --help, the right reason for a refusal,
units as the tables around them, progress that suits a log, and a live viewer that stays open."""

from __future__ import annotations

import io
import itertools
import os
import re
import signal
import subprocess
import sys
import urllib.request
from pathlib import Path

import numpy as np
import pytest

from conftest import M710_DIR, run_cli
from dhkin.cli._progress import _Bar

PAPER_ROBOT = "m710ic50_paper"


run = run_cli  # in this process; only the Ctrl-C test below needs a process of its own


@pytest.mark.parametrize(
    ("command", "shown"),
    [
        ("workspace", ["--n N  number of samples (default: 1000000)",
                       "--seed SEED  random seed (default: 0)",
                       "--voxel VOXEL  reachability voxel edge [m] (default: 0.15)",
                       "--out OUT  output folder (default: dhkin-workspace)"]),
        ("plan", ["(default: all)", "--joint JOINT  joint to plot and tabulate (1-based) "
                  "(default: 2)", "--rate RATE  CSV sample rate [Hz] (default: 100.0)",
                  "--out OUT  output folder (default: dhkin-plan)"]),
        ("demo", ["--out OUT  output folder (default: dhkin-demo)",
                  "(default: wait for Ctrl-C)"]),
    ],
)  # fmt: skip
def test_help_shows_the_defaults(command: str, shown: list[str]) -> None:
    result = run(command, "--help")
    assert result.returncode == 0
    text = " ".join(result.stdout.split())  # argparse wraps lines as the terminal allows
    for item in shown:
        assert " ".join(item.split()) in text, item


def test_a_missing_robot_file_is_not_an_unknown_robot(tmp_path: Path) -> None:
    result = run("fk", "--robot", "nothere.toml", "--config", "home", cwd=tmp_path)
    assert result.returncode == 2
    assert "--robot: got 'nothere.toml'" in result.stderr
    assert "file not found" in result.stderr and "unknown robot" not in result.stderr


def _three_waypoints(tmp_path: Path) -> Path:
    path = tmp_path / "w3.csv"
    path.write_text("0,90,0,0,90,0\n45,60,-20,0,40,120\n0,90,-10,0,-100,360\n")
    return path


def test_353_needs_exactly_four_waypoints(tmp_path: Path) -> None:
    w3 = _three_waypoints(tmp_path)
    result = run("plan", "--waypoints", str(w3), "--method", "hybrid_353",
                 "--out", str(tmp_path / "o"))  # fmt: skip
    assert result.returncode == 2
    assert "expected exactly 4 waypoints for --method hybrid_353" in result.stderr
    assert "3 rows" in result.stderr and "trajectories" not in result.stderr
    result = run("plan", "--waypoints", str(w3), "--all-joints", "--out", str(tmp_path / "o"))
    assert result.returncode == 0, result.stderr
    pngs = {p.name for p in (tmp_path / "o").glob("*_joints.png")}
    assert pngs == {"cubic_joints.png", "quintic_joints.png"}  # every joint, one panel each
    assert ("hybrid_353: not planned: the 3-5-3 needs exactly 4 waypoints (start, two vias, "
            "goal), got 3") in result.stdout  # fmt: skip
    assert "  cubic: within limits" in result.stdout


def test_limit_violations_are_in_degrees_like_the_table(tmp_path: Path) -> None:
    """The printed J5 acceleration peak of a fast cubic, against dense sampling of the same
    cubic segments built by hand (at rest at each waypoint: a0, a2 = 3Δ/T², a3 = −2Δ/T³)."""
    result = run(
        "plan",
        "--no-plots",
        "--method",
        "cubic",
        "--durations",
        "0.5",
        "--out",
        str(tmp_path / "o"),
    )
    assert result.returncode == 0, result.stderr
    block = result.stdout.split("cubic: EXCEEDS:")[1].split("\n\n")[0]
    lines = [line.strip() for line in block.strip().splitlines()]
    assert lines and all("rad" not in line for line in lines), lines
    assert ("(shortest plan of each method; velocity: given, acceleration: assumed, jerk: "
            "assumed)") in result.stdout  # fmt: skip
    line = next(x for x in lines if x.startswith("J5 acceleration peak"))
    peak = float(re.search(r"peak (\S+) deg/s\^2", line).group(1))
    assert re.search(r"% of the limit 625\.00 deg/s\^2\)$", line), line  # the table's value
    w = np.array(
        [
            [0, 90, 0, 0, 90, 0],
            [45, 60, -20, 0, 40, 120],
            [0, 110, -40, 0, -110, 240],
            [0, 90, -10, 0, -100, 360],
        ],
        dtype=float,
    )[:, 4]  # Table 5, J5 [deg]
    T = 0.5
    t = np.linspace(0.0, T, 20001)
    acc = [np.abs(6 * (b - a) / T**2 - 12 * (b - a) / T**3 * t).max() for a, b in
           itertools.pairwise(w)]  # fmt: skip
    assert peak == pytest.approx(max(acc), abs=0.01)


def test_ik_of_an_unsupported_robot_names_the_flag() -> None:
    result = run("ik", "--robot", "panda", "--config", "home")  # 7 joints: no closed form
    assert result.returncode == 2
    assert "use --numeric" in result.stderr and "ik_numeric" not in result.stderr


def _table(tmp_path: Path, keep_limits: bool, keep_source: bool) -> Path:
    text = (M710_DIR / "dh.toml").read_text()
    text = text.replace('name = "m710ic50_paper"', 'name = "mine"')
    if not keep_source:
        text = re.sub(r'limits_source = """.*?"""\n', "", text, flags=re.S)
    if not keep_limits:
        text = re.sub(r"^(acceleration|jerk) = .*\n", "", text, flags=re.M)
    path = tmp_path / f"mine_{keep_limits}_{keep_source}.toml"
    path.write_text(text)
    return path


def test_limit_sources_say_what_the_table_gives(tmp_path: Path) -> None:
    """A user's table that gives acceleration and jerk limits (and no ``limits_source``) was
    called "not given"; the embedded table's own text says "assumed"."""
    import dhkin
    from dhkin.cli._limits import _source_word

    given = _table(tmp_path, keep_limits=True, keep_source=False)
    result = run(
        "plan",
        "--no-plots",
        "--robot",
        str(given),
        "--method",
        "cubic",
        "--out",
        str(tmp_path / "o"),
    )
    assert result.returncode == 0, result.stderr
    assert "acceleration: given, jerk: given)" in result.stdout
    for keep_limits, keep_source, word in ((False, False, "not given"), (True, True, "assumed")):
        limits = dhkin.load(_table(tmp_path, keep_limits, keep_source)).limits()
        assert _source_word(limits, "acceleration") == _source_word(limits, "jerk") == word


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_in_a_log_has_no_carriage_returns(monkeypatch: pytest.MonkeyPatch) -> None:
    log = io.StringIO()  # not a terminal
    monkeypatch.setattr(sys, "stderr", log)
    bar = _Bar("sampling    ")
    for done in range(0, 1001):
        bar(done, 1000)
    assert "\r" not in log.getvalue()
    assert log.getvalue().splitlines() == [f"sampling: {p} % ({p * 10}/1000)"
                                           for p in (25, 50, 75, 100)]  # fmt: skip
    monkeypatch.setattr(sys, "stderr", terminal := _Terminal())
    _Bar("sampling")(500, 1000)
    assert terminal.getvalue().startswith("\rsampling [###############...")


def _sigint_default() -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_demo_live_holds_until_ctrl_c(tmp_path: Path) -> None:
    """The printed URL serves the page while the command waits; Ctrl-C ends it (status 130).
    The plan streams at 8 times real time (the pacing is the viewer's, tests/test_viewer.py):
    the stream step takes an eighth of the plan's duration."""
    proc = subprocess.Popen([sys.executable, "-m", "dhkin.cli", "demo", "--live", "--out",
                             str(tmp_path / "d"), "--playback-speed", "8"],
                            stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "PYTHONUNBUFFERED": "1"},
                            # as from a terminal: a runner started in the background by a shell
                            # inherits SIGINT ignored, and the command would keep ignoring it
                            preexec_fn=_sigint_default)  # fmt: skip
    try:
        assert proc.stdout is not None
        url = None
        for line in proc.stdout:
            match = re.search(r"live viewer: (http://127\.0\.0\.1:\d+/static/)", line)
            url = match.group(1) if match else url
            if "until Ctrl-C" in line:
                break
        else:
            pytest.fail("the demo ended without holding the viewer: " + proc.stderr.read())
        assert url is not None and "--hold SECONDS" in line
        with urllib.request.urlopen(url, timeout=10) as page:  # still served
            assert page.status == 200 and b"MeshCat" in page.read()
        assert proc.poll() is None
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=30)
        assert proc.returncode == 130 and "dhkin: interrupted" in err
        # paced, not sent at once: the 4.151 s plan (its last frame 1/60 s of plan time early
        # at most) took at least its eighth
        step = re.search(r"\[5/5\] streaming [^\n]*\.\.\. (\d+\.\d+) s", err)
        assert step is not None, err
        assert float(step.group(1)) >= (4.151 - 1 / 60) / 8
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
