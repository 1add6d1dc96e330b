"""The compiled IK kernels: one specialisation each, built when first needed, any pose layout."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

import dhkin
from dhkin.ik import _kernel as K
from dhkin.ik.analytic import AnalyticIK

RT_TOL = 1e-9  # [m] and unitless: FK∘IK, largest entry of |T(q) − T|
Q_TEST = np.array([0.3, 0.5, 0.2, 0.4, 0.6, -0.2])  # [rad]


def residual(robot: dhkin.Robot, rows: np.ndarray, T: np.ndarray) -> float:
    """Largest |entry| of the raw D-H product at each row minus ``T``."""
    assert len(rows) > 0
    return float(np.abs(robot.dh.fk(np.asarray(rows)) - T).max())


def layouts(T: np.ndarray) -> dict[str, np.ndarray]:
    """The same pose as a C-ordered, a Fortran-ordered, a strided and a read-only array."""
    wide = np.zeros((4, 8))
    wide[:, ::2] = T
    frozen = T.copy()
    frozen.setflags(write=False)
    return {"C": T.copy(), "F": np.asfortranarray(T), "strided": wide[:, ::2], "read-only": frozen}


def test_every_layout_gives_the_same_rows_and_one_specialisation(m710: dhkin.Robot) -> None:
    T = np.ascontiguousarray(m710.fk(Q_TEST))
    poses = layouts(T)
    assert not poses["F"].flags.c_contiguous and not poses["strided"].flags.c_contiguous
    reference = m710.ik_all(poses["C"])
    assert residual(m710, reference, T) <= RT_TOL
    for name, pose in poses.items():
        np.testing.assert_array_equal(m710.ik_all(pose), reference, err_msg=name)
        sol = m710.ik_solutions(pose)
        np.testing.assert_array_equal(sol.q, reference, err_msg=name)
        batch = m710.ik_batch(np.stack([pose, pose]))
        assert residual(m710, batch.q[batch.valid], T) <= RT_TOL, name
        big = m710.ik_batch(np.stack([pose] * K.SERIAL_BELOW))  # the parallel kernel
        np.testing.assert_array_equal(big.q[0], batch.q[0], err_msg=name)
    for kernel in (K.solve_all(), K.all_rows(), K.solve_batch(), K.solve_batch_serial()):
        assert len(kernel.signatures) == 1, kernel.signatures


def test_a_fortran_ordered_batch_compiles_nothing_more(m710: dhkin.Robot) -> None:
    q = np.array([Q_TEST, Q_TEST + 0.1, Q_TEST - 0.2])
    T = np.ascontiguousarray(m710.fk(np.repeat(q, 7, axis=0)))  # 21 poses: the parallel kernel
    T_f = np.asfortranarray(T)
    assert not T_f.flags.c_contiguous
    a, b = m710.ik_batch(T), m710.ik_batch(T_f)
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.in_limits, b.in_limits)
    assert residual(m710, a.q[a.valid], T[np.nonzero(a.valid)[0]]) <= RT_TOL
    assert len(K.solve_batch().signatures) == 1


def test_a_single_pose_never_builds_the_batch_kernel() -> None:
    """A single-pose solve loads neither the parallel kernel nor compiles anything at import."""
    code = (
        "import numpy as np, dhkin\n"
        "from dhkin.ik import _kernel as K\n"
        "assert K.solve_all.cache_info().currsize == 0  # importing compiles nothing\n"
        "r = dhkin.load('m710ic50')\n"
        "rows = r.ik_all(r.fk(np.array([0.3, 0.5, 0.2, 0.4, 0.6, -0.2])))\n"
        "print(len(rows), K.solve_batch.cache_info().currsize)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    n_rows, batch_built = map(int, out.stdout.split())
    assert n_rows > 0 and batch_built == 0


def test_zero_wrist_tol_at_the_wrist_singularity_gives_finite_rows(m710: dhkin.Robot) -> None:
    """With ``wrist_tol = 0`` an exact θ5 = 0 is not flagged singular; the wrist's cosines must
    not come from a division by ``|sin θ5| = 0`` (NaN rows) but still reach the pose."""
    ik = AnalyticIK(m710.dh, wrist_tol=0.0)
    q = np.array([0.3, 0.5, 0.2, 0.4, 0.0, -0.2])
    T = m710.dh.fk(q)
    rows = ik.all(T)
    assert np.all(np.isfinite(rows))
    assert residual(m710, rows, T) <= RT_TOL
    batch = ik.batch(T[None])
    assert residual(m710, batch.q[batch.valid], T) <= RT_TOL


@pytest.mark.parametrize("q5", [1e-3, 0.7, math.pi / 2, 2.9])
def test_both_wrist_branches_reach_the_pose(m710: dhkin.Robot, q5: float) -> None:
    """The flip branch is derived from the noflip one (θ4 + π, −θ5, θ6 + π): each of the
    eight branches must reach the pose on its own, checked on the raw D-H product."""
    q = np.array([0.3, 0.5, 0.2, 0.4, q5, -0.2])
    T = m710.dh.fk(q)
    batch = m710.ik_batch(T[None])
    assert batch.valid[0].all()
    for b in range(8):
        assert residual(m710, batch.q[0, b : b + 1], T) <= RT_TOL, b
    # noflip (even b) has sin θ5 > 0, flip (odd b) sin θ5 < 0, θ5 = q5 + offset5
    sin5 = np.sin(batch.q[0, :, 4] + m710.dh.theta_offset[4])
    assert np.all(sin5[0::2] > 0) and np.all(sin5[1::2] < 0)


def test_a_batch_that_cannot_fit_is_refused_before_solving(
    m710: dhkin.Robot, monkeypatch: pytest.MonkeyPatch
) -> None:
    from dhkin import _memory

    T = np.broadcast_to(m710.fk(m710.configuration("check")), (1000, 4, 4)).copy()
    monkeypatch.setattr(_memory, "available_bytes", lambda: 100_000)  # limit 80 000 bytes
    monkeypatch.setattr(_memory, "SMALL", 0)
    with pytest.raises(dhkin.InsufficientMemoryError, match=r"T: .*IK branches of 1000 poses"):
        m710.ik_batch(T)
    assert m710.ik_batch(T[:10]).q.shape == (10, 8, 6)  # 4.2 kB fits
