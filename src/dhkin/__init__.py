"""dhkin: from a Denavit–Hartenberg table to a URDF, a Pinocchio model, closed-form IK,
joint trajectories and a browser playback.

Quick start::

    import dhkin
    robot = dhkin.load("m710ic50")
    T_base_flange = robot.fk(robot.configuration("check"))   # (4, 4) [m]
    q_all = robot.ik_all(T_base_flange)                       # every in-limit solution [rad]

The modules: :mod:`dhkin.dh` (tables), :mod:`dhkin.urdf` (the generator), :mod:`dhkin.robot`
(FK, Jacobians, singularities), :mod:`dhkin.ik`, :mod:`dhkin.traj`, :mod:`dhkin.workspace`,
:mod:`dhkin.viewer`, :mod:`dhkin.plots`, :mod:`dhkin.paper` (the paper's printed tables).
Units are SI and radians throughout; see the README for the conventions.
"""

from dhkin.dh import DHJoint, DHTable, load_table
from dhkin.errors import (
    DhkinError,
    DHTableError,
    InvalidInputError,
    UnknownFrameError,
    UnknownRobotError,
    UnreachableError,
    UnsupportedRobotError,
)
from dhkin.ik import IKBatch, IKSolutions
from dhkin.registry import load, robot_names
from dhkin.robot import LimitReport, LimitViolation, Robot, SingularityReport
from dhkin.urdf import table_to_urdf, write_urdf

__version__ = "0.1.0"

__all__ = [
    "DHJoint",
    "DHTable",
    "DHTableError",
    "DhkinError",
    "IKBatch",
    "IKSolutions",
    "InvalidInputError",
    "LimitReport",
    "LimitViolation",
    "Robot",
    "SingularityReport",
    "UnknownFrameError",
    "UnknownRobotError",
    "UnreachableError",
    "UnsupportedRobotError",
    "__version__",
    "load",
    "load_table",
    "robot_names",
    "table_to_urdf",
    "write_urdf",
]
