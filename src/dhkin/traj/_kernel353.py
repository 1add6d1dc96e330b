"""Compiled objective of the 3-5-3 time optimum: the shortest total time at given duration ratios.

Exact peaks per joint: the cubic end segments in closed form; on the quintic the jerk (quadratic)
and acceleration (extremes at the jerk's roots) in closed form, the velocity at the roots of the
cubic acceleration, bracketed on a grid and refined by bisection to rounding.
"""

from __future__ import annotations

import math

import numpy as np

from dhkin._jit import njit
from dhkin.tolerances import POLYNOMIAL_RELATIVE_EPS, SEGMENT_RATIO_MIN

GRID = 32  # brackets for the roots of the quintic's acceleration


@njit(nogil=True)
def _quintic(x0, x1, v0, v1, a0, a1, h, c):
    d = x1 - x0
    c[0] = x0
    c[1] = v0
    c[2] = 0.5 * a0
    c[3] = (20.0 * d - (8.0 * v1 + 12.0 * v0) * h - (3.0 * a0 - a1) * h * h) / (2.0 * h**3)
    c[4] = (-30.0 * d + (14.0 * v1 + 16.0 * v0) * h + (3.0 * a0 - 2.0 * a1) * h * h) / (2.0 * h**4)
    c[5] = (12.0 * d - 6.0 * (v1 + v0) * h - (a0 - a1) * h * h) / (2.0 * h**5)


@njit(nogil=True)
def _vel(c, t):
    return c[1] + t * (2.0 * c[2] + t * (3.0 * c[3] + t * (4.0 * c[4] + t * 5.0 * c[5])))


@njit(nogil=True)
def _acc(c, t):
    return 2.0 * c[2] + t * (6.0 * c[3] + t * (12.0 * c[4] + t * 20.0 * c[5]))


@njit(nogil=True)
def _jerk(c, t):
    return 6.0 * c[3] + t * (24.0 * c[4] + t * 60.0 * c[5])


@njit(nogil=True)
def _quintic_peaks(c, h):
    """(|v|max, |a|max, |j|max) of one quintic segment on [0, h]."""
    vmax = max(abs(_vel(c, 0.0)), abs(_vel(c, h)))
    amax = max(abs(_acc(c, 0.0)), abs(_acc(c, h)))
    jmax = max(abs(_jerk(c, 0.0)), abs(_jerk(c, h)))
    # jerk is 6c3 + 24c4 t + 60c5 t²: its vertex, and its roots (extremes of the acceleration)
    qa, qb, qc = 60.0 * c[5], 24.0 * c[4], 6.0 * c[3]
    if qa != 0.0:
        tv = -qb / (2.0 * qa)
        if 0.0 < tv < h:
            jmax = max(jmax, abs(_jerk(c, tv)))
        disc = qb * qb - 4.0 * qa * qc
        if disc >= 0.0:
            sq = math.sqrt(disc)
            q = -0.5 * (qb + math.copysign(sq, qb))
            for r in (q / qa, qc / q if q != 0.0 else -1.0):
                if 0.0 < r < h:
                    amax = max(amax, abs(_acc(c, r)))
    elif qb != 0.0:
        r = -qc / qb
        if 0.0 < r < h:
            amax = max(amax, abs(_acc(c, r)))
    # velocity extremes: roots of the acceleration, bracketed on a grid, then bisection
    prev_t, prev_a = 0.0, _acc(c, 0.0)
    for k in range(1, GRID + 1):
        t = h * k / GRID
        a = _acc(c, t)
        if prev_a == 0.0:
            vmax = max(vmax, abs(_vel(c, prev_t)))
        elif prev_a * a < 0.0:
            # safeguarded Newton (bisection whenever a step leaves the bracket)
            lo, hi, flo = prev_t, t, prev_a
            x = 0.5 * (lo + hi)
            for _ in range(60):
                fx = _acc(c, x)
                if fx == 0.0:
                    break
                if fx * flo < 0.0:
                    hi = x
                else:
                    lo, flo = x, fx
                dj = _jerk(c, x)
                xn = x - fx / dj if dj != 0.0 else 0.5 * (lo + hi)
                if not lo < xn < hi:
                    xn = 0.5 * (lo + hi)
                if abs(xn - x) <= POLYNOMIAL_RELATIVE_EPS * h:
                    x = xn
                    break
                x = xn
            vmax = max(vmax, abs(_vel(c, x)))
        prev_t, prev_a = t, a
    return vmax, amax, jmax


@njit(nogil=True)
def shortest_total(w, T, vlim, alim, jlim):
    """λ: the smallest factor such that durations λ·T meet the limits (0 means unlimited).

    ``w`` (4, n) positions [rad]; ``T`` (3,) durations [s] (any scale); limits (n,), a
    non-positive entry meaning no limit for that order (velocity included).
    """
    t1, t2, t3 = T[0], T[1], T[2]
    n = w.shape[1]
    c = np.empty(6)
    lam = 0.0
    for j in range(n):
        d1, d3 = w[1, j] - w[0, j], w[3, j] - w[2, j]
        _quintic(w[1, j], w[2, j], 3.0 * d1 / t1, 3.0 * d3 / t3, 6.0 * d1 / t1**2,
                 -6.0 * d3 / t3**2, t2, c)  # fmt: skip
        vq, aq, jq = _quintic_peaks(c, t2)
        v = max(abs(3.0 * d1 / t1), abs(3.0 * d3 / t3), vq)
        a = max(abs(6.0 * d1 / t1**2), abs(6.0 * d3 / t3**2), aq)
        jk = max(abs(6.0 * d1 / t1**3), abs(6.0 * d3 / t3**3), jq)
        if vlim[j] > 0.0:
            lam = max(lam, v / vlim[j])
        if alim[j] > 0.0:
            lam = max(lam, math.sqrt(a / alim[j]))
        if jlim[j] > 0.0:
            lam = max(lam, (jk / jlim[j]) ** (1.0 / 3.0))
    return lam


@njit(nogil=True)
def shortest_totals(w, R, vlim, alim, jlim):
    """:func:`shortest_total` for each row of ``R`` (K, 3), as total time for unit-sum ratios."""
    out = np.empty(R.shape[0])
    for k in range(R.shape[0]):
        s = R[k, 0] + R[k, 1] + R[k, 2]
        out[k] = shortest_total(w, R[k] / s, vlim, alim, jlim)
    return out


@njit(nogil=True)
def _total(w, x0, x1, vlim, alim, jlim):
    r = np.empty(3)
    r[0], r[1], r[2] = x0, 1.0 - x0 - x1, x1
    if r[0] <= SEGMENT_RATIO_MIN or r[1] <= SEGMENT_RATIO_MIN or r[2] <= SEGMENT_RATIO_MIN:
        return 1e300
    return shortest_total(w, r, vlim, alim, jlim)


@njit(nogil=True)
def nelder_mead(w, start, size, vlim, alim, jlim, xtol, max_iter):
    """Nelder–Mead on the ratios (r1, r3) of :func:`shortest_total`; returns (r1, r3, total)."""
    P = np.empty((3, 2))
    F = np.empty(3)
    P[0, 0], P[0, 1] = start[0], start[1]
    P[1, 0], P[1, 1] = start[0] + size, start[1]
    P[2, 0], P[2, 1] = start[0], start[1] + size
    for i in range(3):
        F[i] = _total(w, P[i, 0], P[i, 1], vlim, alim, jlim)
    for _ in range(max_iter):
        order = np.argsort(F)
        P, F = P[order].copy(), F[order].copy()
        spread = max(abs(P[1, 0] - P[0, 0]), abs(P[1, 1] - P[0, 1]),
                     abs(P[2, 0] - P[0, 0]), abs(P[2, 1] - P[0, 1]))  # fmt: skip
        if spread < xtol or F[2] - F[0] <= POLYNOMIAL_RELATIVE_EPS * F[0]:
            break
        c0, c1 = 0.5 * (P[0, 0] + P[1, 0]), 0.5 * (P[0, 1] + P[1, 1])
        r0, r1 = 2.0 * c0 - P[2, 0], 2.0 * c1 - P[2, 1]
        fr = _total(w, r0, r1, vlim, alim, jlim)
        if fr < F[0]:
            e0, e1 = 3.0 * c0 - 2.0 * P[2, 0], 3.0 * c1 - 2.0 * P[2, 1]
            fe = _total(w, e0, e1, vlim, alim, jlim)
            if fe < fr:
                P[2, 0], P[2, 1], F[2] = e0, e1, fe
            else:
                P[2, 0], P[2, 1], F[2] = r0, r1, fr
        elif fr < F[1]:
            P[2, 0], P[2, 1], F[2] = r0, r1, fr
        else:
            if fr < F[2]:  # outside contraction
                k0, k1 = c0 + 0.5 * (r0 - c0), c1 + 0.5 * (r1 - c1)
            else:  # inside contraction
                k0, k1 = c0 + 0.5 * (P[2, 0] - c0), c1 + 0.5 * (P[2, 1] - c1)
            fk = _total(w, k0, k1, vlim, alim, jlim)
            if fk < min(fr, F[2]):
                P[2, 0], P[2, 1], F[2] = k0, k1, fk
            else:  # shrink towards the best
                for i in (1, 2):
                    P[i, 0] = P[0, 0] + 0.5 * (P[i, 0] - P[0, 0])
                    P[i, 1] = P[0, 1] + 0.5 * (P[i, 1] - P[0, 1])
                    F[i] = _total(w, P[i, 0], P[i, 1], vlim, alim, jlim)
    k = int(np.argmin(F))
    return P[k, 0], P[k, 1], F[k]


@njit(nogil=True)
def coefficients_353(w, T, out):
    """The 3-5-3's local coefficients into ``out`` (3, 6, n) (closed form; see polynomial.py).

    Returns how far [rad] the quintic's end misses the third point, the largest over the joints
    (rounding; large only when the durations are too far apart for double precision). The cubics
    meet their points by construction.
    """
    t1, t2, t3 = T[0], T[1], T[2]
    c = np.empty(6)
    miss = 0.0
    for j in range(w.shape[1]):
        d1, d3 = w[1, j] - w[0, j], w[3, j] - w[2, j]
        for s in range(3):
            for i in range(6):
                out[s, i, j] = 0.0
        out[0, 0, j] = w[0, j]
        out[0, 3, j] = d1 / t1**3
        _quintic(w[1, j], w[2, j], 3.0 * d1 / t1, 3.0 * d3 / t3, 6.0 * d1 / t1**2,
                 -6.0 * d3 / t3**2, t2, c)  # fmt: skip
        for i in range(6):
            out[1, i, j] = c[i]
        end = c[5]
        for i in range(4, -1, -1):
            end = end * t2 + c[i]
        miss = max(miss, abs(end - w[2, j]))
        if end != end:  # NaN: max() would drop it
            miss = math.inf
        k = d3 / t3**3
        out[2, 0, j] = w[3, j] - k * t3**3
        out[2, 1, j] = 3.0 * k * t3**2
        out[2, 2, j] = -3.0 * k * t3
        out[2, 3, j] = k
    return miss
