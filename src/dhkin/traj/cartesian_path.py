"""What the Cartesian planners share: the result, the IK branch followed, the spline at rest.

A Cartesian path of the flange (a straight line, :mod:`dhkin.traj.cartesian`; a blended move at a
commanded speed, :mod:`dhkin.traj.cartesian_speed`) starts at a joint vector within the limits
(:func:`start_of`), is solved sample by sample on that vector's IK branch
(:func:`follow_branch`), joined by a C² cubic spline at rest at both ends (:func:`fit_at_rest`),
and measured against its commanded path on the returned trajectory (:func:`largest_errors`).
The sample grids are sized, and refused before they are allocated, by :func:`sample_intervals`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from dhkin._validate import FloatArray, joint_vector
from dhkin.errors import (
    InvalidInputError,
    SingularPathError,
    UnreachableError,
    UnreachableReason,
)
from dhkin.ik.analytic import flag_names
from dhkin.limits import POSITION_TOL
from dhkin.tolerances import PATH_BRANCH_TOL
from dhkin.traj.trajectory import MAX_SAMPLES, Trajectory, grid_size

if TYPE_CHECKING:
    from dhkin.robot import Robot

MIN_SAMPLES = 20
"""The fewest sample intervals of a line (or of each stop-to-stop part of a move)."""
DENSE = 16
"""Forward-kinematics points per spline segment at which a path's deviation is measured."""
REFINE = 128
"""... and per segment in the segments whose measured deviation is within :data:`REFINE_BAND`
of the largest (at most :data:`REFINE_SEGMENTS` of them)."""
REFINE_BAND = 0.2
REFINE_SEGMENTS = 16


def fit_at_rest(
    t: FloatArray, q: FloatArray, ends: tuple[FloatArray, FloatArray] | None = None
) -> tuple[FloatArray, FloatArray]:
    """The C² cubic spline through the samples ``q`` ``(k, n)`` [rad] at times ``t`` (k ≥ 3,
    [s]) that starts and ends with zero velocity and the accelerations ``ends`` [rad/s²] (zero
    by default), as breakpoints ``(k + 2,)`` and coefficients ``(k + 1, 6, n)`` (see
    :class:`Trajectory`).

    A cubic spline through k points has room for one end condition per end; the second one
    (the acceleration) gets its freedom from one more knot, halfway through the first and the
    last interval (cubic splines with assigned initial and final velocities and accelerations,
    as in trajectory-planning textbooks). The spline passes through every sample exactly, and
    its end conditions hold to the rounding of the last coefficients (not of the solve).
    """
    from scipy.interpolate import make_interp_spline

    n = q.shape[1]
    zero = np.zeros(n)
    a0, a1 = (zero, zero) if ends is None else ends
    first, last = 0.5 * (t[0] + t[1]), 0.5 * (t[-2] + t[-1])
    knots = np.concatenate([[t[0]] * 4, [first], t[1:-1], [last], [t[-1]] * 4])
    spline = make_interp_spline(t, q, k=3, t=knots, axis=0,
                                bc_type=([(1, zero), (2, a0)], [(1, zero), (2, a1)]))  # fmt: skip
    b = np.concatenate([[t[0], first], t[1:-1], [last, t[-1]]])
    c = np.zeros((len(b) - 1, 6, n))
    for p in range(3):
        c[:, p] = spline(b[:-1], nu=p) / math.factorial(p)
    c[:, 3] = spline(0.5 * (b[1:] + b[:-1]), nu=3) / 6.0  # constant on each piece
    c[[0, 2, *range(3, len(b) - 2)], 0] = q[:-1]  # the samples themselves, to the bit
    c[0, 1], c[0, 2] = 0.0, 0.5 * a0  # the start, exactly
    # the last piece from the end backwards: q(T) = q[-1], q̇(T) = 0, q̈(T) = a1 exactly (the
    # solve's rounding, ~1e-11 of the acceleration, stays at the extra knot, like any other's)
    h, jerk = b[-1] - b[-2], 6.0 * c[-1, 3]
    c[-1, 0] = q[-1] + h * h * (0.5 * a1 - h * jerk / 6.0)
    c[-1, 1] = h * (-a1 + 0.5 * h * jerk)
    c[-1, 2] = 0.5 * (a1 - h * jerk)
    return b, c


def largest_errors(traj: Trajectory, errors: Callable[[FloatArray], FloatArray]) -> FloatArray:
    """The largest of each error of ``traj`` over its whole duration: ``errors``, called with
    times ``t`` (k,), gives the errors there ``(k, m)`` (e.g. a distance [m] from the commanded
    path by forward kinematics); returns the ``(m,)`` maxima.

    Each is evaluated at :data:`DENSE` points per segment, then at :data:`REFINE` points in the
    segments where it comes within :data:`REFINE_BAND` of its largest value (at most
    :data:`REFINE_SEGMENTS`, the largest first). Between samples the error of a spline through
    exact samples is a smooth bump per segment: 16 points find each bump's peak to about 1 %, the
    refinement the largest to about 0.01 %.
    """
    b = traj.breakpoints
    h = np.diff(b)
    per_segment = None
    step = max(1, 8192 // DENSE)  # segments per evaluation: a few MB at a time
    u = np.arange(DENSE) / DENSE
    for start in range(0, len(h), step):
        seg = slice(start, start + step)
        times = (b[:-1][seg, None] + u[None] * h[seg, None]).ravel()
        e = errors(times).reshape(len(h[seg]), DENSE, -1).max(axis=1)
        per_segment = e if per_segment is None else np.concatenate([per_segment, e])
    assert per_segment is not None
    best = per_segment.max(axis=0)
    best = np.maximum(best, errors(b[-1:])[0])
    fine = (np.arange(REFINE) + 0.5) / REFINE
    for col in range(per_segment.shape[1]):
        close = np.flatnonzero(per_segment[:, col] >= (1 - REFINE_BAND) * best[col])
        close = close[np.argsort(-per_segment[close, col])][:REFINE_SEGMENTS]
        if len(close) and best[col] > 0:
            times = (b[close, None] + fine[None] * h[close, None]).ravel()
            best[col] = max(best[col], float(errors(times)[:, col].max()))
    return best


def sample_intervals(seconds: Any, rate: float, what: str, nbytes: float, *,
                    rate_argument: str, rate_value: Any, default_rate: float,
                     time_argument: str, time_value: Any,
                     time_fits: Callable[[float], str]) -> FloatArray:  # fmt: skip
    """How many intervals the sample grids of ``seconds`` [s] (one or several parts) at ``rate``
    [Hz] have (at least :data:`MIN_SAMPLES` each), refused before anything is allocated when
    they have more than :data:`~dhkin.traj.trajectory.MAX_SAMPLES` points in all, or do not fit
    in memory at ``nbytes`` per point.

    The message names the rate (``rate_argument``) when the default rate would fit, else the
    argument that makes the time long (``time_argument``), with ``time_fits(most)``: what of it
    would fit, ``most`` [s] being the longest time that does at ``rate``.

    Args:
        seconds: the duration of each part [s] (one number or several).
        rate: the sample rate [Hz].
        what: what the samples are, for the message ("IK samples of the line").
        nbytes: [bytes] the peak memory per sample point.
        rate_argument: the caller's name of the rate; ``rate_value``: its value as given.
        rate_value: see ``rate_argument``.
        default_rate: [Hz] the caller's default rate.
        time_argument: the caller's name of what makes the time long; ``time_value``: its
            value as given.
        time_value: see ``time_argument``.
        time_fits: ``time_fits(most)`` words what of ``time_argument`` would fit.

    Returns:
        The intervals of each part, ``(len(seconds),)`` ints.
    """
    parts = np.atleast_1d(np.asarray(seconds, dtype=float))
    total = float(parts.sum())
    with np.errstate(over="ignore"):  # an infinite count is refused below, by its size
        counts = np.maximum(float(MIN_SAMPLES), np.ceil(parts * rate))
        at_default = float(np.maximum(MIN_SAMPLES, parts * default_rate).sum())
    if at_default + 1 <= MAX_SAMPLES:
        fits = (f"a rate giving at most {MAX_SAMPLES} samples over {total:.6g} s: "
                f"≤ {(MAX_SAMPLES - 1) / total:.6g} Hz")  # fmt: skip
        argument, value = rate_argument, rate_value
    else:
        fits = time_fits((MAX_SAMPLES - 1) / rate)
        argument, value = time_argument, time_value
    grid_size(float(counts.sum()) + 1, what, argument, value, fits, nbytes)
    return counts.astype(int)


@dataclass(frozen=True)
class CartesianPath:
    """A straight flange line in joint space.

    Attributes:
        trajectory: the joint trajectory (``method="cartesian_line"``).
        t: sample times [s], ``(k,)``; ``q``: joint samples [rad] ``(k, 6)`` (exact IK).
        T_base_flange: the sampled poses ``(k, 4, 4)`` on the line.
        branch: the IK branch name followed.
        max_deviation: [m] largest distance of the tip from the commanded path (the line; for a
            move, its lines and blends), by forward kinematics of :attr:`trajectory` at
            :data:`DENSE` points per spline segment and :data:`REFINE` in the worst ones (see
            :func:`largest_errors`): the spline interpolates in joint space, so between samples
            the tip leaves the path by this much.
    """

    trajectory: Trajectory
    t: FloatArray
    q: FloatArray
    T_base_flange: FloatArray
    branch: str
    max_deviation: float


def _branch_of(robot: Robot, T_start: FloatArray, q0: FloatArray) -> int:
    """The canonical IK branch whose solution is ``q0`` (modulo 2π), whatever the limits say."""
    start = robot.ik_batch(T_start[None], q_seed=q0)
    wrapped = start.q[0] - q0[None, :]
    distance = np.abs(np.angle(np.exp(1j * wrapped))).max(axis=1)
    distance = np.where(start.valid[0], distance, np.inf)
    branch = int(np.argmin(distance))
    if not distance[branch] < PATH_BRANCH_TOL:  # pragma: no cover - FK of q0 is always solved
        raise UnreachableError(UnreachableReason.OUT_OF_REACH, "no IK branch reproduces q_seed")
    return branch


def start_of(robot: Robot, q_seed: Any) -> tuple[FloatArray, FloatArray, int]:
    """Where a Cartesian move of ``robot`` starts: the joint vector ``q_seed`` [rad] (checked,
    within the limits), its tip pose ``T_world_tcp`` and the IK branch it is on, which the move
    follows."""
    q0 = joint_vector(q_seed, robot.n, "q_seed", batch=False)
    inside = robot.check_limits(q0, tol=POSITION_TOL)
    if not inside.ok:
        raise InvalidInputError("q_seed", q0.tolist(), "a configuration within the joint limits",
                                str(inside))  # fmt: skip
    T_start = robot.fk(q0)
    return q0, T_start, _branch_of(robot, T_start, q0)


def follow_branch(
    robot: Robot,
    poses: FloatArray,
    q0: FloatArray,
    branch: int,
    fractions: FloatArray,
    where: Callable[[int], str],
    what: str,
    check: Callable[[int, FloatArray, str], None] | None = None,
    start: int = 0,
) -> FloatArray:
    """Exact IK of ``robot`` for each of ``poses`` ``(k, 4, 4)`` [m] on one ``branch``, each joint
    on the 2π variant nearest the previous sample's (``q0`` [rad] before the first; rows before
    ``start`` are ``q0``): ``(k, n)`` [rad]. ``fractions`` (k,) says how far along the ``what``
    ("line", "path") each pose is; ``where``: ``where(i)`` words it for messages; ``check``:
    ``check(i, q_i, where(i))`` may raise at a sample (e.g. near a singularity).

    Raises:
        UnreachableError: the path leaves the workspace (``out_of_reach``) or the joint limits
            (``outside_limits``) on that branch.
        SingularPathError: the branch is flagged singular at a sample.
    """
    batch = robot.ik_batch(poses, q_seed=q0)
    q = np.empty((len(poses), robot.n))
    q[:start] = q0
    previous = q0
    lower, upper = robot.lower, robot.upper
    for i in range(start, len(poses)):
        at = where(i)
        if not batch.valid[i, branch]:
            raise UnreachableError(
                UnreachableReason.OUT_OF_REACH, f"the {what} leaves the workspace {at}"
            )
        if batch.flags[i, branch]:
            names = ", ".join(flag_names(batch.flags[i, branch]))
            raise SingularPathError(names.split("_")[0], float(fractions[i]), f"{names} {at}")
        qi = batch.q[i, branch]
        qi = qi + 2 * np.pi * np.round((previous - qi) / (2 * np.pi))  # nearest 2π variant
        if not ((qi > lower) & (qi < upper)).all():  # strictly inside is within: no report
            inside = robot.check_limits(qi, tol=POSITION_TOL)
            if not inside.ok:
                raise UnreachableError(
                    UnreachableReason.OUTSIDE_LIMITS,
                    f"the {what} leaves the joint limits {at}: {inside}",
                )
        if check is not None:
            check(i, qi, at)
        q[i] = previous = qi
    return q
