"""Type stubs of the compiled 3-5-3 kernels (src/dhkin/traj/_native353.c; see its header)."""

import numpy as np
from numpy.typing import NDArray

GRID: int
POLYNOMIAL_RELATIVE_EPS: float
SEGMENT_RATIO_MIN: float

def shortest_total(
    w: NDArray[np.float64],
    T: NDArray[np.float64],
    vlim: NDArray[np.float64],
    alim: NDArray[np.float64],
    jlim: NDArray[np.float64],
    /,
) -> float: ...
def shortest_totals(
    w: NDArray[np.float64],
    R: NDArray[np.float64],
    vlim: NDArray[np.float64],
    alim: NDArray[np.float64],
    jlim: NDArray[np.float64],
    /,
) -> NDArray[np.float64]: ...
def nelder_mead(
    w: NDArray[np.float64],
    start: NDArray[np.float64],
    size: float,
    vlim: NDArray[np.float64],
    alim: NDArray[np.float64],
    jlim: NDArray[np.float64],
    xtol: float,
    max_iter: int,
    /,
) -> tuple[float, float, float]: ...
def coefficients_353(
    w: NDArray[np.float64], T: NDArray[np.float64], out: NDArray[np.float64], /
) -> float: ...
def quintic_peaks(c: NDArray[np.float64], h: float, /) -> tuple[float, float, float]: ...
