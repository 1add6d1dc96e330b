"""Type stubs of the compiled D-H product (src/dhkin/_dhnative.c; see its header)."""

import numpy as np
from numpy.typing import NDArray

CHUNK: int
ROWS: int

class Chain:
    def __init__(
        self,
        P: NDArray[np.float64],
        modified: bool,
        T_world_base: NDArray[np.float64] | None = None,
        T_flange_tcp: NDArray[np.float64] | None = None,
    ) -> None: ...
    @property
    def n(self) -> int: ...
    def fk(self, q: object, /) -> NDArray[np.float64] | None: ...
    def jacobian(self, q: object, /) -> NDArray[np.float64] | None: ...

def fk(
    P: NDArray[np.float64],
    modified: bool,
    Q: NDArray[np.float64],
    out: NDArray[np.float64],
    threads: int,
    /,
) -> int: ...
def positions(
    P: NDArray[np.float64],
    modified: bool,
    Q: NDArray[np.float64],
    out: NDArray[np.float64],
    threads: int,
    /,
) -> int: ...
def jacobian(
    P: NDArray[np.float64],
    modified: bool,
    Q: NDArray[np.float64],
    out: NDArray[np.float64],
    threads: int,
    /,
) -> int: ...
def links(
    P: NDArray[np.float64],
    modified: bool,
    theta: NDArray[np.float64],
    out: NDArray[np.float64],
    /,
) -> None: ...
def cos_sin(x: NDArray[np.float64], out: NDArray[np.float64], /) -> None: ...
def available_cores() -> int: ...
