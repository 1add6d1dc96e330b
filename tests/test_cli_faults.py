"""The dhkin command under faults only a real process shows: a read-only install, Ctrl-C.

A read-only install run by a service user without a home: a copy of the package whose
``__pycache__`` entries are regular files (no bytecode can be written next to the sources, even
for root, for whom ``chmod`` stops nothing), ``HOME`` a regular file (``mkdir`` below it fails
with ENOTDIR whoever asks), ``XDG_CACHE_HOME`` unset. Everything compiled was compiled by the
install, so every command runs with nothing to write and nothing to say about it.
"""

from __future__ import annotations

import contextlib
import os
import re
import select
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from conftest import ROOT

pytestmark = pytest.mark.slow


@pytest.fixture(autouse=True)
def _ctrl_c_as_from_a_terminal() -> Iterator[None]:
    """SIGINT at its default, as in a terminal, for the Ctrl-C raised in this process: a test
    runner started in the background by a shell inherits it ignored, and a command started so
    keeps ignoring it (as it should), which is not what these tests are about."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


def _unwritable_install(tmp_path: Path) -> dict[str, str]:
    site = tmp_path / "site"
    skip = shutil.ignore_patterns("__pycache__", "*.pyc")
    shutil.copytree(ROOT / "src" / "dhkin", site / "dhkin", ignore=skip)
    for init in (site / "dhkin").rglob("__init__.py"):
        (init.parent / "__pycache__").write_text("")  # a file where Python wants a folder
    blocker = tmp_path / "blocker"
    blocker.write_text("")
    drop = ("XDG_CACHE_HOME", "DHKIN_DEBUG", "PYTHONDONTWRITEBYTECODE", "MPLCONFIGDIR")
    env = {k: v for k, v in os.environ.items() if k not in drop}
    env.update(PYTHONPATH=str(site), HOME=str(blocker))
    return env


def _python(args: list[str], env: dict[str, str], cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, *args], capture_output=True, text=True, env=env,
                          cwd=cwd, timeout=300)  # fmt: skip


def _files(root: Path) -> dict[str, float]:
    return {str(p): p.stat().st_mtime for p in root.rglob("*")}


def test_a_read_only_install_runs_every_command_silently(tmp_path: Path) -> None:
    env = _unwritable_install(tmp_path)
    before = _files(tmp_path)
    probe = _python(["-c", "import numpy as np, dhkin, dhkin.ik, dhkin.traj, dhkin.workspace; "
                           "r = dhkin.load('m710ic50_paper'); "
                           "Q = np.zeros((300, 6)); r.fk(Q); r.jacobian(Q); r.ik_batch(r.fk(Q)); "
                           "dhkin.workspace.sample_positions(r, 1000); "
                           "print(dhkin.__file__)"], env, tmp_path)  # fmt: skip
    assert probe.returncode == 0, probe.stderr
    assert probe.stdout.strip() == str(tmp_path / "site" / "dhkin" / "__init__.py")
    assert probe.stderr == ""

    robots = _python(["-m", "dhkin.cli", "robots"], env, tmp_path)
    assert robots.returncode == 0 and robots.stdout.split() == [
        "m710ic50",
        "m710ic50_paper",
        "ur5",
        "panda",
    ]
    assert robots.stderr == ""

    paper = ["--robot", "m710ic50_paper"]  # the numbers below are the paper's table's
    fk = _python(["-m", "dhkin.cli", "fk", *paper, "30", "120", "30", "30", "30", "30"], env,
                 tmp_path)  # fmt: skip
    assert fk.returncode == 0, fk.stderr
    assert "position [mm]: x 164.707  y 149.076  z 2371.685" in fk.stdout
    assert fk.stderr == ""

    ik = _python(["-m", "dhkin.cli", "ik", *paper, "--config", "check"], env, tmp_path)
    assert ik.returncode == 0, ik.stderr
    assert "32 solution(s) within the joint limits" in ik.stdout
    assert ik.stderr == ""

    plan = _python(["-m", "dhkin.cli", "plan", *paper, "--out", str(tmp_path / "plan")], env,
                   tmp_path)  # fmt: skip
    assert plan.returncode == 0, plan.stderr
    assert (tmp_path / "plan" / "time_optimal_353_at_limits.csv").is_file()
    # nothing was written anywhere but the plan's own folder: no cache, no bytecode
    after = {k: v for k, v in _files(tmp_path).items() if not k.startswith(str(tmp_path / "plan"))}
    assert after == before


def _interrupted_demo(out: Path, after: str | None, delay: float) -> tuple[int, str]:
    """``dhkin demo`` sent SIGINT ``delay`` [s] after its stderr matches the pattern ``after``
    (the start or the end of a progress line; ``None``: after the start of the process): its
    status and stderr. Counting from the phase keeps each case in its phase whatever the speed
    of the machine."""
    proc = subprocess.Popen(
        # faulthandler: a crash (a signal such as SIGSEGV, not 130) leaves its Python stack in
        # stderr, which the failing assertion shows; the status is the crash's all the same
        [sys.executable, "-X", "faulthandler", "-m", "dhkin.cli", "demo", "--out", str(out)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        # as from a terminal: a test runner started in the background inherits SIGINT ignored
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    assert proc.stderr is not None
    err = b""
    try:
        if after is not None:  # a progress line ends only when its phase does: read what is there
            deadline = time.monotonic() + 120
            while not re.search(after.encode(), err):
                left = deadline - time.monotonic()
                assert left > 0 and select.select([proc.stderr], [], [], left)[0], err.decode()
                chunk = os.read(proc.stderr.fileno(), 4096)
                assert chunk, f"the demo ended before {after!r}: {err.decode()}"
                err += chunk
        time.sleep(delay)
        proc.send_signal(signal.SIGINT)
        _, rest = proc.communicate(timeout=300)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    return proc.returncode, (err + rest).decode()


# the start-up (imports), then each phase: loading and IK, planning, the collision check that
# follows it, writing the files
@pytest.mark.parametrize(
    ("after", "delay"),
    [(None, 0.3), (None, 0.6), (r"\[1/4\]", 0.0), (r"\[3/4\]", 0.0), (r"\[3/4\]", 0.15),
     (r"\[3/4\][^\n]*\n", 0.1), (r"\[4/4\]", 0.2), (r"\[4/4\]", 0.6)],
)  # fmt: skip
def test_ctrl_c_at_any_moment_ends_the_demo_with_130(
    tmp_path: Path, after: str | None, delay: float
) -> None:
    out = tmp_path / "demo"
    status, err = _interrupted_demo(out, after, delay)
    assert status == 130, err
    # the message ends the output (it may follow a progress line's "... ")
    assert err.endswith("dhkin: interrupted\n") and err.count("interrupted") == 1, err
    assert "Traceback" not in err
    assert "Exception ignored" not in err
    written = list(out.iterdir()) if out.exists() else []
    assert [p.name for p in written if p.name.startswith(".") or p.suffix == ".tmp"] == []
    assert "done in" not in err  # it did not run on to the end


def test_a_sigint_dropped_in_a_ctypes_callback_still_ends_the_command(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """The mechanism behind the swallowed Ctrl-C, reproduced in process: the interrupt raised
    inside a ctypes callback is reported as unraisable and dropped by ctypes."""
    import ctypes

    from dhkin import cli
    from dhkin.cli import _models

    calls = []

    def interrupted_in_callback(args: object) -> int:
        @ctypes.CFUNCTYPE(None)
        def callback() -> None:
            signal.raise_signal(signal.SIGINT)  # Ctrl-C while Python runs the callback

        def step() -> None:
            calls.append(1)

        callback()  # ctypes reports "Exception ignored" and carries on
        for _ in range(1000):  # the work after it: stopped at its first call
            step()
        return 0

    monkeypatch.setattr(_models, "_cmd_robots", interrupted_in_callback)
    assert cli.main(["robots"]) == cli.EXIT_INTERRUPTED
    err = capsys.readouterr().err
    assert err == "dhkin: interrupted\n"
    assert len(calls) < 1000  # stopped, not run on to the end


def test_an_interrupt_during_a_compiled_modules_init_waits_for_the_import(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """A SIGINT while an extension module initialises (its init calling back into Python, as
    nanobind modules do for their enums) is held until the import is over: raised inside the
    init it became a C++ exception and the process aborted (status -6, not 130)."""
    from importlib.machinery import ExtensionFileLoader

    from dhkin import cli
    from dhkin.cli import _models

    inside: list[str] = []
    after: list[int] = []

    def note(text: str) -> None:
        inside.append(text)

    class Loader(ExtensionFileLoader):
        def exec_module(self, module: object) -> None:  # the extension's init
            signal.raise_signal(signal.SIGINT)  # Ctrl-C while it runs
            note("init went on")  # a callback into Python, still inside the init
            note(str(len(inside)))

    def step() -> None:
        after.append(len(after))

    def import_then_work(args: object) -> int:
        Loader("fake", "fake.so").exec_module(None)
        for _ in range(1000):  # the work after the import: stopped at its first call
            step()
        return 0

    monkeypatch.setattr(_models, "_cmd_robots", import_then_work)
    assert cli.main(["robots"]) == cli.EXIT_INTERRUPTED
    assert inside == ["init went on", "1"]  # the init was not interrupted
    assert len(after) < 1000  # the interrupt came right after it
    assert capsys.readouterr().err == "dhkin: interrupted\n"


_SIGINT_AT_RUCKIGS_CREATION = """
import importlib._bootstrap as bootstrap, signal, sys
from importlib.machinery import ExtensionFileLoader
original = bootstrap._init_module_attrs
def init_attrs(spec, module, *args, **kwargs):  # between create_module and exec_module
    if spec.name == "ruckig" and isinstance(spec.loader, ExtensionFileLoader):
        signal.raise_signal(signal.SIGINT)
    return original(spec, module, *args, **kwargs)
bootstrap._init_module_attrs = init_attrs
"""


def _sigint_at_ruckigs_creation(script: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    """``script`` run in a new Python process (ruckig not yet imported, faulthandler on, SIGINT
    as from a terminal) in which a SIGINT is raised when ruckig's compiled module has been
    created and its init has not run yet."""
    return subprocess.run(
        [sys.executable, "-X", "faulthandler", "-c", _SIGINT_AT_RUCKIGS_CREATION + script],
        capture_output=True, text=True, cwd=cwd, timeout=300,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )  # fmt: skip


def test_an_interrupt_between_an_extensions_creation_and_its_init_waits_for_the_import(
    tmp_path: Path,
) -> None:
    """The demo, sent SIGINT while ruckig's compiled module is being loaded, after the module is
    created and before its init runs (importlib sets its attributes in Python in between): the
    interrupt raised there freed a module that was never initialised, and its deallocation
    crashed the process (status -11, seen in about 1 of 100 Ctrl-C during the planning
    phase). Held until the import is over, the demo ends with 130. A real process: ruckig is
    imported in it for the first time, and a crash must not take the test runner with it."""
    result = _sigint_at_ruckigs_creation(f"""
from dhkin import cli
status = cli.main(["demo", "--out", {str(tmp_path / "demo")!r}])
print("ruckig" in sys.modules, flush=True)
sys.exit(status)
""", tmp_path)  # fmt: skip
    assert result.returncode == 130, result.stderr
    assert "[3/4] planning Table 5" in result.stderr  # interrupted in the planning phase
    assert result.stderr.endswith("dhkin: interrupted\n"), result.stderr
    assert "Fatal Python error" not in result.stderr and "Traceback" not in result.stderr
    assert result.stdout == "True\n"  # the import was over before the interrupt came
    assert "done in" not in result.stderr


def test_a_held_interrupt_comes_after_importlibs_own_steps(tmp_path: Path) -> None:
    """The interrupt held through ruckig's loading is raised at the first call after the import,
    not in importlib's calls that end it: raised in the module lock's ``__exit__``, it left the
    lock taken (by the main thread, as long as the traceback lived)."""
    script = """
from dhkin.cli._interrupts import _Interrupts
def work():
    pass
interrupts = _Interrupts()
try:
    with interrupts.installed():
        import ruckig
        work()
except KeyboardInterrupt as exc:
    tb, where = exc.__traceback__, []
    while tb is not None:
        where.append(tb.tb_frame.f_globals.get("__name__") + "." + tb.tb_frame.f_code.co_name)
        tb = tb.tb_next
    print(" ".join(where), bootstrap._module_locks.get("ruckig") is None, "ruckig" in sys.modules)
"""
    result = _sigint_at_ruckigs_creation(script, tmp_path)
    assert result.returncode == 0, result.stderr
    # raised by the trace in the first call after the import; the lock released, the module whole
    assert (
        result.stdout == "__main__.<module> __main__.work dhkin.cli._interrupts._trace True True\n"
    )


def test_an_interrupt_while_threading_is_imported_is_still_130(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """A SIGINT that lands while ``threading`` is being imported, before dhkin._atomic is: the
    handler must not import _atomic then (it would meet the half-made module: "partially
    initialized module 'threading' has no attribute 'Event'", an internal error, status 4; seen
    once in the Ctrl-C cases under load)."""
    import types

    from dhkin import cli
    from dhkin.cli import _models

    def import_threading(args: object) -> int:
        import dhkin
        import dhkin._atomic as atomic  # imported, then taken out: as at a command's start

        real = sys.modules["threading"], sys.modules.pop("dhkin._atomic")
        del dhkin._atomic
        sys.modules["threading"] = types.ModuleType("threading")  # midway through its import
        try:
            signal.raise_signal(signal.SIGINT)  # Ctrl-C inside that import
        finally:
            sys.modules["threading"], sys.modules["dhkin._atomic"] = real
            dhkin._atomic = atomic
        return 0

    monkeypatch.setattr(_models, "_cmd_robots", import_threading)
    status = cli.main(["robots"])
    assert status == cli.EXIT_INTERRUPTED
    assert capsys.readouterr().err == "dhkin: interrupted\n"


def test_disarming_after_an_interrupt_is_caught_raises_nothing() -> None:
    """A SIGINT that arms the trace after the context's cleanup has disarmed it (the moment
    before the handler is restored): the command catches its interrupt and disarms; that call
    must not raise the interrupt again (it escaped the command: status -2, a traceback from
    the trace function, once in 112 interrupts under load)."""
    import sys

    from dhkin.cli._interrupts import _Interrupts

    interrupts = _Interrupts()
    before = sys.gettrace()
    try:
        try:  # noqa: SIM105  (suppress's __exit__ would be one more call for the trace)
            interrupts._on_sigint(signal.SIGINT, None)  # arms the trace, raises
        except KeyboardInterrupt:
            pass
        interrupts.disarm()  # the first call after the interrupt was handled
    finally:
        sys.settrace(before)
    assert interrupts.received and not interrupts._armed


def test_an_interrupt_turned_into_another_error_is_still_130(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """numpy reports a Ctrl-C during its C-extension import as an ImportError."""
    from dhkin import cli
    from dhkin.cli import _models

    def import_interrupted(args: object) -> int:
        try:
            signal.raise_signal(signal.SIGINT)
        except KeyboardInterrupt as exc:
            raise ImportError("Importing the numpy C-extensions failed") from exc
        return 0

    monkeypatch.setattr(_models, "_cmd_robots", import_interrupted)
    assert cli.main(["robots"]) == cli.EXIT_INTERRUPTED
    assert capsys.readouterr().err == "dhkin: interrupted\n"


def test_after_a_swallowed_interrupt_no_file_is_written(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """trimesh wraps its optional imports in ``except BaseException``."""
    from dhkin import _atomic, cli
    from dhkin.cli import _models

    def swallowing(args: object) -> int:
        with contextlib.suppress(BaseException):  # what the library does
            signal.raise_signal(signal.SIGINT)
        _atomic.atomic_write_text(tmp_path / "late.txt", "written after Ctrl-C")
        return 0

    monkeypatch.setattr(_models, "_cmd_robots", swallowing)
    assert cli.main(["robots"]) == cli.EXIT_INTERRUPTED
    assert capsys.readouterr().err == "dhkin: interrupted\n"
    assert os.listdir(tmp_path) == []
    assert not _atomic.INTERRUPTED.is_set()  # cleared for the next command in this process


@pytest.mark.parametrize(
    ("args", "status", "message"),
    [
        (["plan", "--waypoints", "/dev/zero"], 2, "--waypoints: got '/dev/zero'"),
        (["fk", "--robot", "/dev/zero", *["0"] * 6], 2, "--robot: got '/dev/zero'"),
        (["urdf", str(ROOT / "robots/m710ic50/dh.toml"), "-o", "/dev/full"], 3,
         "dhkin: I/O error: No space left on device: /dev/full"),
        (["urdf", str(ROOT / "robots/m710ic50/dh.toml"), "-o", "/proc/x.urdf"], 3,
         "dhkin: I/O error: "),
        (["workspace", "--voxel", "0.0001"], 2, "voxel: got 0.0001, expected a request that fits"),
        (["workspace", "--n", "1000000000000"], 2, "--n: got 1000000000000"),
        (["workspace", "--n", "10", "--voxel", "1", "--scheduler", "garbage"], 2,
         "--scheduler: got 'garbage'"),
        (["plan", "--rate", "1e12"], 2, "--rate: got 1000000000000.0, expected a request"),
    ],
)  # fmt: skip
def test_hostile_command_lines_in_a_real_process(
    tmp_path: Path, args: list[str], status: int, message: str
) -> None:
    result = subprocess.run([sys.executable, "-m", "dhkin.cli", *args], capture_output=True,
                            text=True, cwd=tmp_path, timeout=300)  # fmt: skip
    assert result.returncode == status, result.stderr
    assert result.stderr.count("\n") == 1 and message in result.stderr
    assert "Traceback" not in result.stderr
    assert not [p for p in tmp_path.rglob("*") if p.is_file()]  # nothing written


def test_the_exit_runs_exit_handlers_and_reports_output_it_cannot_write(tmp_path: Path) -> None:
    """A finished command leaves without the interpreter's teardown (``_finished``): the exit
    handlers still run, output that cannot be written is an I/O error, a reader that left none."""
    command = [sys.executable, "-m", "dhkin.cli", "fk", *["0"] * 6]
    buffered = {k: v for k, v in os.environ.items() if k != "PYTHONUNBUFFERED"}
    # buffered (the default), the write fails in the exit's flush; unbuffered, in the command
    for env in (buffered, {**buffered, "PYTHONUNBUFFERED": "1"}):
        with open("/dev/full", "w") as full:
            result = subprocess.run(command, stdout=full, stderr=subprocess.PIPE, text=True,
                                    cwd=tmp_path, env=env, timeout=300)  # fmt: skip
        expected = (3, "dhkin: I/O error: No space left on device\n")
        assert (result.returncode, result.stderr) == expected, env.get("PYTHONUNBUFFERED")

    proc = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=tmp_path)
    assert proc.stdout is not None and proc.stderr is not None
    proc.stdout.close()  # the reader leaves before a line is read: `dhkin fk ... | true`
    assert (proc.wait(timeout=300), proc.stderr.read()) == (0, b"")
    proc.stderr.close()

    script = ("import atexit, sys; from dhkin.cli import console; "
              "atexit.register(lambda: print('exit handler ran', file=sys.stderr)); "
              "sys.argv = ['dhkin', 'robots']; console()")  # fmt: skip
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                            cwd=tmp_path, timeout=300)  # fmt: skip
    assert result.returncode == 0 and result.stderr == "exit handler ran\n"
    assert "m710ic50" in result.stdout.split()
