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


def _reach(t: FloatArray, vmax: FloatArray, amax: FloatArray, jmax: FloatArray) -> FloatArray:
    """``F(t)`` [rad]: the most a joint can cover in ``t`` [s] from rest (see the module)."""
    s1 = amax / jmax  # end of the jerk phase
    v1 = amax * s1 / 2.0  # speed there
    # the instant r reaches v
    s_cap = np.where(vmax <= v1, np.sqrt(2.0 * vmax / jmax), s1 + (vmax - v1) / amax)

    def integral(u: FloatArray) -> FloatArray:  # ∫₀ᵘ r, u ≤ s_cap
        early = jmax * np.minimum(u, s1) ** 3 / 6.0
        late = np.maximum(u - s1, 0.0)
        return early + v1 * late + amax * late * late / 2.0

    u = np.minimum(t, s_cap)
    return integral(u) + vmax * np.maximum(t - s_cap, 0.0)


def _least_time(distance: FloatArray, vmax: FloatArray, amax: FloatArray, jmax: FloatArray,
                halves: int) -> FloatArray:  # fmt: skip
    """The least ``T`` [s] with ``halves · F(T / halves) ≥ distance`` (``halves`` 1 or 2), from
    below: the lower end of a bisection bracket."""
    target = distance / halves
    lo = np.zeros_like(distance)
    s_cap = amax / jmax + vmax / amax + np.sqrt(2.0 * vmax / jmax)  # beyond every phase
    hi = s_cap + target / vmax  # F(hi) ≥ v (hi − s_cap) ≥ target
    for _ in range(_BISECTIONS):
        mid = 0.5 * (lo + hi)
        short = _reach(mid, vmax, amax, jmax) < target
        lo = np.where(short, mid, lo)
        hi = np.where(short, hi, mid)
    return halves * lo


def segment_bounds(w: FloatArray, vmax: FloatArray, amax: FloatArray,
                   jmax: FloatArray) -> FloatArray:  # fmt: skip
    """``(k − 1,)`` [s] the least duration of each segment between the waypoints ``w`` ``(k, n)``
    [rad] of any motion within the limits that starts and ends at rest (see the module)."""
    d = np.abs(np.diff(w, axis=0))  # (k − 1, n)
    # Limits near the float range (1e300 rad/s², say) overflow the phase arithmetic: an inf or
    # a NaN there only ever makes F look larger, so the bisection stays below the true least
    # time, and a joint whose bound is not finite counts 0 s (a bound still, if a weak one).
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
