"""dhkin: from a Denavit–Hartenberg table to a URDF, a Pinocchio model, closed-form IK,
joint trajectories and a browser playback.

Quick start::

    import dhkin
    robot = dhkin.load("m710ic50")
    T_base_flange = robot.fk(robot.configuration("check"))   # (4, 4) [m]
    q_all = robot.ik_all(T_base_flange)                       # every in-limit solution [rad]

Where each name lives: every public name has one home, the ``__all__`` of one module, and is
imported from there (the reference pages are generated from those modules):

======================  =======================================================================
module                  its names
======================  =======================================================================
``dhkin``               ``load``, ``robot_names``, ``Robot``, ``JointLimits``, ``DhkinError``
                        (every error class is also reachable here by its name)
:mod:`dhkin.dh`         D-H tables: ``DHTable``, ``DHJoint``, ``load_table``, the conventions
:mod:`dhkin.urdf`       the generator: ``table_to_urdf``, ``write_urdf``, ``parse_urdf``
:mod:`dhkin.registry`   robots from tables, URDFs and the embedded files
:mod:`dhkin.robot`      ``Robot`` (FK, Jacobians, IK, limits, singularities) and its reports
:mod:`dhkin.ik`         the closed-form solvers (siblings on ``ClosedFormIK``) and flag names
:mod:`dhkin.traj`       joint trajectories, time scaling, the fastest plan, Cartesian moves
:mod:`dhkin.collision`  scenes, obstacles and collision reports along whole trajectories
:mod:`dhkin.viewer`     the Meshcat viewer and offline pages
:mod:`dhkin.workspace`  Monte-Carlo workspace and reachability
:mod:`dhkin.plots`      figures; :mod:`dhkin.fanuc` controller conventions (the only vendor code)
:mod:`dhkin.geometry`   lines and roll-pitch-yaw; :mod:`dhkin.errors` every exception and reason
                        enum; :mod:`dhkin.tolerances` every threshold (documented constants)
:mod:`dhkin.cli`        the ``dhkin`` command (``main``, ``EXIT_CODES``; ``dhkin demo`` runs
                        :mod:`dhkin.demo`); ``dhkin.__version__``
======================  =======================================================================

:mod:`dhkin.paper` holds the paper's printed tables, for the notebooks that reproduce it; no
default of the library comes from it. Units are SI and radians throughout; see the README for
the conventions.

Vocabulary (one name per concept, across the API):

==========================  ===================================================================
concept                     the rule
==========================  ===================================================================
seed joint vector           ``q_seed`` [rad], wherever a solver starts from or stays near a
                            joint vector. ``Robot.ik``: the solution nearest to it (required).
                            ``ik_all`` / ``ik_solutions`` / ``ik_batch``: where a joint is free
                            (θ5 = 0: q4, or q6 on a three-parallel-axes arm; wrist centre on
                            the J1 axis: q1) its value comes from here. ``ik_numeric`` /
                            ``solve_dls``: the start of the iteration.
                            ``cartesian_line``: the start configuration, whose branch is
                            followed.
"no solution"               single-answer calls raise :class:`UnreachableError` (``reason``, a
                            :class:`~dhkin.errors.UnreachableReason`: ``out_of_reach``,
                            ``outside_limits``; ``ik_numeric`` raises its subclass
                            :class:`NotConvergedError`, ``not_converged``, whose ``result``
                            holds the best iterate and its residuals); batches
                            answer with masks (``IKBatch.valid``, ``in_limits``); every-solution
                            calls return the set, empty when there is none (``ik_all``:
                            ``(0, 6)``; ``ik_solutions``: ``len() == 0``, ``n_branches`` says
                            whether any branch reached the pose outside the limits).
results unpack to all       ``q, valid, in_limits, flags = robot.ik_batch(T)``: a result that
they hold                   unpacks gives every field, in order (or use the attributes).
names say what they return  ``Trajectory.evaluate(t, order)`` (one derivative),
                            ``Trajectory.state(t) -> (q, qd, qdd)`` (one time or several),
                            ``Trajectory.sample_at_rate(rate) -> Sample``,
                            ``workspace.sample_positions(robot, n, seed) -> (n, 3)`` [m].
start before goal           ``cartesian_line(robot, q_seed, T_end, duration)``, like
                            ``cubic(q0, qf, duration)``.
joints                      every report carries ``index`` (0-based) and ``joint`` (the name):
                            ``Peak`` (of the one limit report, ``LimitCheck``, for a
                            configuration or a trajectory), ``JointRangeError``. Messages say
                            ``J2``, or ``J2 (name)`` when the name says more
                            (:func:`dhkin.limits.joint_label`).
results are read-only       limits, configurations, ``Trajectory`` breakpoints and
                            coefficients (not reassignable either: their derivatives are
                            cached), ``JointLimits`` arrays, ``IKSolutions`` and ``IKBatch``
                            arrays. Writing raises ``ValueError``; copy to edit.
tolerances                  every threshold that decides a result is a named, documented
                            constant of :mod:`dhkin.tolerances` (unit and reason); arguments
                            that take a tolerance default to it.
numbers                     a real-number argument is a Python or NumPy real (``True``,
                            complex numbers and strings are refused); a count, index or frame
                            number is an ``int`` or NumPy integer (not ``True``, not ``2.0``);
                            each is checked against its range before any work, the one
                            :class:`InvalidInputError` naming the argument, the value and the
                            range. On the command line argparse checks each ranged number.
==========================  ===================================================================
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from dhkin.errors import DhkinError

if TYPE_CHECKING:
    from dhkin.limits import JointLimits
    from dhkin.registry import load, robot_names
    from dhkin.robot import Robot

# The names below are imported on first use (PEP 562), so that `import dhkin` and the `dhkin`
# command start without loading Pinocchio and the compiled kernels until something needs them.
_LAZY = {
    "ConfigurationError": "dhkin.errors",
    "DHTableError": "dhkin.errors",
    "FileWriteError": "dhkin.errors",
    "InsufficientMemoryError": "dhkin.errors",
    "InvalidInputError": "dhkin.errors",
    "NotBuiltError": "dhkin.errors",
    "NotConvergedError": "dhkin.errors",
    "UnknownFrameError": "dhkin.errors",
    "UnknownRobotError": "dhkin.errors",
    "UnreachableError": "dhkin.errors",
    "UnsupportedRobotError": "dhkin.errors",
    "DHJoint": "dhkin.dh",
    "DHTable": "dhkin.dh",
    "load_table": "dhkin.dh",
    "IKBatch": "dhkin.ik.results",
    "IKSolutions": "dhkin.ik.results",
    "JointLimits": "dhkin.limits",
    "load": "dhkin.registry",
    "robot_names": "dhkin.registry",
    "Robot": "dhkin.robot",
    "SingularityReport": "dhkin.robot",
    "table_to_urdf": "dhkin.urdf",
    "write_urdf": "dhkin.urdf",
}
_SUBMODULES = {"cli", "collision", "demo", "dh", "errors", "ik", "paper", "plots", "registry",
               "fanuc", "robot", "tolerances", "traj", "urdf", "viewer",
               "workspace"}  # fmt: skip


def _version() -> str:
    """The version, written once, in pyproject.toml (cheap to read: ``dhkin --version`` must not
    wait for :mod:`importlib.metadata`, which costs more than the rest of the command).

    From a source tree (``PYTHONPATH=src``, an editable install) it is the checkout's
    pyproject.toml; installed, the ``Version`` of the distribution's metadata beside the package
    (``dhkin-*.dist-info/METADATA``), else what :mod:`importlib.metadata` finds.
    """
    import re
    from pathlib import Path

    here = Path(__file__).resolve().parent
    pyproject = here.parent.parent / "pyproject.toml"
    if here.parent.name == "src" and pyproject.is_file():
        text = pyproject.read_text(encoding="utf-8")
        project = re.search(r"^\[project\]\s*$(.*?)(?=^\[|\Z)", text, re.M | re.S)
        body = project.group(1) if project else ""
        name = re.search(r'^name\s*=\s*"([^"]+)"', body, re.M)
        version = re.search(r'^version\s*=\s*"([^"]+)"', body, re.M)
        if name and name.group(1) == "dhkin" and version:
            return version.group(1)
    found = sorted(here.parent.glob("dhkin-*.dist-info/METADATA"))
    if len(found) == 1:
        for line in found[0].read_text(encoding="utf-8").splitlines():
            if line.startswith("Version:"):
                return line.partition(":")[2].strip()
            if not line:  # the headers end here
                break
    from importlib import metadata

    try:
        return metadata.version("dhkin")
    except metadata.PackageNotFoundError:
        return "0+unknown"  # neither installed nor in its source tree


def __getattr__(name: str) -> Any:
    if name == "__version__":
        value: Any = _version()
    elif name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
    elif name in _SUBMODULES:
        value = importlib.import_module(f"dhkin.{name}")
    else:
        raise AttributeError(f"module 'dhkin' has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__) | _SUBMODULES)


__version__: str  # from the package metadata, on first use (see _version)


__all__ = [
    "DhkinError",
    "JointLimits",
    "Robot",
    "load",
    "robot_names",
]
