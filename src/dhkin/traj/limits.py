"""Exact limit checks of polynomial trajectories (position range, velocity, acceleration, jerk).

Peaks are exact, not sampled: on each segment the extremes of ``q^(k)`` lie at the segment's
ends or at the real roots of ``q^(k+1)`` inside it, which numpy finds from the coefficients.
:class:`~dhkin.limits.JointLimits` lives in :mod:`dhkin.limits` and is re-exported here.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from dhkin._validate import FloatArray, real_number
from dhkin.errors import InvalidInputError
from dhkin.limits import JointLimits, LimitCheck, Peak
from dhkin.tolerances import LIMIT_CHECK_RTOL, POLYNOMIAL_RELATIVE_EPS
from dhkin.traj.trajectory import Trajectory, derivative_order


def _horner(c: FloatArray, x: FloatArray) -> FloatArray:
    """The polynomial with ascending coefficients ``c`` at ``x`` (no numpy dispatch overhead)."""
    y = np.zeros_like(x)
    for a in c[::-1]:
        y = y * x + a
    return y


def _derivative_roots(d1: FloatArray) -> FloatArray:
    """Real parts of the roots of the polynomial with ascending coefficients ``d1`` (its top one
    nonzero): closed form up to degree 2, else the companion matrix and Newton steps."""
    if len(d1) == 2:
        return np.array([-d1[0] / d1[1]])
    if len(d1) == 3:
        c, b, a = d1
        disc = b * b - 4.0 * a * c
        if disc < 0:
            return np.array([-b / (2.0 * a)])  # the real part: nearest to an extreme
        q = -0.5 * (b + np.copysign(np.sqrt(disc), b))
        return np.array([q / a, c / q]) if q != 0 else np.array([0.0])
    roots = np.polynomial.polynomial.polyroots(d1)
    u = roots.real[np.isfinite(roots) & (roots.real > -0.1) & (roots.real < 1.1)]
    # Newton steps: the companion matrix loses the small roots' digits when another root is far
    # away (a tiny top coefficient); the raw roots stay candidates too
    d2 = d1[1:] * np.arange(1, len(d1))
    polished = u.copy()
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        for _ in range(4):
            polished = polished - _horner(d1, polished) / _horner(d2, polished)
    return np.concatenate([u, polished[np.isfinite(polished)]])


def critical_times(coeffs: FloatArray, h: float) -> FloatArray:
    """The segment's ends and the real roots in (0, ``h``) of the derivative of the polynomial with
    ascending ``coeffs``: where its extremes on [0, h] can be.

    The roots are found in the normalised time ``u = τ / h`` ∈ [0, 1], where terms whose size
    over the segment (``|c_i| hⁱ``) is below 1e-15 of the largest are dropped (rounding residue
    would otherwise put spurious, overflowing roots in the companion matrix); the roots of
    quadratic and linear derivatives are in closed form, higher ones are polished by Newton
    steps. Every real part of a root in (0, 1) is kept, nearly-real complex pairs and unpolished
    roots included: an extra candidate can only be evaluated, never hide an extreme.
    """
    h = float(h)
    scaled = coeffs * h ** np.arange(len(coeffs))
    size = np.abs(scaled)
    top = size.max() if len(size) else 0.0
    if not top > 0:
        return np.array([0.0, h])
    degree = int(np.flatnonzero(size > POLYNOMIAL_RELATIVE_EPS * top)[-1])
    if degree < 2:
        return np.array([0.0, h])
    u = _derivative_roots(scaled[1 : degree + 1] * np.arange(1, degree + 1))
    inside = u[(u > 0.0) & (u < 1.0)]
    return np.concatenate([[0.0, h], h * inside])


def _segment_extremes(
    c: FloatArray, h: FloatArray, absolute: bool
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Per segment of one joint (ascending coefficients ``c`` ``(m, d)``, durations ``h``
    ``(m,)``): the smallest and the largest value on ``[0, h]`` of the polynomial (of its
    absolute value if ``absolute``) and where, ``(lo, tau_lo, hi, tau_hi)`` each ``(m,)``.

    The candidates are :func:`critical_times`'s, in its order (the first wins a tie), and the
    values the same Horner sums: the segments whose derivative is at most quadratic are done
    all at once in closed form (the same formulas), higher ones one at a time.
    """
    m, d = c.shape
    scaled = c * h[:, None] ** np.arange(d)
    size = np.abs(scaled)
    big = size > POLYNOMIAL_RELATIVE_EPS * size.max(axis=1)[:, None]
    degree = np.where(big.any(axis=1), d - 1 - np.argmax(big[:, ::-1], axis=1), 0)
    u = np.full((m, 2), np.nan)
    with np.errstate(divide="ignore", invalid="ignore"):
        two = degree == 2  # a linear derivative
        u[two, 0] = -(scaled[two, 1] * 1.0) / (scaled[two, 2] * 2.0)
        three = degree == 3  # a quadratic one, as _derivative_roots solves it
        c0, b, a = scaled[three, 1] * 1.0, scaled[three, 2] * 2.0, scaled[three, 3] * 3.0
        disc = b * b - 4.0 * a * c0
        q = -0.5 * (b + np.copysign(np.sqrt(np.where(disc < 0, 0.0, disc)), b))
        r0 = np.where(disc < 0, -b / (2.0 * a), np.where(q != 0, q / a, 0.0))
        r1 = np.where((disc >= 0) & (q != 0), c0 / q, np.nan)
        u[three, 0], u[three, 1] = r0, r1
    u = np.where((u > 0.0) & (u < 1.0), u, np.nan)
    tau = np.column_stack([np.zeros(m), h, h[:, None] * u])
    values = np.zeros_like(tau)
    for coefficient in c.T[::-1]:
        values = values * tau + coefficient[:, None]
    if absolute:
        values = np.abs(values)
    missing = np.isnan(tau)
    i_lo = np.argmin(np.where(missing, np.inf, values), axis=1)
    i_hi = np.argmax(np.where(missing, -np.inf, values), axis=1)
    rows = np.arange(m)
    lo, t_lo = values[rows, i_lo], tau[rows, i_lo]
    hi, t_hi = values[rows, i_hi], tau[rows, i_hi]
    for k in np.flatnonzero(degree >= 4):  # the companion matrix and Newton steps
        t_k = critical_times(c[k], float(h[k]))
        v_k = _horner(c[k], t_k)
        if absolute:
            v_k = np.abs(v_k)
        a_lo, a_hi = int(np.argmin(v_k)), int(np.argmax(v_k))
        lo[k], t_lo[k], hi[k], t_hi[k] = v_k[a_lo], t_k[a_lo], v_k[a_hi], t_k[a_hi]
    return lo, t_lo, hi, t_hi


def position_extremes(traj: Trajectory) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Exact minimum and maximum position [rad] of each joint of ``traj``, and when [s]: ``(lo,
    t_lo, hi, t_hi)``, each ``(n,)``."""
    c = traj.derivative_coefficients(0)
    n = traj.n_joints
    lo, hi = np.empty(n), np.empty(n)
    t_lo, t_hi = np.empty(n), np.empty(n)
    b = traj.breakpoints
    for j in range(n):
        s_lo, tau_lo, s_hi, tau_hi = _segment_extremes(c[:, :, j], traj.durations, False)
        k_lo, k_hi = int(np.argmin(s_lo)), int(np.argmax(s_hi))  # the first segment on a tie
        lo[j], t_lo[j] = s_lo[k_lo], float(b[k_lo]) + tau_lo[k_lo]
        hi[j], t_hi[j] = s_hi[k_hi], float(b[k_hi]) + tau_hi[k_hi]
    return lo, t_lo, hi, t_hi


def range_peaks(traj: Trajectory, lower: Any, upper: Any) -> list[Peak]:
    """Per joint of ``traj``, the exact extreme position that comes closest to (or goes furthest
    past) an end of its range, ``lower`` to ``upper`` [rad], as a :class:`Peak` of order 0."""
    lo_lim = np.asarray(lower, dtype=float)
    hi_lim = np.asarray(upper, dtype=float)
    lo, t_lo, hi, t_hi = position_extremes(traj)
    out = []
    for j in range(traj.n_joints):
        center = 0.5 * (lo_lim[j] + hi_lim[j])
        name = traj.joint_names[j]
        below = Peak(j, 0, float(lo[j]), float(t_lo[j]), float(lo_lim[j]), float(center), name)
        above = Peak(j, 0, float(hi[j]), float(t_hi[j]), float(hi_lim[j]), float(center), name)
        out.append(above if above.ratio >= below.ratio else below)
    return out


def peaks(traj: Trajectory, order: int) -> list[Peak]:
    """The exact peak of ``|q^(order)|`` over ``traj`` per joint, ``order`` 0 position, 1
    velocity, 2 acceleration, 3 jerk (for the position against a range, :func:`range_peaks`)."""
    order = derivative_order(order)
    c = traj.derivative_coefficients(order)
    out = []
    for j in range(traj.n_joints):
        _, _, value, tau = _segment_extremes(c[:, :, j], traj.durations, True)
        k = int(np.argmax(value))  # the first segment on a tie
        time = float(traj.breakpoints[k]) + tau[k]
        out.append(Peak(j, order, float(value[k]), float(time), joint=traj.joint_names[j]))
    return out


def check(traj: Trajectory, limits: JointLimits, tol: float = LIMIT_CHECK_RTOL) -> LimitCheck:
    """The exact extremes of each joint of ``traj`` against ``limits``: its position against the
    range ``[lower, upper]`` and its velocity, acceleration and jerk peaks against their limits (the
    limits that are set).

    A velocity, acceleration or jerk peak violates its limit when its :attr:`Peak.ratio` exceeds
    ``1 + tol`` (``tol``: the relative excess allowed for rounding of a trajectory scaled exactly
    onto its limit); a position, when it goes past its range by more than
    :data:`~dhkin.limits.POSITION_TOL` [rad], the one tolerance of "inside the range" (the same
    as :func:`~dhkin.traj.cartesian.cartesian_line`'s). Raises if the joint counts differ.
    """
    if not isinstance(traj, Trajectory):
        raise InvalidInputError("traj", type(traj).__name__, "a Trajectory")
    if not isinstance(limits, JointLimits):
        raise InvalidInputError("limits", type(limits).__name__, "a JointLimits")
    tol_value = real_number(tol, "tol", "a finite tolerance ≥ 0 (relative)", minimum=0.0)
    if limits.n_joints != traj.n_joints:
        raise InvalidInputError(
            "limits", f"{limits.n_joints} joints", f"limits for {traj.n_joints} joints"
        )
    found = []
    if limits.lower is not None and limits.upper is not None:
        found += range_peaks(traj, limits.lower, limits.upper)
    for order, lim in limits.by_order().items():
        for p in peaks(traj, order):
            found.append(Peak(p.index, order, p.value, p.time, float(lim[p.index]), joint=p.joint))
    if not found:
        raise InvalidInputError("limits", limits, "at least one limit for the check")
    worst = max(found, key=lambda p: p.ratio)
    return LimitCheck(tuple(found), worst, tol_value)
