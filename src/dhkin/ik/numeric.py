"""Numeric inverse kinematics for any Pinocchio model: damped least squares on SE(3).

The iteration is the closed-loop IK of Pinocchio's documentation, with the error taken in the
frame's local coordinates, ``e = log6(T_current⁻¹ · T_target)``, its Jacobian through ``Jlog6``,
a Levenberg–Marquardt damping ``λ``, a bounded step, and the joint limits enforced by clipping
after every step. When it stalls it restarts from seeded random configurations in the limits.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from dhkin import _memory
from dhkin._validate import FloatArray, positive_scalar, real_number, whole_number
from dhkin.errors import InvalidInputError
from dhkin.tolerances import NUMERIC_DAMPING, NUMERIC_POSITION_TOL, NUMERIC_ROTATION_TOL

#: the keyword options of :func:`solve_dls` (what ``Robot.ik_numeric(**options)`` accepts)
OPTIONS: tuple[str, ...] = (
    "position_tol",
    "rotation_tol",
    "max_iterations",
    "damping",
    "max_step",
    "restarts",
    "stall_iterations",
    "seed",
)
_MAX_COUNT = 10**7  # iterations or restarts beyond this are a typo, not a request


def _count(value: Any, name: str, minimum: int) -> int:
    return whole_number(value, name, f"an integer from {minimum} to {_MAX_COUNT}", minimum,
                        _MAX_COUNT)  # fmt: skip


@dataclass(frozen=True)
class NumericIKResult:
    """What :func:`solve_dls` found.

    Attributes:
        q: the last iterate [rad], within the joint limits.
        success: both errors below the tolerances (always True from
            :meth:`~dhkin.robot.Robot.ik_numeric`, which raises
            :class:`~dhkin.errors.NotConvergedError` otherwise, this result on it).
        position_error: ``|p(q) − p_target|`` [m].
        rotation_error: angle of ``R(q)ᵀ·R_target`` [rad].
        iterations: steps taken, over all restarts.
        restarts: how many random restarts were used.
    """

    q: FloatArray
    success: bool
    position_error: float
    rotation_error: float
    iterations: int
    restarts: int


def _errors(oMf: pin.SE3, oMdes: pin.SE3) -> tuple[float, float]:
    """Position [m] and rotation [rad] errors; the position's norm is taken without squaring
    its entries (a target 1e155 m away is that far, not an overflow)."""
    pos = float(math.hypot(*(oMf.translation - oMdes.translation)))
    rot = float(np.linalg.norm(pin.log3(oMf.rotation.T @ oMdes.rotation)))
    return pos, rot


def solve_dls(
    model: pin.Model,
    frame_id: int,
    T_target: FloatArray,
    q_seed: Any = None,
    *,
    position_tol: float = NUMERIC_POSITION_TOL,
    rotation_tol: float = NUMERIC_ROTATION_TOL,
    max_iterations: int = 200,
    damping: float = NUMERIC_DAMPING,
    max_step: float = 0.5,
    restarts: int = 50,
    stall_iterations: int = 25,
    seed: int = 0,
) -> NumericIKResult:
    """Damped least squares from ``q_seed`` [rad] to the frame pose ``T_target`` [m].

    Args:
        model: Pinocchio model (nq == nv).
        frame_id: the frame to place.
        T_target: ``(4, 4)`` target ``T_base_frame``.
        q_seed: start [rad], ``(nq,)``.
        position_tol: [m] success threshold on the position error.
        rotation_tol: [rad] success threshold on the rotation error.
        max_iterations: per start.
        damping: λ² added to ``J·Jᵀ``, plus the squared error norm (Levenberg–Marquardt).
        max_step: [rad] largest joint step norm per iteration.
        restarts: random restarts (uniform in the limits, ``np.random.default_rng(seed)``) when a
            start does not converge.
        stall_iterations: a start whose error has not halved in this many steps is abandoned
            (stuck on a joint limit or in a local minimum) and the next restart begins.
        seed: seed of the restarts (an integer ≥ 0).

    Returns:
        the result, converged or not (``success``): this is the low-level solver;
            :meth:`~dhkin.robot.Robot.ik_numeric` raises when it did not converge.

    Raises:
        InvalidInputError: an option out of its range (named in the message), or no start.

    Thread safety: every call works on its own ``pin.Data``.
    """
    if q_seed is None:
        raise InvalidInputError("q_seed", None, "a start joint vector [rad]")
    position_tol = positive_scalar(position_tol, "position_tol", "m")
    rotation_tol = positive_scalar(rotation_tol, "rotation_tol", "rad")
    damping = real_number(damping, "damping", "a finite number >= 0", minimum=0.0)
    max_step = positive_scalar(max_step, "max_step", "rad")
    max_iterations = _count(max_iterations, "max_iterations", 1)
    restarts = _count(restarts, "restarts", 0)
    stall_iterations = _count(stall_iterations, "stall_iterations", 1)
    seed = whole_number(seed, "seed", "an integer >= 0", minimum=0)
    data = _memory.model_data(model)
    lower, upper = model.lowerPositionLimit, model.upperPositionLimit
    oMdes = pin.SE3(T_target[:3, :3].copy(), T_target[:3, 3].copy())
    rng = np.random.default_rng(seed)
    q = np.clip(np.asarray(q_seed, dtype=float), lower, upper)
    best = (np.inf, q.copy())
    total = 0
    for attempt in range(restarts + 1):
        if attempt:
            q = rng.uniform(lower, upper)
        mark, mark_it = np.inf, 0
        for it in range(max_iterations):
            pin.framesForwardKinematics(model, data, q)
            oMf = data.oMf[frame_id]
            pos, rot = _errors(oMf, oMdes)
            score = pos + rot
            if score < best[0]:
                best = (score, q.copy())
            if pos < position_tol and rot < rotation_tol:
                return NumericIKResult(q.copy(), True, pos, rot, total, attempt)
            if score < 0.5 * mark:
                mark, mark_it = score, it
            elif it - mark_it > stall_iterations:
                break
            total += 1
            iMd = oMf.actInv(oMdes)
            err = pin.log6(iMd).vector
            J = pin.computeFrameJacobian(model, data, q, frame_id, pin.ReferenceFrame.LOCAL)
            with np.errstate(over="ignore", invalid="ignore"):  # a target ~1e300 m away
                J = -pin.Jlog6(iMd.inverse()) @ J
                lam = damping + float(err @ err)
                v = -J.T @ np.linalg.solve(J @ J.T + lam * np.eye(6), err)
            if not np.isfinite(v).all():  # no step can be taken from here: next start
                break
            norm = float(np.linalg.norm(v))
            if norm > max_step:
                v *= max_step / norm
            q = np.clip(pin.integrate(model, q, v), lower, upper)
    q = best[1]
    pin.framesForwardKinematics(model, data, q)
    pos, rot = _errors(data.oMf[frame_id], oMdes)
    return NumericIKResult(q, False, pos, rot, total, restarts)
