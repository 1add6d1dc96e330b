"""The Raghavan–Roth elimination of a 6R loop, in the eigenvalue form of Manocha and Canny.

Read at places 0..5 (see :class:`~dhkin.ik._loop.Formulation`), the loop
``Z(θ0)·K0·Z(θ1)·K1···Z(θ5)·K5 = I`` splits as

    ``Z(θ2)·K2·Z(θ3)·K3·Z(θ4)·K4 = (Z(θ0)·K0·Z(θ1)·K1)⁻¹·K5⁻¹·Z(θ5)⁻¹``.

A point ``p`` and the direction ``l`` of the place-5 axis (fixed by ``Z(θ5)``) are equal on both
sides, and so are the fourteen Raghavan–Roth quantities ``p``, ``l``, ``p·p``, ``p·l``,
``p × l`` and ``(p·p)·l − 2·(p·l)·p``. Each is, on the left, a linear combination of the 9 power
products of ``(1, cos θ3, sin θ3)`` and ``(1, cos θ4, sin θ4)`` with coefficients of the form
``a + b·cos θ2 + c·sin θ2``, and on the right one of the 9 products of ``(1, cos θ0, sin θ0)``
and ``(1, cos θ1, sin θ1)``. The coefficients are exact for the given loop and read off by
sampling each angle at 0, 2π/3 and 4π/3 (three samples determine a sinusoid of first order;
27 evaluations on the left, 9 on the right; no fit, no search).

Moving the right side's constant to the left, ``P(θ2)·μ(θ3, θ4) = Q·ν(θ0, θ1)`` with ``Q``
``14 × 8``; the 6 combinations of rows that annihilate ``Q`` (its left null space) leave six
equations in θ2, θ3, θ4 alone. In the half angles ``xᵢ = tan(θᵢ/2)``, multiplied out by
``(1 + x²)`` for each angle, they are bilinear-quadratic: ``Σ(x2)·[x3ⁱ x4ʲ]_{i,j≤2} = 0``,
``Σ`` quadratic in ``x2``. The six equations and the same multiplied by ``x3`` are twelve in
the twelve monomials ``x3ⁱ x4ʲ`` (i ≤ 3, j ≤ 2): ``M(x2)·w = 0`` with
``M(x) = A·x² + B·x + C``. Its determinant has degree 24 in x2, of which 8 roots are the
spurious ``x2 = ±i`` (the half-angle factors); the real ones are among the roots of the
``24 × 24`` generalised eigenproblem of the companion pencil (a singular ``A``, θ2 = π, is an
infinite eigenvalue, handled in homogeneous form). The eigenvector is ``w`` (a monomial
vector): θ3 and θ4 are ratios of its entries; θ0 and θ1 follow from ``Q·ν = P·μ`` by least
squares and θ5 from the loop. Eigenvalues that coincide (two solutions sharing θ2) are split
by the shift structure of their common null space.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.linalg
import scipy.linalg.lapack

from dhkin._validate import FloatArray
from dhkin.geometry import wrap_angle
from dhkin.ik._loop import _rz, rigid_inverse

_GRID = np.array([0.0, 2.0 * math.pi / 3.0, 4.0 * math.pi / 3.0])
# the values of the basis (1, cos, sin) at the grid angles, and the map back to coefficients
_V = np.column_stack([np.ones(3), np.cos(_GRID), np.sin(_GRID)])
_VINV = np.linalg.inv(_V)
# (1 + x²)·(1, cos θ, sin θ) in the powers (1, x, x²) of x = tan(θ/2)
_HALF = np.array([[1.0, 0.0, 1.0], [1.0, 0.0, -1.0], [0.0, 2.0, 0.0]])
_RZ_GRID = _rz(_GRID)
_SPLIT = np.kron(_HALF, _HALF)  # (9 sinusoid products) -> (9 monomials x3^i x4^j, i, j <= 2)
_IMAG_TOL = 1e-6  # |Im x| / (1 + |x|²): a real eigenvalue to rounding (polishing decides)
_CLUSTER_TOL = 1e-7  # [rad] eigen-angles this close share their null space
_TWO_PI = 2.0 * math.pi
_SINGULAR_RTOL = 1e-13  # M(x) this close to singular at an arbitrary x: det M ≡ 0
_NULL_RTOL = 1e-9  # singular values of M(θ2) below this (relative) span its null space
_MONOMIAL_TOL = 1e-10  # 1 − |cos| between an eigenvector and its monomial vector
_CLUSTER_MAX = 4  # more coinciding eigenvalues than this: a singular pencil, not a cluster
_NEAR_REAL = 1e-3  # |Im x| / (1 + |x|²) of a complex pair that may be two close real roots
_DGGEV = scipy.linalg.lapack.dggev
# its workspace for the 24 × 24 pencil, asked once (LAPACK's own answer to lwork = −1)
_LWORK = int(_DGGEV(np.eye(24), np.eye(24), compute_vl=0, compute_vr=1, lwork=-1)[-2][0])


def _quantities(p: FloatArray, u: FloatArray) -> FloatArray:
    """The 14 Raghavan–Roth quantities of points ``p`` and directions ``l`` ``(..., 3)``."""
    pp = np.einsum("...i,...i->...", p, p)[..., None]
    pl = np.einsum("...i,...i->...", p, u)[..., None]
    p0, p1, p2, u0, u1, u2 = p[..., 0], p[..., 1], p[..., 2], u[..., 0], u[..., 1], u[..., 2]
    cross = np.stack([p1 * u2 - p2 * u1, p2 * u0 - p0 * u2, p0 * u1 - p1 * u0], axis=-1)
    return np.concatenate([p, u, pp, pl, cross, pp * u - 2.0 * pl * p], axis=-1)


def _apply(T: FloatArray, p: FloatArray, u: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Point ``p`` and direction ``l`` ``(..., 3)`` mapped by the rigid transform ``T``."""
    R, t = T[:3, :3], T[:3, 3]
    return p @ R.T + t, u @ R.T


def _turn(p: FloatArray, u: FloatArray, R: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Points and directions ``(..., 3)`` turned by each of the rotations ``R`` ``(3, 3, 3)``:
    a new leading axis of length 3 (the grid angle)."""
    return np.einsum("gij,...j->g...i", R, p), np.einsum("gij,...j->g...i", R, u)


@dataclass(frozen=True)
class Equations:
    """``P(θ2)·μ(θ3, θ4) = Q·ν(θ0, θ1)``, rows normalised.

    Attributes:
        P: ``(14, 9, 3)``: row, product of θ3/θ4 sinusoids (θ3 major), sinusoid of θ2.
        Q: ``(14, 8)``: row, product of θ0/θ1 sinusoids (θ0 major) without the constant.
        norm: ``(14,)``: the factor each row was divided by.
    """

    P: FloatArray
    Q: FloatArray
    norm: FloatArray


def equations(K: FloatArray) -> Equations:
    """The equations of the loop ``K`` ``(6, 4, 4)`` (a formulation's transforms)."""
    # left: Z(θ2)·K2·Z(θ3)·K3·Z(θ4)·K4 applied to the place-5 axis (origin and z of K4)
    p, u = K[4][:3, 3], K[4][:3, 2]
    p, u = _turn(p, u, _RZ_GRID)  # θ4
    p, u = _apply(K[3], p, u)
    p, u = _turn(p, u, _RZ_GRID)  # θ3 (axes: θ3, θ4)
    p, u = _apply(K[2], p, u)
    p, u = _turn(p, u, _RZ_GRID)  # θ2 (axes: θ2, θ3, θ4)
    F = _quantities(p, u)  # (3, 3, 3, 14)
    left = np.einsum("ai,bj,ck,ijkf->fbca", _VINV, _VINV, _VINV, F).reshape(14, 9, 3)
    # right: K1⁻¹·Z(−θ1)·K0⁻¹·Z(−θ0) applied to K5⁻¹'s origin and z
    K5i = rigid_inverse(K[5])
    p, u = K5i[:3, 3], K5i[:3, 2]
    p, u = _turn(p, u, _RZ_GRID.transpose(0, 2, 1))  # θ0
    p, u = _apply(rigid_inverse(K[0]), p, u)
    p, u = _turn(p, u, _RZ_GRID.transpose(0, 2, 1))  # θ1 (axes: θ1, θ0)
    p, u = _apply(rigid_inverse(K[1]), p, u)
    G = _quantities(p, u)  # (3, 3, 14): θ1, θ0
    right = np.einsum("ai,bj,jif->fab", _VINV, _VINV, G).reshape(14, 9)
    left[:, 0, 0] -= right[:, 0]
    Q = right[:, 1:]
    norm = np.sqrt((left**2).sum(axis=(1, 2)) + (Q**2).sum(axis=1))
    norm[norm == 0] = 1.0
    return Equations(left / norm[:, None, None], Q / norm[:, None], norm)


@dataclass(frozen=True)
class Pencil:
    """``M(x) = A·x² + B·x + C`` ``(12, 12)`` and what it was made from.

    Attributes:
        eqs: the equations.
        A, B, C: the coefficients of ``M``.
        q_rank: the numerical rank of ``Q`` (8 for a formulation that can be used).
        q_cond: the ratio of the smallest to the largest singular value of ``Q``.
        shift: [rad] ``M`` is in ``θᵢ − shift[i − 2]`` for θ2, θ3, θ4 (see :data:`SHIFT`).
    """

    eqs: Equations
    A: FloatArray
    B: FloatArray
    C: FloatArray
    q_rank: int
    q_cond: float
    shift: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @cached_property
    def q_pinv(self) -> FloatArray:
        """The pseudo-inverse of ``Q`` ``(8, 14)``: θ0 and θ1 of every candidate by least
        squares."""
        pinv: FloatArray = np.asarray(np.linalg.pinv(self.eqs.Q), dtype=np.float64)
        return pinv


#: [rad] the half angles are taken of θ2, θ3, θ4 less these (a change of variable): the
#: infinite root ``x = tan(θ/2) = ∞`` is then at θ = π + shift, not at the θ = π (or 0, ±π/2)
#: of the poses people name, where a joint at π would also make several roots infinite at once
SHIFT = (0.6180339887, 0.4142135624, 0.7320508076)


def _turn_basis(phi: float) -> FloatArray:
    """``R`` with ``(1, cos θ, sin θ) = R·(1, cos θ', sin θ')`` for θ = θ' + ``phi``."""
    c, s = math.cos(phi), math.sin(phi)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


_SHIFT_2 = _turn_basis(SHIFT[0])
# θ3 and θ4's sinusoids in their shifted angles, then in half-angle monomials: one 9 × 9 map
_SHIFT_SPLIT = np.kron(_turn_basis(SHIFT[1]), _turn_basis(SHIFT[2])) @ _SPLIT


def pencil(K: FloatArray) -> Pencil:
    """The ``12 × 12`` matrix polynomial of the loop ``K`` (see the module docstring)."""
    eqs = equations(K)
    U, s, _ = np.linalg.svd(eqs.Q)
    rank = int((s > 1e-10 * s[0]).sum()) if s[0] > 0 else 0
    N = U[:, rank:].T  # the left null space of Q: (14 - rank, 14)
    S = np.einsum("nf,fmc->nmc", N, eqs.P)  # (rows, 9, 3) in θ2's (1, cos, sin)
    if S.shape[0] > 6:  # Q rank-deficient: the six strongest combinations
        Uf, _, _ = np.linalg.svd(S.reshape(S.shape[0], -1), full_matrices=False)
        S = np.einsum("nk,nmc->kmc", Uf[:, :6], S)
    # in the shifted angles, θ3 and θ4 in half-angle monomials (i major)
    S = np.einsum("nmc,mk,cd->nkd", S, _SHIFT_SPLIT, _SHIFT_2)
    # θ2's (1, cos, sin)·(1 + x²) in powers of x: x⁰: 1 + cos, x¹: 2 sin, x²: 1 − cos
    coeffs = [S[..., 0] + S[..., 1], 2.0 * S[..., 2], S[..., 0] - S[..., 1]]
    mats = []
    for Sx in coeffs:  # (6, 9) -> (12, 12): the equations, then the same times x3
        M = np.zeros((12, 12))
        for shift in (0, 1):
            M[6 * shift : 6 * shift + 6, 3 * shift : 3 * shift + 9] = Sx
        mats.append(M)
    C, B, A = mats
    q_cond = float(s[-1] / s[0]) if s[0] > 0 else 0.0
    return Pencil(eqs, A, B, C, rank, q_cond, SHIFT)


def regular(pen: Pencil) -> bool:
    """Whether the pencil's determinant is not identically zero: ``M`` is of full rank (to
    :data:`_SINGULAR_RTOL`) at an angle no pose singles out."""
    sv = np.linalg.svd(_m_at(pen, 0.1234567), compute_uv=False)
    return bool(sv[0] > 0 and sv[-1] > _SINGULAR_RTOL * sv[0])


def _homogeneous_angles(num: np.ndarray, den: np.ndarray) -> FloatArray:
    """θ [rad] with tan(θ/2) = num/den, for real ratios given in homogeneous form (den = 0:
    θ = π), elementwise: each pair is first turned by the phase of its larger member, so that
    a complex pair (an eigenvector's entries, an eigenvalue) gives the angle of its ratio."""
    num, den = np.asarray(num), np.asarray(den)
    ref = np.where(np.abs(num) > np.abs(den), num, den)
    phase = np.conj(ref) / np.where(ref != 0, np.abs(ref), 1.0)
    return np.asarray(2.0 * np.arctan2((num * phase).real, (den * phase).real))


def _monomial_angles(w: FloatArray) -> tuple[float, float]:
    """θ3 and θ4 [rad] from a monomial vector ``w`` (12 entries ``x3ⁱ x4ʲ``, i ≤ 3, j ≤ 2)."""
    W = w.reshape(4, 3)
    i3, j3 = np.unravel_index(np.argmax(np.abs(W[:3]) ** 2 + np.abs(W[1:]) ** 2), (3, 3))
    i4, j4 = np.unravel_index(np.argmax(np.abs(W[:, :2]) ** 2 + np.abs(W[:, 1:]) ** 2), (4, 2))
    t3, t4 = _homogeneous_angles(np.array([W[i3 + 1, j3], W[i4, j4 + 1]]),
                                 np.array([W[i3, j3], W[i4, j4]]))  # fmt: skip
    return float(t3), float(t4)


def _m_at(pen: Pencil, theta2: float) -> FloatArray:
    """``M`` at the (shifted) angle θ2 in its sinusoids, ``M(x)/(1 + x²)``: θ2 = π is no
    special case."""
    c, s = math.cos(theta2), math.sin(theta2)
    M: FloatArray = 0.5 * ((1 + c) * pen.C + s * pen.B + (1 - c) * pen.A)
    return M


def _nullity(M: FloatArray) -> tuple[int, FloatArray]:
    """The numerical nullity of ``M`` (at least 1) and its right singular vectors (rows of
    ``Vh``, the null space last)."""
    _, sv, Vh = np.linalg.svd(M)
    k = int((sv <= _NULL_RTOL * sv[0]).sum()) if sv[0] > 0 else 12
    return max(k, 1), Vh


def _split_cluster(pen: Pencil, theta2: float, k: int) -> list[tuple[float, float]]:
    """θ3, θ4 of the ``k`` solutions sharing θ2: the null space of ``M(x2)`` is spanned by their
    monomial vectors, and multiplying by x3 shifts its rows (an eigenproblem of size k)."""
    _, Vh = _nullity(_m_at(pen, theta2))
    N = Vh[-k:].conj().T  # (12, k)
    rows = np.arange(12).reshape(4, 3)
    low, up = N[rows[:3].ravel()], N[rows[1:].ravel()]
    X = np.linalg.lstsq(low, up, rcond=None)[0]
    _, V = np.linalg.eig(X)
    return [_monomial_angles(N @ V[:, m]) for m in range(k)]


def _eig(L0: FloatArray, L1: FloatArray) -> tuple[np.ndarray, FloatArray, FloatArray]:
    """The generalised eigenvalues of ``L0 − x·L1`` (``(24, 24)``, Fortran order; both are
    overwritten) in homogeneous form ``(α, β)`` (``α`` complex, ``β`` real) and LAPACK's right
    eigenvectors (a complex pair's real and imaginary parts in consecutive columns, not
    normalised): ``dggev`` called as ``scipy.linalg.eig`` calls it, without its workspace query
    and its normalisation of every column."""
    alphar, alphai, beta, _, vr, _, info = _DGGEV(
        L0, L1, compute_vl=0, compute_vr=1, lwork=_LWORK, overwrite_a=1, overwrite_b=1
    )
    if info < 0:  # an argument LAPACK refused: a defect here, not a pose it cannot solve
        raise ValueError(f"dggev: argument {-info} is invalid")
    if info > 0:  # as scipy.linalg.eig: QZ did not converge, no eigenvalue is trusted
        raise scipy.linalg.LinAlgError(f"generalized eig algorithm (ggev) failed: info {info}")
    return alphar + 1j * alphai, beta, vr


def _eigenvector(vr: FloatArray, imag: FloatArray, m: int) -> np.ndarray:
    """The right eigenvector ``m`` of :func:`_eig`'s ``vr`` (complex for a complex pair)."""
    if imag[m] == 0:
        return vr[:, m]
    if imag[m] > 0:
        return vr[:, m] + 1j * vr[:, m + 1]
    return vr[:, m - 1] - 1j * vr[:, m]


def candidates(pen: Pencil) -> tuple[list[tuple[float, float, float]], bool]:
    """``(θ2, θ3, θ4)`` [rad] of every real eigenvalue of the pencil ``pen`` (the shift of its
    variables added back), and whether they are certain: every real eigenvalue simple (no
    other within :data:`_CLUSTER_TOL`) with a clean monomial eigenvector, and no complex pair
    near the real axis (``|Im x| / (1 + |x|²)`` between :data:`_IMAG_TOL` and
    :data:`_NEAR_REAL`: a pair of close real roots that rounding may have made complex)."""
    n = 12
    L0 = np.zeros((2 * n, 2 * n), order="F")
    L0[:n, n:] = np.eye(n)
    L0[n:, :n], L0[n:, n:] = -pen.C, -pen.B
    L1 = np.asfortranarray(np.eye(2 * n))
    L1[n:, n:] = pen.A
    alpha, beta, vecs = _eig(L0, L1)
    # real to rounding: |Im x| / (1 + |x|²) = |Im α|·|β| / (|α|² + β²) small
    scale = alpha.real**2 + alpha.imag**2 + beta**2
    imag = np.abs(alpha.imag * beta)
    real = (scale > 0) & (imag <= _IMAG_TOL * scale)
    certain = not ((scale > 0) & ~real & (imag <= _NEAR_REAL * scale)).any()
    angles = wrap_angle(_homogeneous_angles(alpha, beta))  # x = tan(θ/2) = α/β
    found: list[tuple[float, int]] = sorted(
        (float(angles[m]), int(m)) for m in np.flatnonzero(real)
    )
    # roots on both sides of ±π are neighbours: bring the last ones round to the front
    while len(found) > 1 and found[0][0] + _TWO_PI - found[-1][0] <= _CLUSTER_TOL:
        t, m = found.pop()
        found.insert(0, (t - _TWO_PI, m))
    out: list[tuple[float, float, float]] = []
    i = 0
    while i < len(found):
        j = i + 1
        while j < len(found) and found[j][0] - found[j - 1][0] <= _CLUSTER_TOL:
            j += 1
        theta2 = float(np.mean([t for t, _ in found[i:j]]))
        clean = False
        if j - i == 1 or j - i > _CLUSTER_MAX:  # one root, or a degenerate pencil's pile
            for _, m in found[i:j]:
                z = _eigenvector(vecs, alpha.imag, m)
                w = z[:n] if np.linalg.norm(z[:n]) >= np.linalg.norm(z[n:]) else z[n:]
                t3, t4 = _monomial_angles(w)
                out.append((found[i][0] if j - i > 1 else theta2, t3, t4))
                clean = j - i == 1 and _is_monomial(w, t3, t4)
        # several solutions may share θ2 though the eigenvalues do not show it (a multiple
        # eigenvalue of a special arm's pose splits, or is one): then the eigenvector is a
        # mixture of their monomial vectors, and M(θ2)'s null space is split instead
        certain = certain and clean
        k = 1 if clean or j - i > _CLUSTER_MAX else max(j - i, _nullity(_m_at(pen, theta2))[0])
        if 1 < k <= _CLUSTER_MAX:
            out.extend((theta2, t3, t4) for t3, t4 in _split_cluster(pen, theta2, k))
        i = j
    s2, s3, s4 = pen.shift
    return [(t2 + s2, t3 + s3, t4 + s4) for t2, t3, t4 in out], certain


def _is_monomial(w: FloatArray, t3: float, t4: float) -> bool:
    """Whether ``w`` is (to :data:`_MONOMIAL_TOL`) the monomial vector of θ3 = ``t3``, θ4 =
    ``t4``: ``x3ⁱ x4ʲ`` in homogeneous form, ``sin(θ/2)ⁱ cos(θ/2)^(d−i)``."""
    s3, c3, s4, c4 = math.sin(t3 / 2), math.cos(t3 / 2), math.sin(t4 / 2), math.cos(t4 / 2)
    v = np.outer([c3**3, s3 * c3**2, s3**2 * c3, s3**3], [c4**2, s4 * c4, s4**2]).ravel()
    v /= np.linalg.norm(v)
    u = w / np.linalg.norm(w)
    return bool(1.0 - abs(np.vdot(v, u)) <= _MONOMIAL_TOL)


def back_substitute(pen: Pencil, K: FloatArray, angles: FloatArray) -> FloatArray:
    """The six angles ``θ0..θ5`` [rad] ``(m, 6)`` of the loop ``K`` at places 0..5 from the
    ``(m, 3)`` angles θ2, θ3, θ4 of ``m`` candidates."""
    t = np.asarray(angles, dtype=np.float64).reshape(-1, 3)
    c, s = np.cos(t), np.sin(t)
    ones = np.ones(len(t))
    b2, b3, b4 = (np.stack([ones, c[:, i], s[:, i]], axis=1) for i in range(3))
    b34 = (b3[:, :, None] * b4[:, None, :]).reshape(-1, 9)  # kron(b3, b4), row by row
    rhs = np.einsum("fkc,mc,mk->mf", pen.eqs.P, b2, b34)
    nu = rhs @ pen.q_pinv.T  # least squares, (θ0 major) without the constant
    theta = np.empty((len(t), 6))
    theta[:, 0] = np.arctan2(nu[:, 5], nu[:, 2])  # (sin θ0, 1) at 2·3 + 0 − 1, (cos θ0, 1) at 2
    theta[:, 1] = np.arctan2(nu[:, 1], nu[:, 0])  # (1, sin θ1) at 2 − 1, (1, cos θ1) at 1 − 1
    theta[:, 2:5] = t
    T = np.broadcast_to(np.eye(4), (len(t), 4, 4)).copy()
    Rz = _rz(theta[:, :5])  # (m, 5, 3, 3)
    for place in range(5):
        T[:, :3, :3] = T[:, :3, :3] @ Rz[:, place]
        T = T @ K[place]
    # Z(θ5)·K5 = T⁻¹: Z(θ5) is the rotation part of (K5·T)⁻¹, the transpose of K5·T's
    R = K[5][:3, :3] @ T[:, :3, :3]
    theta[:, 5] = np.arctan2(R[:, 0, 1] - R[:, 1, 0], R[:, 0, 0] + R[:, 1, 1])
    return theta
