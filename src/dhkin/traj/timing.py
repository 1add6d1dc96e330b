"""Time scaling: the shortest trajectory that respects the joint limits.

Uniform scaling (:func:`scale_to_limits`) stretches time by one factor λ; a polynomial trajectory
stays the same path, with velocity ÷ λ, acceleration ÷ λ², jerk ÷ λ³. So the shortest λ is exact:
``λ = max over joints and orders k of (peak_k / limit_k)^(1/k)``.

:func:`time_optimal_353` chooses the three segment durations of a 3-5-3 to minimise the total
time. The problem has structure: scaling all three durations by λ is the uniform time scaling of
the same path (the 3-5-3 is fixed by positions and durations, and each condition scales
consistently), so for duration *ratios* r (r1 + r2 + r3 = 1) the shortest feasible total is
exactly ``λ*(r)`` above, computed with exact peaks by a compiled kernel. The search is then
over the 2-simplex of ratios, where ``λ*`` is a maximum of finitely many smooth functions: a grid
over the simplex, Nelder–Mead (compiled) from its three best cells, and an exact rescale at the
end. The test
suite compares the result with a brute-force grid and with differential evolution over the raw
durations.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from dhkin._validate import FloatArray
from dhkin.errors import InvalidInputError
from dhkin.traj import _kernel353 as K
from dhkin.traj.limits import JointLimits, Peak, check
from dhkin.traj.polynomial import hybrid_353, waypoints_array
from dhkin.traj.trajectory import Trajectory

__all__ = ["ScaledTrajectory", "min_duration_353", "scale_to_limits", "time_optimal_353"]


@dataclass(frozen=True)
class ScaledTrajectory:
    """A time-scaled plan.

    Attributes:
        trajectory: the scaled trajectory (its peaks are on or below the limits).
        factor: the time-scaling factor λ applied (> 1 slower, < 1 faster than the input).
        binding: the peak that sits on its limit after scaling.
    """

    trajectory: Trajectory
    factor: float
    binding: Peak


def scale_to_limits(traj: Trajectory, limits: JointLimits) -> ScaledTrajectory:
    """The uniformly time-scaled ``traj`` that just meets ``limits`` (shortest such)."""
    result = check(traj, limits)
    moving = [p for p in result.peaks if p.value > 0]
    if not moving:
        raise InvalidInputError("traj", traj, "a trajectory that moves (every peak is 0)")
    binding = max(moving, key=lambda p: p.ratio ** (1.0 / p.order))
    factor = binding.ratio ** (1.0 / binding.order)
    after = Peak(binding.joint, binding.order, binding.value / factor**binding.order,
                 binding.time * factor, binding.limit)  # fmt: skip
    return ScaledTrajectory(traj.scaled(factor), factor, after)


# ------------------------------------------------------------------ the 3-5-3 time optimum
def _limit_arrays(limits: JointLimits) -> tuple[FloatArray, FloatArray, FloatArray]:
    n = limits.n_joints
    a = limits.acceleration if limits.acceleration is not None else np.zeros(n)
    j = limits.jerk if limits.jerk is not None else np.zeros(n)
    return limits.velocity, a, j


def min_duration_353(waypoints: Any, ratios: Any, limits: JointLimits) -> FloatArray:
    """The shortest total time [s] of the 3-5-3 through ``waypoints`` at each row of duration
    ``ratios`` ``(K, 3)`` (exact peaks; compiled). The objective of :func:`time_optimal_353`."""
    w = waypoints_array(waypoints, exactly=4)
    R = np.ascontiguousarray(np.atleast_2d(np.asarray(ratios, dtype=float)))
    if R.ndim != 2 or R.shape[1] != 3 or np.any(R <= 0):
        raise InvalidInputError("ratios", ratios, "(K, 3) positive duration ratios")
    return K.shortest_totals(np.ascontiguousarray(w), R, *_limit_arrays(limits))


def time_optimal_353(
    waypoints: Any, vmax: Any, amax: Any, jmax: Any = None, tol: float = 1e-11
) -> Trajectory:
    """The 3-5-3 through 4 points with the shortest total time within the limits.

    Args:
        waypoints: ``(4, n)`` joint positions [rad].
        vmax: speed limits [rad/s] (one per joint, or one for all).
        amax: acceleration limits [rad/s²], or ``None``.
        jmax: jerk limits [rad/s³], or ``None``.
        tol: the ratio search stops when its simplex is smaller than this.

    Returns:
        the optimal trajectory (``method="time_optimal_353"``), exactly on its binding limit.
    """
    w = np.ascontiguousarray(waypoints_array(waypoints, exactly=4))
    limits = JointLimits.create(vmax, amax, jmax)
    if limits.n_joints != w.shape[1]:
        raise InvalidInputError("vmax", vmax, f"{w.shape[1]} limits, one per joint")
    if np.all(np.diff(w, axis=0) == 0):
        raise InvalidInputError("waypoints", waypoints, "points that are not all the same")
    lims = _limit_arrays(limits)
    grid = _simplex_grid(24)
    values = K.shortest_totals(w, grid, *lims)
    best_x, best_f = (0.0, 0.0), np.inf
    for k in np.argsort(values)[:3]:  # polish the three best cells
        r1, r3, f = K.nelder_mead(w, grid[k, [0, 2]], 1.0 / 24, *lims, tol, 5000)
        if f < best_f:
            best_x, best_f = (r1, r3), float(f)
    r = np.array([best_x[0], 1.0 - best_x[0] - best_x[1], best_x[1]])
    traj = hybrid_353(w, r * best_f)
    scaled = scale_to_limits(traj, limits).trajectory  # exact peaks: lands on the limit
    return Trajectory(scaled.breakpoints, scaled.coefficients, "time_optimal_353")


def _simplex_grid(m: int) -> FloatArray:
    """Ratio triples on a regular grid of the open 2-simplex (m steps per side)."""
    pts = [(i, m - i - k, k) for i in range(1, m) for k in range(1, m - i)]
    return np.array(pts, dtype=float) / m
