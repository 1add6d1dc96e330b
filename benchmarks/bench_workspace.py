"""Monte Carlo workspace sampling: dhkin's compiled D-H product against Pinocchio, one core.

Run:  python benchmarks/bench_workspace.py [--n 1000000]

Both compute flange positions of the same joint vectors (uniform in the limits, seed 0); the
ratio is Pinocchio's time over dhkin's (Pinocchio on a 20 000-sample subset, scaled).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import pinocchio as pin

import dhkin
from dhkin import workspace


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=1_000_000)
    args = parser.parse_args()
    robot = dhkin.load("m710ic50")
    workspace.sample_positions(robot, 10)  # load the compiled kernel
    best = min(_time(lambda: workspace.sample_positions(robot, args.n, seed=0)) for _ in range(3))
    m = 20_000
    Q = np.random.default_rng(0).uniform(robot.lower, robot.upper, (m, 6))
    data = robot.model.createData()
    fid = robot.model.getFrameId("flange")

    def pinocchio_loop() -> None:
        for q in Q:
            pin.framesForwardKinematics(robot.model, data, q)
            data.oMf[fid].translation.copy()

    t_pin = min(_time(pinocchio_loop) for _ in range(3)) * args.n / m
    print(f"{args.n} flange positions, uniform joint vectors (random numbers included)")
    print(f"{'dhkin workspace.sample_positions':40s} {best:8.3f} s")
    print(f"{'Pinocchio framesForwardKinematics loop':40s} {t_pin:8.3f} s (from {m} samples)")
    print(f"ratio Pinocchio / dhkin: {t_pin / best:.1f}")


def _time(fn) -> float:
    t = time.perf_counter()
    fn()
    return time.perf_counter() - t


if __name__ == "__main__":
    main()
