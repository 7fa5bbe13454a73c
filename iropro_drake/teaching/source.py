"""The keyframe trajectory source: a LeafSystem that replays a program on one arm."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from enum import StrEnum

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem

from iropro_drake.knowledge.rules import load_types
from iropro_drake.station.drivers import arm_is_relaxed
from iropro_drake.station.kinematics import ArmKinematics
from iropro_drake.teaching.anchoring import held_roles
from iropro_drake.teaching.grasp import (
    GRASP_ACTIONS,
    LIFT_MIN_M,
    LIFTED_MIN_KG,
    lifted_nothing_text,
    missed_text,
)
from iropro_drake.teaching.program import GripperStep, Program
from iropro_drake.teaching.replay import (
    GRIPPER_DWELL_S,
    INITIAL_GRIPPER,
    plan_joint_move,
    plan_replay,
)
from iropro_drake.teaching.trajectory import JointPath, Limits, Segment, Trajectory
from iropro_drake.world import Landmark


@dataclass(frozen=True)
class KeyframeCommand:
    """Run ``program`` on ``arm`` with each role bound to a current landmark (pose, dims).

    Send a new command (or the same one with another ``sequence``) to run again.
    """

    program: Program
    binding: Mapping[str, Landmark] = field(default_factory=dict)
    arm: str = ""
    sequence: int = 0
    obstacles: tuple[Landmark, ...] = ()  # blocks seen now: transfers keep clear of them

    def __post_init__(self):
        if not self.arm:
            object.__setattr__(self, "arm", self.program.arm)

    def __deepcopy__(self, memo):  # immutable: Drake copies values often
        return self


@dataclass(frozen=True)
class JointMoveCommand:
    """Move ``arm`` to the joint positions ``q`` (s0 s1 e0 e1 w0 w1 w2) in one joint-space
    motion, the gripper as it is: a configuration, not a tool pose, is the goal."""

    q: tuple[float, ...]
    arm: str
    sequence: int = 0

    def __deepcopy__(self, memo):
        return self


@dataclass(frozen=True)
class HaltCommand:
    """Stop where the arm is now (the desired state stops moving) and hold there."""

    sequence: int = 0

    def __deepcopy__(self, memo):
        return self


Command = KeyframeCommand | JointMoveCommand | HaltCommand


class ArmState(StrEnum):
    """What a trajectory source is doing with its arm."""

    IDLE = "idle"
    RUNNING = "running"
    DONE = "done"
    HALTED = "halted"
    FAILED = "failed"


class ArmFailure(StrEnum):
    """Why a command failed: it could not be planned, so the arm moved nothing; or a grasp
    held nothing (the block was not where it was seen), so the arm let go and backed out."""

    NO_MOTION = "no_motion"
    GRASP_MISSED = "grasp_missed"


@dataclass(frozen=True)
class ArmStatus:
    """The ``status`` output: the state, the step running (from 1) of ``count``, and why
    the last command failed (``failure`` in words and ``failure_kind``, only when FAILED)."""

    state: ArmState = ArmState.IDLE
    step: int = 0
    count: int = 0
    failure: str | None = None
    failure_kind: ArmFailure | None = None

    def __str__(self) -> str:
        if self.state is ArmState.RUNNING:
            return f"running {self.step}/{self.count}"
        if self.state is ArmState.FAILED:
            return f"failed: {self.failure}"
        return str(self.state)


class Check(StrEnum):
    """What is checked of a grasp: the gripper got hold (gap / seal), then it lifted."""

    HOLDING = "holding"
    LIFTED = "lifted"


@dataclass(frozen=True)
class GraspCheck:
    time: float
    check: Check
    step_index: int


@dataclass(frozen=True)
class _Run:
    """What the source is doing; immutable, so cloning the abstract state is free."""

    q_hold: np.ndarray | None = None
    gripper_hold: float = 0.0
    command: Command | None = None
    trajectory: Trajectory | None = None
    failure: str | None = None
    failure_kind: ArmFailure = ArmFailure.NO_MOTION
    step_count: int = 0
    grasp_checks: tuple[GraspCheck, ...] = ()  # the program's grasp checks, in time order

    def __deepcopy__(self, memo):
        return self


class KeyframeTrajectorySource(LeafSystem):
    """Plans a ``KeyframeCommand`` when it arrives and plays the trajectory.

    Input ports:
      - ``command``: abstract ``KeyframeCommand``, ``JointMoveCommand`` or ``HaltCommand``
        (unconnected or unset = hold still).
      - ``arm.state_measured``: 14 (the arm's joint positions then velocities).
      - ``arm.mode``: 1, the station's arm mode (``ArmMode``); unconnected = HOLD. While
        RELAXED the arm is dragged by hand: the source follows the measured joints, so
        going back to HOLD holds the arm where it was left (no jump).
      - ``gripper.holding``: 1, the station's ``claw.holding`` / ``suction.holding``;
        unconnected = not checked. At the end of each grasp (claw close, cup on) it must
        read 1: otherwise the program stops there, ``failed: the claw closed on nothing:
        ...`` (which block was where, from the binding's landmarks); the gripper lets go
        and the arm backs out the way it came in before the status says so.
      - ``gripper.lifted_mass``: 1, kg hanging from the gripper (the station's
        ``<gripper>.lifted_mass``); unconnected = not checked. At the end of the keyframe
        after each grasp (the lift) it must be at least LIFTED_MIN_KG: otherwise the
        program stops there, the gripper lets go, ``failed: the claw lifted nothing: ...``.
    Output ports:
      - ``arm.desired_state``: 14. Before the first update, the measured state with zero
        velocity; when idle, done or failed, the configuration latched (held still).
      - ``gripper.command``: 1 (claw opening in m, or suction > 0.5 on).
      - ``status``: abstract ``ArmStatus``: idle, running (step k of n), done, halted,
        or failed with the reason and its ``ArmFailure`` kind (once the arm is still).

    A new command is noticed at the next periodic update (every ``period`` s) and at
    initialization; everything is solved before motion starts at that instant, from the
    configuration held so far (the measured one at the first update), so the desired
    state does not jump. A failed command moves nothing. ``gripper`` ("claw" or
    "suction") sets the gripper command held before the first program (open / off).
    """

    def __init__(
        self,
        kinematics: ArmKinematics,
        *,
        gripper: str,
        limits: Limits | None = None,
        period: float = 0.01,
    ):
        super().__init__()
        self._kinematics = kinematics
        self._limits = limits
        self.last_plan = None  # the latest ReplayPlan (for figures and tests)
        self._run_index = self.DeclareAbstractState(
            AbstractValue.Make(_Run(gripper_hold=INITIAL_GRIPPER[gripper]))
        )
        self._command = self.DeclareAbstractInputPort("command", AbstractValue.Make(object()))
        self._measured = self.DeclareVectorInputPort("arm.state_measured", 14)
        self._mode = self.DeclareVectorInputPort("arm.mode", 1)
        self._holding = self.DeclareVectorInputPort("gripper.holding", 1)
        self._lifted = self.DeclareVectorInputPort("gripper.lifted_mass", 1)
        self._gripper = gripper
        self.DeclareVectorOutputPort("arm.desired_state", 14, self._calc_desired)
        # From the state and time alone: the station's holding flag depends on it.
        self.DeclareVectorOutputPort(
            "gripper.command", 1, self._calc_gripper,
            prerequisites_of_calc={self.time_ticket(),
                                   self.abstract_state_ticket(self._run_index)})
        self.DeclareAbstractOutputPort("status", lambda: AbstractValue.Make(ArmStatus()),
                                       self._calc_status)
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0, self._update)
        self.DeclareInitializationUnrestrictedUpdateEvent(self._update)

    # ---- events ------------------------------------------------------------------------
    def _current_command(self, context) -> KeyframeCommand | None:
        if not self._command.HasValue(context):
            return None
        value = self._command.Eval(context)
        return value if isinstance(value, Command) else None

    def _relaxed(self, context) -> bool:
        return self._mode.HasValue(context) and arm_is_relaxed(self._mode.Eval(context)[0])

    def _update(self, context, state):
        run: _Run = context.get_abstract_state(self._run_index).get_value()
        command = self._current_command(context)
        changed = command is not None and command is not run.command and command != run.command
        now = context.get_time()
        if self._relaxed(context):  # dragged by hand: hold wherever it is let go
            q = self._measured.Eval(context)[:7].copy()
            gripper = run.trajectory.gripper(now) if run.trajectory else run.gripper_hold
            new_run = replace(run, q_hold=q, gripper_hold=gripper, trajectory=None,
                              command=command if changed else run.command)
            state.get_mutable_abstract_state(self._run_index).set_value(new_run)
            return
        if run.q_hold is not None and not changed:
            if run.grasp_checks and now >= run.grasp_checks[0].time - 1e-9:
                state.get_mutable_abstract_state(self._run_index).set_value(
                    self._check_grasp(context, run, now))
            return
        if run.trajectory is not None:  # start where the last run leaves the arm, no jump
            q_start, gripper_start = run.trajectory.state(now)[0], run.trajectory.gripper(now)
        elif run.q_hold is not None:
            q_start, gripper_start = run.q_hold, run.gripper_hold
        else:
            q_start, gripper_start = self._measured.Eval(context)[:7].copy(), run.gripper_hold
        if isinstance(command, HaltCommand) and changed:
            new_run = _Run(q_hold=q_start, gripper_hold=gripper_start, command=command)
        elif changed:
            new_run = self._plan(command, q_start, gripper_start, now)
        else:
            new_run = replace(run, q_hold=q_start)
        state.get_mutable_abstract_state(self._run_index).set_value(new_run)

    def _plan(self, command: KeyframeCommand | JointMoveCommand, q_start, gripper_start,
              now) -> _Run:
        joints = isinstance(command, JointMoveCommand)
        base = _Run(q_hold=q_start, gripper_hold=gripper_start, command=command,
                    step_count=1 if joints else len(command.program.steps))
        if command.arm != self._kinematics.arm:
            return replace(base, failure=f"command for the {command.arm} arm; this source "
                            f"drives the {self._kinematics.arm} arm")
        if joints:
            plan = plan_joint_move(command.q, q_start, self._kinematics, limits=self._limits,
                                   start_time=now, gripper_start=gripper_start)
        else:
            plan = plan_replay(
                command.program, command.binding, q_start, self._kinematics,
                limits=self._limits, start_time=now, gripper_start=gripper_start,
                obstacles=command.obstacles,
            )
        self.last_plan = plan
        if not plan.ok:
            return replace(base, failure=plan.reason)
        return replace(base, trajectory=plan.trajectory,
                       grasp_checks=() if joints else _grasp_times(command.program, plan,
                                                                   self._kinematics))

    def _check_grasp(self, context, run: _Run, now: float) -> _Run:
        """At the end of a grasp: go on if something is held, else stop there, saying why;
        at the end of the lift after it: go on if something hangs from the gripper."""
        check, run = run.grasp_checks[0], replace(run, grasp_checks=run.grasp_checks[1:])
        if check.check is Check.LIFTED:
            if not self._lifted.HasValue(context) or \
                    self._lifted.Eval(context)[0] >= LIFTED_MIN_KG:
                return run
            held = held_roles(run.command.program).get(check.step_index)
            block = run.command.binding.get(held) if held else None
            return self._let_go(run, now, lifted_nothing_text(
                self._gripper, block.name if block else None), back_out=False)
        if not self._holding.HasValue(context) or self._holding.Eval(context)[0] > 0.5:
            return run
        q_now, _ = run.trajectory.state(now)
        tool = self._kinematics.fk(q_now).xyz  # where the grasp was meant (the arm is there)
        landmarks = list(run.command.binding.values())
        knowledge = load_types()
        flat = frozenset(lm.type for lm in landmarks if knowledge.is_flat(lm.type))
        return self._let_go(run, now, missed_text(self._gripper, tool, landmarks, flat),
                            back_out=True)

    def _let_go(self, run: _Run, now: float, failure: str, *, back_out: bool) -> _Run:
        """The program failed for ``failure`` at a grasp that holds nothing: open the
        gripper (it holds nothing to drop) and, with ``back_out``, go back along the path
        that brought the tool down to the grasp, so the arm leaves the blocks around it as
        it came; then hold there."""
        q_now, _ = run.trajectory.state(now)
        step = run.trajectory.active_step(now) or 0
        released = Trajectory(now, q_now, run.trajectory.gripper(now))
        released.append_gripper(INITIAL_GRIPPER[self._gripper], GRIPPER_DWELL_S[self._gripper],
                                step)
        way_in = _last_path_before(run.trajectory, now) if back_out else None
        if way_in is not None:
            released.append_path(JointPath(way_in.path.waypoints[::-1]), way_in.duration, step)
        return replace(run, q_hold=released.state(released.end_time)[0],
                       gripper_hold=INITIAL_GRIPPER[self._gripper], trajectory=released,
                       grasp_checks=(), failure=failure,
                       failure_kind=ArmFailure.GRASP_MISSED)

    # ---- outputs -----------------------------------------------------------------------
    def _run(self, context) -> _Run:
        return context.get_abstract_state(self._run_index).get_value()

    def _calc_desired(self, context, output: BasicVector):
        run = self._run(context)
        if self._relaxed(context):
            q, v = self._measured.Eval(context)[:7], np.zeros(7)
        elif run.trajectory is not None:
            q, v = run.trajectory.state(context.get_time())
        elif run.q_hold is not None:
            q, v = run.q_hold, np.zeros(7)
        else:
            q, v = self._measured.Eval(context)[:7], np.zeros(7)
        output.SetFromVector(np.concatenate([q, v]))

    def _calc_gripper(self, context, output: BasicVector):
        run = self._run(context)
        if run.trajectory is not None:
            output.SetAtIndex(0, run.trajectory.gripper(context.get_time()))
        else:
            output.SetAtIndex(0, run.gripper_hold)

    def _calc_status(self, context, output: AbstractValue):
        run = self._run(context)
        output.set_value(arm_status(run, context.get_time()))


def _grasp_times(program: Program, plan, kinematics) -> tuple[GraspCheck, ...]:
    """The end of each grasping gripper segment (claw close, cup on) and of the keyframe
    after it when that lifts the tool (LIFT_MIN_M or more), in time order."""
    checks = []
    segments = plan.trajectory.segments
    for segment in segments:
        step = program.steps[segment.step_index]
        if segment.gripper is None or not isinstance(step, GripperStep) \
                or step.action not in GRASP_ACTIONS:
            continue
        checks.append(GraspCheck(segment.end_time, Check.HOLDING, segment.step_index))
        keyframes = program.keyframe_indices()
        grasp = next((i for i in reversed(keyframes) if i < segment.step_index), None)
        lift = next((i for i in keyframes if i > segment.step_index), None)
        ends = [s.end_time for s in segments if s.step_index == lift and s.path is not None]
        if ends and grasp is not None and _rise(kinematics, plan, grasp, lift) >= LIFT_MIN_M:
            checks.append(GraspCheck(max(ends), Check.LIFTED, lift))
    return tuple(sorted(checks, key=lambda c: c.time))


def _rise(kinematics, plan, low: int, high: int) -> float:
    """How much higher the tool is at keyframe ``high`` than at ``low`` (m)."""
    return kinematics.fk(plan.keyframe_q[high]).xyz[2] - kinematics.fk(plan.keyframe_q[low]).xyz[2]


def _last_path_before(trajectory: Trajectory, t: float) -> Segment | None:
    """The last motion ``trajectory`` finished by time ``t`` (None: it has not moved)."""
    done = [s for s in trajectory.segments if s.path is not None and s.end_time <= t + 1e-9]
    return done[-1] if done else None


def arm_status(run: _Run, now: float) -> ArmStatus:
    moving = run.trajectory.active_step(now) if run.trajectory is not None else None
    if run.failure is not None and moving is not None:  # letting go, backing out
        return ArmStatus(ArmState.RUNNING, moving + 1, run.step_count)
    if run.failure is not None:
        return ArmStatus(ArmState.FAILED, failure=run.failure, failure_kind=run.failure_kind)
    if isinstance(run.command, HaltCommand):
        return ArmStatus(ArmState.HALTED)
    if run.trajectory is None:
        return ArmStatus(ArmState.IDLE)
    step = run.trajectory.active_step(now)
    if step is None:
        return ArmStatus(ArmState.DONE)
    return ArmStatus(ArmState.RUNNING, step + 1, run.step_count)
