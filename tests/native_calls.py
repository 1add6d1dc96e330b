"""Every entry point of the five compiled modules, on good, boundary and hostile input.

Run as a script (``python tests/native_calls.py``) it calls the IK kernel (both families), the D-H
product, the 3-5-3 kernels, the one-joint jerk-limited kernel and the fastest plan's choices
directly and through the public API: regular, singular and clamped poses, batches over several
threads, poses with huge or tiny translations, joint ranges that give too many rows, constants out
of their ranges, wrong and misaligned layouts, NaN and infinity. It asserts only what the kernels
promise (no NaN in a returned row, the documented status or exception) and prints the modules it
called and ``calls: N``. Its use is to run under AddressSanitizer and UndefinedBehaviorSanitizer
(``tests/test_native_sanitizers.py``), which stop the process at the first invalid access or
undefined operation.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

import dhkin
from dhkin import _dhnative as D
from dhkin import _dhproduct
from dhkin.dh import table_from_arrays
from dhkin.ik import _native as K
from dhkin.ik.analytic import AnalyticIK
from dhkin.ik.parallel import ParallelIK
from dhkin.traj import _native353 as N
from dhkin.traj import _nativechoice as Q
from dhkin.traj import _nativejerk as S

DATA = Path(__file__).resolve().parent / "data" / "ur"
H = math.pi / 2
CALLS = [0]


def call(f: Callable[..., Any], *args: Any, raises: type[BaseException] | None = None,
         **kwargs: Any) -> Any:  # fmt: skip
    """``f(*args, **kwargs)``, counted; with ``raises``, that exception (and nothing else) is
    expected."""
    CALLS[0] += 1
    if raises is None:
        return f(*args, **kwargs)
    try:
        f(*args, **kwargs)
    except raises:
        return None
    raise AssertionError(f"{f.__name__}{args!r:.80} did not raise {raises.__name__}")


def built(kind: str, fields: dict[str, Any]) -> K.Solver | None:
    """The Solver of ``fields``, or None when its constructor refuses them (with the
    documented TypeError or ValueError, nothing else)."""
    CALLS[0] += 1
    try:
        return K.Solver(kind, **fields)
    except (TypeError, ValueError):
        return None


def misaligned(a: np.ndarray) -> np.ndarray:
    """A copy of ``a`` in a float64 view at byte offset 1 of a bytearray."""
    a = np.ascontiguousarray(a, dtype=np.float64)
    buf = bytearray(a.nbytes + 1)
    view = np.frombuffer(buf, dtype=np.float64, count=a.size, offset=1).reshape(a.shape)
    view[...] = a
    return view


def ik_outputs(n: int) -> tuple[np.ndarray, ...]:
    return (np.empty((n, 8, 6)), np.empty((n, 8), dtype=bool), np.empty((n, 8), dtype=np.uint8),
            np.empty((n, 8), dtype=bool), np.empty(n, dtype=np.int64))  # fmt: skip


def check_rows(rows: Any) -> None:
    if not isinstance(rows, int):
        assert np.isfinite(rows).all()


def ik_solver_calls(solver: AnalyticIK, q: np.ndarray, T: np.ndarray) -> None:
    P = solver.kernel
    for seed in (0.0, 2.5, -3.0, 1e300):
        check_rows(call(K.all_rows, P, T, seed, seed))
        status, _, rows, _ = call(K.solve_all, P, T, seed, -seed)
        assert status == K.OK and np.isfinite(rows).all()
    # batches: several chunks over 1, 2 and the default number of threads
    Ts = np.ascontiguousarray(np.broadcast_to(T, (2 * K.CHUNK + 3, 4, 4)))
    for threads in (0, 1, 2, 7):
        out = ik_outputs(len(Ts))
        assert call(K.solve_batch, P, Ts, 0.1, 0.2, *out, threads) == -1
        assert np.isfinite(out[0][out[1]]).all()
    call(K.solve_batch, P, Ts[:0], 0.0, 0.0, *ik_outputs(0), 0)
    # out of reach at every magnitude, tiny translations, not finite, not rigid
    for x in (1e3, 1.34e154, 1e155, 1e300, 1.7e308, -1.7e308, 1e-300, 5e-324):
        far = T.copy()
        far[:3, 3] = [x, -x, x]
        check_rows(call(K.all_rows, P, far, 0.0, 0.0))
        out = ik_outputs(1)
        call(K.solve_batch, P, far[None], 0.0, 0.0, *out, 1)
        assert np.isfinite(out[0][out[1]]).all()
    for bad in (np.full((4, 4), np.nan), np.zeros((4, 4)), np.eye(4) * 1e200):
        assert call(K.all_rows, P, bad, 0.0, 0.0) in (K.NOT_FINITE, K.NOT_RIGID)
        out = ik_outputs(2)
        assert call(K.solve_batch, P, np.stack([T, bad]), 0.0, 0.0, *out, 0) == 1
    # constants out of their ranges: refused when the solver is built; what is built solves
    fields = P.fields()
    step = "q1_step" if P.kind == "spherical" else "q6_step"
    for key in (step, "max_rows", "lower", "reach_tol", "ortho_tol", "reach", "l3"):
        for value in (0.0, -1.0, 1e-300, 1e300, np.nan, np.inf, 0, -1, 2**31, 2**62, 2**70):
            if key == "lower":
                value = np.r_[value, fields["lower"][1:]]
            bad = built(P.kind, {**fields, key: value})
            if bad is not None:
                call(K.all_rows, bad, T, 0.0, 0.0)
                call(K.solve_batch, bad, T[None], 0.0, 0.0, *ik_outputs(1), 0)
    # layouts the kernels refuse
    for bad_T in (np.asfortranarray(T), misaligned(T), T.astype(np.float32), T[:3], T.ravel()):
        call(K.all_rows, P, bad_T, 0.0, 0.0, raises=TypeError)
    again = call(K.Solver, P.kind, **{k: misaligned(v) if isinstance(v, np.ndarray) else v
                                      for k, v in fields.items()})  # fmt: skip
    check_rows(call(K.all_rows, again, T, 0.0, 0.0))  # converted: the solver keeps its own copy
    call(K.solve_batch, P, misaligned(T[None]), 0.0, 0.0, *ik_outputs(1), 0,
         raises=TypeError)  # fmt: skip
    call(K.all_rows, np.zeros(82), T, 0.0, 0.0, raises=TypeError)  # not a Solver
    call(K.all_rows, P, T, "x", 0.0, raises=TypeError)
    call(K.Solver, "cylindrical", **fields, raises=ValueError)
    call(K.all_rows, P, T, raises=TypeError)


def public_calls(robot: dhkin.Robot, q: np.ndarray) -> None:
    T = robot.fk(q)
    check_rows(call(robot.ik_all, T, q))
    call(robot.ik_solutions, misaligned(T), misaligned(q))
    call(robot.ik, T, q)
    batch = call(robot.ik_batch, misaligned(np.stack([T, T, T])))
    assert np.isfinite(batch.q[batch.valid]).all()
    far = T.copy()
    far[0, 3] = 1e300
    assert len(call(robot.ik_all, far)) == 0
    call(robot.ik, far, q, raises=dhkin.UnreachableError)
    call(robot.fk, misaligned(np.stack([q, q])))
    call(robot.jacobian, misaligned(q))


def ik_kernel_calls() -> None:
    m710 = dhkin.load("m710ic50_paper")
    ur5 = dhkin.load("ur5")
    ur5_table = dhkin.load(DATA / "ur5.toml")
    rng = np.random.default_rng(0)
    for robot in (m710, ur5, ur5_table):
        for q5 in (0.7, 0.0, 1e-12, math.pi):
            q = rng.uniform(-3, 3, 6)
            q[4] = q5
            ik_solver_calls(robot.ik_solver, q, np.ascontiguousarray(robot.fk(q)))
            public_calls(robot, q)
    # tables through the other paths: inexact twists (polished), modified convention with a
    # base, no lateral offset (the free q1 and its grid), a negative a2
    t = m710.dh
    inexact = table_from_arrays("inexact", np.round(t.alpha, 4), t.a, t.d, t.lower, t.upper,
                                theta_offset=t.theta_offset)  # fmt: skip
    puma = table_from_arrays(
        "puma",
        [0.3, -H, 0, -H, H, -H],
        [0.1, 0, 0.4318, 0.0203, 0, 0],
        [0, 0, 0.15005, 0.4318, 0, 0],
        [-3.0] * 6,
        [3.0] * 6,
        "modified",
    )
    no_offset = table_from_arrays("no_offset", [H, 0, H, -H, H, 0], [0.07, 0.36, 0, 0, 0, 0],
                                  [0.352, 0, 0, 0.38, 0, 0.065], [1.0, -3, -3, -3, -3, -3],
                                  [3.0] * 6)  # fmt: skip
    for table in (inexact, puma, no_offset):
        ik = AnalyticIK(table)
        q = np.array([2.0, 1.2, 0.1, 0.3, 0.8, -0.2])
        ik_solver_calls(ik, q, np.ascontiguousarray(table.fk(q)))
    # the wrist centre on the J1 axis of the arm without offset, the seed's q1 outside J1's range
    T = np.eye(4)
    T[:3, 3] = [0.0, 0.0, 0.9]
    for seed in (0.0, 2.0, -5.0):
        check_rows(call(K.all_rows, AnalyticIK(no_offset).kernel, T, seed, 0.0))
    # wide joint ranges (a table file allows 10 turns, a URDF any finite range): too many rows
    # is a status, never a truncation or an overflow
    g = ur5.ik_solver.classification
    for span in (60.0, 1e6, 1e9, 1e10, 1e300):
        fields = m710.ik_solver.kernel.fields()
        P = K.Solver("spherical", **{**fields, "lower": np.full(6, -span),
                                     "upper": np.full(6, span)})  # fmt: skip
        T = np.ascontiguousarray(t.fk(np.full(6, 0.3)))
        call(K.all_rows, P, T, 0.0, 0.0)
        call(K.solve_all, P, T, 0.0, 0.0)
        call(K.solve_batch, P, T[None], 0.0, 0.0, *ik_outputs(1), 0)
        wide = ParallelIK(g, np.full(6, -span), np.full(6, span), "wide")
        T = np.ascontiguousarray(ur5.fk(np.full(6, 0.3)))
        call(K.all_rows, wide.kernel, T, 0.0, 0.0)
        call(K.solve_batch, wide.kernel, T[None], 0.0, 0.0, *ik_outputs(1), 0)
    # narrow limits at the wrist singularity: the q6 grid
    q = np.array([0.4, -1.0, 1.2, 0.3, 0.0, 0.7])
    narrow = ParallelIK(g, np.r_[np.full(3, -6.0), q[3] - 0.2, -6.0, -6.0],
                        np.r_[np.full(3, 6.0), q[3] + 0.2, 6.0, 6.0], "narrow")  # fmt: skip
    for seed in (q[5], q[5] + 2.0, q[5] - 3.0):
        check_rows(call(K.all_rows, narrow.kernel, np.ascontiguousarray(ur5.fk(q)), 0.0, seed))
    for x in (0.0, -0.0, 1e300, -1e300, np.inf, -np.inf, np.nan, 5e-324, 3.5 * math.pi):
        call(K.wrap, x)
    call(K.available_cores)


def general_kernel_calls() -> None:
    """The general 6R kernel on random poses of a random arm, the published 16-solution pose,
    poses at multiples of 90° (special ones), crowded roots, huge and tiny translations, NaN,
    every reading, and malformed arguments."""
    from dhkin.ik.general import GeneralIK
    from dhkin.registry import from_table
    from general_arms import LIMITS, SIXTEEN_A, SIXTEEN_ALPHA, SIXTEEN_D, SIXTEEN_Q, TABLES

    arms = [from_table(TABLES[name]()) for name in ("random1", "crx")]
    arms.append(from_table(
        table_from_arrays("sixteen", SIXTEEN_ALPHA, SIXTEEN_A, SIXTEEN_D, *LIMITS)))  # fmt: skip
    rng = np.random.default_rng(3)
    # the CRX poses whose roots crowd on an arc, and whose second reading's solutions share θ2
    # in pairs (tests/test_ik_general_kernel.py): det M's complex LU, the dips between points,
    # the split of a double root
    picked = [7, 12, 21, 30, 31, 48, 154, 261]
    crowded = np.random.default_rng(5).uniform(-math.pi, math.pi, size=(300, 6))[picked]
    for robot in arms:
        ik = robot.ik_solver
        assert isinstance(ik, GeneralIK)
        C, scale, _, _, *rest = ik._kernel_args[0]
        qs = [
            *rng.uniform(-3, 3, size=(6, 6)),
            rng.integers(-2, 3, size=6) * H,
            SIXTEEN_Q,
            *crowded,
        ]
        poses = [np.ascontiguousarray(robot.fk(np.asarray(q, dtype=float))) for q in qs]
        far = poses[0].copy()
        far[:3, 3] = [1e300, -1e300, 4e6]
        tiny = poses[0].copy()
        tiny[:3, 3] = 5e-324
        bad = poses[0].copy()
        bad[2, 2] = np.nan
        for form in ik.readings:
            joints = np.array(form.joints, dtype=np.int64)
            for T in (*poses, far, tiny, bad):
                out = call(K.general_rows, C, scale, joints, form.backwards, *rest, T)
                if isinstance(out, tuple):
                    assert np.isfinite(out[0]).all() and np.isfinite(out[1]).all()
        for T in poses:
            call(ik.all, T)
        Ts = np.ascontiguousarray(np.stack([*poses, far, tiny, bad]))
        for threads in (0, 1, 3):
            rows = np.empty((len(Ts), K.GN_MAX, 6))
            sv = np.empty((len(Ts), K.GN_MAX))
            count = np.empty(len(Ts), dtype=np.int64)
            call(K.general_batch, C, scale, joints, False, Ts, rows, sv, count, threads)
            call(K.general_batch, C, scale, joints, False, Ts[:0], rows[:0], sv[:0], count[:0],
                 threads)  # fmt: skip
            call(K.general_batch, C, scale, joints, False, Ts, rows[:-1], sv, count, threads,
                 raises=TypeError)  # fmt: skip
        call(ik.batch, Ts[: len(poses)])
        call(ik.batch, Ts[: len(poses)], np.zeros(6))
        call(K.general_rows, C, scale, raises=TypeError)
        call(K.general_rows, misaligned(C), scale, joints, False, *rest, poses[0],
             raises=TypeError)  # fmt: skip
        call(K.general_rows, C, scale, joints[::-1].copy() * 0, False, *rest, poses[0],
             raises=ValueError)  # fmt: skip


def dh_kernel_calls() -> None:
    t = dhkin.load("m710ic50_paper").dh
    P = _dhproduct.parameters(t.alpha, t.a, t.d, t.theta_offset)
    Q = np.random.default_rng(1).uniform(-3, 3, size=(3 * D.CHUNK + 5, 6))
    Q[7, 2] = np.nan
    Q[9] = [1e300, -1e300, 4e6, -4.1e6, 1e17, 5e-324]
    for modified in (False, True):
        for threads in (0, 1, 3):
            for kernel, tail in ((D.fk, (4, 4)), (D.positions, (3,)), (D.jacobian, (6, 6))):
                out = np.empty((len(Q), *tail))
                assert call(kernel, P, modified, Q, out, threads) == 7
                call(kernel, P, modified, Q[:0], out[:0], threads)
                call(kernel, P, modified, misaligned(Q), out, threads, raises=TypeError)
                call(kernel, P, modified, Q, out[:-1], threads, raises=TypeError)
        theta = Q[:4].copy()
        theta[np.isnan(theta)] = 0.0
        call(D.links, P, modified, theta, np.empty((4, 6, 4, 4)))
    x = np.array([0.0, -0.0, 1e-300, 3.0, 4e6, -4.1e6, 1e17, 1e300, np.inf, -np.inf, np.nan])
    call(D.cos_sin, x, np.empty((len(x), 2)))
    base = np.eye(4)
    base[:3, 3] = [0.1, 0.2, 0.3]
    for chain in (D.Chain(P, False), D.Chain(P, True, base, base)):
        for q in (
            Q[0],
            Q[7],
            Q[9],
            Q[0].astype(np.float32),
            Q[0][:5],
            "q",
            Q[:2],
            Q[:6, 0],
            misaligned(Q[0]),
            Q[0].astype(">f8"),
        ):
            call(chain.fk, q)
            call(chain.jacobian, q)
            call(chain.axes, q)
    call(D.Chain, misaligned(P), False)  # converted: the chain keeps its own copy
    call(D.available_cores)


def traj_kernel_calls() -> None:
    w = np.array([[0.0, 0.1, -0.2], [0.5, 0.3, 0.1], [1.0, 0.4, 0.3], [1.2, 0.5, 0.5]])
    lim = [np.array([1.0, 2.0, 0.0]), np.array([2.0, 0.0, 3.0]), np.array([0.0, 5.0, 5.0])]
    for T in ([1.0, 2.0, 1.0], [1e-300, 1.0, 1e300], [0.0, 1.0, 1.0], [np.nan, 1.0, 1.0]):
        T = np.array(T)
        call(N.coefficients_353, w, T, np.empty((3, 6, 3)))
        call(N.shortest_total, w, T, *lim)
    R = np.array([[1.0, 2.0, 1.0], [0.0, 0.0, 0.0], [np.nan, 1.0, 1.0], [1e-300, 1.0, 1.0]])
    call(N.shortest_totals, w, R, *lim)
    for c, h in ((np.arange(6.0), 1.0), (np.zeros(6), 0.0), (np.full(6, np.nan), 1.0),
                 (np.arange(6.0), np.inf), (np.arange(6.0) * 1e300, 1e-300)):  # fmt: skip
        call(N.quintic_peaks, c, h)
    for start, size, xtol, iters in (
        ((0.3, 0.3), 1 / 24, 1e-10, 5000),
        ((0.3, 0.3), 0.0, 0.0, 50),
        ((np.nan, 0.3), 0.1, 1e-9, 10**6),
        ((2.0, 2.0), 0.1, 0.0, 50),
    ):
        call(N.nelder_mead, w, np.array(start), size, *lim, xtol, iters)
    nan_w = np.full((4, 3), np.nan)
    call(N.nelder_mead, nan_w, np.array([0.3, 0.3]), 0.1, *lim, 0.0, 10**6)
    for iters in (-1, 10**6 + 1, 2**62):
        call(N.nelder_mead, w, np.array([0.3, 0.3]), 0.1, *lim, 1e-9, iters, raises=ValueError)
    call(N.shortest_total, misaligned(w), np.ones(3), *lim, raises=TypeError)
    call(N.coefficients_353, w, np.ones(3), np.empty((3, 6, 2)), raises=TypeError)
    call(N.quintic_peaks, np.ones(5), 1.0, raises=TypeError)


def jerk_kernel_calls() -> None:
    rng = np.random.default_rng(0)
    m = 64
    V, A, J = rng.uniform(0.5, 3, m), rng.uniform(1, 10, m), rng.uniform(5, 60, m)
    a = rng.uniform(-1, 1, (2, m)) * np.minimum(A, np.sqrt(2 * J * V)) * 0.99
    v = rng.uniform(-1, 1, (2, m)) * (V - a * a / (2 * J)) * 0.99
    p = rng.uniform(-2, 2, (2, m))
    good = [p[0], v[0], a[0], p[1], v[1], a[1], V, A, J]
    out = np.empty(m)
    call(S.shortest_durations, *good, out)
    assert not np.isnan(out).any()
    for i, bad in ((0, np.nan), (1, 1e300), (2, -1e300), (3, np.inf), (6, 0.0), (7, -1.0),
                   (8, np.inf), (6, 1e-300), (8, 1e300), (3, 1e300), (0, -1e-300)):  # fmt: skip
        row = [x.copy() for x in good]
        row[i][::3] = bad
        call(S.shortest_durations, *row, out)
    same = [p[0], v[0], a[0], p[0], v[0], a[0], V, A, J]  # the same state: rest or ruckig's
    call(S.shortest_durations, *same, out)
    tiny = [x * 1e-150 for x in good[:6]] + good[6:]
    call(S.shortest_durations, *tiny, out)
    empty = [np.empty(0) for _ in range(10)]
    call(S.shortest_durations, *empty)
    call(S.shortest_durations, *good[:8], misaligned(good[8]), out, raises=TypeError)
    call(S.shortest_durations, *good[:8], good[8][:-1], out, raises=TypeError)
    call(S.shortest_durations, *good, out[::2], raises=TypeError)
    call(S.shortest_durations, *good, raises=TypeError)
    for row in np.column_stack(good).tolist()[:8]:
        call(S.shortest_duration, *row)
    call(S.shortest_duration, *([np.nan] * 9))
    call(S.shortest_duration, 1.0, raises=TypeError)
    call(S.shortest_duration, *(["x"] * 9), raises=TypeError)
    big = [np.tile(x, 100) for x in good]  # 6400 rows: chunks on every thread
    out = np.empty(len(big[0]))
    call(S.shortest_durations, *big, out)
    assert not np.isnan(out).any()
    pair_calls(rng)


def pair_calls(rng: np.random.Generator) -> None:
    """The pair step's tables: grids of the search's size over threads, one joint, nothing
    needed, hostile numbers, malformed layouts."""
    n, c1, c2 = 6, 21, 45
    lim = np.stack([rng.uniform(0.5, 3, n), rng.uniform(1, 10, n), rng.uniform(5, 60, n)])
    cap = np.minimum(lim[1], np.sqrt(2 * lim[2] * lim[0])) * 0.99

    def grid(c: int) -> tuple[np.ndarray, np.ndarray]:
        a = rng.uniform(-1, 1, (c, n)) * cap
        return rng.uniform(-1, 1, (c, n)) * (lim[0] - a * a / (2 * lim[2])) * 0.99, a

    (V1, A1), (V2, A2), (v0, a0), (v3, a3) = grid(c1), grid(c2), grid(1), grid(1)
    q, ends = rng.uniform(-2, 2, (4, n)), np.concatenate([v0, a0, v3, a3])
    need = np.ones((3, n), dtype=np.uint8)
    tables = [np.zeros((n, c1)), np.zeros((n, c1, c2)), np.zeros((n, c2))]
    good = [q, ends, V1, A1, V2, A2, need, lim, *tables]
    assert call(S.pair_durations, *good) == n * (c1 + c1 * c2 + c2)
    assert not any(np.isnan(t).any() for t in tables)
    call(S.pair_durations, *good[:6], np.zeros_like(need), *good[7:])
    for i, bad in ((0, np.nan), (1, 1e300), (2, -1e300), (4, np.inf), (7, 0.0), (7, -1.0)):
        args = [x.copy() for x in good]
        args[i][..., ::2] = bad
        call(S.pair_durations, *args)
    one = [np.ascontiguousarray(x[..., :1]) for x in (q, ends, V1, A1, V2, A2, need, lim)]
    call(S.pair_durations, *one, np.zeros((1, c1)), np.zeros((1, c1, c2)), np.zeros((1, c2)))
    call(S.pair_durations, *good[:2], misaligned(V1), *good[3:], raises=TypeError)
    call(S.pair_durations, *good[:6], need.astype(bool), *good[7:], raises=TypeError)
    call(S.pair_durations, *good[:10], np.zeros((n, c2 - 1)), raises=TypeError)
    call(S.pair_durations, *good[:10], raises=TypeError)


def choice_calls() -> None:
    rng = np.random.default_rng(1)
    tries = (np.empty((3, 2), dtype=np.int64), np.empty((3, 2)))
    for C, m in ((1, 1), (5, 3), (46, 6)):
        p_in, p_out = rng.uniform(0, 2, (C, m)), rng.uniform(0, 2, (C, m))
        p_in[rng.random((C, m)) < 0.2] = np.inf
        p_out[rng.random((C, m)) < 0.1] = np.nan
        for current in (4.0, 0.0, np.inf, np.nan):
            call(Q.via_choices, p_in, p_out, current, 1e-12, np.empty((3, m), dtype=np.int64),
                 np.empty((3, 2)))  # fmt: skip
    zeros = np.zeros((4, 2))
    for count, error in ((64, None), (65, ValueError), (0, ValueError)):
        call(Q.via_choices, zeros, zeros, 1.0, 0.0, np.empty((count, 2), dtype=np.int64),
             np.empty((count, 2)), raises=error)  # fmt: skip
    call(Q.via_choices, np.zeros((0, 2)), np.zeros((0, 2)), 1.0, 0.0, *tries, raises=ValueError)
    call(Q.via_choices, zeros, zeros[:3], 1.0, 0.0, *tries, raises=TypeError)
    call(Q.via_choices, zeros, zeros, 1.0, 0.0, tries[1], tries[1], raises=TypeError)
    call(Q.via_choices, misaligned(zeros), zeros, 1.0, 0.0, *tries, raises=TypeError)
    call(Q.via_choices, zeros, zeros, "x", 0.0, *tries, raises=TypeError)
    call(Q.via_choices, zeros, raises=TypeError)
    n, C = 6, 8  # a via step: the kernel planned inside, NaN and huge states handed back
    q = np.cumsum(rng.uniform(-1, 1, (3, n)), axis=0)
    ends = rng.uniform(-0.1, 0.1, (4, n))
    V, A = rng.uniform(-0.1, 0.1, (C - 1, n)), rng.uniform(-0.1, 0.1, (C - 1, n))
    V[2, 1], A[3, 2], q[1, 3] = np.nan, 1e300, np.inf
    limits = np.stack([np.full(n, 2.0), np.full(n, 8.0), np.full(n, 50.0)])
    for relevant, current in ((0.0, 100.0), (0.8, 5.0), (1.0, np.nan), (2.0, np.inf)):
        t_in, t_out = np.zeros((C, n)), np.zeros((C, n))
        t_in[0], t_out[0] = rng.uniform(0, 2, n), rng.uniform(0, 2, n)
        known, picks = np.zeros((2, n), dtype=np.uint8), np.empty((3 * (n + 1), n), np.int64)
        for _ in range(3):  # handed back: the caller fills the NaN rows and calls again
            count, _ = call(Q.via_step, q, ends, V, A, limits, current, 1e-12, relevant, 3, t_in,
                            t_out, known, picks)  # fmt: skip
            if count >= 0:
                break
            t_in[np.isnan(t_in)], t_out[np.isnan(t_out)] = np.inf, np.inf
    step = [q, ends, V, A, limits, 1.0, 0.0, 0.8, 3, np.zeros((C, n)), np.zeros((C, n)),
            np.zeros((2, n), dtype=np.uint8), np.empty((1, n), dtype=np.int64)]  # fmt: skip
    call(Q.via_step, *step)  # room for one choice: the first alone
    for index, bad, error in ((0, q[:2], TypeError), (2, V[:, :2], TypeError),
                              (8, 65, ValueError), (8, -1, ValueError), (9, step[9][:3], TypeError),
                              (11, step[11].astype(bool), TypeError)):  # fmt: skip
        changed = list(step)
        changed[index] = bad
        call(Q.via_step, *changed, raises=error)
    call(Q.via_step, *step[:5], raises=TypeError)
    for relevant in (0.0, 0.8, np.nan):
        call(Q.first_bounds, q, ends, V, A, limits, rng.uniform(0, 2, n), np.full(n, np.inf),
             relevant, np.empty(C - 1))  # fmt: skip
    call(Q.first_bounds, q, ends, V[:0], A[:0], limits, np.ones(n), np.ones(n), 0.8, np.empty(0))
    call(Q.first_bounds, q, ends, V, A, limits, np.ones(n), np.ones(n), 0.8, np.empty(C),
         raises=TypeError)  # fmt: skip
    call(Q.first_bounds, q[:2], ends, V, A, limits, np.ones(n), np.ones(n), 0.8, np.empty(C - 1),
         raises=TypeError)  # fmt: skip
    call(Q.first_bounds, q, ends, V, A, limits, np.ones(n - 1), np.ones(n), 0.8,
         np.empty(C - 1), raises=TypeError)  # fmt: skip
    call(Q.first_bounds, q, ends, raises=TypeError)
    limits4 = np.vstack([limits, limits[1]])
    x = rng.uniform(-1, 1, (2, n))
    for d, total, h in ((np.ones(n), 10.0, 0.25), (np.full(n, np.nan), np.nan, 1e300),
                        (np.zeros(n), np.inf, 0.0), (np.ones(n), 0.0, -1.0)):  # fmt: skip
        joint, move = 0, 0
        for _ in range(4 * n + 1):  # every move, asked again from the one after each
            joint, move, *_ = call(Q.single_move, q, ends, x, limits4, d, d, total, 1e-12,
                                   1 - 1e-9, h, joint, move)  # fmt: skip
            if joint < 0:
                break
            move += 1
    moves = [q, ends, x, limits4, np.ones(n), np.ones(n), 1.0, 0.0, 1.0, 0.1, 0, 0]
    call(Q.single_move, *moves[:10], 10**6, 0)  # past the last joint: none
    for index, bad, error in ((3, limits, TypeError), (2, x[:1], TypeError), (11, 5, ValueError),
                              (10, -1, ValueError), (10, 2**80, OverflowError)):  # fmt: skip
        changed = list(moves)
        changed[index] = bad
        call(Q.single_move, *changed, raises=error)
    for n, c1, c2 in ((1, 1, 1), (3, 4, 5), (6, 25, 25)):
        first, last = rng.uniform(0, 2, (n, c1)), rng.uniform(0, 2, (n, c2))
        middle = rng.uniform(0, 2, (n, c1, c2))
        for table, bad in ((first, np.inf), (middle, np.nan), (last, 0.0)):
            table[rng.random(table.shape) < 0.2] = bad
        a, b = np.empty((3, n), dtype=np.int64), np.empty((3, n), dtype=np.int64)
        call(Q.pair_choices, first, middle, last, a, b, np.empty(3))
        call(Q.pair_choices, np.full_like(first, np.inf), middle, last, a, b, np.empty(3))
        call(Q.pair_choices, first, middle, last[:, :0], a, b, np.empty(3), raises=TypeError)
        call(Q.pair_choices, first, middle[:, :, :0], last[:, :0], a, b, np.empty(3),
             raises=ValueError)  # fmt: skip
        call(Q.pair_choices, first, middle, last, a, b[:2], np.empty(3), raises=TypeError)
        call(Q.pair_choices, first, middle, last, a, b, np.empty(2), raises=TypeError)
        call(Q.pair_choices, first, middle[:, :, ::-1], last, a, b, np.empty(3),
             raises=TypeError if c2 > 1 else None)  # fmt: skip
        call(Q.pair_choices, first, middle, last, a.astype(float), b, np.empty(3),
             raises=TypeError)  # fmt: skip
    call(Q.pair_choices, raises=TypeError)
    for k, n in ((2, 1), (5, 6), (40, 3)):  # chains: NaN, infinite and zero durations
        sizes = [1, *rng.integers(1, 6, k - 2).tolist(), 1]
        tables = tuple(rng.uniform(0, 2, (sizes[i], sizes[i + 1], n)) for i in range(k - 1))
        for t, bad in zip(tables, itertools.cycle((np.nan, np.inf, 0.0)), strict=False):
            t[rng.random(t.shape) < 0.2] = bad
        for passes in (0, 1, 12):
            call(Q.chain_choices, tables, 1e-12, 1e-7, passes, passes,
                 np.zeros((k, n), dtype=np.int64))  # fmt: skip
        call(Q.chain_choices, tables, 1e-12, 1e-7, 2, 2, np.ones((k + 1, n), dtype=np.int64),
             raises=TypeError)  # fmt: skip
        call(Q.chain_choices, tables, 1e-12, 1e-7, 2, 2, np.full((k, n), 9, dtype=np.int64),
             raises=ValueError)  # fmt: skip
        no_joint = (*tables[:-1], tables[-1][:, :, :0].copy())  # the first: none; a later: n
        call(Q.chain_choices, no_joint, 1e-12, 1e-7, 1, 1, np.zeros((k, n), dtype=np.int64),
             raises=ValueError if k == 2 else TypeError)  # fmt: skip
    call(Q.chain_choices, (), 0.0, 0.0, 1, 1, np.zeros((1, 1), dtype=np.int64), raises=TypeError)
    call(Q.chain_choices, [np.ones((1, 1, 1))], 0.0, 0.0, 1, 1, np.zeros((2, 1), dtype=np.int64),
         raises=TypeError)  # fmt: skip
    call(Q.chain_choices, (np.ones((1, 1, 1)),), 0.0, 0.0, -1, 1,
         np.zeros((2, 1), dtype=np.int64), raises=ValueError)  # fmt: skip
    call(Q.chain_choices, (misaligned(np.ones((1, 1, 1))),), 0.0, 0.0, 1, 1,
         np.zeros((2, 1), dtype=np.int64), raises=TypeError)  # fmt: skip


def main() -> None:
    ik_kernel_calls()
    general_kernel_calls()
    dh_kernel_calls()
    traj_kernel_calls()
    jerk_kernel_calls()
    choice_calls()
    print("modules:", *(m.__file__ for m in (K, D, N, S, Q)))
    print(f"calls: {CALLS[0]}")


if __name__ == "__main__":
    main()
