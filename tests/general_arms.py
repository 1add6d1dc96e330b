"""Arms, poses and references shared by the general 6R solver's tests (``test_ik_general`` and
``test_ik_general_kernel``): random, Jaco² and CRX tables, the 16-solution poses (one built here,
Manocha and Canny's published one), a many-start numeric search on the D-H product alone, and
the CRX's elbow singularity.
"""

from __future__ import annotations

import math

import numpy as np

from dhkin.dh import DHTable, table_from_arrays
from dhkin.ik.general import GeneralIK

REACH_TOL = 1e-9  # [m, unitless] every row's FK equals the pose entry-wise to this
SAME = 1e-6  # [rad] two solutions closer than this (wrapped) are one
PI = math.pi
LIMITS = ([-PI] * 6, [PI] * 6)  # one 2π variant per solution


def wrap(q: np.ndarray) -> np.ndarray:
    return np.angle(np.exp(1j * np.asarray(q)))


def random_table(seed: int) -> DHTable:
    rng = np.random.default_rng(seed)
    return table_from_arrays(
        f"random{seed}", rng.uniform(-PI, PI, 6), rng.uniform(-0.5, 0.5, 6),
        rng.uniform(-0.5, 0.5, 6), *LIMITS, theta_offset=rng.uniform(-PI, PI, 6),
    )  # fmt: skip


def jaco() -> DHTable:
    """Kinova Jaco² 6-DOF with the curved (60°) wrist, classic D-H: Kinova's "Jaco² 6 DOF
    advanced specification guide", DH parameters page (D1 = 0.2755, D2 = 0.4100, D3 = 0.2073,
    D4 = D5 = 0.0741, D6 = 0.1600, e2 = 0.0098 [m], aa = 30°, α = (90°, 180°, 90°, 2aa, 2aa,
    180°)). The guide's joint-angle offsets do not change the geometry and are left out."""
    D1, D2, D3, D4, D5, D6, e2 = 0.2755, 0.4100, 0.2073, 0.0741, 0.0741, 0.1600, 0.0098
    aa = math.radians(30.0)
    k = math.sin(aa) / math.sin(2 * aa)
    d4b, d5b, d6b = D3 + k * D4, k * D4 + k * D5, k * D5 + D6
    return table_from_arrays(
        "jaco2_6dof", [PI / 2, PI, PI / 2, 2 * aa, 2 * aa, PI], [0, D2, 0, 0, 0, 0],
        [D1, 0, -e2, -d4b, -d5b, -d6b], *LIMITS,
    )  # fmt: skip


def crx() -> DHTable:
    """FANUC CRX-10iA, modified D-H of M. Abbes and G. Poisson, "Geometric approach for inverse
    kinematics of the FANUC CRX collaborative robot", Robotics 13 (2024) 91, Table 2: a2 = 540,
    r4 = −540, r5 = 150, r6 = −160 [mm], α = (0, −90°, 180°, −90°, 90°, −90°). FANUC publishes
    no D-H table; this is the paper's, from the arm's drawings."""
    return table_from_arrays(
        "crx10ia", [0, -PI / 2, PI, -PI / 2, PI / 2, -PI / 2], [0, 0, 0.54, 0, 0, 0],
        [0, 0, 0, -0.54, 0.15, -0.16], *LIMITS, convention="modified",
    )  # fmt: skip


TABLES = {
    "random1": lambda: random_table(1),
    "random2": lambda: random_table(2),
    "random3": lambda: random_table(3),
    "jaco": jaco,
    "crx": crx,
}


def pose_error(F: np.ndarray, T: np.ndarray) -> np.ndarray:
    """``(N, 12)``: the differences of position and rotation entries of ``T`` and the poses
    ``F`` (zero only where they are equal; a rotation vector also vanishes at half a turn)."""
    return (T[None, :3, :] - F[:, :3, :]).reshape(len(F), 12)


def numeric_search(table: DHTable, T: np.ndarray, starts: int = 200, seed: int = 0) -> np.ndarray:
    """The distinct solutions of ``T`` that damped least squares on the D-H product finds from
    ``starts`` random starts (all at once; finite-difference Jacobian), wrapped to (−π, π]."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(-PI, PI, size=(starts, 6))
    h = 1e-7
    for _ in range(150):
        e = pose_error(table.fk(q), T)
        J = np.empty((starts, 12, 6))
        for j in range(6):
            dq = np.zeros(6)
            dq[j] = h
            J[:, :, j] = (e - pose_error(table.fk(q + dq), T)) / h
        lam = 1e-9 + (e**2).sum(axis=1)
        A = np.einsum("nki,nkj->nij", J, J) + lam[:, None, None] * np.eye(6)
        step = np.linalg.solve(A, np.einsum("nki,nk->ni", J, e)[..., None])[..., 0]
        norm = np.linalg.norm(step, axis=1, keepdims=True)
        q = q + step * np.minimum(1.0, 0.5 / np.maximum(norm, 1e-300))
    F = table.fk(q)
    ok = np.abs(F - T).reshape(starts, -1).max(axis=1) <= REACH_TOL
    found: list[np.ndarray] = []
    for r in wrap(q[ok]):
        if not any(np.abs(wrap(r - s)).max() < SAME for s in found):
            found.append(r)
    return np.array(found).reshape(-1, 6)


def contains(rows: np.ndarray, q: np.ndarray) -> bool:
    return bool(len(rows)) and float(np.abs(wrap(rows - q)).max(axis=1).min()) < SAME


# A pose with 16 real solutions, the most a 6R arm has. Constructed: random arms and poses
# sampled with this solver gave one with 12, and a random walk on its D-H parameters and joint
# vector, keeping a step whenever the count did not fall, reached 16; the values rounded to
# 3 decimals keep 16. The numeric search below confirms them independently (16 distinct).
SIXTEEN_ALPHA = [-2.406, -1.555, 2.061, 1.807, -2.894, 0.039]  # [rad]
SIXTEEN_A = [0.436, -0.178, -0.725, -0.247, 0.882, 0.492]  # [m]
SIXTEEN_D = [-0.764, 0.955, 0.091, -0.181, -0.623, -0.493]  # [m]
SIXTEEN_Q = [-1.027, 0.005, -2.563, -2.319, 2.936, 2.736]  # [rad]


# The published pose with 16 real solutions: D. Manocha and J. F. Canny, "Efficient inverse
# kinematics for general 6R manipulators", IEEE Trans. Robotics and Automation 10(5), 648-657,
# 1994, section V: the arm of their Table I (problem 6 of Wampler and Morgan 1991, a variation
# of Manseur and Doty's 1989 arm; standard D-H), the hand pose printed in the text (to four
# decimals) and the 16 solutions of their Table III (to 0.01 deg).
PUBLISHED_ALPHA = [90.0, 1.0, 90.0, 1.0, 90.0, 1.0]  # [deg]
PUBLISHED_A = [0.3, 1.0, 0.0, 1.5, 0.0, 0.0]
PUBLISHED_D = [0.0, 0.0, 0.2, 0.0, 0.0, 0.0]
PUBLISHED_HAND = [[-0.7601, -0.6416, 0.1022, -1.1401], [0.1333, 0.0, 0.9910, 0.0],
                  [-0.6359, 0.7669, 0.0855, 0.0], [0.0, 0.0, 0.0, 1.0]]  # fmt: skip
PUBLISHED_Q = [  # [deg] Table III
    [-96.28, -6.27, 179.96, 38.48, 52.55, -39.40],
    [-120.78, 172.33, -179.07, 31.33, -146.71, 142.82],
    [88.67, -176.72, -176.72, -63.24, 157.19, 140.43],
    [113.84, 5.30, -177.74, -55.92, -62.98, -43.37],
    [-178.12, 108.19, -147.73, -5.69, -164.67, 179.58],
    [168.32, -103.89, 146.60, -17.24, -171.87, 98.16],
    [-12.94, -105.09, -114.97, 3.02, 7.41, -79.42],
    [2.51, 108.07, 112.04, -10.52, 0.00, -0.10],
    [2.51, 108.07, -67.95, -169.47, 179.99, 179.89],
    [-12.94, -105.09, 65.02, 176.97, 172.58, 100.57],
    [168.32, -103.89, -33.39, -162.75, -8.12, -81.83],
    [-178.12, 108.19, 32.26, -174.30, -15.32, -0.41],
    [88.67, -176.72, 3.27, -116.75, 22.80, -39.56],
    [-96.28, -6.27, -0.03, 141.51, 127.44, 140.59],
    [-120.78, 172.33, 0.92, 148.66, -33.28, -37.17],
    [113.84, 5.30, 2.25, -124.07, -117.01, 136.62],
]


def published_example() -> tuple[DHTable, np.ndarray]:
    """Manocha and Canny's arm and its hand pose as printed, the rotation made orthonormal (by
    the nearest rotation, a change of 8.5e-5)."""
    alpha = np.radians(PUBLISHED_ALPHA)
    table = table_from_arrays("manocha_canny", alpha, PUBLISHED_A, PUBLISHED_D, *LIMITS)
    T = np.array(PUBLISHED_HAND)
    U, _, Vt = np.linalg.svd(T[:3, :3])
    T[:3, :3] = U @ Vt
    return table, T


def crx_elbow_singular(ik: GeneralIK) -> np.ndarray:
    """A joint vector [rad] of the CRX stretched out: J2 ∥ J3 with the forearm along the upper
    arm, a rank drop, found by scanning q3 and refined."""
    q = np.array([0.2, 0.4, 0.0, 0.3, 0.6, 0.1])
    grid = np.linspace(-PI, PI, 3601)
    sigma = []
    for q3 in grid:
        q[2] = q3
        _, J = ik.chain.jacobian(q)
        sigma.append(np.linalg.svd(J, compute_uv=False)[-1])
    q[2] = grid[int(np.argmin(sigma))]
    q[2] = refine_singular(ik, q)
    return q


def refine_singular(ik: GeneralIK, q: np.ndarray) -> float:
    """q3 [rad] minimising the Jacobian's smallest singular value near ``q[2]`` (golden
    section)."""
    from scipy.optimize import minimize_scalar

    def sigma(q3: float) -> float:
        r = q.copy()
        r[2] = q3
        return float(np.linalg.svd(ik.chain.jacobian(r)[1], compute_uv=False)[-1])

    return float(minimize_scalar(sigma, bracket=(q[2] - 0.01, q[2] + 0.01), tol=1e-12).x)
