"""Joint limits and exact limit checks of polynomial trajectories.

Peaks are exact, not sampled: on each segment the extremes of ``|q^(k)|`` lie at the segment's
ends or at the real roots of ``q^(k+1)`` inside it, which numpy finds from the coefficients.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from dhkin._validate import FloatArray, as_float_array
from dhkin.errors import InvalidInputError
from dhkin.traj.trajectory import ORDER_NAMES, ORDER_UNITS, Trajectory

__all__ = ["JointLimits", "LimitCheck", "Peak", "check", "peaks"]


def _limit_vector(value: Any, n: int | None, argument: str, unit: str) -> FloatArray | None:
    if value is None:
        return None
    expected = f"finite limits > 0 [{unit}], one per joint (or one for all)"
    v = as_float_array(value, argument, expected)
    if v.ndim == 0 and n is not None:
        v = np.full(n, float(v))
    if v.ndim != 1 or (n is not None and v.shape != (n,)):
        raise InvalidInputError(argument, value, expected, f"shape is {v.shape}")
    if not np.all(np.isfinite(v)) or np.any(v <= 0):
        raise InvalidInputError(argument, value, expected)
    return v.astype(float)


@dataclass(frozen=True)
class JointLimits:
    """Speed, acceleration and jerk limits per joint.

    Attributes:
        velocity: [rad/s], ``(n,)``.
        acceleration: [rad/s²], ``(n,)`` or ``None`` (not limited).
        jerk: [rad/s³], ``(n,)`` or ``None``.
        sources: where each limit comes from, by name (``"velocity"``, …); a limit nobody
            publishes is marked ``"assumed: …"``.
    """

    velocity: FloatArray
    acceleration: FloatArray | None = None
    jerk: FloatArray | None = None
    sources: Mapping[str, str] = field(default_factory=dict)

    @classmethod
    def create(cls, velocity: Any, acceleration: Any = None, jerk: Any = None,
               sources: Mapping[str, str] | None = None) -> JointLimits:  # fmt: skip
        """Validated limits; scalars are broadcast to the number of joints of ``velocity``."""
        v = _limit_vector(velocity, None, "velocity", "rad/s")
        if v is None:
            raise InvalidInputError("velocity", None, "speed limits [rad/s], one per joint")
        n = len(v)
        return cls(
            v,
            _limit_vector(acceleration, n, "acceleration", "rad/s^2"),
            _limit_vector(jerk, n, "jerk", "rad/s^3"),
            dict(sources or {}),
        )

    @property
    def n_joints(self) -> int:
        """Number of joints."""
        return len(self.velocity)

    def by_order(self) -> dict[int, FloatArray]:
        """``{1: velocity, 2: acceleration, 3: jerk}`` for the limits that are set."""
        out = {1: self.velocity}
        if self.acceleration is not None:
            out[2] = self.acceleration
        if self.jerk is not None:
            out[3] = self.jerk
        return out


@dataclass(frozen=True)
class Peak:
    """The largest ``|q^(order)|`` of one joint: ``value`` in SI units at time ``time`` [s]."""

    joint: int
    order: int
    value: float
    time: float
    limit: float = np.inf

    @property
    def ratio(self) -> float:
        """``value / limit`` (≤ 1 within the limit)."""
        return self.value / self.limit

    def __str__(self) -> str:
        return (
            f"joint {self.joint + 1} {ORDER_NAMES[self.order]} peak {self.value:.6g} "
            f"{ORDER_UNITS[self.order]} at t = {self.time:.4f} s "
            f"({100 * self.ratio:.2f} % of {self.limit:.6g})"
        )


def critical_times(coeffs: FloatArray, h: float) -> FloatArray:
    """The segment's ends and the real roots in (0, h) of the derivative of the polynomial with
    ascending ``coeffs``: where its extremes on [0, h] can be."""
    c = np.trim_zeros(coeffs, "b")
    candidates = [0.0, h]
    if len(c) > 2:
        roots = np.polynomial.polynomial.polyroots(np.polynomial.polynomial.polyder(c))
        real = roots.real[np.abs(roots.imag) <= 1e-9 * max(1.0, h)]
        candidates += [r for r in real if 0.0 < r < h]
    return np.array(candidates)


def _segment_peak(coeffs: FloatArray, h: float) -> tuple[float, float]:
    """Max of |p| on [0, h] and where, for ascending coefficients ``coeffs`` of p."""
    tau = critical_times(coeffs, h)
    values = np.abs(np.polynomial.polynomial.polyval(tau, coeffs))
    i = int(np.argmax(values))
    return float(values[i]), float(tau[i])


def peaks(traj: Trajectory, order: int) -> list[Peak]:
    """The exact peak of ``|q^(order)|`` (1 velocity, 2 acceleration, 3 jerk) per joint."""
    if order not in (0, 1, 2, 3):
        raise InvalidInputError("order", order, "0, 1, 2 or 3")
    c = traj.derivative_coefficients(order)
    out = []
    for j in range(traj.n_joints):
        best = (-1.0, 0.0)
        for k, h in enumerate(traj.durations):
            value, tau = _segment_peak(c[k, :, j], float(h))
            if value > best[0]:
                best = (value, float(traj.breakpoints[k]) + tau)
        out.append(Peak(j, order, best[0], best[1]))
    return out


@dataclass(frozen=True)
class LimitCheck:
    """The result of :func:`check`.

    Attributes:
        ok: no peak exceeds its limit (within ``tol``, relative).
        peaks: per limited order (1, 2, 3) and joint, the exact peak with its limit.
        worst: the peak with the highest ratio to its limit.
    """

    ok: bool
    peaks: tuple[Peak, ...]
    worst: Peak

    def per_joint(self) -> list[Peak]:
        """The worst peak (highest ratio to its limit) of each joint, in joint order."""
        worst: dict[int, Peak] = {}
        for p in self.peaks:
            if p.joint not in worst or p.ratio > worst[p.joint].ratio:
                worst[p.joint] = p
        return [worst[j] for j in sorted(worst)]

    @property
    def violations(self) -> tuple[Peak, ...]:
        """Peaks above their limit."""
        return tuple(p for p in self.peaks if p.ratio > 1.0)

    def __str__(self) -> str:
        if self.ok:
            return f"within limits; the closest: {self.worst}"
        return "; ".join(str(p) for p in self.violations)


def check(traj: Trajectory, limits: JointLimits, tol: float = 1e-9) -> LimitCheck:
    """The worst velocity / acceleration / jerk peak of each joint against ``limits``.

    ``ok`` allows a relative excess of ``tol`` (rounding of a trajectory scaled exactly onto its
    limit). Raises if the joint counts differ.
    """
    if limits.n_joints != traj.n_joints:
        raise InvalidInputError(
            "limits", f"{limits.n_joints} joints", f"limits for {traj.n_joints} joints"
        )
    found = []
    for order, lim in limits.by_order().items():
        for p in peaks(traj, order):
            found.append(Peak(p.joint, order, p.value, p.time, float(lim[p.joint])))
    worst = max(found, key=lambda p: p.ratio)
    return LimitCheck(worst.ratio <= 1.0 + tol, tuple(found), worst)
