"""``dhkin urdf``, ``dhkin robots`` and ``dhkin demo``: the URDF of a D-H table, the robots
known by name, the whole job on the embedded robot."""

from __future__ import annotations

import math
import sys
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import argparse


def _cmd_urdf(args: argparse.Namespace) -> int:
    from dhkin.dh import load_table
    from dhkin.urdf import table_to_urdf, write_urdf

    table = load_table(args.table)
    if args.output is None:
        sys.stdout.write(table_to_urdf(table, args.link_radius))
        return 0
    path = write_urdf(table, args.output, args.link_radius)
    print(f"wrote {path} ({table.n} joints, {table.convention} D-H, tip frame 'flange')")
    return 0


def _cmd_robots(args: argparse.Namespace) -> int:
    from dhkin.registry import robot_names

    for name in robot_names():
        print(name)
    return 0


def _cmd_demo(args: argparse.Namespace) -> int:
    from dhkin.demo import run_demo

    # --live holds the viewer until Ctrl-C unless --hold says how long
    hold = math.inf if args.hold is None else args.hold
    run_demo(args.out, live=args.live, hold=hold, playback_speed=args.playback_speed)
    return 0
