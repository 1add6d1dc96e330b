"""Closed-form inverse kinematics of 6R arms with a spherical wrist and parallel J2/J3 axes.

The class (checked from the D-H table, standard convention): α1, α3, α4, α5 = ±π/2, α2 = 0 or
π, a4 = a5 = d5 = a6 = 0; a1, a2, a3, d1, d2, d3, d4, d6, α6 and the θ offsets are free. The FANUC
M-710iC/50 (and most 6-axis industrial arms, with or without a lateral offset d2 + d3) belong to
it. Two exact rewrites bring other tables to that form before solving:

* a modified (Craig) table: ``Rx(α0)·Tx(a0)·Π[Rz(θi)·Tz(di)·Rx(αi)·Tx(ai)]·Rz(θ6)·Tz(d6)``, and
  Tx, Rx commute, so row i + 1's twist and length belong to the standard link i, ``Rx(α0)·Tx(a0)``
  is a constant base transform and the standard α6 = a6 = 0 (Craig's Puma 560 is in the class);
* α2 = π (J3 turning the other way, still parallel to J2):
  ``Rx(π)·Rz(θ3)·Tz(d3)·Tx(a3)·Rx(α3) = Rz(−θ3)·Tz(−d3)·Tx(a3)·Rx(α3 + π)``, so the solver uses
  θ3' = −θ3, d3' = −d3, α3' = α3 + π and maps q3 back.

Twists need only be within ``twist_tol`` (default 1e-4 rad) of their ideal values. A table that
deviates by more than 1e-12 rad (a table in radians printed to 4 decimals: 1.5708 is 3.7e-6 from
π/2) is not exactly in the class, so the closed form is solved on the ideal twists and each row is
then polished by Newton steps on the *true* table until its FK residual (largest entry of
``|T_base_flange(q) − T|``) stops halving; a row whose residual stays above ``polish_tol``
(1e-10) is flagged ``APPROXIMATE`` and kept, so the caller sees it rather than losing it. Branches
of the true table that the ideal one lacks (possible only within about the deviation of the reach
boundary or a singularity) are not found.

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

Shoulder singularity without lateral offset (d2 + d3 = 0 and the wrist centre within 1e-10 m of
the J1 axis): every q1 reaches the pose (with its own q4, q5, q6), a one-parameter family. Each
branch then returns one representative: q1 = the seed's when that row is within the limits,
otherwise the in-limit value nearest to the seed's on a 0.5° grid over one turn of the J1 range
(an in-limit stretch of q1 narrower than the grid step can be missed); the rows are flagged
``SHOULDER_SINGULAR`` and the front and back branches coincide.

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
from dataclasses import dataclass
from typing import Any

import numpy as np

from dhkin import _controllers, _dhproduct
from dhkin._validate import FloatArray
from dhkin.dh import DHTable
from dhkin.errors import DhkinError, NotBuiltError, UnsupportedKind, UnsupportedRobotError
from dhkin.geometry import meeting_point, wrap_angle

try:  # built at install
    from dhkin.ik import _native as K
except ImportError as exc:  # a source tree used without building it
    raise NotBuiltError("dhkin.ik._native") from exc
from dhkin.ik.base import (
    _MAX_ROWS,
    ClosedFormIK,
    check_tolerances,
    reach_bound,
)
from dhkin.ik.base import require_batch_memory as require_batch_memory

# the results and their flags, importable from here as from dhkin.ik.results
from dhkin.ik.results import APPROXIMATE as APPROXIMATE
from dhkin.ik.results import BRANCH_NAMES as BRANCH_NAMES
from dhkin.ik.results import ELBOW_SINGULAR as ELBOW_SINGULAR
from dhkin.ik.results import REACH_CLAMPED as REACH_CLAMPED
from dhkin.ik.results import SHOULDER_SINGULAR as SHOULDER_SINGULAR
from dhkin.ik.results import WRIST_SINGULAR as WRIST_SINGULAR
from dhkin.ik.results import IKBatch as IKBatch
from dhkin.ik.results import IKSolutions as IKSolutions
from dhkin.ik.results import flag_names as flag_names
from dhkin.tolerances import (
    COLLINEAR_TOL,
    DEGENERATE_TOL,
    DUPLICATE_TOL,
    IK_FREE_TOL,
    IK_LIMIT_TOL,
    IK_POLISH_ABOVE,
    IK_POLISH_TOL,
    IK_REACH_TOL,
    IK_SING_TOL,
    IK_TWIST_TOL,
    IK_WRIST_TOL,
    ROTATION_ATOL,
)

_POLISH_ABOVE = (
    IK_POLISH_ABOVE  # [rad] twist deviations up to this are solved as exact (effect ≲ 1e-12 m)
)
_Q1_STEP = math.radians(0.5)  # [rad] grid step of the free q1 at the shoulder singularity


def _deviation(alpha: float, ideals: tuple[float, ...]) -> tuple[float, float]:
    """The ideal twist nearest to ``alpha`` and ``|alpha − ideal|`` modulo 2π [rad]."""
    best = min(ideals, key=lambda v: abs(wrap_angle(alpha - v)))
    return best, abs(wrap_angle(alpha - best))


@dataclass(frozen=True)
class _Equivalent:
    """The standard table the kernels solve, equal in FK to the given one (see AnalyticIK)."""

    alpha: FloatArray  # true twists [rad]
    a: FloatArray  # [m]
    d: FloatArray  # [m]
    sign: FloatArray  # θ'ⱼ = signⱼ·(qⱼ + offsetⱼ)
    base_inv: FloatArray | None  # 4×4 inverse of the constant base transform, or None
    labels: tuple[str, ...]  # how each twist is named in messages


def _equivalent(table: DHTable, twist_tol: float) -> _Equivalent:
    alpha, a, d = table.alpha, table.a, table.d
    base_inv = None
    if table.convention == "modified" and table.n == 6:
        # Rx(α0)·Tx(a0) · Π [Rz(θi)·Tz(di)·Rx(αi)·Tx(ai)] · Rz(θ6)·Tz(d6): Tx and Rx commute, so
        # row i + 1's twist and length are the standard link i's, and Rx(α0)·Tx(a0) is a base
        ca, sa = math.cos(alpha[0]), math.sin(alpha[0])
        base = np.array([[1, 0, 0, a[0]], [0, ca, -sa, 0], [0, sa, ca, 0], [0, 0, 0, 1.0]])
        base_inv = np.linalg.inv(base)
        base_inv[3] = (0.0, 0.0, 0.0, 1.0)  # exactly: the inverse of a rigid transform
        alpha, a = np.append(alpha[1:], 0.0), np.append(a[1:], 0.0)
        labels = tuple(f"α{i + 1} (joint[{i + 1}].alpha of the modified table)" for i in range(6))
    else:
        alpha, a = alpha.copy(), a.copy()
        labels = tuple(f"α{i + 1}" for i in range(table.n))
    d = d.copy()
    sign = np.ones(table.n)
    if table.n == 6 and abs(wrap_angle(alpha[1] - math.pi)) <= twist_tol:
        # α2 = 180°: J3 turns the other way. Rx(π)·Rz(θ3)·Tz(d3)·Tx(a3)·Rx(α3)
        # = Rz(−θ3)·Tz(−d3)·Tx(a3)·Rx(α3 + π), exactly
        alpha[1] = wrap_angle(alpha[1] - math.pi)
        alpha[2] = wrap_angle(alpha[2] + math.pi)
        d[2] = -d[2]
        sign[2] = -1.0
    return _Equivalent(alpha, a, d, sign, base_inv, labels)


def _joint_axes(table: DHTable, q: FloatArray) -> tuple[Any, Any]:
    """Unit directions and points ``(6, 3)`` of the joint axes at ``q`` [rad], in the table's
    base frame [m] (:func:`dhkin._dhproduct.joint_axes`), or ``(None, None)`` for a non-6R
    table."""
    if table.n != 6:
        return None, None
    P = table._parameters
    return _dhproduct.joint_axes(P, table.convention == "modified",
                                  np.asarray(q) + P[:, _dhproduct.OFFSET])  # fmt: skip


def _elbow_above(u: FloatArray, p: FloatArray) -> bool | None:
    """Whether the J3 axis is above the line from the J2 axis to the wrist centre (axes ``u``,
    points ``p`` from :func:`_joint_axes`), or None where that is not clear: the wrist centre not
    ahead of the J2 axis by more than it is above or below it, or the elbow nearly straight."""
    n2 = u[1]
    w_c = meeting_point(p[3], u[3], p[4], u[4])

    def in_plane(x: FloatArray) -> FloatArray:
        return x - ((x - p[1]) @ n2) * n2

    up_dir = u[0] - (u[0] @ n2) * n2
    norm_up = float(np.linalg.norm(up_dir))
    if norm_up < 0.5:
        return None
    up_dir = up_dir / norm_up
    line = in_plane(w_c) - in_plane(p[1])
    ahead = in_plane(p[1]) - in_plane(p[0] + ((p[1] - p[0]) @ u[0]) * u[0])
    out = float(line @ ahead) / max(float(np.linalg.norm(ahead)), 1e-12)
    rise = float(line @ up_dir)
    if out <= abs(rise) or out <= 0.0:
        return None
    to_j3 = in_plane(p[2]) - in_plane(p[1])
    side_j3 = float(np.cross(line, to_j3) @ n2)
    side_up = float(np.cross(line, up_dir) @ n2)
    if abs(side_j3) < 1e-3 * float(np.linalg.norm(line)) ** 2:
        return None
    return (side_j3 > 0.0) == (side_up > 0.0)


class AnalyticIK(ClosedFormIK):
    """The closed-form solver of one D-H table (see the module docstring for the class).

    Args:
        table: the D-H table, standard or modified convention.
        reach_tol: [m] how far beyond the reach a pose is still solved at the boundary.
        wrist_tol: below this ``|sin θ5|`` the wrist is singular and q4 comes from the seed.
        sing_tol: [m] distance from the elbow / shoulder singularity that is flagged.
        limit_tol: [rad] a joint value this far outside its range is clipped to it.
        twist_tol: [rad] how far a twist may be from its ideal value (±90°, or 0 / 180° for α2)
            for the table to be in the class. Within it, deviations above 1e-12 rad are solved
            in closed form on the ideal table and then polished by Newton steps on the true
            table (see the module docstring). The default 1e-4 admits tables printed in radians
            to 4 decimals (1.5708 is 3.7e-6 from π/2).
        polish_tol: [m and unitless] largest FK residual entry a polished row may keep; rows
            above it are flagged ``APPROXIMATE``.

    Raises:
        UnsupportedRobotError: the table is outside the class, saying which condition fails and
            by how much.
        InvalidInputError: a tolerance is not a finite number ≥ 0.
    """

    table: DHTable

    def __init__(
        self,
        table: DHTable,
        reach_tol: float = IK_REACH_TOL,
        wrist_tol: float = IK_WRIST_TOL,
        sing_tol: float = IK_SING_TOL,
        limit_tol: float = IK_LIMIT_TOL,
        twist_tol: float = IK_TWIST_TOL,
        polish_tol: float = IK_POLISH_TOL,
    ) -> None:
        check_tolerances(
            reach_tol=reach_tol,
            wrist_tol=wrist_tol,
            sing_tol=sing_tol,
            limit_tol=limit_tol,
            twist_tol=twist_tol,
            polish_tol=polish_tol,
        )
        self.table = table
        self.twist_tol = float(twist_tol)
        eq = _equivalent(table, self.twist_tol)
        why = self._outside_class(table, eq, self.twist_tol)
        if why:
            raise UnsupportedRobotError(
                table.name, UnsupportedKind.NO_CLOSED_FORM, f"no closed-form IK: {why}"
            )
        ideal = np.array([_deviation(x, (-math.pi / 2, math.pi / 2))[0] for x in eq.alpha[:5]])
        ideal[1] = 0.0
        #: largest |twist − ideal| [rad] of the table (0 for an exact table); above 1e-12 the
        #: closed-form rows are polished on the true table
        self.twist_deviation = float(np.abs(wrap_angle(eq.alpha[:5] - ideal)).max())
        s3 = math.copysign(1, ideal[2])
        self.kernel = K.Solver(
            "spherical",
            a1=eq.a[0], a2=eq.a[1], a3=eq.a[2], d1=eq.d[0], off=eq.d[1] + eq.d[2], d4=eq.d[3],
            d6=eq.d[5], s1=math.copysign(1, ideal[0]), s3=s3, s4=math.copysign(1, ideal[3]),
            s5=math.copysign(1, ideal[4]),
            sin_alpha6=math.sin(eq.alpha[5]), cos_alpha6=math.cos(eq.alpha[5]),
            l3=math.hypot(eq.a[2], eq.d[3]), phi=math.atan2(-s3 * eq.d[3], eq.a[2]),
            theta_offset=table.theta_offset, sign=eq.sign, base_inv=eq.base_inv,
            polish=self.twist_deviation > _POLISH_ABOVE, polish_tol=float(polish_tol),
            true_alpha=eq.alpha, true_a=eq.a, true_d=eq.d,
            lower=table.lower, upper=table.upper,
            reach_tol=float(reach_tol), wrist_tol=float(wrist_tol), sing_tol=float(sing_tol),
            ortho_tol=ROTATION_ATOL, limit_tol=float(limit_tol), dup_tol=DUPLICATE_TOL,
            free_tol=IK_FREE_TOL, max_rows=_MAX_ROWS, q1_step=_Q1_STEP,
            # no wrist centre (origin of frame 4) is farther from the base than the links up to
            # it reach, each |(a, d)| long; a pose beyond that is out of reach whatever its size
            reach=reach_bound(np.hypot(eq.a[:4], eq.d[:4]).sum(), reach_tol),
        )  # fmt: skip

    # the free values of this family (q1, q4) come from the seed
    _seed_joints = (0, 3)

    @property
    def _robot_name(self) -> str:
        return self.table.name

    @staticmethod
    def _outside_class(table: DHTable, eq: _Equivalent, twist_tol: float) -> str:
        if table.convention not in ("standard", "modified"):
            return f"unknown D-H convention {table.convention!r}"
        if table.n != 6:
            return f"it has {table.n} joints, not 6"
        quarter = (-math.pi / 2, math.pi / 2)
        tol_text = f"within twist_tol = {twist_tol:g} rad"
        problems = []
        for i, what in ((0, ""), (2, ""), (3, " (spherical wrist)"), (4, " (spherical wrist)")):
            _, dev = _deviation(eq.alpha[i], quarter)
            if dev > twist_tol:
                problems.append(
                    f"{eq.labels[i]} must be ±90°{what} {tol_text}: it is "
                    f"{math.degrees(eq.alpha[i]):.6g}°, {dev:.3g} rad from ±90°"
                )
        original = table.alpha[2 if table.convention == "modified" else 1]
        _, dev2 = _deviation(original, (0.0, math.pi))
        if dev2 > twist_tol:
            problems.append(
                f"{eq.labels[1]} must be 0 or 180° (J2 and J3 parallel) {tol_text}: it is "
                f"{math.degrees(original):.6g}°, {dev2:.3g} rad from 0 or 180°"
            )
        a, d = eq.a, eq.d
        lengths = [
            (
                abs(a[3]) < DEGENERATE_TOL and abs(a[4]) < DEGENERATE_TOL,
                "a4 and a5 must be 0 (spherical wrist)",
            ),
            (abs(d[4]) < DEGENERATE_TOL, "d5 must be 0 (spherical wrist)"),
            (abs(a[5]) < DEGENERATE_TOL, "a6 must be 0 (the flange on the J6 axis)"),
            (
                abs(a[1]) > COLLINEAR_TOL and math.hypot(a[2], d[3]) > COLLINEAR_TOL,
                "a2 and (a3, d4) non-zero",
            ),
        ]
        problems += [msg for ok, msg in lengths if not ok]
        if table.convention == "modified":
            problems = [
                p.replace("a4 and a5", "a4 and a5 (joint[4].a, joint[5].a)") for p in problems
            ]
        return "; ".join(problems)

    def solutions(self, T: Any, q_seed: Any = None) -> IKSolutions:
        """Every in-limit joint vector reaching ``T`` [m] (see :class:`IKSolutions`).

        Raises:
            InvalidInputError: ``T`` is not a finite rigid 4×4 transform of real numbers, or
                ``q_seed`` is not a finite real ``(6,)`` vector.
            UnsupportedRobotError: the joint ranges give more than 2²⁰ rows for this pose.
        """
        n_branches, rows, info = self._solve(T, q_seed)
        return IKSolutions(
            rows, info[:, 0].copy(), info[:, 1].astype(np.uint8), n_branches, self.branch_name
        )

    def branch_name(self, q: Any, branch: int) -> str:
        """The name of the solution ``q`` [rad] of canonical branch ``branch``: the same on
        every table of the same arm (axis directions and zeros are a table's choice, the names
        are not), and each part changes only at its own singularity:

        - *front* / *back*: the shoulder bit (the wrist centre ahead of the J1 axis along the
          arm, or behind it);
        - *up* / *down*: the elbow bit, read so that *up* is the J3 axis above the line from the
          J2 axis to the wrist centre (on the side the J1 axis points to) wherever the wrist
          centre is ahead of the J2 axis and above or below it by less than it is ahead
          (:meth:`elbow_up_bit` finds which bit that is, once per table);
        - *flip* / *noflip*: with a ``[controller]`` table, as its convention reads the wrist
          (:mod:`dhkin._controllers`; :mod:`dhkin.fanuc`'s: *flip* when the controller's J5
          angle has a positive sine, the pendant's F), otherwise the wrist bit (sin θ5 < 0 of
          the table's θ5).
        """
        s, e, w = (branch >> 2) & 1, (branch >> 1) & 1, branch & 1
        up = bool(e ^ s ^ (self.elbow_up_bit() ^ 1))
        flip = bool(w)
        ctrl = self.table.controller
        if ctrl.get("convention"):
            read = _controllers.convention(ctrl["convention"]).wrist_flip(ctrl, q)
            flip = flip if read is None else bool(read)
        return f"{('front', 'back')[s]}/{('down', 'up')[up]}/{('noflip', 'flip')[flip]}"

    def elbow_up_bit(self) -> int:
        """The elbow bit of the front-shoulder branches whose J3 axis is above the line from the
        J2 axis to the wrist centre (1 on the tables this solver was written on; 0 where a
        table turns J2 or J3 the other way). Read from the arm: solve a few poses with the
        wrist centre well ahead of the J2 axis and look where the J3 axis is."""
        cached = getattr(self, "_elbow_up_bit", None)
        if cached is not None:
            return int(cached)
        votes = [0, 0]
        rng = np.random.default_rng(0)
        tries = 0
        while sum(votes) < 9 and tries < 400:
            tries += 1
            q = rng.uniform(
                np.maximum(self.table.lower, -np.pi), np.minimum(self.table.upper, np.pi)
            )
            u, p = _joint_axes(self.table, q)
            if u is None:
                break
            vote = _elbow_above(u, p)
            if vote is None:
                continue
            P = self.table._parameters
            T = _dhproduct.chain_pose(P, self.table.convention == "modified",
                                      q + P[:, _dhproduct.OFFSET])  # fmt: skip
            try:
                sols = self.solutions(T, q)
            except DhkinError:  # a pose the calibration cannot use
                continue
            for qq, b in zip(sols.q, sols.branch):
                if np.allclose(qq, q, atol=1e-6) and not (b >> 2) & 1:
                    votes[((b >> 1) & 1) ^ (not vote)] += 1
                    break
        bit = 1 if votes[1] >= votes[0] else 0
        object.__setattr__(self, "_elbow_up_bit", bit)
        return bit
