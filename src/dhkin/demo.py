"""``dhkin demo``: the whole job on the embedded FANUC M-710iC/50.

1. FK at the paper's check configuration against its Table 2;
2. the complete IK solution set of that pose, and the verdict on the paper's Table 4;
3. the Table 5 motion with the paper's three methods (2 s per segment, our choice), each
   time-scaled onto the limits, the time-optimal 3-5-3 and the fastest jerk-limited motion through
   the vias (:func:`~dhkin.traj.fastest.fastest_through`);
4. plots (PNG), samples (CSV, units in the header), exact trajectories (JSON) and an offline HTML
   playback written to the output folder; with ``live``, the plan streamed to a browser viewer.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, TextIO

import numpy as np
import pinocchio as pin

from dhkin._validate import file_path, positive_scalar, real_scalar
from dhkin.errors import InvalidInputError
from dhkin.paper import TABLE2, TABLE4, TABLE5_DEG, TABLE5_DURATIONS
from dhkin.registry import load
from dhkin.tolerances import TABLE4_POSITION_TOL, TABLE4_ROTATION_TOL


class _Progress:
    """Numbered steps with their wall time, on stderr (stdout keeps the summary)."""

    def __init__(self, total: int, stream: TextIO) -> None:
        self.total, self.step, self.stream = total, 0, stream
        self.start = time.perf_counter()

    def __call__(self, label: str, fn: Callable[[], Any]) -> Any:
        self.step += 1
        self.stream.write(f"[{self.step}/{self.total}] {label} ...")
        self.stream.flush()
        t = time.perf_counter()
        out = fn()
        self.stream.write(f" {time.perf_counter() - t:.2f} s\n")
        self.stream.flush()
        return out


def _source(limits: Any, name: str) -> str:
    """``"not given"``, ``"assumed"`` (the robot's source text says so) or ``"given"``."""
    values = getattr(limits, name)
    if values is None or not np.isfinite(values).any():
        return "not given"
    return "assumed" if limits.sources.get(name, "").startswith("assumed") else "given"


def _pose_error(robot: Any, q: np.ndarray, T: np.ndarray) -> tuple[float, float]:
    Tq = robot.fk(q)
    return (float(np.linalg.norm(Tq[:3, 3] - T[:3, 3])),
            float(np.linalg.norm(pin.log3(Tq[:3, :3].T @ T[:3, :3]))))  # fmt: skip


def run_demo(out: str | Path = "dhkin-demo", live: bool = False, hold: float = 0.0,
             stream: TextIO | None = None,
             playback_speed: float = 1.0) -> dict[str, Any]:  # fmt: skip
    """Run the demo, write its files to ``out`` and print a summary; returns the key figures.

    Args:
        out: the output folder (made if missing).
        live: also stream the time-optimal plan to a browser viewer (its URL is printed first).
        hold: with ``live``, how long the viewer stays open after the stream [s]; ``math.inf``
            keeps it open until the process is interrupted (Ctrl-C), as ``dhkin demo --live``
            does. While it is open the page also holds the plan as an animation (play, pause,
            scrub).
        stream: where the numbered progress lines go (default stderr).
        playback_speed: [unitless] with ``live``, the plan is streamed at this multiple of real
            time (2: twice as fast), finite and > 0.
    """
    from dhkin.traj.compare import compare_methods
    from dhkin.traj.metrics import comparison_table

    if not isinstance(live, bool):
        raise InvalidInputError("live", live, "True or False")
    expected = "a finite time >= 0 [s], or math.inf (until interrupted)"
    hold = real_scalar(hold, "hold", expected)
    if not (hold >= 0):  # NaN fails too
        raise InvalidInputError("hold", hold, expected)
    playback_speed = positive_scalar(playback_speed, "playback_speed", "unitless")
    log = stream or sys.stderr
    out = file_path(out, "out")
    if out.exists() and not out.is_dir():
        raise InvalidInputError("out", str(out), "a folder (or a name for a new one)", "a file")
    out.mkdir(parents=True, exist_ok=True)
    progress = _Progress(5 if live else 4, log)
    robot = progress("loading the M-710iC/50 (D-H table -> URDF -> Pinocchio)",
                     lambda: load("m710ic50_paper"))  # fmt: skip
    figures: dict[str, Any] = {}

    # 1. forward kinematics against Table 2
    q_check = robot.configuration("check")
    T = robot.fk(q_check)
    figures["table2_max_deviation"] = float(np.abs(T - TABLE2).max())
    figures["table2_fk_vs_dh_product"] = float(np.abs(T - robot.dh.fk(q_check)).max())

    # 2. every IK solution, and Table 4 row by row
    def ik() -> Any:
        sol = robot.ik_solutions(T)
        verdict = [_pose_error(robot, q, T) for q in TABLE4]
        return sol, verdict

    sol, verdict = progress("inverse kinematics of the Table 2 pose", ik)
    worst = max(max(_pose_error(robot, q, T)) for q in sol.q)
    true_rows = [
        i + 1
        for i, (p, r) in enumerate(verdict)
        if p < TABLE4_POSITION_TOL and r < TABLE4_ROTATION_TOL
    ]
    figures.update(ik_solutions=len(sol), ik_branches=sol.n_branches, ik_worst_error=worst,
                   table4_true_rows=true_rows)  # fmt: skip

    # 3. the Table 5 motion
    w = np.radians(TABLE5_DEG)
    limits = robot.limits()
    result = progress("planning Table 5: cubic, quintic, 3-5-3, time scaling, time optimum, "
                      "fastest",
                      lambda: compare_methods(w, TABLE5_DURATIONS, limits,
                                              joint_names=robot.joint_names))  # fmt: skip
    figures["durations_at_limits"] = {k: v.duration for k, v in result.scaled.items()}
    if result.fastest is not None:  # its certificate: how far from the optimum it can be
        figures["fastest_certificate"] = {"stop_duration": result.fastest.stop_duration,
                                          "lower_bound": result.fastest.lower_bound,
                                          "gap": result.fastest.gap}  # fmt: skip
    figures["within_limits"] = {k: c.ok for k, c in result.planned_checks.items()}
    figures["range_violations"] = {
        k: [(p.index, p.value, p.overshoot) for p in c.range_violations]
        for k, c in result.planned_checks.items()
    }

    # 3b. collisions along each time-scaled plan, in the example cell (self-collision included)
    from dhkin.collision import Scene
    from dhkin.registry import embedded_file

    scene = Scene.from_toml(embedded_file("m710ic50_paper", "cell.toml"))
    paths = {k: scene.check_path(robot, v) for k, v in result.scaled.items()}
    figures["collisions"] = {
        k: {
            "collides": p.collides,
            "time": p.time,
            "pairs": [(c.first, c.second) for c in p.contacts],
            "clearance": p.min_distance,
        }
        for k, p in paths.items()
    }

    # 4. files (matplotlib and meshcat imported here, 0.9 s: the first lines come without them)
    def write() -> list[Path]:
        from dhkin.plots import write_comparison
        from dhkin.viewer import export_html

        files = write_comparison(result, out, joint=1)
        files.append(export_html(robot, result.scaled["time_optimal_353"], out / "playback.html",
                                 scene=scene))  # fmt: skip
        return files

    files = progress("writing plots, CSV, JSON and the offline HTML playback", write)
    figures["files"] = [str(f) for f in files]

    # the summary
    print("dhkin demo: FANUC M-710iC/50 (the paper's standard D-H table)")
    print(f"  FK at q = (30, 120, 30, 30, 30, 30) deg reproduces Table 2 within "
          f"{figures['table2_max_deviation']:.1e} (the table's own error); Pinocchio vs the raw "
          f"D-H product: {figures['table2_fk_vs_dh_product']:.1e}")  # fmt: skip
    print(f"  IK of that pose: {len(sol)} solutions within the joint limits on {sol.n_branches} "
          f"branches, worst error {worst:.1e} (m / rad)")  # fmt: skip
    print(f"  Table 4: rows {', '.join(map(str, true_rows))} reach the pose; the other "
          f"{len(TABLE4) - len(true_rows)} do not")  # fmt: skip
    print("  Table 5, J2, 2 s per segment (peaks in deg):")
    print("    " + comparison_table([result.metrics[(m, "planned")] for m in result.planned], 1)
          .replace("\n", "\n    "))  # fmt: skip
    for name, chk in result.planned_checks.items():
        verdict = "within limits" if chk.ok else f"EXCEEDS: {chk.violations[0]}"
        print(f"    {name}: {verdict}")
    print(f"  time-scaled onto the limits (acceleration limits {_source(limits, 'acceleration')}, "
          f"jerk limits {_source(limits, 'jerk')}):")  # fmt: skip
    print("    " + "  ".join(f"{k} {v:.3f} s" for k, v in figures["durations_at_limits"].items()))
    if result.fastest is not None:
        print(f"    fastest: {result.fastest.certificate()}")
    for name, exc in result.unscalable.items():
        print(f"    {name}: not time-scaled: {exc}")
    print(f"  collisions in the example cell ({', '.join(o.name for o in scene.obstacles)}; "
          "self-collision included):")  # fmt: skip
    for name, report in paths.items():
        print(f"    {name}: {report}")
    print(f"  wrote {len(files)} files to {out}/ (open {out / 'playback.html'} in a browser)")

    if live:
        from dhkin.viewer import Viewer

        best = result.scaled["time_optimal_353"]
        viewer = Viewer(robot)
        try:
            figures["live_url"] = viewer.url
            print(f"  live viewer: {viewer.url}", flush=True)
            viewer.draw_scene(scene)
            if paths["time_optimal_353"].collides:
                viewer.mark_contact(paths["time_optimal_353"])
            viewer.flange_trace(best)
            viewer.frame(best)

            def stream_live() -> int:
                return viewer.stream(best, rate=60.0, speed=playback_speed)

            figures["live_frames"] = progress("streaming the time-optimal plan to the browser",
                                              stream_live)  # fmt: skip
            if hold > 0:
                viewer.animate(best)  # a page opened from now on can play it again
                if math.isinf(hold):
                    print(f"  the viewer stays open at {viewer.url} (the plan is under "
                          "'Animations' there) until Ctrl-C; --hold SECONDS closes it sooner",
                          flush=True)  # fmt: skip
                    while True:
                        time.sleep(3600.0)
                print(f"  the viewer stays open at {viewer.url} for {hold:g} s", flush=True)
                time.sleep(hold)
        finally:
            viewer.close()
    log.write(f"done in {time.perf_counter() - progress.start:.2f} s\n")
    return figures
