"""The joint limits of a robot: position range, speed, acceleration and jerk, with their sources.

One object, :class:`JointLimits`, carries every limit a plan is checked against; ``Robot.limits()``
builds it from the robot's data and :mod:`dhkin.traj` checks trajectories against it. A limit that
is ``None`` is not limited (its source says ``"not given"``). The arrays are read-only.

:data:`POSITION_TOL` is the one tolerance [rad] by which a joint vector still counts as inside its
range (rounding of values computed exactly on a bound).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from dhkin._validate import FloatArray, whole_number
from dhkin._validate import as_float_array as real_array  # the package's one real-array check
from dhkin.errors import InvalidInputError
from dhkin.tolerances import LIMIT_CHECK_RTOL
from dhkin.tolerances import POSITION_TOL as _POSITION_TOL

POSITION_TOL = _POSITION_TOL  # [rad]
"""How far [rad] a joint may lie outside its range and still count as inside (rounding);
defined in :mod:`dhkin.tolerances`."""


def joint_label(index: int, name: str = "") -> str:
    """How messages name joint ``index``: its 1-based number, then its ``name`` when that says more
    (``joint_label(1, "shoulder_lift")`` is ``"J2 (shoulder_lift)"``; ``joint_label(1, "J2")``
    and ``joint_label(1, "q2")``, the name of an unnamed trajectory joint, are ``"J2"``).
    Reports carry ``index`` (0-based) and ``joint`` (the name) as data."""
    label = f"J{index + 1}"
    return label if name in ("", label, f"q{index + 1}") else f"{label} ({name})"


_RATES = (
    ("velocity", "rad/s"),
    ("acceleration", "rad/s^2"),
    ("jerk", "rad/s^3"),
)


def _vector(value: Any, n: int | None, argument: str, expected: str) -> FloatArray | None:
    """``value`` as an ``(n,)`` float array (a scalar is broadcast when ``n`` is known)."""
    if value is None:
        return None
    v = real_array(value, argument, expected)
    if v.ndim == 0:
        if n is None:
            raise InvalidInputError(
                argument, value, expected, "one number for all needs the joint count"
            )
        v = np.full(n, float(v))
    if v.ndim != 1 or len(v) == 0 or (n is not None and v.shape != (n,)):
        raise InvalidInputError(argument, value, expected, f"shape is {v.shape}")
    if not np.all(np.isfinite(v)):
        raise InvalidInputError(argument, value, expected, "contains NaN or inf")
    out = np.array(v, dtype=np.float64)
    out.setflags(write=False)
    return out


def _joint_count(values: Mapping[str, Any], n_joints: int | None) -> int | None:
    """The joint count: ``n_joints`` if given, else the length of the first vector given."""
    if n_joints is not None:
        return whole_number(n_joints, "n_joints", "a whole number of joints ≥ 1", minimum=1)
    for name, value in values.items():
        if value is None:
            continue
        v = real_array(value, name, "limits, one per joint (or one for all)")
        if v.ndim == 1:
            return len(v)
    return None


_FIELDS = ("velocity", "acceleration", "jerk", "lower", "upper")


@dataclass(frozen=True, eq=False)
class JointLimits:
    """Every limit of the joints; ``None`` means not limited.

    Attributes:
        velocity: speed limits [rad/s], ``(n,)`` or ``None``.
        acceleration: [rad/s²], ``(n,)`` or ``None``.
        jerk: [rad/s³], ``(n,)`` or ``None``.
        lower: lower end of each joint's range [rad], ``(n,)`` or ``None`` (with ``upper``).
        upper: upper end of each joint's range [rad], ``(n,)`` or ``None`` (with ``lower``).
        sources: where each limit comes from, by field name (``"velocity"``, ``"lower"``, …); a
            limit nobody publishes is marked ``"assumed: …"``, a missing one ``"not given"``.

    The constructor validates and converts like :meth:`create` (which also broadcasts a number
    given for all joints); the arrays are read-only.
    """

    velocity: FloatArray | None = None
    acceleration: FloatArray | None = None
    jerk: FloatArray | None = None
    lower: FloatArray | None = None
    upper: FloatArray | None = None
    sources: Mapping[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        given = {
            "velocity": self.velocity,
            "acceleration": self.acceleration,
            "jerk": self.jerk,
            "lower": self.lower,
            "upper": self.upper,
        }
        n = _joint_count(given, None)
        if n is None and all(v is None for v in given.values()):
            raise InvalidInputError(
                "limits", None, "at least one limit (position range, velocity, acceleration, jerk)"
            )
        for name, unit in _RATES:
            expected = f"finite limits > 0 [{unit}], one per joint (or one for all)"
            v = _vector(given[name], n, name, expected)
            if v is not None and np.any(v <= 0):
                raise InvalidInputError(name, given[name], expected, "a limit ≤ 0")
            object.__setattr__(self, name, v)
        expected = "finite joint range ends [rad], one per joint (or one for all)"
        lo = _vector(self.lower, n, "lower", expected)
        hi = _vector(self.upper, n, "upper", expected)
        if (lo is None) != (hi is None):
            missing = "upper" if hi is None else "lower"
            raise InvalidInputError(missing, None, "lower and upper given together")
        if lo is not None and hi is not None and np.any(lo >= hi):
            j = int(np.flatnonzero(lo >= hi)[0])
            raise InvalidInputError(
                "upper", self.upper, "upper > lower for every joint",
                f"{joint_label(j)}: lower {lo[j]:.6g} rad, upper {hi[j]:.6g} rad",
            )  # fmt: skip
        object.__setattr__(self, "lower", lo)
        object.__setattr__(self, "upper", hi)
        if not isinstance(self.sources, Mapping) or not all(
            isinstance(k, str) and isinstance(v, str) for k, v in self.sources.items()
        ):
            raise InvalidInputError("sources", self.sources, "a mapping of limit name to text")
        object.__setattr__(self, "sources", dict(self.sources))

    @classmethod
    def create(
        cls,
        velocity: Any = None,
        acceleration: Any = None,
        jerk: Any = None,
        lower: Any = None,
        upper: Any = None,
        sources: Mapping[str, str] | None = None,
        n_joints: int | None = None,
    ) -> JointLimits:
        """Validated limits; a single number is used for every joint ("one for all").

        Args:
            velocity: [rad/s], one per joint or one for all, or ``None``.
            acceleration: [rad/s²], or ``None``.
            jerk: [rad/s³], or ``None``.
            lower, upper: the joint range [rad] (both or neither).
            sources: where each limit comes from, by field name.
            n_joints: the joint count, needed only when every limit given is a single number.

        Raises:
            InvalidInputError: a limit is not finite, not > 0 (rates), has the wrong length, or
                ``lower ≥ upper``.
        """
        n = _joint_count(
            {"velocity": velocity, "acceleration": acceleration, "jerk": jerk,
             "lower": lower, "upper": upper},
            n_joints,
        )  # fmt: skip
        if n is None and not all(v is None for v in (velocity, acceleration, jerk, lower, upper)):
            raise InvalidInputError(
                "n_joints", None, "the joint count when every limit is one number for all"
            )
        expected = "limits, one per joint (or one for all)"
        return cls(
            _vector(velocity, n, "velocity", expected) if velocity is not None else None,
            _vector(acceleration, n, "acceleration", expected) if acceleration is not None
            else None,
            _vector(jerk, n, "jerk", expected) if jerk is not None else None,
            _vector(lower, n, "lower", expected) if lower is not None else None,
            _vector(upper, n, "upper", expected) if upper is not None else None,
            dict(sources or {}),
        )  # fmt: skip

    def __eq__(self, other: object) -> bool:
        """Equal limits: the same arrays (or both ``None``) and the same sources."""
        if not isinstance(other, JointLimits):
            return NotImplemented
        for name in _FIELDS:
            a, b = getattr(self, name), getattr(other, name)
            if (a is None) != (b is None) or (a is not None and not np.array_equal(a, b)):
                return False
        return dict(self.sources) == dict(other.sources)

    __hash__ = None  # type: ignore[assignment]  # holds arrays

    @property
    def n_joints(self) -> int:
        """Number of joints."""
        for v in (self.velocity, self.acceleration, self.jerk, self.lower, self.upper):
            if v is not None:
                return len(v)
        raise AssertionError("unreachable: __post_init__ requires one limit")  # pragma: no cover

    @property
    def has_range(self) -> bool:
        """Whether the position range (``lower``, ``upper``) is set."""
        return self.lower is not None

    def by_order(self) -> dict[int, FloatArray]:
        """``{1: velocity, 2: acceleration, 3: jerk}`` for the rate limits that are set."""
        out = {}
        for order, v in ((1, self.velocity), (2, self.acceleration), (3, self.jerk)):
            if v is not None:
                out[order] = v
        return out


# ---------------------------------------------------------------------------- limit reports
ORDER_NAMES = ("position", "velocity", "acceleration", "jerk")
"""The derivative orders a limit applies to, by order (0 … 3)."""
ORDER_UNITS = ("rad", "rad/s", "rad/s^2", "rad/s^3")
"""Their SI units, by order."""


@dataclass(frozen=True)
class Peak:
    """The extreme of one joint's ``q^(order)`` against its limit, at time ``time`` [s] (``None``
    for a configuration: :meth:`~dhkin.robot.Robot.check_limits`).

    For velocity, acceleration and jerk (``order`` 1–3) ``value`` is the peak of ``|q^(order)|``
    [rad/s, rad/s², rad/s³] and ``limit`` its limit. For the position (``order`` 0) ``value`` is
    the joint's extreme position [rad] nearest to (or furthest past) an end of its range,
    ``limit`` that end and ``center`` the middle of the range, so that :attr:`ratio` is the
    fraction of the half-range used.

    The joint is ``index`` (0-based) and ``joint`` (its name, from the trajectory's
    ``joint_names``); messages say ``J<index + 1>`` and the name.
    """

    index: int
    order: int
    value: float
    time: float | None
    limit: float = np.inf
    center: float = 0.0
    joint: str = ""

    @property
    def label(self) -> str:
        """``"J2"``, or ``"J2 (name)"`` when the name says more (see :func:`joint_label`)."""
        return joint_label(self.index, self.joint)

    @property
    def ratio(self) -> float:
        """``|value − center| / |limit − center|`` (≤ 1 within the limit; ``value / limit`` for
        the rate limits)."""
        return abs(self.value - self.center) / abs(self.limit - self.center)

    @property
    def overshoot(self) -> float:
        """How far past its limit the peak goes (0 if within), in the order's SI unit."""
        return max(0.0, abs(self.value - self.center) - abs(self.limit - self.center))

    def __str__(self) -> str:
        if self.order == 0 and self.time is None:  # a configuration's joint
            side = "upper" if self.limit > self.center else "lower"
            if self.overshoot > 0:
                where = "above" if side == "upper" else "below"
                return (f"{self.label} = {np.degrees(self.value):.4f} deg is "
                        f"{np.degrees(self.overshoot):.4f} deg {where} {side} limit "
                        f"{np.degrees(self.limit):.4f} deg")  # fmt: skip
            return (f"{self.label} = {np.degrees(self.value):.4f} deg, {100 * self.ratio:.2f} % of "
                    f"the way from the middle to the {side} limit {np.degrees(self.limit):.4f} "
                    "deg")  # fmt: skip
        if self.order == 0:
            side = "upper" if self.limit > self.center else "lower"
            where = (
                f"past its {side} limit {self.limit:.6g} rad ({np.degrees(self.limit):.2f} deg) "
                f"by {self.overshoot:.6g} rad ({np.degrees(self.overshoot):.2f} deg)"
                if self.overshoot > POSITION_TOL
                else f"{100 * self.ratio:.2f} % of the way from the middle to the {side} limit "
                f"{self.limit:.6g} rad ({np.degrees(self.limit):.2f} deg)"
            )
            return (
                f"{self.label} position {self.value:.6g} rad "
                f"({np.degrees(self.value):.2f} deg) at t = {self.time:.4f} s, {where}"
            )
        return (
            f"{self.label} {ORDER_NAMES[self.order]} peak {self.value:.6g} "
            f"{ORDER_UNITS[self.order]} at t = {self.time:.4f} s "
            f"({100 * self.ratio:.2f} % of {self.limit:.6g})"
        )


@dataclass(frozen=True)
class LimitCheck:
    """The result of a limit check: of a trajectory (:func:`dhkin.traj.check`: its exact peaks)
    or of one configuration (:meth:`dhkin.robot.Robot.check_limits`: one position peak per joint,
    ``time`` None). True when it holds.

    Attributes:
        peaks: per limit (position range first, then velocity, acceleration, jerk) and joint, the
            exact peak with its limit.
        worst: the peak with the highest ratio to its limit.
        tol: the relative excess of a velocity, acceleration or jerk limit still counted as
            within it (see :func:`check`).
        position_tol: [rad] how far past its range a joint may go and still count as inside
            (:data:`~dhkin.limits.POSITION_TOL`, the tolerance used everywhere for the range).
    """

    peaks: tuple[Peak, ...]
    worst: Peak
    tol: float = LIMIT_CHECK_RTOL
    position_tol: float = POSITION_TOL

    @property
    def ok(self) -> bool:
        """No peak exceeds its limit beyond the tolerances (exactly when :attr:`violations` is
        empty)."""
        return not self.violations

    def exceeds(self, peak: Peak) -> bool:
        """Whether ``peak`` is past its limit beyond the tolerance of its kind."""
        if peak.order == 0:
            return peak.overshoot > self.position_tol
        return peak.ratio > 1.0 + self.tol

    def per_joint(self) -> list[Peak]:
        """The worst peak (highest ratio to its limit) of each joint, in joint order."""
        worst: dict[int, Peak] = {}
        for p in self.peaks:
            if p.index not in worst or p.ratio > worst[p.index].ratio:
                worst[p.index] = p
        return [worst[j] for j in sorted(worst)]

    @property
    def violations(self) -> tuple[Peak, ...]:
        """Peaks past their limit beyond the tolerances (:meth:`exceeds`), the worst first."""
        bad = [p for p in self.peaks if self.exceeds(p)]
        return tuple(sorted(bad, key=lambda p: -p.ratio))

    @property
    def range_violations(self) -> tuple[Peak, ...]:
        """The violations of the position range (which time scaling cannot fix)."""
        return tuple(p for p in self.violations if p.order == 0)

    def __bool__(self) -> bool:
        return self.ok

    def __str__(self) -> str:
        configuration = all(p.time is None for p in self.peaks)
        if self.ok:
            return ("all joints within limits" if configuration
                    else f"within limits; the closest: {self.worst}")  # fmt: skip
        return "; ".join(str(p) for p in self.violations)
