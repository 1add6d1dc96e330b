"""Where a :class:`~dhkin.robot.Robot` is mounted and which tool it carries.

``T_world_tcp = T_world_base · T_base_flange · T_flange_tcp`` (:mod:`dhkin._frames`). A robot
holds both transforms read-only in a :class:`Mount`, with their inverses and whether each is
exactly the identity (then composing with it is skipped), and the compiled product of its TCP
(:func:`native_chain`) that goes with them.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

import numpy as np

from dhkin import _frames
from dhkin._validate import FloatArray, transform
from dhkin.dh import FLANGE_FRAME
from dhkin.errors import InvalidInputError

try:  # the compiled single-pose D-H product, built at install; a bare source tree has Pinocchio
    from dhkin import _dhnative
except ImportError:  # pragma: no cover - depends on the build
    _dhnative = None  # type: ignore[assignment]

if TYPE_CHECKING:
    from dhkin.robot import Robot


def refuse_none(T: Any, argument: str, identity: str) -> None:
    """Refuse ``None`` where a transform is set: the identity must be asked for explicitly.

    Args:
        T: the transform given.
        argument: its name, for the message.
        identity: what ``np.eye(4)`` does there, for the message.
    """
    if T is None:
        raise InvalidInputError(
            argument,
            None,
            "a finite homogeneous transform of shape (4, 4)",
            f"None is not a transform: np.eye(4) {identity}",
        )


def named_tools(tools: Mapping[str, Any] | None) -> Mapping[str, FloatArray]:
    """The robot's named tools ``T_flange_tcp``, checked, as a read-only mapping.

    Args:
        tools: names (non-empty strings) to 4×4 transforms [m], or None.
    """
    named = {}
    for k, v in (tools or {}).items():
        if not isinstance(k, str) or not k:
            raise InvalidInputError("tools", k, "tool names that are non-empty strings")
        named[k] = _frames.frame_transform(v, f"tools[{k!r}]")
    return MappingProxyType(named)


@dataclass(frozen=True)
class Mount:
    """Where a robot is mounted and which tool it carries, read-only.

    Attributes:
        T_world_base: the base in the world frame (4×4, [m]).
        T_flange_tcp: the TCP in the tip frame (4×4, [m]).
        tool_name: the tool's label, or None.
        tools: named tools ``T_flange_tcp`` (4×4, [m]).
        base_identity: ``T_world_base`` is exactly the identity.
        tool_identity: ``T_flange_tcp`` is exactly the identity.
        base_inverse: ``T_world_base⁻¹``.
        tool_inverse: ``T_flange_tcp⁻¹``.
    """

    T_world_base: FloatArray
    T_flange_tcp: FloatArray
    tool_name: str | None
    tools: Mapping[str, FloatArray]
    base_identity: bool
    tool_identity: bool
    base_inverse: FloatArray
    tool_inverse: FloatArray

    @classmethod
    def create(
        cls, base: Any, tool: Any, tool_name: str | None, tools: Mapping[str, Any] | None
    ) -> Mount:
        """The mount ``base`` and the tool ``tool`` (4×4, [m]; None: the identity) named
        ``tool_name``, with the named ``tools`` (:func:`named_tools`)."""
        identity = _frames.readonly_identity()
        return cls(identity, identity, None, named_tools(tools), True, True, identity, identity
                   ).moved(base, tool, tool_name)  # fmt: skip

    def moved(self, base: Any, tool: Any, tool_name: str | None) -> Mount:
        """This mount with the base ``base`` and the tool ``tool`` (4×4, [m]; None: keep), the
        tool named ``tool_name``.

        Raises:
            InvalidInputError: not a finite rigid transform, or a name that is not a string.
        """
        T_world_base, T_flange_tcp = self.T_world_base, self.T_flange_tcp
        if base is not None:
            T_world_base = _frames.frame_transform(base, "T_world_base")
        if tool is not None:
            T_flange_tcp = _frames.frame_transform(tool, "T_flange_tcp")
        if tool_name is not None and not isinstance(tool_name, str):
            raise InvalidInputError("name", tool_name, "a tool name (str) or None")
        return Mount(
            T_world_base,
            T_flange_tcp,
            tool_name,
            self.tools,
            _frames.is_identity(T_world_base),
            _frames.is_identity(T_flange_tcp),
            _frames.inverse(T_world_base),
            _frames.inverse(T_flange_tcp),
        )


def remounted(robot: Robot, base: Any, tool: Any, tool_name: str | None) -> Robot:
    """A copy of ``robot`` with the base ``base`` and the tool ``tool`` (None: keep) named
    ``tool_name`` (:meth:`Mount.moved`); ``robot`` is unchanged."""
    other = copy.copy(robot)
    other._mount = robot._mount.moved(base, tool, tool_name)
    other._native = native_chain(other)
    return other


def native_chain(robot: Robot) -> Any:
    """The compiled D-H product of ``robot``'s TCP (``dhkin._dhnative.Chain``: the table's
    links, the mount and the tool) for one joint vector, or None: no table, a tip other than
    the table's ``flange``, or the extension not built."""
    dh, mount = robot.dh, robot._mount
    if _dhnative is None or dh is None or robot.tip_frame != FLANGE_FRAME:
        return None
    return _dhnative.Chain(
        dh._parameters,
        dh.convention == "modified",
        None if mount.base_identity else mount.T_world_base,
        None if mount.tool_identity else mount.T_flange_tcp,
    )


def framed(robot: Robot, T: FloatArray, tcp: bool) -> FloatArray:
    """``T_base_flange`` (or ``T_base_frame``) ``T`` ``(4, 4)`` / ``(N, 4, 4)`` of ``robot`` →
    the world frame, with the tool when ``tcp``."""
    mount = robot._mount
    if tcp and not mount.tool_identity:
        T = np.matmul(T, mount.T_flange_tcp)
    if not mount.base_identity:
        T = np.matmul(mount.T_world_base, T)
    return T


def flange_target(robot: Robot, T: Any, batch: bool = False) -> Any:
    """A TCP target ``T`` (``T_world_tcp``, one or a ``batch``) of ``robot`` → the flange pose
    ``T_base_flange`` that the solvers take.

    Without base and tool the target passes unchanged (the solver checks it); otherwise it
    is checked here, then ``T_base_flange = T_world_base⁻¹ · T_world_tcp · T_flange_tcp⁻¹``.
    """
    mount = robot._mount
    if mount.base_identity and mount.tool_identity:
        return T
    T = transform(T, "T", batch=batch)
    return np.ascontiguousarray(np.matmul(np.matmul(mount.base_inverse, T), mount.tool_inverse))
