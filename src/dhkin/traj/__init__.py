"""Joint trajectories: polynomial planners, limits, time scaling, Cartesian lines, metrics."""

from dhkin.traj.limits import JointLimits, LimitCheck, Peak, check, peaks
from dhkin.traj.polynomial import (
    METHODS,
    cubic,
    cubic_through,
    hybrid_353,
    hybrid_353_system,
    quintic,
    quintic_through,
)
from dhkin.traj.timing import ScaledTrajectory, scale_to_limits, time_optimal_353
from dhkin.traj.trajectory import Sample, Trajectory

__all__ = [
    "METHODS",
    "JointLimits",
    "LimitCheck",
    "Peak",
    "Sample",
    "ScaledTrajectory",
    "Trajectory",
    "check",
    "cubic",
    "cubic_through",
    "hybrid_353",
    "hybrid_353_system",
    "peaks",
    "quintic",
    "quintic_through",
    "scale_to_limits",
    "time_optimal_353",
]
