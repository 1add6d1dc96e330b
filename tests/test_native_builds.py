"""The compiled kernels built the other ways the package supports: the portable build
(``DHKIN_PORTABLE=1``: no instruction-set clones, no CPU affinity) and clang (``CC=clang``).

Each variant is built by this checkout's ``setup.py`` into a temporary folder beside a copy of the
package (``tests/native_build.py``); then a child pytest runs the kernel tests against it: the FK
and Jacobian batches against the single call, the D-H product and Pinocchio
(test_dhkernel_batch.py, test_fk_native.py), the IK kernels' rows against the D-H product
(test_ik_kernels.py). The child first shows that it imports the variant's modules. clang's build
must also be free of warnings under the package's ``-Wall -Wextra``. Skipped without clang (.ci/run
installs it).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from native_build import ROOT, build_package

pytestmark = [pytest.mark.slow, pytest.mark.tool]

KERNEL_TESTS = ["tests/test_dhkernel_batch.py", "tests/test_fk_native.py",
                "tests/test_ik_kernels.py", "tests/test_nativejerk.py",
                "tests/test_nativechoice.py"]  # fmt: skip
WHERE = (
    "import dhkin._dhnative as D, dhkin.ik._native as K, dhkin.traj._native353 as N\n"
    "import dhkin.traj._nativejerk as S, dhkin.traj._nativechoice as Q\n"
    "print(D.__file__, K.__file__, N.__file__, S.__file__, Q.__file__)\n"
)


def _run_against(folder: Path) -> None:
    env = {**os.environ, "PYTHONPATH": f"{folder}{os.pathsep}{ROOT / 'tests'}"}
    where = subprocess.run([sys.executable, "-c", WHERE], env=env, capture_output=True,
                           text=True, timeout=120, check=False, cwd=folder)  # fmt: skip
    assert where.returncode == 0, where.stderr[-3000:]
    assert all(path.startswith(str(folder)) for path in where.stdout.split()), where.stdout
    # nbmake's plugin unloaded as in the suite's addopts (its import alone takes seconds)
    options = ["-q", "-p", "no:cacheprovider", "-p", "no:nbmake", "-o", "addopts=",
               "-m", "not tool"]  # fmt: skip
    tests = [str(ROOT / t) for t in KERNEL_TESTS]
    command = [sys.executable, "-m", "pytest", *options, "--rootdir", str(ROOT), *tests]
    out = subprocess.run(command, env=env, capture_output=True, text=True, timeout=1200,
                         check=False, cwd=folder)  # fmt: skip
    assert out.returncode == 0, f"{' '.join(command)}\n{out.stdout[-6000:]}\n{out.stderr[-2000:]}"
    assert " passed" in out.stdout and " failed" not in out.stdout, out.stdout[-2000:]


def test_the_portable_build_passes_the_kernel_tests(tmp_path: Path) -> None:
    folder, _ = build_package(tmp_path, {"DHKIN_PORTABLE": "1"})
    _run_against(folder)


def test_the_clang_build_has_no_warning_and_passes_the_kernel_tests(tmp_path: Path) -> None:
    clang = shutil.which("clang")
    if clang is None:
        pytest.skip("clang is not installed (apt-get install clang)")
    folder, output = build_package(tmp_path, {"CC": clang})
    assert "warning" not in output.lower(), output[-4000:]
    for so in folder.rglob("*.so"):  # clang compiled them (it signs its objects' .comment)
        assert b"clang version" in so.read_bytes(), so
    _run_against(folder)
