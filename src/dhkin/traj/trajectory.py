"""The one joint-trajectory type: piecewise polynomials in time, vector-valued.

A :class:`Trajectory` holds breakpoints ``t_0 = 0 < t_1 < … < t_m`` [s] and, per segment k, the
power-basis coefficients in *local* time ``τ = t − t_k``:
``q(t) = Σ_i coefficients[k, i, :] · τ^i`` [rad], degree ≤ 5. Every planner of
:mod:`dhkin.traj` returns one, so sampling, limits, metrics, plots and export work the same way.

Sample times outside ``[0, duration]`` raise :class:`~dhkin.errors.InvalidInputError` (times within
1e-12 s of either end are clamped to it): a trajectory does not say where the robot is before it
starts or after it ends.
"""

from __future__ import annotations

import csv
import functools
import io
import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from dhkin import _memory
from dhkin._atomic import atomic_write_text
from dhkin._validate import (
    FloatArray,
    as_float_array,
    positive_scalar,
    require_finite,
    whole_number,
)
from dhkin.errors import InvalidInputError
from dhkin.limits import ORDER_NAMES as ORDER_NAMES
from dhkin.limits import ORDER_UNITS as ORDER_UNITS
from dhkin.tolerances import COUNT_EPS, REPRODUCE_RTOL
from dhkin.tolerances import TIME_TOL as _TIME_TOL

TIME_TOL = _TIME_TOL  # [s] (see dhkin.tolerances)
_POWERS = np.arange(6)
MAX_SAMPLES = 10_000_000
"""The most points of any sample grid a planner or :meth:`Trajectory.times` builds (each is a row
of several ``(n,)`` arrays); a larger one is refused before anything is allocated."""
_CHUNK = 1 << 15  # times evaluated at once: the gathered coefficients stay a few MB


def grid_size(count: float, what: str, argument: str, value: Any, fits: str,
              nbytes: float) -> int:  # fmt: skip
    """``count`` points of a sample grid, refused before anything is allocated.

    Args:
        count: the number of points the grid would have (a float: it may be huge, inf or NaN).
        what: the grid in words, e.g. ``"IK samples of the line"``.
        argument, value: the argument that sets the size, and its value (for the message).
        fits: what would have been accepted, in words (e.g. ``"a rate ≤ 5e+06 Hz"``).
        nbytes: [bytes] the peak memory per point of the computation that uses the grid.

    Returns:
        ``count`` as an ``int``.

    Raises:
        InvalidInputError: more than :data:`MAX_SAMPLES` points.
        InsufficientMemoryError: the computation would not fit in the memory available now.
    """
    if not count <= MAX_SAMPLES:  # also refuses NaN
        raise InvalidInputError(argument, value, fits,
                                f"{count:.3g} {what}, more than {MAX_SAMPLES}")  # fmt: skip
    _memory.require(count * nbytes, argument, value, f"{int(count)} {what}")
    return int(count)


def derivative_order(order: Any) -> int:
    """``order`` as 0 (position), 1 (velocity), 2 (acceleration) or 3 (jerk); a whole number of
    type ``int`` only (``1.0`` and ``True`` are refused)."""
    return whole_number(order, "order", "0, 1, 2 or 3 (an int)", minimum=0, maximum=3)


@dataclass(frozen=True)
class Sample:
    """Samples of a trajectory: times ``t`` (k,) [s]; ``q``, ``qd``, ``qdd``, ``qddd`` (k, n)."""

    t: FloatArray
    q: FloatArray
    qd: FloatArray
    qdd: FloatArray
    qddd: FloatArray


def _derivative(coefficients: FloatArray) -> FloatArray:
    """Coefficients of d/dτ, same shape (the top one becomes 0)."""
    deg = coefficients.shape[1]
    out = np.zeros_like(coefficients)
    out[:, : deg - 1, :] = coefficients[:, 1:, :] * np.arange(1, deg)[None, :, None]
    return out


class Trajectory:
    """A piecewise-polynomial joint trajectory.

    Args:
        breakpoints: ``(m + 1,)`` strictly increasing times [s], starting at 0.
        coefficients: ``(m, d + 1, n)`` power-basis coefficients in local time, d ≤ 5 (see the
            module docstring).
        method: a short name of the planner (``"cubic"``, ``"hybrid_353"``, …).
        joint_names: optional names of the n joints (used in exports).
    """

    def __init__(
        self,
        breakpoints: Any,
        coefficients: Any,
        method: str = "",
        joint_names: tuple[str, ...] | None = None,
    ) -> None:
        b = as_float_array(breakpoints, "breakpoints", "increasing times [s] starting at 0")
        c = as_float_array(coefficients, "coefficients", "an (m, d + 1, n) array")
        if (
            b.ndim != 1
            or len(b) < 2
            or not np.all(np.isfinite(b))
            or abs(b[0]) > 0
            or np.any(np.diff(b) <= 0)
        ):
            raise InvalidInputError(
                "breakpoints", breakpoints, "finite, strictly increasing times [s] from 0"
            )
        if c.ndim != 3 or c.shape[0] != len(b) - 1 or not 1 <= c.shape[1] <= 6 or c.shape[2] < 1:
            raise InvalidInputError(
                "coefficients", c.shape,
                f"shape ({len(b) - 1}, d + 1 ≤ 6, n ≥ 1) for {len(b)} breaks",
            )  # fmt: skip
        require_finite(c, coefficients, "coefficients", "finite numbers")
        if joint_names is not None:
            joint_names = _names(joint_names, c.shape[2])
        if not isinstance(method, str):
            raise InvalidInputError("method", method, "a string (the planner's name)")
        pad = np.zeros((c.shape[0], 6, c.shape[2]))
        pad[:, : c.shape[1], :] = c
        self._set(np.array(b, dtype=np.float64), pad, method, joint_names)

    def _set(self, b: FloatArray, c: FloatArray, method: str,
             joint_names: tuple[str, ...] | None) -> None:  # fmt: skip
        b.setflags(write=False)  # the derivatives are cached: the polynomials must not change
        c.setflags(write=False)
        self._breakpoints: FloatArray = b
        self._coefficients: FloatArray = c
        self.method = method
        self.n_joints = int(c.shape[2])
        self.joint_names = joint_names or _default_names(self.n_joints)
        self._derivatives: list[FloatArray] = [c]

    @classmethod
    def trusted(cls, breakpoints: FloatArray, coefficients: FloatArray, method: str = "",
                joint_names: tuple[str, ...] | None = None) -> Trajectory:  # fmt: skip
        """A trajectory from arrays the caller has already checked: float ``breakpoints`` from 0,
        strictly increasing, and finite ``(m, 6, n)`` ``coefficients`` (the planners use this);
        ``method`` and ``joint_names`` as for the class. The arrays become its own, read-only."""
        traj = cls.__new__(cls)
        traj._set(breakpoints, coefficients, method, joint_names)
        return traj

    def __getstate__(self) -> tuple[Any, ...]:
        return self._breakpoints, self._coefficients, self.method, self.joint_names

    def __setstate__(self, state: tuple[Any, ...]) -> None:
        """Pickled and deep-copied trajectories get read-only arrays of their own and a fresh
        derivative cache (numpy would hand back writable copies)."""
        b, c, method, names = state
        self._set(np.array(b, dtype=np.float64), np.array(c, dtype=np.float64), method, names)

    # ------------------------------------------------------------------ shape
    @property
    def breakpoints(self) -> FloatArray:
        """``(m + 1,)`` times [s], read-only (the derivatives are cached from the polynomials)."""
        return self._breakpoints

    @property
    def coefficients(self) -> FloatArray:
        """``(m, 6, n)`` power-basis coefficients in local time, read-only."""
        return self._coefficients

    @property
    def duration(self) -> float:
        """Total duration [s]."""
        return float(self.breakpoints[-1])

    @property
    def durations(self) -> FloatArray:
        """Segment durations [s], ``(m,)``."""
        return np.diff(self.breakpoints)

    @property
    def n_segments(self) -> int:
        """Number of polynomial segments."""
        return len(self.breakpoints) - 1

    def derivative_coefficients(self, order: int) -> FloatArray:
        """Local power-basis coefficients ``(m, 6, n)`` of the ``order``-th derivative (0–3)."""
        order = derivative_order(order)
        cache = self._derivatives
        if len(cache) <= order:  # extend a copy, then publish it: safe from several threads
            cache = list(cache)
            while len(cache) <= order:
                derivative = _derivative(cache[-1])
                derivative.setflags(write=False)
                cache.append(derivative)
            self._derivatives = cache
        return cache[order]

    def __repr__(self) -> str:
        return (
            f"Trajectory({self.method or 'piecewise'}, {self.n_segments} segment(s), "
            f"{self.n_joints} joint(s), duration {self.duration:.6g} s)"
        )

    # ------------------------------------------------------------------ evaluation
    def _times(self, t: Any) -> FloatArray:
        expected = f"times within [0, {self.duration:.6g}] s"
        array = as_float_array(t, "t", expected)
        # checked, clipped and evaluated: a copy and masks of the times, then n values each
        nbytes = float(array.size) * (_memory.FLOAT * (2 + self.n_joints) + 2)
        _memory.require(nbytes, "t", f"an array of {array.size} times",
                        f"{array.size} joint vectors of the trajectory")  # fmt: skip
        require_finite(array, t, "t", expected)
        if array.ndim > 1:
            raise InvalidInputError("t", t, "a scalar or a 1-D array of times [s]")
        low, high = -TIME_TOL, self.duration + TIME_TOL
        if np.any(array < low) or np.any(array > high):
            bad = array[(array < low) | (array > high)].ravel()[0]
            raise InvalidInputError("t", float(bad), expected, "outside the trajectory")
        return np.clip(array, 0.0, self.duration)

    def evaluate(self, t: Any, order: int = 0) -> FloatArray:
        """The ``order``-th derivative (0 position [rad] … 3 jerk [rad/s³]) at times ``t`` [s].

        Returns ``(n,)`` for a scalar ``t``, ``(k, n)`` for ``k`` times. At a breakpoint the
        value of the segment that starts there is used (the last segment at the end).
        """
        order = derivative_order(order)
        times = self._times(t)
        flat = np.atleast_1d(times)
        coefficients = self.derivative_coefficients(order)
        if len(flat) <= _CHUNK:
            value = self._horner(coefficients, flat)
            return value[0] if times.ndim == 0 else value
        out = np.empty((len(flat), self.n_joints))  # sized by _times
        for start in range(0, len(flat), _CHUNK):
            out[start : start + _CHUNK] = self._horner(coefficients,
                                                       flat[start : start + _CHUNK])  # fmt: skip
        return out

    def _horner(self, coefficients: FloatArray, flat: FloatArray) -> FloatArray:
        """The polynomials ``coefficients`` ``(m, 6, n)`` at the times ``flat`` (k,): ``(k, n)``."""
        k = np.clip(np.searchsorted(self.breakpoints, flat, side="right") - 1, 0,
                    self.n_segments - 1)  # fmt: skip
        tau = (flat - self.breakpoints[k])[:, None]
        c = coefficients[k]  # (len, 6, n)
        value = c[:, 5, :]
        for i in range(4, -1, -1):
            value = value * tau + c[:, i, :]
        return value

    def state(self, t: Any) -> tuple[FloatArray, FloatArray, FloatArray]:
        """The state ``(q, qd, qdd)`` [rad, rad/s, rad/s²] at times ``t`` [s], each
        ``(len(t), n)`` (``(n,)`` for a scalar)."""
        return self.evaluate(t, 0), self.evaluate(t, 1), self.evaluate(t, 2)

    def times(self, rate: float) -> FloatArray:
        """Sample times [s] at ``rate`` [Hz]: ``0, 1/rate, …`` and the end point ``duration``."""
        return self._times_at(rate, _memory.FLOAT)

    def _times_at(self, rate: Any, nbytes: float) -> FloatArray:
        """:meth:`times`, refused first if the grid, at ``nbytes`` per time, does not fit."""
        rate = positive_scalar(rate, "rate", "Hz")
        count = self.duration * rate
        most = MAX_SAMPLES / self.duration
        fits = f"a rate giving at most {MAX_SAMPLES} samples: ≤ {most:.6g} Hz"
        what = f"samples of {self.duration:.6g} s at {rate:.6g} Hz"
        n = grid_size(np.floor(count + COUNT_EPS), what, "rate", rate, fits, nbytes)
        t = np.arange(n + 1) / rate
        if self.duration - t[-1] > TIME_TOL:
            t = np.append(t, self.duration)
        return t

    def sample_at_rate(self, rate: float) -> Sample:
        """A :class:`Sample` (times and ``q``, ``qd``, ``qdd``, ``qddd``) at a fixed control
        ``rate`` [Hz] (e.g. 1000), the end point included."""
        t = self._times_at(rate, (1 + 4 * self.n_joints) * _memory.FLOAT)
        return Sample(t, *(self.evaluate(t, k) for k in range(4)))

    # ------------------------------------------------------------------ transformations
    def scaled(self, factor: float) -> Trajectory:
        """The same path ``factor`` times slower (durations × factor; v ÷ factor, a ÷ factor²…)."""
        factor = positive_scalar(factor, "factor", "unitless")
        with np.errstate(over="ignore", under="ignore", invalid="ignore"):
            powers = factor ** -np.arange(6)
            b = self.breakpoints * factor
            c = self.coefficients * powers[None, :, None]
        out = Trajectory.trusted(b, c, self.method, self.joint_names)
        ok = bool(np.all(np.isfinite(b)) and np.all(np.isfinite(c)) and np.all(np.diff(b) > 0))
        if ok:
            with np.errstate(over="ignore", invalid="ignore"):
                before, after = self.segment_ends(), out.segment_ends()
            ok = bool(
                np.abs(after - before).max() <= REPRODUCE_RTOL * max(1.0, np.abs(before).max())
            )
        if not ok:
            raise InvalidInputError(
                "factor", factor, "a time-scaling factor double precision represents",
                "the scaled polynomials would not reproduce the path",
            )  # fmt: skip
        return out

    def segment_ends(self) -> FloatArray:
        """Positions [rad] at the end of each segment, from that segment's polynomial, ``(m, n)``
        (the start of each is its constant coefficient)."""
        b = self.breakpoints
        powers = (b[1:] - b[:-1])[:, None] ** _POWERS  # (m, 6)
        return np.einsum("mi,min->mn", powers, self.coefficients)

    def with_joint_names(self, names: tuple[str, ...]) -> Trajectory:
        """The same trajectory with ``names`` for its joints (used in exports and plots)."""
        names = _names(names, self.n_joints, "names")
        return Trajectory.trusted(self.breakpoints, self.coefficients, self.method, names)

    # ------------------------------------------------------------------ export
    def to_csv(self, path: str | os.PathLike[str], rate: float = 1000.0, unit: str = "rad",
               robot: Any = None) -> Path:  # fmt: skip
        """Write samples at ``rate`` [Hz] as CSV to ``path``; the header names each column's unit.

        ``unit`` is ``"rad"`` (SI, default) or ``"deg"``. The file is written atomically. When
        ``robot``, the robot whose joints these are, has FANUC controller conventions (a
        ``[controller]`` table in its robot file), the columns of the controller follow those of
        the joints: ``J1_ctrl_deg`` … ``J6_ctrl_deg`` (J3 from the horizontal) and the TCP pose
        in the controller's world frame, ``X_ctrl_world_mm`` … ``R_ctrl_world_deg`` (see
        :mod:`dhkin.fanuc`); in degrees and millimetres whatever ``unit``.
        """
        if unit not in ("rad", "deg"):
            raise InvalidInputError("unit", unit, "'rad' or 'deg'")
        target = _path(path)
        from dhkin.traj._csv import csv_table

        header, data = csv_table(self, rate, unit, robot)
        buffer = io.StringIO()
        writer = csv.writer(buffer, lineterminator="\n")
        writer.writerow(header)
        writer.writerows([repr(float(v)) for v in row] for row in data)
        return atomic_write_text(target, buffer.getvalue())

    def to_dict(self) -> dict[str, Any]:
        """The exact trajectory (breakpoints and coefficients) with its units, JSON-ready."""
        return {
            "format": "dhkin.trajectory/1",
            "method": self.method,
            "joint_names": list(self.joint_names),
            "units": {"time": "s", "position": "rad", "coefficients": "rad/s^i for tau^i"},
            "basis": "q(t) = sum_i coefficients[k][i][j] * (t - breakpoints[k])**i",
            "breakpoints": self.breakpoints.tolist(),
            "coefficients": self.coefficients.tolist(),
        }

    def to_json(self, path: str | os.PathLike[str]) -> Path:
        """Write :meth:`to_dict` as JSON, atomically (``path``: a ``str`` or ``os.PathLike``)."""
        return atomic_write_text(_path(path), json.dumps(self.to_dict(), indent=1) + "\n")

    def to_ros(self, rate: float = 100.0, joint_names: Any = None,
               header: bool = True) -> dict[str, Any]:  # fmt: skip
        """The trajectory as a ROS 2 ``trajectory_msgs/msg/JointTrajectory``, as plain data.

        The points are the samples at ``rate`` [Hz] merged with every breakpoint (each via
        instant is a point), in strictly increasing time; each holds ``positions`` [rad],
        ``velocities`` [rad/s] and ``accelerations`` [rad/s²] (lists of floats) and
        ``time_from_start`` as ``{"sec": int, "nanosec": int}``, the time rounded once to the
        nanosecond (the message's resolution), and is the state at that very instant (the last
        one: the end state). A grid time on a breakpoint's nanosecond is dropped, breakpoints
        within one nanosecond share a point. The angles are this trajectory's, the robot's own
        joint angles.

        Args:
            rate: [Hz] the sample rate of the grid (the breakpoints are added to it).
            joint_names: the names of the n joints in the message (the URDF's, as the
                controller knows them); ``None``: :attr:`joint_names`.
            header: with a ``header`` (stamp 0: "start now", empty ``frame_id``).

        Returns:
            A dict of ``header``, ``joint_names`` and ``points``, what ``yaml.safe_load``
                gives of the file of :meth:`to_ros_yaml`.

        Raises:
            InvalidInputError: ``rate`` is not a finite number > 0 or gives more than
                :data:`MAX_SAMPLES` points; ``joint_names`` is not n distinct strings.
            InsufficientMemoryError: the points would not fit in the memory available now.
        """
        from dhkin.traj import _ros

        names = self.joint_names if joint_names is None else _names(joint_names, self.n_joints)
        if not isinstance(header, (bool, np.bool_)):
            raise InvalidInputError("header", header, "True or False")
        nbytes = _ros.POINT_BYTES + 3 * self.n_joints * _ros.VALUE_BYTES
        return _ros.message(self, self._times_at(rate, nbytes), names, bool(header))

    def to_ros_yaml(self, path: str | os.PathLike[str], rate: float = 100.0,
                    joint_names: Any = None, header: bool = True) -> Path:  # fmt: skip
        """Write :meth:`to_ros` as YAML to ``path``, atomically: the message as ``ros2 topic
        pub`` takes it (and the ``trajectory`` of a ``FollowJointTrajectory`` goal).

        Floats are written by ``repr`` (with a ``.0`` where YAML 1.1 needs one), so that they
        read back exactly.

        Args:
            path: the YAML file (a ``str`` or ``os.PathLike``).
            rate: [Hz] as for :meth:`to_ros`.
            joint_names: as for :meth:`to_ros`.
            header: as for :meth:`to_ros`.

        Returns:
            The path written.
        """
        from dhkin.traj import _ros

        target = _path(path)
        return atomic_write_text(target, _ros.to_yaml(self.to_ros(rate, joint_names, header)))

    @classmethod
    def from_dict(cls, data: Any) -> Trajectory:
        """Inverse of :meth:`to_dict`.

        Raises:
            InvalidInputError: ``data`` is not a ``dhkin.trajectory/1`` mapping, or a field is
                missing or malformed (the message names the field).
        """
        expected = "a dhkin.trajectory/1 mapping"
        if not isinstance(data, dict) or data.get("format") != "dhkin.trajectory/1":
            raise InvalidInputError("data", type(data).__name__, expected)
        for key in ("breakpoints", "coefficients"):
            if key not in data:
                raise InvalidInputError(f"data[{key!r}]", None, f"{expected} with {key!r}")
        names = data.get("joint_names")
        if names is not None and not isinstance(names, (list, tuple)):
            raise InvalidInputError("data['joint_names']", names, "a list of joint names")
        return cls(data["breakpoints"], data["coefficients"], data.get("method", ""),
                   tuple(names) if names else None)  # fmt: skip


@functools.lru_cache(maxsize=64)
def _default_names(n: int) -> tuple[str, ...]:
    """``("q1", …, "qn")``."""
    return tuple(f"q{i + 1}" for i in range(n))


def _names(names: Any, n: int, argument: str = "joint_names") -> tuple[str, ...]:
    expected = f"{n} distinct joint names (strings)"
    if isinstance(names, str) or not isinstance(names, (list, tuple)):
        raise InvalidInputError(argument, names, expected)
    out = tuple(names)
    if len(out) != n or not all(isinstance(x, str) for x in out) or len(set(out)) != n:
        raise InvalidInputError(argument, names, expected)
    return out


def _path(path: Any) -> Path:
    """``path`` (a ``str`` or ``os.PathLike``) as a :class:`~pathlib.Path`."""
    if isinstance(path, bytes) or not isinstance(path, (str, os.PathLike)):
        raise InvalidInputError("path", path, "a file path (str or os.PathLike)")
    try:
        return Path(os.fspath(path))
    except TypeError as exc:
        raise InvalidInputError("path", path, "a file path (str or os.PathLike)") from exc
