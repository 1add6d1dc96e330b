"""Closed-form inverse kinematics of any 6R arm: every real solution, up to 16.

The method is Raghavan and Roth's (1993), in the eigenvalue form of Manocha and Canny (1994),
on the loop of rotations the chain closes into for a tip pose (:mod:`dhkin.ik._loop`): two
joints are eliminated linearly, a third gives the ``24 × 24`` generalised eigenvalue problem of
a quadratic ``12 × 12`` matrix polynomial, two more are read from each eigenvector and the last
from the loop (:mod:`dhkin.ik._resultant`). Nothing is searched: the equations' coefficients are
computed exactly for the pose and every real eigenvalue is a candidate.

Which joint the eigenvalue problem is in, and where the loop is cut, is chosen when the solver
is built, measured on the arm itself: each of the twelve readings of the loop
(:class:`~dhkin.ik._loop.Formulation`) solves a few reachable poses (forward kinematics of
seeded random joint vectors), and the readings are ranked by how many of those poses they solve
completely (the joint vector the pose was made from among the rows, as many rows as the best
reading finds) and then by the conditioning of their linear elimination. A pose is solved by
the best reading, and by the second best too, their rows merged, unless the first is complete
on its own: every real eigenvalue simple, with a clean eigenvector, none of the complex ones
near the real axis, every candidate a row of its own, an even number of them (complex roots
come in pairs) and every row's Jacobian well conditioned
(:data:`~dhkin.ik._general_readings._CONDITIONED`). A special arm (zero lengths, right-angle or
parallel axes) can make one reading degenerate (a singular matrix polynomial, coinciding
eigenvalues) where another is not; near a singular configuration the readings find different
points of a continuum of solutions (the readings' solve: :mod:`dhkin.ik._general_readings`). Of
2000 random poses of each test arm, 99.9 % (the CRX) to 100 % are left to the first reading.

The first reading is solved by a compiled kernel (``src/dhkin/ik/_general.h``, in tens of
microseconds): the same equations, with the roots in θ2 found from the determinant of the
matrix polynomial (its harmonics, sampled exactly, and their 16 roots by the Aberth iteration;
where they crowd on an arc, found again on the determinant itself) instead of LAPACK's QZ,
and the same test of completeness; a pose it cannot vouch for (of 2000 random poses, none to
0.05 % on the random test arms and the Jaco, 0.1 % on the CRX) is solved by the numpy code
below, with as many readings as it needs.

Every candidate row is polished by a few Gauss–Newton steps on the chain's forward kinematics
and kept only if it then reaches the pose to ``POSITION_TOL`` (1e-9, [m] and [rad] entries of
the transform); rows equal to ``DUPLICATE_TOL`` are merged. Each is expanded to its 2π variants
within the limits, as the other families do. A row whose Jacobian's smallest singular value is
below ``sing_tol`` (relative to the arm's length for the linear part) is flagged
``UNCLASSIFIED_SINGULAR``.
A reading whose matrix polynomial is singular at the pose itself (its determinant vanishes for
every x: the six equations are dependent there, at some poses of special arms made of 0, ±90°
and 180° joint angles) solves two poses a little away from it instead (1e-4 and 1e-3, in
[rad] and lengths relative to the arm) and polishes their rows onto the pose. At a singular
pose the solutions may form a continuum (not isolated roots), of which the rows are a few
points (so there may be more than 16): a seed, polished onto the pose, is added as a row when
it reaches it and is none of them (flagged when singular).

The branch index of a row of :meth:`GeneralIK.solutions` is its rank in the pose's canonical rows
(angles in (−π, π], sorted). Along a batch (:meth:`GeneralIK.batch`) the index follows the
solutions instead: the first pose's rows are ordered by their distance to the seed, and each
next pose's rows take the slots of the previous pose's rows they are nearest to, so that on a
path of nearby poses a slot stays on one solution (a slot is invalid where its solution has
ceased to exist).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, NoReturn

import numpy as np

from dhkin._validate import FloatArray, joint_vector
from dhkin._validate import transform as check_transform
from dhkin.errors import (
    UnsupportedKind,
    UnsupportedRobotError,
)
from dhkin.geometry import wrap_angle
from dhkin.ik._axes_family import AxesIK, joint_range
from dhkin.ik._general_readings import _NEAR, _NUDGED_STEPS, Readings
from dhkin.ik._loop import Chain, Formulation, polish
from dhkin.ik.base import (
    _MAX_ROWS,
    K,
    _kernel_array,
    check_tolerances,
    require_batch_memory,
)
from dhkin.ik.classify import Classification
from dhkin.ik.results import UNCLASSIFIED_SINGULAR, IKBatch, IKSolutions
from dhkin.tolerances import (
    IK_LIMIT_TOL,
    IK_SING_TOL,
    ROTATION_ATOL,
)

#: at most this many real solutions (the degree of the problem)
MAX_SOLUTIONS = 16
_READINGS = 2  # readings a pose is solved by
_TURN = 2.0 * np.pi
_RANKED: dict[bytes, tuple[Formulation, ...]] = {}  # the readings' ranking of each geometry
_RANKED_MAX = 64  # geometries kept (the oldest one goes first)


@dataclass(frozen=True)
class GeneralIKSolutions(IKSolutions):
    """:class:`~dhkin.ik.results.IKSolutions` of a general 6R arm: ``branch`` is the row's
    rank among the pose's canonical solutions, named ``"solution k"``."""

    @property
    def branch_names(self) -> tuple[str, ...]:
        """``"solution 0"``, ``"solution 1"``, …, one per row."""
        return tuple(f"solution {int(b)}" for b in self.branch)


class GeneralIK(AxesIK, Readings):
    """The closed-form solver of any serial 6R arm (see the module docstring).

    Same methods and results as its siblings on :class:`~dhkin.ik.base.ClosedFormIK`
    (``all``, ``solutions``, ``nearest``, ``batch``); :meth:`batch` gives up to
    :data:`MAX_SOLUTIONS` rows per pose. Build it with :meth:`from_model`, :meth:`from_table`
    or from a robot.

    Args:
        classification: the outcome of :func:`~dhkin.ik.classify.classify` for the chain (any
            family: the method needs none).
        lower, upper: joint limits [rad], ``(6,)``, finite, ``lower <= upper``.
        name: the robot's name, for messages.
        sing_tol: [unitless] a row is flagged ``UNCLASSIFIED_SINGULAR`` when the smallest
            singular value of its Jacobian (linear rows divided by the arm's length) is below it.
        limit_tol: [rad] how far beyond a limit a row still counts as within it (it is then
            clipped onto the limit).

    Raises:
        InvalidInputError: a tolerance is not a finite number ≥ 0, or the limits are not finite
            with ``lower <= upper``.
    """

    _seed_joints = (0, 5)

    def __init__(
        self,
        classification: Classification,
        lower: Any,
        upper: Any,
        name: str = "robot",
        sing_tol: float = IK_SING_TOL,
        limit_tol: float = IK_LIMIT_TOL,
    ) -> None:
        check_tolerances(sing_tol=sing_tol, limit_tol=limit_tol)
        lo, hi = joint_range(lower, upper)
        self.table = None
        self.name = name
        self.twist_tol = 0.0
        self.twist_deviation = 0.0  # the model itself: nothing idealised
        self.classification = classification
        self.lower, self.upper = lo, hi
        self.sing_tol = float(sing_tol)
        self.limit_tol = float(limit_tol)
        g = classification.geometry
        self.chain = Chain.from_axes(g.axes, g.points, g.T_base_tip0)
        # the ranking depends on the chain's geometry alone: robots that differ in their limits,
        # or copies with a tool or a base, measure it once
        key = np.concatenate([np.ravel(g.axes), np.ravel(g.points), np.ravel(g.T_base_tip0),
                              [self.sing_tol]]).tobytes()  # fmt: skip
        readings = _RANKED.get(key)
        if readings is None:
            readings = self._rank_readings()
            if len(_RANKED) >= _RANKED_MAX:
                _RANKED.pop(next(iter(_RANKED)))
            _RANKED[key] = readings
        self.readings = readings
        # the first two readings and the limits as the compiled kernel takes them (_general.h)
        C = np.ascontiguousarray(self.chain.C)
        limits = (ROTATION_ATOL, np.ascontiguousarray(lo), np.ascontiguousarray(hi),
                  self.limit_tol, self.sing_tol)  # fmt: skip
        self._kernel_args: tuple[tuple[Any, ...], ...] = tuple(
            (C, self.chain.scale, np.array(form.joints, dtype=np.int64), form.backwards, *limits)
            for form in readings[:_READINGS]
        )

    def _pose_and_seed(self, T: Any, q_seed: Any) -> tuple[FloatArray, FloatArray | None]:
        pose = np.asarray(check_transform(T, "T"), dtype=np.float64)
        if q_seed is None:
            return pose, None
        return pose, joint_vector(q_seed, 6, "q_seed", batch=False)

    def _compiled(self, T: FloatArray) -> Any:
        """What the compiled kernel makes of ``T``: ``(rows, bounds, placed, alone)`` or an
        int (see ``_native.general_rows``).

        The kernel solves the first reading (``_general.h``: the same equations, its roots in
        θ2 from the determinant's harmonics) and says whether its candidates are certain and
        whether the reading is complete on its own by :meth:`_collect`'s criteria (a lower
        bound of each row's smallest singular value for the conditioning). Complete: its rows;
        ``placed`` is them within the limits when each has one 2π variant there and none is
        singular (``UNCLASSIFIED_SINGULAR``). Certain but not complete (an odd count, a bound
        at :data:`~dhkin.ik._general_readings._CONDITIONED` exactly): the second reading's rows
        are merged in, as :meth:`_canonical` merges them, when its candidates are certain too
        (``alone`` False).
        Anything else is an int (why not), and the pose is numpy's."""
        first = self._reading(0, T)
        if not isinstance(first, tuple) or first[3]:
            return first
        return self._merged(T, first[0], first[1])

    def _merged(self, T: FloatArray, first: FloatArray, first_bound: FloatArray) -> Any:
        """The first reading's certain rows ``first`` of ``T`` (and their bounds) merged with
        the second reading's, as :meth:`_compiled` gives them, or the second reading's reason
        (an int) when its candidates are not certain."""
        second = self._reading(1, T)
        if not isinstance(second, tuple):
            return second
        rows, bound = list(first), list(first_bound)
        for row, b in zip(second[0], second[1]):
            if not rows or np.abs(wrap_angle(np.array(rows) - row)).max(axis=1).min() >= _NEAR:
                rows.append(row)
                bound.append(b)
        order = sorted(range(len(rows)), key=lambda i: tuple(rows[i]))
        merged = np.array([rows[i] for i in order]).reshape(-1, 6)
        return merged, np.array([bound[i] for i in order]), None, False

    def _solve_pose(self, T: FloatArray, seed: FloatArray | None,
                    fast: Any = None) -> tuple[FloatArray, np.ndarray]:  # fmt: skip
        """The canonical rows of ``T`` and their flags: the compiled kernel's (``fast``, its
        answer when already asked, see :meth:`_compiled`), else :meth:`_canonical`'s."""
        if not self._within_reach(T):
            return np.empty((0, 6)), np.empty(0, dtype=np.uint8)
        if fast is None:
            fast = self._compiled(T)
        if isinstance(fast, tuple):
            rows, bound, _, alone = fast
            return self._kernel_rows(rows, bound, alone, T, seed)
        rows, _ = self._canonical(T, self.readings[:_READINGS])
        flags = np.where(self._singular(rows), UNCLASSIFIED_SINGULAR, 0).astype(np.uint8)
        return self._with_seed(rows, flags, T, seed)

    def _reading(self, k: int, T: FloatArray) -> Any:
        """``_native.general_rows`` of reading ``k`` (0 or 1) at ``T``."""
        C, scale, joints, backwards, ortho, lo, hi, limit_tol, sing_tol = self._kernel_args[k]
        return K.general_rows(C, scale, joints, backwards, ortho, lo, hi, limit_tol, sing_tol,
                              _kernel_array(T))  # fmt: skip

    def _within_reach(self, T: FloatArray) -> bool:
        """Whether the tip position of ``T`` is no farther from the first joint's axis point
        than the chain's length (the sum of the distances from one axis point to the next and
        to the tip bounds every reach): a pose beyond it has no row, and is not solved (its
        equations would overflow for a pose at 1e300 m)."""
        reach = math.hypot(*(T[:3, 3] - self.chain.C[0][:3, 3]))  # no overflow at 1e300
        return reach <= self.chain.scale * (1.0 + 1e-9)

    def _kernel_rows(self, rows: FloatArray, bound: FloatArray, alone: bool, T: FloatArray,
                     seed: FloatArray | None) -> tuple[FloatArray, np.ndarray]:  # fmt: skip
        """The kernel's ``rows`` of ``T`` and their flags (from their singular-value bounds
        ``bound`` where those settle them), with the seed's row where it adds one (not when
        the first reading was complete ``alone``: then every solution is a row, isolated)."""
        if (bound >= self.sing_tol).all():  # the bound settles every row's flag
            flags = np.zeros(len(rows), dtype=np.uint8)
        else:
            flags = np.where(self._singular(rows), UNCLASSIFIED_SINGULAR, 0).astype(np.uint8)
        return (rows, flags) if alone else self._with_seed(rows, flags, T, seed)

    def _with_seed(self, rows: FloatArray, flags: np.ndarray, T: FloatArray,
                   seed: FloatArray | None) -> tuple[FloatArray, np.ndarray]:  # fmt: skip
        """``rows`` and ``flags`` of ``T`` with the row ``seed`` polishes onto, if it is none
        of them."""
        if seed is not None:
            # at a singular pose the solutions may form a continuum, of which the rows are a
            # few points: the seed polished onto the pose is its own (elsewhere it polishes
            # onto a row, or does not reach the pose, and adds nothing)
            q = polish(self.chain, seed, T, steps=_NUDGED_STEPS)
            listed = list(rows)
            if q is not None:
                self._keep(listed, q, T)
            if len(listed) > len(rows):
                rows = np.vstack([rows, listed[-1]])
                flag = UNCLASSIFIED_SINGULAR if self._singular(listed[-1][None])[0] else 0
                flags = np.append(flags, np.uint8(flag))
        return rows, flags

    def _all_variants(self, rows: FloatArray) -> list[FloatArray | None]:
        """:meth:`_variants` of each of ``rows`` ``(m, 6)``: a row with one in-limit variant
        per joint (the usual case) is placed without a grid."""
        lo = self.lower - self.limit_tol
        hi = self.upper + self.limit_tol
        first = np.ceil((lo - rows) / _TURN)
        last = np.floor((hi - rows) / _TURN)
        single = (first == last).all(axis=1)
        placed = np.clip(rows + _TURN * first, self.lower, self.upper)
        return [placed[i][None] if single[i] else self._variants(rows[i])
                for i in range(len(rows))]  # fmt: skip

    def _variants(self, row: FloatArray) -> FloatArray | None:
        """The in-limit 2π variants of ``row`` ``(m, 6)`` (ascending), or None (none)."""
        choices = []
        for j in range(6):
            lo, hi = self.lower[j] - self.limit_tol, self.upper[j] + self.limit_tol
            k = np.arange(np.ceil((lo - row[j]) / _TURN), np.floor((hi - row[j]) / _TURN) + 1)
            values = np.clip(row[j] + _TURN * k, self.lower[j], self.upper[j])
            if len(values) == 0:
                return None
            choices.append(values)
        count = int(np.prod([len(c) for c in choices]))
        if count > _MAX_ROWS:
            self._fail(-1, None)
        grids = np.meshgrid(*choices, indexing="ij")
        return np.stack([g.ravel() for g in grids], axis=1)

    def _fail(self, status: int, T: Any) -> NoReturn:
        raise UnsupportedRobotError(
            self._robot_name,
            UnsupportedKind.TOO_MANY_VARIANTS,
            f"the joint ranges give more than {_MAX_ROWS} in-limit 2π variants of this pose; "
            "narrow the ranges or use ik_batch (one row per solution)",
        )

    def solutions(self, T: Any, q_seed: Any = None) -> GeneralIKSolutions:
        """Every in-limit joint vector reaching ``T`` [m] (see :class:`IKSolutions`; the seed
        ``q_seed`` [rad], polished onto the pose, is added when it is no row: a point of a
        continuum of solutions at a singular pose).

        Raises:
            InvalidInputError: ``T`` is not a finite rigid 4×4 transform of real numbers, or
                ``q_seed`` is not a finite real ``(6,)`` vector.
            UnsupportedRobotError: the joint ranges give more than 2²⁰ rows for this pose.
            UnreachableError: ``reason`` ``"not_converged"``: LAPACK converged on no reading of
                the pose (nor on the nearby poses): no row list can be trusted.
        """
        fast = self._fast(T)
        placed = _placed(fast, q_seed)
        if placed is not None:
            n = len(placed)
            return GeneralIKSolutions(placed, *_plain_labels(n), n)
        return self._solutions(T, q_seed, fast)

    def _fast(self, T: Any) -> Any:
        """:meth:`_compiled` of ``T`` when it is a 4 × 4 float64 array (the kernel checks the
        pose: when it is not a finite rigid transform, :meth:`_solutions`' full check says why
        not), else None."""
        if type(T) is np.ndarray and T.shape == (4, 4) and T.dtype == np.float64:
            fast = self._compiled(T)
            return None if fast == K.GN_NOT_RIGID else fast
        return None

    def _solutions(self, T: Any, q_seed: Any, fast: Any) -> GeneralIKSolutions:
        """:meth:`solutions` of ``T`` and ``q_seed``, the kernel's answer ``fast`` given."""
        pose, seed = self._pose_and_seed(T, q_seed)
        rows, flags = self._solve_pose(pose, seed, fast)
        q_out, b_out, f_out = [], [], []
        for b, (flag, v) in enumerate(zip(flags, self._all_variants(rows))):
            if v is None:
                continue
            q_out.append(v)
            b_out.append(np.full(len(v), b, dtype=np.int64))
            f_out.append(np.full(len(v), flag, dtype=np.uint8))
        if q_out:
            q = np.vstack(q_out)
            branch, fl = np.concatenate(b_out), np.concatenate(f_out)
        else:
            q, branch, fl = np.empty((0, 6)), np.empty(0, np.int64), np.empty(0, np.uint8)
        return GeneralIKSolutions(q, branch, fl, len(rows))

    def all(self, T: Any, q_seed: Any = None) -> FloatArray:
        """``(k, 6)`` joint vectors [rad]: :meth:`solutions` of ``T`` and ``q_seed`` without
        the labels."""
        fast = self._fast(T)
        placed = _placed(fast, q_seed)
        if placed is not None:
            return placed  # a new array, the kernel's
        return np.array(self._solutions(T, q_seed, fast).q)

    def branch_name(self, q: Any, branch: int) -> str:
        """``"solution k"`` for ``branch`` k (``q`` [rad] is not needed)."""
        return f"solution {int(branch)}"

    def batch(self, T: Any, q_seed: Any = None) -> IKBatch:
        """The canonical solutions of ``T`` ``(N, 4, 4)``: ``(N, 16, 6)`` rows, NaN past the
        pose's count (see :class:`IKBatch`; ``q_seed`` [rad] as in :meth:`solutions`).

        Raises:
            InsufficientMemoryError: the outputs would not fit in memory.
            UnreachableError: as in :meth:`solutions`, for any of the poses.
            InvalidInputError: a pose is not a finite rigid transform of real numbers.
        """
        require_batch_memory(T)
        T = _kernel_array(check_transform(T, "T", batch=True))
        seed = None
        if q_seed is not None:
            seed = joint_vector(q_seed, 6, "q_seed", batch=False)
        n = T.shape[0]
        Q = np.full((n, MAX_SOLUTIONS, 6), np.nan)
        valid = np.zeros((n, MAX_SOLUTIONS), dtype=np.bool_)
        in_limits = np.zeros((n, MAX_SOLUTIONS), dtype=np.bool_)
        flags = np.zeros((n, MAX_SOLUTIONS), dtype=np.uint8)
        # the first reading of every pose by the compiled kernel, over the cores
        rows = np.empty((n, K.GN_MAX, 6))
        bound = np.empty((n, K.GN_MAX))
        count = np.empty(n, dtype=np.int64)
        C, scale, joints, backwards = self._kernel_args[0][:4]
        K.general_batch(C, scale, joints, backwards, T, rows, bound, count, 0)
        row_flags = np.zeros((n, K.GN_MAX), dtype=np.uint8)
        listed = np.arange(K.GN_MAX) < count[:, None]
        settled = (count >= 0) & ~((bound < self.sing_tol) & listed).any(axis=1)
        for i in np.flatnonzero(~settled):  # the poses it leaves, flags its bounds leave open
            c = int(count[i])
            if c >= 0:
                r, fl = self._kernel_rows(rows[i, :c], bound[i, :c], True, T[i], seed)
            else:  # the first reading alone is not the answer: its certain rows (count −1 − m)
                m = -1 - c  # with the second reading's merged in, or numpy's (given why not)
                fast = self._merged(T[i], rows[i, :m], bound[i, :m]) if m <= K.GN_MAX else -100 - c
                r, fl = self._solve_pose(T[i], seed, fast)
            c = min(len(r), MAX_SOLUTIONS)
            rows[i, :c], row_flags[i, :c], count[i] = r[:c], fl[:c], c
        previous = np.full((MAX_SOLUTIONS, 6), np.nan)
        if seed is not None:
            previous[0] = wrap_angle(seed)
        # each pose's rows into the slots of the rows they are nearest to, in the limits
        K.general_assign(rows, count, row_flags, previous, self._kernel_args[0][5],
                         self._kernel_args[0][6], self.limit_tol, Q, valid, in_limits,
                         flags)  # fmt: skip
        return IKBatch(Q, valid, in_limits, flags)


def _placed(fast: Any, q_seed: Any) -> FloatArray | None:
    """The kernel's rows within the limits from its answer ``fast`` (see
    :meth:`GeneralIK._compiled`) when they are the whole answer: no seed to add, one in-limit
    variant of each row, no flag (the usual case); else None."""
    if q_seed is None and isinstance(fast, tuple) and fast[2] is not None:
        return np.asarray(fast[2])
    return None


_PLAIN: dict[int, tuple[np.ndarray, np.ndarray]] = {}


def _plain_labels(n: int) -> tuple[np.ndarray, np.ndarray]:
    """The branch indices ``0..n−1`` and ``n`` zero flags, read-only, made once per ``n``."""
    labels = _PLAIN.get(n)
    if labels is None:
        branch, flags = np.arange(n, dtype=np.int64), np.zeros(n, dtype=np.uint8)
        branch.setflags(write=False)
        flags.setflags(write=False)
        labels = _PLAIN[n] = (branch, flags)
    return labels
