"""The figures a user reads: what each line is (legends), every joint on its own panel, and one
colour scale, explained, across the workspace views. Curves are checked against the textbook
cubic, not against the trajectory code."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from PIL import Image

import dhkin
from dhkin.limits import JointLimits
from dhkin.plots import plot_comparison, plot_joint, plot_joints, plot_workspace, save_png
from dhkin.traj import cubic, cubic_through

Q0 = np.radians([0.0, 90.0, 0.0, 0.0, 90.0, 0.0])
QF = np.radians([45.0, 60.0, -20.0, 0.0, 40.0, 120.0])
T = 2.0
LIMITS = JointLimits.create(np.radians(180.0), np.radians(400.0), np.radians(4000.0),
                            np.radians(-170.0), np.radians(170.0), n_joints=6)  # fmt: skip


def _textbook_cubic(t: np.ndarray) -> np.ndarray:
    """q(t) of a cubic at rest at both ends [deg]: q0 + Δ·(3s² − 2s³), s = t / T."""
    s = t[:, None] / T
    return np.degrees(Q0 + (QF - Q0) * (3 * s**2 - 2 * s**3))


def _legend(ax: object) -> list[str]:
    legend = ax.get_legend()  # type: ignore[attr-defined]
    return [] if legend is None else [t.get_text() for t in legend.get_texts()]


def test_plot_joint_explains_every_line() -> None:
    traj = cubic_through(np.array([Q0, QF, Q0]), [T, T])
    fig = plot_joint(traj, 1, limits=LIMITS)
    labels = [_legend(ax) for ax in fig.axes]
    assert labels[0] == ["cubic", "via", "joint range"]
    assert labels[1] == ["cubic", "via", "velocity limit ±"]
    assert labels[2] == ["cubic", "via", "acceleration limit ±"]
    assert labels[3] == ["cubic", "via", "jerk limit ±"]
    vias = [line for line in fig.axes[0].get_lines() if line.get_label() == "via"]
    assert [float(line.get_xdata()[0]) for line in vias] == [T]
    assert fig._suptitle.get_text() == "cubic: J2"


def test_plot_joints_draws_every_joint_on_its_own_panel() -> None:
    traj = cubic(Q0, QF, T)
    fig = plot_joints(traj, 0, limits=LIMITS, rate=200.0)
    panels = [ax for ax in fig.axes if ax.get_visible()]
    assert [ax.get_title() for ax in panels] == [f"J{k}" for k in range(1, 7)]
    for k, ax in enumerate(panels):
        curve = ax.get_lines()[0]
        t = np.asarray(curve.get_xdata(), dtype=float)
        assert t[0] == 0.0 and t[-1] == pytest.approx(T)
        np.testing.assert_allclose(curve.get_ydata(), _textbook_cubic(t)[:, k], atol=1e-9)
        levels = sorted(float(x.get_ydata()[0]) for x in ax.get_lines()[1:])
        assert levels == pytest.approx([-170.0, 170.0])  # the joint range [deg]
        assert ax.get_ylabel() == "position [deg]"
    assert _legend(panels[0]) == ["cubic", "joint range"]
    velocity = plot_joints(traj, 1, limits=LIMITS)
    assert velocity.axes[3].get_ylabel() == "velocity [deg/s]"
    assert sorted(float(x.get_ydata()[0]) for x in velocity.axes[3].get_lines()[1:]) == \
        pytest.approx([-180.0, 180.0])  # fmt: skip
    with pytest.raises(dhkin.InvalidInputError, match=r"order: got 4, expected 0 \(position\)"):
        plot_joints(traj, 4)
    # a bool is not an index: plot_joint(traj, True) drew J2 before the one whole-number check
    with pytest.raises(dhkin.InvalidInputError, match="^joint: got True, .*booleans are not"):
        plot_joint(traj, True)
    assert plot_joint(traj, np.int64(1)).axes[0].get_lines()  # a NumPy integer is an index
    with pytest.raises(dhkin.InvalidInputError, match="limits: got"):
        plot_joints(traj, 0, limits=JointLimits.create(1.0, n_joints=3))


def test_workspace_colour_is_z_in_every_panel_with_one_colourbar() -> None:
    rng = np.random.default_rng(0)
    points = rng.uniform([-2.0, -1.0, -0.5], [2.0, 1.0, 2.5], (3000, 3))  # [m]
    fig = plot_workspace(points, max_points=10_000)
    bars = [ax for ax in fig.axes if ax.get_label() == "<colorbar>"]
    scatters = [c for ax in fig.axes if ax not in bars for c in ax.collections]
    assert len(scatters) == 4
    z_mm = points[:, 2] * 1000.0
    for s in scatters:
        np.testing.assert_allclose(s.get_array(), z_mm)
        assert (s.norm.vmin, s.norm.vmax) == pytest.approx((z_mm.min(), z_mm.max()))
    assert len(bars) == 1 and bars[0].get_ylabel().startswith("z [mm]")


def _text_inside(fig: Figure) -> None:
    """Matplotlib's own bounding box of everything drawn lies inside the figure."""
    renderer = fig.canvas.get_renderer()
    box = fig.get_tightbbox(renderer)  # [inch]
    width, height = fig.get_size_inches()
    assert box.x0 >= 0 and box.y0 >= 0 and box.x1 <= width and box.y1 <= height, box.bounds


@pytest.mark.parametrize("scale", [1e-3, 1.0, 250.0])  # tick labels from 0.001 to 10^5 deg
def test_trajectory_figures_fit_their_text_in_fixed_margins(tmp_path: Path, scale: float) -> None:
    """The figures a plan writes are laid out by fixed margins, drawn once: every text inside
    the figure by matplotlib's own bounding box, at the size and resolution asked for."""
    traj = cubic_through(np.array([Q0, QF * scale, Q0]), [T, T])
    figures = {"joint": plot_joint(traj, 5, limits=LIMITS), "joints": plot_joints(traj, 3),
               "comparison": plot_comparison([traj, cubic(Q0, QF, T)], 1)}  # fmt: skip
    for name, fig in figures.items():
        path = save_png(fig, tmp_path / f"{name}.png", dpi=80)
        assert fig.get_layout_engine() is None, name  # the margins held: no second draw
        _text_inside(fig)
        with Image.open(path) as png:
            assert png.size == tuple(round(80 * x) for x in fig.get_size_inches())


def test_text_beyond_the_margins_is_laid_out_again(tmp_path: Path) -> None:
    """Tick labels wider than the fixed left margin: the figure is drawn again with the tight
    layout, so nothing is cut off."""
    fig = plot_joint(cubic(Q0, QF, T), 1)
    fig.axes[2].yaxis.set_major_formatter(lambda value, _: f"{value:.0f} (a long tick label)")
    save_png(fig, tmp_path / "wide.png")
    assert fig.get_layout_engine() is not None
    _text_inside(fig)


def _overlapping_texts(fig: Figure) -> list[tuple[str, str]]:
    """Pairs of the figure's and the panels' titles and offset texts that overlap, and legends
    that reach into another panel, read off the drawn figure by matplotlib."""
    renderer = fig.canvas.get_renderer()
    items = [t for t in fig.texts if t.get_text()]
    panels = [ax for ax in fig.axes if ax.get_visible()]
    for ax in panels:
        items += [t for t in (ax.title, ax.yaxis.offsetText) if t.get_text() and t.get_visible()]
    boxes = [(t.get_text(), t.get_window_extent(renderer)) for t in items]
    pairs = [(a, b) for i, (a, p) in enumerate(boxes) for b, q in boxes[i + 1 :] if p.overlaps(q)]
    for ax in panels:
        legend = ax.get_legend()
        if legend is not None:
            box = legend.get_window_extent(renderer)
            pairs += [("legend", "another panel") for o in panels if o is not ax
                      and o.bbox.overlaps(box)]  # fmt: skip
    return pairs


def test_texts_that_meet_across_panels_are_laid_out_again(tmp_path: Path) -> None:
    """A panel title pushed up by its axis' offset text ("+1e3") into the figure's title, and a
    legend of ten plans taller than its panel, are seen: both figures are drawn again with the
    tight layout, the very PNG matplotlib's own savefig writes of them laid out so (which spaces
    the legend's panels apart; the titles it cannot)."""
    names = tuple(f"{'n' * 31}_{k}" for k in range(1, 7))
    near = cubic_through(np.radians(1000.0) + np.array([Q0, QF, Q0]) * 1e-4, [1.0, 1.0])
    figures = {
        "crowded": lambda: plot_joints(near.with_joint_names(names)),
        "many": lambda: plot_comparison([cubic(Q0, QF * (1 + k / 10), T) for k in range(10)], 1),
    }
    for name, build in figures.items():
        fig = build()
        assert _overlapping_texts(_drawn(build())), name  # as laid out by the margins
        written = save_png(fig, tmp_path / f"{name}.png").read_bytes()
        assert fig.get_layout_engine() is not None, name
        tight = build()
        tight.set_layout_engine("tight")
        FigureCanvasAgg(tight)
        buffer = io.BytesIO()
        tight.savefig(buffer, format="png", dpi=110)
        assert written == buffer.getvalue(), name
    assert _overlapping_texts(fig) == []  # the legend's panels spaced apart


def _drawn(fig: Figure) -> Figure:
    FigureCanvasAgg(fig).draw()
    return fig


def test_saving_keeps_the_figure_and_the_user_s_savefig_settings(tmp_path: Path) -> None:
    """The figure keeps its own resolution after a save, and matplotlib's ``savefig.*``
    settings still apply (a transparent background stays transparent)."""
    import matplotlib

    fig = plot_joint(cubic(Q0, QF, T), 1)
    dpi = fig.dpi
    with Image.open(save_png(fig, tmp_path / "plain.png", dpi=50)) as png:
        assert png.getpixel((0, 0))[3] == 255  # an opaque white corner
    assert fig.dpi == dpi
    with matplotlib.rc_context({"savefig.transparent": True}):
        path = save_png(plot_joint(cubic(Q0, QF, T), 1), tmp_path / "clear.png", dpi=50)
    with Image.open(path) as png:
        assert png.mode == "RGBA" and png.getpixel((0, 0))[3] == 0
        assert png.size == (350, 400)  # 7 × 8 inches at 50 dpi
