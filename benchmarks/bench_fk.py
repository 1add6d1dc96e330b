"""Forward kinematics and Jacobians of the FANUC M-710iC/50: dhkin beside Pinocchio, one process.

Run:  python benchmarks/bench_fk.py [--batch 1000000] [--jacobian-peak 10000000] [--threads 0]

Every row times dhkin and its anchor in the same run and prints the ratio (dhkin / anchor) and
the goal. Single calls are medians of many calls; Pinocchio loops over a batch are timed on a
20 000-vector subset and scaled. dhkin's batches run over ``--threads`` threads (0, the library's
default: one per available core) and again on one thread. The first batch calls of a new process
(C kernels compiled at install: nothing to build) run in a subprocess, against the same call
repeated there. Peak memory rows run in a fresh subprocess each, and report the peak resident set
(``VmHWM``, its high-water mark reset just before the call through ``/proc/self/clear_refs``) less
the resident set before the call, divided by the result's size (Linux).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin

import dhkin
from dhkin import _dhkernel, workspace

try:
    from timing import median_time
except ImportError:  # run from another folder
    sys.path.insert(0, str(__import__("pathlib").Path(__file__).parent))
    from timing import median_time

SUBSET = 20_000
WORLD_ALIGNED = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def _once(fn: Callable[[], object]) -> float:
    best = float("inf")
    for _ in range(3):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def _high_water() -> int:
    """The peak resident set [bytes] of this process's memory (``VmHWM``, which ``clear_refs``
    resets; ``ru_maxrss`` also carries the parent's peak from before the ``exec``)."""
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) * 1024
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


def _peak_child(call: str, count: int) -> None:
    """In a subprocess: the growth of the peak RSS [bytes] during one batch call, as JSON."""
    robot = dhkin.load("m710ic50")
    Q = np.random.default_rng(0).uniform(robot.lower, robot.upper, (count, robot.n))
    getattr(robot, call)(Q[:2])  # load the kernel
    with open("/proc/self/clear_refs", "w") as f:  # reset the high-water mark to the RSS now
        f.write("5")
    with open("/proc/self/statm") as f:
        before = int(f.read().split()[1]) * resource.getpagesize()
    result = getattr(robot, call)(Q)
    after = _high_water()
    print(json.dumps({"growth": after - before, "output": result.nbytes, "peak": after}))


FIRST_COUNT = 10_000  # joint vectors of the first batch calls in a new process


def _first_child() -> None:
    """In a new process: the first and the second batch fk, jacobian and workspace sample [s]."""
    robot = dhkin.load("m710ic50")
    Q = np.random.default_rng(0).uniform(robot.lower, robot.upper, (FIRST_COUNT, robot.n))
    calls = {
        "fk": lambda: robot.fk(Q),
        "jacobian": lambda: robot.jacobian(Q),
        "workspace": lambda: workspace.sample_positions(robot, FIRST_COUNT),
    }
    times = {}
    for name, call in calls.items():
        t = time.perf_counter()
        call()
        first = time.perf_counter() - t
        times[name] = (first, _once(call))
    print(json.dumps(times))


def _first() -> dict[str, Any]:
    out = subprocess.run(
        [sys.executable, __file__, "--first-child"], check=True, capture_output=True, text=True
    ).stdout
    return json.loads(out.strip().splitlines()[-1])


def _peak(call: str, count: int) -> dict[str, float]:
    out = subprocess.run(
        [sys.executable, __file__, "--peak-child", call, str(count)],
        check=True, capture_output=True, text=True,
    ).stdout  # fmt: skip
    return json.loads(out.strip().splitlines()[-1])


def _row(what: str, ours: float, anchor: float, anchor_name: str, goal: str, unit: str) -> None:
    scale, label = {"us": (1e6, "µs"), "ms": (1e3, "ms")}.get(unit, (1.0, "s"))
    print(
        f"{what:30s} {ours * scale:10.3f} {label:2s} | {anchor_name:34s} "
        f"{anchor * scale:10.3f} {label:2s} | ratio {ours / anchor:6.2f} | goal {goal}"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--batch", type=int, default=1_000_000)
    parser.add_argument("--jacobian-peak", type=int, default=10_000_000)
    parser.add_argument(
        "--threads", type=int, default=0, help="threads of a batch (0: a core each)"
    )
    parser.add_argument("--peak-child", nargs=2, metavar=("CALL", "COUNT"), help=argparse.SUPPRESS)
    parser.add_argument("--first-child", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.peak_child:
        _peak_child(args.peak_child[0], int(args.peak_child[1]))
        return
    if args.first_child:
        _first_child()
        return
    _dhkernel.THREADS = args.threads

    robot = dhkin.load("m710ic50")
    model, data = robot.model, robot.model.createData()
    fid = model.getFrameId("flange")
    q = robot.configuration("check")
    rng = np.random.default_rng(0)
    Q = rng.uniform(robot.lower, robot.upper, (args.batch, robot.n))
    sub = Q[:SUBSET]
    # load the kernels
    robot.fk(Q[:2]), robot.jacobian(Q[:2]), workspace.sample_positions(robot, 10)

    def pin_fk() -> object:
        pin.forwardKinematics(model, data, q)
        return pin.updateFramePlacement(model, data, fid).homogeneous

    def pin_fk_loop() -> None:
        for qi in sub:
            pin.forwardKinematics(model, data, qi)
            pin.updateFramePlacement(model, data, fid).homogeneous  # noqa: B018

    def pin_jac_loop() -> None:
        for qi in sub:
            pin.computeFrameJacobian(model, data, qi, fid, WORLD_ALIGNED)

    def pin_position_loop() -> None:
        for qi in sub:
            pin.forwardKinematics(model, data, qi)
            pin.updateFramePlacement(model, data, fid).translation  # noqa: B018

    scale = args.batch / SUBSET
    cores = "one per core" if args.threads <= 0 else str(args.threads)
    print(
        f"FANUC M-710iC/50, batches of {args.batch} joint vectors, one process; batches over "
        f"{cores} thread(s) ({len(os.sched_getaffinity(0))} cores), then one"
    )
    _row("fk, one q (4×4)", median_time(lambda: robot.fk(q), 20_000), median_time(pin_fk, 20_000),
         "Pinocchio fk + frame placement", "≤ 2 µs", "us")  # fmt: skip
    _row(f"fk, {args.batch} q", _once(lambda: robot.fk(Q)), _once(pin_fk_loop) * scale,
         "Python loop over Pinocchio", "≤ 0.1 s", "s")  # fmt: skip
    _row("jacobian, one q (6×6)", median_time(lambda: robot.jacobian(q), 20_000),
         median_time(lambda: pin.computeFrameJacobian(model, data, q, fid, WORLD_ALIGNED), 20_000),
         "Pinocchio computeFrameJacobian", "—", "us")  # fmt: skip
    # a mounted robot with a tool: T_world_tcp and the TCP's Jacobian (Pinocchio: the flange's)
    framed = robot.with_base(robot.fk(0.3 * q)).with_tool(robot.fk(-0.2 * q))
    _row("fk, one q, base + tool", median_time(lambda: framed.fk(q), 20_000),
         median_time(pin_fk, 20_000), "Pinocchio fk + frame placement", "≤ 2 µs", "us")  # fmt: skip
    _row("jacobian, one q, base + tool", median_time(lambda: framed.jacobian(q), 20_000),
         median_time(lambda: pin.computeFrameJacobian(model, data, q, fid, WORLD_ALIGNED), 20_000),
         "Pinocchio computeFrameJacobian", "—", "us")  # fmt: skip
    _row(f"jacobian, {args.batch} q", _once(lambda: robot.jacobian(Q)),
         _once(pin_jac_loop) * scale, "Python loop over Pinocchio", "—", "s")  # fmt: skip
    positions = _once(lambda: workspace.sample_positions(robot, args.batch))
    t_pin_positions = _once(pin_position_loop) * scale
    _row(f"workspace positions, {args.batch}", positions,
         t_pin_positions, "Python loop over Pinocchio", "—", "s")  # fmt: skip
    _dhkernel.THREADS = 1
    _row(f"fk, {args.batch} q, 1 thread", _once(lambda: robot.fk(Q)),
         _once(pin_fk_loop) * scale, "Python loop over Pinocchio", "≤ 0.1 s", "s")  # fmt: skip
    _row(f"jacobian, {args.batch} q, 1 thread", _once(lambda: robot.jacobian(Q)),
         _once(pin_jac_loop) * scale, "Python loop over Pinocchio", "—", "s")  # fmt: skip
    _row(f"workspace, {args.batch}, 1 thread",
         _once(lambda: workspace.sample_positions(robot, args.batch)), t_pin_positions,
         "Python loop over Pinocchio", "—", "s")  # fmt: skip
    _dhkernel.THREADS = args.threads

    first = _first()
    for name in ("fk", "jacobian", "workspace"):
        t_first, t_again = first[name]
        _row(f"first {name}, new process", t_first, t_again,
             f"the same call again ({FIRST_COUNT} q)", "milliseconds", "ms")  # fmt: skip

    for call, count in (("fk", args.batch), ("jacobian", args.jacobian_peak)):
        if count <= 0:
            continue
        r = _peak(call, count)
        print(
            f"{call + ', ' + str(count) + ' q, peak memory':30s} growth {r['growth'] / 2**30:6.3f} "
            f"GiB for a {r['output'] / 2**30:6.3f} GiB result = {r['growth'] / r['output']:5.2f} × "
            f"(process peak {r['peak'] / 2**30:.2f} GiB) | goal ≤ 1.5 ×"
        )


if __name__ == "__main__":
    main()
