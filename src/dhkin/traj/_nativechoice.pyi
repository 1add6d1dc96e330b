"""Type stubs of the fastest plan's compiled choices (src/dhkin/traj/_nativechoice.c; see its
header)."""

import numpy as np
from numpy.typing import NDArray

def via_choices(
    p_in: NDArray[np.float64],
    p_out: NDArray[np.float64],
    current: float,
    gain: float,
    choices: NDArray[np.int64],
    durations: NDArray[np.float64],
    /,
) -> int: ...
def pair_choices(
    first: NDArray[np.float64],
    middle: NDArray[np.float64],
    last: NDArray[np.float64],
    a: NDArray[np.int64],
    b: NDArray[np.int64],
    totals: NDArray[np.float64],
    /,
) -> int: ...
def via_step(
    q: NDArray[np.float64],
    ends: NDArray[np.float64],
    V: NDArray[np.float64],
    A: NDArray[np.float64],
    limits: NDArray[np.float64],
    current: float,
    gain: float,
    relevant: float,
    tries: int,
    t_in: NDArray[np.float64],
    t_out: NDArray[np.float64],
    known: NDArray[np.uint8],
    picks: NDArray[np.int64],
    /,
) -> tuple[int, int]: ...
def single_move(
    q: NDArray[np.float64],
    ends: NDArray[np.float64],
    x: NDArray[np.float64],
    limits: NDArray[np.float64],
    d_in: NDArray[np.float64],
    d_out: NDArray[np.float64],
    total: float,
    gain: float,
    safety: float,
    h: float,
    joint: int,
    move: int,
    /,
) -> tuple[int, int, float, float, int]: ...
def chain_choices(
    tables: tuple[NDArray[np.float64], ...],
    gain: float,
    tie: float,
    descent_passes: int,
    joint_passes: int,
    chosen: NDArray[np.int64],
    /,
) -> int: ...
def first_bounds(
    q: NDArray[np.float64],
    ends: NDArray[np.float64],
    V: NDArray[np.float64],
    A: NDArray[np.float64],
    limits: NDArray[np.float64],
    d_in: NDArray[np.float64],
    d_out: NDArray[np.float64],
    relevant: float,
    bounds: NDArray[np.float64],
    /,
) -> int: ...
