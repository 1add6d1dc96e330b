"""What the closed-form solvers share: :class:`ClosedFormIK`, the base of each family's solver
(:class:`~dhkin.ik.analytic.AnalyticIK` for a spherical wrist,
:class:`~dhkin.ik.parallel.ParallelIK` for three parallel axes), and the checks of their inputs.

A family's solver builds its arm's solver object for the compiled kernels (``kernel``, a
``dhkin.ik._native.Solver``: named constants, checked when built); the kernels solve the
canonical branches, expand each to its in-limit 2π variants, filter by the limits and drop
duplicates. This base calls them for one pose (:meth:`ClosedFormIK.solutions`,
:meth:`ClosedFormIK.all`), picks the row nearest to a seed (:meth:`ClosedFormIK.nearest`) and
solves batches (:meth:`ClosedFormIK.batch`), turning a kernel's failure status into the typed
error.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import TYPE_CHECKING, Any, NoReturn

import numpy as np

from dhkin import _memory
from dhkin._validate import FloatArray, joint_vector, real_number
from dhkin._validate import transform as check_transform
from dhkin.errors import (
    InvalidInputError,
    NotBuiltError,
    UnreachableError,
    UnreachableReason,
    UnsupportedKind,
    UnsupportedRobotError,
)

try:  # built at install
    from dhkin.ik import _native as K
except ImportError as exc:  # a source tree used without building it
    raise NotBuiltError("dhkin.ik._native") from exc
from dhkin.ik.results import APPROXIMATE, IKBatch, IKSolutions

if TYPE_CHECKING:
    from dhkin.dh import DHTable

_MAX_ROWS = 1 << 20  # rows one pose may expand to in ik_all (2π variants of wide ranges)


_NATIVE_F8 = np.dtype("=f8")


def _kernel_array(T: Any) -> FloatArray:
    """``T`` as the kernels take it: C-contiguous, aligned float64 in native byte order, copied
    only when it is not already (an array that is, returned at once: ``np.require`` takes 1.4 µs
    to say so, a tenth of a call of the fastest kernel)."""
    if type(T) is np.ndarray and T.dtype is _NATIVE_F8 and T.flags.carray:
        return T
    return np.require(T, dtype=_NATIVE_F8, requirements=("C", "A"))


def _is_kernel_batch(T: Any) -> bool:
    """``T`` is an ``(N, 4, 4)`` array the batch kernel reads as it is (no copy needed)."""
    return (
        type(T) is np.ndarray
        and T.ndim == 3
        and T.shape[1:] == (4, 4)
        and T.dtype == np.float64  # native byte order (">f8" is not equal to it)
        and T.flags.c_contiguous
        and T.flags.aligned
    )


# [bytes] per pose of ik_batch: q (8×6 floats), valid, in_limits and flags (8 bytes each), a
# status (int64); and, for poses the kernel cannot read as given, the checks' float64 copy and
# temporaries (RᵀR, |RᵀR − I|, the determinants' copy: about three more poses' worth) and the
# kernel's copy
_BATCH_OUT_BYTES = 8 * 6 * 8 + 3 * 8 + 8
_BATCH_COPY_BYTES = 5 * 16 * 8


def require_batch_memory(T: Any, argument: str = "T") -> None:
    """Refuse an ``(N, 4, 4)`` batch of poses ``T`` whose IK would not fit in memory, before
    anything is copied or checked (a broadcast view of 10¹⁰ poses costs nothing until then).

    Raises:
        InsufficientMemoryError: naming ``argument`` and the shape.
    """
    shape = getattr(T, "shape", None)
    if not isinstance(shape, tuple) or len(shape) != 3 or shape[1:] != (4, 4):
        return  # not a batch of poses: the checks say what it is
    n = int(shape[0])
    per_pose = _BATCH_OUT_BYTES + (0 if _is_kernel_batch(T) else _BATCH_COPY_BYTES)
    nbytes = float(n) * per_pose
    if nbytes > _memory.SMALL:  # the message's words only when the check may need them
        _memory.require(nbytes, argument, f"an array of shape {shape}",
                        f"the IK branches of {n} poses")  # fmt: skip


def reach_bound(length: float, reach_tol: float) -> float:
    """[m] The coordinate bound the kernels test a wrist point against before solving: the
    longest it can be from its origin (``length``), plus ``reach_tol`` (poses just beyond the
    reach are solved at the boundary) and a relative 1e-9 for rounding."""
    return float(length) * (1.0 + 1e-9) + float(reach_tol)


def check_tolerances(**tols: Any) -> None:
    """Refuse a solver tolerance of ``**tols`` that is not a finite real number ≥ 0 (by keyword)."""
    for name, value in tols.items():
        real_number(value, name, "a finite number >= 0", minimum=0.0)


class ClosedFormIK(ABC):
    """The closed-form solver of one arm, whatever its family (the families' solvers are its
    subclasses, each building its arm's ``kernel``).

    Attributes:
        table: the D-H table the solver was built from, or None (a model without one).
        kernel: the compiled kernels' solver object (``dhkin.ik._native.Solver``, immutable):
            the constants they solve with.
        twist_tol: [rad] how far a twist may be from its ideal value (0: none is idealised).
        twist_deviation: [rad] largest |twist − ideal| of the table (0: nothing to polish).
    """

    table: DHTable | None
    kernel: K.Solver
    twist_tol: float
    twist_deviation: float
    #: the seed joints the family's free values come from
    _seed_joints: tuple[int, int]

    @property
    @abstractmethod
    def _robot_name(self) -> str:
        """The robot's name, for messages."""

    @abstractmethod
    def solutions(self, T: Any, q_seed: Any = None) -> IKSolutions:
        """Every in-limit joint vector reaching ``T`` [m], the free joints at singularities taken
        from ``q_seed`` [rad] (see :class:`IKSolutions`)."""

    @abstractmethod
    def branch_name(self, q: Any, branch: int) -> str:
        """The name of the solution ``q`` [rad] of canonical branch ``branch``."""

    # ------------------------------------------------------------------ inputs
    def _pose(self, T: Any) -> FloatArray:
        """Fast path for a float64 (4, 4) array (its layout is checked by the kernel's signature,
        see :meth:`_solve`); the full check otherwise."""
        if type(T) is np.ndarray and T.shape == (4, 4) and T.dtype == np.float64:
            return T
        return _kernel_array(check_transform(T, "T"))

    def _seeds(self, q_seed: Any) -> tuple[float, float]:
        if q_seed is None:
            return 0.0, 0.0
        seed = joint_vector(q_seed, 6, "q_seed", batch=False)
        i, j = self._seed_joints
        return float(seed[i]), float(seed[j])

    def _raise_bad_pose(self, T: Any, argument: str = "T") -> NoReturn:
        check_transform(T, argument, batch=np.ndim(T) == 3)  # raises with the full message
        raise InvalidInputError(argument, T, "a finite homogeneous transform")  # pragma: no cover

    # ------------------------------------------------------------------ solving
    def _solve(self, T: Any, q_seed: Any) -> tuple[int, FloatArray, Any]:
        """The kernel's ``(n_branches, rows, info)`` for one pose, or the error for a bad one."""
        seed1, seed4 = self._seeds(q_seed)
        pose = self._pose(T)
        try:
            status, n_branches, rows, info = K.solve_all(self.kernel, pose, seed1, seed4)
        except TypeError:  # not the kernel's layout (Fortran order, a view): convert
            pose = _kernel_array(pose)
            status, n_branches, rows, info = K.solve_all(self.kernel, pose, seed1, seed4)
        if status != K.OK:
            self._fail(status, T)
        return int(n_branches), rows, info

    def _rows(self, T: Any, q_seed: Any) -> FloatArray:
        """:meth:`all`: the one-array kernel, fast path first (a float64 (4, 4) pose, no seed)."""
        if q_seed is None and type(T) is np.ndarray and T.shape == (4, 4) and T.dtype == np.float64:
            seed1 = seed4 = 0.0
            pose = T
        else:
            seed1, seed4 = self._seeds(q_seed)
            pose = self._pose(T)
        try:
            rows = K.all_rows(self.kernel, pose, seed1, seed4)
        except TypeError:  # not the kernel's layout (Fortran order, a view): convert
            pose = _kernel_array(pose)
            rows = K.all_rows(self.kernel, pose, seed1, seed4)
        if isinstance(rows, int):  # a failure status
            self._fail(rows, T)
        return rows

    def _fail(self, status: int, T: Any) -> NoReturn:
        """Raise for a kernel status other than ``OK``."""
        if status == K.TOO_MANY:
            raise UnsupportedRobotError(
                self._robot_name,
                UnsupportedKind.TOO_MANY_VARIANTS,
                f"the joint ranges give more than {_MAX_ROWS} in-limit 2π variants of this pose; "
                "narrow the ranges or use ik_batch (one row per branch)",
            )
        self._raise_bad_pose(T)

    def all(self, T: Any, q_seed: Any = None) -> FloatArray:
        """``(k, 6)`` joint vectors [rad]: :meth:`solutions` of ``T`` and ``q_seed`` without the
        labels, and without the rows flagged ``APPROXIMATE`` (a bare array cannot say so)."""
        return self._rows(T, q_seed)

    def nearest(self, T: Any, q_seed: Any = None, weights: Any = None) -> FloatArray:
        """The in-limit solution nearest to ``q_seed`` [rad] (required) in the weighted joint
        distance ``sqrt(Σ wᵢ·(qᵢ − q_seedᵢ)²)`` (``weights`` default 1; no wrapping: a 2π variant
        is another position of the joint).

        Rows flagged ``APPROXIMATE`` (inexact twists, polishing stalled) are never returned.

        Raises:
            UnreachableError: ``reason="out_of_reach"`` when no branch reaches ``T`` (or only
                approximately), ``"outside_limits"`` when branches exist but none within the
                joint limits.
        """
        if q_seed is None:
            raise InvalidInputError(
                "q_seed", None, "a finite joint vector of shape (6,): the solution nearest to it"
            )
        q_seed = joint_vector(q_seed, 6, "q_seed", batch=False)
        if weights is None:
            w = np.ones(6)
        else:
            w = joint_vector(weights, 6, "weights", batch=False)
            if np.any(w < 0) or not np.any(w > 0):
                raise InvalidInputError("weights", weights, "6 non-negative weights, not all 0")
        sol = self.solutions(T, q_seed)
        if len(sol) == 0:
            if sol.n_branches == 0:
                raise UnreachableError(
                    UnreachableReason.OUT_OF_REACH,
                    "T: the pose is out of reach (no branch reaches it)",
                )
            raise UnreachableError(
                UnreachableReason.OUTSIDE_LIMITS,
                f"T: {sol.n_branches} branch(es) reach the pose, but none within the joint limits",
            )
        exact = (sol.flags & APPROXIMATE) == 0
        if not exact.any():  # only tables with inexact twists have such rows
            raise UnreachableError(
                UnreachableReason.OUT_OF_REACH,
                f"T: {len(sol)} in-limit row(s) reach the pose only approximately (FK residual "
                f"above polish_tol = {self.kernel.polish_tol:g}; see ik_solutions)",
            )
        rows = sol.q[exact]
        d = ((rows - q_seed) ** 2) @ w
        return rows[int(np.argmin(d))].copy()

    def batch(self, T: Any, q_seed: Any = None) -> IKBatch:
        """The eight canonical branches of ``T`` ``(N, 4, 4)``, ``q_seed`` for free joints
        (see :class:`IKBatch`).

        Raises:
            InsufficientMemoryError: the outputs (or the copies of an array the kernel cannot
                read as it is) would not fit in memory; refused before anything is allocated.
            InvalidInputError: a pose is not a finite rigid transform of real numbers.
        """
        require_batch_memory(T)
        if not _is_kernel_batch(T):
            T = _kernel_array(check_transform(T, "T", batch=True))
            require_batch_memory(T)  # a list of poses is sized once it is an array
        seed1, seed4 = self._seeds(q_seed)
        n = T.shape[0]
        Q = np.empty((n, 8, 6))
        valid = np.empty((n, 8), dtype=np.bool_)
        in_limits = np.empty((n, 8), dtype=np.bool_)
        flags = np.empty((n, 8), dtype=np.uint8)
        status = np.empty(n, dtype=np.int64)
        # threads across the cores (one per 256 poses at most), the GIL released meanwhile;
        # it returns the index of the first pose whose status is not OK, or -1
        first = K.solve_batch(self.kernel, T, seed1, seed4, Q, valid, flags, in_limits, status, 0)
        if first >= 0:
            self._fail(int(status[first]), T)
        return IKBatch(Q, valid, in_limits, flags)
