"""Monte Carlo workspace sampling: dhkin's compiled D-H product against Pinocchio.

Run:  python benchmarks/bench_workspace.py [--n 1000000] [--threads 0]

Both compute flange positions of the same joint vectors (uniform in the limits, seed 0); the
ratio is Pinocchio's time over dhkin's (Pinocchio on a 20 000-sample subset, scaled). dhkin's
product runs over ``--threads`` threads (0, the library's default: one per available core), then
on one thread; Pinocchio's loop on one.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import pinocchio as pin

import dhkin
from dhkin import _dhkernel, workspace


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=1_000_000)
    parser.add_argument(
        "--threads", type=int, default=0, help="threads of a batch (0: a core each)"
    )
    args = parser.parse_args()
    robot = dhkin.load("m710ic50")
    workspace.sample_positions(robot, 10)
    _dhkernel.THREADS = args.threads
    best = min(_time(lambda: workspace.sample_positions(robot, args.n, seed=0)) for _ in range(3))
    _dhkernel.THREADS = 1
    one = min(_time(lambda: workspace.sample_positions(robot, args.n, seed=0)) for _ in range(3))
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
    threads = "a thread per core" if args.threads <= 0 else f"{args.threads} threads"
    print(f"{'dhkin workspace.sample_positions':40s} {best:8.3f} s ({threads})")
    print(f"{'dhkin workspace.sample_positions':40s} {one:8.3f} s (one thread)")
    print(f"{'Pinocchio framesForwardKinematics loop':40s} {t_pin:8.3f} s (from {m} samples)")
    print(
        f"ratio Pinocchio / dhkin: {t_pin / best:.1f} ({threads}), {t_pin / one:.1f} (one thread)"
    )


def _time(fn) -> float:
    t = time.perf_counter()
    fn()
    return time.perf_counter() - t


if __name__ == "__main__":
    main()
