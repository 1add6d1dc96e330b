"""``dhkin workspace``: Monte Carlo workspace, reach statistics and reachability map, here or
on a dask scheduler."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from dhkin.cli._files import _output_folder
from dhkin.cli._progress import _Bar
from dhkin.errors import InvalidInputError

if TYPE_CHECKING:
    import argparse


def _client(address: str, timeout: float) -> Any:
    """A ``dask.distributed`` client of the scheduler at ``address`` (tcp://host:port)."""
    expected = "the address of a running dask scheduler (tcp://host:port)"
    try:
        from distributed import Client
        from distributed.comm import parse_address
    except ImportError as exc:
        raise InvalidInputError("--scheduler", address,
                                "dask.distributed installed: pip install distributed (from a "
                                "clone of dhkin: pip install -e '.[distributed]')"
                                ) from exc  # fmt: skip
    try:
        _, location = parse_address(address)
        if ":" not in location:
            raise ValueError("no port")
    except (ValueError, TypeError) as exc:
        raise InvalidInputError("--scheduler", address, expected, str(exc)) from exc
    try:
        return Client(address, timeout=timeout)
    except (OSError, TimeoutError, ValueError) as exc:
        raise InvalidInputError("--scheduler", address, expected, type(exc).__name__) from exc


def _cmd_workspace(args: argparse.Namespace) -> int:
    import time

    from dhkin import _memory, workspace
    from dhkin.errors import InsufficientMemoryError
    from dhkin.plots import plot_reachability, plot_workspace, save_png
    from dhkin.registry import load

    robot = load(args.robot)
    # every argument checked, and the work sized, before any of it starts
    n = workspace._count(args.n)
    workspace._seed(args.seed)
    workspace.check_reachability(robot, args.voxel, args.orientations)
    _memory.require(n * workspace.POSITION_BYTES, "--n", n, f"{n} flange positions")
    try:
        workspace.check_statistics(robot, n, args.seed)
    except InvalidInputError as exc:  # the cap, named as the command line spells it
        if isinstance(exc, InsufficientMemoryError):
            raise
        raise InvalidInputError("--n", n, exc.expected, exc.detail) from exc
    out = _output_folder(args.out)
    client = _client(args.scheduler, args.timeout) if args.scheduler else None
    try:
        t = time.perf_counter()
        points = workspace.sample_positions(robot, n, args.seed, client, _Bar("sampling    "))
        t_sample = time.perf_counter() - t
        stats = workspace.reach_statistics(robot, n, args.seed, client, _Bar("statistics  "))
        rmap = workspace.reachability_map(robot, args.voxel, args.orientations, client,
                                          _Bar("reachability"))  # fmt: skip
    finally:
        if client is not None:
            client.close()
    files = [
        save_png(
            plot_workspace(points, f"{robot.title}: workspace, {n} samples"),
            out / "workspace.png",
        ),
        save_png(
            plot_reachability(rmap.centers, rmap.fraction, rmap.voxel), out / "reachability.png"
        ),
    ]
    print(stats.table())
    print(f"{'sampling time [s]':40s} {t_sample:.3f}")
    print(f"{'voxels (reachable / dexterous)':40s} {int((rmap.fraction > 0).sum())} / "
          f"{len(rmap.dexterous)} of {len(rmap.centers)}, {rmap.voxel * 1000:.0f} mm, "
          f"{rmap.n_orientations} orientations")  # fmt: skip
    print(f"wrote {', '.join(str(f) for f in files)}")
    return 0
