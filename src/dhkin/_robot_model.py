"""Pinocchio's model of a :class:`~dhkin.robot.Robot`: given built, or built on first use.

A robot with a D-H table and its tip at the table's ``flange`` answers its tip's kinematics
(FK, Jacobians, joint axes, singularities) from the table, so it needs Pinocchio's model only for
other frames, visuals and collisions: its loader may hand over a function that builds the model,
called on first use (Pinocchio is imported then). Built either way, the model passes the same
checks: its size before any ``Data`` is made, a ``Data`` that fits in memory, the tip frame, and,
with a table, agreement with the table (:func:`check_model_against_table`).
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from dhkin import _dhproduct, _memory
from dhkin.dh import FLANGE_FRAME, MAX_JOINTS, DHTable
from dhkin.errors import InvalidInputError, UnknownFrameError
from dhkin.tolerances import MODEL_LIMIT_RTOL, MODEL_POSE_ATOL

if TYPE_CHECKING:
    import pinocchio as pin

# tolerances of the model-against-table check
_LIMIT_RTOL = MODEL_LIMIT_RTOL  # [rad] or relative: URDF numbers are written to round trip
_POSE_ATOL = MODEL_POSE_ATOL  # [m] and rotation entries, over the check configurations


def check_model_against_table(model: pin.Model, data: pin.Data, table: DHTable) -> None:
    """Refuse a model that would answer differently from the table it is said to come from.

    The table is the source of the limits and of batched FK; Pinocchio computes single FK,
    Jacobians and frames. They must be the same robot: same joint names, same position and speed
    limits, and the same ``flange`` pose (Pinocchio's frame against the raw D-H product) at the
    zero configuration and at 16 seeded configurations spread over the limits.
    """
    if model.nq != table.n:
        raise InvalidInputError(
            "model", f"{model.nq} joints", f"the {table.n} joints of the D-H table {table.name!r}"
        )
    names = tuple(model.names[1:])
    table_names = tuple(j.name for j in table.joints)
    if names != table_names:
        raise InvalidInputError("model", names, f"the joint names of the D-H table {table_names}")
    for what, model_values, table_values in (
        ("lower limits [rad]", model.lowerPositionLimit, table.lower),
        ("upper limits [rad]", model.upperPositionLimit, table.upper),
        ("velocity limits [rad/s]", model.velocityLimit, table.velocity),
    ):
        m, t = np.asarray(model_values, dtype=np.float64), table_values
        given = np.isfinite(t)  # a speed the table does not give may be a URDF placeholder
        bad = given & ~np.isclose(m, t, rtol=_LIMIT_RTOL, atol=_LIMIT_RTOL)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise InvalidInputError(
                "model",
                f"{table_names[i]} {what} {float(m[i])!r}",
                f"the D-H table's {float(t[i])!r}: the URDF and the table disagree",
            )
    if not model.existFrame(FLANGE_FRAME):
        raise InvalidInputError(
            "model", "no 'flange' frame", "a model with the D-H table's tip frame 'flange'"
        )
    # 16 configurations spread over the limits (an additive recurrence with irrational steps:
    # deterministic, and no random-number generator to import), and q = 0
    lo, hi = np.clip(table.lower, -np.pi, np.pi), np.clip(table.upper, -np.pi, np.pi)
    u = (np.arange(1, 17)[:, None] * np.sqrt(np.arange(table.n) + 2.0)) % 1.0
    qs = np.vstack([np.zeros(table.n), lo + u * (hi - lo)])
    import pinocchio as pin

    fid = model.getFrameId(FLANGE_FRAME)
    P = table._parameters
    modified = table.convention == "modified"
    for q in qs:
        T = _dhproduct.chain_pose(P, modified, q + P[:, _dhproduct.OFFSET])
        pin.framesForwardKinematics(model, data, q)
        err = float(np.abs(data.oMf[fid].homogeneous - T).max())
        if not err <= _POSE_ATOL:
            raise InvalidInputError(
                "model",
                f"flange pose at q = {np.round(q, 4).tolist()} rad",
                f"the D-H product of table {table.name!r} within {_POSE_ATOL:g}",
                f"they differ by {err:.3g}: the URDF is not this table's robot",
            )


def check_model_size(model: pin.Model) -> None:
    """Refuse a model too large to be a robot before anything is computed with it: Pinocchio's
    ``Data`` grows with the cube of the degrees of freedom (about 20 MiB at 64, 7 GiB at 500)."""
    from dhkin.urdf import MAX_FRAMES

    joints, dof, frames = int(model.njoints) - 1, int(model.nv), int(model.nframes)
    if max(joints, dof) > MAX_JOINTS:
        raise InvalidInputError(
            "model",
            f"{joints} joints ({dof} degrees of freedom)",
            f"a model of at most {MAX_JOINTS} joints and degrees of freedom (dhkin.dh.MAX_JOINTS)",
        )
    if frames > MAX_FRAMES:
        raise InvalidInputError(
            "model", f"{frames} frames", f"a model of at most {MAX_FRAMES} frames"
        )


class ModelSource:
    """A robot's Pinocchio model, built at most once, and a ``Data`` of it per thread.

    Shared by a robot and the robots made from it (:meth:`~dhkin.robot.Robot.with_tool`,
    :meth:`~dhkin.robot.Robot.with_base`): one model, one ``Data`` per thread, for all of them.

    Args:
        model: a ``pinocchio.Model``, or a function of no argument that builds one.
        tip_frame: the robot's tip frame, a frame of the model.
        table: the D-H table the model must agree with, or None.

    A function is called on first use when there is a table and ``tip_frame`` is its
    ``flange`` (the robot computes its tip from the table until then; the memory its ``Data``
    will take is checked at once, from the table's size), at once otherwise.

    Raises:
        InvalidInputError: not a Pinocchio model; too many joints or frames; ``nq != nv``; a model
            that disagrees with the table (when the model is built: at once, or on first use).
        UnknownFrameError: ``tip_frame`` is not a frame of the model.
        InsufficientMemoryError: its ``Data`` does not fit in the available memory.
    """

    def __init__(self, model: Any, tip_frame: str, table: DHTable | None) -> None:
        self._tip_frame = tip_frame
        self._table = table
        self._lock = threading.Lock()
        self._local = threading.local()
        self._model: pin.Model | None = None
        self._tip_id = -1
        self._build: Callable[[], pin.Model] | None = None
        if callable(model) and table is not None and tip_frame == FLANGE_FRAME:
            self._build = model
            # the Data it will need must fit now, as a built model's must: the table's joints,
            # and a frame for each link and joint of a URDF written from a table
            _memory.require_model_data(table.n, table.n + 1, 2 * table.n + 4)
        else:
            self._adopt(model() if callable(model) else model)

    @property
    def built(self) -> bool:
        """Whether the model exists yet."""
        return self._model is not None

    def model(self) -> pin.Model:
        """The model, built and checked on the first call."""
        model = self._model
        if model is None:
            with self._lock:
                if self._model is None and self._build is not None:
                    self._adopt(self._build())
                    self._build = None
                model = self._model
            assert model is not None  # _adopt raised otherwise
        return model

    def data(self) -> pin.Data:
        """A ``Data`` of the model for the calling thread (each thread has its own)."""
        try:
            return self._local.data
        except AttributeError:
            model = self.model()  # the building thread's Data is made by the build
            try:
                return self._local.data
            except AttributeError:
                self._local.data = data = _memory.model_data(model)
                return data

    def joints(self) -> tuple[int, tuple[str, ...]]:
        """The number of joints and their names, base to tip: the model's, or the table's
        while the model is not built (it is checked against them when it is)."""
        model, table = self._model, self._table
        if model is not None:
            return int(model.nq), tuple(model.names[1:])
        assert table is not None
        return table.n, tuple(j.name for j in table.joints)

    def tip_id(self) -> int:
        """The index of the tip frame in the model."""
        self.model()
        return self._tip_id

    def frame_id(self, frame: str | None) -> int:
        """The index of ``frame`` in the model (None: the tip frame's).

        Raises:
            UnknownFrameError: ``frame`` is not a frame of the model (the message lists them).
        """
        if frame is None:
            return self.tip_id()
        model = self.model()
        if not isinstance(frame, str) or not model.existFrame(frame):
            raise UnknownFrameError(str(frame), self.frame_names())
        return int(model.getFrameId(frame))

    def frame_names(self) -> tuple[str, ...]:
        """Every frame name of the model."""
        return tuple(f.name for f in self.model().frames)

    def _adopt(self, model: Any) -> None:
        import pinocchio as pin

        if not isinstance(model, pin.Model):
            raise InvalidInputError("model", model, "a pinocchio.Model")
        check_model_size(model)
        tip = self._tip_frame
        if not isinstance(tip, str) or not model.existFrame(tip):
            raise UnknownFrameError(str(tip), tuple(f.name for f in model.frames))
        if model.nq != model.nv:
            raise InvalidInputError(
                "model",
                f"nq={model.nq}, nv={model.nv}",
                "a model with nq == nv (no free-flyer or"
                " continuous joints; use revolute joints with wide limits)",
            )
        data = _memory.model_data(model)  # a model whose Data does not fit stops here
        if self._table is not None:
            check_model_against_table(model, data, self._table)
        self._tip_id = int(model.getFrameId(tip))
        self._local.data = data
        self._model = model


def load_visual(loader: Callable[[], Any] | None, name: str) -> Any:
    """The visual ``GeometryModel`` that ``loader`` builds for the robot ``name``.

    Raises:
        InvalidInputError: the robot was loaded without visual geometry (``loader`` is None).
    """
    if loader is None:
        raise InvalidInputError("robot", name, "a robot loaded with visual geometry")
    return loader()
