"""The compiled kernels under AddressSanitizer and UndefinedBehaviorSanitizer: zero reports.

The five extensions are built by this checkout's ``setup.py`` (its sources and flags) with
``-fsanitize=address,undefined,float-cast-overflow -fno-sanitize-recover=all`` into a temporary
folder, beside a copy of the package's Python files; then ``tests/native_calls.py`` calls every
entry point of the five modules there (good, singular, huge, tiny, misaligned, malformed input,
batches over threads) in a child Python with the ASan runtime preloaded. Any invalid access or
undefined operation (a float converted to an integer it does not fit, a misaligned load, an
overflow of a signed integer, ...) stops the child with a report, so the test asserts a clean
exit and no report. gcc's ``-fsanitize=undefined`` leaves out ``float-cast-overflow``: it is
asked for by name. A control built the same way (one float-to-int overflow) shows that a report
does reach the test.

Rerun by hand: ``pytest tests/test_native_sanitizers.py -s``; the child's command line and
environment are in the assertion message when it fails.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from native_build import build_package

ROOT = Path(__file__).resolve().parents[1]
SANITIZE = "-fsanitize=address,undefined,float-cast-overflow"
CFLAGS = f"{SANITIZE} -fno-sanitize-recover=all -fno-omit-frame-pointer"
REPORT_MARKS = ("runtime error", "AddressSanitizer", "LeakSanitizer", "UndefinedBehaviorSanitizer")

pytestmark = [pytest.mark.slow, pytest.mark.tool]


def _runtime(name: str) -> Path | None:
    """gcc's copy of a runtime library (``libasan.so``), or None."""
    gcc = shutil.which("gcc")
    if gcc is None:
        return None
    out = subprocess.run([gcc, f"-print-file-name={name}"], capture_output=True, text=True,
                         check=False, timeout=60)  # fmt: skip
    path = Path(out.stdout.strip())
    return path if path.is_absolute() and path.exists() else None


@pytest.fixture(scope="module")
def runtimes() -> list[Path]:
    """The libraries to preload: ASan first (it must be), the C++ runtime for Pinocchio's
    exceptions (ASan intercepts them only if it is loaded when ASan starts)."""
    found = [_runtime("libasan.so"), _runtime("libstdc++.so")]
    if None in found:
        pytest.skip("gcc with its sanitizer runtimes (libasan, libubsan) is not installed")
    return [p for p in found if p is not None]


def _child_env(runtimes: list[Path], pythonpath: Path) -> dict[str, str]:
    env = dict(os.environ)
    env.update(
        LD_PRELOAD=" ".join(str(p) for p in runtimes),
        # the interpreter and Pinocchio are not built with ASan: their own allocations are not
        # this test's subject (leak checking would report the interpreter's arenas at exit)
        ASAN_OPTIONS="detect_leaks=0:abort_on_error=0:exitcode=86",
        UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:exitcode=87",
        PYTHONPATH=str(pythonpath),
        DHKIN_NUM_THREADS="2",
    )
    return env


@pytest.fixture(scope="module")
def sanitized_package(tmp_path_factory: pytest.TempPathFactory, runtimes: list[Path]) -> Path:
    """A copy of ``src/dhkin`` whose five extensions are the sanitized builds; returns the
    folder to put on ``PYTHONPATH``."""
    work = tmp_path_factory.mktemp("sanitized")
    folder, _ = build_package(work, {"CFLAGS": CFLAGS, "LDFLAGS": SANITIZE})
    return folder


def test_a_sanitizer_report_reaches_the_test(tmp_path: Path, runtimes: list[Path]) -> None:
    """The control: a library with one float-to-int overflow, built with the same flags and
    called from a child Python set up as below, fails with UBSan's report."""
    source = tmp_path / "overflow.c"
    source.write_text("int to_int(double x) { return (int)x; }\n")
    lib = tmp_path / "liboverflow.so"
    gcc = shutil.which("gcc")
    assert gcc is not None
    subprocess.run([gcc, *CFLAGS.split(), "-shared", "-fPIC", str(source), "-o", str(lib)],
                   check=True, timeout=120)  # fmt: skip
    code = (
        "import ctypes\n"
        f"f = ctypes.CDLL({str(lib)!r}).to_int\n"
        "f.argtypes = [ctypes.c_double]\n"
        "print(f(1.0))\n"
        "print(f(2.0**40))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], env=_child_env(runtimes, tmp_path),
                         capture_output=True, text=True, timeout=120, check=False)  # fmt: skip
    assert out.stdout.splitlines()[:1] == ["1"], out.stderr[-2000:]
    assert out.returncode != 0
    assert "is outside the range of representable values" in out.stderr


def test_the_kernels_run_clean_under_asan_and_ubsan(
    sanitized_package: Path, runtimes: list[Path]
) -> None:
    env = _child_env(runtimes, sanitized_package)
    command = [sys.executable, str(ROOT / "tests" / "native_calls.py")]
    out = subprocess.run(command, env=env, capture_output=True, text=True, timeout=600,
                         check=False, cwd=sanitized_package)  # fmt: skip
    context = (
        f"command: {' '.join(command)}\nLD_PRELOAD={env['LD_PRELOAD']} "
        f"PYTHONPATH={env['PYTHONPATH']}\n{out.stderr[-6000:]}"
    )
    assert out.returncode == 0, context
    assert not any(mark in out.stderr for mark in REPORT_MARKS), context
    # the sanitized modules were the ones called, and every group of calls ran
    modules = out.stdout.split("modules:")[1].split("calls:")[0].split()
    assert len(modules) == 5 and all(m.startswith(str(sanitized_package)) for m in modules)
    assert int(out.stdout.split("calls:")[1]) > 1500, out.stdout
