"""The timing helper shared by the benchmark scripts."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable


def median_time(fn: Callable[[], object], repeat: int, rounds: int = 5) -> float:
    """Median over ``rounds`` of the mean seconds per call of ``fn`` over ``repeat`` calls."""
    results = []
    for _ in range(rounds):
        t = time.perf_counter()
        for _ in range(repeat):
            fn()
        results.append((time.perf_counter() - t) / repeat)
    return statistics.median(results)
