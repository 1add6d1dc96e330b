"""The D-H link product over batches: FK, tip positions, Jacobians and link transforms of a chain.

:meth:`dhkin.dh.DHTable.fk`, batches of :meth:`dhkin.Robot.fk` and :meth:`dhkin.Robot.jacobian`
(the tip of a D-H robot) and workspace sampling run the compiled kernels of dhkin/_dhnative.c
(built at install), which compute :func:`dhkin._dhproduct.link` operation for operation, with a
SIMD cosine and sine (the URDF writer runs the same link in Python; one joint vector of a robot's
TCP runs ``_dhnative.Chain``, the same link product over one frame: a batch row and a single call
agree within :data:`dhkin.tolerances.BATCH_ATOL`).

The kernels take C-contiguous, aligned float64 arrays only and write into preallocated outputs;
:class:`DHChain` turns any accepted input into that layout, block by block (a non-contiguous batch
is copied :data:`BLOCK` joint vectors at a time), and writes a batch into one output. Each kernel
returns the first joint vector holding NaN or inf (and stops there), so the argument check costs
no extra pass over the batch. Batches run over :data:`THREADS` threads with the GIL released.

A source tree without the built module computes the same products with numpy (the link of
:mod:`dhkin._dhproduct` over whole columns, libm's cosine and sine): the same numbers to rounding.

Part of the model core: imports numpy, the compiled module and the argument checks only.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from dhkin import _dhproduct, _memory
from dhkin._validate import FloatArray, as_float_array, joint_vector
from dhkin.errors import InvalidInputError

_native: Any
try:  # the compiled kernels, built at install
    from dhkin import _dhnative as _native
except ImportError:  # pragma: no cover - depends on the build
    _native = None

BLOCK = 1 << 16  # joint vectors per block: bounds the copy of a non-contiguous batch
THREADS = 0  # threads of a batch: 0 = one per available core (a thread takes 4096 q at a time)

# kernel(P, modified, Q, out, threads) -> the first non-finite row of Q, or -1
Kernel = Callable[[FloatArray, bool, FloatArray, FloatArray, int], int]


def _kernel_layout(Q: FloatArray) -> FloatArray:
    """``Q`` itself when the kernels can read it (C-contiguous, aligned), else a copy that is."""
    if Q.flags.c_contiguous and Q.flags.aligned:
        return Q
    return np.array(Q, dtype=np.float64, order="C")


# ------------------------------------------------------------------ numpy, without the module
def _numpy_frames(
    P: FloatArray, modified: bool, Q: FloatArray
) -> tuple[tuple[Any, ...], tuple[Any, ...], list[tuple[Any, Any]]]:
    """The tip frame ``(R, p)`` of every row of ``Q`` (columns of arrays) and each joint's axis."""
    theta = Q + P[:, _dhproduct.OFFSET]
    c, s = np.cos(theta), np.sin(theta)
    ones, zeros = np.ones(len(Q)), np.zeros(len(Q))
    R: tuple[Any, ...] = tuple(ones if v == 1.0 else zeros for v in _dhproduct.IDENTITY)
    p: tuple[Any, ...] = (zeros, zeros, zeros)
    axes = []
    for i in range(P.shape[0]):
        ci: Any = c[:, i]  # columns where link() is written for floats: the same steps
        si: Any = s[:, i]
        R, p, z, o = _dhproduct.link(P, i, modified, ci, si, R, p)
        axes.append((z, o))
    return R, p, axes


def _numpy_kernel(kind: str) -> Kernel:
    def run(P: FloatArray, modified: bool, Q: FloatArray, out: FloatArray, threads: int) -> int:
        finite = np.isfinite(Q + P[:, _dhproduct.OFFSET]).all(axis=1)
        if not finite.all():
            return int(np.argmin(finite))
        R, p, axes = _numpy_frames(P, modified, Q)
        if kind == "fk":
            out[:, :3, :3] = np.stack(R, axis=-1).reshape(-1, 3, 3)
            out[:, :3, 3] = np.stack(p, axis=-1)
            out[:, 3, :3], out[:, 3, 3] = 0.0, 1.0
        elif kind == "positions":
            out[:] = np.stack(p, axis=-1)
        else:
            tip = np.stack(p, axis=-1)
            for i, (z, o) in enumerate(axes):
                zi = np.stack(z, axis=-1)
                out[:, :3, i] = np.cross(zi, tip - np.stack(o, axis=-1))
                out[:, 3:, i] = zi
        return -1

    return run


def _numpy_links(P: FloatArray, modified: bool, theta: FloatArray, out: FloatArray) -> None:
    c, s = np.cos(theta), np.sin(theta)
    for i in range(P.shape[0]):
        ci: Any = c[:, i]  # columns where link() is written for floats: the same steps
        si: Any = s[:, i]
        R, p, _, _ = _dhproduct.link(P, i, modified, ci, si, _dhproduct.IDENTITY, _dhproduct.ORIGIN)
        out[:, i, :3, :3] = np.stack(np.broadcast_arrays(*R), axis=-1).reshape(-1, 3, 3)
        out[:, i, :3, 3] = np.stack(np.broadcast_arrays(*p), axis=-1)
        out[:, i, 3, :3], out[:, i, 3, 3] = 0.0, 1.0


if _native is not None:
    _KERNELS: dict[str, Kernel] = {
        "fk": _native.fk, "positions": _native.positions, "jacobian": _native.jacobian,
    }  # fmt: skip
    _links: Callable[[FloatArray, bool, FloatArray, FloatArray], None] = _native.links
else:  # pragma: no cover - depends on the build
    _KERNELS = {kind: _numpy_kernel(kind) for kind in ("fk", "positions", "jacobian")}
    _links = _numpy_links


def link_transforms(alpha: Any, a: Any, d: Any, theta: Any, modified: bool) -> FloatArray:
    """Single D-H link transforms, broadcast over the arguments (:func:`dhkin.dh.link_transform`).

    Returns:
        ``broadcast_shape + (4, 4)``.
    """
    arrays = np.broadcast_arrays(*(np.asarray(x, dtype=np.float64) for x in (alpha, a, d, theta)))
    shape = arrays[0].shape
    flat = [_kernel_layout(x.reshape(-1)) for x in arrays]
    out = np.empty((1, flat[0].size, 4, 4))
    if flat[0].size:
        P = _dhproduct.parameters(flat[0], flat[1], flat[2], np.zeros_like(flat[0]))
        _links(P, bool(modified), flat[3].reshape(1, -1), out)
    return out.reshape((*shape, 4, 4))


class DHChain:
    """A D-H chain ready for the kernels: its parameters, convention and joint count.

    Inputs are checked as :func:`dhkin._validate.joint_vector` checks them (the same messages):
    ``q`` of shape ``(n,)`` or ``(N, n)``, real and finite. Results are new arrays.
    """

    __slots__ = ("P", "_single", "modified", "n", "shape")

    def __init__(self, alpha: Any, a: Any, d: Any, offset: Any, modified: bool) -> None:
        self._setup(_dhproduct.parameters(alpha, a, d, offset), modified)

    def _setup(self, P: FloatArray, modified: bool) -> None:
        self.P = P
        self.modified = bool(modified)
        self.n = int(self.P.shape[0])
        self.shape = (self.n,)
        # one joint vector: the C product over one frame, None without the module
        self._single = None if _native is None else _native.Chain(P, self.modified)

    @classmethod
    def _from_parameters(cls, P: FloatArray, modified: bool) -> DHChain:
        chain = cls.__new__(cls)
        chain._setup(P, modified)
        return chain

    def __reduce__(self) -> tuple[Any, ...]:
        """Pickled as its parameters (a table sent to a worker process rebuilds its chain)."""
        return (DHChain._from_parameters, (self.P, self.modified))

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
        self, kind: str, q: Any, Q: FloatArray, tail: tuple[int, ...], argument: str, what: str
    ) -> FloatArray:
        """Run kernel ``kind`` over ``Q`` ``(N, n)`` into one ``(N,) + tail`` array (refused before
        allocating when it cannot fit); a layout the kernels cannot read is copied block by
        block."""
        count = Q.shape[0]
        flags = Q.flags
        direct = flags.c_contiguous and flags.aligned
        if count > 1:
            nbytes = float(count) * math.prod(tail) * _memory.FLOAT
            if not direct:
                nbytes += min(count, BLOCK) * self.n * _memory.FLOAT
            if nbytes > _memory.SMALL:  # (the message's words only where they may be needed)
                what = f"{count} {what}"
                _memory.require(nbytes, argument, f"an array of shape {Q.shape}", what)
        out = np.empty((count, *tail))
        run = _KERNELS[kind]
        step = max(count, 1) if direct else BLOCK
        for start in range(0, count, step):
            block = _kernel_layout(Q[start : start + step])
            if run(self.P, self.modified, block, out[start : start + step], THREADS) >= 0:
                raise self._refuse(q, argument)
        return out

    def _one(self, kind: str, q: Any, Q: FloatArray, tail: tuple[int, ...], argument: str
             ) -> FloatArray:  # fmt: skip
        """Kernel ``kind`` for one joint vector ``Q`` ``(n,)``: the row a batch would give."""
        out = np.empty(tail)
        if _KERNELS[kind](self.P, self.modified, _kernel_layout(Q)[None], out[None], 1) >= 0:
            raise self._refuse(q, argument)
        return out

    # -------------------------------------------------------------- public operations
    def fk(self, q: Any, argument: str = "q") -> FloatArray:
        """``T_base_tip`` ``(4, 4)`` or ``(N, 4, 4)`` of ``q`` [rad], lengths in [m]."""
        single = self._single
        if single is not None:
            T = single.fk(q)  # one float64 joint vector of finite angles, in C; else None
            if T is not None:
                return T
        Q = self._joints(q, argument)
        if Q.ndim == 2:
            return self._batch("fk", q, Q, (4, 4), argument, "poses (4×4)")
        return self._one("fk", q, Q, (4, 4), argument)

    def positions(self, q: Any, argument: str = "q") -> FloatArray:
        """Tip positions [m], ``(3,)`` or ``(N, 3)``, of ``q`` [rad]."""
        Q = self._joints(q, argument)
        if Q.ndim == 1:
            return self._one("positions", q, Q, (3,), argument)
        return self._batch("positions", q, Q, (3,), argument, "positions")

    def positions_into(self, Q: FloatArray, out: FloatArray) -> None:
        """Tip positions of the finite float64 ``Q`` ``(k, n)`` into the C-contiguous float64
        ``out`` ``(k, 3)``."""
        if _KERNELS["positions"](self.P, self.modified, _kernel_layout(Q), out, THREADS) >= 0:
            raise self._refuse(Q, "q")

    def jacobian(self, q: Any, argument: str = "q") -> FloatArray:
        """Geometric Jacobian of the tip, ``(6, n)`` or ``(N, 6, n)``: rows 0–2 linear velocity
        [m/s] of the tip's origin, rows 3–5 angular velocity [rad/s], in the base's axes, per unit
        joint speed [rad/s]."""
        single = self._single
        if single is not None:
            J = single.jacobian(q)  # as fk
            if J is not None:
                return J
        Q = self._joints(q, argument)
        tail = (6, self.n)
        if Q.ndim == 2:
            return self._batch("jacobian", q, Q, tail, argument, "Jacobians (6×n)")
        return self._one("jacobian", q, Q, tail, argument)

    def axes(self, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        """The joint axes at the checked joint vector ``q`` ``(n,)`` [rad], in the base frame:
        unit directions ``(n, 3)`` and points ``(n, 3)`` [m], each the origin of the frame its
        joint turns (the columns :meth:`jacobian` is built from)."""
        single = self._single
        if single is not None:
            axes = single.axes(q)  # as fk
            if axes is not None:
                return axes[0], axes[1]
        return _dhproduct.joint_axes(self.P, self.modified, q + self.P[:, _dhproduct.OFFSET])

    def links(self, theta: FloatArray) -> FloatArray:
        """Each link's own transform ``T_{i-1,i}`` ``(..., n, 4, 4)`` at the joint angles
        ``theta`` ``(..., n)`` [rad] *including* the offsets (finite, checked by the caller)."""
        theta = np.asarray(theta, dtype=np.float64)
        flat = _kernel_layout(theta.reshape(-1, self.n))
        out = np.empty((flat.shape[0], self.n, 4, 4))
        _links(self.P, self.modified, flat, out)
        return out.reshape((*theta.shape, 4, 4))
