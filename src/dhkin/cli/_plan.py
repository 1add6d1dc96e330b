"""``dhkin plan``: joint trajectories through waypoints, compared, checked against the limits
(and a scene), written as plots and CSV."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from dhkin.cli._files import _output_folder, _read_scene, _read_waypoints, _write_ros
from dhkin.cli._limits import _joint_limits, _limit_words, _missing_limits
from dhkin.cli._ls import _check_ls, _write_ls
from dhkin.cli._plan_budget import PLAN_METHODS, waypoint_cap, waypoint_cost
from dhkin.cli._progress import _Bar
from dhkin.errors import DhkinError, InvalidInputError

if TYPE_CHECKING:
    import argparse

    import numpy as np


def _check_sampling(longest: float, rate: float, n_joints: int) -> None:
    """Refuse ``--rate`` (finite and > 0, argparse's check) before sampling if the CSV of a
    trajectory of ``longest`` [s] does not fit in memory."""
    from dhkin import _memory

    samples = longest * rate + 2
    # per sample: 1 + 4n columns as floats, their repr strings and the CSV text
    what = f"{samples:.3g} CSV rows of the longest trajectory ({longest:.3g} s)"
    _memory.require(samples * (1 + 4 * n_joints) * 160, "--rate", rate, what)


def _durations_text(d: np.ndarray) -> str:
    """``2, 2, 2 s``; for many segments ``2 s each (999 segments)`` or the range."""
    if len(d) <= 8:
        return ", ".join(f"{x:g}" for x in d) + " s"
    if d.min() == d.max():
        return f"{d[0]:g} s each ({len(d)} segments)"
    return f"{d.min():g} to {d.max():g} s ({len(d)} segments, {d.sum():g} s in all)"


def _plan_refusal(name: str, robot: Any, limits: Any, w: np.ndarray, spec: str, named: bool,
                  durations: Any, rate: float,
                  restarts: int | None = None) -> tuple[str, DhkinError] | None:  # fmt: skip
    """Why ``name`` cannot be planned through ``w`` (a sentence for the report and the error
    to raise when it was asked for by name), or ``None``; ``restarts``: the fastest plan's
    (None: its default for ``len(w)`` waypoints)."""
    import numpy as np

    from dhkin.limits import joint_label
    from dhkin.traj.fastest import auto_restarts

    k = len(w)
    if name in ("hybrid_353", "time_optimal_353") and k != 4:
        return (f"the 3-5-3 needs exactly 4 waypoints (start, two vias, goal), got {k}",
                InvalidInputError("--waypoints", spec, f"exactly 4 waypoints for --method "
                                  f"{name} (start, two vias, goal)", f"{k} rows"))  # fmt: skip
    if name != "fastest":
        restarts = 0
    elif restarts is None:
        restarts = auto_restarts(k)
    cap = waypoint_cap(name, durations, rate, robot.n, restarts)
    if cap is not None and k > cap:
        files = name in ("cubic", "quintic")
        extra = f" and CSV rows at {rate:g} Hz" if files else ""
        extra += f", with {restarts} restart{'s' * (restarts != 1)}" if restarts else ""
        each = waypoint_cost(name, durations, rate, robot.n, restarts)
        assert each is not None
        cost = (
            f"about {each:.0f}" if each >= 100 else f"about {each:.2g}"
        ) + f" s per waypoint (measured: planning, exact checks, time scaling{extra})"
        why = f"{k} waypoints would take about {k * each / 60:.0f} min at {cost}"
        fewer = "plan the path in parts of at most that many" + (
            ", or with a lower --rate" if files else "")  # fmt: skip
        fit = _restarts_that_fit(name, durations, rate, robot.n, restarts, k)
        if fit is not None:  # the restarts are what does not fit
            fewer = (f"plan with at most {fit} --restarts for {k} waypoints, or the path in parts "
                     "of at most that many")  # fmt: skip
        elif restarts:
            fewer += ", or with fewer --restarts"
        return (f"{why}, more than the {cap} it plans in about a minute",
                InvalidInputError("--waypoints", spec, f"at most {cap} waypoints for --method "
                                  f"{name}", f"{why}; {fewer}"))  # fmt: skip
    if name == "fastest":
        what = "--method fastest (the fastest jerk-limited plan)" if named else "it"
        error = _missing_limits(robot, limits, ("velocity", "acceleration", "jerk"), what)
        if error is not None:
            return str(error), error
        if limits.lower is not None and limits.upper is not None:
            bad = np.argwhere((w < limits.lower) | (w > limits.upper))
            if len(bad):
                row, j = (int(i) for i in bad[0])
                label = joint_label(j, robot.joint_names[j])
                where = (f"waypoint {row + 1}: {label} at {np.degrees(w[row, j]):.4f} deg, "
                         f"outside its range [{np.degrees(limits.lower[j]):.4f}, "
                         f"{np.degrees(limits.upper[j]):.4f}] deg")  # fmt: skip
                return (
                    where,
                    InvalidInputError(
                        "--waypoints",
                        spec,
                        "waypoints within the joint range for --method fastest",
                        where,
                    ),
                )
    if name == "time_optimal_353" and (limits is None or not limits.by_order()):
        return ("no velocity, acceleration or jerk limit to be optimal against",
                InvalidInputError("--velocity", None, "a velocity, acceleration or jerk limit "
                                  f"for --method time_optimal_353 ({robot.name} gives none): "
                                  "--velocity V, --acceleration A or --jerk J"))  # fmt: skip
    return None


def _restarts_that_fit(name: str, durations: Any, rate: float, n_joints: int, restarts: int,
                       k: int) -> int | None:  # fmt: skip
    """The most restarts below ``restarts`` with which ``k`` waypoints fit the cap of ``name``
    (:func:`~dhkin.cli._plan_budget.waypoint_cap`), or ``None`` if none do (not even 0)."""

    def fits(r: int) -> bool:
        cap = waypoint_cap(name, durations, rate, n_joints, r)
        return cap is None or k <= cap

    if restarts == 0 or not fits(0):
        return None
    low, high = 0, restarts  # fits(low), not fits(high): the cap falls as the restarts rise
    while high - low > 1:
        mid = (low + high) // 2
        low, high = (mid, high) if fits(mid) else (low, mid)
    return low


def _cmd_plan(args: argparse.Namespace) -> int:
    import numpy as np

    from dhkin.paper import TABLE5_DURATIONS
    from dhkin.plots import comparison_writers
    from dhkin.registry import load
    from dhkin.traj.compare import compare_methods
    from dhkin.traj.metrics import comparison_table
    from dhkin.traj.polynomial import durations_array

    scene = _read_scene(args.scene)
    robot = load(args.robot)
    limits, words = _joint_limits(args, robot)
    w = np.radians(_read_waypoints(args.waypoints))
    if w.shape[1] != robot.n:
        raise InvalidInputError("--waypoints", args.waypoints, f"{robot.n} angles per row")
    if len(w) < 2:
        raise InvalidInputError("--waypoints", args.waypoints, "at least 2 rows of joint angles "
                                "[deg] (a start and a goal)", f"{len(w)} row")  # fmt: skip
    joint = args.joint - 1
    if not 0 <= joint < robot.n:
        raise InvalidInputError("--joint", args.joint, f"a joint number 1…{robot.n}")
    if args.durations is None:
        durations: Any = TABLE5_DURATIONS[0]
    elif len(args.durations) == 1:
        durations = args.durations[0]  # one duration for every segment
    else:
        durations = args.durations
    d = durations_array(durations, len(w) - 1)
    _check_ls(args.ls, robot)
    named = [m for m in PLAN_METHODS if m in args.method]
    wanted = PLAN_METHODS if "all" in args.method else tuple(named)
    if args.restarts and "fastest" not in wanted:
        raise InvalidInputError("--restarts", args.restarts, "--restarts with --method fastest "
                                "(or all): the restarts are the fastest plan's search",
                                f"--method {' '.join(named)}")  # fmt: skip
    skipped, chosen = [], []
    for name in wanted:  # what cannot be planned: refused if asked by name, else said
        refusal = _plan_refusal(name, robot, limits, w, args.waypoints, name in named, d,
                                args.rate, args.restarts)  # fmt: skip
        if refusal is None:
            chosen.append(name)
        elif name in named:
            raise refusal[1]
        else:
            skipped.append(f"  {name}: not planned: {refusal[0]}")
    if args.ros is not None and len(chosen) != 1:
        asked = f"{len(chosen)} to plan ({', '.join(chosen) or 'none'})"
        raise InvalidInputError("--ros", args.ros, "one plan to write: --ros with one --method",
                                asked)  # fmt: skip
    methods = tuple(m for m in chosen if m in ("cubic", "quintic", "hybrid_353"))
    if methods:  # the CSV of the plans at the given durations, sized before planning
        _check_sampling(float(d.sum()), args.rate, robot.n)
    if limits is None:  # not even a joint range: nothing to check a plan against
        error = _missing_limits(robot, limits, ("velocity",), "dhkin plan (to check its plans)")
        assert error is not None
        raise error
    out = _output_folder(args.out)
    result = compare_methods(w, d, limits, methods, robot.joint_names,
                             fastest="fastest" in chosen,
                             time_optimal="time_optimal_353" in chosen,
                             fastest_restarts=args.restarts,
                             progress=_Bar("planning"))  # fmt: skip
    _check_sampling(max((t.duration for t in result.scaled.values()), default=0.0), args.rate,
                    robot.n)  # fmt: skip
    writers = comparison_writers(result, out, joint, args.rate, args.all_joints, robot,
                                 plots=not args.no_plots)  # fmt: skip
    bar, written = _Bar("writing "), []
    for write in writers:
        written.append(write())
        bar(len(written), len(writers))
    timing = f", durations {_durations_text(result.durations)}" if methods else ""
    print(f"{len(w)} waypoints{timing}; joint {joint + 1} (peaks in deg, continuity at each via: "
          "C1 = acceleration jumps, C2 = acceleration continuous)")  # fmt: skip
    planned = [result.metrics[(m, "planned")] for m in result.planned]
    if planned:
        print(comparison_table(planned, joint))
    for name, chk in result.planned_checks.items():
        if chk.ok:
            print(f"  {name}: within limits")
        else:
            print(f"  {name}: EXCEEDS:")
            for p in chk.violations:
                print(f"    {_peak_in_degrees(p)}")
    for line in skipped:
        print(line)
    print(f"\ntime-scaled onto the limits (shortest plan of each method; {_limit_words(words)}):")
    scaled = [result.metrics[(m, "scaled")] for m in result.scaled]
    if not limits.by_order():
        print("  none: the robot gives no velocity, acceleration or jerk limit (give them with "
              "--velocity, --acceleration, --jerk)")  # fmt: skip
    if scaled:
        print(comparison_table(scaled, joint))
        print("(|j| is the peak within segments; where the continuity is C1 the acceleration "
              "jumps at the via, an unbounded jerk)")  # fmt: skip
    if result.fastest is not None:
        print(_certificate(result.fastest))
    for name, exc in result.unscalable.items():
        print(f"  {name}: not time-scaled: {exc}")
    if scene is not None:
        _report_collisions(robot, scene, args.resolution, result)
    if args.ls is not None:  # the time-optimal 3-5-3 alone: its times at the waypoints
        ls_durations, source = d, "the given durations (--durations)"
        if chosen == ["time_optimal_353"] and "time_optimal_353" in result.scaled:
            # one piece per segment (a time-scaled 3-5-3): its breakpoints are the waypoints'
            ls_durations = np.diff(result.scaled["time_optimal_353"].breakpoints)
            source = "the time_optimal_353 plan's times at the waypoints"
        elif chosen == ["fastest"]:  # its vias are passed moving: no J line says that
            source += ("; a J line's time cannot carry the fastest plan, which passes its vias "
                       "moving")  # fmt: skip
        print(f"TP program: the waypoints at {source}: {_durations_text(ls_durations)}")
        _write_ls(args.ls, robot, w, durations=ls_durations)
    print(f"\nwrote {len(written)} files to {out}/")
    if args.ros is not None:  # the plan at the given durations, else the one at the limits
        name = chosen[0]
        traj = result.planned.get(name, result.scaled.get(name))
        if traj is not None:
            print(_write_ros(traj, args.ros, args.rate, robot.joint_names)
                  + ("" if name not in result.planned else
                     " (at the given durations)" if result.planned_checks[name].ok else
                     " (at the given durations: it EXCEEDS the limits, see above)"))  # fmt: skip
    return 0


def _certificate(plan: Any) -> str:
    """The fastest plan's certificate, as the report prints it
    (:meth:`~dhkin.traj.fastest.FastestPlan.certificate`), and what its search cost (in segment
    plans: the report is the same at every run; the command's own time is the clock's) with how
    many restarts (``--restarts``, or the default's for the waypoints)."""
    restarts = plan.restarts
    return (f"  fastest: {plan.certificate()}; searched with {plan.evaluations} segment plans "
            f"and {plan.joint_evaluations} joint plans, {restarts} "
            f"restart{'s' * (restarts != 1)}")  # fmt: skip


def _report_collisions(robot: Any, scene: Any, resolution_mm: float, result: Any) -> None:
    """Print each plan's first contact (or clearance) along its whole motion."""
    names = ", ".join(o.name for o in scene.obstacles) or "no obstacles"
    print(f"\ncollisions (self and {names}; at most {resolution_mm:g} mm of motion between "
          "checks):")  # fmt: skip
    plans = [*((f"{m}", t) for m, t in result.planned.items()),
             *((f"{m} (time-scaled)", t) for m, t in result.scaled.items())]  # fmt: skip
    for name, traj in plans:
        print(f"  {name}: {scene.check_path(robot, traj, resolution_mm * 1e-3)}")


def _peak_in_degrees(peak: Any) -> str:
    """A limit violation as the tables around it show it: degrees, ``J<k>``."""
    import numpy as np

    from dhkin.traj.trajectory import ORDER_NAMES

    if peak.order == 0:
        return str(peak)  # position: radians and degrees, both labelled
    unit = ("deg", "deg/s", "deg/s^2", "deg/s^3")[peak.order]
    return (f"{peak.label} {ORDER_NAMES[peak.order]} peak {np.degrees(peak.value):.2f} {unit} "
            f"at t = {peak.time:.4f} s ({100 * peak.ratio:.1f} % of the limit "
            f"{np.degrees(peak.limit):.2f} {unit})")  # fmt: skip
