"""A robot's joint axes and what is read off them: its arm structure, the wrist centre, and the
singularities at a configuration (:meth:`~dhkin.robot.Robot.singularities`).

The tip of a robot with a D-H table (its ``flange``) turns about the table's axes
(:meth:`dhkin._dhkernel.DHChain.axes`; the model was checked against the table, so they are
Pinocchio's to rounding), and its Jacobian is the table's; other robots and frames ask Pinocchio.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from dhkin._axes import axes_world, wrist_centre
from dhkin._robot_kinematics import frame_jacobian
from dhkin._robot_reports import SINGULARITY_KINDS, ArmStructure, SingularityReport
from dhkin._structure import parallel_failure, wrist_failures
from dhkin._validate import FloatArray, joint_vector, tolerance
from dhkin.dh import FLANGE_FRAME
from dhkin.errors import InvalidInputError
from dhkin.geometry import closest_points
from dhkin.tolerances import COLLINEAR_TOL, RANK_RTOL

if TYPE_CHECKING:
    from dhkin.robot import Robot


def joint_axes(robot: Robot, q: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Unit directions ``(n, 3)`` and points ``(n, 3)`` [m] of the joint axes at ``q`` [rad], in
    the base frame; each point is the axis' point nearest to the base origin (as
    :func:`dhkin._axes.axes_world` gives them).

    Args:
        robot: the robot.
        q: a checked joint vector [rad], ``(n,)``.
    """
    dh = robot.dh
    if dh is not None and robot.tip_frame == FLANGE_FRAME:
        u, o = dh._chain.axes(q)
        return u, o - np.sum(o * u, axis=1, keepdims=True) * u
    return axes_world(robot.model, robot.data, q)


def arm_structure(robot: Robot) -> ArmStructure | None:
    """The :class:`ArmStructure` of a 6R chain, None for other chains.

    Args:
        robot: the robot (its limits are set: the axes are read in the middle of them).
    """
    if robot.n != 6:
        return None
    q = 0.5 * (np.clip(robot.lower, -3, 3) + np.clip(robot.upper, -3, 3)) + 0.1234
    with np.errstate(invalid="ignore", divide="ignore"):
        u, p = joint_axes(robot, q)
    if not (np.isfinite(u).all() and np.isfinite(p).all()):
        return None  # a joint without a rotation axis (prismatic): not a 6R arm
    spherical = not wrist_failures(u, p)
    parallel = parallel_failure(u, 1, 2) is None
    c45, _ = closest_points(p[3], u[3], p[4], u[4])
    # the wrist centre's offset along the J2 axis, measured from the J1 axis
    offset = float(u[1] @ (c45 - p[0])) if parallel else 0.0
    return ArmStructure(spherical, parallel, offset)


def wrist_center(robot: Robot, q: Any) -> FloatArray:
    """:meth:`~dhkin.robot.Robot.wrist_center` of ``robot`` at ``q`` [rad]."""
    q = joint_vector(q, robot.n, batch=False)
    s = robot.structure
    if s is None or not s.spherical_wrist:
        raise InvalidInputError("robot", robot.name, "a 6R arm with a spherical wrist")
    return wrist_centre(*joint_axes(robot, q))


def _jacobian(robot: Robot, q: FloatArray, frame: str | None) -> FloatArray:
    """The Jacobian of ``frame`` (default the tip, without the tool) in base axes."""
    dh = robot.dh
    if frame is None and dh is not None and robot.tip_frame == FLANGE_FRAME:
        return dh._chain.jacobian(q)
    return frame_jacobian(robot.model, robot.data, q, robot._frame_id(frame))


_NEXT = [1, 2, 0]  # (a × b)_i = a_{i+1} b_{i+2} - a_{i+2} b_{i+1}
_PREV = [2, 0, 1]


def _measures(robot: Robot, q: FloatArray) -> dict[str, float] | None:
    """The wrist, elbow and shoulder measures of a spherical-wrist arm with J2 ∥ J3 at the
    checked ``q`` [rad] (:class:`SingularityReport`), or ``None`` for other robots."""
    s = robot.structure
    if s is None or not (s.spherical_wrist and s.parallel_23):
        return None
    u, p = joint_axes(robot, q)
    wc = wrist_centre(u, p)
    # u4 × u6, the normal of the plane of the J2 and J3 axes, u1 × u2, as rows at once (the
    # cross product by its index cycles: a few µs where np.cross of lists takes a hundred)
    A = u[[3, 1, 0]]
    B = np.stack((u[5], p[2] - p[1], u[1]))
    wrist, n_arm, n_sh = A[:, _NEXT] * B[:, _PREV] - A[:, _PREV] * B[:, _NEXT]
    measures = {"wrist": float(np.linalg.norm(wrist))}
    n_arm /= np.linalg.norm(n_arm)
    measures["elbow"] = float(abs(n_arm @ (wc - p[1])))
    if np.linalg.norm(n_sh) > COLLINEAR_TOL:
        n_sh /= np.linalg.norm(n_sh)
        measures["shoulder"] = float(abs(n_sh @ (wc - p[0])))
    return measures


def _kinds(measures: dict[str, float], tol: float) -> tuple[str, ...]:
    return tuple(k for k in SINGULARITY_KINDS if measures.get(k, np.inf) < tol)


def singularities(robot: Robot, q: Any, tol: Any, frame: str | None) -> SingularityReport:
    """:meth:`~dhkin.robot.Robot.singularities` of ``robot`` at ``q`` [rad] with ``tol`` for the
    Jacobian of ``frame``."""
    q = joint_vector(q, robot.n, batch=False)
    tol = tolerance(tol, "tol", "unitless or m")
    J = _jacobian(robot, q, frame)
    sv = np.asarray(np.linalg.svd(J, compute_uv=False), dtype=np.float64)
    rank_n = min(J.shape)
    manip = float(np.prod(sv[:rank_n]))
    cond = float(sv[0] / sv[rank_n - 1]) if sv[rank_n - 1] > RANK_RTOL * sv[0] else float("inf")
    measures = _measures(robot, q)
    if measures is not None:
        kinds = _kinds(measures, tol)
    else:
        measures = {}
        kinds = ("unclassified",) if sv[rank_n - 1] < tol else ()
    return SingularityReport(sv, manip, cond, kinds, measures, tol)


def singular_kinds(robot: Robot, q: Any, tol: Any) -> tuple[str, ...]:
    """The kinds :func:`singularities` reports at ``q`` [rad] with ``tol`` for the tip,
    without its Jacobian and singular values where the arm's structure decides (a path checks
    every sample)."""
    q = joint_vector(q, robot.n, batch=False)
    measures = _measures(robot, q)
    if measures is None:
        return singularities(robot, q, tol, None).kinds
    return _kinds(measures, tolerance(tol, "tol", "unitless or m"))
