"""Workspace: Monte Carlo samples against FK, statistics, reachability, and the dask path."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import dhkin
from conftest import random_q
from dhkin import workspace as W
from dhkin.errors import UnsupportedKind
from memory_cap import run_capped


def test_samples_are_fk_of_uniform_joint_vectors(m710: dhkin.Robot) -> None:
    P = W.sample_positions(m710, 5000, seed=3)
    assert P.shape == (5000, 3)
    # the same stream of joint vectors through Pinocchio's FK
    q = W._chunk_q(m710.dh, np.random.SeedSequence(3).spawn(1)[0], 5000)
    assert m710.within_limits(q).all()
    np.testing.assert_allclose(P, _pinocchio_positions(m710, q), atol=1e-12)
    # and the compiled product matches Pinocchio on arbitrary q too (modified D-H included)
    Q = random_q(m710, 200, seed=4)
    np.testing.assert_allclose(m710.dh._chain.positions(Q), _pinocchio_positions(m710, Q),
                               atol=1e-12)  # fmt: skip


def _pinocchio_positions(robot: dhkin.Robot, Q: np.ndarray) -> np.ndarray:
    """The flange positions [m] of Pinocchio's frames, one joint vector at a time."""
    import pinocchio as pin

    data, fid = robot.model.createData(), robot.model.getFrameId("flange")
    out = []
    for q in Q:
        pin.framesForwardKinematics(robot.model, data, q)
        out.append(data.oMf[fid].translation.copy())
    return np.array(out)


def test_modified_convention_positions() -> None:
    from dhkin.dh import table_from_arrays
    from dhkin.registry import from_table

    rng = np.random.default_rng(5)
    table = table_from_arrays(
        "mod", rng.uniform(-2, 2, 6), rng.uniform(-0.5, 0.5, 6), rng.uniform(-0.5, 0.5, 6),
        [-3] * 6, [3] * 6, convention="modified", theta_offset=rng.uniform(-1, 1, 6),
    )  # fmt: skip
    robot = from_table(table)
    Q = rng.uniform(-3, 3, (100, 6))
    out = np.empty((100, 3))
    table._chain.positions_into(Q, out)
    np.testing.assert_allclose(out, _pinocchio_positions(robot, Q), atol=1e-12)
    _assert_on_j2_axis(robot, Q)


def _assert_on_j2_axis(robot: dhkin.Robot, Q: np.ndarray) -> None:
    """The shoulder points of the statistics lie on the J2 axis, as Pinocchio places it."""
    import pinocchio as pin

    points = W._shoulder_points(robot.dh, Q[:, 0])
    data = robot.model.createData()
    for q, c in zip(Q, points):
        pin.forwardKinematics(robot.model, data, q)
        M = data.oMi[2]  # the J2 joint: rotates about its local z
        axis, origin = M.rotation[:, 2], M.translation
        off = (c - origin) - ((c - origin) @ axis) * axis
        assert np.linalg.norm(off) < 1e-12


def test_shoulder_points_standard(m710: dhkin.Robot) -> None:
    _assert_on_j2_axis(m710, random_q(m710, 50, seed=6))


def test_seeded_and_chunk_independent(m710: dhkin.Robot) -> None:
    a = W.sample_positions(m710, W.CHUNK + 10, seed=7)
    b = W.sample_positions(m710, W.CHUNK + 10, seed=7)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, W.sample_positions(m710, W.CHUNK + 10, seed=8))
    # a prefix of the same seed is the same samples
    np.testing.assert_array_equal(W.sample_positions(m710, 100, seed=7), a[:100])


def test_reach_statistics_against_geometry(m710: dhkin.Robot) -> None:
    s = W.reach_statistics(m710, 200_000, seed=1)
    P = W.sample_positions(m710, 200_000, seed=1)
    assert s.max_reach == pytest.approx(np.linalg.norm(P, axis=1).max())
    assert s.z_max == pytest.approx(P[:, 2].max()) and s.z_min == pytest.approx(P[:, 2].min())
    # the shoulder sphere cannot exceed a2 + |(a3, d4)| + d6 plus the lateral offset d2 + d3
    bound = 0.87 + math.hypot(0.17, 1.016) + 0.175
    assert bound - 0.02 < s.shoulder_sphere <= math.hypot(bound, 0.003) + 1e-12
    assert "reach sphere about the J2 axis [mm]" in s.table()


def test_reachability_map_agrees_with_ik_all(m710: dhkin.Robot) -> None:
    rmap = W.reachability_map(m710, voxel=0.4, n_orientations=8)
    assert rmap.fraction.min() >= 0 and rmap.fraction.max() <= 1
    assert (rmap.fraction > 0).any() and (rmap.fraction == 0).any()
    rotations = W.orientation_set(8)
    np.testing.assert_allclose(np.einsum("kji,kjl->kil", rotations, rotations),
                               np.broadcast_to(np.eye(3), (8, 3, 3)), atol=1e-12)  # fmt: skip
    _assert_map_counts_ik_all(m710, rmap, rotations, voxels=30, seed=9)


def _assert_map_counts_ik_all(robot: dhkin.Robot, rmap: W.ReachabilityMap, rotations: np.ndarray,
                              voxels: int, seed: int) -> None:  # fmt: skip
    """At ``voxels`` random voxel centres, the map's fraction is the share of ``rotations`` for
    which ``robot.ik_all`` finds a solution."""
    rng = np.random.default_rng(seed)
    for v in rng.choice(len(rmap.centers), voxels, replace=False):
        hits = 0
        for R in rotations:
            T = np.eye(4)
            T[:3, :3], T[:3, 3] = R, rmap.centers[v]
            hits += len(robot.ik_all(T)) > 0
        assert rmap.fraction[v] == pytest.approx(hits / len(rotations))


CRX_ROWS = [(0, 0, 0), (-90, 0, 0), (180, 540, 0), (-90, 0, -540), (90, 0, 150), (-90, 0, -160)]
"""FANUC CRX-10iA, modified D-H (alpha [deg], a, d [mm]): Abbes and Poisson, Robotics 13 (2024)
91, Table 2 (an offset wrist: neither closed-form family, the general 6R solver)."""


@pytest.mark.parametrize("arm", ["ur5_table", "crx10ia"])
def test_reachability_map_of_the_other_ik_families_agrees_with_ik_all(
    arm: str, tmp_path: Path
) -> None:
    """A UR-type D-H table (three parallel axes) and an offset-wrist arm: the map solves with
    the robot's own closed form and counts what ``ik_all`` finds at each voxel centre."""
    if arm == "ur5_table":
        robot = dhkin.load(Path(__file__).resolve().parent / "data" / "ur" / "ur5.toml")
    else:
        rows = "".join(
            f'[[joint]]\nname = "J{i}"\nalpha = {al}\na = {a}\nd = {d}\nlower = -180\nupper = 180\n'
            for i, (al, a, d) in enumerate(CRX_ROWS, start=1)
        )
        path = tmp_path / "crx.toml"
        path.write_text('[robot]\nname = "crx10ia"\nconvention = "modified"\n\n[units]\n'
                        f'length = "mm"\nangle = "deg"\n\n{rows}')  # fmt: skip
        robot = dhkin.load(path)
    voxel = 0.45 if arm == "ur5_table" else 0.6  # [m] the general solver: 3-5 ms a pose
    W.check_reachability(robot, voxel, 2)  # the early check passes: the robot has a closed form
    rmap = W.reachability_map(robot, voxel=voxel, n_orientations=2)
    assert (rmap.fraction > 0).any() and (rmap.fraction == 0).any()
    _assert_map_counts_ik_all(robot, rmap, W.orientation_set(2), voxels=12, seed=4)


def test_unsupported_and_bad_input(ur5: dhkin.Robot, m710: dhkin.Robot) -> None:
    with pytest.raises(dhkin.UnsupportedRobotError, match="needs a D-H robot") as info:
        W.sample_positions(ur5, 10)
    assert info.value.kind is UnsupportedKind.NO_DH_TABLE
    with pytest.raises(dhkin.InvalidInputError, match="n: got 0"):
        W.sample_positions(m710, 0)
    with pytest.raises(dhkin.InvalidInputError, match="voxel: got -1"):
        W.reachability_map(m710, voxel=-1)
    with pytest.raises(dhkin.InvalidInputError, match="n_orientations: got 0"):
        W.reachability_map(m710, n_orientations=0)


@pytest.fixture(scope="module")
def client():
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       host="127.0.0.1", dashboard_address=None)  # fmt: skip
    c = distributed.Client(cluster)
    yield c
    c.close()
    cluster.close()


def test_local_cluster_gives_the_same_result(m710: dhkin.Robot, client) -> None:
    n = 3 * W.CHUNK + 123
    local = W.sample_positions(m710, n, seed=11)
    seen = []
    remote = W.sample_positions(
        m710, n, seed=11, client=client, progress=lambda d, t: seen.append((d, t))
    )
    np.testing.assert_array_equal(remote, local)
    assert seen[-1] == (4, 4)
    assert W.reach_statistics(m710, n, 11, client) == W.reach_statistics(m710, n, 11)
    a = W.reachability_map(m710, voxel=0.5, n_orientations=6, client=client)
    b = W.reachability_map(m710, voxel=0.5, n_orientations=6)
    np.testing.assert_array_equal(a.fraction, b.fraction)


def test_workspace_command_local_and_on_the_cluster(tmp_path, client) -> None:
    import subprocess

    from conftest import run_cli

    def run(*extra: str) -> subprocess.CompletedProcess[str]:
        return run_cli("workspace", "--n", "20000", "--voxel", "0.5", "--orientations", "6",
                       *extra)  # fmt: skip

    local = run("--out", str(tmp_path / "a"))
    remote = run("--out", str(tmp_path / "b"), "--scheduler", client.scheduler.address)
    for result in (local, remote):
        assert result.returncode == 0, result.stderr
        assert "reach sphere about the J2 axis [mm]" in result.stdout
        # stderr is a pipe: plain progress lines, no \r bar
        assert "sampling: 100 %" in result.stderr and "reachability: 100 %" in result.stderr
    strip = [
        line for line in local.stdout.splitlines() if "time" not in line and "wrote" not in line
    ]
    assert strip == [line for line in remote.stdout.splitlines()
                     if "time" not in line and "wrote" not in line]  # fmt: skip
    for folder in ("a", "b"):
        assert (tmp_path / folder / "workspace.png").stat().st_size > 20_000
    bad = run("--out", str(tmp_path / "c"), "--scheduler", "tcp://127.0.0.1:1", "--timeout", "0.5")
    assert bad.returncode == 2 and "--scheduler: got 'tcp://127.0.0.1:1'" in bad.stderr


# ------------------------------------------------------------------ hostile arguments, sizes
@pytest.mark.parametrize("seed", [-1, float("nan"), "a", 1.5, True, None])
def test_sample_refuses_a_bad_seed(m710: dhkin.Robot, seed: object) -> None:
    with pytest.raises(dhkin.InvalidInputError, match=r"seed: got .*expected a whole number ≥ 0"):
        W.sample_positions(m710, 10, seed)  # type: ignore[arg-type]
    with pytest.raises(dhkin.InvalidInputError, match=r"seed: got"):
        W.reach_statistics(m710, 10, seed)  # type: ignore[arg-type]


@pytest.mark.parametrize("n", [2**70, 0, -3, 2.0, "10", float("inf")])
def test_sample_refuses_a_bad_count(m710: dhkin.Robot, n: object) -> None:
    with pytest.raises(
        dhkin.InvalidInputError, match=r"n: got .*expected a whole number of samples"
    ):
        W.sample_positions(m710, n)  # type: ignore[arg-type]


def test_work_that_cannot_fit_is_refused_before_it_starts(
    m710: dhkin.Robot, monkeypatch: pytest.MonkeyPatch
) -> None:
    from dhkin import _memory

    monkeypatch.setattr(_memory, "available_bytes", lambda: 100 << 20)  # 100 MiB, limit 80 MiB
    started = []
    chunk = W._sample_chunk
    monkeypatch.setattr(W, "_sample_chunk", lambda *a: started.append(a) or chunk(*a))
    # 10**7 positions are 240 MB: refused, with the estimate and the limit, before any chunk
    with pytest.raises(dhkin.InsufficientMemoryError,
                       match=r"n: got 10000000, .*10000000 flange positions needs about 0\.2\d* "
                             r"GiB; the limit is 0\.078\d* GiB") as info:  # fmt: skip
        W.sample_positions(m710, 10**7)
    assert started == [] and info.value.needed == pytest.approx(2.4e8, rel=0.05)
    assert isinstance(info.value, MemoryError)  # generic handlers keep working
    # small ones still run
    assert W.sample_positions(m710, 10).shape == (10, 3) and len(started) == 1
    # a reachability grid of 2 cm voxels (~1.2e7 points, >1 GB): refused before the grid
    with pytest.raises(dhkin.InsufficientMemoryError, match=r"voxel: got 0\.02, .*a grid of"):
        W.reachability_map(m710, 0.02)
    with pytest.raises(dhkin.InsufficientMemoryError, match=r"n_orientations: got 10000000"):
        W.orientation_set(10**7)


def test_statistics_of_a_huge_count_refuse_their_bookkeeping(m710: dhkin.Robot) -> None:
    # 2**62 samples would need 3.5e13 chunk tasks in memory (each chunk alone is streamed)
    with pytest.raises(dhkin.InsufficientMemoryError, match=r"chunks needs about"):
        W.reach_statistics(m710, 2**62)


def test_reachability_arguments_are_checked_without_the_work(m710: dhkin.Robot) -> None:
    with pytest.raises(dhkin.InvalidInputError, match=r"voxel: got 0\.0, expected a finite"):
        W.check_reachability(m710, 0.0)
    with pytest.raises(dhkin.InvalidInputError, match=r"n_orientations: got 0, expected"):
        W.check_reachability(m710, 0.2, 0)
    with pytest.raises(dhkin.InvalidInputError, match=r"n_orientations: got 3\.0"):
        W.orientation_set(3.0)  # type: ignore[arg-type]
    W.check_reachability(m710, 0.2, 32)


def test_reachability_map_unchanged_by_the_task_size(m710: dhkin.Robot) -> None:
    """Tasks now hold POSES_PER_TASK poses whatever the orientation count; with 32 orientations
    that is the former 256 voxels, and any other split gives the same map."""
    a = W.reachability_map(m710, 0.5, 8)
    saved = W.POSES_PER_TASK
    try:
        W.POSES_PER_TASK = 8 * 7  # 7 voxels per task: uneven chunks
        b = W.reachability_map(m710, 0.5, 8)
    finally:
        W.POSES_PER_TASK = saved
    np.testing.assert_array_equal(a.centers, b.centers)
    np.testing.assert_array_equal(a.fraction, b.fraction)
    assert (a.fraction > 0).any()


def test_statistics_beyond_the_sample_cap_are_refused_with_the_reason() -> None:
    """10¹⁰ samples ran for hours with no word (about a microsecond each, chunk by chunk):
    refused at once, saying why and what to do, in a child capped at 3 GiB."""
    out = run_capped("""
        import json, dhkin
        from dhkin import workspace as W
        robot = dhkin.load("m710ic50_paper")
        errors = []
        for n in (10**10, W.MAX_STATISTICS_SAMPLES + 1):
            try:
                W.reach_statistics(robot, n, progress=lambda done, total: errors.append(done))
            except dhkin.InvalidInputError as exc:
                errors.append(str(exc))
        print(json.dumps(errors))
    """)
    assert out.returncode == 0, out.stderr[-3000:]
    errors = json.loads(out.stdout.splitlines()[-1])
    assert len(errors) == 2 and all(isinstance(e, str) for e in errors)  # no chunk ran
    assert errors[0] == (
        "n: got 10000000000, expected a whole number of samples, 1 … 1073741824 (2**30) (1e+10 "
        "samples would run for about 2.78 h at a microsecond each; the figures stop moving long "
        "before: combine runs with other seeds for more)"
    )
    assert errors[1].startswith("n: got 1073741825, expected a whole number of samples, 1 … ")
    assert W.MAX_STATISTICS_SAMPLES == 2**30


def test_statistics_arguments_are_checked_without_the_work(m710: dhkin.Robot) -> None:
    """What a command checks before it samples anything with the same count."""
    message = r"^n: got 10000000000, expected a whole number of samples, 1 … 1073741824 "
    with pytest.raises(dhkin.InvalidInputError, match=message):
        W.check_statistics(m710, 10**10)
    with pytest.raises(dhkin.InvalidInputError, match=r"seed: got -1"):
        W.check_statistics(m710, 10, -1)
    with pytest.raises(dhkin.UnsupportedRobotError, match="needs a D-H robot") as info:
        W.check_statistics(dhkin.load("ur5"), 10)
    assert info.value.kind is UnsupportedKind.NO_DH_TABLE
    W.check_statistics(m710, W.MAX_STATISTICS_SAMPLES)


def test_statistics_report_their_progress_chunk_by_chunk(m710: dhkin.Robot) -> None:
    calls: list[tuple[int, int]] = []
    n = 2 * W.CHUNK + 5  # three chunks, the last of five samples
    with_progress = W.reach_statistics(m710, n, seed=5, progress=lambda *a: calls.append(a))
    assert calls == [(1, 3), (2, 3), (3, 3)]
    assert with_progress == W.reach_statistics(m710, n, seed=5)  # the same figures
