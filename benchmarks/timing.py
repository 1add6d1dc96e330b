"""The timing helpers shared by the benchmark scripts."""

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


# The first solve in a new process (the IK layer's import included), and its anchor: EAIK's
# first solve of the same pose in a new process, its import included. Each prints seconds.
FIRST_IK = """
import time, numpy as np, dhkin
robot = dhkin.load("m710ic50_paper")
T = robot.fk(np.array([0.3, 0.5, 0.2, 0.4, 0.6, -0.2]))
t = time.perf_counter()
assert len(robot.ik_all(T)) > 0
print(time.perf_counter() - t)
"""

FIRST_EAIK = """
import time, numpy as np, dhkin
robot = dhkin.load("m710ic50_paper")
T = robot.fk(np.array([0.3, 0.5, 0.2, 0.4, 0.6, -0.2]))
table = robot.dh
t = time.perf_counter()
from eaik.IK_DH import DhRobot
assert len(DhRobot(table.alpha, table.a, table.d).IK(T).Q) > 0
print(time.perf_counter() - t)
"""
