"""A built wheel (not the source tree) ships the robot files and loads the M-710iC/50; a bare
source checkout loads them too; the declared dependency bounds are the tested versions."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import tarfile
import zipfile
from pathlib import Path

import pytest

from conftest import ROOT

pytestmark = pytest.mark.tool

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib


def _source_copy(tmp_path: Path) -> Path:
    """What a build reads, copied (so that setuptools' build/ folder never lands in the work
    tree), without the work tree's compiled modules: a build compiles its own from the C
    sources."""
    source = tmp_path / "source"
    source.mkdir()
    for name in ("pyproject.toml", "setup.py", "MANIFEST.in", "README.md", "LICENSE"):
        shutil.copy(ROOT / name, source / name)
    skip = shutil.ignore_patterns("*.egg-info", "__pycache__", "*.so")
    shutil.copytree(ROOT / "src", source / "src", ignore=skip)
    return source


@pytest.mark.slow
def test_wheel_ships_robot_data_and_loads(tmp_path: Path) -> None:
    source = _source_copy(tmp_path)
    # a robot whose meshes sit in nested subfolders, as a mesh-based description's do
    extra = source / "src" / "dhkin" / "robots" / "meshy"
    (extra / "meshes" / "visual").mkdir(parents=True)
    (extra / "meshy.urdf").write_text("<robot name='meshy'/>\n")
    (extra / "meshes" / "visual" / "link1.stl").write_bytes(b"solid link1\nendsolid link1\n")
    (extra / "meshes" / "collision.dae").write_text("<COLLADA/>\n")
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
        "dhkin/robots/m710ic50_paper/dh.toml",
        "dhkin/robots/m710ic50_paper/m710ic50_paper.urdf",
        "dhkin/robots/meshy/meshy.urdf",
        "dhkin/robots/meshy/meshes/visual/link1.stl",
        "dhkin/robots/meshy/meshes/collision.dae",
        "dhkin/py.typed",
        "dhkin/cli/__init__.py",
        "dhkin/cli/__main__.py",
        "dhkin/ik/_native.pyi",
    } <= names
    # every C module compiled for this interpreter, with its type stub; the C sources stay in
    # the sdist
    for c_file in (source / "src").rglob("*.c"):
        stem = c_file.relative_to(source / "src").with_suffix("").as_posix()
        assert [n for n in names if n.startswith(stem + ".") and n.endswith(".so")], stem
        assert stem + ".pyi" in names, stem
    assert not any(n.endswith(".c") for n in names)
    assert not any(n.startswith(("tests/", "robots/")) or n.endswith(".pyc") for n in names)
    # every file of the source tree's robot folders is in the wheel
    shipped = {p.relative_to(source / "src").as_posix() for p in
               (source / "src" / "dhkin" / "robots").rglob("*") if p.is_file()}  # fmt: skip
    assert shipped <= names, shipped - names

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
        "r = dhkin.load('m710ic50_paper'); print(r.fk(r.configuration('check'))[2, 3]); "
        "print(dhkin.__version__); "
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
    z, version = result.stdout.split()
    assert abs(float(z) - 2.3721) < 5e-4
    # the version an installed wheel reports is the one written in pyproject.toml
    assert version == tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]


@pytest.mark.slow
def test_sdist_carries_the_c_sources_and_installs_compiled(tmp_path: Path) -> None:
    """What pip does on a machine with no wheel: build the kernels from the sdist's C sources
    (gcc and the Python headers), then solve from the installed copy alone."""
    source = _source_copy(tmp_path)
    dist = tmp_path / "dist"
    build = subprocess.run(
        [sys.executable, "-m", "build", "--sdist", "--no-isolation", "--outdir", str(dist),
         str(source)],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert build.returncode == 0, build.stdout[-2000:] + build.stderr[-2000:]
    (sdist,) = dist.glob("dhkin-*.tar.gz")
    with tarfile.open(sdist) as tar:
        names = {n.split("/", 1)[1] for n in tar.getnames() if "/" in n}
    c_sources = {p.relative_to(source).as_posix() for pattern in ("*.c", "*.h")
                 for p in (source / "src").rglob(pattern)}  # fmt: skip
    assert c_sources and c_sources <= names, c_sources - names
    assert {"setup.py", "pyproject.toml", "src/dhkin/ik/_native.pyi"} <= names
    target = tmp_path / "site"
    install = subprocess.run(
        [sys.executable, "-m", "pip", "install", "--no-deps", "--no-build-isolation",
         "--target", str(target), str(sdist)],
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert install.returncode == 0, install.stderr[-2000:]
    code = (
        "import sys; sys.path.insert(0, sys.argv[1]); import dhkin, dhkin.ik._native as K; "
        "r = dhkin.load('m710ic50_paper'); print(len(r.ik_all(r.fk(r.configuration('check'))))); "
        "assert K.__file__.startswith(sys.argv[1]), K.__file__"
    )
    result = subprocess.run([sys.executable, "-I", "-c", code, str(target)],
                            capture_output=True, text=True, cwd=tmp_path, timeout=120)  # fmt: skip
    assert result.returncode == 0, result.stderr[-2000:]
    assert result.stdout.split() == ["32"]


@pytest.mark.slow
def test_source_checkout_loads_its_robots(tmp_path: Path) -> None:
    # a copy of src/ alone on PYTHONPATH (no install of it, no editable finder answering for
    # it: every dhkin module must come from the copy) finds the embedded robot's files
    skip = shutil.ignore_patterns("*.egg-info", "__pycache__")
    shutil.copytree(ROOT / "src", tmp_path / "src", ignore=skip)
    src = str(tmp_path / "src")
    code = (
        "import sys, dhkin; r = dhkin.load('m710ic50_paper'); "
        "print(r.fk(r.configuration('check'))[2, 3]); "
        "from dhkin.registry import embedded_file; "
        "print(embedded_file('m710ic50_paper', 'dh.toml')); "
        "bad = [n for n, m in sys.modules.items() if n.startswith('dhkin') "
        "and not (getattr(m, '__file__', None) or sys.argv[1]).startswith(sys.argv[1])]; "
        "assert not bad, bad"
    )
    env = {**os.environ, "PYTHONPATH": src, "PYTHONDONTWRITEBYTECODE": "1"}
    result = subprocess.run(
        [sys.executable, "-c", code, src],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env=env,
        timeout=120,
    )
    assert result.returncode == 0, result.stderr[-2000:]
    z, path = result.stdout.split()
    assert abs(float(z) - 2.3721) < 5e-4
    assert path == str(tmp_path / "src" / "dhkin" / "robots" / "m710ic50_paper" / "dh.toml")


@pytest.mark.slow
def test_an_unbuilt_source_tree_says_what_to_build(tmp_path: Path) -> None:
    """A copy of src/ without its compiled modules: FK and the robot data work (Pinocchio and
    numpy), the IK and the 3-5-3 search raise the typed error naming the module and the fix,
    and the command prints it on one line."""
    skip = shutil.ignore_patterns("*.egg-info", "__pycache__", "*.so")
    shutil.copytree(ROOT / "src", tmp_path / "src", ignore=skip)
    code = (
        "import dhkin\n"
        "r = dhkin.load('m710ic50_paper'); q = r.configuration('check'); T = r.fk(q)\n"
        "print(float(T[2, 3]), float(r.fk([q])[0, 2, 3]))\n"
        "for call in (lambda: r.ik_all(T), lambda: __import__('dhkin.traj')):\n"
        "    try:\n"
        "        call()\n"
        "    except dhkin.NotBuiltError as exc:\n"
        "        assert isinstance(exc, ImportError)\n"
        "        print(exc.module)\n"
    )
    env = {**os.environ, "PYTHONPATH": str(tmp_path / "src"), "PYTHONDONTWRITEBYTECODE": "1"}
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            cwd=tmp_path, env=env, timeout=120)  # fmt: skip
    assert result.returncode == 0, result.stderr[-2000:]
    z_one, z_batch, *missing = result.stdout.split()
    assert abs(float(z_one) - 2.3721) < 5e-4  # the paper's Table 2 (docs/paper.md#table-2)
    assert abs(float(z_batch) - float(z_one)) < 1e-12  # numpy's product and Pinocchio's
    assert missing == ["dhkin.ik._native", "dhkin.traj._nativejerk"]
    cli = subprocess.run([sys.executable, "-m", "dhkin.cli", "ik", "--robot", "m710ic50_paper",
                          "--config", "check"], capture_output=True, text=True, cwd=tmp_path,
                         env=env, timeout=120)  # fmt: skip
    assert cli.returncode == 2
    assert cli.stderr.startswith("dhkin: error: dhkin's compiled module dhkin.ik._native is not")
    assert "pip install -e ." in cli.stderr and cli.stderr.count("\n") == 1


def test_top_level_robots_folder_is_the_package_data() -> None:
    # the user-visible folder of a checkout is the package's own, not a copy that could drift
    link = ROOT / "robots"
    assert link.is_symlink() and os.readlink(link) == "src/dhkin/robots"
    assert (link / "m710ic50" / "dh.toml").samefile(
        ROOT / "src" / "dhkin" / "robots" / "m710ic50" / "dh.toml"
    )


def _pins() -> dict[str, str]:
    pins = {}
    for line in (ROOT / "constraints.txt").read_text().splitlines():
        if "==" in line and not line.startswith("#"):
            name, version = line.split("==")
            pins[re.sub(r"[-_.]+", "-", name).lower()] = version.strip()
    return pins


def test_dependency_lower_bounds_are_the_tested_versions() -> None:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    pins = _pins()
    for requirement in project["dependencies"]:
        spec = requirement.split(";")[0].strip()
        if ";" in requirement and "python_version < '3.11'" in requirement:
            continue  # a backport CI (Python 3.11) does not install
        name, bound = re.fullmatch(r"([A-Za-z0-9_.-]+)>=(\S+)", spec).groups()
        key = re.sub(r"[-_.]+", "-", name).lower()
        assert key in pins, f"{name} is not pinned in constraints.txt"
        assert bound == pins[key], f"{name}>={bound} but CI tests {pins[key]}"
