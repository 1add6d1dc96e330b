"""A TP program checked before it runs (:meth:`~dhkin.fanuc.TPProgram.check`, ``dhkin check-ls``).

What is checked, in the program's order:

* **Positions.** Every ``P[]`` solved in its own terms: a joint position is converted from the
  controller's angles and checked against the joint limits; a Cartesian one is solved for its
  ``CONFIG`` (:func:`~dhkin.fanuc.solve_config`). An unreachable position, one whose
  configuration no in-limit solution has (the configurations that do reach it are named), and a
  joint position outside the limits are reported with their line.
* **Motions.** Each motion line, from the position before it. The first motion of the program
  moves from wherever the robot is: its target is the start. A ``J`` move is modelled as a
  quintic rest-to-rest motion of the time the line asks for (``sec``, ``msec``), or, for ``%``,
  of the time in which the limiting joint's peak speed is that share of its limit (a quintic's
  peak is 15/8 of its mean); if the joint limits need longer (speed, acceleration, jerk), the
  line is reported with the time they need: the controller will take longer than the program
  says. Consecutive ``L`` moves at one speed form one Cartesian move at that TCP speed
  (:func:`~dhkin.traj.cartesian_move`), corners blended by the radius their ``CNT`` stands for
  (the inverse of :func:`~dhkin.fanuc.write_ls`'s mapping: ``CNT`` 100 is half the shorter
  adjacent segment; the smallest over the run's corners); where the joint limits hold the TCP
  below the speed asked for (velocity, acceleration or jerk of a joint, named, with where along
  the line) the line is reported: that is where the controller will have to slow down. A line
  that cannot be followed (through a singularity, out of the limits or of reach) is reported
  with why, and so is a line that arrives in another configuration than its position's.
* **The whole program**, as one joint trajectory (the motions one after the other, at rest
  between them): its exact joint peaks against the limits (:func:`~dhkin.traj.check`) and,
  with a scene, its first contact along the whole path (:meth:`~dhkin.collision.Scene.
  check_path`). The same trajectory plays in the browser (``--html``).

The controller's own planner shapes its motions (it blends ``CNT`` vias of ``J`` moves, which
the model here stops at), so the peaks are the model's, not the controller's; what is reported
as too fast is too fast for any profile within the limits at the time asked for.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from dhkin._validate import FloatArray
from dhkin.errors import DhkinError, InvalidInputError
from dhkin.tolerances import DUPLICATE_TOL

if TYPE_CHECKING:
    from dhkin.collision import PathCollisionReport, Scene
    from dhkin.fanuc._ls_model import TPMotion, TPProgram
    from dhkin.limits import JointLimits
    from dhkin.robot import Robot
    from dhkin.traj import LimitCheck, SlowDown, Trajectory


QUINTIC_PEAK = 15.0 / 8.0
"""A quintic rest-to-rest motion's peak speed over its mean speed."""
LIMITING_CAUSES = ("velocity", "acceleration", "jerk", "uniform")
"""The causes of a slow-down (:class:`~dhkin.traj.SlowDown`) that are the joint limits: the
others (starting, stopping at a corner, the TCP's own acceleration) are the motion itself."""
FAILING_CAUSES = ("velocity",)
"""The slow-downs that make a line fail: a joint's speed limit holds the TCP below the speed the
line asks for, there or (``"uniform"`` with its ``limit`` ``"velocity"``) over the whole move. A
joint's acceleration or jerk limit slowing the TCP through a blended corner is what any
controller does there: reported, not a failure."""
_LINEAR_UNITS = {"mm/sec": 1e-3, "cm/min": 1e-2 / 60.0, "inch/min": 0.0254 / 60.0}  # → m/s


def fails(slowdown: SlowDown) -> bool:
    """Whether a slow-down fails its line: one of :data:`FAILING_CAUSES`, or a uniform one that
    such a limit set (or whose limit is unknown)."""
    if slowdown.cause == "uniform":
        return slowdown.limit in (*FAILING_CAUSES, "")
    return slowdown.cause in FAILING_CAUSES


@dataclass(frozen=True)
class PositionCheck:
    """One ``P[]`` of the program, solved.

    Attributes:
        number: the position's number.
        line: its line in the file.
        q: the D-H joint vector [rad] it stands for, or None when it has none.
        problem: what does not hold (``""`` when it holds).
    """

    number: int
    line: int
    q: FloatArray | None
    problem: str = ""

    @property
    def ok(self) -> bool:
        """Whether the position holds."""
        return not self.problem

    def __str__(self) -> str:
        return f"P[{self.number}] (line {self.line}): {self.problem or 'ok'}"


@dataclass(frozen=True)
class MotionCheck:
    """One motion line of the program, modelled and checked.

    Attributes:
        line: its line in the file.
        text: the line as the program numbers it (``"5: L P[3] 800mm/sec CNT50"``).
        duration: [s] how long the model of the line takes (0 for the first motion).
        problem: what does not hold (``""`` when it holds).
        slowdowns: where the joint limits hold the TCP below the speed asked for (``L``): a
            joint's speed limit makes the line fail (:data:`FAILING_CAUSES`), its acceleration
            or jerk limit through a blend is reported only.
    """

    line: int
    text: str
    duration: float
    problem: str = ""
    slowdowns: tuple[SlowDown, ...] = ()

    @property
    def ok(self) -> bool:
        """Whether the line holds."""
        return not self.problem

    def __str__(self) -> str:
        return f"line {self.line} ({self.text}): {self.problem or 'ok'}"


@dataclass(frozen=True)
class ProgramCheck:
    """What :meth:`~dhkin.fanuc.TPProgram.check` found.

    Attributes:
        program: the program checked.
        positions: one check per ``P[]``, by number.
        motions: one check per motion line, in order.
        trajectory: the program's motion as one joint trajectory [rad] (None when no motion
            could be modelled).
        limits: its exact peaks against the joint limits, or None without a trajectory.
        collision: its first contact along the path with ``scene`` (None without a scene).
    """

    program: TPProgram
    positions: tuple[PositionCheck, ...]
    motions: tuple[MotionCheck, ...]
    trajectory: Trajectory | None
    limits: LimitCheck | None
    collision: PathCollisionReport | None

    @property
    def problems(self) -> list[str]:
        """Every problem, one line each, in the program's order."""
        out = [str(p) for p in self.positions if not p.ok]
        out += [str(m) for m in self.motions if not m.ok]
        if self.limits is not None and not self.limits.ok:
            out.append(f"the program's motion exceeds the joint limits: {self.limits}")
        if self.collision is not None and self.collision.collides:
            out.append(f"collision: {self.collision}")
        return out

    @property
    def ok(self) -> bool:
        """Whether everything holds: every position, every motion, the limits, no contact."""
        return not self.problems


def _motion_text(m: TPMotion) -> str:
    target = f"PR[{m.position}]" if m.register else f"P[{m.position}]"
    end = "FINE" if m.termination == "FINE" else f"{m.termination}{m.cnt}"
    return f"{m.number}: {m.kind} {target} {m.speed_text} {end}".rstrip()


def _solve_positions(program: TPProgram, robot: Robot,
                     T_world_uframe: Any) -> dict[int, PositionCheck]:  # fmt: skip
    """Each position's joint vector, or why it has none (a Cartesian one is solved for its own
    ``CONFIG``, within the limits; a joint one is checked against them)."""
    out: dict[int, PositionCheck] = {}
    for n, p in sorted(program.positions.items()):
        try:
            q = program.q(robot, n, T_world_uframe=T_world_uframe)
        except DhkinError as exc:
            out[n] = PositionCheck(n, p.line, None, str(exc))
            continue
        report = robot.check_limits(q)
        problem = "" if report.ok else f"outside the joint limits: {report}"
        out[n] = PositionCheck(n, p.line, q, problem)
    return out


def _joint_move(robot: Robot, m: TPMotion, qa: FloatArray, qb: FloatArray,
                limits: JointLimits) -> tuple[Trajectory | None, MotionCheck]:  # fmt: skip
    from dhkin.traj import check, quintic_through, scale_to_limits
    from dhkin.traj.trajectory import ORDER_NAMES

    text = _motion_text(m)
    if m.speed is None:
        return None, MotionCheck(m.line, text, 0.0, f"speed {m.speed_text!r} from a register "
                                 "or a name: not modelled")  # fmt: skip
    if m.unit in ("sec", "msec"):
        asked = m.speed * (1e-3 if m.unit == "msec" else 1.0)
        what = f"asks {asked:.3f} s"
    elif m.unit == "%":
        speed = np.asarray(np.nan if limits.velocity is None else limits.velocity, dtype=float)
        if speed.shape != qa.shape or not np.isfinite(speed).all():
            return None, MotionCheck(m.line, text, 0.0, "a % speed needs every joint's "
                                     "velocity limit")  # fmt: skip
        share = m.speed / 100.0
        asked = QUINTIC_PEAK * float(np.max(np.abs(qb - qa) / (share * speed)))
        what = f"{m.speed:g} % of the joint speed takes {asked:.3f} s"
    else:
        return None, MotionCheck(m.line, text, 0.0, f"a joint move at {m.speed_text}: "
                                 "expected %, sec or msec")  # fmt: skip
    if np.array_equal(qa, qb):  # no motion: nothing to time
        return None, MotionCheck(m.line, text, 0.0)
    if not asked > 0:
        return None, MotionCheck(m.line, text, 0.0, f"{what}: a motion needs a time > 0")
    traj = quintic_through(np.stack([qa, qb]), asked)
    result = check(traj, limits)
    if result.ok:
        return traj, MotionCheck(m.line, text, asked)
    scaled = scale_to_limits(traj, limits)
    need = scaled.trajectory.duration
    worst = result.worst
    kind = ORDER_NAMES[worst.order]
    return scaled.trajectory, MotionCheck(
        m.line,
        text,
        need,
        f"{what}; the joint limits need {need:.3f} s ({worst.label} {kind} "
        f"at {100 * worst.ratio:.0f} % of its limit in the time asked): the controller will "
        "take longer",
    )


def _blend_of(points: FloatArray, cnts: list[int]) -> float:
    """[m] The blend radius the corners' ``CNT`` values stand for: the smallest over the
    corners of ``CNT/100`` of half the shorter adjacent segment (0 if any corner is ``FINE``)."""
    if not cnts:
        return 0.0
    lengths = np.linalg.norm(np.diff(points, axis=0), axis=1)
    radii = [c / 100.0 * 0.5 * min(lengths[i], lengths[i + 1]) for i, c in enumerate(cnts)]
    return float(min(radii))


def _linear_run(robot: Robot, run: list[TPMotion], q0: FloatArray, targets: list[FloatArray],
                configs: list[str | None],
                limits: JointLimits) -> tuple[Trajectory | None, list[MotionCheck]]:  # fmt: skip
    """The run's lines checked as one move, each line to where the arm already is (its joint
    target within :data:`~dhkin.tolerances.DUPLICATE_TOL` of the one before: the same pose in
    the same configuration, no motion, which a controller passes at once) left out of the move
    and reported ok. A line to the same pose in another configuration stays in the move, whose
    checks refuse it."""
    here = q0
    moving = []
    for k, q in enumerate(targets):
        if np.abs(q - here).max() > DUPLICATE_TOL:
            moving.append(k)
            here = q
    if len(moving) == len(run):
        return _linear_moves(robot, run, q0, targets, configs, limits)
    checks = {k: MotionCheck(m.line, _motion_text(m), 0.0) for k, m in enumerate(run)}
    traj = None
    if moving:
        traj, moved = _linear_moves(robot, [run[k] for k in moving], q0,
                                    [targets[k] for k in moving], [configs[k] for k in moving],
                                    limits)  # fmt: skip
        checks.update(zip(moving, moved))
    return traj, [checks[k] for k in range(len(run))]


def _linear_moves(robot: Robot, run: list[TPMotion], q0: FloatArray, targets: list[FloatArray],
                  configs: list[str | None],
                  limits: JointLimits) -> tuple[Trajectory | None, list[MotionCheck]]:  # fmt: skip
    from dhkin.fanuc._convention import configuration, parse_config
    from dhkin.traj import cartesian_move

    texts = [_motion_text(m) for m in run]
    first = run[0]
    if first.speed is None:
        return None, [MotionCheck(first.line, texts[0], 0.0, f"speed {first.speed_text!r} from "
                                  "a register or a name: not modelled")]  # fmt: skip
    T = [robot.fk(q) for q in targets]
    if first.unit in _LINEAR_UNITS:
        speed = first.speed * _LINEAR_UNITS[first.unit]
    elif first.unit in ("sec", "msec") and len(run) == 1:
        length = float(np.linalg.norm(T[0][:3, 3] - robot.fk(q0)[:3, 3]))
        seconds = first.speed * (1e-3 if first.unit == "msec" else 1.0)
        speed = length / seconds if seconds > 0 else math.inf
    else:
        return None, [MotionCheck(first.line, texts[0], 0.0, f"a linear move at "
                                  f"{first.speed_text}: expected mm/sec, cm/min, inch/min, or "
                                  "sec")]  # fmt: skip
    points = np.array([robot.fk(q0)[:3, 3], *(t[:3, 3] for t in T)])
    cnts = [m.cnt or 0 for m in run[:-1]]
    blend = 0.0 if any(c == 0 for c in cnts) else _blend_of(points, cnts)
    try:
        move = cartesian_move(robot, q0, np.stack(T), speed, blend=blend, limits=limits)
    except (DhkinError, ValueError) as exc:
        return None, [MotionCheck(first.line, texts[0], 0.0, f"cannot be followed: {exc}")] + [
            MotionCheck(m.line, t, 0.0) for m, t in zip(run[1:], texts[1:])
        ]
    slow = tuple(sd for sd in move.slowdowns if sd.cause in LIMITING_CAUSES)
    duration = move.trajectory.duration
    checks = []
    q_end = move.trajectory.evaluate(duration)
    arrived = configuration(robot, q_end)
    failing = [sd for sd in slow if fails(sd)]
    for i, (m, t) in enumerate(zip(run, texts)):
        problem = ""
        if i == 0 and failing:
            problem = (f"{speed * 1000:g} mm/s cannot be held: the joints' speed limits slow the "
                       "TCP down " + "; ".join(str(sd) for sd in failing))  # fmt: skip
        said = configs[i]
        if i == len(run) - 1 and said is not None and arrived != parse_config(said, robot):
            problem = (problem + "; " if problem else "") + (
                f"the line arrives in configuration '{arrived}', its position says {said!r}"
            )
        checks.append(MotionCheck(m.line, t, duration if i == 0 else 0.0, problem,
                                  slow if i == 0 else ()))  # fmt: skip
    return move.trajectory, checks


def _concatenate(parts: list[Trajectory], names: tuple[str, ...]) -> Trajectory | None:
    """The trajectories one after the other (each starts where the one before ends, at rest)."""
    from dhkin.traj import Trajectory

    if not parts:
        return None
    breakpoints, coefficients, t0 = [np.zeros(1)], [], 0.0
    for p in parts:
        breakpoints.append(t0 + p.breakpoints[1:])
        coefficients.append(p.coefficients)
        t0 += p.duration
    return Trajectory.trusted(np.concatenate(breakpoints), np.concatenate(coefficients),
                              "tp program", names)  # fmt: skip


def check_program(
    program: TPProgram,
    robot: Robot,
    *,
    limits: JointLimits | None = None,
    scene: Scene | None = None,
    T_world_uframe: Any = None,
    resolution: float | None = None,
) -> ProgramCheck:
    """:meth:`~dhkin.fanuc.TPProgram.check` (the module docstring says what is checked)."""
    from dhkin.traj import check

    _refuse_bad_arguments(robot, limits, scene, resolution)
    limits = robot.limits() if limits is None else limits
    positions = _solve_positions(program, robot, T_world_uframe)
    motions: list[MotionCheck] = []
    parts: list[Trajectory] = []
    body = list(program.motions)
    q_now: FloatArray | None = None
    i = 0
    while i < len(body):
        m = body[i]
        text = _motion_text(m)
        target = None if m.register else positions.get(m.position)
        if target is None or target.q is None:
            why = ("a position register: not modelled" if m.register else
                   f"P[{m.position}] " + ("is not in /POS" if target is None else
                                          "has no solution (see above)"))  # fmt: skip
            motions.append(MotionCheck(m.line, text, 0.0, why))
            q_now = None
            i += 1
            continue
        if q_now is None:  # the program's first motion (or the first after one not modelled)
            motions.append(MotionCheck(m.line, text, 0.0))
            q_now = target.q
            i += 1
            continue
        if m.kind == "J":
            traj, mc = _joint_move(robot, m, q_now, target.q, limits)
            motions.append(mc)
            if traj is not None:
                parts.append(traj)
            q_now = target.q
            i += 1
            continue
        # a run of linear moves at one speed, blended through CNT corners
        run = [m]
        while (i + len(run) < len(body) and run[-1].termination != "FINE"
               and body[i + len(run)].kind == "L"
               and body[i + len(run)].speed_text == m.speed_text
               and not body[i + len(run)].register
               and (p := positions.get(body[i + len(run)].position)) is not None
               and p.q is not None):  # fmt: skip
            run.append(body[i + len(run)])
        qs = [positions[r.position].q for r in run]
        configs = [program.positions[r.position].config for r in run]
        traj, checks = _linear_run(robot, run, q_now, qs, configs, limits)  # type: ignore[arg-type]
        motions.extend(checks)
        if traj is not None:
            parts.append(traj)
            q_now = traj.evaluate(traj.duration)
        else:
            q_now = qs[-1]
        i += len(run)
    whole = _concatenate(parts, robot.joint_names)
    limit_check = check(whole, limits) if whole is not None else None
    collision = None
    if scene is not None and whole is not None:
        collision = (scene.check_path(robot, whole) if resolution is None
                     else scene.check_path(robot, whole, resolution))  # fmt: skip
    return ProgramCheck(program, tuple(positions.values()), tuple(motions), whole, limit_check,
                        collision)  # fmt: skip


def _refuse_bad_arguments(robot: Any, limits: Any, scene: Any, resolution: Any) -> None:
    """Refuse, before anything is solved, a robot that is not a FANUC robot (what its robot file
    needs is named), limits that are not a :class:`~dhkin.limits.JointLimits`, a scene that is
    not a :class:`~dhkin.collision.Scene`, and a resolution that is not a distance > 0 [m]."""
    from dhkin._validate import positive_scalar
    from dhkin.collision import Scene
    from dhkin.fanuc._convention import world_frame
    from dhkin.limits import JointLimits
    from dhkin.robot import Robot

    if not isinstance(robot, Robot):
        raise InvalidInputError("robot", robot, "a Robot with FANUC controller conventions")
    world_frame(robot)  # UnsupportedRobotError: no [controller] table with convention "fanuc"
    if limits is not None and not isinstance(limits, JointLimits):
        raise InvalidInputError("limits", limits, "a JointLimits, or None (the robot's)")
    if scene is not None and not isinstance(scene, Scene):
        raise InvalidInputError("scene", scene, "a dhkin.collision.Scene, or None")
    if resolution is not None:
        positive_scalar(resolution, "resolution", "m")
