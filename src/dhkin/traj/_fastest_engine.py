"""Ruckig as the segment engine of the fastest plan: one time-optimal, time-synchronised,
jerk-limited motion from one state to another per call, counted, with the per-joint shortest
durations it computes on the way, and the last segment as exact cubic pieces.

A joint's own shortest duration depends on its two boundary states alone (one degree of freedom:
the same number the synchronised plan reports for it), so a candidate is first judged by its
joints' own durations; only one that can shorten the plan is planned whole. Those single joints'
durations, most of the search's engine work, come from the compiled kernel
:mod:`dhkin.traj._nativejerk` (the time-optimal profile of one joint in closed form and quartic
roots, for states inside the feasible set; ruckig's own number to 1e-9 on every state the tests
draw; :meth:`SegmentEngine.joints`, :meth:`SegmentEngine.pair_joints` for a pair step's tables,
and inside the compiled steps of :mod:`dhkin.traj._nativechoice`), faster than ruckig's first
step and without its per-call conversions; a state it does not cover is planned by ruckig."""

from __future__ import annotations

from typing import Any

import numpy as np

from dhkin._validate import FloatArray
from dhkin.errors import NotBuiltError
from dhkin.limits import POSITION_TOL, JointLimits
from dhkin.tolerances import LIMIT_CHECK_RTOL

try:  # built at install
    from dhkin.traj._nativejerk import pair_durations, shortest_durations
except ImportError as exc:  # a source tree used without building it
    raise NotBuiltError("dhkin.traj._nativejerk") from exc

MERGE_TOL = 1e-12
"""[s] phase boundaries of different joints closer than this are merged into one breakpoint."""


class SegmentEngine:
    """Ruckig, one segment at a time, with a count of the plans made."""

    def __init__(self, limits: JointLimits) -> None:
        from ruckig import InputParameter, Result, Ruckig, RuckigError
        from ruckig import Trajectory as RuckigTrajectory

        self.refused: tuple[type[Exception], ...] = (RuckigError, RuntimeError, ValueError)

        n = limits.n_joints
        self.n = n
        self.otg = Ruckig(n)
        self.inp = InputParameter(n)
        assert limits.velocity is not None and limits.acceleration is not None
        assert limits.jerk is not None
        self.inp.max_velocity = limits.velocity.tolist()
        self.inp.max_acceleration = limits.acceleration.tolist()
        self.inp.max_jerk = limits.jerk.tolist()
        self.vmax = limits.velocity
        self._amax, self._jmax = limits.acceleration, limits.jerk
        self._limits3 = np.ascontiguousarray(np.stack([self.vmax, self._amax, self._jmax]))
        self._vmax_list = self.vmax.tolist()  # the range check's plain floats
        # the velocity check's: inside the exact check's rounding tolerance
        self._vmax_check = (self.vmax * (1.0 + LIMIT_CHECK_RTOL / 4)).tolist()
        self.out = RuckigTrajectory(n)
        self.ok = (Result.Working, Result.Finished)
        self.count = 0
        self.joint_count = 0
        self._classes = (Ruckig, InputParameter, RuckigTrajectory)
        self._batches: dict[int, tuple[Any, Any, Any]] = {}  # by size: joints planned apart
        self._joints = []  # one single-joint planner per joint, with that joint's limits
        for j in range(n):
            inp = InputParameter(1)
            inp.max_velocity = [float(limits.velocity[j])]
            inp.max_acceleration = [float(limits.acceleration[j])]
            inp.max_jerk = [float(limits.jerk[j])]
            self._joints.append((Ruckig(1), inp, RuckigTrajectory(1)))
        self.range: tuple[FloatArray, FloatArray] | None = None
        if limits.lower is not None and limits.upper is not None:
            margin = POSITION_TOL / 4  # inside the exact check's tolerance
            self.range = (limits.lower - margin, limits.upper + margin)
            self._range_lists = (self.range[0].tolist(), self.range[1].tolist())

    def plan(self, q0: FloatArray, v0: FloatArray, a0: FloatArray,
             q1: FloatArray, v1: FloatArray, a1: FloatArray) -> float:  # fmt: skip
        """Duration [s] of the segment (``inf`` if ruckig finds none); leaves it in ``out``."""
        return self.plan_lists(q0.tolist(), v0.tolist(), a0.tolist(), q1.tolist(), v1.tolist(),
                               a1.tolist())  # fmt: skip

    def plan_lists(self, q0: list[float], v0: list[float], a0: list[float],
                   q1: list[float], v1: list[float], a1: list[float]) -> float:  # fmt: skip
        """:meth:`plan` from lists (what ruckig takes)."""
        inp = self.inp
        inp.current_position, inp.current_velocity, inp.current_acceleration = q0, v0, a0
        inp.target_position, inp.target_velocity, inp.target_acceleration = q1, v1, a1
        self.count += 1
        try:
            result = self.otg.calculate(inp, self.out)
        except self.refused:  # ruckig raises on input it cannot plan
            return np.inf
        return float(self.out.duration) if result in self.ok else np.inf

    def _ruckig_joint(self, j: int, q0: float, v0: float, a0: float, q1: float, v1: float,
                      a1: float) -> float:  # fmt: skip
        """[s] joint ``j``'s own shortest duration from ``(q0, v0, a0)`` to ``(q1, v1, a1)``
        [rad, rad/s, rad/s²] by ruckig, the other joints ignored (``inf`` if ruckig finds none;
        not counted: :meth:`joints` counts every row)."""
        otg, inp, out = self._joints[j]
        inp.current_position, inp.current_velocity, inp.current_acceleration = [q0], [v0], [a0]
        inp.target_position, inp.target_velocity, inp.target_acceleration = [q1], [v1], [a1]
        try:
            result = otg.calculate(inp, out)
        except self.refused:
            return np.inf
        return float(out.duration) if result in self.ok else np.inf

    def joints(self, js: np.ndarray, q0: FloatArray, v0: FloatArray, a0: FloatArray,
               q1: FloatArray, v1: FloatArray, a1: FloatArray) -> FloatArray:  # fmt: skip
        """``(m,)`` [s] the own shortest duration of joint ``js[i]``
        from ``(q0, v0, a0)[i]`` to ``(q1, v1, a1)[i]``, in one call of the compiled kernel;
        the rows it does not cover (a state outside the feasible set) in one unsynchronised
        ruckig call (each a degree of freedom of its own; ruckig's first step alone)."""
        m = len(js)
        if m == 0:
            return np.empty(0)
        self.joint_count += m
        out = np.empty(m)
        p0, u0, b0, p1, u1, b1 = (np.ascontiguousarray(x, dtype=float)
                                  for x in (q0, v0, a0, q1, v1, a1))  # fmt: skip
        shortest_durations(p0, u0, b0, p1, u1, b1, self.vmax[js], self._amax[js],
                           self._jmax[js], out)  # fmt: skip
        missed = np.flatnonzero(np.isnan(out))
        if len(missed):
            out[missed] = self.ruckig_joints(js[missed], p0[missed], u0[missed], b0[missed],
                                              p1[missed], u1[missed], b1[missed])  # fmt: skip
        return out

    def pair_joints(self, q: FloatArray, ends: FloatArray, V1: FloatArray, A1: FloatArray,
                    V2: FloatArray, A2: FloatArray, need: np.ndarray, first: FloatArray,
                    middle: FloatArray, last: FloatArray) -> None:  # fmt: skip
        """A pair step's tables (:func:`dhkin.traj._fastest_pairs._tables`) for the joints
        ``need`` ``(3, n)`` marks (one row per part: first, middle, last), written in place in
        one call of the compiled kernel: ``first[j, c]`` [s] joint ``j``'s own shortest
        duration from ``(q[0], ends[0], ends[1])`` to ``(q[1], V1[c], A1[c])``,
        ``middle[j, a, b]`` from ``(q[1], V1[a], A1[a])`` to ``(q[2], V2[b], A2[b])``,
        ``last[j, b]`` from ``(q[2], V2[b], A2[b])`` to ``(q[3], ends[2], ends[3])`` (``q``
        ``(4, n)`` [rad], ``ends`` ``(4, n)`` the fixed velocities [rad/s] and accelerations
        [rad/s²] at the first via and the last, the grid states ``(c, n)``); the rows the
        kernel does not cover by ruckig (:meth:`joints`' rule). The other joints' rows are left
        as they were."""
        self.joint_count += pair_durations(q, ends, V1, A1, V2, A2, need.view(np.uint8),
                                           self._limits3, first, middle, last)  # fmt: skip
        if not (np.isnan(first).any() or np.isnan(middle).any() or np.isnan(last).any()):
            return
        marks = need.astype(bool)
        js, c = np.nonzero(np.isnan(first) & marks[0][:, None])
        if len(js):
            first[js, c] = self.ruckig_joints(js, q[0, js], ends[0, js], ends[1, js], q[1, js],
                                              V1[c, js], A1[c, js])  # fmt: skip
        js, a, b = np.nonzero(np.isnan(middle) & marks[1][:, None, None])
        if len(js):
            middle[js, a, b] = self.ruckig_joints(js, q[1, js], V1[a, js], A1[a, js], q[2, js],
                                                  V2[b, js], A2[b, js])  # fmt: skip
        js, b = np.nonzero(np.isnan(last) & marks[2][:, None])
        if len(js):
            last[js, b] = self.ruckig_joints(js, q[2, js], V2[b, js], A2[b, js], q[3, js],
                                             ends[2, js], ends[3, js])  # fmt: skip

    def ruckig_joints(self, js: np.ndarray, q0: FloatArray, v0: FloatArray, a0: FloatArray,
                       q1: FloatArray, v1: FloatArray, a1: FloatArray) -> FloatArray:  # fmt: skip
        """:meth:`joints` by ruckig alone, for the rows the kernel does not cover (not counted:
        :meth:`joints`, and the compiled steps' callers, count every row)."""
        m = len(js)
        if m not in self._batches:
            from ruckig import Synchronization

            Ruckig, InputParameter, RuckigTrajectory = self._classes
            inp = InputParameter(m)
            inp.synchronization = Synchronization.No
            self._batches[m] = (Ruckig(m), inp, RuckigTrajectory(m))
        otg, inp, out = self._batches[m]
        inp.max_velocity = self.vmax[js].tolist()
        inp.max_acceleration = self._amax[js].tolist()
        inp.max_jerk = self._jmax[js].tolist()
        inp.current_position, inp.current_velocity = q0.tolist(), v0.tolist()
        inp.current_acceleration, inp.target_position = a0.tolist(), q1.tolist()
        inp.target_velocity, inp.target_acceleration = v1.tolist(), a1.tolist()
        try:
            result = otg.calculate(inp, out)
        except self.refused:
            result = None
        if result in self.ok:
            return np.array(out.independent_min_durations)
        # one at a time: ruckig refused the batch for one of them
        rows = zip(js.tolist(), q0.tolist(), v0.tolist(), a0.tolist(), q1.tolist(), v1.tolist(),
                   a1.tolist(), strict=True)  # fmt: skip
        return np.array([self._ruckig_joint(*row) for row in rows])

    def leaves_range(self, q0: list[float], q1: list[float]) -> bool:
        """Whether the last planned segment, from ``q0`` to ``q1`` [rad], leaves the position
        range anywhere. A joint within ``v_max`` of both ends stays below
        ``(q0 + q1 + v_max T) / 2`` and above ``(q0 + q1 − v_max T) / 2``; the joints this does
        not clear are checked exactly, phase by phase, at the roots of their velocity (ruckig's
        own position extrema miss some)."""
        if self.range is None:
            return False
        lower, upper = self.range
        duration = float(self.out.duration)
        # plain floats: the same arithmetic as numpy's, without its per-call cost on six joints
        near = [dof for dof, (a, b, v, lo, hi) in enumerate(zip(q0, q1, self._vmax_list,
                                                                 *self._range_lists, strict=True))
                if (a + b + v * duration) / 2 > hi or (a + b - v * duration) / 2 < lo]  # fmt: skip
        if not near:
            return False
        profiles = self.out.profiles[0]
        for dof in near:
            profile = profiles[dof]
            lo, hi = float(lower[dof]), float(upper[dof])
            brake = profile.brake
            parts = ((brake, 2), (profile, 7)) if brake.duration > 0 else ((profile, 7),)
            for part, count in parts:
                ts, ps, vs, As, js = part.t, part.p, part.v, part.a, part.j  # each read: a list
                for i in range(count):
                    t = ts[i]
                    if t <= 0:
                        continue
                    p, v, a, j = ps[i], vs[i], As[i], js[i]
                    ends = [0.0, t]
                    if j != 0:  # v + a τ + j τ² / 2 = 0
                        disc = a * a - 2 * j * v
                        if disc >= 0:
                            root = disc**0.5
                            ends += [(-a + root) / j, (-a - root) / j]
                    elif a != 0:
                        ends.append(-v / a)
                    for tau in ends:
                        if 0.0 <= tau <= t:
                            q = p + tau * (v + tau * (a / 2 + tau * j / 6))
                            if q < lo or q > hi:
                                return True
            if not lo <= profile.pf <= hi:
                return True
        return False

    def exceeds_velocity(self) -> bool:
        """Whether the last planned segment passes a joint's velocity limit anywhere (beyond the
        exact check's rounding tolerance). Ruckig's time-synchronised profiles can: a joint
        stretched to a longer duration may run a phase at less than its jerk limit, and from a
        via state on the edge of its feasible set (``|v| + a²/(2 j_max) = v_max``) the lower
        jerk carries its velocity past ``v_max`` before its acceleration turns (0.4 % measured).
        Checked exactly, phase by phase: the velocity at each phase's ends and where its
        acceleration crosses zero, for the phases that last (ruckig leaves an unused brake
        phase's numbers from an earlier plan), and at the segment's end."""
        profiles = self.out.profiles[0]
        for dof, limit in enumerate(self._vmax_check):
            profile = profiles[dof]
            brake = profile.brake
            parts = ((brake, 2), (profile, 7)) if brake.duration > 0 else ((profile, 7),)
            for part, count in parts:
                ts, vs, As, js = part.t, part.v, part.a, part.j  # each read: a list
                for i in range(count):
                    t = ts[i]
                    if t <= 0:
                        continue
                    v, j, a = vs[i], js[i], As[i]
                    # v + a τ + j τ² / 2 at the phase's end and where a = 0
                    end = v + t * (a + t * j / 2.0)
                    if v > limit or v < -limit or end > limit or end < -limit:
                        return True
                    if j != 0 and 0.0 < -a / j < t:
                        peak = v - a * a / (2.0 * j)
                        if peak > limit or peak < -limit:
                            return True
            if not -limit <= profile.vf <= limit:
                return True
        return False

    def fails_check(self, q0: list[float], q1: list[float]) -> bool:
        """Whether the last planned segment, from ``q0`` to ``q1`` [rad], would fail the plan's
        exact check: it leaves the position range (:meth:`leaves_range`) or passes a velocity
        limit (:meth:`exceeds_velocity`). The search keeps no such segment."""
        return self.leaves_range(q0, q1) or self.exceeds_velocity()

    def joint_durations(self) -> FloatArray:
        """``(n,)`` [s] each joint's own shortest duration for the last planned segment (its
        boundary states alone, the others ignored); the segment lasts at least their maximum."""
        return np.array(self.out.independent_min_durations)

    def pieces(self) -> tuple[FloatArray, FloatArray]:
        """The last planned segment as merged cubic pieces: local breakpoints ``(p + 1,)`` from 0
        and coefficients ``(p, 4, n)`` (position, velocity, acceleration / 2, jerk / 6)."""
        duration = float(self.out.duration)
        phases = []  # per joint: (starts, durations, p, v, a, j)
        for profile in self.out.profiles[0]:
            t, p, v, a, j = [], [], [], [], []
            brake = profile.brake
            # the brake's (at most 2) phases come first, then the profile's 7; empty ones dropped
            for part, count in ((brake, 2 if brake.duration > 0 else 0), (profile, 7)):
                for i in range(count):
                    if part.t[i] > 0:
                        t.append(part.t[i])
                        p.append(part.p[i])
                        v.append(part.v[i])
                        a.append(part.a[i])
                        j.append(part.j[i])
            lengths = np.array(t, dtype=float)
            starts = np.concatenate([[0.0], np.cumsum(lengths)[:-1]])
            if lengths.sum() < duration - MERGE_TOL:  # at rest (or coasting) after its motion
                starts = np.append(starts, lengths.sum())
                p.append(profile.pf)
                v.append(profile.vf)
                a.append(profile.af)
                j.append(0.0)
            phases.append((starts, np.array(p), np.array(v), np.array(a), np.array(j)))
        cuts = np.unique(np.concatenate([ph[0] for ph in phases] + [[duration]]))
        keep = np.concatenate([[True], np.diff(cuts) > MERGE_TOL])
        cuts = cuts[keep]
        cuts[-1] = duration
        if len(cuts) < 2:
            cuts = np.array([0.0, duration])
        mid = 0.5 * (cuts[1:] + cuts[:-1])
        c = np.zeros((len(cuts) - 1, 4, self.n))
        for dof, (starts, p0, v0, a0, j0) in enumerate(phases):
            k = np.clip(np.searchsorted(starts, mid, side="right") - 1, 0, len(starts) - 1)
            tau = cuts[:-1] - starts[k]
            jj, aa = j0[k], a0[k]
            c[:, 0, dof] = p0[k] + v0[k] * tau + aa * tau**2 / 2 + jj * tau**3 / 6
            c[:, 1, dof] = v0[k] + aa * tau + jj * tau**2 / 2
            c[:, 2, dof] = (aa + jj * tau) / 2
            c[:, 3, dof] = jj / 6
        return cuts, c
