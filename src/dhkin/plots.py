"""Matplotlib figures of trajectories (and, with :mod:`dhkin.workspace`, of workspaces).

Figures are built with the object API (no pyplot state) and saved atomically as PNG. Angles are
shown in degrees, labelled.
"""

from __future__ import annotations

import io
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from dhkin._atomic import atomic_write_bytes
from dhkin.errors import InvalidInputError
from dhkin.limits import JointLimits
from dhkin.traj.compare import Comparison
from dhkin.traj.trajectory import Trajectory

__all__ = [
    "plot_comparison",
    "plot_joint",
    "plot_reachability",
    "plot_workspace",
    "save_png",
    "write_comparison",
]

_LABELS = (
    "position [deg]",
    "velocity [deg/s]",
    "acceleration [deg/s²]",
    "jerk [deg/s³]",
)


def save_png(fig: Figure, path: str | Path, dpi: int = 110) -> Path:
    """Render ``fig`` to PNG and write it atomically."""
    FigureCanvasAgg(fig)
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi)
    return atomic_write_bytes(path, buffer.getvalue())


def _check_joint(traj: Trajectory, joint: int) -> None:
    if not isinstance(joint, (int, np.integer)) or not 0 <= joint < traj.n_joints:
        raise InvalidInputError("joint", joint, f"a joint index 0…{traj.n_joints - 1}")


def plot_joint(
    traj: Trajectory,
    joint: int,
    title: str | None = None,
    limits: JointLimits | None = None,
    rate: float = 500.0,
) -> Figure:
    """Position, velocity, acceleration and jerk of one joint over time (the paper's Fig. 6–8).

    Breakpoints are marked with dotted lines; ``limits`` draws ±limit bands of the velocity,
    acceleration and jerk and the position range (``lower``, ``upper``) of the joint.
    """
    _check_joint(traj, joint)
    if limits is not None and (
        not isinstance(limits, JointLimits) or limits.n_joints != traj.n_joints
    ):
        raise InvalidInputError("limits", limits, f"a JointLimits for {traj.n_joints} joints")
    s = traj.sample_at_rate(rate)
    fig = Figure(figsize=(7.0, 8.0), layout="constrained")
    axes = fig.subplots(4, 1, sharex=True)
    values = (s.q, s.qd, s.qdd, s.qddd)
    lim = limits.by_order() if limits is not None else {}
    for order, (ax, v) in enumerate(zip(axes, values)):
        ax.plot(s.t, np.degrees(v[:, joint]), color="C0", lw=1.6)
        for b in traj.breakpoints[1:-1]:
            ax.axvline(b, color="0.6", ls=":", lw=1)
        if order in lim:
            bound = np.degrees(lim[order][joint])
            ax.axhline(bound, color="C3", ls="--", lw=1)
            ax.axhline(-bound, color="C3", ls="--", lw=1)
        if order == 0 and limits is not None:
            for ends in (limits.lower, limits.upper):  # the position range
                if ends is not None:
                    ax.axhline(np.degrees(ends[joint]), color="C3", ls="--", lw=1)
        ax.set_ylabel(_LABELS[order])
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    name = traj.joint_names[joint]
    fig.suptitle(title or f"{traj.method}: joint {name}")
    return fig


def plot_comparison(
    trajectories: Sequence[Trajectory], joint: int, title: str | None = None, rate: float = 500.0
) -> Figure:
    """The four derivatives of one joint for several trajectories, overlaid."""
    if not trajectories:
        raise InvalidInputError("trajectories", [], "one or more trajectories")
    for traj in trajectories:
        _check_joint(traj, joint)
    fig = Figure(figsize=(7.5, 8.5), layout="constrained")
    axes = fig.subplots(4, 1, sharex=True)
    for i, traj in enumerate(trajectories):
        s = traj.sample_at_rate(rate)
        for order, ax in enumerate(axes):
            v = (s.q, s.qd, s.qdd, s.qddd)[order][:, joint]
            ax.plot(s.t, np.degrees(v), color=f"C{i}", lw=1.5,
                    label=f"{traj.method} ({traj.duration:.2f} s)")  # fmt: skip
    for order, ax in enumerate(axes):
        ax.set_ylabel(_LABELS[order])
        ax.grid(alpha=0.3)
    axes[0].legend(loc="best", fontsize="small")
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(title or f"joint {trajectories[0].joint_names[joint]}: methods compared")
    return fig


def plot_workspace(points: Any, title: str = "workspace", max_points: int = 60_000) -> Figure:
    """The paper's Figure 5: a 3-D view and the X-Y, X-Z and Y-Z projections of ``points`` [m]
    (shown in mm; at most ``max_points`` drawn, an even subsample)."""
    P = np.asarray(points, dtype=float)
    if P.ndim != 2 or P.shape[1] != 3 or len(P) == 0:
        raise InvalidInputError("points", P.shape, "a (k, 3) array of positions [m]")
    P = P[:: max(1, len(P) // max_points)] * 1000.0
    fig = Figure(figsize=(10.0, 8.5), layout="constrained")
    ax3 = fig.add_subplot(2, 2, 1, projection="3d")
    ax3.scatter(P[:, 0], P[:, 1], P[:, 2], s=0.2, c=P[:, 2], cmap="viridis", alpha=0.4)
    ax3.set_xlabel("x [mm]")
    ax3.set_ylabel("y [mm]")
    ax3.set_zlabel("z [mm]")
    ax3.set_title("(a) 3-D")
    for k, (i, j, name) in enumerate(((0, 1, "X-Y"), (0, 2, "X-Z"), (1, 2, "Y-Z")), start=2):
        ax = fig.add_subplot(2, 2, k)
        ax.scatter(P[:, i], P[:, j], s=0.2, c=P[:, 2 if name != "X-Y" else 0], cmap="viridis",
                   alpha=0.3, rasterized=True)  # fmt: skip
        ax.set_aspect("equal")
        ax.set_xlabel(f"{'xyz'[i]} [mm]")
        ax.set_ylabel(f"{'xyz'[j]} [mm]")
        ax.set_title(f"({'abcd'[k - 1]}) {name} plane")
        ax.grid(alpha=0.3)
    fig.suptitle(title)
    return fig


def plot_reachability(centers: Any, fraction: Any, voxel: float, title: str = "") -> Figure:
    """The dexterous workspace: reachable-orientation fraction on the X-Z slice through y = 0."""
    C = np.asarray(centers, dtype=float)
    f = np.asarray(fraction, dtype=float)
    sl = np.abs(C[:, 1]) < voxel / 2 + 1e-12
    fig = Figure(figsize=(7.0, 6.0), layout="constrained")
    ax = fig.add_subplot(1, 1, 1)
    sc = ax.scatter(C[sl, 0] * 1000, C[sl, 2] * 1000, c=f[sl], cmap="magma", vmin=0, vmax=1,
                    marker="s", s=(voxel * 120) ** 2)  # fmt: skip
    fig.colorbar(sc, ax=ax, label="fraction of orientations reachable")
    ax.set_aspect("equal")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("z [mm]")
    ax.set_title(title or f"reachability map, slice y = 0 (voxel {voxel * 1000:.0f} mm)")
    ax.grid(alpha=0.3)
    return fig


def write_comparison(result: Comparison, out: str | Path, joint: int, rate: float = 100.0
                     ) -> list[Path]:  # fmt: skip
    """The files of a :func:`~dhkin.traj.compare.compare_methods` result, written to ``out``.

    For each planned method ``<name>.csv`` (samples at ``rate`` [Hz], degrees, units in the
    header), ``<name>.json`` (the exact trajectory) and ``<name>_J<k>.png``; for each
    time-scaled one (the time-optimal 3-5-3 included) ``<name>_at_limits.csv`` and ``.json``; and
    ``comparison_J<k>.png``, ``comparison_at_limits_J<k>.png``, for joint index ``joint``
    (0-based; ``k = joint + 1``). Every file is written atomically.
    """
    out = Path(out)
    k = joint + 1
    files = []
    for name, traj in result.planned.items():
        files.append(traj.to_csv(out / f"{name}.csv", rate=rate, unit="deg"))
        files.append(traj.to_json(out / f"{name}.json"))
        files.append(
            save_png(plot_joint(traj, joint, limits=result.limits), out / f"{name}_J{k}.png")
        )
    for name, traj in result.scaled.items():
        files.append(traj.to_csv(out / f"{name}_at_limits.csv", rate=rate, unit="deg"))
        files.append(traj.to_json(out / f"{name}_at_limits.json"))
    files.append(save_png(plot_comparison(list(result.planned.values()), joint),
                          out / f"comparison_J{k}.png"))  # fmt: skip
    if result.scaled:  # empty when every plan leaves the joint range
        files.append(save_png(plot_comparison(list(result.scaled.values()), joint,
                                              title=f"J{k}, time-scaled onto the limits"),
                              out / f"comparison_at_limits_J{k}.png"))  # fmt: skip
    return files
