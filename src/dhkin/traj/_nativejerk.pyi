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
def via_durations(
    qa: NDArray[np.float64],
    qm: NDArray[np.float64],
    qb: NDArray[np.float64],
    va: NDArray[np.float64],
    aa: NDArray[np.float64],
    vb: NDArray[np.float64],
    ab: NDArray[np.float64],
    V: NDArray[np.float64],
    A: NDArray[np.float64],
    vmax: NDArray[np.float64],
    amax: NDArray[np.float64],
    jmax: NDArray[np.float64],
    joints_in: NDArray[np.int64],
    joints_out: NDArray[np.int64],
    t_in: NDArray[np.float64],
    t_out: NDArray[np.float64],
    /,
) -> int: ...
