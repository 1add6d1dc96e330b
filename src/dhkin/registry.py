"""The robots dhkin knows by name, and :func:`load`.

* ``m710ic50``: the FANUC M-710iC/50 as the manufacturer builds it (ROS-Industrial's geometry
  and ranges, base ``base_link``, flange ``tool0``; ``dhkin/robots/m710ic50`` inside the
  package; the ``robots/`` folder of a source checkout links there): the robot to load for a
  physical M-710iC/50. URDF generated from the table, ``flange`` tip frame.
* ``m710ic50_paper``: the same robot from the paper's Table 1, exactly as printed (d1 = 560 mm,
  a 3 mm lateral offset, its own zero), with the paper's configurations: for reproducing the
  paper.
* ``ur5``, ``panda``: from example-robot-data (their own URDFs and meshes, Pinocchio-loaded); the
  Panda's two finger joints are locked, leaving the 7-joint arm.

A path to a ``.toml`` D-H table or to a ``.urdf`` file loads that robot instead.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from dhkin._validate import file_path, not_regular_file, read_text_file
from dhkin.dh import FLANGE_FRAME, DHTable, load_table
from dhkin.errors import DHTableError, InvalidInputError, UnknownRobotError
from dhkin.robot import Robot

if TYPE_CHECKING:  # Pinocchio and the URDF reader are loaded by the robots that need them
    import pinocchio as pin
    from lxml import etree

    from dhkin._meshes import UrdfGeometry

__all__ = [
    "embedded_file",
    "from_table",
    "from_urdf",
]

ROBOTS_DIR = Path(__file__).resolve().parent / "robots"  # one folder per embedded robot


def embedded_file(name: str, filename: str) -> Path:
    """Path of the file ``filename`` (e.g. ``"dh.toml"``) of the embedded robot ``name``, in the
    package's ``robots`` folder (an installed wheel, or ``src/dhkin/robots`` of a checkout)."""
    path = ROBOTS_DIR / name / filename
    if not path.is_file():
        raise UnknownRobotError(name, robot_names())
    return path


def _geometry_loader(
    model: pin.Model | Callable[[], pin.Model], urdf: str, path: Path | None = None
) -> UrdfGeometry:
    # mesh filenames resolve against the URDF file and are checked (dhkin._meshes)
    from dhkin._meshes import UrdfGeometry

    return UrdfGeometry(model, urdf, path)


def _model_from_urdf(text: str, argument: str, where: str = "<text>"
                     ) -> tuple[etree._Element, pin.Model]:  # fmt: skip
    """The root element and Pinocchio's model of URDF ``text``, built only after
    :func:`~dhkin.urdf.parse_urdf` read it safely and found it of a robot's size."""
    import pinocchio as pin

    from dhkin.urdf import parse_urdf

    root = parse_urdf(text, argument, where)
    try:
        return root, pin.buildModelFromXML(text)
    except (RuntimeError, ValueError, TypeError) as exc:
        raise InvalidInputError(
            argument, where, "a URDF that Pinocchio can parse", str(exc)
        ) from None


def from_table(table: DHTable, urdf: str | None = None) -> Robot:
    """A :class:`Robot` from a D-H table; its URDF is generated unless given.

    A given URDF must describe the table's robot (joint names, limits and the ``flange`` pose
    are checked), so that the table and the model cannot give two answers.

    Raises:
        InvalidInputError: ``table`` is not a table, or ``urdf`` does not parse or disagrees
            with the table.
    """
    if not isinstance(table, DHTable):
        raise InvalidInputError("table", table, "a DHTable (see dhkin.load_table)")
    if urdf is None:
        from dhkin.urdf import table_to_urdf

        return _table_robot(table, table_to_urdf(table), lazy=True)
    return _table_robot(table, urdf, lazy=False)


def _table_robot(table: DHTable, text: str, lazy: bool) -> Robot:
    """The robot of ``table`` whose model is built from the URDF ``text``: on first use when
    ``lazy`` (a URDF written from the table, or the package's own, tested against it), at once
    otherwise (a URDF given with the table: its errors are the caller's, raised here)."""

    def build() -> pin.Model:
        return _model_from_urdf(text, "urdf")[1]

    def built() -> pin.Model:
        return robot.model

    def visual() -> Any:  # loaded on first use, as dhkin._meshes is (no mesh file to resolve)
        return _geometry_loader(built if lazy else model, text)()

    model = build if lazy else build()
    robot = Robot(
        table.name,
        model,
        FLANGE_FRAME,
        dh=table,
        urdf=text,
        configurations=table.configurations,
        velocity_limit=table.velocity,
        visual_loader=visual,
        title=table.title,
        T_world_base=table.T_world_base,
        T_flange_tcp=table.T_flange_tcp,
        tools=table.tools,
    )
    return robot


def from_urdf(path: str | os.PathLike[str], tip_frame: str | None = None) -> Robot:
    """A :class:`Robot` from the URDF file ``path``; ``tip_frame`` defaults to the chain's last.

    The file is read as UTF-8 (a BOM is allowed), at most 64 MiB, without a DOCTYPE, of at most
    :data:`~dhkin.dh.MAX_JOINTS` moving joints and :data:`~dhkin.urdf.MAX_LINKS` links, with
    sensible joint limits (see :func:`~dhkin.urdf.parse_urdf`), all checked before Pinocchio
    builds the model. A speed limit that :func:`~dhkin.urdf.table_to_urdf` wrote as a
    placeholder, and ``velocity="0"``, read as not given (NaN).

    Raises:
        InvalidInputError: the file is unreadable, not a regular file (a FIFO, a device: refused
            without waiting), too large, not UTF-8, has a DOCTYPE, too many joints, links or
            shapes, a bad joint limit (the joint and the values are named), or is not a URDF
            that Pinocchio can parse; the message names the file.
    """
    from dhkin.urdf import MAX_URDF_BYTES, unknown_velocity_joints

    path = file_path(path, "path")
    text = read_text_file(path, MAX_URDF_BYTES, "URDF file")
    root, model = _model_from_urdf(text, "path", str(path))
    tip = tip_frame or (FLANGE_FRAME if model.existFrame(FLANGE_FRAME) else model.frames[-1].name)
    placeholders = unknown_velocity_joints(root)
    velocity = np.array(model.velocityLimit, dtype=np.float64)
    for i, name in enumerate(model.names[1:]):
        if name in placeholders or not velocity[i] > 0:
            velocity[i] = np.nan
    return Robot(
        path.stem,
        model,
        tip,
        urdf=text,
        velocity_limit=velocity,
        visual_loader=_geometry_loader(model, text, path),
    )


def _load_embedded(name: str) -> Robot:
    table = load_table(embedded_file(name, "dh.toml"))
    urdf = embedded_file(name, f"{name}.urdf").read_text(encoding="utf-8")
    return _table_robot(table, urdf, lazy=True)


def _example_robot(name: str, tip: str, locked: tuple[str, ...] = ()) -> Robot:
    """A robot of example-robot-data: its URDF file, read and checked as :func:`from_urdf` reads
    one, its SRDF's reference posture as ``home``, and ``locked`` joints held there.

    Nothing else is read here: the meshes, visual and collision, are read on first use through
    the same checks as any URDF's (:class:`dhkin._meshes.UrdfGeometry`).
    """
    import pinocchio as pin
    from example_robot_data.robots_loader import ROBOTS, getModelPath  # ~0.2 s to import

    from dhkin._meshes import UrdfGeometry
    from dhkin.urdf import MAX_URDF_BYTES

    spec = ROBOTS[name]
    relative = os.path.join(spec.path, spec.urdf_subpath, spec.urdf_filename)
    models = Path(getModelPath(relative))
    path = models / relative
    text = read_text_file(path, MAX_URDF_BYTES, "URDF file")
    _, full = _model_from_urdf(text, "path", str(path))
    q0 = pin.neutral(full)
    if spec.srdf_filename and spec.ref_posture:
        srdf = models / spec.path / spec.srdf_subpath / spec.srdf_filename
        pin.loadReferenceConfigurations(full, str(srdf), False)
        q0 = np.array(full.referenceConfigurations[spec.ref_posture])
    model, hold = full, None
    if locked:
        ids = [full.getJointId(j) for j in locked]
        model = pin.buildReducedModel(full, ids, q0)
        hold = (ids, q0)
        q0 = np.array([q0[full.idx_qs[full.getJointId(j)]] for j in model.names[1:]])
    return Robot(
        name,
        model,
        tip,
        urdf=text,
        configurations={"home": q0},
        visual_loader=UrdfGeometry(full, text, path, locked=hold),
    )


_LOADERS: dict[str, Callable[[], Robot]] = {
    "m710ic50": lambda: _load_embedded("m710ic50"),
    "m710ic50_paper": lambda: _load_embedded("m710ic50_paper"),
    "ur5": lambda: _example_robot("ur5", "tool0"),
    "panda": lambda: _example_robot(
        "panda", "panda_hand_tcp", ("panda_finger_joint1", "panda_finger_joint2")
    ),
}


def robot_names() -> tuple[str, ...]:
    """The names :func:`load` accepts."""
    return tuple(_LOADERS)


def load(name_or_path: str | os.PathLike[str]) -> Robot:
    """Load a robot by name (:func:`robot_names`) or from a ``.toml`` D-H table / ``.urdf`` file.

    Args:
        name_or_path: a name, or a path as ``str`` or any ``os.PathLike``.

    Raises:
        UnknownRobotError: neither a known name nor an existing file; the message lists the names.
        DHTableError: the D-H file is malformed.
        InvalidInputError: the argument is not a string or path, the path cannot be looked at
            (e.g. a name too long for the file system) or is not a regular file (a FIFO, a
            device, a folder), or the URDF is refused (see :func:`from_urdf`).
    """
    if isinstance(name_or_path, str) and name_or_path in _LOADERS:
        return _LOADERS[name_or_path]()
    try:
        path = file_path(name_or_path, "name_or_path")
    except InvalidInputError:
        raise InvalidInputError(
            "name_or_path", name_or_path, "a robot name or a file path (str or os.PathLike)"
        ) from None
    key = str(path)
    try:
        is_file = path.is_file()
    except (OSError, ValueError) as exc:
        reason = getattr(exc, "strerror", None) or str(exc)
        raise InvalidInputError(
            "name_or_path", key, "a robot name or the path of a readable file", reason
        ) from None
    if is_file:
        suffix = path.suffix.lower()
        if suffix == ".toml":
            return from_table(load_table(path))
        if suffix == ".urdf":
            return from_urdf(path)
        raise DHTableError(key, "file", suffix or path.name, "a .toml D-H table or a .urdf file")
    kind = not_regular_file(path)
    if kind is not None:  # a FIFO, a device, a folder: never opened
        raise InvalidInputError(
            "name_or_path", key, "a robot name or the path of a regular .toml or .urdf file", kind
        )
    raise UnknownRobotError(key, robot_names())
