"""The blended path of :func:`~dhkin.traj.cartesian_speed.cartesian_move`: its pieces and poses.

A polyline of poses becomes pieces (:func:`blended_pieces`): straight lines in position, the
orientation slerped along each, and with a blend radius a tangent-continuous quintic Hermite curve
at each inner corner, the orientation blended across it. The path is parameterised by its nominal
time ``s`` [s] (:func:`poses_at`); :func:`distance_to_path` and :func:`rotation_angle` measure how
far a pose is from it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from dhkin._validate import FloatArray
from dhkin.tolerances import DEGENERATE_TOL


@dataclass(frozen=True)
class Piece:
    """A line (``kind`` 0) or a corner blend (``kind`` 1) of the path, ``nominal`` [s] long, in
    stop-to-stop group ``group``.

    A line goes from ``p0`` to ``p1`` with ``R(f) = R0 exp(f w)``, f ∈ [0, 1] uniform in time.
    A blend is a quintic Hermite curve from ``p0`` to ``p1`` with end tangents ``d0``, ``d1`` and
    zero second derivatives (its curvature is 0 at both ends, like the lines it joins), travelled
    at a linear speed going smoothly from ``v0`` to ``v1`` [m/s]; its orientation goes from the
    incoming line's law (``R0 exp(τ w0)``) to the outgoing one's (``R1 exp((τ − D) w1)``) with a
    smoothstep weight, so the angular velocity is continuous.
    """

    kind: int
    group: int
    p0: FloatArray
    p1: FloatArray
    R0: FloatArray
    w: FloatArray
    nominal: float
    length: float
    d0: FloatArray | None = None
    d1: FloatArray | None = None
    R1: FloatArray | None = None
    w0: FloatArray | None = None
    w1: FloatArray | None = None
    v0: float = 0.0
    v1: float = 0.0
    table_u: FloatArray | None = None  # Hermite parameter at arc-length fractions table_f
    table_f: FloatArray | None = None


def hermite(piece: Piece, u: FloatArray) -> FloatArray:
    """Points ``(k, 3)`` [m] of a blend's quintic Hermite curve at its parameters ``u`` (k,)."""
    assert piece.d0 is not None and piece.d1 is not None
    u2, u3 = u * u, u**3
    u4, u5 = u3 * u, u3 * u2
    h0 = 1 - 10 * u3 + 15 * u4 - 6 * u5
    h1 = u - 6 * u3 + 8 * u4 - 3 * u5
    h4 = -4 * u3 + 7 * u4 - 3 * u5
    h5 = 10 * u3 - 15 * u4 + 6 * u5
    return (h0[:, None] * piece.p0 + h1[:, None] * piece.d0 + h4[:, None] * piece.d1
            + h5[:, None] * piece.p1)  # fmt: skip


def _distinct(points: FloatArray, rotations: FloatArray) -> np.ndarray:
    """``(m + 1,)`` bool: which poses differ from the last one kept before them (the first is
    kept)."""
    keep = np.ones(len(points), dtype=bool)
    last = 0
    for i in range(1, len(points)):
        moved = float(np.linalg.norm(points[i] - points[last])) > DEGENERATE_TOL
        turned = float(np.linalg.norm(pin.log3(rotations[last].T @ rotations[i]))) > DEGENERATE_TOL
        keep[i] = moved or turned
        if keep[i]:
            last = i
    return keep


def blended_pieces(points: FloatArray, rotations: FloatArray, blend: float, speed: float,
                   angular_speed: float) -> tuple[list[Piece], FloatArray]:  # fmt: skip
    """The path's pieces and, per inner corner, its distance from the blended path [m] (0 where
    the tip stops at the corner). A pose that repeats the one before it (within
    :data:`~dhkin.tolerances.DEGENERATE_TOL`) is no corner: it is dropped first, so the corners
    around it are blended as if it were not there (its own entry: 0)."""
    keep = _distinct(points, rotations)
    if not keep.all():
        found, kept = blended_pieces(points[keep], rotations[keep], blend, speed, angular_speed)
        corner = np.zeros(max(len(points) - 2, 0))
        inner = np.flatnonzero(keep)[1:-1]  # the kept inner points, by their index in points
        corner[inner - 1] = kept
        return found, corner
    m = len(points) - 1
    d = np.diff(points, axis=0)
    lengths = np.linalg.norm(d, axis=1)
    d[lengths <= DEGENERATE_TOL] = 0.0  # rounding, not a motion
    lengths[lengths <= DEGENERATE_TOL] = 0.0
    w_seg = [pin.log3(rotations[i].T @ rotations[i + 1]) for i in range(m)]
    w_seg = [w if np.linalg.norm(w) > DEGENERATE_TOL else np.zeros(3) for w in w_seg]
    with np.errstate(over="ignore"):  # a time that overflows is refused by the caller
        full = np.array([max(lengths[i] / speed, float(np.linalg.norm(w_seg[i])) / angular_speed)
                         for i in range(m)])  # fmt: skip
    radius = np.zeros(m + 1)  # per point (the ends: 0)
    for i in range(1, m):
        if blend > 0 and lengths[i - 1] > 0 and lengths[i] > 0:
            cos = float(d[i - 1] @ d[i]) / (lengths[i - 1] * lengths[i])
            if cos > -1 + 1e-9:  # a turn back needs a stop
                radius[i] = min(blend, 0.5 * lengths[i - 1], 0.5 * lengths[i])

    def at(i: int, dist: float) -> tuple[FloatArray, FloatArray]:
        f = dist / lengths[i] if lengths[i] > 0 else 0.0
        return points[i] + f * d[i], rotations[i] @ pin.exp3(f * w_seg[i])

    pieces: list[Piece] = []
    corner = np.zeros(max(m - 1, 0))
    group = 0
    for i in range(m):
        start, end = radius[i], lengths[i] - radius[i + 1]
        pa, Ra = at(i, start)
        pb, Rb = at(i, end)
        frac = (end - start) / lengths[i] if lengths[i] > 0 else 1.0
        if full[i] * frac > 1e-12:
            pieces.append(Piece(0, group, pa, pb, Ra, w_seg[i] * frac, full[i] * frac,
                                 max(end - start, 0.0)))  # fmt: skip
        if i + 1 >= m:
            break
        if radius[i + 1] <= 0:
            group += 1  # the tip stops at this corner
            continue
        pn, Rn = at(i + 1, radius[i + 1])
        chord = float(np.linalg.norm(pn - pb))
        d0, d1 = d[i] / lengths[i] * chord, d[i + 1] / lengths[i + 1] * chord
        v0, v1 = lengths[i] / full[i], lengths[i + 1] / full[i + 1]
        probe = Piece(1, group, pb, pn, Rb, np.zeros(3), 1.0, 0.0, d0, d1)
        u = np.linspace(0.0, 1.0, 801)
        pts = hermite(probe, u)
        ell = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
        length = float(ell[-1])
        nominal = length / (0.5 * (v0 + v1))
        pieces.append(Piece(1, group, pb, pn, Rb, np.zeros(3), nominal, length, d0, d1, Rn,
                             w_seg[i] / full[i], w_seg[i + 1] / full[i + 1], v0, v1, u,
                             ell / length))  # fmt: skip
        corner[i] = float(np.linalg.norm(pts - points[i + 1], axis=1).min())
    return pieces, corner


def rotations_along(R0: FloatArray, w: FloatArray, f: FloatArray) -> FloatArray:
    """``R0 · exp(f_i w)`` for the fractions ``f`` (k,): ``(k, 3, 3)`` (Rodrigues' formula)."""
    theta = float(np.linalg.norm(w))
    if theta == 0.0:
        return np.repeat(R0[None], len(f), axis=0)
    K = pin.skew(w / theta)
    angle = (f * theta)[:, None, None]
    E = np.eye(3) + np.sin(angle) * K + (1.0 - np.cos(angle)) * (K @ K)
    return R0 @ E


def poses_at(
    pieces: list[Piece], starts: FloatArray, s: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Poses ``(k, 4, 4)`` at nominal times ``s`` and ``|dp/ds|`` [m/s] there (the commanded
    linear speed)."""
    k = np.clip(np.searchsorted(starts, s, side="right") - 1, 0, len(pieces) - 1)
    out = np.repeat(np.eye(4)[None], len(s), axis=0)
    lin = np.zeros(len(s))
    for index in np.unique(k):
        piece = pieces[int(index)]
        sel = np.flatnonzero(k == index)
        D = piece.nominal
        tau = np.clip(s[sel] - starts[index], 0.0, D)
        if piece.kind == 0:
            f = tau / D
            out[sel, :3, 3] = piece.p0 + f[:, None] * (piece.p1 - piece.p0)
            out[sel, :3, :3] = rotations_along(piece.R0, piece.w, f)
            lin[sel] = piece.length / D
            continue
        assert piece.table_f is not None and piece.table_u is not None
        assert piece.R1 is not None and piece.w0 is not None and piece.w1 is not None
        x = tau / D
        ell = piece.v0 * tau + (piece.v1 - piece.v0) * D * (x**3 - x**4 / 2)
        u = np.interp(ell / piece.length, piece.table_f, piece.table_u)
        out[sel, :3, 3] = hermite(piece, u)
        sigma = 3 * x**2 - 2 * x**3
        for j, tj, sj in zip(sel, tau, sigma):
            R_in = piece.R0 @ pin.exp3(tj * piece.w0)
            R_out = piece.R1 @ pin.exp3((tj - D) * piece.w1)
            out[j, :3, :3] = R_in @ pin.exp3(sj * pin.log3(R_in.T @ R_out))
        lin[sel] = piece.v0 + (piece.v1 - piece.v0) * sigma
    return out, lin


HERMITE_POWERS = np.array([  # the basis of hermite (p0, d0, d1, p1) in powers u^0 … u^5
    [1, 0, 0, -10, 15, -6],
    [0, 1, 0, -6, 8, -3],
    [0, 0, 0, -4, 7, -3],
    [0, 0, 0, 10, -15, 6],
], dtype=float)  # fmt: skip


def distance_to_path(p: FloatArray, s: FloatArray, pieces: list[Piece],
                      starts: FloatArray) -> FloatArray:  # fmt: skip
    """Distance [m] of each point ``(k, 3)`` from the commanded path where the tip is, at
    nominal times ``s`` (k,): from the piece at ``s`` and its two neighbours, lines exactly,
    blends by Newton steps on the curve (a quintic polynomial) from the nearest of 64 points.

    At least the distance from the whole path (which may pass nearer elsewhere, e.g. a closed
    polyline's start), and the one that says how far the tip is from its part of the path.
    """
    at = np.clip(np.searchsorted(starts, s, side="right") - 1, 0, len(pieces) - 1)
    best = np.full(len(p), np.inf)
    for index, piece in enumerate(pieces):
        sel = np.flatnonzero(np.abs(at - index) <= 1)
        if not len(sel):
            continue
        x = p[sel]
        if piece.kind == 0:
            a, ab = piece.p0, piece.p1 - piece.p0
            L2 = float(ab @ ab)
            u = np.clip(((x - a) @ ab) / L2, 0, 1) if L2 > 0 else np.zeros(len(x))
            d = np.linalg.norm(x - (a + u[:, None] * ab), axis=1)
        else:
            assert piece.d0 is not None and piece.d1 is not None
            c = HERMITE_POWERS.T @ np.array([piece.p0, piece.d0, piece.d1, piece.p1])  # (6, 3)
            c1 = c[1:] * np.arange(1, 6)[:, None]
            c2 = c1[1:] * np.arange(1, 5)[:, None]

            def curve(coeffs: FloatArray, u: FloatArray) -> FloatArray:
                return np.polynomial.polynomial.polyval(u, coeffs).T  # (len(u), 3)

            coarse = np.linspace(0.0, 1.0, 65)
            near = np.linalg.norm(x[:, None, :] - curve(c, coarse)[None], axis=2)
            u = coarse[np.argmin(near, axis=1)]
            for _ in range(8):  # Newton steps on d/du |h(u) - x|² / 2 = h'(u)·(h(u) - x)
                r, d1, d2 = curve(c, u) - x, curve(c1, u), curve(c2, u)
                g = np.einsum("ij,ij->i", d1, r)
                dg = np.einsum("ij,ij->i", d2, r) + np.einsum("ij,ij->i", d1, d1)
                u = np.clip(u - g / np.where(dg > 0, dg, np.inf), 0.0, 1.0)
            d = np.linalg.norm(curve(c, u) - x, axis=1)
        best[sel] = np.minimum(best[sel], d)
    return best


def rotation_angle(R_a: FloatArray, R_b: FloatArray) -> FloatArray:
    """[rad] The angle between rotations ``(k, 3, 3)``, precise near 0 (from ‖R_a − R_b‖, which
    is 2√2 sin(θ/2))."""
    chord = np.linalg.norm((R_a - R_b).reshape(len(R_a), 9), axis=1) / (2.0 * np.sqrt(2.0))
    return 2.0 * np.arcsin(np.clip(chord, 0.0, 1.0))
