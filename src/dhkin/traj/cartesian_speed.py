"""Cartesian moves of the tip (TCP) at a commanded speed, as a controller's ``L P[2] 500mm/sec``.

The tip follows a polyline of poses: straight lines in position, orientation slerped along each
line; with a ``blend`` radius [m] each inner corner is replaced by a tangent-continuous quintic
Hermite curve between the points ``blend`` before and after it (like a controller's ``CNT``), the
orientation blended across it. The path is parameterised by its *nominal time* ``s`` [s]: on
each piece ``ds/dt = 1`` is the commanded speed, the longer of ``length / speed`` and ``angle /
angular_speed`` (the slower of the two rules, as controllers do); arcs are parameterised by arc
length, so the speed along them is uniform too.

The path is sampled, solved by the closed-form IK on the branch of ``q_seed`` (as
:func:`~dhkin.traj.cartesian.cartesian_line`), and time-parameterised by toppra (reachability
analysis, the time-optimal path velocity ``ṡ(s)``) under the joint velocity and acceleration
limits and ``ṡ ≤ 1`` (the commanded speed), with a path coordinate of its own for the speed.
Toppra has no jerk limit: the path velocity is then smoothed in time by a moving average of width
``max_j(a_j / j_j)``, which limits how fast the path acceleration changes and brings it to zero
at rest (the time law ``s(t)`` is kept in closed form, exact at any time). The time law is sampled
at ``rate`` [Hz], each sample solved exactly by IK, and the samples of each stop-to-stop part are
joined by a C² cubic spline in time that starts and ends as the time law does: velocity zero, and
acceleration zero with a jerk limit (:func:`~dhkin.traj.cartesian_path.fit_at_rest`). The result is
checked exactly (:func:`~dhkin.traj.limits.check`); a joint that still exceeds a limit has its
limit tightened for toppra (or the smoothing widened, for jerk) and the plan is redone, a few
times; what remains is removed by a uniform slow-down, which the result reports.

The reported deviation and orientation error are measured on the returned trajectory by forward
kinematics (:func:`~dhkin.traj.cartesian_path.largest_errors`), against the commanded path and pose.
Every sample grid is sized before it is built: a path or a timed move of more than
:data:`~dhkin.traj.trajectory.MAX_SAMPLES` samples, or one that does not fit in memory, is
refused with the argument to change and what would fit.

:class:`CartesianMove` says where the tip is slower than commanded and why: a joint's velocity
limit (with the singularity it is near, if any), the acceleration or jerk needed to start, stop
or slow down for such a place.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np
from scipy.interpolate import CubicSpline

from dhkin import _memory
from dhkin._robot_axes import singular_kinds
from dhkin._validate import (
    FloatArray,
    as_float_array,
    positive_scalar,
    tolerance,
    transform,
)
from dhkin.errors import (
    InvalidInputError,
    MissingLimitError,
    SingularPathError,
    UnreachableError,
    UnreachableReason,
)
from dhkin.limits import JointLimits, joint_label
from dhkin.tolerances import SINGULARITY_TOL
from dhkin.traj._cartesian_geometry import blended_pieces, poses_at
from dhkin.traj._cartesian_report import (
    CartesianMove,
    report_move,
)
from dhkin.traj._cartesian_timing import (
    MOVE_SAMPLE_BYTES,
    TimeLaw,
    Timing,
    fit_move,
    timed_samples,
    toppra_sd,
)
from dhkin.traj._cartesian_timing import jerk_window as jerk_window_of
from dhkin.traj.cartesian_path import follow_branch, sample_intervals, start_of
from dhkin.traj.limits import check
from dhkin.traj.timing import scale_to_limits
from dhkin.traj.trajectory import Trajectory, grid_size

if TYPE_CHECKING:
    from dhkin.robot import Robot

# the result types and the constants of the modules the planner is made of, documented here

MAX_GRID_STEP = 0.01
"""[rad] the path grid is refined until no joint moves more than this between grid points."""
_MAX_PASSES = 10
VELOCITY_MARGIN = 0.98
"""The fraction of each joint's velocity limit toppra plans with (the fitted move's peaks lie
a little above toppra's grid values)."""
DEFAULT_DENSITY = 100.0
"""[Hz] The default path grid density of :func:`cartesian_move` (``samples_per_second``)."""
SLOWEST_TCP_ACCELERATION = 1e-6
"""[m/s²] The least ``tcp_acceleration`` a move takes: reaching 1 mm/s takes a quarter of an hour;
below, the ramps' times are not numbers worth computing (at 5e-324 they divide by zero)."""
DEFAULT_MOVE_RATE = 100.0
"""[Hz] The default rate of its timed IK samples (``rate``)."""
PATH_POINT_BYTES = 256 * _memory.FLOAT
"""[bytes] Peak memory per point of the path grid: its pose, the IK branches, the joint path's
spline and toppra's constraints there."""


# ------------------------------------------------------------------ joint samples on the path
def _solve(robot: Robot, poses: FloatArray, q0: FloatArray, branch: int, fractions: FloatArray,
           singular_tol: float) -> FloatArray:  # fmt: skip
    """Exact IK of each pose on ``branch``, each joint on the 2π variant nearest the previous
    sample; raises where the path leaves the workspace or the limits or meets a singularity."""

    def where(i: int) -> str:
        return f"at {100 * fractions[i]:.1f} % of the path"

    return follow_branch(robot, poses, q0, branch, fractions, where, "path")


def _singular_check(robot: Robot, q: FloatArray, fractions: FloatArray, tol: float) -> None:
    for i in range(0, len(q)):
        if singular_kinds(robot, q[i], tol):  # the whole report only where it is needed
            report = robot.singularities(q[i], tol=tol)
            kind = report.kinds[0]
            raise SingularPathError(
                kind, float(fractions[i]),
                f"the path passes within {tol:g} of a {kind} singularity at "
                f"{100 * fractions[i]:.1f} % of the path ({kind} measure "
                f"{report.measures.get(kind, float('nan')):.3g})",
            )  # fmt: skip


def _tip_speed_bounds(robot: Robot, vmax: FloatArray) -> tuple[float, float]:
    """Upper bounds of the tip's linear [m/s] and angular [rad/s] speed in every configuration,
    at the joint speed limits ``vmax`` [rad/s]: a revolute joint moves the tip at most at its
    speed times the tip's distance from the joint's origin, which is at most the sum of the
    link lengths after it and the tool's; ``inf`` for a chain that is not serial and revolute."""
    model = robot.model
    n = model.njoints - 1
    tip = model.frames[model.getFrameId(robot.tip_frame)]
    serial = n == len(vmax) and tip.parentJoint == n and all(
        model.parents[i] == i - 1 and model.joints[i].shortname().startswith("JointModelR")
        for i in range(1, n + 1)
    )  # fmt: skip
    if not serial:
        return np.inf, np.inf
    links = [float(np.linalg.norm(model.jointPlacements[i].translation)) for i in range(1, n + 1)]
    tail = float(np.linalg.norm(tip.placement.translation))
    tail += float(np.linalg.norm(robot.T_flange_tcp[:3, 3]))
    reach = [sum(links[j + 1 :]) + tail for j in range(n)]
    return float(np.dot(vmax, reach)), float(np.sum(vmax))


def _reachable(robot: Robot, targets: FloatArray, q0: FloatArray) -> None:
    """Raise :class:`UnreachableError` for the first target ``(m, 4, 4)`` no IK branch reaches
    (before sizing a path that could be astronomically long)."""
    batch = robot.ik_batch(targets, q_seed=q0)
    solved = batch.valid & np.all(np.isfinite(batch.q), axis=-1)
    for i in np.flatnonzero(~solved.any(axis=1)):
        x, y, z = targets[i, :3, 3]
        raise UnreachableError(
            UnreachableReason.OUT_OF_REACH, f"the path leaves the workspace: its corner {i + 1} of "
            f"{len(targets)} (x, y, z = {x:.6g}, {y:.6g}, {z:.6g} m) has no IK solution",
        )  # fmt: skip


def _tcp_acceleration(value: Any) -> float:
    """``value`` as a finite float ≥ :data:`SLOWEST_TCP_ACCELERATION` [m/s²]."""
    x = positive_scalar(value, "tcp_acceleration", "m/s^2")
    if x < SLOWEST_TCP_ACCELERATION:
        raise InvalidInputError(
            "tcp_acceleration", value, f"a finite number ≥ {SLOWEST_TCP_ACCELERATION:g} [m/s^2]"
        )
    return x


def cartesian_move(
    robot: Robot,
    q_seed: Any,
    poses: Any,
    speed: float,
    angular_speed: float = np.pi,
    blend: float = 0.0,
    *,
    limits: JointLimits | None = None,
    tcp_acceleration: float | None = None,
    rate: float = 100.0,
    samples_per_second: float = 100.0,
    singular_tol: float = SINGULARITY_TOL,
) -> CartesianMove:
    """The tip from its pose at ``q_seed`` through ``poses`` at ``speed`` [m/s].

    The move starts and ends at rest: velocity and acceleration zero (with a jerk limit; without
    one, the acceleration steps at the ends as the limits allow), and so does it at each sharp
    corner, where the tip stops.

    Args:
        robot: a robot with closed-form IK.
        q_seed: start configuration [rad] within the limits; the move follows its IK branch.
        poses: one target ``T_base_tip`` (4×4) or several ``(m, 4, 4)`` [m]: the polyline's
            corners after the start.
        speed: commanded linear speed of the tip [m/s] (FANUC ``500mm/sec`` is 0.5). Above
            what the joints can give the tip in any configuration (the sum over the joints of
            speed limit × distance to the tip, an upper bound) it acts as that bound, which the
            joints' limits keep the tip below anyway; :attr:`CartesianMove.commanded_speed` and
            ``speed_ratio`` then refer to the bound.
        angular_speed: commanded angular speed [rad/s]: a piece that turns more than it moves
            takes ``angle / angular_speed`` (above the sum of the joint speed limits it acts as
            that sum).
        blend: corner blend radius [m] (0: stop-free sharp corners are impossible for a real
            arm, so the tip slows down into each corner as its joints require).
        limits: the joint limits (default ``robot.limits()``): velocity and acceleration needed,
            jerk used if given.
        tcp_acceleration: [m/s²] a limit of the tip's path acceleration (at least
            :data:`SLOWEST_TCP_ACCELERATION`), or ``None``.
        rate: [Hz] the rate of the exact IK samples of the timed move (the spline's knots; at
            least 20 per stop-to-stop part).
        samples_per_second: IK samples of the path per second of nominal time, for toppra (at
            least 20 per stop-to-stop part).
        singular_tol: the path may not come closer than this to a singularity.

    Raises:
        UnreachableError: the path leaves the workspace or the joint limits.
        SingularPathError: it passes within ``singular_tol`` of a singularity.
        PlanningError: toppra finds no time parameterisation (not expected within the limits).
        InvalidInputError: bad arguments (named in the message), or a path or timed move with
            more than :data:`~dhkin.traj.trajectory.MAX_SAMPLES` samples (the message says which
            argument and what would fit); :class:`~dhkin.errors.InsufficientMemoryError` when
            its samples would not fit in memory. Both are refused before anything is allocated.
    """
    speed_given, angular_given = speed, angular_speed
    asked = positive_scalar(speed, "speed", "m/s")
    asked_angular = positive_scalar(angular_speed, "angular_speed", "rad/s")
    blend = tolerance(blend, "blend", "m")
    rate_given = rate
    rate = positive_scalar(rate, "rate", "Hz")
    density = positive_scalar(samples_per_second, "samples_per_second", "Hz")
    singular_tol = tolerance(singular_tol, "singular_tol", "unitless or m")
    limits = robot.limits() if limits is None else limits
    if not isinstance(limits, JointLimits) or limits.n_joints != robot.n:
        raise InvalidInputError("limits", limits, f"a JointLimits for {robot.n} joints")
    if limits.velocity is None or limits.acceleration is None:  # a URDF gives no acceleration
        lacking = [name for name in ("velocity", "acceleration") if getattr(limits, name) is None]
        every = tuple(joint_label(j, robot.joint_names[j]) for j in range(robot.n))
        raise MissingLimitError(robot.name, dict.fromkeys(lacking, every), "a timed Cartesian "
                                "move", "pass limits=dhkin.limits.JointLimits(...) that has them",
                                "limits", ("velocity", "acceleration"))  # fmt: skip
    fastest, fastest_angular = _tip_speed_bounds(robot, limits.velocity)
    speed, angular_speed = min(asked, fastest), min(asked_angular, fastest_angular)
    s_acc = 1e6 if tcp_acceleration is None else _tcp_acceleration(tcp_acceleration) / speed
    expected = "one 4×4 pose T_base_tip or an (m, 4, 4) array of them [m]"
    targets = as_float_array(poses, "poses", expected)
    if targets.ndim not in (2, 3):
        raise InvalidInputError("poses", poses, expected, f"shape is {targets.shape}")
    targets = transform(targets, "poses", batch=targets.ndim == 3)
    targets = targets.reshape(-1, 4, 4)
    q0, T_start, branch = start_of(robot, q_seed)
    _reachable(robot, targets, q0)
    all_T = np.concatenate([T_start[None], targets])
    pieces, corner = blended_pieces(all_T[:, :3, 3], all_T[:, :3, :3], blend, speed, angular_speed)
    if not pieces:
        raise InvalidInputError("poses", "the start pose", "poses that move the tip")
    starts = np.concatenate([[0.0], np.cumsum([p.nominal for p in pieces])])
    S = float(starts[-1])

    # the path in joint space, on a grid of nominal time; one grid per stop-to-stop group
    by_group = [[i for i, p in enumerate(pieces) if p.group == g]
                for g in sorted({p.group for p in pieces})]  # fmt: skip
    spans_s = [(float(starts[m[0]]), float(starts[m[-1] + 1])) for m in by_group]
    nominal = np.array([b - a for a, b in spans_s])
    with np.errstate(over="ignore"):
        linear = sum(p.length for p in pieces) / speed >= 0.5 * S  # which rule sets the time
    culprit, value, unit, commanded = (
        ("speed", speed_given, "m/s", speed) if linear
        else ("angular_speed", angular_given, "rad/s", angular_speed)
    )  # fmt: skip
    if not math.isfinite(S):
        raise InvalidInputError(culprit, value, f"a {culprit} at which the path takes a finite "
                                f"time [{unit}]", "its time overflows")  # fmt: skip

    def faster(at: str) -> Callable[[float], str]:
        return lambda most: (f"a {culprit} ≥ {commanded * S / most:.3g} {unit} at {at} (the "
                             f"path takes {S:.6g} s at {commanded:.6g} {unit})")  # fmt: skip

    counts = sample_intervals(
        nominal, density, "IK samples of the path", PATH_POINT_BYTES,
        rate_argument="samples_per_second", rate_value=samples_per_second,
        default_rate=DEFAULT_DENSITY, time_argument=culprit, time_value=value,
        time_fits=faster(f"{density:.6g} samples per second"),
    )  # fmt: skip
    # the timed move lasts at least its nominal time (ṡ ≤ 1): refuse a rate that cannot fit
    sample_intervals(
        nominal, rate, "IK samples of the timed move", MOVE_SAMPLE_BYTES,
        rate_argument="rate", rate_value=rate_given, default_rate=DEFAULT_MOVE_RATE,
        time_argument=culprit, time_value=value, time_fits=faster(f"{rate:.6g} Hz"),
    )  # fmt: skip
    groups = [np.linspace(a, b, n + 1) for (a, b), n in zip(spans_s, counts)]
    for rounds in range(4):  # refine where the joints move fast along the path (singularities)
        ss = np.concatenate([groups[0]] + [g[1:] for g in groups[1:]])
        grid_poses, _ = poses_at(pieces, starts, ss)
        grid_poses[0] = T_start
        q_grid = _solve(robot, grid_poses, q0, branch, ss / S, singular_tol)
        q_grid[0] = q0
        steps = np.abs(np.diff(q_grid, axis=0)).max(axis=1)  # per grid interval [rad]
        if steps.max() <= MAX_GRID_STEP or rounds == 3:
            break
        parts = np.maximum(np.ceil(steps / MAX_GRID_STEP), 1)
        grid_size(float(parts.sum()) + 1, "points of the path grid refined where the joints "
                  "move fast", "samples_per_second", samples_per_second,
                  "a path whose refined grid fits", PATH_POINT_BYTES)  # fmt: skip
        refined, at = [], 0
        for grid in groups:
            split = parts[at : at + len(grid) - 1].astype(int)
            pieces_s = [np.linspace(a, b, p + 1)[:-1] for a, b, p in
                        zip(grid[:-1], grid[1:], split)]  # fmt: skip
            refined.append(np.append(np.concatenate(pieces_s), grid[-1]))
            at += len(grid) - 1
        groups = refined
    offsets = np.cumsum([0] + [len(g) - 1 for g in groups])
    _singular_check(robot, q_grid, ss / S, singular_tol)
    ends = [(pieces[m[0]], pieces[m[-1]]) for m in by_group]

    vlim = limits.velocity.copy()
    alim = limits.acceleration.copy()
    path_q = CubicSpline(ss, q_grid)  # q(s), for the terms of the joint jerk
    dq_ds = path_q.derivative(1)(ss)

    def timed(alim_toppra: FloatArray, jerk_window: float,
              sd_first: FloatArray | None) -> tuple[Any, ...]:  # fmt: skip
        """The move timed with these acceleration limits and jerk window (``sd_first``: toppra's
        path speeds of the first pass, if known): passes that lower the limits where the exact
        check finds a peak, then a uniform slow-down."""
        vlim_toppra = VELOCITY_MARGIN * vlim
        alim_toppra = alim_toppra.copy()  # lowered below: the caller's stays as given
        cap = np.ones(len(ss))  # the path speed allowed, a fraction of the commanded one
        window = jerk_window
        for n_pass in range(_MAX_PASSES):
            laws = []
            sd_all = np.zeros(len(ss))
            for g, grid in enumerate(groups):
                part = slice(int(offsets[g]), int(offsets[g + 1]) + 1)
                if n_pass == 0 and sd_first is not None:  # toppra's, for these very limits
                    sd = sd_first[part].copy()
                else:
                    sd = toppra_sd(grid, q_grid[part], vlim_toppra, alim_toppra, s_acc, cap[part])
                sd_all[part] = sd
                laws.append(TimeLaw(grid, sd, window))
            timing = Timing(laws)
            t, s_t, spans = timed_samples(laws, rate, rate_given)
            timed_poses, _ = poses_at(pieces, starts, s_t)
            timed_poses[0] = T_start
            q = _solve(robot, timed_poses, q0, branch, s_t / S, singular_tol)
            q[0] = q0
            traj = fit_move(robot, laws, t, q, spans, ends)
            result = check(traj, limits)
            if result.ok:
                break
            for peak in result.violations:
                if peak.order == 1:
                    vlim_toppra[peak.index] /= peak.ratio * 1.02
                elif peak.order == 2:
                    alim_toppra[peak.index] /= peak.ratio * 1.02
                elif peak.order == 3:
                    # the joint jerk is q_sss ṡ³ + 3 q_ss ṡ s̈ + q_s s⃛: where the path's own terms
                    # dominate, cap the path speed around there (they grow as ṡ³); where the time
                    # law's s⃛ does (a start or stop ramp), smooth the time law more
                    t_peak = peak.time
                    assert t_peak is not None  # a trajectory's peak has its time
                    s0, sd1, sd2, sd3 = (float(timing(t_peak, k)[0]) for k in range(4))
                    j = peak.index
                    d1, d2, d3 = (float(path_q.derivative(k)(s0)[j]) for k in (1, 2, 3))
                    geometric = abs(d3 * sd1**3 + 3 * d2 * sd1 * sd2)
                    if geometric >= abs(d1 * sd3):  # slow the profile down within ±window/2
                        total = float(timing.offsets[-1])
                        around = t_peak + np.array([-0.5, 0.5]) * jerk_window
                        lo, hi = timing(np.clip(around, 0.0, total))
                        near = (ss >= lo) & (ss <= hi)
                        slower = sd_all[near] * 0.97 / peak.ratio ** (1 / 3)
                        cap[near] = np.minimum(cap[near], slower)
                    else:
                        window = max(window, jerk_window) * min(peak.ratio, 2.0) * 1.05
        factor, binding = 1.0, None
        if not result.ok:
            if result.range_violations:  # pragma: no cover - the IK samples are within the range
                raise UnreachableError(
                    UnreachableReason.OUTSIDE_LIMITS, f"the timed move leaves the range: {result}"
                )
            scaled = scale_to_limits(traj, limits)
            factor, binding = scaled.factor, scaled.binding
            traj = Trajectory.trusted(scaled.trajectory.breakpoints, scaled.trajectory.coefficients,
                                      "cartesian_move", robot.joint_names)  # fmt: skip
            t = t * factor
            timing = Timing(laws, factor)
        return traj, t, q, timed_poses, s_t, factor, timing, binding

    candidates = jerk_window_of(groups, offsets, q_grid, dq_ds, VELOCITY_MARGIN * vlim, alim,
                                limits.jerk, s_acc)  # fmt: skip
    best = timed(*candidates[0])
    for other in candidates[1:]:  # kept only if the whole timed move is shorter
        tried = timed(*other)
        if tried[0].duration < best[0].duration:
            best = tried
    traj, t, q, timed_poses, s_t, factor, timing, binding = best
    name = robot.ik_solver.branch_name(q[0], branch)
    return report_move(robot, traj, t, q, timed_poses, s_t, S, pieces, starts, limits, name,
                       asked, asked_angular, blend, corner, factor, s_acc, timing,
                       binding)  # fmt: skip
