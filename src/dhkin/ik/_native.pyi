"""Type stubs of the compiled IK kernels (src/dhkin/ik/_native.c and _solver.h; see their
headers)."""

from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

APPROXIMATE: int
CHUNK: int
ELBOW_SINGULAR: int
GN_MAX: int
GN_NOT_RIGID: int
MAX_GRID: int
NOT_FINITE: int
NOT_RIGID: int
OK: int
REACH_CLAMPED: int
SHOULDER_SINGULAR: int
TOO_MANY: int
WRIST_SINGULAR: int

class Solver:
    """The constants of one arm's closed-form IK, checked when built, immutable after.

    Every field is a keyword of the constructor and reads back as an attribute (vectors and
    transforms as new float64 arrays); a field of the other kind raises AttributeError.
    """

    def __init__(
        self,
        kind: Literal["spherical", "parallel"],
        /,
        *,
        # both kinds
        lower: ArrayLike,
        upper: ArrayLike,
        reach_tol: float,
        wrist_tol: float,
        sing_tol: float,
        ortho_tol: float,
        limit_tol: float,
        dup_tol: float,
        free_tol: float,
        max_rows: int,
        reach: float,
        # spherical
        a1: float = ...,
        a2: float = ...,
        a3: float = ...,
        d1: float = ...,
        off: float = ...,
        d4: float = ...,
        d6: float = ...,
        s1: float = ...,
        s3: float = ...,
        s4: float = ...,
        s5: float = ...,
        sin_alpha6: float = ...,
        cos_alpha6: float = ...,
        l3: float = ...,
        phi: float = ...,
        theta_offset: ArrayLike = ...,
        sign: ArrayLike = ...,
        base_inv: ArrayLike | None = None,
        polish: bool = ...,
        polish_tol: float = ...,
        true_alpha: ArrayLike = ...,
        true_a: ArrayLike = ...,
        true_d: ArrayLike = ...,
        q1_step: float = ...,
        # parallel
        h1: ArrayLike = ...,
        p1: ArrayLike = ...,
        h: ArrayLike = ...,
        k: ArrayLike = ...,
        ex: ArrayLike = ...,
        ey: ArrayLike = ...,
        h5: ArrayLike = ...,
        h6: ArrayLike = ...,
        w: ArrayLike = ...,
        dw: ArrayLike = ...,
        hdw: ArrayLike = ...,
        m_inv: ArrayLike = ...,
        p2: ArrayLike = ...,
        c1h: float = ...,
        gamma: float = ...,
        hd: float = ...,
        a5: float = ...,
        b5: float = ...,
        c5: float = ...,
        rho5: float = ...,
        phi5: float = ...,
        l2: float = ...,
        phiu: float = ...,
        phiv: float = ...,
        sig: ArrayLike = ...,
        unit5: bool = ...,
        q6_step: float = ...,
    ) -> None: ...
    @property
    def kind(self) -> Literal["spherical", "parallel"]: ...
    def fields(self) -> dict[str, Any]: ...
    def __getattr__(self, name: str) -> Any: ...

def general_rows(
    C: NDArray[np.float64],
    scale: float,
    joints: NDArray[np.int64],
    backwards: bool,
    ortho_tol: float,
    lower: NDArray[np.float64],
    upper: NDArray[np.float64],
    limit_tol: float,
    sing_tol: float,
    T: NDArray[np.float64],
    /,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64] | None] | int: ...
def general_batch(
    C: NDArray[np.float64],
    scale: float,
    joints: NDArray[np.int64],
    backwards: bool,
    Ts: NDArray[np.float64],
    rows: NDArray[np.float64],
    sv: NDArray[np.float64],
    count: NDArray[np.int64],
    threads: int,
    /,
) -> None: ...
def general_assign(
    rows: NDArray[np.float64],
    count: NDArray[np.int64],
    row_flags: NDArray[np.uint8],
    previous: NDArray[np.float64],
    lower: NDArray[np.float64],
    upper: NDArray[np.float64],
    limit_tol: float,
    Q: NDArray[np.float64],
    valid: NDArray[np.bool_],
    in_limits: NDArray[np.bool_],
    flags: NDArray[np.uint8],
    /,
) -> None: ...
def all_rows(
    solver: Solver, T: NDArray[np.float64], seed_a: float, seed_b: float, /
) -> NDArray[np.float64] | int: ...
def solve_all(
    solver: Solver, T: NDArray[np.float64], seed_a: float, seed_b: float, /
) -> tuple[int, int, NDArray[np.float64], NDArray[np.int64]]: ...
def solve_batch(
    solver: Solver,
    Ts: NDArray[np.float64],
    seed_a: float,
    seed_b: float,
    Q: NDArray[np.float64],
    valid: NDArray[np.bool_],
    flags: NDArray[np.uint8],
    in_limits: NDArray[np.bool_],
    status: NDArray[np.int64],
    threads: int,
    /,
) -> int: ...
def wrap(x: float, /) -> float: ...
def available_cores() -> int: ...
