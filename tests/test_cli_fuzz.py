"""Hostile command lines: every command with bad values, run through ``dhkin.cli.main``.

Each case must end with one line on stderr, no traceback, and a documented exit status (never
``EXIT_INTERNAL``: an unexpected exception is a bug this table exists to find). The few cases
that need a real process (signals, an unwritable cache) are in ``test_cli_faults.py``.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from conftest import M710_DIR
from dhkin import cli
from dhkin.cli import _models

NAN6 = ["nan"] * 6
BAD_NUMBERS = {
    "nan": "nan",
    "inf": "inf",
    "-inf": "-inf",
    "huge": "1e400",
    "tiny-negative": "-1e308",
    "word": "abc",
    "empty": "",
}


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory) -> dict[str, str]:
    d = tmp_path_factory.mktemp("fuzz")
    (d / "binary.toml").write_bytes(bytes(range(256)) * 64)
    (d / "binary.csv").write_bytes(b"\x00\xff\xfe" * 1000)
    (d / "empty.csv").write_text("")
    (d / "ragged.csv").write_text("0,90,0,0,90,0\n1,2,3\n")
    (d / "nan.csv").write_text("0,90,0,0,90,0\nnan,0,0,0,0,0\n")
    (d / "one.csv").write_text("0,90,0,0,90,0\n")
    (d / "three.csv").write_text("0,90,0,0,90,0\n30,60,10,0,45,90\n0,90,0,0,90,0\n")
    (d / "a_file").write_text("x")
    (d / "folder").mkdir()
    big = d / "big.csv"
    with big.open("wb") as handle:  # sparse: larger than any input file dhkin reads
        handle.truncate(cli.MAX_INPUT_BYTES + 1)
    return {
        "dir": str(d),
        "binary_toml": str(d / "binary.toml"),
        "binary_csv": str(d / "binary.csv"),
        "empty_csv": str(d / "empty.csv"),
        "ragged_csv": str(d / "ragged.csv"),
        "nan_csv": str(d / "nan.csv"),
        "one_csv": str(d / "one.csv"),
        "three_csv": str(d / "three.csv"),
        "file": str(d / "a_file"),
        "folder": str(d / "folder"),
        "big": str(big),
    }


def _cases() -> list[tuple[str, list[str], set[int]]]:
    B, IO = cli.EXIT_BAD_INPUT, cli.EXIT_IO
    table = str(M710_DIR / "dh.toml")
    c: list[tuple[str, list[str], set[int]]] = [
        ("no command", [], {B}),
        ("unknown command", ["teleport"], {B}),
        ("unknown option", ["fk", "--warp", "9"], {B}),
        ("fk no angles", ["fk"], {B}),
        ("fk too few", ["fk", "1", "2", "3"], {B}),
        ("fk too many", ["fk", *["1"] * 7], {B}),
        ("fk angles and config", ["fk", "--config", "home", *["1"] * 6], {B}),
        ("fk unknown config", ["fk", "--config", "nope"], {B}),
        ("fk unknown frame", ["fk", "--frame", "hand", "--config", "home"], {B}),
        ("fk empty frame", ["fk", "--frame", "", "--config", "home"], {B}),
        ("fk unknown robot", ["fk", "--robot", "r2d2", *["0"] * 6], {B}),
        ("fk missing robot file", ["fk", "--robot", "{dir}/none.toml", *["0"] * 6], {B}),
        ("fk robot is a folder", ["fk", "--robot", "{folder}/", *["0"] * 6], {B}),
        ("fk robot /dev/zero", ["fk", "--robot", "/dev/zero", *["0"] * 6], {B}),
        ("fk robot binary", ["fk", "--robot", "{binary_toml}", *["0"] * 6], {B}),
        ("fk robot too big", ["fk", "--robot", "{big}", *["0"] * 6], {B}),
        ("fk robot long path", ["fk", "--robot", "/" + "x" * 5000 + ".toml", *["0"] * 6], {B}),
        ("ik no pose", ["ik"], {B}),
        ("ik two poses", ["ik", "--config", "check", "--xyz", "1", "2", "3"], {B}),
        ("ik xyz nan", ["ik", "--xyz", "nan", "0", "0", "--rpy", "0", "0", "0"], {B}),
        ("ik xyz inf", ["ik", "--xyz", "inf", "0", "0", "--rpy", "0", "0", "0"], {B}),
        ("ik xyz word", ["ik", "--xyz", "a", "0", "0", "--rpy", "0", "0", "0"], {B}),
        ("ik rpy nan", ["ik", "--xyz", "1", "0", "1", "--rpy", "nan", "0", "0"], {B}),
        ("ik matrix not rotation", ["ik", "--xyz", "1", "2", "3", "--matrix", *["2"] * 9], {B}),
        ("ik matrix nan", ["ik", "--xyz", "1", "2", "3", "--matrix", *["nan"] * 9], {B}),
        ("ik matrix count", ["ik", "--xyz", "1", "2", "3", "--matrix", "1", "0"], {B}),
        ("ik from-q count", ["ik", "--from-q", "1", "2"], {B}),
        ("ik from-q nan", ["ik", "--from-q", *NAN6], {B}),
        ("ik near count", ["ik", "--config", "check", "--near", "1"], {B}),
        ("ik near nan", ["ik", "--config", "check", "--near", *NAN6], {B}),
        (
            "ik out of reach",
            ["ik", "--xyz", "9", "0", "0", "--m", "--rpy", "0", "0", "0"],
            {cli.EXIT_NO_SOLUTION},
        ),
        ("ik no closed form", ["ik", "--robot", "panda", "--config", "home"], {B}),
        ("workspace n 0", ["workspace", "--n", "0", "--out", "{dir}/w"], {B}),
        ("workspace n -5", ["workspace", "--n", "-5", "--out", "{dir}/w"], {B}),
        ("workspace n word", ["workspace", "--n", "many", "--out", "{dir}/w"], {B}),
        ("workspace n 1e9", ["workspace", "--n", "1000000000000", "--out", "{dir}/w"], {B}),
        ("workspace n 2**70", ["workspace", "--n", str(2**70), "--out", "{dir}/w"], {B}),
        ("workspace seed -1", ["workspace", "--seed", "-1", "--out", "{dir}/w"], {B}),
        ("workspace voxel 0", ["workspace", "--voxel", "0", "--out", "{dir}/w"], {B}),
        ("workspace voxel nan", ["workspace", "--voxel", "nan", "--out", "{dir}/w"], {B}),
        ("workspace voxel -1", ["workspace", "--voxel", "-1", "--out", "{dir}/w"], {B}),
        ("workspace voxel 1e-4", ["workspace", "--voxel", "1e-4", "--out", "{dir}/w"], {B}),
        ("workspace orientations 0", ["workspace", "--orientations", "0", "--out", "{dir}/w"], {B}),
        (
            "workspace orientations huge",
            ["workspace", "--orientations", "100000000000", "--out", "{dir}/w"],
            {B},
        ),
        (
            "workspace scheduler garbage",
            [
                "workspace",
                "--n",
                "10",
                "--voxel",
                "1",
                "--scheduler",
                "garbage",
                "--out",
                "{dir}/w",
            ],
            {B},
        ),
        (
            "workspace scheduler no port",
            ["workspace", "--n", "10", "--voxel", "1", "--scheduler", "tcp://", "--out", "{dir}/w"],
            {B},
        ),
        (
            "workspace timeout nan",
            [
                "workspace",
                "--n",
                "10",
                "--voxel",
                "1",
                "--scheduler",
                "tcp://127.0.0.1:1",
                "--timeout",
                "nan",
                "--out",
                "{dir}/w",
            ],
            {B},
        ),
        ("workspace no D-H", ["workspace", "--robot", "panda", "--out", "{dir}/w"], {B}),
        ("workspace out is a file", ["workspace", "--n", "10", "--out", "{file}"], {B}),
        ("workspace out under a file", ["workspace", "--n", "10", "--out", "{file}/sub"], {B}),
        (
            "workspace out in /proc",
            ["workspace", "--n", "10", "--voxel", "1", "--out", "/proc/dhkin-out"],
            {IO},
        ),
        ("plan rate 1e12", ["plan", "--rate", "1e12", "--out", "{dir}/p"], {B}),
        ("plan rate 0", ["plan", "--rate", "0", "--out", "{dir}/p"], {B}),
        ("plan rate nan", ["plan", "--rate", "nan", "--out", "{dir}/p"], {B}),
        ("plan rate -inf", ["plan", "--rate", "-inf", "--out", "{dir}/p"], {B}),
        ("plan joint 0", ["plan", "--joint", "0", "--out", "{dir}/p"], {B}),
        ("plan joint 99", ["plan", "--joint", "99", "--out", "{dir}/p"], {B}),
        ("plan durations count", ["plan", "--durations", "2", "2", "--out", "{dir}/p"], {B}),
        ("plan durations nan", ["plan", "--durations", "nan", "2", "2", "--out", "{dir}/p"], {B}),
        (
            "plan durations negative",
            ["plan", "--durations", "-1", "2", "2", "--out", "{dir}/p"],
            {B},
        ),
        ("plan method unknown", ["plan", "--method", "spline", "--out", "{dir}/p"], {B}),
        (
            "plan no plots, all joints",
            ["plan", "--no-plots", "--all-joints", "--out", "{dir}/p"],
            {B},
        ),
        (
            "plan waypoints missing",
            ["plan", "--waypoints", "{dir}/none.csv", "--out", "{dir}/p"],
            {B},
        ),
        ("plan waypoints folder", ["plan", "--waypoints", "{folder}", "--out", "{dir}/p"], {B}),
        ("plan waypoints /dev/zero", ["plan", "--waypoints", "/dev/zero", "--out", "{dir}/p"], {B}),
        ("plan waypoints binary", ["plan", "--waypoints", "{binary_csv}", "--out", "{dir}/p"], {B}),
        ("plan waypoints empty", ["plan", "--waypoints", "{empty_csv}", "--out", "{dir}/p"], {B}),
        ("plan waypoints ragged", ["plan", "--waypoints", "{ragged_csv}", "--out", "{dir}/p"], {B}),
        ("plan waypoints nan", ["plan", "--waypoints", "{nan_csv}", "--out", "{dir}/p"], {B}),
        ("plan waypoints too big", ["plan", "--waypoints", "{big}", "--out", "{dir}/p"], {B}),
        ("plan one waypoint", ["plan", "--waypoints", "{one_csv}", "--out", "{dir}/p"], {B}),
        (
            "plan one waypoint fastest",
            ["plan", "--waypoints", "{one_csv}", "--method", "fastest", "--out", "{dir}/p"],
            {B},
        ),
        ("plan acceleration nan", ["plan", "--acceleration", "nan", "--out", "{dir}/p"], {B}),
        ("plan jerk count", ["plan", "--jerk", "1", "2", "--out", "{dir}/p"], {B}),
        ("plan velocity 0", ["plan", "--velocity", "0", "--out", "{dir}/p"], {B}),
        ("plan method list unknown", ["plan", "--method", "cubic", "spline"], {B}),
        (
            "plan fastest no limits",
            ["plan", "--robot", "ur5", "--method", "fastest", "--out", "{dir}/p"],
            {B},
        ),
        (
            "plan time optimum 3 waypoints",
            [
                "plan",
                "--waypoints",
                "{three_csv}",
                "--method",
                "time_optimal_353",
                "--out",
                "{dir}/p",
            ],
            {B},
        ),
        ("plan out is a file", ["plan", "--out", "{file}"], {B}),
        ("plan out under a file", ["plan", "--out", "{file}/sub"], {B}),
        ("plan out in /proc", ["plan", "--out", "/proc/dhkin-out"], {IO}),
        (
            "move no limits",
            ["move", "--robot", "ur5", "--to", "400", "0", "400", "--out", "{dir}/m"],
            {B},
        ),
        (
            "move controller no fanuc",
            ["move", "--robot", "ur5", "--controller", "--to", "1", "2", "3", "--out", "{dir}/m"],
            {B},
        ),
        (
            "move controller and base",
            [
                "move",
                "--controller",
                "--base",
                *["0"] * 6,
                "--to",
                "1500",
                "0",
                "400",
                "--out",
                "{dir}/m",
            ],
            {B},
        ),
        (
            "move controller start count",
            [
                "move",
                "--controller",
                "--start",
                "1",
                "2",
                "--to",
                "1500",
                "0",
                "400",
                "--out",
                "{dir}/m",
            ],
            {B},
        ),
        (
            "move jerk word",
            ["move", "--jerk", "high", "--to", "1500", "0", "400", "--out", "{dir}/m"],
            {B},
        ),
        ("demo out is a file", ["demo", "--out", "{file}"], {B}),
        ("demo out under a file", ["demo", "--out", "{file}/sub/deeper"], {B}),
        ("demo out in /proc", ["demo", "--out", "/proc/dhkin-out"], {IO}),
        ("demo hold word", ["demo", "--hold", "long"], {B}),
        ("demo hold nan", ["demo", "--out", "{dir}/d", "--live", "--hold", "nan"], {B}),
        ("demo hold negative", ["demo", "--out", "{dir}/d", "--live", "--hold", "-1"], {B}),
        (
            "demo playback zero",
            ["demo", "--out", "{dir}/d", "--live", "--playback-speed", "0"],
            {B},
        ),
        ("demo playback nan", ["demo", "--out", "{dir}/d", "--playback-speed", "nan"], {B}),
        ("urdf no table", ["urdf"], {B}),
        ("urdf missing table", ["urdf", "{dir}/none.toml"], {B}),
        ("urdf table folder", ["urdf", "{folder}"], {B}),
        ("urdf table /dev/zero", ["urdf", "/dev/zero"], {B}),
        ("urdf table binary", ["urdf", "{binary_toml}"], {B}),
        ("urdf table too big", ["urdf", "{big}"], {B}),
        ("urdf output under a file", ["urdf", table, "-o", "{file}/x.urdf"], {B}),
        ("urdf output is a folder", ["urdf", table, "-o", "{folder}"], {B}),
        ("urdf output missing folder", ["urdf", table, "-o", "{dir}/none/x.urdf"], {B}),
        ("urdf output in /proc", ["urdf", table, "-o", "/proc/x.urdf"], {IO}),
        ("urdf output in /sys", ["urdf", table, "-o", "/sys/x.urdf"], {IO}),
        ("urdf output /dev/full", ["urdf", table, "-o", "/dev/full"], {IO}),
        ("urdf output long name", ["urdf", table, "-o", "{dir}/" + "x" * 5000], {B}),
        ("urdf link radius nan", ["urdf", table, "--link-radius", "nan"], {B}),
        ("urdf link radius -1", ["urdf", table, "--link-radius", "-1"], {B}),
        ("robots extra", ["robots", "extra"], {B}),
    ]
    for name, value in BAD_NUMBERS.items():
        c.append((f"fk angle {name}", ["fk", *["0"] * 5, value], {B}))
        c.append((f"fk --rad angle {name}", ["fk", "--rad", *["0"] * 5, value], {B}))
        c.append((f"workspace voxel {name}", ["workspace", "--voxel", value, "--out", "{dir}/w"],
                  {B}))  # fmt: skip
        c.append((f"plan rate {name}", ["plan", "--rate", value, "--out", "{dir}/p"], {B}))
        c.append((f"ik xyz {name}", ["ik", "--xyz", value, "0", "1", "--rpy", "0", "0", "0"],
                  {B}))  # fmt: skip
    return c


CASES = _cases()


@pytest.mark.parametrize(("args", "codes"), [(a, c) for _, a, c in CASES],
                         ids=[n for n, _, _ in CASES])  # fmt: skip
def test_bad_command_line_one_line_and_documented_status(
    args: list[str], codes: set[int], files: dict[str, str], capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
) -> None:  # fmt: skip
    monkeypatch.chdir(files["dir"])
    monkeypatch.delenv("DHKIN_DEBUG", raising=False)
    argv = [a.format(**files) for a in args]
    status = cli.main(argv)
    captured = capsys.readouterr()
    err = captured.err
    assert "Traceback" not in err and "Traceback" not in captured.out
    assert status != cli.EXIT_INTERNAL, err
    assert status in codes, (status, err)
    if status == cli.EXIT_NO_SOLUTION:  # the answer, on stdout like every answer
        assert "no solution" in captured.out
    else:
        assert err.count("\n") == 1 and err.startswith("dhkin: ") and len(err) < 600, err
    # nothing half-written where a failed command was told to write
    leftovers = [p for p in Path(files["dir"]).rglob("*.tmp")]
    assert leftovers == []


def test_the_table_covers_every_command() -> None:
    commands = {a[0] for _, a, _ in CASES if a}
    assert commands >= {"fk", "ik", "workspace", "plan", "demo", "urdf", "robots"}
    assert len(CASES) >= 100


def test_an_unexpected_exception_is_one_line_with_a_hint(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    def broken(args: object) -> int:
        raise ZeroDivisionError("float division by zero")

    monkeypatch.delenv("DHKIN_DEBUG", raising=False)
    monkeypatch.setattr(_models, "_cmd_robots", broken)
    assert cli.main(["robots"]) == cli.EXIT_INTERNAL
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert err.startswith("dhkin: internal error: ZeroDivisionError: float division by zero")
    assert "DHKIN_DEBUG=1" in err
    monkeypatch.setenv("DHKIN_DEBUG", "1")
    with pytest.raises(ZeroDivisionError):
        cli.main(["robots"])


@pytest.mark.parametrize(
    ("error", "status", "start"),
    [
        (OSError(28, "No space left on device", "/data/out.csv"), 3,
         "dhkin: I/O error: No space left on device: /data/out.csv"),
        (PermissionError(13, "Permission denied", "/etc/x"), 3,
         "dhkin: I/O error: Permission denied: /etc/x"),
        (MemoryError(), 2, "dhkin: error: not enough memory"),
        (KeyboardInterrupt(), 130, "dhkin: interrupted"),
    ],
)  # fmt: skip
def test_exceptions_map_to_the_documented_status(
    error: BaseException, status: int, start: str, capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
) -> None:  # fmt: skip
    def failing(args: object) -> int:
        raise error

    monkeypatch.setattr(_models, "_cmd_robots", failing)
    assert cli.main(["robots"]) == status
    err = capsys.readouterr().err
    assert err.startswith(start) and err.count("\n") == 1


def test_a_full_disk_leaves_no_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    import dhkin._atomic

    def full(fd: int) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(dhkin._atomic.os, "fsync", full)
    out = tmp_path / "m.urdf"
    status = cli.main(["urdf", str(M710_DIR / "dh.toml"), "-o", str(out)])
    err = capsys.readouterr().err
    assert status == cli.EXIT_IO
    assert err == f"dhkin: I/O error: No space left on device: {out}\n"
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize(
    ("args", "argument", "text", "expected"),
    [
        (["plan"], "--rate", "nan", "a finite sample rate > 0 [Hz]"),
        (["move", "--to", "1300", "0", "700"], "--rate", "0", "a finite sample rate > 0 [Hz]"),
        (["move", "--to", "1300", "0", "700"], "--speed", "-inf", "a finite number > 0"),
        (["move", "--to", "1300", "0", "700"], "--angular-speed", "0", "a finite number > 0"),
        (["move", "--to", "1300", "0", "700"], "--blend", "-1", "a finite number >= 0"),
        (["plan", "--scene", "s.toml"], "--resolution", "0", "a finite distance > 0 [mm]"),
        (["check-ls", "p.ls"], "--resolution", "inf", "a finite distance > 0 [mm]"),
        (["workspace", "--scheduler", "tcp://x:1"], "--timeout", "-1", "a finite time > 0 [s]"),
        (["demo", "--live"], "--hold", "-0.5", "a finite time ≥ 0 [s]"),
        (["demo", "--live"], "--playback-speed", "word", "a finite factor > 0 (1: real time)"),
        (["urdf", "t.toml"], "--link-radius", "1e400", "a finite radius >= 1e-06 [m]"),
        (["urdf", "t.toml"], "--link-radius", "1e-9", "a finite radius >= 1e-06 [m]"),
    ],
)  # fmt: skip
def test_a_number_out_of_range_is_refused_by_the_parser(
    args: list[str], argument: str, text: str, expected: str,
    capsys: pytest.CaptureFixture[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
) -> None:  # fmt: skip
    """Each ranged number is checked by its argparse ``type=`` before anything is read or planned:
    one line naming the argument, the text as given and what was expected, status 2."""
    monkeypatch.chdir(tmp_path)
    assert cli.main([*args, f"{argument}={text}"]) == 2
    err = capsys.readouterr().err
    assert err == f"dhkin: error: argument {argument}: got {text!r}, expected {expected}\n"
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["fk", "0", "0", "0", "0", "-90", "0", "--utool", "nope"],
         "dhkin: error: --utool: got 'nope', expected a tool name (none defined)"),
        (["check-ls", "nope.ls"],
         "dhkin: error: program: got 'nope.ls', expected a TP program (.ls) (no such file)"),
        (["plan", "--ls", "/nonexistent/x.ls", "--no-plots", "--out", "p"],
         "dhkin: error: --ls: got '/nonexistent/x.ls', expected a file in an existing folder "
         "(no folder /nonexistent)"),
        (["check-ls", "p.ls", "--html", "/nonexistent/x.html"],
         "dhkin: error: --html: got '/nonexistent/x.html', expected a file in an existing folder "
         "(no folder /nonexistent)"),
    ],
)  # fmt: skip
def test_a_message_names_the_option_as_typed(
    args: list[str], message: str, capsys: pytest.CaptureFixture[str], tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
) -> None:  # fmt: skip
    """The option, not the Python argument behind it (``T_flange_tcp``, ``path``), and before
    any planning: nothing is written."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "p.ls").write_text("/PROG  P\n/MN\n/POS\n/END\n")
    assert cli.main(args) == 2
    assert capsys.readouterr().err == message + "\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.ls"]
