"""Cartesian straight lines of the flange, turned into joint space on one IK branch.

The flange moves along the segment between two poses with its orientation slerped, both on a
quintic time scaling ``s(t)`` (at rest, zero acceleration at both ends). Each sample is solved by
the closed-form IK on the branch of the start configuration, with every joint kept on the 2π
variant nearest the previous sample; the samples are joined by a C² cubic spline that starts and
ends at rest, velocity *and* acceleration zero (:func:`fit_at_rest`). Leaving the workspace,
leaving the joint limits or coming within ``singular_tol`` of a singularity raises an error that
says where along the line it happens.

The reported deviation from the line is measured on the returned trajectory itself: forward
kinematics at :data:`DENSE` points per spline segment, and at :data:`REFINE` points in the
segments where it is largest (:func:`largest_errors`).

"Inside the joint limits" is decided by one tolerance, :data:`~dhkin.limits.POSITION_TOL` [rad],
for the start, every sample and the spline between samples; the first sample is the start
configuration itself, and the branch followed is the one that reproduces it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from dhkin import _memory
from dhkin._validate import FloatArray, positive_scalar, transform
from dhkin.errors import InvalidInputError, SingularPathError, UnreachableError, UnreachableReason
from dhkin.limits import POSITION_TOL, JointLimits, joint_label
from dhkin.tolerances import SINGULARITY_TOL, TIME_TOL
from dhkin.traj.cartesian_path import DENSE as DENSE
from dhkin.traj.cartesian_path import MIN_SAMPLES as MIN_SAMPLES
from dhkin.traj.cartesian_path import REFINE as REFINE
from dhkin.traj.cartesian_path import REFINE_BAND as REFINE_BAND
from dhkin.traj.cartesian_path import REFINE_SEGMENTS as REFINE_SEGMENTS
from dhkin.traj.cartesian_path import CartesianPath, fit_at_rest, largest_errors, sample_intervals
from dhkin.traj.cartesian_path import follow_branch as follow_branch
from dhkin.traj.cartesian_path import start_of as start_of
from dhkin.traj.limits import position_extremes
from dhkin.traj.trajectory import Trajectory

if TYPE_CHECKING:
    from dhkin.robot import Robot

DEFAULT_RATE = 200.0
"""[Hz] The default IK sample rate of :func:`cartesian_line` (``samples_per_second``)."""
LINE_SAMPLE_BYTES = 320 * _memory.FLOAT
"""[bytes] Peak memory per IK sample of a line: its pose, the IK branches, the spline and its
derivatives."""


def _quintic_scaling(u: FloatArray) -> FloatArray:
    return u**3 * (10.0 - 15.0 * u + 6.0 * u**2)


def line_poses(T_start: FloatArray, T_end: FloatArray, s: FloatArray) -> FloatArray:
    """Poses at fractions ``s`` (k,) of the line from ``T_start`` to ``T_end``: position lerped,
    orientation slerped."""
    R0, R1 = T_start[:3, :3], T_end[:3, :3]
    w = pin.log3(R0.T @ R1)
    out = np.repeat(np.eye(4)[None], len(s), axis=0)
    for i, si in enumerate(s):
        out[i, :3, :3] = R0 @ pin.exp3(si * w)
        out[i, :3, 3] = T_start[:3, 3] + si * (T_end[:3, 3] - T_start[:3, 3])
    return out


def _distance_to_segment(p: FloatArray, a: FloatArray, b: FloatArray) -> FloatArray:
    d = b - a
    L2 = float(d @ d)
    u = np.clip(((p - a) @ d) / L2, 0.0, 1.0) if L2 > 0 else np.zeros(len(p))
    return np.linalg.norm(p - (a + u[:, None] * d), axis=1)


def _check_spline_range(robot: Robot, traj: Trajectory, duration: float) -> None:
    """Raise if the spline between samples leaves the joint range (exact extremes)."""
    lo, t_lo, hi, t_hi = position_extremes(traj)
    for j in range(robot.n):
        for value, time, bound, past in (
            (lo[j], t_lo[j], robot.lower[j], robot.lower[j] - lo[j]),
            (hi[j], t_hi[j], robot.upper[j], hi[j] - robot.upper[j]),
        ):
            if past > POSITION_TOL:
                s = float(_quintic_scaling(np.array(time / duration)))
                raise UnreachableError(
                    UnreachableReason.OUTSIDE_LIMITS,
                    f"the line leaves the joint limits between samples at {100 * s:.1f} % of "
                    f"the line (t = {time:.3f} s): {joint_label(j, robot.joint_names[j])} = "
                    f"{np.degrees(value):.4f} deg, past its limit {np.degrees(bound):.4f} deg by "
                    f"{past:.3g} rad",
                )


def cartesian_line(
    robot: Robot,
    q_seed: Any,
    T_end: Any,
    duration: Any = None,
    samples_per_second: float = 200.0,
    singular_tol: float = SINGULARITY_TOL,
    *,
    speed: float | None = None,
    angular_speed: float | None = None,
    limits: JointLimits | None = None,
) -> CartesianPath:
    """The flange from its pose at ``q_seed`` straight to ``T_end`` in ``duration`` [s], or at
    a commanded tip ``speed`` [m/s].

    With ``speed`` (and no ``duration``) the line is timed by
    :func:`~dhkin.traj.cartesian_speed.cartesian_move`: the tip moves at ``speed`` (and at most
    ``angular_speed`` [rad/s], default π) where the joints allow it, and the result is a
    :class:`~dhkin.traj.cartesian_speed.CartesianMove` that says where and why it is slower.

    Start before goal: ``cartesian_line(robot, q_seed, T_end, duration)``.

    Args:
        robot: a robot with closed-form IK.
        q_seed: start configuration [rad], within the limits: the line starts at its flange pose
            and follows its IK branch.
        T_end: target ``T_base_flange`` (4×4, [m]).
        duration: [s] (required unless ``speed`` is given).
        samples_per_second: IK samples per second (at least 20 in all).
        singular_tol: the path may not come closer than this to a singularity (the measures of
            :meth:`Robot.singularities`: |sin| between J4 and J6 axes, distances in [m]).
        speed: commanded linear speed of the tip [m/s], instead of ``duration``.
        angular_speed: commanded angular speed of the tip [rad/s] (with ``speed``).
        limits: the joint limits the timed line keeps (with ``speed``; default
            ``robot.limits()``, which a URDF robot without acceleration limits needs).

    Raises:
        UnreachableError: the line leaves the workspace or the joint limits (``reason`` says which
            and the message says where).
        SingularPathError: it passes within ``singular_tol`` of a singularity.
        InvalidInputError: neither ``duration`` nor ``speed`` is given, or both are; ``limits``
            without ``speed``.
    """
    if speed is not None or angular_speed is not None:
        if duration is not None:
            raise InvalidInputError("duration", duration, "no duration when a speed is given")
        if speed is None:
            raise InvalidInputError("speed", None, "a linear speed [m/s] with angular_speed")
        from dhkin.traj.cartesian_speed import cartesian_move  # (loads scipy's splines)

        angular = np.pi if angular_speed is None else angular_speed
        T_end = transform(T_end, "T_end")  # the caller's name for it, not cartesian_move's
        return cartesian_move(robot, q_seed, T_end, speed, angular, limits=limits,
                              samples_per_second=samples_per_second,
                              singular_tol=singular_tol)  # fmt: skip
    if limits is not None:
        raise InvalidInputError("limits", limits, "no limits without a speed (a line of a given "
                                "duration is timed by its duration alone)")  # fmt: skip
    if duration is None:
        raise InvalidInputError(
            "duration", None, "a value: cartesian_line(robot, q_seed, T_end, duration)"
        )
    T_end = transform(T_end, "T_end")
    given = duration
    duration = positive_scalar(duration, "duration", "s")
    rate = positive_scalar(samples_per_second, "samples_per_second", "Hz")
    k = int(sample_intervals(
        duration, rate, "IK samples of the line", LINE_SAMPLE_BYTES,
        rate_argument="samples_per_second", rate_value=samples_per_second,
        default_rate=DEFAULT_RATE, time_argument="duration", time_value=given,
        time_fits=lambda most: f"a duration ≤ {most:.6g} s at {rate:.6g} samples per second",
    )[0]) + 1  # fmt: skip
    if not duration / (k - 1) > TIME_TOL:  # the samples must be told apart
        expected = f"a duration of more than {(k - 1) * TIME_TOL:.3g} s"
        apart = f"its {k} IK samples must be more than {TIME_TOL:g} s apart"
        raise InvalidInputError("duration", given, expected, apart)
    q0, T_start, branch = start_of(robot, q_seed)
    t = np.linspace(0.0, duration, k)
    s = _quintic_scaling(t / duration)
    poses = line_poses(T_start, T_end, s)

    def where(i: int) -> str:
        return f"at {100 * s[i]:.1f} % of the line (t = {t[i]:.3f} s)"

    def near_singular(i: int, qi: FloatArray, at: str) -> None:
        report = robot.singularities(qi, tol=singular_tol)
        if report.kinds:
            kind = report.kinds[0]
            raise SingularPathError(
                kind, float(s[i]),
                f"the line passes within {singular_tol:g} of a {kind} singularity {at} "
                f"({kind} measure {report.measures[kind]:.3g})",
            )  # fmt: skip

    q = follow_branch(robot, poses, q0, branch, s, where, "line", check=near_singular, start=1)
    b, c = fit_at_rest(t, q)
    if not np.all(np.isfinite(c)):
        expected = "a duration whose joint velocities double precision represents"
        raise InvalidInputError("duration", given, expected, "the spline's derivatives overflow")
    traj = Trajectory.trusted(b, c, "cartesian_line", robot.joint_names)
    _check_spline_range(robot, traj, duration)
    a, e = T_start[:3, 3], T_end[:3, 3]

    def distance(times: FloatArray) -> FloatArray:
        return _distance_to_segment(robot.fk(traj.evaluate(times))[:, :3, 3], a, e)[:, None]

    deviation = float(largest_errors(traj, distance)[0])
    return CartesianPath(traj, t, q, poses, robot.ik_solver.branch_name(q[0], branch), deviation)
