"""Shared fixtures and the one pose-comparison helper of the test suite.

Tolerances: FK paths that compute the same product in a different order agree to rounding,
a few 1e-16 per operation over six links; 1e-12 (m and unitless rotation entries) leaves two
orders of magnitude of headroom while still catching any modelling error (a wrong sign, a
swapped offset or a unit slip shows up at 1e-3 or above).
"""

from __future__ import annotations

import contextlib
import io
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest
from hypothesis import settings

import dhkin

ROOT = Path(__file__).resolve().parents[1]
PAPER_ROBOT = "m710ic50_paper"  # the paper's table, as printed: the numbers the tests assert
M710_DIR = ROOT / "src" / "dhkin" / "robots" / PAPER_ROBOT  # robots/ links here
FK_ATOL = 1e-12


def assert_pose_close(a: np.ndarray, b: np.ndarray, atol: float = FK_ATOL) -> None:
    """Homogeneous transforms (or stacks of them) equal entry-wise within ``atol``."""
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape, f"shapes differ: {a.shape} vs {b.shape}"
    err = np.abs(a - b).max() if a.size else 0.0
    assert err <= atol, f"max |difference| {err:.3e} > {atol:.1e}"


def pin_residual(robot: dhkin.Robot, rows: np.ndarray, T: np.ndarray) -> float:
    """The largest entry-wise difference [m, unitless] between ``T`` and Pinocchio's tip frame
    at each of ``rows`` [rad] (an FK that is not the closed form's)."""
    import pinocchio as pin

    data = robot.model.createData()
    fid = robot.model.getFrameId(robot.tip_frame)
    worst = 0.0
    for q in rows:
        pin.framesForwardKinematics(robot.model, data, q)
        worst = max(worst, float(np.abs(data.oMf[fid].homogeneous - T).max()))
    return worst


def run_cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    """``dhkin ARGS`` run in this process through :func:`dhkin.cli.main` (its output captured),
    as a completed process: status, stdout, stderr. A subprocess costs a second of start-up a
    case; only the tests of signals, of the installed entry point and of exit codes as the
    system sees them need one."""
    from dhkin.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.chdir(cwd or Path.cwd()), contextlib.redirect_stdout(out), \
            contextlib.redirect_stderr(err):  # fmt: skip
        status = main(list(args))
    return subprocess.CompletedProcess(["dhkin", *args], status, out.getvalue(), err.getvalue())


def random_q(robot: dhkin.Robot, n: int, seed: int = 0) -> np.ndarray:
    """``n`` joint vectors uniform in the robot's limit box [rad]."""
    rng = np.random.default_rng(seed)
    return rng.uniform(robot.lower, robot.upper, size=(n, robot.n))


@pytest.fixture(scope="session")
def m710() -> dhkin.Robot:
    return dhkin.load(PAPER_ROBOT)


@pytest.fixture(scope="session")
def ur5() -> dhkin.Robot:
    return dhkin.load("ur5")


@pytest.fixture(scope="session")
def panda() -> dhkin.Robot:
    return dhkin.load("panda")


# Property tests: reproducible in CI (a fixed sequence of examples), exploratory elsewhere.
settings.register_profile("ci", derandomize=True, print_blob=True)
if os.environ.get("CI") == "true":
    settings.load_profile("ci")


# The test files that take longest, run first (seconds on one worker, measured per file with
# the 10^7-squares loop at 1.2 s): a test file stays in one worker (--dist loadfile) and, with
# --no-loadscope-reorder, the files go to the workers in collection order, so that the last
# ones are short and the two workers end together (one of these collected last kept one
# worker busy 10 s after the other had finished).
_LONGEST_FIRST = (
    "test_viewer.py",  # 20 s, Chromium
    "test_cli_faults.py",  # 20 s: commands interrupted in real processes
    "journeys/test_journey_page.py",  # 17 s, Chromium
    "test_fastest.py",  # 14 s
    "test_cli.py",  # 14 s
    "test_layers.py",  # 13 s: imports in fresh interpreters
    "test_ik_general.py",  # 12 s
    "test_ik_parallel.py",  # 12 s
    "test_viewer_framing.py",  # 11 s, Chromium
    "test_plots.py",  # 10 s
    "test_cli_wording.py",  # 10 s
    "test_collision_urdf.py",  # 10 s
    "test_workspace.py",  # 10 s
    "test_ik_general_kernel.py",  # 9 s
    "test_native353.py",  # 9 s
    "test_ik_analytic.py",  # 9 s
    "test_viewer_processes.py",  # 8 s
    "test_traj_properties.py",  # 7 s
    "test_fuzz_surfaces.py",  # 7 s
    "test_collision_cli.py",  # 7 s
)


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """The files of :data:`_LONGEST_FIRST` first, in its order; the rest as collected."""
    here = Path(__file__).resolve().parent
    rank = {name: i for i, name in enumerate(_LONGEST_FIRST)}

    def key(item: pytest.Item) -> int:
        path = item.path.resolve()
        return rank.get(path.relative_to(here).as_posix() if path.is_relative_to(here) else "",
                        len(rank))  # fmt: skip

    items.sort(key=key)  # stable: within a file, and among the rest, the collected order
