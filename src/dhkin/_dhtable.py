"""The D-H table types, :class:`DHJoint` and :class:`DHTable`, and the raw D-H product.

The two conventions, ``"standard"`` and ``"modified"``, are written out in :mod:`dhkin.dh`, which
names these types for the package. Everything inside a :class:`DHTable` is SI: lengths in [m],
angles in [rad], joint speeds in [rad/s]. A :class:`DHTable` checks itself when built, however it
is built, and its configurations are read-only.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from types import MappingProxyType
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from dhkin._dhchecks import (
    RESERVED_NAMES,
    is_reserved,
    name_problem,
    number_problem,
    robot_name_problem,
    text_problem,
)
from dhkin._validate import FloatArray, joint_vector
from dhkin.errors import DHTableError, InvalidInputError

if TYPE_CHECKING:
    from dhkin._dhkernel import DHChain

Convention = Literal["standard", "modified"]
CONVENTIONS: tuple[str, ...] = ("standard", "modified")
FK_CHUNK = 1 << 16  # joint vectors per block of the batched product (= dhkin._dhkernel.BLOCK)
MAX_JOINTS = 64  # a serial chain longer than this is a mistake, not a robot
MAX_JOINT_RANGE = 20 * math.pi  # [rad] |lower| and |upper| at most 10 turns either way
MAX_LENGTH = 1e4  # [m] |a| and |d| (no overflow in any product of 64 rows)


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

    def __post_init__(self) -> None:
        bad = _joint_problem(self)
        if bad is not None:
            key, value, expected = bad
            raise DHTableError("<table>", f"joint {self.name!r}: {key}", value, expected)
        for key in ("alpha", "a", "d", "theta_offset", "lower", "upper"):
            object.__setattr__(self, key, float(getattr(self, key)))
        for key in ("velocity", "effort", "acceleration", "jerk"):
            if getattr(self, key) is not None:
                object.__setattr__(self, key, float(getattr(self, key)))


@dataclass(frozen=True)
class DHTable:
    """A serial chain of revolute joints described by D-H parameters.

    Attributes:
        name: short identifier (``"m710ic50"``); also the URDF robot name.
        convention: ``"standard"`` or ``"modified"`` (see :mod:`dhkin.dh`).
        joints: the rows, base to tip.
        title: a human name (``"FANUC M-710iC/50"``).
        source: where the table comes from.
        velocity_source: where the velocity limits come from.
        limits_source: where the acceleration and jerk limits come from (``"assumed: …"``).
        configurations: named joint vectors [rad], e.g. ``"home"``.
        notes: free text carried from the file.
        T_world_base: where the base is mounted (4×4, [m]) or ``None`` (identity), from ``[base]``.
        T_flange_tcp: the default tool (4×4, [m]) or ``None`` (identity), from ``[tool]``.
        tools: named tools ``T_flange_tcp`` (4×4, [m]), from ``[tools.<name>]``.
        controller: the robot controller's joint and frame conventions, from ``[controller]``
            (empty when not given): ``convention`` (``"fanuc"``), ``axis_sign`` and
            ``axis_zero`` [rad] ``(n,)``, ``j2_j3_interaction`` (bool), ``T_base_world`` (4×4,
            [m], the controller's world frame in the base frame) and ``source``; see
            :mod:`dhkin.fanuc`.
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
    T_world_base: FloatArray | None = None
    T_flange_tcp: FloatArray | None = None
    tools: Mapping[str, FloatArray] = field(default_factory=dict)
    controller: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        """Every table is valid by construction (the file reader says where a problem is)."""
        src = "<table>"
        problem = robot_name_problem(self.name)
        if problem:
            raise DHTableError(src, "name", self.name, problem)
        if self.convention not in CONVENTIONS:
            raise DHTableError(src, "convention", self.convention, f"one of {CONVENTIONS}")
        joints = tuple(self.joints) if isinstance(self.joints, (list, tuple)) else None
        if joints is None or not 1 <= len(joints) <= MAX_JOINTS:
            raise DHTableError(src, "joints", self.joints, f"1 to {MAX_JOINTS} DHJoint rows")
        for i, j in enumerate(joints):
            if not isinstance(j, DHJoint):
                raise DHTableError(src, f"joints[{i}]", j, "a DHJoint")
        names = [j.name for j in joints]
        if len(set(names)) != len(names):
            raise DHTableError(src, "joints.name", names, "distinct joint names")
        for key in ("title", "source", "velocity_source", "limits_source", "notes"):
            problem = text_problem(getattr(self, key))
            if problem:
                raise DHTableError(src, key, getattr(self, key), problem)
        if not isinstance(self.configurations, Mapping):
            raise DHTableError(src, "configurations", self.configurations, "a mapping")
        configs: dict[str, FloatArray] = {}
        for key, values in self.configurations.items():
            problem = name_problem(key)
            if problem:
                raise DHTableError(src, "configurations", key, problem)
            q = joint_vector(values, len(joints), f"configurations[{key!r}]", batch=False).copy()
            q.setflags(write=False)
            configs[key] = q
        object.__setattr__(self, "joints", joints)
        object.__setattr__(self, "configurations", MappingProxyType(configs))
        for key in ("T_world_base", "T_flange_tcp"):
            value = getattr(self, key)
            if value is not None:
                object.__setattr__(self, key, _rigid(value, src, key))
        if not isinstance(self.tools, Mapping):
            raise DHTableError(src, "tools", self.tools, "a mapping of names to 4×4 transforms")
        tools = {}
        for key, value in self.tools.items():
            problem = name_problem(key)
            if problem:
                raise DHTableError(src, "tools", key, problem)
            tools[key] = _rigid(value, src, f"tools.{key}")
        object.__setattr__(self, "tools", MappingProxyType(tools))
        if not isinstance(self.controller, Mapping):
            raise DHTableError(src, "controller", self.controller, "a mapping")
        object.__setattr__(self, "controller", MappingProxyType(dict(self.controller)))

    def __reduce__(self) -> tuple[Any, ...]:
        """Pickle through the constructor (a read-only mapping does not pickle by itself)."""
        values = [getattr(self, f.name) for f in fields(self)]
        return (
            type(self),
            tuple(dict(v) if isinstance(v, MappingProxyType) else v for v in values),
        )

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

    @functools.cached_property
    def _parameters(self) -> FloatArray:
        """The table's link parameters as :mod:`dhkin._dhproduct` and the compiled chain take
        them (:func:`dhkin._dhproduct.parameters`, the joint offsets in column ``OFFSET``),
        read-only, built on first use: the joint axes of a single configuration spent about a
        quarter of their time building them."""
        from dhkin import _dhproduct

        P = _dhproduct.parameters(self.alpha, self.a, self.d, self.theta_offset)
        P.flags.writeable = False
        return P

    @functools.cached_property
    def _chain(self) -> DHChain:
        """The table as the compiled D-H product sees it (built on first use)."""
        from dhkin._dhkernel import DHChain

        return DHChain(self.alpha, self.a, self.d, self.theta_offset, self.convention == "modified")

    def link_transforms(self, q: Any) -> FloatArray:
        """The D-H link transforms ``T_{i-1,i}`` at joint angles ``q``.

        Args:
            q: joint angles [rad], shape ``(n,)`` or ``(N, n)``.

        Returns:
            shape ``(n, 4, 4)`` or ``(N, n, 4, 4)``.
        """
        q = joint_vector(q, self.n)
        return self._chain.links(q + self.theta_offset)

    def fk(self, q: Any) -> FloatArray:
        """The D-H product ``T_base_tip = T_01 · T_12 ⋯ T_{n-1,n}`` (compiled, no Pinocchio).

        Args:
            q: joint angles [rad], shape ``(n,)`` or ``(N, n)``; a batch is computed in blocks
                into one ``(N, 4, 4)`` array (its only allocation of that size).

        Returns:
            ``(4, 4)`` or ``(N, 4, 4)`` homogeneous transforms, lengths in [m].

        Raises:
            InvalidInputError: ``q`` is not a finite joint vector (or batch) of this table.
            InsufficientMemoryError: the result does not fit in the available memory.
        """
        return self._chain.fk(q)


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
    if convention not in CONVENTIONS:
        raise DHTableError("<table>", "convention", convention, f"one of {CONVENTIONS}")
    from dhkin._dhkernel import link_transforms

    return link_transforms(alpha, a, d, theta, convention == "modified")


def _joint_problem(j: DHJoint) -> tuple[str, object, str] | None:
    """The first bad field of ``j`` (SI values) as ``(field, value, expected)``, or ``None``."""
    problem = name_problem(j.name)
    if problem:
        return "name", j.name, problem
    if is_reserved(j.name):
        return "name", j.name, f"a name other than {', '.join(sorted(RESERVED_NAMES))}, link_<k>"
    for key in ("alpha", "a", "d", "theta_offset", "lower", "upper"):
        problem = number_problem(getattr(j, key))
        if problem:
            return key, getattr(j, key), problem
    if not j.lower < j.upper:
        return "lower", j.lower, f"lower < upper (upper is {j.upper!r})"
    for key in ("lower", "upper"):
        if abs(getattr(j, key)) > MAX_JOINT_RANGE:
            return key, getattr(j, key), f"a limit within ±{MAX_JOINT_RANGE:.6g} rad (10 turns)"
    for key in ("a", "d"):
        if abs(getattr(j, key)) > MAX_LENGTH:
            return key, getattr(j, key), f"a length within ±{MAX_LENGTH:g} m"
    for key in ("velocity", "effort", "acceleration", "jerk"):
        value = getattr(j, key)
        if value is not None and number_problem(value, positive=True):
            return key, value, f"a {key} limit > 0 (leave it out when unknown)"
    return None


def _rigid(value: Any, source: str, key: str) -> FloatArray:
    """A read-only 4×4 rigid transform, or a :class:`DHTableError` naming ``key``."""
    from dhkin._validate import transform

    try:
        T = np.array(transform(value, key), dtype=np.float64)
    except InvalidInputError as exc:
        raise DHTableError(source, key, value, exc.expected + f" ({exc.detail})") from None
    T.setflags(write=False)
    return T
