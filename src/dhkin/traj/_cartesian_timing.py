"""The time law of :func:`~dhkin.traj.cartesian_speed.cartesian_move` and its joint spline.

Toppra gives the time-optimal path velocity on a grid of the path (:func:`toppra_sd`); the time
law of each stop-to-stop part (:class:`TimeLaw`, exact at any time, smoothed for a jerk limit, at
rest at both ends) and of the whole move (:class:`Timing`) follow from it. The timed IK samples
(:func:`timed_samples`) are joined by a cubic spline per part that starts and stops as the time
law does (:func:`fit_move`).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from dhkin import _memory
from dhkin._validate import FloatArray
from dhkin.errors import PlanningError
from dhkin.traj._cartesian_geometry import Piece
from dhkin.traj.cartesian_path import MIN_SAMPLES, fit_at_rest
from dhkin.traj.trajectory import MAX_SAMPLES, Trajectory, grid_size

if TYPE_CHECKING:
    from dhkin.robot import Robot

MOVE_SAMPLE_BYTES = 512 * _memory.FLOAT
"""[bytes] Peak memory per timed IK sample: its pose, the IK branches, the spline and its
derivatives, the Jacobian and the report's rows."""


def toppra_sd(ss: FloatArray, q: FloatArray, vlim: FloatArray, alim: FloatArray,
              s_acc: float, cap: FloatArray) -> FloatArray:  # fmt: skip
    """Toppra's time-optimal path velocity ``ṡ`` at the grid ``ss`` (at rest at both ends), with
    ``ṡ ≤ cap`` (per grid point; 1 is the commanded speed)."""
    import toppra
    import toppra.algorithm
    import toppra.constraint

    toppra.setup_logging("ERROR")
    coords = np.column_stack([q, ss])  # the last coordinate is s itself: its speed is ṡ ≤ 1
    path = toppra.SplineInterpolator(ss, coords)
    a = np.append(alim, s_acc)

    def velocity_bounds(s: float) -> FloatArray:
        v = np.append(vlim, np.interp(s, ss, cap))
        return np.column_stack([-v, v])

    constraints = [
        toppra.constraint.JointVelocityConstraintVarying(velocity_bounds),
        toppra.constraint.JointAccelerationConstraint(np.column_stack([-a, a])),
    ]
    algo = toppra.algorithm.TOPPRA(constraints, path, gridpoints=ss)
    _, sd, _ = algo.compute_parameterization(0.0, 0.0)
    if sd is None or not np.all(np.isfinite(sd)):
        raise PlanningError("toppra found no time parameterisation of the path")
    return np.maximum(np.asarray(sd, dtype=float), 0.0)


def jerk_window(groups: list[FloatArray], offsets: Any, q_grid: FloatArray, dq_ds: FloatArray,
                vlim: FloatArray, alim: FloatArray, jerk: FloatArray | None, s_acc: float,
                ) -> list[tuple[FloatArray, float, FloatArray | None]]:  # fmt: skip
    """The joint acceleration limits toppra plans with, the time law's jerk window ``w`` [s]
    and toppra's path speeds ``ṡ`` under them (the timed move's first pass: ``vlim`` and the
    commanded path speed, the grid ``q_grid``; None without a jerk limit): the full window
    first, then a shorter one where toppra's durations say it is faster.

    A window ``w`` keeps joint j's jerk within ``j_j`` where its acceleration stays within
    ``j_j w``, and it adds ``w`` to every stop-to-stop part. Such a part lasts ``T(w) + w``,
    where ``T(w)`` is toppra's duration under ``min(a_j, j_j w)``. The longest window,
    ``max(a / j)``, lets the joints use their whole acceleration. A joint that never needs it
    is faster with a shorter one. One joint moving at ``v`` is fastest at ``w = √(v / j)``, its
    S-curve's ``a = √(v j)``; holding to ``max(a / j)`` made a higher acceleration limit give a
    longer move.

    Three windows are tried: the full one; ``max_j √(v_j / j_j)`` from the joints' peak speeds
    ``v_j`` at the full one; and their geometric mean. The full one is returned first, then the
    other with the shortest total if it beats the full one. The caller times the move with each
    and keeps the shorter: the exact check of a timed move may slow a shorter window down more.
    Without a jerk limit there is no window."""
    full = 0.95 * alim
    if jerk is None:
        return [(full, 0.0, None)]

    def total(w: float) -> tuple[float, FloatArray, FloatArray]:
        a = 0.95 * np.minimum(alim, jerk * w)
        sd_all = np.zeros(len(q_grid))
        duration = 0.0
        for g, grid in enumerate(groups):
            part = slice(int(offsets[g]), int(offsets[g + 1]) + 1)
            sd_all[part] = toppra_sd(grid, q_grid[part], vlim, a, s_acc, np.ones(len(grid)))
            duration += TimeLaw(grid, sd_all[part], w).duration
        return duration, a, sd_all

    w_full = float(np.max(alim / jerk))
    first, _, sd = total(w_full)
    found: list[tuple[FloatArray, float, FloatArray | None]] = [(full, w_full, sd)]
    v_peak = np.abs(dq_ds * sd[:, None]).max(axis=0)  # [rad/s] each joint's, at the full window
    w_speed = float(np.max(np.sqrt(v_peak / jerk)))
    if w_speed < 0.9 * w_full:
        best = first
        for w in (w_speed, math.sqrt(w_speed * w_full)):
            duration, a, sd_w = total(w)
            if duration < best:
                best, found[1:] = duration, [(a, w, sd_w)]
    return found


class TimeLaw:
    """The path coordinate ``s(t)`` [s of nominal time] of one stop-to-stop part, in closed form.

    Toppra gives the path velocity ``ṡ_i`` at the grid points ``s_i``; with a constant path
    acceleration between grid points it is piecewise linear in time, ``v(t)``, from rest to rest
    (0 before and after). For a jerk limit it is averaged over the last ``window`` [s] ``w``:
    ``ṡ(t) = (V(t) − V(t − w)) / w`` with ``V = ∫v``, so ``s(t) = s_0 + (W(t) − W(t − w)) / w``
    with ``W = ∫V``, piecewise cubic in time: continuous in path velocity and acceleration, the
    path jerk bounded, and at rest in velocity *and* acceleration at both ends (``v`` is 0
    there). Without a window ``s = s_0 + V(t)``, whose acceleration steps at the ends. The part
    lasts ``T + w``; every value here is exact at any time (no sampling).
    """

    def __init__(self, ss: FloatArray, sd: FloatArray, window: float) -> None:
        dt = 2.0 * np.diff(ss) / np.maximum(sd[1:] + sd[:-1], 1e-12)
        self.knots = np.concatenate([[0.0], np.cumsum(dt)])
        self.sd = sd
        self.accel = np.diff(sd) / dt
        V = np.concatenate([[0.0], np.cumsum(0.5 * (sd[1:] + sd[:-1]) * dt)])
        step = dt * (V[:-1] + dt * (sd[:-1] / 2 + dt * self.accel / 6))
        self.V, self.W = V, np.concatenate([[0.0], np.cumsum(step)])
        self.start, self.end = float(ss[0]), float(ss[-1])
        self.scale = (self.end - self.start) / V[-1]  # rounding of the sums: end at the end
        self.window = window
        self.duration = float(self.knots[-1]) + window

    def _integrals(self, tau: FloatArray) -> tuple[FloatArray, ...]:
        """``(W, V, v, a)`` at times ``tau``, ``v`` being 0 before 0 and after the last knot."""
        T = float(self.knots[-1])
        k = np.clip(np.searchsorted(self.knots, tau, side="right") - 1, 0, len(self.knots) - 2)
        u = np.clip(tau, 0.0, T) - self.knots[k]
        a = self.accel[k]
        v = self.sd[k] + a * u
        V = self.V[k] + u * (self.sd[k] + u * a / 2)
        W = self.W[k] + u * (self.V[k] + u * (self.sd[k] / 2 + u * a / 6))
        after, before = tau > T, tau < 0.0
        W = np.where(after, self.W[-1] + self.V[-1] * (tau - T), W)
        V = np.where(after, self.V[-1], V)
        v, a = np.where(after, 0.0, v), np.where(after, 0.0, a)
        return tuple(np.where(before, 0.0, x) for x in (W, V, v, a))

    def __call__(self, t: FloatArray, order: int = 0) -> FloatArray:
        """``s`` (``order`` 0, [s]) or its ``order``-th time derivative (1–3) at local times
        ``t`` [s] (0 at this part's start)."""
        t = np.asarray(t, dtype=float)
        if self.window > 0:
            value = self._integrals(t)[order] - self._integrals(t - self.window)[order]
            value = value / self.window
        elif order < 3:
            value = self._integrals(t)[order + 1]
        else:
            value = np.zeros_like(t)
        value = value * self.scale
        return self.start + value if order == 0 else value


class Timing:
    """The time law of a whole move: its stop-to-stop parts one after the other, ``factor``
    times slower (a final uniform slow-down)."""

    def __init__(self, laws: list[TimeLaw], factor: float = 1.0) -> None:
        self.laws = laws
        self.offsets = np.concatenate([[0.0], np.cumsum([law.duration for law in laws])])
        self.factor = factor

    def __call__(self, t: Any, order: int = 0) -> FloatArray:
        """``s`` [s] or its ``order``-th derivative at the move's times ``t`` [s]."""
        t = np.atleast_1d(np.asarray(t, dtype=float)) / self.factor
        part = np.clip(np.searchsorted(self.offsets, t, side="right") - 1, 0, len(self.laws) - 1)
        out = np.empty(len(t))
        for i, law in enumerate(self.laws):
            sel = part == i
            if np.any(sel):
                out[sel] = law(t[sel] - self.offsets[i], order)
        return out / self.factor**order


def timed_samples(laws: list[TimeLaw], rate: float, rate_value: Any
                   ) -> tuple[FloatArray, FloatArray, list[tuple[int, int]]]:  # fmt: skip
    """Times ``t`` [s] and path coordinates ``s`` [s] of the timed move's IK samples, ``rate``
    [Hz] in each stop-to-stop part (at least :data:`MIN_SAMPLES` intervals; a part's last sample
    is the next one's first), and each part's first and last index; sized before allocating."""
    durations = np.array([law.duration for law in laws])
    total = float(durations.sum())
    counts = np.maximum(MIN_SAMPLES, np.ceil(durations * rate))
    fits = (f"a rate giving at most {MAX_SAMPLES} IK samples over the {total:.6g} s move: "
            f"≤ {max(MAX_SAMPLES - 1 - MIN_SAMPLES * len(laws), 1) / total:.6g} Hz")  # fmt: skip
    grid_size(float(counts.sum()) + 1, "IK samples of the timed move", "rate", rate_value, fits,
              MOVE_SAMPLE_BYTES)  # fmt: skip
    t, s, spans, offset, index = [np.zeros(1)], [np.array([laws[0].start])], [], 0.0, 0
    for law, n in zip(laws, counts.astype(int)):
        local = np.linspace(0.0, law.duration, n + 1)
        s_local = law(local)
        s_local[0], s_local[-1] = law.start, law.end
        spans.append((index, index + int(n)))
        t.append(offset + local[1:])
        s.append(s_local[1:])
        offset += law.duration
        index += int(n)
    return np.concatenate(t), np.concatenate(s), spans


def tangent(robot: Robot, q: FloatArray, piece: Piece) -> FloatArray:
    """``dq/ds`` [rad per s of nominal time] on a line piece at ``q`` [rad]: the joint velocity
    that moves the tip along it at the nominal rate (the Jacobian's least-squares solution)."""
    twist = np.concatenate([piece.p1 - piece.p0, piece.R0 @ piece.w]) / piece.nominal
    return np.asarray(np.linalg.lstsq(robot.jacobian(q), twist, rcond=None)[0], dtype=float)


def fit_move(robot: Robot, laws: list[TimeLaw], t: FloatArray, q: FloatArray,
             spans: list[tuple[int, int]],
             ends: list[tuple[Piece, Piece]]) -> Trajectory:  # fmt: skip
    """The joint trajectory through the timed samples: per stop-to-stop part, the cubic spline
    that starts and stops as the time law does (velocity 0; acceleration 0 with a jerk window,
    else ``dq/ds · s̈``), joined into one trajectory: C² (without a jerk window the acceleration
    steps where the tip stops at a sharp corner, as the time law's does)."""
    breaks, coefficients, offset = [np.zeros(1)], [], 0.0
    for law, (i, k), (first, last) in zip(laws, spans, ends):
        local = t[i : k + 1] - offset
        local[0], local[-1] = 0.0, law.duration
        accel = None
        if law.window == 0:  # the time law's acceleration steps at rest: q̈ = q_s s̈ there
            accel = (
                tangent(robot, q[i], first) * float(law(np.zeros(1), 2)[0]),
                tangent(robot, q[k], last) * float(law(np.full(1, law.duration), 2)[0]),
            )
        b, c = fit_at_rest(local, q[i : k + 1], accel)
        breaks.append(offset + b[1:])
        coefficients.append(c)
        offset += law.duration
    c = np.concatenate(coefficients)
    if not np.all(np.isfinite(c)):  # pragma: no cover - the samples are finite and spaced
        raise PlanningError("the joint spline of the timed move overflows double precision")
    return Trajectory.trusted(np.concatenate(breaks), c, "cartesian_move", robot.joint_names)
