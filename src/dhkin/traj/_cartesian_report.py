"""The result of :func:`~dhkin.traj.cartesian_speed.cartesian_move`: where and why the tip is slow.

:class:`CartesianMove` is the timed move with what was measured on it (the tip's speed, its
deviation from the path and the commanded orientation), :class:`SlowDown` an interval where the
tip is slower than commanded, with its cause (:func:`slowdowns_of`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from dhkin._validate import FloatArray
from dhkin.limits import ORDER_NAMES, JointLimits, Peak, joint_label
from dhkin.traj._cartesian_geometry import Piece, distance_to_path, poses_at, rotation_angle
from dhkin.traj._cartesian_timing import Timing
from dhkin.traj.cartesian_path import CartesianPath, largest_errors
from dhkin.traj.trajectory import Trajectory

if TYPE_CHECKING:
    from dhkin.robot import Robot

SLOW_FRACTION = 0.99
"""The tip counts as slower than commanded below this fraction of the commanded speed."""
NEAR_SINGULAR_TOL = 0.05
"""A slow-down is put down to a singularity when its measure is below this (see
:meth:`Robot.singularities`: unitless for the wrist, [m] for elbow and shoulder)."""
AT_LIMIT = 0.8
"""A slow-down is put down to a joint's limit when the joint uses at least this fraction of it
(else to the start or stop ramp)."""


@dataclass(frozen=True)
class SlowDown:
    """An interval where the tip moves slower than commanded.

    Attributes:
        t_start, t_end: [s] the interval.
        s_start, s_end: where along the path, as fractions of its nominal length (0 start, 1 end).
        min_ratio: the lowest achieved / commanded speed in it.
        cause: ``"velocity"``, ``"acceleration"`` or ``"jerk"`` (a joint's limit, the joint
            using at least :data:`AT_LIMIT` of it), ``"tcp acceleration"``, ``"start"`` /
            ``"stop"`` (accelerating from or braking to rest, also at a corner without blend:
            ``joint`` is then the one nearest its acceleration limit), ``"transition"`` (between
            two speeds, no limit above :data:`AT_LIMIT`) or ``"uniform"`` (the final uniform
            slow-down).
        joint: the index (0-based) of the limiting joint, or ``None``.
        singularity: the singularity the joint velocity is near (``"wrist"``, …), or ``""``.
        limit: for ``"uniform"``, the limit of ``joint`` that set it (``"velocity"``,
            ``"acceleration"`` or ``"jerk"``: the one the slowed move reaches); else ``""``.
    """

    t_start: float
    t_end: float
    s_start: float
    s_end: float
    min_ratio: float
    cause: str
    joint: int | None = None
    singularity: str = ""
    limit: str = ""

    def __str__(self) -> str:
        who = f" of {joint_label(self.joint)}" if self.joint is not None else ""
        if self.limit:
            who = f" ({self.limit}{who})"
        near = f" near the {self.singularity} singularity" if self.singularity else ""
        return (
            f"t = {self.t_start:.3f}…{self.t_end:.3f} s ({100 * self.s_start:.1f}…"
            f"{100 * self.s_end:.1f} % of the path): down to {100 * self.min_ratio:.1f} % of the "
            f"commanded speed, {self.cause}{who}{near}"
        )


@dataclass(frozen=True)
class CartesianMove(CartesianPath):
    """A tip move at a commanded speed (a :class:`~dhkin.traj.cartesian_path.CartesianPath` with the
    speed report).

    Attributes:
        speed: [m/s] commanded linear speed; angular_speed: [rad/s] commanded angular speed.
        blend: [m] the corner blend radius asked for.
        tcp_speed: ``(k,)`` [m/s] the tip's linear speed at the sample times :attr:`t`, from the
            joint velocities and the Jacobian.
        tcp_angular_speed: ``(k,)`` [rad/s] its angular speed.
        commanded_speed: ``(k,)`` [m/s] the linear speed the command asks for at each sample
            (lower than :attr:`speed` where the angular speed rules, or where :attr:`speed` is
            above what the joints could give the tip (see :func:`cartesian_move`); 0 nowhere).
        speed_ratio: ``(k,)`` achieved / commanded path speed (1 where the tip moves as
            commanded).
        slowdowns: where and why the tip is slower than commanded.
        corner_deviation: [m] per inner corner, how far the blended path passes from the corner.
        max_orientation_error: [rad] largest angle between the tip's orientation and the
            commanded one at the same point of the path, by forward kinematics of
            :attr:`trajectory` sampled as for :attr:`max_deviation`.
        uniform_factor: the final uniform time-scaling factor (1 when none was needed).
    """

    speed: float = 0.0
    angular_speed: float = 0.0
    blend: float = 0.0
    tcp_speed: FloatArray | None = None
    tcp_angular_speed: FloatArray | None = None
    commanded_speed: FloatArray | None = None
    speed_ratio: FloatArray | None = None
    slowdowns: tuple[SlowDown, ...] = ()
    corner_deviation: FloatArray | None = None
    max_orientation_error: float = 0.0
    uniform_factor: float = 1.0


def report_move(robot: Robot, traj: Trajectory, t: FloatArray, q: FloatArray,
                poses: FloatArray, s_t: FloatArray, S: float, pieces: list[Piece],
                starts: FloatArray, limits: JointLimits, branch: str, speed: float,
                angular_speed: float, blend: float, corner: FloatArray, factor: float,
                s_acc: float, timing: Timing, binding: Peak | None) -> CartesianMove:  # fmt: skip
    """The move with what is measured on it: the tip's speeds at the samples, its largest
    deviation from the path and orientation error (by forward kinematics), and the slow-downs."""
    qd = traj.evaluate(t, 1)
    J = robot.jacobian(np.ascontiguousarray(q))
    v_lin = np.linalg.norm(np.einsum("kij,kj->ki", J[:, :3], qd), axis=1)
    v_ang = np.linalg.norm(np.einsum("kij,kj->ki", J[:, 3:], qd), axis=1)
    _, lin = poses_at(pieces, starts, s_t)
    ratio = np.clip(timing(t, 1), 0.0, None)  # the path speed ṡ of the time law, exact

    def errors(times: FloatArray) -> FloatArray:
        """Distance from the path [m] and orientation error [rad] of the tip at ``times``, by
        forward kinematics, against the commanded pose at the same point of the path."""
        T_tip = robot.fk(traj.evaluate(times))
        s = timing(times)
        want, _ = poses_at(pieces, starts, s)
        return np.column_stack([distance_to_path(T_tip[:, :3, 3], s, pieces, starts),
                                rotation_angle(want[:, :3, :3], T_tip[:, :3, :3])])  # fmt: skip

    deviation, angle = largest_errors(traj, errors)
    slow = slowdowns_of(robot, traj, t, q, s_t, S, ratio, limits, binding, s_acc)
    return CartesianMove(
        trajectory=traj, t=t, q=q, T_base_flange=poses, branch=branch,
        max_deviation=float(deviation), speed=speed, angular_speed=angular_speed, blend=blend,
        tcp_speed=v_lin, tcp_angular_speed=v_ang, commanded_speed=lin, speed_ratio=ratio,
        slowdowns=slow, corner_deviation=corner, max_orientation_error=float(angle),
        uniform_factor=factor,
    )  # fmt: skip


def slowdowns_of(robot: Robot, traj: Trajectory, t: FloatArray, q: FloatArray,
                 s_t: FloatArray, S: float, ratio: FloatArray, limits: JointLimits,
                 binding: Peak | None, s_acc: float) -> tuple[SlowDown, ...]:  # fmt: skip
    """The intervals where ``ratio < SLOW_FRACTION``, each with its cause; with ``binding``
    (the peak that set a uniform slow-down, on its limit after it) one uniform slow-down
    naming that limit and joint."""
    assert limits.velocity is not None and limits.acceleration is not None
    qd = traj.evaluate(t, 1)
    vel = np.abs(qd) / limits.velocity  # how close each joint is to its speed limit
    acc = np.abs(traj.evaluate(t, 2)) / limits.acceleration
    jerk = np.abs(traj.evaluate(t, 3)) / limits.jerk if limits.jerk is not None else None
    names = ("velocity", "acceleration", "jerk")
    if binding is not None:
        return (SlowDown(0.0, float(t[-1]), 0.0, 1.0, float(ratio.max()), "uniform",
                         binding.index, "", ORDER_NAMES[binding.order]),)  # fmt: skip
    cruising = np.flatnonzero(ratio >= SLOW_FRACTION)
    peak = int(np.argmax(ratio))
    first = int(cruising[0]) if len(cruising) else peak + 1  # no cruise: up to the peak, start
    last = int(cruising[-1]) if len(cruising) else peak
    labels: list[tuple[str, int | None, str]] = []
    for i in range(len(t)):
        if ratio[i] >= SLOW_FRACTION:
            labels.append(("", None, ""))
            continue
        usage = [vel[i], acc[i]] + ([jerk[i]] if jerk is not None else [])
        order = int(np.argmax([u.max() for u in usage]))
        j = int(np.argmax(usage[order]))
        report = robot.singularities(q[i], tol=NEAR_SINGULAR_TOL)
        near = report.kinds[0] if report.kinds else ""
        if usage[order][j] >= AT_LIMIT:
            labels.append((names[order], j, near))
        elif s_acc < 1e5 and first <= i <= last:
            labels.append(("tcp acceleration", None, near))
        else:
            labels.append(("start" if i < first else "stop" if i > last else "transition",
                           None, near))  # fmt: skip
    out: list[SlowDown] = []
    i = 0
    while i < len(t):
        if not labels[i][0]:
            i += 1
            continue
        k = i
        while k + 1 < len(t) and labels[k + 1][:2] == labels[i][:2]:
            k += 1
        cause, joint, _ = labels[i]
        near = next((x[2] for x in labels[i : k + 1] if x[2]), "")
        if cause in ("start", "stop"):  # the joint nearest its acceleration limit in the ramp
            joint = int(np.argmax(acc[i : k + 1].max(axis=0)))
        out.append(SlowDown(float(t[i]), float(t[k]), float(s_t[i] / S), float(s_t[k] / S),
                            float(ratio[i : k + 1].min()), cause, joint, near))  # fmt: skip
        i = k + 1
    return tuple(out)
