"""Denavit–Hartenberg tables: the data model, the file format and the raw D-H product.

Two conventions are supported, named as in the literature:

``"standard"`` (distal, Denavit & Hartenberg 1955; Spong; Corke's ``DHRobot``)
    ``T_{i-1,i} = Rz(θi + offset_i) · Tz(di) · Tx(ai) · Rx(αi)``
``"modified"`` (proximal, Craig; Corke's ``DHRobot(mdh=True)``)
    ``T_{i-1,i} = Rx(α_{i-1}) · Tx(a_{i-1}) · Rz(θi + offset_i) · Tz(di)``; row i of the table holds
    ``α_{i-1}``, ``a_{i-1}``, ``d_i``, ``offset_i``.

Everything inside a :class:`DHTable` is SI: lengths in [m], angles in [rad], joint speeds in
[rad/s]. Files may state other units (``mm``, ``deg``, ``deg/s``); they are converted on reading.
See ``robots/m710ic50/dh.toml`` for the file format.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

from dhkin._validate import FloatArray, joint_vector
from dhkin.errors import DHTableError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib

__all__ = ["CONVENTIONS", "Convention", "DHJoint", "DHTable", "link_transform", "load_table"]

Convention = Literal["standard", "modified"]
CONVENTIONS: tuple[str, ...] = ("standard", "modified")
FK_CHUNK = 1 << 16  # joint vectors per block of the batched product (bounds its memory)

# Unit name -> (numerator, denominator) of the factor to SI: value_SI = value * num / den.
# Dividing last keeps decimal millimetres exact in metres (560 mm -> 0.56, not 0.5600000000000001).
UnitFactor = tuple[float, float]
LENGTH_UNITS: dict[str, UnitFactor] = {"m": (1.0, 1.0), "cm": (1.0, 100.0), "mm": (1.0, 1000.0)}
ANGLE_UNITS: dict[str, UnitFactor] = {"rad": (1.0, 1.0), "deg": (math.pi, 180.0)}
VELOCITY_UNITS: dict[str, UnitFactor] = {"rad/s": (1.0, 1.0), "deg/s": (math.pi, 180.0)}
ACCELERATION_UNITS: dict[str, UnitFactor] = {"rad/s^2": (1.0, 1.0), "deg/s^2": (math.pi, 180.0)}
JERK_UNITS: dict[str, UnitFactor] = {"rad/s^3": (1.0, 1.0), "deg/s^3": (math.pi, 180.0)}
EFFORT_UNITS: dict[str, UnitFactor] = {"N*m": (1.0, 1.0), "N.m": (1.0, 1.0), "Nm": (1.0, 1.0)}


@dataclass(frozen=True)
class DHJoint:
    """One revolute joint: a row of the D-H table plus its limits (SI units).

    Attributes:
        name: joint name, used for the URDF joint.
        alpha: link twist [rad].
        a: link length [m].
        d: link offset [m].
        theta_offset: constant added to the joint variable, θ = q + offset [rad].
        lower: lower position limit of q [rad].
        upper: upper position limit of q [rad].
        velocity: speed limit [rad/s], or ``None`` when unknown.
        effort: torque limit [N·m], or ``None`` when unknown.
        acceleration: acceleration limit [rad/s²], or ``None`` when unknown.
        jerk: jerk limit [rad/s³], or ``None`` when unknown.
    """

    name: str
    alpha: float
    a: float
    d: float
    theta_offset: float = 0.0
    lower: float = -math.pi
    upper: float = math.pi
    velocity: float | None = None
    effort: float | None = None
    acceleration: float | None = None
    jerk: float | None = None


@dataclass(frozen=True)
class DHTable:
    """A serial chain of revolute joints described by D-H parameters.

    Attributes:
        name: short identifier (``"m710ic50"``); also the URDF robot name.
        convention: ``"standard"`` or ``"modified"`` (see the module docstring).
        joints: the rows, base to tip.
        title: a human name (``"FANUC M-710iC/50"``).
        source: where the table comes from.
        velocity_source: where the velocity limits come from.
        limits_source: where the acceleration and jerk limits come from (``"assumed: …"``).
        configurations: named joint vectors [rad], e.g. ``"home"``.
        notes: free text carried from the file.
    """

    name: str
    convention: Convention
    joints: tuple[DHJoint, ...]
    title: str = ""
    source: str = ""
    velocity_source: str = ""
    limits_source: str = ""
    configurations: Mapping[str, FloatArray] = field(default_factory=dict)
    notes: str = ""

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.joints)

    def _column(self, key: str) -> FloatArray:
        return np.array([getattr(j, key) for j in self.joints], dtype=np.float64)

    @property
    def alpha(self) -> FloatArray:
        """Link twists α [rad], shape ``(n,)``."""
        return self._column("alpha")

    @property
    def a(self) -> FloatArray:
        """Link lengths a [m], shape ``(n,)``."""
        return self._column("a")

    @property
    def d(self) -> FloatArray:
        """Link offsets d [m], shape ``(n,)``."""
        return self._column("d")

    @property
    def theta_offset(self) -> FloatArray:
        """Joint offsets [rad], shape ``(n,)``."""
        return self._column("theta_offset")

    @property
    def lower(self) -> FloatArray:
        """Lower joint limits [rad], shape ``(n,)``."""
        return self._column("lower")

    @property
    def upper(self) -> FloatArray:
        """Upper joint limits [rad], shape ``(n,)``."""
        return self._column("upper")

    def _optional(self, key: str) -> FloatArray:
        values = [getattr(j, key) for j in self.joints]
        return np.array([np.nan if v is None else v for v in values], dtype=np.float64)

    @property
    def velocity(self) -> FloatArray:
        """Joint speed limits [rad/s], shape ``(n,)``; NaN where unknown."""
        return self._optional("velocity")

    @property
    def acceleration(self) -> FloatArray:
        """Joint acceleration limits [rad/s²], shape ``(n,)``; NaN where unknown."""
        return self._optional("acceleration")

    @property
    def jerk(self) -> FloatArray:
        """Joint jerk limits [rad/s³], shape ``(n,)``; NaN where unknown."""
        return self._optional("jerk")

    def link_transforms(self, q: Any) -> FloatArray:
        """The D-H link transforms ``T_{i-1,i}`` at joint angles ``q``.

        Args:
            q: joint angles [rad], shape ``(n,)`` or ``(N, n)``.

        Returns:
            shape ``(n, 4, 4)`` or ``(N, n, 4, 4)``.
        """
        q = joint_vector(q, self.n)
        theta = q + self.theta_offset
        return link_transform(self.alpha, self.a, self.d, theta, self.convention)

    def fk(self, q: Any) -> FloatArray:
        """The raw D-H product ``T_base_tip = T_01 · T_12 ⋯ T_{n-1,n}`` (no Pinocchio).

        Args:
            q: joint angles [rad], shape ``(n,)`` or ``(N, n)``.

        Returns:
            ``(4, 4)`` or ``(N, 4, 4)`` homogeneous transforms, lengths in [m].
        """
        q = joint_vector(q, self.n)
        if q.ndim == 2 and len(q) > FK_CHUNK:  # bound the (N, n, 4, 4) intermediate
            return np.concatenate(
                [self.fk(q[i : i + FK_CHUNK]) for i in range(0, len(q), FK_CHUNK)]
            )
        links = self.link_transforms(q)
        result = links[..., 0, :, :]
        for i in range(1, self.n):
            result = result @ links[..., i, :, :]
        return result


def link_transform(
    alpha: Any, a: Any, d: Any, theta: Any, convention: Convention = "standard"
) -> FloatArray:
    """One D-H link transform (vectorised; arguments broadcast).

    Args:
        alpha: twist [rad].
        a: length [m].
        d: offset [m].
        theta: joint angle including any offset [rad].
        convention: ``"standard"`` or ``"modified"``.

    Returns:
        array of shape ``broadcast_shape + (4, 4)``.
    """
    alpha, a, d, theta = np.broadcast_arrays(
        *(np.asarray(x, dtype=np.float64) for x in (alpha, a, d, theta))
    )
    ct, st = np.cos(theta), np.sin(theta)
    ca, sa = np.cos(alpha), np.sin(alpha)
    zero, one = np.zeros_like(ct), np.ones_like(ct)
    if convention == "standard":
        rows = [
            [ct, -st * ca, st * sa, a * ct],
            [st, ct * ca, -ct * sa, a * st],
            [zero, sa, ca, d],
        ]
    elif convention == "modified":
        rows = [
            [ct, -st, zero, a],
            [st * ca, ct * ca, -sa, -sa * d],
            [st * sa, ct * sa, ca, ca * d],
        ]
    else:
        raise DHTableError("<table>", "convention", convention, f"one of {CONVENTIONS}")
    rows.append([zero, zero, zero, one])
    return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)


# --------------------------------------------------------------------------------------------
# The file format
# --------------------------------------------------------------------------------------------


def _unit(
    doc: Mapping[str, Any], src: str, key: str, table: dict[str, UnitFactor], default: str
) -> UnitFactor:
    units = doc.get("units", {})
    if not isinstance(units, Mapping):
        raise DHTableError(src, "units", units, "a table such as {length = 'mm', angle = 'deg'}")
    name = units.get(key, default)
    if name not in table:
        raise DHTableError(src, f"units.{key}", name, f"one of {', '.join(table)}")
    return table[name]


def _number(raw: Mapping[str, Any], src: str, path: str, key: str, required: bool = True) -> Any:
    value = raw.get(key)
    if value is None:
        if required:
            raise DHTableError(src, f"{path}.{key}", None, "a number")
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise DHTableError(src, f"{path}.{key}", value, "a finite number")
    return float(value)


def _text(doc: Mapping[str, Any], src: str, key: str, default: str = "") -> str:
    value = doc.get(key, default)
    if not isinstance(value, str):
        raise DHTableError(src, key, value, "a string")
    return value


def table_from_dict(doc: Mapping[str, Any], source: str = "<table>") -> DHTable:
    """Build a :class:`DHTable` from the parsed contents of a D-H file (see :func:`load_table`)."""
    robot = doc.get("robot")
    if not isinstance(robot, Mapping):
        raise DHTableError(source, "robot", robot, "a [robot] table with name and convention")
    name = _text(robot, source, "name")
    if not name or not name.replace("_", "").replace("-", "").isalnum():
        raise DHTableError(source, "robot.name", name or None, "a non-empty identifier")
    convention = robot.get("convention")
    if convention not in CONVENTIONS:
        raise DHTableError(
            source, "robot.convention", convention, f"one of {', '.join(CONVENTIONS)}"
        )

    length = _unit(doc, source, "length", LENGTH_UNITS, "m")
    angle = _unit(doc, source, "angle", ANGLE_UNITS, "rad")
    speed = _unit(doc, source, "velocity", VELOCITY_UNITS, "rad/s")
    effort = _unit(doc, source, "effort", EFFORT_UNITS, "N*m")
    accel = _unit(doc, source, "acceleration", ACCELERATION_UNITS, "rad/s^2")
    jerk_unit = _unit(doc, source, "jerk", JERK_UNITS, "rad/s^3")

    def si(value: float, unit: UnitFactor) -> float:
        return value * unit[0] / unit[1]

    def si_optional(value: float | None, unit: UnitFactor) -> float | None:
        return None if value is None else si(value, unit)

    rows = doc.get("joint")
    if not isinstance(rows, list) or not rows:
        raise DHTableError(source, "joint", rows, "one or more [[joint]] tables")
    joints = []
    for i, raw in enumerate(rows):
        path = f"joint[{i}]"
        if not isinstance(raw, Mapping):
            raise DHTableError(source, path, raw, "a [[joint]] table")
        jname = raw.get("name", f"joint_{i + 1}")
        if not isinstance(jname, str) or not jname:
            raise DHTableError(source, f"{path}.name", jname, "a non-empty string")
        vel = _number(raw, source, path, "velocity", required=False)
        eff = _number(raw, source, path, "effort", required=False)
        acc = _number(raw, source, path, "acceleration", required=False)
        jrk = _number(raw, source, path, "jerk", required=False)
        offset = _number(raw, source, path, "theta_offset", required=False) or 0.0
        joint = DHJoint(
            name=jname,
            alpha=si(_number(raw, source, path, "alpha"), angle),
            a=si(_number(raw, source, path, "a"), length),
            d=si(_number(raw, source, path, "d"), length),
            theta_offset=si(offset, angle),
            lower=si(_number(raw, source, path, "lower"), angle),
            upper=si(_number(raw, source, path, "upper"), angle),
            velocity=si_optional(vel, speed),
            effort=si_optional(eff, effort),
            acceleration=si_optional(acc, accel),
            jerk=si_optional(jrk, jerk_unit),
        )
        if not joint.lower < joint.upper:
            raise DHTableError(source, f"{path}.lower", raw.get("lower"), "lower < upper")
        for key, raw_value in (("velocity", vel), ("acceleration", acc), ("jerk", jrk)):
            if raw_value is not None and raw_value <= 0:
                raise DHTableError(source, f"{path}.{key}", raw_value, f"a {key} limit > 0")
        joints.append(joint)
    names = [j.name for j in joints]
    if len(set(names)) != len(names):
        raise DHTableError(source, "joint.name", names, "distinct joint names")

    configs: dict[str, FloatArray] = {}
    raw_configs = doc.get("configurations", {})
    if not isinstance(raw_configs, Mapping):
        raise DHTableError(source, "configurations", raw_configs, "a table of joint vectors")
    for key, values in raw_configs.items():
        ok = isinstance(values, list) and len(values) == len(joints)
        ok = ok and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)
        if not ok:
            raise DHTableError(
                source, f"configurations.{key}", values, f"a list of {len(joints)} numbers"
            )
        configs[key] = np.array(values, dtype=np.float64) * angle[0] / angle[1]

    return DHTable(
        name=name,
        convention=convention,
        joints=tuple(joints),
        title=_text(robot, source, "title"),
        source=_text(robot, source, "source"),
        velocity_source=_text(robot, source, "velocity_source"),
        limits_source=_text(robot, source, "limits_source"),
        configurations=configs,
        notes=_text(robot, source, "notes"),
    )


def load_table(path: str | Path) -> DHTable:
    """Read a D-H table from a TOML file.

    The file has a ``[robot]`` table (``name``, ``convention``, ``title``, ``source``), a
    ``[units]`` table (``length``: m | cm | mm, ``angle``: rad | deg, ``velocity``: rad/s | deg/s),
    one ``[[joint]]`` table per row (``name``, ``alpha``, ``a``, ``d``, ``theta_offset``,
    ``lower``, ``upper``, optional ``velocity`` and ``effort``) and optional ``[configurations]``.

    Raises:
        DHTableError: the file is missing, not TOML, or has a missing or bad field.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise DHTableError(str(path), "file", None, f"a readable file ({exc.strerror})") from exc
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise DHTableError(str(path), "file", str(exc), "valid TOML") from exc
    return table_from_dict(doc, source=str(path))


def table_from_arrays(
    name: str,
    alpha: Sequence[float],
    a: Sequence[float],
    d: Sequence[float],
    lower: Sequence[float],
    upper: Sequence[float],
    convention: Convention = "standard",
    theta_offset: Sequence[float] | None = None,
    velocity: Sequence[float] | None = None,
) -> DHTable:
    """Build a :class:`DHTable` from columns in SI units ([m], [rad], [rad/s])."""
    n = len(alpha)
    offsets = theta_offset if theta_offset is not None else [0.0] * n
    doc = {
        "robot": {"name": name, "convention": convention},
        "joint": [
            {
                "name": f"joint_{i + 1}",
                "alpha": float(alpha[i]),
                "a": float(a[i]),
                "d": float(d[i]),
                "theta_offset": float(offsets[i]),
                "lower": float(lower[i]),
                "upper": float(upper[i]),
                **({"velocity": float(velocity[i])} if velocity is not None else {}),
            }
            for i in range(n)
        ],
    }
    for column, values in (("a", a), ("d", d), ("lower", lower), ("upper", upper)):
        if len(values) != n:
            raise DHTableError("<table>", column, list(values), f"{n} values, like alpha")
    return table_from_dict(doc)
