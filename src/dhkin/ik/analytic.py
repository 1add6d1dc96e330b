"""Closed-form inverse kinematics of 6R arms with a spherical wrist and parallel J2/J3 axes.

The class (checked from the D-H table, standard convention): α1, α3, α4, α5 = ±π/2, α2 = 0,
a4 = a5 = d5 = a6 = 0; a1, a2, a3, d1, d2, d3, d4, d6, α6 and the θ offsets are free. The FANUC
M-710iC/50 (and most 6-axis industrial arms with a lateral offset d2 + d3) belong to it.

Derivation (θ = q + offset, ``T = T_base_flange``, R its rotation, p its position):

1. Wrist centre. With a6 = 0, ``T_56 = Rz(θ6)·Tz(d6)·Rx(α6)``, so the J6 axis is
   ``z5 = R·Rx(−α6)·e_z`` and the wrist centre (origin of frames 4 and 5) is ``w = p − d6·z5``.
2. Shoulder. J2 and J3 are parallel to z1, and a3, d4 lie in the plane normal to it, so in frame
   1 the wrist centre is ``(x1, y1, off)`` with ``off = d2 + d3``, and
   ``w = Rz(θ1)·(a1 + x1, −s1·off, d1 + s1·y1)`` (s1 = sign α1). Hence with
   ``r = ±sqrt(wx² + wy² − off²)`` (the *front* and *back* branches)
   ``θ1 = atan2(wy, wx) − atan2(−s1·off, r)``, ``x1 = r − a1``, ``y1 = s1·(wz − d1)``.
3. Elbow. In frame 2 the wrist centre is ``Rz(θ3)·(a3, −s3·d4)``: a planar two-link arm with
   lengths a2 and ``L3 = hypot(a3, d4)`` and the angle ``β = θ3 + φ``, ``φ = atan2(−s3·d4, a3)``.
   ``cos β = (x1² + y1² − a2² − L3²) / (2·a2·L3)``, ``β = ±acos(·)`` (the two elbow branches),
   ``θ3 = β − φ`` and ``θ2 = atan2(y1, x1) − atan2(L3·sin β, a2 + L3·cos β)``.
4. Wrist. ``M = R03ᵀ·R·Rx(−α6) = Rz(θ4)·Rx(α4)·Rz(θ5)·Rx(α5)·Rz(θ6)``; its third column is
   ``(s5·sθ5·cθ4, s5·sθ5·sθ4, −s4·s5·cθ5)``, so ``θ5 = atan2(±sqrt(m13² + m23²), −s4·s5·m33)``
   (the two wrist branches) and ``θ4 = atan2(σ·s5·m23, σ·s5·m13)`` with σ the sign chosen for
   sin θ5. θ6 follows from ``(Rz(θ4)Rx(α4)Rz(θ5)Rx(α5))ᵀ·M = Rz(θ6)``, which also holds at
   θ5 = 0, where only θ4 + θ6 is determined: there θ4 is taken from the seed and flagged.

Branch ``b = 4·shoulder + 2·elbow + wrist`` (each bit a sign choice above): shoulder 0 is
*front* (r ≥ 0: the wrist centre ahead of the J1 axis along the arm), elbow 0 is β = +acos(·),
wrist 0 is sin θ5 ≥ 0 (*noflip*). :data:`BRANCH_NAMES` names them as people see the arm: *up*
means the J3 axis above the line from the J2 axis to the wrist centre, which is elbow bit 1 for a
front shoulder and bit 0 for a back one (exactly so whenever the wrist centre is farther out
than the J2 axis; the index, not the name, is what stays continuous along a motion).

Tolerances (all documented defaults, overridable): a pose up to ``reach_tol`` = 1e-9 m beyond the
reach (arm stretched or folded, or the wrist centre closer to the J1 axis than the offset) is
solved at the boundary and flagged ``REACH_CLAMPED``; ``|sin θ5| < wrist_tol`` = 1e-10 is the
wrist singularity; a wrist-centre distance below ``sing_tol`` = 1e-7 m from the singular plane
flags the elbow or shoulder singularity. That distance comes out of a square root
(``sqrt(wx² + wy² − off²)``, ``sin(acos(·))``), so rounding alone puts it near 1e-8 m at an exact
singularity: a smaller ``sing_tol`` would miss the flag. Near those two singularities the joint
angles are ill-conditioned (an error δ in the distance turns θ1 or θ3 by about δ/off or
sqrt(δ/a2)), while the pose they reach stays exact.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np

from dhkin._validate import FloatArray, joint_vector
from dhkin._validate import transform as check_transform
from dhkin.dh import DHTable
from dhkin.errors import InvalidInputError, UnreachableError, UnsupportedRobotError
from dhkin.ik import _kernel as K

__all__ = [
    "BRANCH_NAMES",
    "ELBOW_SINGULAR",
    "REACH_CLAMPED",
    "SHOULDER_SINGULAR",
    "WRIST_SINGULAR",
    "AnalyticIK",
    "IKBatch",
    "IKSolutions",
    "flag_names",
]

WRIST_SINGULAR = K.WRIST_SINGULAR
ELBOW_SINGULAR = K.ELBOW_SINGULAR
SHOULDER_SINGULAR = K.SHOULDER_SINGULAR
REACH_CLAMPED = K.REACH_CLAMPED
_FLAG_NAMES = (
    (WRIST_SINGULAR, "wrist_singular"),
    (ELBOW_SINGULAR, "elbow_singular"),
    (SHOULDER_SINGULAR, "shoulder_singular"),
    (REACH_CLAMPED, "reach_clamped"),
)

BRANCH_NAMES: tuple[str, ...] = tuple(
    f"{('front', 'back')[s]}/{('down', 'up')[e ^ s]}/{('noflip', 'flip')[w]}"
    for s in (0, 1)
    for e in (0, 1)
    for w in (0, 1)
)


def flag_names(flags: int) -> tuple[str, ...]:
    """The names of the bits set in a solution's ``flags``."""
    return tuple(name for bit, name in _FLAG_NAMES if int(flags) & bit)


@dataclass(frozen=True)
class IKSolutions:
    """Every in-limit solution of one pose.

    Attributes:
        q: joint vectors [rad], ``(k, 6)``, in branch order then ascending 2π variants.
        branch: canonical branch index of each row, ``(k,)`` (see :data:`BRANCH_NAMES`).
        flags: bit set per row, ``(k,)``: ``WRIST_SINGULAR``, ``ELBOW_SINGULAR``,
            ``SHOULDER_SINGULAR``, ``REACH_CLAMPED``.
        n_branches: how many canonical branches reach the pose, limits aside (0: out of reach).
    """

    q: FloatArray
    branch: np.ndarray
    flags: np.ndarray
    n_branches: int

    def __len__(self) -> int:
        return len(self.q)

    @property
    def branch_names(self) -> tuple[str, ...]:
        """``"front/up/noflip"`` and so on, one per row."""
        return tuple(BRANCH_NAMES[b] for b in self.branch)

    @property
    def flag_names(self) -> tuple[tuple[str, ...], ...]:
        """The flags of each row, by name."""
        return tuple(flag_names(f) for f in self.flags)


@dataclass(frozen=True)
class IKBatch:
    """The eight canonical branches of N poses. Unpacks as ``q, valid = robot.ik_batch(T)``.

    Attributes:
        q: ``(N, 8, 6)`` [rad], angles in (−π, π]; NaN where a branch does not exist.
        valid: ``(N, 8)``: the branch reaches the pose (limits aside).
        in_limits: ``(N, 8)``: the branch exists and some 2π variant of it is within the limits.
        flags: ``(N, 8)`` bit sets (see :class:`IKSolutions`).
    """

    q: FloatArray
    valid: np.ndarray
    in_limits: np.ndarray
    flags: np.ndarray

    def __iter__(self) -> Iterator[np.ndarray]:
        return iter((self.q, self.valid))


def _is_quarter_turn(alpha: float) -> bool:
    return abs(abs(alpha) - math.pi / 2) < 1e-12


class AnalyticIK:
    """The closed-form solver of one D-H table (see the module docstring for the class).

    Args:
        table: the D-H table.
        reach_tol: [m] how far beyond the reach a pose is still solved at the boundary.
        wrist_tol: below this ``|sin θ5|`` the wrist is singular and q4 comes from the seed.
        sing_tol: [m] distance from the elbow / shoulder singularity that is flagged.
        limit_tol: [rad] a joint value this far outside its range is clipped to it.

    Raises:
        UnsupportedRobotError: the table is outside the class, saying which condition fails.
    """

    def __init__(
        self,
        table: DHTable,
        reach_tol: float = 1e-9,
        wrist_tol: float = 1e-10,
        sing_tol: float = 1e-7,
        limit_tol: float = 1e-10,
    ) -> None:
        self.table = table
        why = self._outside_class(table)
        if why:
            raise UnsupportedRobotError(table.name, f"no closed-form IK: {why}")
        j = table.joints
        P = np.zeros(K.N_PARAMS)
        P[K.P_A1], P[K.P_A2], P[K.P_A3] = j[0].a, j[1].a, j[2].a
        P[K.P_D1], P[K.P_OFF], P[K.P_D4], P[K.P_D6] = j[0].d, j[1].d + j[2].d, j[3].d, j[5].d
        P[K.P_S1], P[K.P_S3] = math.copysign(1, j[0].alpha), math.copysign(1, j[2].alpha)
        P[K.P_S4], P[K.P_S5] = math.copysign(1, j[3].alpha), math.copysign(1, j[4].alpha)
        P[K.P_SA6], P[K.P_CA6] = math.sin(j[5].alpha), math.cos(j[5].alpha)
        P[K.P_L3] = math.hypot(j[2].a, j[3].d)
        P[K.P_PHI] = math.atan2(-P[K.P_S3] * j[3].d, j[2].a)
        P[K.P_OFFSET0 : K.P_OFFSET0 + 6] = table.theta_offset
        P[K.P_REACH_TOL], P[K.P_WRIST_TOL], P[K.P_SING_TOL] = reach_tol, wrist_tol, sing_tol
        P[K.P_ORTHO_TOL] = 1e-6
        P[K.P_LOWER : K.P_LOWER + 6] = table.lower
        P[K.P_UPPER : K.P_UPPER + 6] = table.upper
        P[K.P_LIMIT_TOL], P[K.P_DUP_TOL] = limit_tol, 1e-9
        self.params = P

    @staticmethod
    def _outside_class(table: DHTable) -> str:
        if table.convention != "standard":
            return "the solver needs a standard (distal) D-H table"
        if table.n != 6:
            return f"it has {table.n} joints, not 6"
        j = table.joints
        checks = [
            (_is_quarter_turn(j[0].alpha), "α1 must be ±90°"),
            (abs(j[1].alpha) < 1e-12, "α2 must be 0 (J2 and J3 parallel)"),
            (_is_quarter_turn(j[2].alpha), "α3 must be ±90°"),
            (_is_quarter_turn(j[3].alpha), "α4 must be ±90° (spherical wrist)"),
            (_is_quarter_turn(j[4].alpha), "α5 must be ±90° (spherical wrist)"),
            (abs(j[3].a) < 1e-12 and abs(j[4].a) < 1e-12, "a4 and a5 must be 0 (spherical wrist)"),
            (abs(j[4].d) < 1e-12, "d5 must be 0 (spherical wrist)"),
            (abs(j[5].a) < 1e-12, "a6 must be 0 (the flange on the J6 axis)"),
            (abs(j[1].a) > 1e-9 and math.hypot(j[2].a, j[3].d) > 1e-9, "a2 and (a3, d4) non-zero"),
        ]
        return "; ".join(msg for ok, msg in checks if not ok)

    # ------------------------------------------------------------------ inputs
    def _pose(self, T: Any) -> FloatArray:
        """Fast path for a C-contiguous float (4, 4) array; the full check otherwise."""
        if type(T) is np.ndarray and T.shape == (4, 4) and T.dtype == np.float64:
            return T
        return np.ascontiguousarray(check_transform(T, "T"))

    def _seeds(self, q_seed: Any) -> tuple[float, float]:
        if q_seed is None:
            return 0.0, 0.0
        seed = joint_vector(q_seed, 6, "q_seed", batch=False)
        return float(seed[0]), float(seed[3])

    def _raise_bad_pose(self, T: Any, argument: str = "T") -> None:
        check_transform(T, argument, batch=np.ndim(T) == 3)  # raises with the full message
        raise InvalidInputError(argument, T, "a finite homogeneous transform")  # pragma: no cover

    # ------------------------------------------------------------------ solving
    def _solve(self, T: Any, q_seed: Any) -> tuple[int, FloatArray, Any]:
        """The kernel's ``(n_branches, rows, info)`` for one pose, or the error for a bad one."""
        seed1, seed4 = self._seeds(q_seed)
        status, n_branches, rows, info = K.solve_all(self._pose(T), self.params, seed1, seed4)
        if status != K.OK:
            self._raise_bad_pose(T)
        return int(n_branches), rows, info

    def solutions(self, T: Any, q_seed: Any = None) -> IKSolutions:
        """Every in-limit joint vector reaching ``T`` [m] (see :class:`IKSolutions`)."""
        n_branches, rows, info = self._solve(T, q_seed)
        return IKSolutions(rows, info[:, 0].copy(), info[:, 1].astype(np.uint8), n_branches)

    def all(self, T: Any, q_seed: Any = None) -> FloatArray:
        """``(k, 6)`` joint vectors [rad]: :meth:`solutions` without the labels."""
        return self._solve(T, q_seed)[1]

    def nearest(self, T: Any, q_near: Any, weights: Any = None) -> FloatArray:
        """The in-limit solution nearest to ``q_near`` [rad] in the weighted joint distance
        ``sqrt(Σ wᵢ·(qᵢ − q_nearᵢ)²)`` (weights default to 1; no wrapping: a 2π variant is another
        position of the joint).

        Raises:
            UnreachableError: ``reason="out_of_reach"`` when no branch reaches ``T``,
                ``"outside_limits"`` when branches exist but none within the joint limits.
        """
        q_near = joint_vector(q_near, 6, "q_near", batch=False)
        if weights is None:
            w = np.ones(6)
        else:
            w = joint_vector(weights, 6, "weights", batch=False)
            if np.any(w < 0) or not np.any(w > 0):
                raise InvalidInputError("weights", weights, "6 non-negative weights, not all 0")
        sol = self.solutions(T, q_near)
        if len(sol) == 0:
            if sol.n_branches == 0:
                raise UnreachableError(
                    "out_of_reach", "T: the pose is out of reach (no branch reaches it)"
                )
            raise UnreachableError(
                "outside_limits",
                f"T: {sol.n_branches} branch(es) reach the pose, but none within the joint limits",
            )
        d = ((sol.q - q_near) ** 2) @ w
        return sol.q[int(np.argmin(d))].copy()

    def batch(self, T: Any, q_seed: Any = None) -> IKBatch:
        """The eight canonical branches of ``T`` ``(N, 4, 4)`` (see :class:`IKBatch`)."""
        if not (
            type(T) is np.ndarray
            and T.ndim == 3
            and T.shape[1:] == (4, 4)
            and T.dtype == np.float64
            and T.flags.c_contiguous
        ):
            T = np.ascontiguousarray(check_transform(T, "T", batch=True))
        seed1, seed4 = self._seeds(q_seed)
        n = T.shape[0]
        Q = np.empty((n, 8, 6))
        valid = np.empty((n, 8), dtype=np.bool_)
        in_limits = np.empty((n, 8), dtype=np.bool_)
        flags = np.empty((n, 8), dtype=np.uint8)
        status = np.empty(n, dtype=np.int64)
        K.solve_batch(T, self.params, seed1, seed4, Q, valid, flags, in_limits, status)
        if np.any(status != K.OK):
            self._raise_bad_pose(T)
        return IKBatch(Q, valid, in_limits, flags)
