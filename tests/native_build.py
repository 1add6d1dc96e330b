"""Build this checkout's compiled kernels apart, beside a copy of the package (for the tests that
run against another build: sanitizers, the portable build, clang).

Not a test module: ``build_package`` runs ``setup.py build_ext`` (its sources and flags) with the
given environment into a temporary folder and returns the folder to put on ``PYTHONPATH``, holding
a copy of ``src/dhkin`` whose five extensions are the new builds.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def build_package(work: Path, env: dict[str, str]) -> tuple[Path, str]:
    """Build into ``work`` with ``env`` added to this process's environment.

    Returns:
        ``(folder, output)``: the folder for ``PYTHONPATH`` and the build's compiler output
        (stdout and stderr, for a check on warnings). Fails the calling test when the build does.
    """
    build = subprocess.run(
        [sys.executable, "setup.py", "-q", "build_ext", "-j", "3", "--force",
         "--build-lib", str(work / "lib"), "--build-temp", str(work / "tmp")],
        cwd=ROOT, env={**os.environ, **env}, capture_output=True, text=True, timeout=300,
        check=False,
    )  # fmt: skip
    assert build.returncode == 0, build.stderr[-4000:]
    package = work / "pkg" / "dhkin"
    shutil.copytree(ROOT / "src" / "dhkin", package,
                    ignore=shutil.ignore_patterns("*.so", "*.pyd", "__pycache__"))  # fmt: skip
    built = sorted((work / "lib" / "dhkin").rglob("*.so"))
    assert len(built) == 5, built
    for so in built:
        shutil.copy2(so, package / so.relative_to(work / "lib" / "dhkin"))
    return work / "pkg", build.stdout + build.stderr
