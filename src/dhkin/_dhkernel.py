"""The D-H link product, compiled: batch FK, tip positions and Jacobians of a D-H chain.

:meth:`dhkin.dh.DHTable.fk`, batches of :meth:`dhkin.Robot.fk` and :meth:`dhkin.Robot.jacobian`
(the tip of a D-H robot) and workspace sampling all run the kernels here, which compile the one
link product of :func:`dhkin._dhproduct.link` (the URDF writer runs the same function uncompiled;
one joint vector of a robot's TCP runs it in C, dhkin/_dhnative.c, with the same cos and sin).

The kernels take C-contiguous float64 arrays only and have explicit signatures (one compiled
specialisation each, cached on disk by :func:`dhkin._jit.njit`); :class:`DHChain` turns any
accepted input into that layout, block by block, and writes a batch into one preallocated output.
Each kernel reports the first joint vector holding NaN or inf (and stops there), so the argument
check costs no extra pass over the batch.

Part of the model core: imports numpy, numba and the argument checks only.
"""

from __future__ import annotations

import math
from typing import Any

import numba
import numpy as np

from dhkin import _dhproduct, _memory
from dhkin._jit import njit
from dhkin._validate import FloatArray, as_float_array, joint_vector
from dhkin.errors import InvalidInputError

__all__ = ["BLOCK", "DHChain", "link_transforms"]

_F64 = np.dtype(np.float64)
BLOCK = 1 << 16  # joint vectors per block: bounds the copy of a non-contiguous batch

_OFFSET = _dhproduct.OFFSET
_IDENTITY = _dhproduct.IDENTITY
_ORIGIN = _dhproduct.ORIGIN
_link = njit(nogil=True, inline="always")(_dhproduct.link)  # inlined: 2.5 x faster batches

# Inputs are typed read-only: numba converts a writable array to that type, so one
# specialisation serves read-only arrays (a table's configurations, a trajectory) and writable ones.
_IN1 = numba.types.Array(numba.float64, 1, "C", readonly=True)
_IN2 = numba.types.Array(numba.float64, 2, "C", readonly=True)
_OUT2 = numba.float64[:, ::1]
_OUT3 = numba.float64[:, :, ::1]
_SIG_PRODUCT = numba.int64(_IN2, numba.boolean, _IN2, _OUT3)
_SIG_POSITIONS = numba.int64(_IN2, numba.boolean, _IN2, _OUT2)
_SIG_ONE = numba.boolean(_IN2, numba.boolean, _IN1, _OUT2)
_SIG_LINKS = numba.void(_IN2, numba.boolean, _IN2, numba.float64[:, :, :, ::1])


# cos and sin without libm, so that a loop over many angles compiles to SIMD code (libm's calls
# are one angle at a time and were most of the batch's time). The angle is reduced by multiples k
# of π/2 (Cody & Waite: π/2 in three parts, the first two of 30 significant bits, so k · part is
# exact for |k| < 2**23), then the Taylor series to degree 17 / 18 on [−π/4, π/4] (truncation
# below 1e-19); the result is within 2.3e-16 of libm's. Beyond _REDUCE_LIMIT libm is used.
_PIO2_1 = 1.570796325802803  # 0x1.921fb54p+0
_PIO2_2 = 9.920935791635221e-10  # 0x1.10b46118p-30
_PIO2_3 = 5.170182981794105e-19  # the rest of π/2
_TWO_OVER_PI = 0.6366197723675814
_REDUCE_LIMIT = 4.0e6  # [rad]: |k| < 2**22
_S3, _S5, _S7, _S9, _S11, _S13, _S15, _S17 = (
    (-1) ** j / math.factorial(2 * j + 1) for j in range(1, 9)
)
_C4, _C6, _C8, _C10, _C12, _C14, _C16, _C18 = (
    (-1) ** j / math.factorial(2 * j) for j in range(2, 10)
)
_ROWS = 256  # joint vectors per block inside a kernel: its angle buffers stay in cache


@njit(nogil=True)
def _sincos(x):  # pragma: no cover - compiled
    """``(cos x, sin x)`` for ``|x| ≤ _REDUCE_LIMIT``, branch-free (vectorisable)."""
    k = math.floor(x * _TWO_OVER_PI + 0.5)
    r = ((x - k * _PIO2_1) - k * _PIO2_2) - k * _PIO2_3
    z = r * r
    sr = r + r * z * (_S3 + z * (_S5 + z * (_S7 + z * (_S9 + z * (_S11 + z * (
        _S13 + z * (_S15 + z * _S17)))))))  # fmt: skip
    cr = 1.0 - 0.5 * z + z * z * (_C4 + z * (_C6 + z * (_C8 + z * (_C10 + z * (_C12 + z * (
        _C14 + z * (_C16 + z * _C18)))))))  # fmt: skip
    quadrant = np.int64(k) & 3
    s = cr if quadrant & 1 else sr
    c = sr if quadrant & 1 else cr
    return (-c if (quadrant + 1) & 2 else c), (-s if quadrant & 2 else s)


@njit(nogil=True, inline="always")
def _cos_sin(x):  # pragma: no cover - compiled
    """``(cos x, sin x)`` of one angle, the same numbers as a batch gives."""
    if abs(x) <= _REDUCE_LIMIT:
        return _sincos(x)
    return math.cos(x), math.sin(x)


@njit(nogil=True)
def _angles(P, Q, start, m, X, C, S):  # pragma: no cover - compiled
    """``C``, ``S`` ← cos, sin of ``Q[start + k, i] + offset_i`` at ``k·n + i`` for ``k < m``;
    returns the first row holding NaN or inf (and stops there), or -1."""
    n = Q.shape[1]
    for k in range(m):
        for i in range(n):
            x = Q[start + k, i] + P[i, _OFFSET]
            if not math.isfinite(x):
                return start + k
            X[k * n + i] = x
    count = m * n
    for j in range(count):  # SIMD
        C[j], S[j] = _sincos(X[j])
    for j in range(count):
        if abs(X[j]) > _REDUCE_LIMIT:
            C[j], S[j] = math.cos(X[j]), math.sin(X[j])
    return -1


@njit(nogil=True)
def _buffers(n, count):  # pragma: no cover - compiled
    """The angle, cosine and sine buffers of a block of ``min(count, _ROWS)`` joint vectors."""
    size = min(count, _ROWS) * n
    return np.empty(size), np.empty(size), np.empty(size)


@njit(nogil=True, inline="always")
def _write_pose(R, p, T):  # pragma: no cover - compiled
    """Write the frame ``(R, p)`` (row-major 9-tuple, 3-tuple [m]) into the 4×4 array ``T``."""
    T[0, 0], T[0, 1], T[0, 2], T[0, 3] = R[0], R[1], R[2], p[0]
    T[1, 0], T[1, 1], T[1, 2], T[1, 3] = R[3], R[4], R[5], p[1]
    T[2, 0], T[2, 1], T[2, 2], T[2, 3] = R[6], R[7], R[8], p[2]
    T[3, 0], T[3, 1], T[3, 2], T[3, 3] = 0.0, 0.0, 0.0, 1.0


@njit(nogil=True, inline="always")
def _tip(P, modified, C, S, base):  # pragma: no cover - compiled
    R, p = _IDENTITY, _ORIGIN
    for i in range(P.shape[0]):
        R, p, _, _ = _link(P, i, modified, C[base + i], S[base + i], R, p)
    return R, p


def _fk_kernel(P, modified, Q, out):  # pragma: no cover - compiled
    """``out[k]`` = the 4×4 product of ``Q[k]``; returns the first non-finite row, or -1."""
    n = Q.shape[1]
    X, C, S = _buffers(n, Q.shape[0])
    for start in range(0, Q.shape[0], _ROWS):
        m = min(_ROWS, Q.shape[0] - start)
        bad = _angles(P, Q, start, m, X, C, S)
        if bad >= 0:
            return bad
        for k in range(m):
            R, p = _tip(P, modified, C, S, k * n)
            T = out[start + k]
            _write_pose(R, p, T)
    return -1


def _fk_one_kernel(P, modified, q, out):  # pragma: no cover - compiled
    """``out`` = the 4×4 product of one joint vector ``q``; False if ``q`` is not finite."""
    R, p = _IDENTITY, _ORIGIN
    for i in range(P.shape[0]):
        x = q[i] + P[i, _OFFSET]
        if not math.isfinite(x):
            return False
        ct, st = _cos_sin(x)
        R, p, _, _ = _link(P, i, modified, ct, st, R, p)
    _write_pose(R, p, out)
    return True


def _positions_kernel(P, modified, Q, out):  # pragma: no cover - compiled
    """``out[k]`` = the tip position (3,) of ``Q[k]``; returns the first non-finite row, or -1."""
    n = Q.shape[1]
    X, C, S = _buffers(n, Q.shape[0])
    for start in range(0, Q.shape[0], _ROWS):
        m = min(_ROWS, Q.shape[0] - start)
        bad = _angles(P, Q, start, m, X, C, S)
        if bad >= 0:
            return bad
        for k in range(m):
            _, p = _tip(P, modified, C, S, k * n)
            out[start + k, 0], out[start + k, 1], out[start + k, 2] = p[0], p[1], p[2]
    return -1


def _jacobian_kernel(P, modified, Q, out):  # pragma: no cover - compiled
    """``out[k]`` = the 6×n geometric Jacobian of the tip at ``Q[k]`` (world-aligned axes, linear
    rows first): column i is ``(z_i × (p_tip − o_i), z_i)`` for joint i's axis ``z_i`` through
    ``o_i``. Returns the first non-finite row, or -1."""
    n = Q.shape[1]
    X, C, S = _buffers(n, Q.shape[0])
    axes = np.empty((n, 6))
    for start in range(0, Q.shape[0], _ROWS):
        m = min(_ROWS, Q.shape[0] - start)
        bad = _angles(P, Q, start, m, X, C, S)
        if bad >= 0:
            return bad
        for k in range(m):
            R, p = _IDENTITY, _ORIGIN
            for i in range(n):
                R, p, z, o = _link(P, i, modified, C[k * n + i], S[k * n + i], R, p)
                axes[i, 0], axes[i, 1], axes[i, 2] = z
                axes[i, 3], axes[i, 4], axes[i, 5] = o
            J = out[start + k]
            for i in range(n):
                zx, zy, zz = axes[i, 0], axes[i, 1], axes[i, 2]
                rx, ry, rz = p[0] - axes[i, 3], p[1] - axes[i, 4], p[2] - axes[i, 5]
                J[0, i] = zy * rz - zz * ry
                J[1, i] = zz * rx - zx * rz
                J[2, i] = zx * ry - zy * rx
                J[3, i], J[4, i], J[5, i] = zx, zy, zz
    return -1


def _links_kernel(P, modified, theta, out):  # pragma: no cover - compiled
    """``out[k, i]`` = link i's own transform ``T_{i-1,i}`` at angle ``theta[k, i]`` (offset
    included), i.e. the product of that one link from the identity."""
    for k in range(theta.shape[0]):
        for i in range(P.shape[0]):
            ct, st = _cos_sin(theta[k, i])
            R, p, _, _ = _link(P, i, modified, ct, st, _IDENTITY, _ORIGIN)
            T = out[k, i]
            _write_pose(R, p, T)


_SIGNATURES = {
    "_fk_kernel": _SIG_PRODUCT,
    "_fk_one_kernel": _SIG_ONE,
    "_positions_kernel": _SIG_POSITIONS,
    "_jacobian_kernel": _SIG_PRODUCT,
    "_links_kernel": _SIG_LINKS,
}
_compiled: dict[str, Any] = {}


def kernel(name: str) -> Any:
    """The compiled kernel ``name`` (one explicit signature), loaded from numba's disk cache or
    compiled on its first use in the process: a program pays only for the kernels it runs."""
    try:
        return _compiled[name]
    except KeyError:
        fn = njit(signature_or_function=_SIGNATURES[name], nogil=True)(globals()[name])
        return _compiled.setdefault(name, fn)


def link_transforms(alpha: Any, a: Any, d: Any, theta: Any, modified: bool) -> FloatArray:
    """Single D-H link transforms, broadcast over the arguments (:func:`dhkin.dh.link_transform`).

    Returns:
        ``broadcast_shape + (4, 4)``.
    """
    arrays = np.broadcast_arrays(*(np.asarray(x, dtype=np.float64) for x in (alpha, a, d, theta)))
    shape = arrays[0].shape
    flat = [np.ascontiguousarray(x).reshape(-1) for x in arrays]
    P = _dhproduct.parameters(flat[0], flat[1], flat[2], np.zeros_like(flat[0]))
    out = np.empty((1, len(P), 4, 4))
    kernel("_links_kernel")(P, bool(modified), np.ascontiguousarray(flat[3]).reshape(1, -1), out)
    return out.reshape((*shape, 4, 4))


class DHChain:
    """A D-H chain ready for the kernels: its parameters, convention and joint count.

    Inputs are checked as :func:`dhkin._validate.joint_vector` checks them (the same messages):
    ``q`` of shape ``(n,)`` or ``(N, n)``, real and finite. Results are new arrays.
    """

    __slots__ = ("P", "_one", "modified", "n", "shape")

    def __init__(self, alpha: Any, a: Any, d: Any, offset: Any, modified: bool) -> None:
        self.P = _dhproduct.parameters(alpha, a, d, offset)
        self.modified = bool(modified)
        self.n = int(self.P.shape[0])
        self.shape = (self.n,)

    # -------------------------------------------------------------- argument handling
    def _joints(self, q: Any, argument: str) -> FloatArray:
        """``q`` as float64 ``(n,)`` or ``(N, n)``; finiteness is left to the kernels."""
        array = q if type(q) is np.ndarray and q.dtype == np.float64 else None
        if array is None:
            try:
                array = as_float_array(q, argument, "")
            except InvalidInputError:
                joint_vector(q, self.n, argument)  # raises with the usual message
                raise
        shape = array.shape
        if shape == (self.n,) or (len(shape) == 2 and shape[1] == self.n):
            return array
        return joint_vector(q, self.n, argument)  # raises with the usual message

    def _refuse(self, q: Any, argument: str) -> InvalidInputError:
        """The error of a ``q`` a kernel found non-finite (the message of ``joint_vector``)."""
        try:
            joint_vector(q, self.n, argument)
        except InvalidInputError as exc:
            return exc
        return InvalidInputError(argument, q, f"a finite joint vector of shape ({self.n},)")

    def _batch(
        self, name: str, q: Any, Q: FloatArray, tail: tuple[int, ...], argument: str, what: str
    ) -> FloatArray:
        """Run kernel ``name`` over ``Q`` ``(N, n)`` block by block into one ``(N,) + tail`` array
        (refused before allocating when it cannot fit)."""
        count = Q.shape[0]
        if count > 1:
            nbytes = float(count) * float(np.prod(tail)) * _memory.FLOAT
            if not Q.flags.c_contiguous:
                nbytes += min(count, BLOCK) * self.n * _memory.FLOAT
            _memory.require(nbytes, argument, f"an array of shape {Q.shape}", f"{count} {what}")
        out = np.empty((count, *tail))
        run = kernel(name)
        for start in range(0, count, BLOCK):
            block = Q[start : start + BLOCK]
            if not block.flags.c_contiguous:
                block = np.ascontiguousarray(block)
            bad = run(self.P, self.modified, block, out[start : start + BLOCK])
            if bad >= 0:
                raise self._refuse(q, argument)
        return out

    # -------------------------------------------------------------- public operations
    def fk(self, q: Any, argument: str = "q") -> FloatArray:
        """``T_base_tip`` ``(4, 4)`` or ``(N, 4, 4)`` of ``q`` [rad], lengths in [m]."""
        if type(q) is np.ndarray and q.shape == self.shape and q.dtype == _F64 \
                and q.flags.c_contiguous:  # fmt: skip
            Q = q  # the common single call, checked with the fewest Python steps
        else:
            Q = self._joints(q, argument)
            if Q.ndim == 2:
                return self._batch("_fk_kernel", q, Q, (4, 4), argument, "poses (4×4)")
            if not Q.flags.c_contiguous:
                Q = np.ascontiguousarray(Q)
        out = np.empty((4, 4))
        one = getattr(self, "_one", None)
        if one is None:
            one = self._one = kernel("_fk_one_kernel")
        if not one(self.P, self.modified, Q, out):
            raise self._refuse(q, argument)
        return out

    def positions(self, q: Any, argument: str = "q") -> FloatArray:
        """Tip positions [m], ``(3,)`` or ``(N, 3)``, of ``q`` [rad]."""
        Q = self._joints(q, argument)
        if Q.ndim == 1:
            return self._batch("_positions_kernel", q, Q[None, :], (3,), argument, "positions")[0]
        return self._batch("_positions_kernel", q, Q, (3,), argument, "positions")

    def positions_into(self, Q: FloatArray, out: FloatArray) -> None:
        """Tip positions of the finite C-contiguous ``Q`` ``(k, n)`` into ``out`` ``(k, 3)``."""
        if kernel("_positions_kernel")(self.P, self.modified, Q, out) >= 0:
            raise self._refuse(Q, "q")

    def jacobian(self, q: Any, argument: str = "q") -> FloatArray:
        """Geometric Jacobian of the tip, ``(6, n)`` or ``(N, 6, n)``: rows 0–2 linear velocity
        [m/s] of the tip's origin, rows 3–5 angular velocity [rad/s], in the base's axes, per unit
        joint speed [rad/s]."""
        if type(q) is np.ndarray and q.shape == self.shape and q.dtype == _F64 \
                and q.flags.c_contiguous:  # fmt: skip
            Q = q  # the common single call, checked with the fewest Python steps
        else:
            Q = self._joints(q, argument)
            if Q.ndim == 2:
                tail = (6, self.n)
                return self._batch("_jacobian_kernel", q, Q, tail, argument, "Jacobians (6×n)")
            Q = np.ascontiguousarray(Q)
        out = np.empty((6, self.n))
        if kernel("_jacobian_kernel")(self.P, self.modified, Q[None], out[None]) >= 0:
            raise self._refuse(q, argument)
        return out

    def links(self, theta: FloatArray) -> FloatArray:
        """Each link's own transform ``T_{i-1,i}`` ``(..., n, 4, 4)`` at the joint angles
        ``theta`` ``(..., n)`` [rad] *including* the offsets (finite, checked by the caller)."""
        theta = np.asarray(theta, dtype=np.float64)
        flat = np.ascontiguousarray(theta.reshape(-1, self.n))
        out = np.empty((flat.shape[0], self.n, 4, 4))
        kernel("_links_kernel")(self.P, self.modified, flat, out)
        return out.reshape((*theta.shape, 4, 4))
