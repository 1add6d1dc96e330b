"""Matplotlib figures of trajectories (and, with :mod:`dhkin.workspace`, of workspaces).

Figures are built with the object API (no pyplot state) and saved atomically as PNG. Angles are
shown in degrees, labelled.
"""

from __future__ import annotations

import functools
import io
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import matplotlib
import matplotlib.image
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from dhkin._atomic import atomic_write_bytes
from dhkin._validate import whole_number
from dhkin.errors import InvalidInputError
from dhkin.limits import JointLimits, joint_label
from dhkin.traj.compare import Comparison
from dhkin.traj.trajectory import Trajectory

__all__ = [
    "plot_comparison",
    "plot_joints",
    "plot_reachability",
    "plot_workspace",
    "save_png",
]

_LABELS = (
    "position [deg]",
    "velocity [deg/s]",
    "acceleration [deg/s²]",
    "jerk [deg/s³]",
)


MAX_CURVE_SAMPLES = 20_000
"""The most samples a curve of :func:`plot_joint`, :func:`plot_joints` or
:func:`plot_comparison` is drawn with, whatever their ``rate`` (far more than a figure is pixels
wide): a plan of thousands of segments draws in a second instead of sampling millions of
points."""


def _curve(traj: Trajectory, rate: float) -> Any:
    """The :class:`~dhkin.traj.trajectory.Sample` a curve of ``traj`` is drawn from: at ``rate``
    [Hz], or at most :data:`MAX_CURVE_SAMPLES` samples over the whole trajectory."""
    cap = MAX_CURVE_SAMPLES / traj.duration
    return traj.sample_at_rate(cap if isinstance(rate, (int, float)) and rate > cap else rate)


def _margins(fig: Figure, rows: int, cols: int, top: float = 0.5, hgap: float = 0.2,
             left: float = 0.95, right: float = 0.15, bottom: float = 0.55,
             wgap: float = 0.95) -> None:  # fmt: skip
    """Place the ``rows`` × ``cols`` panels of ``fig`` by the figure's margins and the gaps
    between panels [inch] (the defaults leave room for a figure title, tick labels of up to
    six characters and an axis label on the left, and one on the bottom).

    Fixed margins lay a figure out without measuring its text first, which costs as much as
    drawing it; :func:`save_png` checks after drawing that the text fits in them and otherwise
    draws the figure again with matplotlib's tight layout."""
    width, height = fig.get_size_inches()
    panel_h = (height - top - bottom - (rows - 1) * hgap) / rows
    panel_w = (width - left - right - (cols - 1) * wgap) / cols
    fig.subplots_adjust(left=left / width, right=1 - right / width, top=1 - top / height,
                        bottom=bottom / height, hspace=hgap / panel_h,
                        wspace=wgap / panel_w)  # fmt: skip


def _texts_fit(fig: Figure, renderer: Any) -> bool:
    """Whether every visible text of the drawn ``fig`` (titles, axis and tick labels) lies
    inside the figure, outside every panel but its own and clear of the texts of the figure and
    the other panels, and every legend fits inside its panel (where ``loc="best"`` places it)."""
    frame = fig.bbox
    panels = [ax for ax in fig.axes if ax.get_visible()]
    texts: list[tuple[Any, Any]] = [(None, t) for t in fig.texts if t.get_text()]
    for ax in panels:
        own = [ax.title, ax.xaxis.label, ax.yaxis.label, ax.xaxis.offsetText,
               ax.yaxis.offsetText]  # fmt: skip
        texts += [(ax, t) for t in own if t.get_text()]
        # the labels of the ticks in view: those centred along their axis' extent (the
        # locator also labels ticks beyond it, which are not drawn)
        for labels, along in ((ax.get_xticklabels(), 0), (ax.get_yticklabels(), 1)):
            lo, hi = ax.bbox.extents[along] - 0.5, ax.bbox.extents[along + 2] + 0.5
            for t in labels:
                if t.get_visible() and t.get_text():
                    box = t.get_window_extent(renderer)
                    if lo <= (box.extents[along] + box.extents[along + 2]) / 2 <= hi:
                        texts.append((ax, t))
        legend = ax.get_legend()
        if legend is not None:  # its size (its place would be searched for again)
            size = legend._legend_box.get_bbox(renderer)  # type: ignore[attr-defined]
            font = legend._fontsize  # type: ignore[attr-defined]  # [pt]
            pad = 2 * legend.borderaxespad * renderer.points_to_pixels(font)
            if size.width + pad > ax.bbox.width or size.height + pad > ax.bbox.height:
                return False
    placed = []
    for owner, text in texts:
        if not text.get_visible():
            continue
        box = text.get_window_extent(renderer)
        if box.x0 < frame.x0 or box.y0 < frame.y0 or box.x1 > frame.x1 or box.y1 > frame.y1:
            return False
        if any(ax is not owner and ax.bbox.overlaps(box) for ax in panels):
            return False
        placed.append((owner, box))
    for i, (owner, box) in enumerate(placed):  # a panel's own texts are matplotlib's to place
        if any((o is not owner or owner is None) and box.overlaps(b) for o, b in placed[i + 1 :]):
            return False
    return True


_SAVEFIG_DEFAULTS = {"savefig.transparent": False, "savefig.facecolor": "auto",
                     "savefig.edgecolor": "auto", "savefig.bbox": None}  # fmt: skip


def save_png(fig: Figure, path: str | Path, dpi: int = 110) -> Path:
    """Render ``fig`` to PNG at ``dpi`` and write it to ``path`` atomically; returns the path.

    A figure laid out by fixed margins (no layout engine) is drawn once; if any of its text
    would be cut off or overlap another panel or its texts, it is drawn again with matplotlib's
    tight layout. Where the ``savefig.*`` settings of matplotlib's rcParams that a drawn canvas
    does not apply (transparency, face and edge colour, a tight box) were changed, the figure is
    laid out tightly and saved by ``Figure.savefig``, which applies them."""
    buffer = io.BytesIO()
    rc: Any = matplotlib.rcParams
    if any(rc[key] != value for key, value in _SAVEFIG_DEFAULTS.items()):
        if fig.get_layout_engine() is None:
            fig.set_layout_engine("tight")
        FigureCanvasAgg(fig)
        fig.savefig(buffer, format="png", dpi=dpi)
        return atomic_write_bytes(path, buffer.getvalue())
    shown = fig.dpi
    fig.set_dpi(dpi)
    try:
        canvas = FigureCanvasAgg(fig)
        canvas.draw()
        if fig.get_layout_engine() is None and not _texts_fit(fig, canvas.get_renderer()):
            fig.set_layout_engine("tight")
            canvas.draw()
        matplotlib.image.imsave(buffer, np.asarray(canvas.buffer_rgba()), format="png",
                                dpi=dpi)  # fmt: skip
    finally:
        fig.set_dpi(shown)  # as savefig leaves it
    return atomic_write_bytes(path, buffer.getvalue())


def _check_joint(traj: Trajectory, joint: int) -> None:
    n = traj.n_joints
    whole_number(joint, "joint", f"a joint index 0…{n - 1}", minimum=0, maximum=n - 1)


def _legend(ax: Any) -> None:
    """A legend of the labelled lines of ``ax``, each label once."""
    handles, labels = ax.get_legend_handles_labels()
    unique = dict(zip(labels, handles))
    if unique:
        ax.legend(unique.values(), unique.keys(), loc="best", fontsize="small")


def _draw_joint(ax: Any, traj: Trajectory, s: Any, joint: int, order: int,
                limits: JointLimits | None, color: str = "C0") -> None:  # fmt: skip
    """One derivative (``order`` 0…3) of one joint over time, with its vias and limits."""
    values = (s.q, s.qd, s.qdd, s.qddd)[order]
    ax.plot(s.t, np.degrees(values[:, joint]), color=color, lw=1.6, label=traj.method)
    vias = traj.breakpoints[1:-1]
    if len(vias):  # one line for all of them (a thousand lines make the legend's layout crawl)
        x = np.repeat(vias, 3)
        x[2::3] = np.nan
        ax.plot(x, np.tile([0.0, 1.0, np.nan], len(vias)), color="0.6", ls=":", lw=1,
                label="via", transform=ax.get_xaxis_transform())  # fmt: skip
    lim = limits.by_order() if limits is not None else {}
    if order in lim:
        bound = np.degrees(lim[order][joint])
        word = ("", "velocity", "acceleration", "jerk")[order]
        ax.axhline(bound, color="C3", ls="--", lw=1, label=f"{word} limit ±")
        ax.axhline(-bound, color="C3", ls="--", lw=1)
    if order == 0 and limits is not None:
        for ends in (limits.lower, limits.upper):  # the position range
            if ends is not None:
                ax.axhline(np.degrees(ends[joint]), color="C3", ls="--", lw=1,
                           label="joint range")  # fmt: skip
    ax.set_ylabel(_LABELS[order])
    ax.grid(alpha=0.3)


def _check_limits(traj: Trajectory, limits: JointLimits | None) -> None:
    if limits is not None and (
        not isinstance(limits, JointLimits) or limits.n_joints != traj.n_joints
    ):
        raise InvalidInputError("limits", limits, f"a JointLimits for {traj.n_joints} joints")


def plot_joint(
    traj: Trajectory,
    joint: int,
    title: str | None = None,
    limits: JointLimits | None = None,
    rate: float = 500.0,
) -> Figure:
    """Position, velocity, acceleration and jerk of one joint of ``traj`` over time (the paper's
    Fig. 6–8), under ``title`` (default: the method and the joint).

    ``joint`` is the 0-based joint index; ``rate`` [Hz] the sampling of the curves (at most
    :data:`MAX_CURVE_SAMPLES` samples each). The vias (inner breakpoints) are dotted grey lines;
    ``limits`` draws the ±limit of the velocity [deg/s], acceleration [deg/s²] and jerk [deg/s³]
    and the position range (``lower``, ``upper``) [deg] of the joint as dashed red lines. Each
    panel has a legend of what it draws.
    """
    _check_joint(traj, joint)
    _check_limits(traj, limits)
    s = _curve(traj, rate)
    fig = Figure(figsize=(7.0, 8.0))
    axes = fig.subplots(4, 1, sharex=True)
    _margins(fig, 4, 1)
    for order, ax in enumerate(axes):
        _draw_joint(ax, traj, s, joint, order, limits)
        _legend(ax)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(title or f"{traj.method}: {joint_label(joint, traj.joint_names[joint])}")
    return fig


def plot_joints(
    traj: Trajectory,
    order: int = 0,
    title: str | None = None,
    limits: JointLimits | None = None,
    rate: float = 500.0,
) -> Figure:
    """One derivative of every joint of ``traj`` over time, one panel per joint (J1 first), under
    ``title``.

    ``order`` picks the quantity: 0 position [deg], 1 velocity [deg/s], 2 acceleration
    [deg/s²], 3 jerk [deg/s³]. Vias and ``limits`` are drawn as in :func:`plot_joint`, with a
    legend in the first panel; ``rate`` [Hz] is the sampling of the curves (at most
    :data:`MAX_CURVE_SAMPLES` samples each).
    """
    whole_number(order, "order", "0 (position), 1, 2 or 3 (jerk)", minimum=0, maximum=3)
    _check_limits(traj, limits)
    s = _curve(traj, rate)
    n = traj.n_joints
    cols = 2 if n > 3 else 1
    rows = -(-n // cols)
    fig = Figure(figsize=(5.0 * cols, 2.2 * rows + 0.6))
    grid = fig.subplots(rows, cols, sharex=True, squeeze=False)
    _margins(fig, rows, cols, top=0.6, hgap=0.4)  # room for each panel's title
    axes = list(grid.ravel())
    for joint, ax in enumerate(axes[:n]):
        _draw_joint(ax, traj, s, joint, order, limits)
        ax.set_title(joint_label(joint, traj.joint_names[joint]), fontsize="medium")
    for ax in axes[n:]:
        ax.set_visible(False)
    _legend(axes[0])
    for ax in grid[-1]:
        ax.set_xlabel("time [s]")
    word = ("position", "velocity", "acceleration", "jerk")[order]
    fig.suptitle(title or f"{traj.method}: {word} of every joint")
    return fig


def plot_comparison(
    trajectories: Sequence[Trajectory], joint: int, title: str | None = None, rate: float = 500.0
) -> Figure:
    """The four derivatives of joint ``joint`` (0-based) of each of ``trajectories``, overlaid,
    sampled at ``rate`` [Hz], under ``title``."""
    if not trajectories:
        raise InvalidInputError("trajectories", [], "one or more trajectories")
    for traj in trajectories:
        _check_joint(traj, joint)
    fig = Figure(figsize=(7.5, 8.5))
    axes = fig.subplots(4, 1, sharex=True)
    _margins(fig, 4, 1)
    for i, traj in enumerate(trajectories):
        s = _curve(traj, rate)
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
    (shown in mm; at most ``max_points`` drawn, an even subsample), under ``title``.

    The colour of every point, in all four panels, is its height z [mm] on one scale, explained
    by one colourbar: in the X-Z and Y-Z planes it repeats the vertical axis, in the 3-D view and
    the X-Y plane it shows what the view hides.
    """
    P = np.asarray(points, dtype=float)
    if P.ndim != 2 or P.shape[1] != 3 or len(P) == 0:
        raise InvalidInputError("points", P.shape, "a (k, 3) array of positions [m]")
    P = P[:: max(1, len(P) // max_points)] * 1000.0
    z = P[:, 2]
    scale: dict[str, Any] = {"c": z, "cmap": "viridis", "vmin": float(z.min()),
                             "vmax": float(z.max())}  # fmt: skip
    fig = Figure(figsize=(10.5, 8.5), layout="constrained")
    ax3 = fig.add_subplot(2, 2, 1, projection="3d")
    ax3.scatter(P[:, 0], P[:, 1], P[:, 2], s=0.2, alpha=0.4, **scale)
    ax3.set_xlabel("x [mm]")
    ax3.set_ylabel("y [mm]")
    ax3.set_zlabel("z [mm]")
    ax3.set_title("(a) 3-D")
    axes = [ax3]
    mappable: Any = None
    for k, (i, j, name) in enumerate(((0, 1, "X-Y"), (0, 2, "X-Z"), (1, 2, "Y-Z")), start=2):
        ax = fig.add_subplot(2, 2, k)
        mappable = ax.scatter(P[:, i], P[:, j], s=0.2, alpha=0.3, rasterized=True, **scale)
        ax.set_aspect("equal")
        ax.set_xlabel(f"{'xyz'[i]} [mm]")
        ax.set_ylabel(f"{'xyz'[j]} [mm]")
        ax.set_title(f"({'abcd'[k - 1]}) {name} plane")
        ax.grid(alpha=0.3)
        axes.append(ax)
    colorbar = fig.colorbar(mappable, ax=axes, shrink=0.6, label="z [mm] (colour in every panel)")
    if colorbar.solids is not None:  # opaque colours on the bar, whatever the points' alpha
        colorbar.solids.set_alpha(1.0)
    fig.suptitle(title)
    return fig


def plot_reachability(centers: Any, fraction: Any, voxel: float, title: str = "") -> Figure:
    """The dexterous workspace under ``title``: the reachable-orientation ``fraction`` of each
    voxel (``centers`` [m], edge ``voxel`` [m]) on the X-Z slice through y = 0."""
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


def write_comparison(result: Comparison, out: str | Path, joint: int, rate: float = 100.0,
                     all_joints: bool = False, robot: Any = None, *,
                     plots: bool = True) -> list[Path]:  # fmt: skip
    """The files of ``result``, a :func:`~dhkin.traj.compare.compare_methods` result, written to
    ``out``.

    For each planned method ``<name>.csv`` (samples at ``rate`` [Hz], degrees, units in the
    header), ``<name>.json`` (the exact trajectory) and ``<name>_J<k>.png``; for each
    time-scaled one (the time-optimal 3-5-3 included) ``<name>_at_limits.csv`` and ``.json``; and
    ``comparison_J<k>.png`` (when a method was planned at given durations),
    ``comparison_at_limits_J<k>.png`` (when one was time-scaled), for joint index ``joint``
    (0-based; ``k = joint + 1``); with ``all_joints``, also ``<name>_joints.png`` for each
    planned method, the position of every joint on its own panel (:func:`plot_joints`). Every
    file is written atomically; :func:`comparison_writers` writes them one at a time. The
    ``robot`` whose joints were planned, when it has FANUC controller conventions, adds the
    controller's columns to the CSV files (:meth:`~dhkin.traj.Trajectory.to_csv`). Without
    ``plots``, only the CSV and JSON files are written (no figure is drawn).
    """
    writers = comparison_writers(result, out, joint, rate, all_joints, robot, plots=plots)
    return [write() for write in writers]


def comparison_writers(result: Comparison, out: str | Path, joint: int, rate: float = 100.0,
                       all_joints: bool = False, robot: Any = None, *,
                       plots: bool = True) -> list[Callable[[], Path]]:  # fmt: skip
    """The files :func:`write_comparison` writes of ``result`` to ``out`` (joint ``joint``,
    CSV at ``rate`` [Hz], ``all_joints``, ``robot`` and ``plots`` as there), one call each:
    calling one writes its file atomically and returns its path, so that a caller can report
    each one as it is written."""
    if not isinstance(plots, bool):
        raise InvalidInputError("plots", plots, "True or False")
    if all_joints and not plots:
        raise InvalidInputError(
            "all_joints", all_joints, "False when plots is False (it is a plot)"
        )
    out = Path(out)
    k = joint + 1
    jobs: list[Callable[[], Path]] = []
    for name, traj in result.planned.items():
        jobs.append(functools.partial(traj.to_csv, out / f"{name}.csv", rate=rate, unit="deg",
                                      robot=robot))  # fmt: skip
        jobs.append(functools.partial(traj.to_json, out / f"{name}.json"))
        if plots:
            jobs.append(functools.partial(_save, plot_joint, out / f"{name}_J{k}.png", traj,
                                          joint, limits=result.limits))  # fmt: skip
        if all_joints:
            jobs.append(functools.partial(_save, plot_joints, out / f"{name}_joints.png", traj,
                                          0, limits=result.limits))  # fmt: skip
    for name, traj in result.scaled.items():
        jobs.append(functools.partial(traj.to_csv, out / f"{name}_at_limits.csv", rate=rate,
                                      unit="deg", robot=robot))  # fmt: skip
        jobs.append(functools.partial(traj.to_json, out / f"{name}_at_limits.json"))
    if result.planned and plots:
        jobs.append(functools.partial(_save, plot_comparison, out / f"comparison_J{k}.png",
                                      list(result.planned.values()), joint))  # fmt: skip
    if result.scaled and plots:  # empty when every plan leaves the joint range
        jobs.append(functools.partial(_save, plot_comparison,
                                      out / f"comparison_at_limits_J{k}.png",
                                      list(result.scaled.values()), joint,
                                      title=f"J{k}, time-scaled onto the limits"))  # fmt: skip
    return jobs


def _save(plot: Callable[..., Figure], path: Path, *args: Any, **kwargs: Any) -> Path:
    """``plot(*args, **kwargs)`` saved to ``path`` as PNG (:func:`save_png`)."""
    return save_png(plot(*args, **kwargs), path)
