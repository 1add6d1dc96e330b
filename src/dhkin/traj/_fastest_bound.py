"""A lower bound on the duration of any motion through joint waypoints within velocity,
acceleration and jerk limits: the certificate beside the fastest plan.

The bound is the sum over the segments of the largest, over the joints, of the least time the
joint needs for its own distance of the segment: at most ``v_max`` at every instant, and from rest
in the first segment, to rest in the last. :mod:`dhkin.traj.fastest` gives the proof.
"""

from __future__ import annotations

import numpy as np

from dhkin._validate import FloatArray

_BISECTIONS = 80
_BELOW = 1e-12
"""The closed-form least time is taken this fraction below, so that rounding never lifts the
bound above the true least time (it is kept only where ``F`` there is short of the distance)."""


def _phases(vmax: FloatArray, amax: FloatArray,
            jmax: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:  # fmt: skip
    """The pieces of ``F``: the end ``s1`` [s] of the jerk phase, the speed ``v1`` [rad/s] there,
    and the instant ``s_cap`` [s] the speed reaches ``v_max`` (inside the jerk phase where
    ``v_max ≤ v1``)."""
    s1 = amax / jmax
    v1 = amax * s1 / 2.0
    s_cap = np.where(vmax <= v1, np.sqrt(2.0 * vmax / jmax), s1 + (vmax - v1) / amax)
    return s1, v1, s_cap


def _reach(t: FloatArray, vmax: FloatArray, amax: FloatArray, jmax: FloatArray) -> FloatArray:
    """``F(t)`` [rad]: the most a joint can cover in ``t`` [s] from rest (see the module)."""
    s1, v1, s_cap = _phases(vmax, amax, jmax)

    def integral(u: FloatArray) -> FloatArray:  # ∫₀ᵘ r, u ≤ s_cap
        early = jmax * np.minimum(u, s1) ** 3 / 6.0
        late = np.maximum(u - s1, 0.0)
        return early + v1 * late + amax * late * late / 2.0

    u = np.minimum(t, s_cap)
    return integral(u) + vmax * np.maximum(t - s_cap, 0.0)


def _least_time(distance: FloatArray, vmax: FloatArray, amax: FloatArray, jmax: FloatArray,
                halves: int) -> FloatArray:  # fmt: skip
    """The least ``T`` [s] with ``halves · F(T / halves) ≥ distance`` (``halves`` 1 or 2), from
    below: ``F`` inverted in closed form on its three pieces (the jerk phase's cube, the
    acceleration phase's quadratic, the cruise's line), taken a little below (a relative
    :data:`_BELOW`) and kept only where ``F`` there is short of the distance; elsewhere (not
    expected: the limits near the float range, where the pieces overflow) the lower end of a
    bisection bracket."""
    target = distance / halves
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        s1, v1, s_cap = _phases(vmax, amax, jmax)
        f_jerk = jmax * np.minimum(s1, s_cap) ** 3 / 6.0  # F at the jerk phase's end (or s_cap)
        f_cap = _reach(s_cap, vmax, amax, jmax)  # F where the speed limit is reached
        rest = np.maximum(target - f_jerk, 0.0)  # beyond the jerk phase, before the cruise
        late = 2.0 * rest / (v1 + np.sqrt(v1 * v1 + 2.0 * amax * rest))  # A/2 x² + v1 x = rest
        t = np.where(target <= f_jerk, np.cbrt(6.0 * target / jmax),
                     np.where(target <= f_cap, s1 + late,
                              s_cap + (target - f_cap) / vmax))  # fmt: skip
        t = t * (1.0 - _BELOW)
        doubt = ~(_reach(t, vmax, amax, jmax) < target) & (target > 0)
    if np.any(doubt):
        t = np.where(doubt, _bisected(target, vmax, amax, jmax), t)
    return halves * np.where(target > 0, t, 0.0)


def _bisected(target: FloatArray, vmax: FloatArray, amax: FloatArray,
              jmax: FloatArray) -> FloatArray:  # fmt: skip
    """The lower end of a bisection bracket of the least ``T`` with ``F(T) ≥ target``."""
    lo = np.zeros_like(target)
    s_cap = amax / jmax + vmax / amax + np.sqrt(2.0 * vmax / jmax)  # beyond every phase
    hi = s_cap + target / vmax  # F(hi) ≥ v (hi − s_cap) ≥ target
    for _ in range(_BISECTIONS):
        mid = 0.5 * (lo + hi)
        short = _reach(mid, vmax, amax, jmax) < target
        lo = np.where(short, mid, lo)
        hi = np.where(short, hi, mid)
    return lo


def segment_bounds(w: FloatArray, vmax: FloatArray, amax: FloatArray,
                   jmax: FloatArray) -> FloatArray:  # fmt: skip
    """``(k − 1,)`` [s] the least duration of each segment between the waypoints ``w`` ``(k, n)``
    [rad] of any motion within the limits that starts and ends at rest (see the module)."""
    d = np.abs(np.diff(w, axis=0))  # (k − 1, n)
    # Limits near the float range (1e300 rad/s², say) overflow the phase arithmetic: an inf or
    # a NaN there only ever makes F look larger, so a least time checked against it stays below
    # the true one, and a joint whose bound is not finite counts 0 s (a bound still, if weak).
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        bound = d / vmax  # an inner segment: at most v at every instant
        k1 = len(d)
        if k1 == 1:
            bound[0] = _least_time(d[0], vmax, amax, jmax, 2)
        else:
            ends = _least_time(d[[0, -1]], vmax, amax, jmax, 1)  # both in one bisection
            bound[0] = np.maximum(bound[0], ends[0])
            bound[-1] = np.maximum(bound[-1], ends[1])
    bound = np.where(np.isfinite(bound), bound, 0.0)
    return np.asarray(bound.max(axis=1))


def lower_bound(w: FloatArray, vmax: FloatArray, amax: FloatArray, jmax: FloatArray) -> float:
    """[s] no motion through the waypoints ``w`` ``(k, n)`` [rad] within the velocity ``vmax``
    [rad/s], acceleration ``amax`` [rad/s²] and jerk ``jmax`` [rad/s³] limits, at rest at both
    ends, is shorter (the module gives the proof)."""
    return float(segment_bounds(w, vmax, amax, jmax).sum())
