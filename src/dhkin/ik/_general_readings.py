"""The numpy solve of a general 6R pose by readings of its loop, for :mod:`dhkin.ik.general`.

How the readings (:class:`~dhkin.ik._loop.Formulation`) of an arm are ranked when its solver is
built, and how one pose is solved by them: each reading's matrix polynomial and its real
eigenvalues (:mod:`dhkin.ik._resultant`), every candidate polished by Gauss–Newton steps and kept
if it reaches the pose, a reading singular at the pose replaced by two poses near it; and when a
reading is complete on its own. The compiled kernel (``_general.h``) solves the first reading
the same way and leaves to this code what it cannot vouch for.
"""

from __future__ import annotations

import contextlib

import numpy as np

from dhkin._validate import FloatArray
from dhkin.errors import UnreachableError, UnreachableReason
from dhkin.geometry import wrap_angle
from dhkin.ik._loop import Chain, Formulation, polish_many
from dhkin.ik._resultant import Pencil, back_substitute, candidates, pencil, regular
from dhkin.tolerances import DUPLICATE_TOL, POSITION_TOL

_TRIAL_POSES = 6  # reachable poses each reading of the loop is measured on
_STEPS = 4  # Gauss–Newton steps of a candidate (its error is ~1e-12 rad before them)
_NUDGED_STEPS = 12  # ... of a candidate of a nearby pose
# a candidate whose pose is this far from the target (entries of the difference) is no solution:
# an eigenvalue's candidate is within ~1e-9 of its pose, a nearby pose's within ~1e-2
_GIVE_UP = 1e-3
_NUDGED_GIVE_UP = 1e-1


def _nudge(delta: float) -> FloatArray:
    """A rigid motion of about ``delta`` ([rad] and, relative to the arm, [m]) in a fixed
    direction."""
    from scipy.spatial.transform import Rotation

    M = np.eye(4)
    M[:3, :3] = Rotation.from_rotvec(delta * np.array([0.3, -0.5, 0.8])).as_matrix()
    M[:3, 3] = delta * np.array([0.2, 0.4, -0.1])
    return M


#: the poses solved instead of ``T`` when a reading's pencil is singular at ``T``: ``T @ N``
_NUDGES = (_nudge(1e-4), _nudge(1e-3))
_NEAR = 1e-8  # [rad] a candidate this close to a kept row is that row (candidates: ~1e-12)
# [unitless] rows whose Jacobians' smallest singular values are all above this leave a pose to
# its first reading (when that is complete); nearer a singular configuration both are solved.
# A certain reading finds every solution wherever its roots are simple (each is one solution:
# two that share θ2 make M's null space two-dimensional, a double root), so this only guards
# the numerics where the Jacobian all but loses rank (the compiled kernel leaves such poses to
# this code: _general.h's GN_SINGULAR_SV). Measured on random poses of the five test arms: on
# the 268 of 10 000 whose first reading was certain with a row between 1.3e-5 and 1e-3, and on
# 210 poses made between 1e-5 and 1e-4, the second reading added no row (numpy's or the
# kernel's first reading alone gave both readings' rows), nor did a 60- or 100-start numeric
# search, bar its own rows 1e-6 to 1e-4 rad from one of them (where a Jacobian of 1e-5 lets a
# pose error of 1e-10 through). At 1e-3 the CRX's poses went to both readings 4 % of the time,
# at 1.5 to 9 ms each.
_CONDITIONED = 1e-5


class Readings:
    """The solve by readings of the loop of a solver's :attr:`chain` (a
    :class:`~dhkin.ik._loop.Chain`), rows flagged singular below its :attr:`sing_tol`."""

    chain: Chain
    sing_tol: float

    def _rank_readings(self) -> tuple[Formulation, ...]:
        """The readings of the loop, best first, measured on reachable poses of the arm."""
        rng = np.random.default_rng(20260101)
        forms = Formulation.all()
        qs = rng.uniform(-np.pi, np.pi, size=(_TRIAL_POSES, 6))
        found = np.zeros((len(forms), _TRIAL_POSES), dtype=int)
        hit = np.zeros((len(forms), _TRIAL_POSES), dtype=bool)
        exact = np.zeros((len(forms), _TRIAL_POSES), dtype=bool)  # its pencil regular there
        cond = np.ones(len(forms))
        poses = [self.chain.fk(q) for q in qs]
        for k, T in enumerate(poses):
            K = self.chain.loop(T)
            for f, form in enumerate(forms):
                with contextlib.suppress(np.linalg.LinAlgError):  # did not converge: not exact
                    pen = pencil(form.transforms(K))
                    exact[f, k] = pen.q_rank == 8 and regular(pen)
        for k, (q, T) in enumerate(zip(qs, poses)):
            for f, form in enumerate(forms):
                try:
                    rows, q_cond = self._canonical(T, (form,))
                except UnreachableError:  # LAPACK did not converge on this reading: it finds none
                    rows, q_cond = np.empty((0, 6)), 0.0
                found[f, k] = len(rows)
                near = bool(len(rows)) and np.abs(wrap_angle(rows - q)).max(axis=1).min() < 1e-6
                hit[f, k] = near
                cond[f] = min(cond[f], q_cond)
        complete = hit & (found == found.max(axis=0))
        # complete on its own pencil first (no nearby poses to solve), then complete at all
        score = [((complete & exact)[f].sum(), complete[f].sum(), cond[f]) for f in range(12)]
        order = sorted(range(len(forms)), key=lambda f: (*(-v for v in score[f]), f))
        return tuple(forms[f] for f in order)

    # ------------------------------------------------------------------ solving
    def _canonical(self, T: FloatArray, forms: tuple[Formulation, ...]) -> tuple[FloatArray, float]:
        """The distinct rows (angles in (−π, π], sorted) that reach ``T``, found by the
        readings ``forms``, and the worst conditioning of their linear elimination.

        The first reading alone when it is complete (see :meth:`_collect`). A reading whose
        matrix polynomial is singular at this pose (its determinant vanishes for every x: the
        six equations are dependent here, at some poses of special arms), or whose eigenvalue
        problem LAPACK does not converge on, solves two poses near ``T`` instead
        (:data:`_NUDGES`), whose rows are polished onto ``T`` by more Gauss–Newton steps."""
        K = self.chain.loop(T)
        rows: list[FloatArray] = []
        worst = 1.0
        solved = False  # whether any reading (or nudged pose) was solved at all
        for form in forms:
            Kf = form.transforms(K)
            try:
                pen = pencil(Kf)
                worst = min(worst, pen.q_cond)
                usable = regular(pen)
                complete = usable and self._collect(form, pen, Kf, T, rows, _STEPS, _GIVE_UP)
            except np.linalg.LinAlgError:  # an SVD or the QZ did not converge: as if degenerate
                usable = False
            if usable:
                solved = True
                if complete and form is forms[0]:
                    break  # every root of the first reading is a row: the others add none
                continue
            for nudge in _NUDGES:
                Kn = form.transforms(self.chain.loop(T @ nudge))
                with contextlib.suppress(np.linalg.LinAlgError):  # then the other nudge's
                    self._collect(form, pencil(Kn), Kn, T, rows, _NUDGED_STEPS,
                                  _NUDGED_GIVE_UP)  # fmt: skip
                    solved = True
        if not solved:  # no row list can be trusted, not even an empty one
            raise UnreachableError(
                UnreachableReason.NOT_CONVERGED,
                "T: LAPACK did not converge on the eigenvalue problem (or an SVD) of any reading "
                "of this pose, nor of the poses 1e-4 and 1e-3 from it; whether it is reachable "
                "is not known (a pose a little away from it is solved)",
            )
        out = np.array(sorted(rows, key=tuple)) if rows else np.empty((0, 6))
        return out, worst

    def _collect(
        self, form: Formulation, pen: Pencil, Kf: FloatArray, T: FloatArray,
        rows: list[FloatArray], steps: int, give_up: float,
    ) -> bool:  # fmt: skip
        """Add to ``rows`` the candidates of the pencil ``pen`` of the loop ``Kf`` read by
        ``form`` that reach ``T`` after up to ``steps`` Gauss–Newton steps (a candidate whose
        pose error is above ``give_up`` is dropped unpolished).

        Returns whether the reading is complete on its own: its linear elimination of full rank,
        its real eigenvalues certain (:func:`~dhkin.ik._resultant.candidates`), each one a new
        row of its own, their number even (a real polynomial's complex roots come in pairs,
        and the problem has 16 roots) and every such row's Jacobian well conditioned
        (:data:`_CONDITIONED`). Anything else (a root lost to rounding, two candidates of one
        row, a degenerate pencil, a pose at a singular configuration) and the next reading
        is solved too."""
        joints, signs = list(form.joints), np.array(form.signs, dtype=np.float64)
        found, certain = candidates(pen)
        before = len(rows)
        if not found:
            return False
        Q = np.empty((len(found), 6))
        Q[:, joints] = signs * back_substitute(pen, Kf, np.array(found))
        if rows:  # a row already found (another reading's): no need to polish it again
            near = np.abs(wrap_angle(Q[:, None, :] - np.array(rows)[None])).max(axis=2)
            Q = Q[~(near.min(axis=1) < _NEAR)]
        Q, poses, kept = polish_many(self.chain, Q, T, steps, give_up)
        for q, pose in zip(Q[kept], poses[kept]):
            self._keep(rows, q, T, pose)
        added = len(rows) - before
        if not (certain and pen.q_rank == 8 and added == len(found) and added % 2 == 0):
            return False
        # at a singular configuration the solutions may form a continuum, of which each
        # reading finds other points: there the next reading is solved too
        return bool(added == 0 or self._smallest_sv(np.array(rows[before:])).min() > _CONDITIONED)

    def _reaches(self, q: FloatArray, T: FloatArray) -> bool:
        return bool(np.abs(self.chain.fk(q) - T).max() <= POSITION_TOL)

    def _keep(self, rows: list[FloatArray], q: FloatArray, T: FloatArray,
              pose: FloatArray | None = None) -> None:  # fmt: skip
        """Add ``q`` (wrapped) to ``rows`` if it reaches ``T`` (its tip ``pose`` when known)
        and is not among them."""
        if not np.isfinite(q).all():
            return
        if not (self._reaches(q, T) if pose is None else np.abs(pose - T).max() <= POSITION_TOL):
            return
        q = wrap_angle(q)
        if any(np.abs(wrap_angle(r - q)).max() <= DUPLICATE_TOL for r in rows):
            return
        rows.append(q)

    def _smallest_sv(self, rows: FloatArray) -> FloatArray:
        """The smallest singular value of the Jacobian (linear rows divided by the arm's
        length) at each of ``rows`` [rad] ``(m, 6)``."""
        if not len(rows):
            return np.zeros(0)
        _, J = self.chain.jacobians(rows)
        J[:, :3] /= self.chain.scale
        return np.asarray(np.linalg.svd(J, compute_uv=False)[:, -1])

    def _singular(self, rows: FloatArray) -> np.ndarray:
        """Which of ``rows`` [rad] ``(m, 6)`` are singular: :meth:`_smallest_sv` below
        ``sing_tol``."""
        return np.asarray(self._smallest_sv(rows) < self.sing_tol)
