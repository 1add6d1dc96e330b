"""Type stubs of the compiled one-joint kernel (src/dhkin/traj/_nativejerk.c; see its header)."""

import numpy as np
from numpy.typing import NDArray

def shortest_durations(
    p0: NDArray[np.float64],
    v0: NDArray[np.float64],
    a0: NDArray[np.float64],
    p1: NDArray[np.float64],
    v1: NDArray[np.float64],
    a1: NDArray[np.float64],
    V: NDArray[np.float64],
    A: NDArray[np.float64],
    J: NDArray[np.float64],
    out: NDArray[np.float64],
    /,
) -> None: ...
def shortest_duration(
    p0: float,
    v0: float,
    a0: float,
    p1: float,
    v1: float,
    a1: float,
    V: float,
    A: float,
    J: float,
    /,
) -> float: ...
def pair_durations(
    q: NDArray[np.float64],
    ends: NDArray[np.float64],
    V1: NDArray[np.float64],
    A1: NDArray[np.float64],
    V2: NDArray[np.float64],
    A2: NDArray[np.float64],
    need: NDArray[np.uint8],
    limits: NDArray[np.float64],
    first: NDArray[np.float64],
    middle: NDArray[np.float64],
    last: NDArray[np.float64],
    /,
) -> int: ...
