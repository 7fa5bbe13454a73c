"""Turn a program and a binding of its roles into a joint trajectory, or a reason it can't.

Everything is solved before any motion: IK for every keyframe (seeded with the demo's
joints, the previous keyframe's and the scenario's working pose of the arm, if it gives
one; the solution quicker to reach wins), straight
Cartesian lines for the last approach to and the first retreat from each gripper step,
then timing within the limits. While a block is held, the keyframes on its target are
shifted so that it lands on the target's centre (``placing``). The first failure names
the keyframe and the landmark it is relative to.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from iropro_drake.knowledge.grippers import CLAW_FULL_OPENING
from iropro_drake.station.collision import EDGE_STEP_RAD
from iropro_drake.station.kinematics import ArmKinematics, wrist_turned
from iropro_drake.teaching.anchoring import (
    anchor_label,
    held_roles,
    keyframe_target,
    missing_roles,
)
from iropro_drake.teaching.placing import placed_targets
from iropro_drake.teaching.program import GripperStep, KeyframeStep, Program
from iropro_drake.teaching.trajectory import JointPath, Limits, Trajectory, segment_duration
from iropro_drake.teaching.transfer import SAMPLES as TRANSFER_SAMPLES
from iropro_drake.teaching.transfer import Sweep, first_hit, safe_height
from iropro_drake.vocabulary import GRIPPING_VERBS
from iropro_drake.world import Landmark, Pose

CLAW_OPEN_M = CLAW_FULL_OPENING
CLAW_CLOSED_M = 0.0
GRIPPER_COMMANDS = {"open": CLAW_OPEN_M, "close": CLAW_CLOSED_M, "on": 1.0, "off": 0.0}
GRIPPER_DWELL_S = {"claw": 0.5, "suction": 0.25}
SETTLE_BEFORE_GRIPPER_S = 0.25  # the arm trails its path (PD): let it arrive before gripping
PLACE_HOVER_M = 0.01  # a held block is lowered its last cm onto its target ...
SETTLE_OVER_PLACE_S = 0.2  # ... after the arm has settled this long over it
INITIAL_GRIPPER = {"claw": CLAW_OPEN_M, "suction": 0.0}
STRAIGHT_TOLERANCE_M = 0.005  # how far the tool may stray from a straight approach line
# (the grippers have 18 mm to spare each side of a block; the end poses are exact)
STRAIGHT_SAMPLES = 17
STRAIGHT_PIECES = (2, 4, 8)
ARM_MARGIN_M = 0.005  # seen boxes grown by this for Drake's check of the arm (one margin:
# only the boxes that change are re-added; the claw's open fingers have 18 mm to spare
# each side of a block)
TRANSFER_RAISES_M = (0.0, 0.05, 0.10)  # a transfer the arm would still hit goes higher
# Turns about the tool axis that grip the same: both grippers and a box block are
# symmetric under a half turn; the round suction cup under any turn (quarter turns tried).
TOOL_TURNS = {"claw": (0.0, np.pi), "suction": (0.0, np.pi, np.pi / 2, -np.pi / 2)}


def default_limits(kinematics: ArmKinematics, acceleration: float = 5.0) -> Limits:
    return Limits(velocity=kinematics.velocity_limit, acceleration=np.full(7, acceleration))


@dataclass
class ReplayPlan:
    trajectory: Trajectory | None
    reason: str | None = None
    ik_seconds: list[float] = field(default_factory=list)
    keyframe_q: dict[int, np.ndarray] = field(default_factory=dict)
    seconds: float = 0.0  # planning time (all IK, lines and timing)

    @property
    def ok(self) -> bool:
        return self.trajectory is not None


def _straight_into(program: Program, step_index: int, first_keyframe: bool) -> bool:
    """Is the motion into this keyframe a last approach or a first retreat? Not when it is
    both: a keyframe between a grasp and a release (a user who saved only the pick and the
    place) is reached by a transfer, which goes over what stands between, not a straight
    line at table height through it."""
    if first_keyframe:
        return False
    steps = program.steps
    before = steps[step_index - 1] if step_index > 0 else None
    after = steps[step_index + 1] if step_index + 1 < len(steps) else None
    return isinstance(before, GripperStep) != isinstance(after, GripperStep)


def straight_path(kinematics: ArmKinematics, q_start: np.ndarray, q_end: np.ndarray):
    """A joint path whose tool stays within STRAIGHT_TOLERANCE_M of the straight line
    between the two poses: the joint-space line itself when it does (short approach and
    retreat moves), else a spline through IK points on the line, as few as keep it
    within (2, 4 then 8 pieces): fewer points, a smoother spline, a quicker move."""
    X_end = kinematics.fk(q_end)
    p0, p1 = np.asarray(kinematics.fk(q_start).xyz), np.asarray(X_end.xyz)
    path = JointPath(np.vstack([q_start, q_end]))
    length = float(np.linalg.norm(p1 - p0))
    for pieces in STRAIGHT_PIECES:
        if _straying(kinematics, path, p0, p1) <= STRAIGHT_TOLERANCE_M:
            return path
        waypoints = kinematics.cartesian_line(
            q_start, X_end, step_m=max(length, 1e-6) / pieces)
        if waypoints is None:
            return None
        path = JointPath(waypoints)
    return path


def _straying(kinematics: ArmKinematics, path: JointPath, p0, p1) -> float:
    """How far the tool strays from the segment p0-p1 along ``path`` (sampled)."""
    line = p1 - p0
    length_sq = float(line @ line)
    worst = 0.0
    for s in np.linspace(0.0, 1.0, STRAIGHT_SAMPLES)[1:-1]:
        p = np.asarray(kinematics.fk(path.value(s)[0]).xyz)
        along = 0.0 if length_sq < 1e-18 else np.clip((p - p0) @ line / length_sq, 0.0, 1.0)
        worst = max(worst, float(np.linalg.norm(p - (p0 + along * line))))
    return worst


def _solve_keyframe(
    kinematics: ArmKinematics, target: Pose, seeds: list[np.ndarray], turns: list[float],
    travel, collides=lambda q: None,
) -> tuple[np.ndarray | None, float, float | None, str | None]:
    """IK for the first turn of the tool about its axis that works (the caller puts the
    previous keyframe's turn first). Of the solutions from the seeds (the demo's joints
    and the previous keyframe's), the one ``travel`` says is quickest to reach: the arm
    does not swing its wrist over when staying as it is also works. The seeds are tried
    wrist-turned when none works as they are. A solution where the arm would hit
    something (``collides`` says what) is no solution, so another seed or turn gets its
    chance; the last item is what the first such solution hit."""
    seconds, hit = 0.0, None
    for turn in turns:
        X = target @ Pose.from_xyz_rpy((0.0, 0.0, 0.0), (0.0, 0.0, turn))
        turned = [wrist_turned(q, turn, kinematics.wrist_joint) for q in seeds] if turn else []
        for group in (seeds, turned):
            found = []
            for seed in group:
                solution = kinematics.solve(X, seed)
                seconds += solution.seconds
                touched = collides(solution.q) if solution.ok else None
                if solution.ok and touched is None:
                    found.append(solution.q)
                hit = hit or touched
            if found:
                return min(found, key=travel), seconds, turn, None
    return None, seconds, None, hit


def plan_joint_move(q_goal, q_start: np.ndarray, kinematics: ArmKinematics, *,
                    limits: Limits | None = None, start_time: float = 0.0,
                    gripper_start: float = 0.0) -> ReplayPlan:
    """One joint-space motion from ``q_start`` to ``q_goal``, within the limits."""
    started = time.perf_counter()
    q_goal = np.asarray(q_goal, dtype=float)
    if q_goal.shape != (7,) or not kinematics.within_limits(q_goal):
        return ReplayPlan(None, f"joint positions {np.round(q_goal, 3).tolist()} are not 7 "
                          f"values within the {kinematics.arm} arm's limits")
    path = JointPath(np.vstack([np.asarray(q_start, dtype=float), q_goal]))
    trajectory = Trajectory(start_time, path.start, gripper_start)
    trajectory.append_path(path, segment_duration(path, limits or default_limits(kinematics)),
                           0)
    return ReplayPlan(trajectory, seconds=time.perf_counter() - started)


def plan_replay(
    program: Program,
    binding: Mapping[str, Landmark],
    q_start: np.ndarray,
    kinematics: ArmKinematics,
    *,
    limits: Limits | None = None,
    start_time: float = 0.0,
    gripper_start: float | None = None,
    obstacles: Sequence[Landmark] = (),
) -> ReplayPlan:
    """Plan with one turn of the tool for every keyframe (a held block is never spun),
    trying each turn the gripper allows; failing that, the keyframes' turns may differ.
    Transfers between keyframes keep the tool and its load clear of ``obstacles`` (the
    blocks seen now)."""
    started = time.perf_counter()
    all_turns = list(TOOL_TURNS[program.gripper])
    first = None
    for turns in [*([t] for t in all_turns), all_turns]:
        plan = _plan_replay(program, binding, q_start, kinematics, turns, limits=limits,
                            start_time=start_time, gripper_start=gripper_start,
                            obstacles=obstacles)
        first = first or plan
        if plan.ok:
            break
    else:
        plan = first  # the reason with the taught turn says best what is wrong
    plan.seconds = time.perf_counter() - started
    return plan


def _plan_replay(program, binding, q_start, kinematics, turns, *, limits, start_time,
                 gripper_start, obstacles):
    limits = limits or default_limits(kinematics)
    gripper_start = INITIAL_GRIPPER[program.gripper] if gripper_start is None else gripper_start
    if program.arm != kinematics.arm:
        return ReplayPlan(None, f"program is for the {program.arm} arm, not {kinematics.arm}")
    missing = missing_roles(program, binding)
    if missing:
        return ReplayPlan(None, f"no landmark bound to role(s) {', '.join(missing)}")
    q_start = np.asarray(q_start, dtype=float)
    plan = ReplayPlan(Trajectory(start_time, q_start, gripper_start))
    targets = placed_targets(program, binding)  # a held block is set on its target's centre
    q_prev, first = q_start, True
    for index, step in enumerate(program.steps):
        if isinstance(step, GripperStep):
            command = GRIPPER_COMMANDS[step.action]
            if command != plan.trajectory.gripper(plan.trajectory.end_time):
                plan.trajectory.append_pause(SETTLE_BEFORE_GRIPPER_S, index)
                plan.trajectory.append_gripper(command, GRIPPER_DWELL_S[program.gripper], index)
            continue
        label = (
            f"keyframe {program.keyframe_number(index)} relative to "
            f"{anchor_label(program, index, binding)}"
        )
        target = targets[index]
        near = _near_keyframe(program, index, binding, obstacles)
        q_goal, seconds, turn, hit = _solve_keyframe(
            kinematics, target, [np.array(step.seed), q_prev, *kinematics.working_seeds], turns,
            travel=lambda q, q_from=q_prev: segment_duration(
                JointPath(np.vstack([q_from, q])), limits),
            collides=lambda q, near=near: _collides(kinematics, [JointPath(q)], near))
        plan.ik_seconds.append(seconds)
        if turn is not None:
            turns = [turn, *(t for t in turns if t != turn)]
        if q_goal is None:
            why = f"there {hit}" if hit else "no IK solution within joint limits"
            return ReplayPlan(None, f"{label}: {why}", plan.ik_seconds)
        if _straight_into(program, index, first):
            legs = _straight_legs(kinematics, q_prev, q_goal, _placing(program, index))
            if legs is None:
                return ReplayPlan(None, f"{label}: no straight-line path within joint limits",
                                  plan.ik_seconds)
            hit = _collides(kinematics, legs, near)
            if hit is not None:
                return ReplayPlan(None, f"{label}: on the straight way into it {hit}",
                                  plan.ik_seconds)
            for path in legs[:-1]:  # over the place: the arm settles before setting it down
                plan.trajectory.append_path(path, _straight_duration(kinematics, path, limits),
                                            index)
                plan.trajectory.append_pause(SETTLE_OVER_PLACE_S, index)
            path = legs[-1]
            duration = _straight_duration(kinematics, path, limits)
        else:
            legs = _transfer(kinematics, q_prev, q_goal,
                             _clear_of(program, index, binding, obstacles), near)
            if isinstance(legs, str):
                return ReplayPlan(None, f"{label}: {legs}", plan.ik_seconds)
            for path in legs[:-1]:
                plan.trajectory.append_path(path, segment_duration(path, limits), index)
            path = legs[-1]
            duration = segment_duration(path, limits)
        plan.trajectory.append_path(path, duration, index)
        plan.keyframe_q[index] = path.end
        q_prev, first = path.end, False
    return plan


def _placing(program: Program, index: int) -> bool:
    """Is keyframe ``index`` where a held block is let go (a release follows it)?"""
    after = program.steps[index + 1] if index + 1 < len(program.steps) else None
    return (held_roles(program).get(index) is not None and isinstance(after, GripperStep)
            and after.action not in GRIPPING_VERBS)


def _straight_legs(kinematics: ArmKinematics, q_start: np.ndarray, q_end: np.ndarray,
                   placing: bool) -> list[JointPath] | None:
    """The straight line into a keyframe; into a place, in two: to PLACE_HOVER_M over it,
    then down (the caller lets the arm settle between, so that the block touches down
    where it is meant to: it trails its path after a quick descent, and a block dragged
    on its support stays where it touched). None if a line leaves the joint limits."""
    ends = [q_start, q_end]
    if placing:
        X_end = kinematics.fk(q_end)
        over = Pose(xyz=tuple(np.add(X_end.xyz, (0.0, 0.0, PLACE_HOVER_M))),
                    quat_wxyz=X_end.quat_wxyz)
        hover = kinematics.solve(over, q_end)
        if hover.ok:
            ends = [q_start, hover.q, q_end]
    legs = [straight_path(kinematics, a, b) for a, b in zip(ends, ends[1:], strict=False)]
    return None if any(leg is None for leg in legs) else legs


def _straight_duration(kinematics: ArmKinematics, path: JointPath, limits: Limits) -> float:
    length = float(np.linalg.norm(np.subtract(kinematics.fk(path.start).xyz,
                                              kinematics.fk(path.end).xyz)))
    return segment_duration(path, limits, cartesian_length=length)


def _held(program: Program, index: int, binding: Mapping[str, Landmark]) -> Landmark | None:
    """The block in the gripper while moving into step ``index``, or None."""
    held_role = held_roles(program).get(index)
    return binding.get(held_role) if held_role else None


def _clear_of(program: Program, index: int, binding: Mapping[str, Landmark],
              obstacles: Sequence[Landmark]) -> Avoid:
    """What a transfer into keyframe ``index`` keeps clear of (every box seen but the
    block in the gripper) and what sweeps with the tool."""
    held = _held(program, index, binding)
    others = [lm for lm in obstacles if held is None or lm.name != held.name]
    return Avoid(others, held, _grip(program, index, binding))


def _near_keyframe(program: Program, index: int, binding: Mapping[str, Landmark],
                   obstacles: Sequence[Landmark]) -> Avoid:
    """What a keyframe and the straight line into it keep clear of: the boxes seen
    beside the stacks the user works on there (the keyframe's landmark and the one
    before: the gripper goes around them as taught, the held block onto them)."""
    held = _held(program, index, binding)
    worked = [binding[a] for a in _anchors_into(program, index) if a in binding]
    others = [lm for lm in obstacles
              if (held is None or lm.name != held.name)
              and not any(_same_stack(lm, w) for w in worked)]
    return Avoid(others, held, _grip(program, index, binding))


def _grip(program: Program, index: int, binding: Mapping[str, Landmark]) -> Pose | None:
    """X_GO of the block held while moving into step ``index``: where it was gripped (the
    keyframe before the grasp, re-anchored now), or None when nothing is held."""
    held = held_roles(program)
    role = held.get(index)
    if role is None or role not in binding:
        return None
    started = index  # the step from which the block has been held
    while started > 0 and held.get(started - 1) == role:
        started -= 1
    grasp = max((i for i in program.keyframe_indices() if i < started), default=None)
    if grasp is None:
        return None
    return keyframe_target(program, grasp, binding).inverse() @ binding[role].pose


def _anchors_into(program: Program, index: int) -> list[str]:
    """The anchors of keyframe ``index`` and of the keyframe before it."""
    keyframes = [s.anchor for s in program.steps[:index + 1] if isinstance(s, KeyframeStep)]
    return keyframes[-2:]


def _same_stack(a: Landmark, b: Landmark) -> bool:
    """Do the two boxes' footprints (xy, axis-aligned bounds) overlap?"""
    half_a = np.hypot(a.dims[0], a.dims[1]) / 2.0
    half_b = np.hypot(b.dims[0], b.dims[1]) / 2.0
    reach = min(half_a, half_b)  # the smaller one's centre within the other's footprint
    return bool(np.linalg.norm(np.subtract(a.pose.xyz[:2], b.pose.xyz[:2])) < reach)


@dataclass(frozen=True)
class Avoid:
    """Boxes a motion keeps clear of and the block it carries. The tool's column keeps
    OBSTACLE_MARGIN_M from them (``transfer``); the arm, by Drake's check, ARM_MARGIN_M."""

    boxes: Sequence[Landmark]
    held: Landmark | None
    X_GO: Pose | None = None  # the held block in the tool's frame, as gripped

    @property
    def sweep(self) -> Sweep:
        return Sweep.holding(self.held)


def _collides(kinematics: ArmKinematics, paths: Sequence[JointPath], avoid: Avoid) -> str | None:
    """What the arm, its tool or its load would hit along ``paths`` (Drake's collision
    checker: the robot itself, the table, ``avoid``'s boxes), in words; None if nothing
    or when the kinematics has no checker."""
    collisions = kinematics.collisions
    if collisions is None:
        return None
    collisions.see(avoid.boxes, ARM_MARGIN_M)
    collisions.hold(kinematics.frame_G.name(), avoid.held, avoid.X_GO)
    return collisions.first_collision(kinematics.full(q) for q in _configurations(paths))


def _configurations(paths: Sequence[JointPath]):
    """Configurations along each path no more than EDGE_STEP_RAD apart per joint (about;
    a spline is measured through its waypoints)."""
    for path in paths:
        span = float(np.sum(np.max(np.abs(np.diff(path.waypoints, axis=0)), axis=1)))
        for s in np.linspace(0.0, 1.0, max(2, int(np.ceil(span / EDGE_STEP_RAD)) + 1)):
            yield path.value(s)[0]


def _transfer(kinematics: ArmKinematics, q_start: np.ndarray, q_end: np.ndarray,
              avoid: Avoid, arm: Avoid) -> list[JointPath] | str:
    """The joint-space move between two keyframes when the tool and its load keep clear
    of ``avoid``'s boxes on the way (and the arm of ``arm``'s: Drake's check, which leaves
    out the stacks the keyframes touch as taught, since the move ends on them); else up,
    over at a safe height and down (straight lines), raised further while the arm would
    still hit something, or why not."""
    direct = JointPath(np.vstack([q_start, q_end]))
    hit = first_hit(_tool_points(kinematics, direct), avoid.boxes, avoid.sweep)
    if hit is None:
        touched = _collides(kinematics, [direct], arm)
        if touched is None:
            return [direct]
        why = f"on the way there {touched}"
    else:
        why = f"the way there passes through {hit.name.upper()}"
    X0, X1 = kinematics.fk(q_start), kinematics.fk(q_end)
    z = safe_height(X0.xyz, X1.xyz, avoid.boxes, avoid.sweep)
    for extra in TRANSFER_RAISES_M:
        legs = _over(kinematics, q_start, q_end, (X0, X1, z + extra), avoid)
        if isinstance(legs, str):
            return f"{why} and {legs}"
        touched = _collides(kinematics, legs, arm)
        if touched is None:
            return legs
    return f"{why}, and going over it {touched}"


def _over(kinematics, q_start, q_end, over, avoid: Avoid) -> list[JointPath] | str:
    """Straight up to height z, over and straight down; or why the arm cannot."""
    X0, X1, z = over
    q_up = kinematics.solve(_at_height(X0, z), q_start)
    q_over = kinematics.solve(_at_height(X1, z), q_end)
    if not (q_up.ok and q_over.ok):
        return "the arm cannot go over it"
    legs = [straight_path(kinematics, q_start, q_up.q)]
    over_path = JointPath(np.vstack([q_up.q, q_over.q]))
    if first_hit(_tool_points(kinematics, over_path), avoid.boxes, avoid.sweep) is not None:
        over_path = straight_path(kinematics, q_up.q, q_over.q)
    legs += [over_path, straight_path(kinematics, q_over.q, q_end)]
    if any(leg is None for leg in legs):
        return "the way over it has no straight-line path within joint limits"
    return legs


def _tool_points(kinematics: ArmKinematics, path: JointPath) -> list:
    """The tool tip along ``path``, its ends left out (they are the keyframes as taught)."""
    return [kinematics.fk(path.value(s)[0]).xyz
            for s in np.linspace(0.0, 1.0, TRANSFER_SAMPLES)[1:-1]]


def _at_height(X: Pose, z: float) -> Pose:
    x, y, _ = X.xyz
    return Pose(xyz=(x, y, z), quat_wxyz=X.quat_wxyz)
