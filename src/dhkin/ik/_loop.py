"""A 6R chain as a closed loop of rotations about z: the form the general solver works on.

Any serial chain of six revolute joints is ``T(q) = C0·Rz(q1)·C1·Rz(q2)···Rz(q6)·C6``, each
``Cⱼ`` a constant rigid transform and each joint turning about the z axis of its own frame. It is
built from the joint axes at q = 0 (a unit direction ``hⱼ`` through a point ``pⱼ``) and the tip
pose ``M`` there: with ``Fⱼ`` a frame whose z axis is ``hⱼ`` and whose origin is ``pⱼ``, the
rotation by qⱼ about the axis is ``Fⱼ·Rz(qⱼ)·Fⱼ⁻¹``, so ``C0 = F1``, ``Cⱼ = Fⱼ⁻¹·Fⱼ₊₁`` and
``C6 = F6⁻¹·M``. For a tip pose ``T`` the chain closes into the loop

    ``Rz(q1)·K1·Rz(q2)·K2···Rz(q6)·K6 = I``,  ``Kⱼ = Cⱼ`` (j < 6), ``K6 = C6·T⁻¹·C0``.

Every cyclic shift of the loop, and the loop read backwards (each joint angle negated, each
``K`` inverted), is a loop of the same form: a :class:`Formulation` names one of these twelve
readings, so the elimination can start from whichever joint is best conditioned.

The module also holds the chain's forward kinematics, its Jacobian and the Gauss–Newton polish
of a candidate row, all on ``C0..C6`` (the model's own kinematics, to rounding).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dhkin._validate import FloatArray


def _rz(theta: FloatArray) -> FloatArray:
    """Rotations about z by ``theta`` [rad], ``(..., 3, 3)``."""
    c, s = np.cos(theta), np.sin(theta)
    R = np.zeros((*np.shape(theta), 3, 3))
    R[..., 0, 0], R[..., 0, 1] = c, -s
    R[..., 1, 0], R[..., 1, 1] = s, c
    R[..., 2, 2] = 1.0
    return R


def _normal(h: FloatArray) -> FloatArray:
    """A unit vector normal to the unit vector ``h``."""
    e = np.eye(3)[int(np.argmin(np.abs(h)))]
    n = e - (e @ h) * h
    result: FloatArray = n / np.linalg.norm(n)
    return result


def rigid_inverse(T: FloatArray) -> FloatArray:
    """The inverse of the rigid transform ``T`` ``(4, 4)``, exactly a rigid transform."""
    inv = np.eye(4)
    inv[:3, :3] = T[:3, :3].T
    inv[:3, 3] = -T[:3, :3].T @ T[:3, 3]
    return inv


@dataclass(frozen=True)
class Chain:
    """``T(q) = C0·Rz(q1)·C1···Rz(q6)·C6`` (see the module docstring).

    Attributes:
        C: ``(7, 4, 4)`` the constant transforms ``C0..C6`` [m].
        scale: [m] a length of the arm (the sum of the distances between consecutive axis
            points and the tip): the unit the equations are written in.
    """

    C: FloatArray
    scale: float

    @classmethod
    def from_axes(cls, axes: FloatArray, points: FloatArray, tip0: FloatArray) -> Chain:
        """The chain of the joint axes ``axes`` (unit, ``(6, 3)``) through ``points`` [m]
        ``(6, 3)`` at q = 0 with the tip pose ``tip0`` ``(4, 4)`` there."""
        F = np.zeros((6, 4, 4))
        for j in range(6):
            z = axes[j] / np.linalg.norm(axes[j])
            x = _normal(z)
            F[j, :3, :3] = np.column_stack([x, np.cross(z, x), z])
            F[j, :3, 3] = points[j]
            F[j, 3, 3] = 1.0
        C = np.empty((7, 4, 4))
        C[0] = F[0]
        for j in range(5):
            C[j + 1] = rigid_inverse(F[j]) @ F[j + 1]
        C[6] = rigid_inverse(F[5]) @ tip0
        stops = np.vstack([points, tip0[None, :3, 3]])
        scale = float(np.linalg.norm(np.diff(stops, axis=0), axis=1).sum())
        scale = max(scale, float(np.linalg.norm(points, axis=1).max()), 1e-3)
        C.setflags(write=False)
        return cls(C, scale)

    def frames(self, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        """The frame of each joint (z: its axis) ``(6, 4, 4)`` and the tip pose ``(4, 4)`` at
        ``q`` [rad] ``(6,)``."""
        Rz = _rz(np.asarray(q, dtype=np.float64))
        frames = np.empty((6, 4, 4))
        T = self.C[0].copy()
        for j in range(6):
            frames[j] = T
            T[:3, :3] = T[:3, :3] @ Rz[j]
            T = T @ self.C[j + 1]
        return frames, T

    def fk(self, q: FloatArray) -> FloatArray:
        """The tip pose ``(4, 4)`` [m] at ``q`` [rad] ``(6,)``."""
        return self.frames(q)[1]

    def jacobian(self, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        """The tip pose and the ``(6, 6)`` geometric Jacobian at ``q`` [rad] (rows: linear then
        angular velocity, base frame)."""
        T, J = self.jacobians(np.reshape(q, (1, 6)))
        return T[0], J[0]

    def jacobians(self, Q: FloatArray) -> tuple[FloatArray, FloatArray]:
        """The tip poses ``(m, 4, 4)`` and the geometric Jacobians ``(m, 6, 6)`` (rows: linear
        then angular velocity, base frame) at each row of ``Q`` [rad] ``(m, 6)``."""
        Q = np.asarray(Q, dtype=np.float64).reshape(-1, 6)
        Rz = _rz(Q)
        origins, axes = np.empty((len(Q), 6, 3)), np.empty((len(Q), 6, 3))
        T = np.broadcast_to(self.C[0], (len(Q), 4, 4)).copy()
        for j in range(6):
            origins[:, j], axes[:, j] = T[:, :3, 3], T[:, :3, 2]
            T[:, :3, :3] = T[:, :3, :3] @ Rz[:, j]
            T = T @ self.C[j + 1]
        r = T[:, None, :3, 3] - origins
        z0, z1, z2 = axes[..., 0], axes[..., 1], axes[..., 2]
        r0, r1, r2 = r[..., 0], r[..., 1], r[..., 2]
        J = np.empty((len(Q), 6, 6))
        J[:, 0] = z1 * r2 - z2 * r1  # z × r, written out (np.cross costs more than the rest)
        J[:, 1] = z2 * r0 - z0 * r2
        J[:, 2] = z0 * r1 - z1 * r0
        J[:, 3:] = axes.transpose(0, 2, 1)
        return T, J

    def loop(self, T: FloatArray) -> FloatArray:
        """The loop's ``K1..K6`` ``(6, 4, 4)`` for the tip pose ``T``, lengths in units of
        :attr:`scale`."""
        K = np.array(self.C[1:])
        K[5] = self.C[6] @ rigid_inverse(T) @ self.C[0]
        K[:, :3, 3] /= self.scale
        return K


def pose_errors(T: FloatArray, target: FloatArray) -> FloatArray:
    """The 6-vectors ``(m, 6)`` from each of the poses ``T`` ``(m, 4, 4)`` to ``target``:
    position difference [m], then the rotation vector (to first order) [rad], both in the base
    frame (the rotation: ½ Σ over the columns of aᵢ × bᵢ)."""
    a, b = T[:, :3, :3], target[:3, :3]
    e = np.empty((len(T), 6))
    e[:, :3] = target[:3, 3] - T[:, :3, 3]
    e[:, 3] = 0.5 * (a[:, 1] @ b[2] - a[:, 2] @ b[1])
    e[:, 4] = 0.5 * (a[:, 2] @ b[0] - a[:, 0] @ b[2])
    e[:, 5] = 0.5 * (a[:, 0] @ b[1] - a[:, 1] @ b[0])
    return e


def polish_many(
    chain: Chain, Q: FloatArray, target: FloatArray, steps: int = 4, give_up: float = np.inf
) -> tuple[FloatArray, FloatArray, np.ndarray]:
    """:func:`polish` of every row of ``Q`` [rad] ``(m, 6)`` at once, each row on its own
    terms (its own error, its own steps): the rows, their tip poses ``(m, 4, 4)`` after the
    last step (those of the kept rows only) and a mask of the rows kept (False: the first error
    was above ``give_up``)."""
    Q = np.array(Q, dtype=np.float64).reshape(-1, 6)
    kept = np.ones(len(Q), dtype=bool)
    active = np.ones(len(Q), dtype=bool)
    T_all = np.empty((len(Q), 4, 4))
    done = 1e-14 * max(1.0, chain.scale)
    for k in range(steps + 1):
        idx = np.flatnonzero(active)
        if not len(idx):
            break
        T, J = chain.jacobians(Q[idx])
        T_all[idx] = T
        if k == steps:  # the poses after the last step
            break
        e = pose_errors(T, target)
        err = np.abs(e).max(axis=1)
        if k == 0:
            drop = ~(err <= give_up)
            kept[idx[drop]] = active[idx[drop]] = False
        still = (err > done) & kept[idx]
        active[idx[~still]] = False
        idx, J, e = idx[still], J[still], e[still]
        if not len(idx):
            break
        try:
            step = np.linalg.solve(J, e[:, :, None])[:, :, 0]
        except np.linalg.LinAlgError:  # one of them singular: each on its own
            step = np.array([_gn_step(Ji, ei) for Ji, ei in zip(J, e)])
        wild = ~(np.abs(step).max(axis=1) < 1.0)  # near singular: the least-squares step
        for i in np.flatnonzero(wild):
            step[i] = np.linalg.lstsq(J[i], e[i], rcond=1e-12)[0]
        Q[idx] += step
    return Q, T_all, kept


def _gn_step(J: FloatArray, e: FloatArray) -> FloatArray:
    """The Gauss–Newton step ``J⁻¹·e``, by least squares where ``J`` is singular."""
    try:
        return np.asarray(np.linalg.solve(J, e), dtype=np.float64)
    except np.linalg.LinAlgError:
        return np.asarray(np.linalg.lstsq(J, e, rcond=1e-12)[0], dtype=np.float64)


def polish(
    chain: Chain, q: FloatArray, target: FloatArray, steps: int = 4, give_up: float = np.inf
) -> FloatArray | None:
    """``q`` [rad] after up to ``steps`` Gauss–Newton steps towards the tip pose ``target``
    (least-squares steps where the Jacobian is near singular), or None when the first error
    is above ``give_up`` (entries of the pose difference: a candidate that is no solution)."""
    Q, _, kept = polish_many(chain, np.reshape(q, (1, 6)), target, steps, give_up)
    return Q[0] if kept[0] else None


@dataclass(frozen=True)
class Formulation:
    """One reading of the loop: which joint sits at each of its six places, and with which sign.

    The loop read from place 0 is ``Z(θ0)·K'0·Z(θ1)·K'1···Z(θ5)·K'5 = I`` with ``θᵢ =
    signs[i]·q[joints[i]]``; places 0 and 1 are the joints eliminated first (the right-hand
    side of the equations), 2 is the joint of the eigenvalue problem, 3 and 4 are read from the
    eigenvector, and the loop is cut at place 5.

    Attributes:
        joints: the joint (0..5) at each place.
        signs: +1 for the loop read forwards, −1 backwards.
        shift: the place of joint 1 in the forward loop (0..5).
        backwards: the loop is read backwards.
    """

    joints: tuple[int, ...]
    signs: tuple[int, ...]
    shift: int
    backwards: bool

    @classmethod
    def all(cls) -> tuple[Formulation, ...]:
        """The twelve readings: six cyclic shifts, forwards and backwards."""
        out = []
        for backwards in (False, True):
            base = (5, 4, 3, 2, 1, 0) if backwards else (0, 1, 2, 3, 4, 5)
            for shift in range(6):
                joints = tuple(base[(i + shift) % 6] for i in range(6))
                signs = (-1,) * 6 if backwards else (1,) * 6
                out.append(cls(joints, signs, shift, backwards))
        return tuple(out)

    def transforms(self, K: FloatArray) -> FloatArray:
        """The loop's transforms ``K'0..K'5`` ``(6, 4, 4)`` in this reading, from the forward
        loop's ``K`` (:meth:`Chain.loop`)."""
        if not self.backwards:
            return K[list(self.joints)]
        # backwards, joint j is followed by the inverse of the transform before it
        return np.array([rigid_inverse(K[(j - 1) % 6]) for j in self.joints])

    def label(self) -> str:
        """``"J3 (J1 J2 | J3 J4 J5 | J6)"``: the eigenvalue joint, then the places."""
        names = [f"J{j + 1}" for j in self.joints]
        return (
            f"{names[2]} ({' '.join(names[:2])} | {' '.join(names[2:5])} | {names[5]}"
            f"{', backwards' if self.backwards else ''})"
        )
