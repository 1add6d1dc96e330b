"""Compiled kernels of the closed-form IK (numba, cached on disk).

One implementation serves the single-pose and the batch paths: :func:`solve_pose` computes the
eight canonical branches of one pose; :func:`solve_batch` loops it over poses; :func:`expand`
turns branches into every in-limit joint vector (the 2π variants). The derivation is in
``dhkin.ik.analytic``; the constants travel in one float array laid out by the ``P_*`` indices.
"""

from __future__ import annotations

import math

import numpy as np
from numba import prange

from dhkin._jit import njit

# layout of the constants array
P_A1, P_A2, P_A3, P_D1, P_OFF, P_D4, P_D6 = 0, 1, 2, 3, 4, 5, 6
P_S1, P_S3, P_S4, P_S5, P_SA6, P_CA6, P_L3, P_PHI = 7, 8, 9, 10, 11, 12, 13, 14
P_OFFSET0 = 15  # 15..20: θ offsets
P_REACH_TOL, P_WRIST_TOL, P_SING_TOL, P_ORTHO_TOL = 21, 22, 23, 24
P_LOWER, P_UPPER = 25, 31  # 25..30 lower limits, 31..36 upper limits [rad]
P_LIMIT_TOL, P_DUP_TOL = 37, 38
N_PARAMS = 39

# flags, one byte per solution
WRIST_SINGULAR, ELBOW_SINGULAR, SHOULDER_SINGULAR, REACH_CLAMPED = 1, 2, 4, 8

# status codes of check_transform
OK, NOT_FINITE, NOT_RIGID = 0, 1, 2

TWO_PI = 2.0 * math.pi


@njit(nogil=True)
def wrap(x: float) -> float:
    """``x`` wrapped into (−π, π]."""
    y = x - TWO_PI * math.floor((x + math.pi) / TWO_PI)
    if y <= -math.pi:
        y += TWO_PI
    elif y > math.pi:
        y -= TWO_PI
    return y


@njit(nogil=True)
def check_transform(T: np.ndarray, tol: float) -> int:
    """OK, NOT_FINITE or NOT_RIGID (rotation not orthonormal with det +1, or bad last row)."""
    for i in range(4):
        for j in range(4):
            if not math.isfinite(T[i, j]):
                return NOT_FINITE
    if abs(T[3, 0]) > tol or abs(T[3, 1]) > tol or abs(T[3, 2]) > tol or abs(T[3, 3] - 1.0) > tol:
        return NOT_RIGID
    for i in range(3):
        for j in range(3):
            dot = T[0, i] * T[0, j] + T[1, i] * T[1, j] + T[2, i] * T[2, j]
            if abs(dot - (1.0 if i == j else 0.0)) > tol:
                return NOT_RIGID
    det = (
        T[0, 0] * (T[1, 1] * T[2, 2] - T[1, 2] * T[2, 1])
        - T[0, 1] * (T[1, 0] * T[2, 2] - T[1, 2] * T[2, 0])
        + T[0, 2] * (T[1, 0] * T[2, 1] - T[1, 1] * T[2, 0])
    )
    if abs(det - 1.0) > tol:
        return NOT_RIGID
    return OK


@njit(nogil=True)
def solve_pose(T, P, seed1, seed4, Q, valid, flags):
    """The eight canonical branches of pose ``T`` into ``Q`` (8, 6), ``valid`` (8,), ``flags`` (8,).

    Branch ``b = 4·shoulder + 2·elbow + wrist`` (each 0 or 1). ``seed1``/``seed4`` [rad] are used
    for q1 (wrist centre on the J1 axis, no lateral offset) and q4 (θ5 = 0), where they are free.
    """
    a1, a2, d1, off, d6 = P[P_A1], P[P_A2], P[P_D1], P[P_OFF], P[P_D6]
    s1, s4, s5 = P[P_S1], P[P_S4], P[P_S5]
    sa6, ca6, L3, phi = P[P_SA6], P[P_CA6], P[P_L3], P[P_PHI]
    s3 = P[P_S3]
    reach_tol, wrist_tol, sing_tol = P[P_REACH_TOL], P[P_WRIST_TOL], P[P_SING_TOL]
    for b in range(8):
        valid[b] = False
        flags[b] = 0
        for j in range(6):
            Q[b, j] = 0.0

    # R' = R · Rx(−α6): its third column is the J6 axis z5; the wrist centre is d6 behind the flange
    r00, r10, r20 = T[0, 0], T[1, 0], T[2, 0]
    r02 = sa6 * T[0, 1] + ca6 * T[0, 2]
    r12 = sa6 * T[1, 1] + ca6 * T[1, 2]
    r22 = sa6 * T[2, 1] + ca6 * T[2, 2]
    wx = T[0, 3] - d6 * r02
    wy = T[1, 3] - d6 * r12
    wz = T[2, 3] - d6 * r22

    # shoulder: WC_xy = Rz(θ1)·(r, −s1·off)
    rho = math.sqrt(wx * wx + wy * wy)
    disc = rho * rho - off * off
    base_flag = 0
    if disc < 0.0:
        if abs(off) - rho <= reach_tol:
            disc = 0.0
            base_flag |= REACH_CLAMPED
        else:
            return
    r0 = math.sqrt(disc)
    if r0 < sing_tol:
        base_flag |= SHOULDER_SINGULAR
    free_q1 = rho < sing_tol and abs(off) < sing_tol
    atan_w = math.atan2(wy, wx)

    for i_s in range(2):
        r = r0 if i_s == 0 else -r0
        th1 = seed1 + P[P_OFFSET0] if free_q1 else atan_w - math.atan2(-s1 * off, r)
        # the arm plane: J2 at the origin, WC at (x1, y1)
        x1 = r - a1
        y1 = s1 * (wz - d1)
        D = math.sqrt(x1 * x1 + y1 * y1)
        c = (D * D - a2 * a2 - L3 * L3) / (2.0 * a2 * L3)
        s_flag = base_flag
        if c > 1.0:
            if D - (abs(a2) + L3) <= reach_tol:
                c = 1.0
                s_flag |= REACH_CLAMPED
            else:
                continue
        elif c < -1.0:
            if abs(abs(a2) - L3) - D <= reach_tol:
                c = -1.0
                s_flag |= REACH_CLAMPED
            else:
                continue
        acos_c = math.acos(c)
        atan_xy = math.atan2(y1, x1)
        c1, sn1 = math.cos(th1), math.sin(th1)
        for i_e in range(2):
            beta = acos_c if i_e == 0 else -acos_c
            sb, cb = math.sin(beta), math.cos(beta)
            th3 = beta - phi
            th2 = atan_xy - math.atan2(L3 * sb, a2 + L3 * cb)
            e_flag = s_flag
            if sing_tol >= D or abs(a2) * L3 * abs(sb) / D < sing_tol:
                e_flag |= ELBOW_SINGULAR
            # R03 = Rz(θ1)Rx(α1) · Rz(θ2+θ3)Rx(α3), with α1 = s1·π/2, α3 = s3·π/2
            c23, s23 = math.cos(th2 + th3), math.sin(th2 + th3)
            A00, A01, A02 = c1, 0.0, s1 * sn1
            A10, A11, A12 = sn1, 0.0, -s1 * c1
            A20, A21, A22 = 0.0, s1, 0.0
            B00, B01, B02 = c23, 0.0, s3 * s23
            B10, B11, B12 = s23, 0.0, -s3 * c23
            B20, B21, B22 = 0.0, s3, 0.0
            R00 = A00 * B00 + A01 * B10 + A02 * B20
            R01 = A00 * B01 + A01 * B11 + A02 * B21
            R02 = A00 * B02 + A01 * B12 + A02 * B22
            R10 = A10 * B00 + A11 * B10 + A12 * B20
            R11 = A10 * B01 + A11 * B11 + A12 * B21
            R12 = A10 * B02 + A11 * B12 + A12 * B22
            R20 = A20 * B00 + A21 * B10 + A22 * B20
            R21 = A20 * B01 + A21 * B11 + A22 * B21
            R22 = A20 * B02 + A21 * B12 + A22 * B22
            # M = R03ᵀ · R' = Rz(θ4)Rx(α4)Rz(θ5)Rx(α5)Rz(θ6)
            m00 = R00 * r00 + R10 * r10 + R20 * r20
            m10 = R01 * r00 + R11 * r10 + R21 * r20
            m20 = R02 * r00 + R12 * r10 + R22 * r20
            m02 = R00 * r02 + R10 * r12 + R20 * r22
            m12 = R01 * r02 + R11 * r12 + R21 * r22
            m22 = R02 * r02 + R12 * r12 + R22 * r22
            c5 = -s4 * s5 * m22
            sq = math.sqrt(m02 * m02 + m12 * m12)
            for i_w in range(2):
                b = 4 * i_s + 2 * i_e + i_w
                sig = 1.0 if i_w == 0 else -1.0
                w_flag = e_flag
                if sq < wrist_tol:
                    th4 = seed4 + P[P_OFFSET0 + 3]
                    th5 = math.atan2(0.0, c5)
                    w_flag |= WRIST_SINGULAR
                else:
                    th4 = math.atan2(sig * s5 * m12, sig * s5 * m02)
                    th5 = math.atan2(sig * sq, c5)
                cc4, ss4 = math.cos(th4), math.sin(th4)
                cc5, ss5 = math.cos(th5), math.sin(th5)
                p00 = cc4 * cc5 * m00 + ss4 * cc5 * m10 + s4 * ss5 * m20
                p10 = s4 * s5 * (ss4 * m00 - cc4 * m10)
                th6 = math.atan2(p10, p00)
                Q[b, 0] = wrap(th1 - P[P_OFFSET0])
                Q[b, 1] = wrap(th2 - P[P_OFFSET0 + 1])
                Q[b, 2] = wrap(th3 - P[P_OFFSET0 + 2])
                Q[b, 3] = wrap(th4 - P[P_OFFSET0 + 3])
                Q[b, 4] = wrap(th5 - P[P_OFFSET0 + 4])
                Q[b, 5] = wrap(th6 - P[P_OFFSET0 + 5])
                valid[b] = True
                flags[b] = w_flag


@njit(nogil=True)
def _variants(q, lower, upper, tol, out):
    """The values ``q + 2πk`` within ``[lower − tol, upper + tol]`` (clipped into the range)."""
    k = math.ceil((lower - tol - q) / TWO_PI)
    n = 0
    while n < out.shape[0]:
        v = q + k * TWO_PI
        if v > upper + tol:
            break
        out[n] = min(max(v, lower), upper)
        n += 1
        k += 1
    return n


@njit(nogil=True)
def solve_all(T, P, seed1, seed4):
    """Every distinct in-limit joint vector reaching ``T``.

    Returns ``(status, n_branches, rows (k, 6), info (k, 2))``: ``info`` holds each row's branch and
    flags; ``n_branches`` counts the canonical branches reaching ``T``, limits aside. Rows come in
    branch order, then ascending 2π variants (last joint fastest); a row equal within the
    duplicate tolerance to an earlier one is dropped, so coinciding branches appear once.
    """
    status = check_transform(T, P[P_ORTHO_TOL])
    if status != OK:
        return status, 0, np.empty((0, 6)), np.empty((0, 2), dtype=np.int64)
    Q = np.empty((8, 6))
    valid = np.empty(8, dtype=np.bool_)
    flags = np.empty(8, dtype=np.uint8)
    solve_pose(T, P, seed1, seed4, Q, valid, flags)
    lim_tol, dup_tol = P[P_LIMIT_TOL], P[P_DUP_TOL]
    vals = np.empty((8, 6, 3))
    counts = np.zeros((8, 6), dtype=np.int64)
    n_branches = 0
    total = 0
    for b in range(8):
        if not valid[b]:
            continue
        n_branches += 1
        size = 1
        for j in range(6):
            counts[b, j] = _variants(Q[b, j], P[P_LOWER + j], P[P_UPPER + j], lim_tol, vals[b, j])
            size *= counts[b, j]
        total += size
    rows = np.empty((total, 6))
    info = np.empty((total, 2), dtype=np.int64)
    idx = np.zeros(6, dtype=np.int64)
    k = 0
    for b in range(8):
        if not valid[b]:
            continue
        empty = False
        for j in range(6):
            if counts[b, j] == 0:
                empty = True
        if empty:
            continue
        first_of_branch = k
        for j in range(6):
            idx[j] = 0
        while True:
            dup = False
            for r in range(first_of_branch):  # variants of one branch never coincide
                same = True
                for j in range(6):
                    if abs(rows[r, j] - vals[b, j, idx[j]]) > dup_tol:
                        same = False
                        break
                if same:
                    dup = True
                    break
            if not dup:
                for j in range(6):
                    rows[k, j] = vals[b, j, idx[j]]
                info[k, 0] = b
                info[k, 1] = flags[b]
                k += 1
            j = 5
            while j >= 0:
                idx[j] += 1
                if idx[j] < counts[b, j]:
                    break
                idx[j] = 0
                j -= 1
            if j < 0:
                break
    return OK, n_branches, rows[:k], info[:k]


@njit(nogil=True, parallel=True)
def solve_batch(Ts, P, seed1, seed4, Q, valid, flags, in_limits, status):
    """:func:`solve_pose` over ``Ts`` (N, 4, 4), in parallel; ``in_limits`` (N, 8) tells whether
    some 2π variant of each branch lies within the limits."""
    n = Ts.shape[0]
    for i in prange(n):
        status[i] = check_transform(Ts[i], P[P_ORTHO_TOL])
        if status[i] != OK:
            for b in range(8):
                valid[i, b] = False
                in_limits[i, b] = False
                flags[i, b] = 0
                for j in range(6):
                    Q[i, b, j] = np.nan
            continue
        solve_pose(Ts[i], P, seed1, seed4, Q[i], valid[i], flags[i])
        lim_tol = P[P_LIMIT_TOL]
        for b in range(8):
            ok = valid[i, b]
            if ok:
                for j in range(6):
                    q = Q[i, b, j]
                    k = math.ceil((P[P_LOWER + j] - lim_tol - q) / TWO_PI)
                    if q + k * TWO_PI > P[P_UPPER + j] + lim_tol:
                        ok = False
                        break
            else:
                for j in range(6):
                    Q[i, b, j] = np.nan
            in_limits[i, b] = ok
