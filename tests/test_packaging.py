"""A built wheel (not the source tree) ships the robot files and loads the M-710iC/50."""

from __future__ import annotations

import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from conftest import ROOT


@pytest.mark.slow
def test_wheel_ships_robot_data_and_loads(tmp_path: Path) -> None:
    # build from a copy so that setuptools' build/ folder never lands in the work tree
    source = tmp_path / "source"
    source.mkdir()
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy(ROOT / name, source / name)
    skip = shutil.ignore_patterns("*.egg-info", "__pycache__")
    for name in ("src", "robots"):
        shutil.copytree(ROOT / name, source / name, ignore=skip)
    dist = tmp_path / "dist"
    build = subprocess.run(
        [
            sys.executable,
            "-m",
            "build",
            "--wheel",
            "--no-isolation",
            "--outdir",
            str(dist),
            str(source),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert build.returncode == 0, build.stdout[-2000:] + build.stderr[-2000:]
    (wheel,) = dist.glob("dhkin-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    assert {
        "dhkin/robots/m710ic50/dh.toml",
        "dhkin/robots/m710ic50/m710ic50.urdf",
        "dhkin/py.typed",
        "dhkin/cli.py",
    } <= names
    assert not any(n.startswith(("tests/", "robots/")) for n in names)

    target = tmp_path / "site"
    install = subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "install",
            "--no-deps",
            "--no-compile",
            "--target",
            str(target),
            str(wheel),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert install.returncode == 0, install.stderr[-2000:]
    # every package of the source tree is in the wheel
    packages = {p.parent.relative_to(ROOT / "src").as_posix() for p in
                (ROOT / "src" / "dhkin").rglob("__init__.py")}  # fmt: skip
    assert packages <= {n.rsplit("/", 1)[0] for n in names}, packages
    # a fresh interpreter whose only dhkin is the installed wheel (dependencies from this venv;
    # an editable install's finder would still answer for submodules the wheel lacks, so every
    # dhkin module loaded must come from the wheel)
    code = (
        "import sys; sys.path.insert(0, sys.argv[1]); import dhkin; "
        "import dhkin.ik, dhkin.traj, dhkin.viewer, dhkin.workspace, dhkin.cli, dhkin.demo; "
        "r = dhkin.load('m710ic50'); print(r.fk(r.configuration('check'))[2, 3]); "
        "bad = [m.__name__ for n, m in sys.modules.items() if n.startswith('dhkin') "
        "and not (getattr(m, '__file__', None) or sys.argv[1]).startswith(sys.argv[1])]; "
        "assert not bad, bad"
    )
    result = subprocess.run(
        [sys.executable, "-I", "-c", code, str(target)],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=120,
    )
    assert result.returncode == 0, result.stderr[-2000:]
    assert abs(float(result.stdout) - 2.3721) < 5e-4
