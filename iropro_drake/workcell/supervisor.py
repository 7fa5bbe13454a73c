"""The task-planning supervisor: a discrete state machine in the workcell's diagram.

idle -> (request) -> moving -> settling -> verify -> next step | look again -> replan
-> done | failed | stopped (``states.Mode``). Its mode, plan, current step and mental
model live in one abstract state (an immutable ``SupervisorState``), updated every
``PERIOD`` s. The planner (which explains a failure) and the reach check are plain
functions injected at construction; everything it decides is in ``execution`` (no Drake
there).
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem

from iropro_drake.errors import UserInputError
from iropro_drake.knowledge.grippers import CLAW, ClawGeometry
from iropro_drake.planning.model import Domain, Literal, Problem
from iropro_drake.planning.plans import PlanStep
from iropro_drake.planning.words import counted
from iropro_drake.station.drivers import ArmMode
from iropro_drake.teaching.library import ActionLibrary
from iropro_drake.teaching.program import Program
from iropro_drake.teaching.source import (
    ArmFailure,
    ArmState,
    ArmStatus,
    HaltCommand,
    JointMoveCommand,
    KeyframeCommand,
)
from iropro_drake.workcell import collateral, execution
from iropro_drake.workcell.execution import BoundStep, Event, StepError
from iropro_drake.workcell.plan_once import replan_failed
from iropro_drake.workcell.results import PlanResult
from iropro_drake.workcell.states import EventKind, FailureKind, Mode
from iropro_drake.world import Landmark, WorldState

log = logging.getLogger(__name__)

PERIOD = 0.05
SETTLE_S = 0.15  # after an arm's program ends, before the camera looks
MAX_EVENTS = 256  # kept in the state; the workcell drains them as they come
MAX_ARMS = 2  # the state keeps a command and a mode per arm


# ---- requests (what the workcell asks for; each with a fresh sequence number) ----------
@dataclass(frozen=True)
class PerceiveRequest:
    sequence: int


@dataclass(frozen=True)
class ModeRequest:
    sequence: int
    arm: str
    relaxed: bool


@dataclass(frozen=True)
class MotionRequest:
    """Run a program on its arm without checking the world after (demo moves)."""

    sequence: int
    program: Program
    binding: Mapping[str, Landmark] = field(default_factory=dict)


@dataclass(frozen=True)
class ExecuteRequest:
    """Carry out ``steps`` (plan first when empty), verifying each; replan at most
    ``max_replans`` times; success needs ``goals`` perceived true (when given)."""

    sequence: int
    library: ActionLibrary
    steps: tuple[PlanStep, ...]
    goals: tuple[Literal, ...] = ()
    max_replans: int = 3


@dataclass(frozen=True)
class ParkRequest:
    """Move ``arm`` to where it waits, out of the camera's view."""

    sequence: int
    arm: str


@dataclass(frozen=True)
class StopRequest:
    sequence: int


Request = (PerceiveRequest | ModeRequest | MotionRequest | ParkRequest | ExecuteRequest
           | StopRequest)
RELOOK_S = 0.3  # a surprise is checked with a second look this much later
NO_COMMAND = "no command"  # what a command port carries before the first command


@dataclass(frozen=True)
class SupervisorState:
    mode: Mode = Mode.IDLE
    handled: int = -1
    job: MotionRequest | ParkRequest | ExecuteRequest | None = None
    steps: tuple[PlanStep, ...] = ()
    step_index: int = 0
    replans: int = 0
    bound: BoundStep | None = None
    parking: bool = False  # the arm is on its way out of the camera's view after a step
    relooked: bool = False  # a surprise was looked at twice already
    resume: str = "verify"  # after a second look: "verify" the step or go on to "next"
    commands: tuple = (NO_COMMAND,) * MAX_ARMS  # per arm, in the robot's order
    relaxed: tuple[bool, ...] = (False,) * MAX_ARMS
    model: tuple[Landmark, ...] = ()  # the mental model: blocks where they are believed
    world: WorldState | None = None  # the last perception
    settle_until: float = 0.0
    command_count: int = 0
    events: tuple[Event, ...] = ()
    event_count: int = 0
    reason: str | None = None
    collateral: tuple[str, ...] = ()  # what steps moved that they should not have touched
    failure: FailureKind | None = None

    def __deepcopy__(self, memo):  # immutable: Drake clones state values often
        return self

    @property
    def busy(self) -> bool:
        return self.mode.busy


# (domain, problem, the state the plan expected or None) -> the plan, or why there is
# none in ``hints``: the camera's differences from what was expected come first.
Planner = Callable[[Domain, Problem, frozenset | None], PlanResult]
Reach = Callable[[Sequence[Landmark]], dict[str, list[str]]]


class TaskSupervisor(LeafSystem):
    """Perceive -> bind -> move -> verify -> next | replan, for whole plans.

    Input ports:
      ``request`` (abstract Request, fixed by the workcell; a new ``sequence`` is new work).
      ``world_state`` (abstract WorldState) from the perception system; evaluated (a
      camera render) only when the supervisor looks.
      ``<arm>.status`` (abstract ``ArmStatus``) from each arm's trajectory source (the
      arms are ``park``'s keys, the robot's arms in its scenario's order).
    Output ports (from the state alone):
      ``<arm>.command`` (abstract KeyframeCommand / JointMoveCommand / HaltCommand, or
        the string NO_COMMAND before the first).
      ``<arm>.mode`` (1) the station's ``ArmMode`` for each arm.
      ``mental_model`` (abstract list of Landmark): what the supervisor believes, given to
      perception so a block keeps its name when it has moved.
      ``state`` (abstract SupervisorState).
    """

    def __init__(self, *, planner: Planner, reach: Reach,
                 park: Mapping[str, Sequence[float]], claw: ClawGeometry = CLAW):
        """``park``: per arm, the joint positions where it waits out of the camera's view
        (after each step, when a plan fails, on a ``ParkRequest``); ``claw``: the robot's
        claw (what it can hold)."""
        super().__init__()
        self._planner, self._reach, self._claw = planner, reach, claw
        self._park = {arm: tuple(float(x) for x in q) for arm, q in park.items()}
        self.arms = tuple(self._park)
        if not 0 < len(self.arms) <= MAX_ARMS:
            raise ValueError(f"park: one to {MAX_ARMS} arms, not {len(self.arms)}")
        self._state = self.DeclareAbstractState(AbstractValue.Make(SupervisorState()))
        ticket = {self.abstract_state_ticket(self._state)}
        self._request = self.DeclareAbstractInputPort("request", AbstractValue.Make(object()))
        self._world = self.DeclareAbstractInputPort("world_state", AbstractValue.Make(WorldState()))
        self._status = {
            arm: self.DeclareAbstractInputPort(f"{arm}.status", AbstractValue.Make(ArmStatus()))
            for arm in self.arms
        }
        for index, arm in enumerate(self.arms):
            self.DeclareAbstractOutputPort(
                f"{arm}.command", lambda: AbstractValue.Make(object()),
                lambda context, output, i=index: output.set_value(self._get(context).commands[i]),
                prerequisites_of_calc=ticket,
            )
            self.DeclareVectorOutputPort(
                f"{arm}.mode", 1,
                lambda context, output, i=index: self._calc_mode(context, output, i),
                prerequisites_of_calc=ticket,
            )
        self.DeclareAbstractOutputPort(
            "mental_model", lambda: AbstractValue.Make(list()),
            lambda context, output: output.set_value(list(self._get(context).model)),
            prerequisites_of_calc=ticket,
        )
        self.DeclareAbstractOutputPort(
            "state", lambda: AbstractValue.Make(SupervisorState()),
            lambda context, output: output.set_value(self._get(context)),
            prerequisites_of_calc=ticket,
        )
        self.DeclarePeriodicUnrestrictedUpdateEvent(PERIOD, 0.0, self._update)

    # ---- plumbing -------------------------------------------------------------------------
    def _get(self, context) -> SupervisorState:
        return context.get_abstract_state(self._state).get_value()

    def _calc_mode(self, context, output: BasicVector, index: int) -> None:
        relaxed = self._get(context).relaxed[index]
        output.SetAtIndex(0, float(ArmMode.RELAXED if relaxed else ArmMode.HOLD))

    def _update(self, context, state) -> None:
        st = self._get(context)
        now = context.get_time()
        look = _Look(self, context)
        request = self._request.Eval(context) if self._request.HasValue(context) else None
        if isinstance(request, Request) and request.sequence != st.handled:
            st = dataclasses.replace(st, handled=request.sequence)
            st = self._accept(st, request, now, look)
        else:
            st = self._advance(st, now, look)
        state.get_mutable_abstract_state(self._state).set_value(st)

    # ---- requests ---------------------------------------------------------------------------
    def _accept(self, st: SupervisorState, request, now: float, look) -> SupervisorState:
        if isinstance(request, StopRequest):
            count = len(self.arms)
            halt = tuple(HaltCommand(st.command_count + i + 1) for i in range(count))
            halt += st.commands[count:]
            st = dataclasses.replace(st, commands=halt, command_count=st.command_count + count)
            was = st.mode
            st = dataclasses.replace(st, mode=Mode.STOPPED, bound=None, parking=False)
            return _emit(st, EventKind.STOPPED, now, "stopped: the arms hold where they are"
                         + (" (execution interrupted)" if was.busy else ""))
        if isinstance(request, PerceiveRequest):
            world = look.world()
            st = dataclasses.replace(st, world=world, model=_objects(world))
            return _emit(st, EventKind.PERCEIVED, now, _seen_text(world),
                         data={"objects": [lm.name for lm in _objects(world)]})
        if isinstance(request, ModeRequest):
            relaxed = list(st.relaxed)
            relaxed[self.arms.index(request.arm)] = request.relaxed
            return dataclasses.replace(st, relaxed=tuple(relaxed))
        if isinstance(request, MotionRequest):
            st = dataclasses.replace(st, job=request, reason=None, failure=None)
            return self._send(st, request.program, request.binding, now)
        if isinstance(request, ParkRequest):
            return self._send_park(dataclasses.replace(st, job=request, reason=None,
                                                       failure=None), request.arm, now)
        if isinstance(request, ExecuteRequest):
            st = dataclasses.replace(st, job=request, steps=request.steps, step_index=0,
                                     replans=0, reason=None, failure=None, bound=None,
                                     mode=Mode.NEXT, collateral=())
            plan = execution.plan_text(request.steps)
            st = _emit(st, EventKind.STARTED, now, f"executing {counted(len(plan), 'step')}",
                       data={"steps": plan})
            if not request.steps:
                return self._replan(st, look.world(), now, "planning from what the camera sees")
            return st
        return st

    # ---- the state machine ------------------------------------------------------------
    def _advance(self, st: SupervisorState, now: float, look) -> SupervisorState:
        if st.mode is Mode.MOVING:
            return self._after_status(st, now, look.status(self._job_arm(st)))
        if st.mode is Mode.SETTLING and now >= st.settle_until:
            if isinstance(st.job, MotionRequest | ParkRequest):
                return _emit(dataclasses.replace(st, mode=Mode.IDLE), EventKind.MOVED, now,
                             "arm moved")
            return self._verify(st, now, look.world())
        if st.mode is Mode.NEXT:
            return self._next_step(st, now, look.world())
        if st.mode is Mode.LOOKING and now >= st.settle_until:
            if st.resume == "verify":
                return self._verify(st, now, look.world())
            return self._next_step(st, now, look.world())
        return st

    def _after_status(self, st, now, status: ArmStatus) -> SupervisorState:
        missed = status.failure_kind is ArmFailure.GRASP_MISSED
        if status.state is ArmState.FAILED and missed and st.bound is not None \
                and not st.parking:
            return self._grasp_missed(st, now, status.failure)
        if status.state is ArmState.FAILED:
            reason = status.failure
            if st.bound is not None:
                reason = f"{st.bound.step}: the {st.bound.taught.arm} arm cannot do it: {reason}"
            return self._fail(st, now, reason,
                              FailureKind.GRASP_MISSED if missed else FailureKind.UNREACHABLE)
        if status.state is not ArmState.DONE:
            return st
        if st.bound is not None and not st.parking:
            # The arm goes to where it waits, out of the camera's view, before it looks.
            st = _emit(st, EventKind.STEP_DONE, now,
                       f"step {st.step_index + 1} done: {st.bound.step}", step=st.step_index)
            st = self._send_park(st, st.bound.taught.arm, now)
            return dataclasses.replace(st, parking=True)
        return dataclasses.replace(st, mode=Mode.SETTLING, settle_until=now + SETTLE_S,
                                   parking=False)

    def _grasp_missed(self, st: SupervisorState, now: float, why: str) -> SupervisorState:
        """A step's grasp held nothing (the block is not where the camera saw it before the
        step): the arm has let go and backed out; it waits out of view, and the look that
        verifies the step finds where the block is now, and plans again from there."""
        step = st.step_index
        st = _emit(st, EventKind.GRASP_MISSED, now, f"step {step + 1} {st.bound.step}: {why}; "
                   "the robot looks again", step=step)
        st = self._send_park(st, st.bound.taught.arm, now)
        return dataclasses.replace(st, parking=True)

    def _next_step(self, st: SupervisorState, now: float, world: WorldState) -> SupervisorState:
        job: ExecuteRequest = st.job
        st = dataclasses.replace(st, world=world)
        if st.step_index >= len(st.steps):
            if not job.goals or execution.goals_met(job.goals, world):
                text = "done: the goal is seen to hold" if job.goals else "done"
                text += _also_changed(st.collateral)
                return _emit(dataclasses.replace(st, mode=Mode.DONE, bound=None),
                             EventKind.DONE, now, text)
            missing = [str(g) for g in job.goals if not execution.goals_met((g,), world)]
            return self._replan(st, world, now, f"goal {' '.join(missing)} does not hold",
                                FailureKind.NOT_AS_EXPECTED, resume="next")
        step = st.steps[st.step_index]
        try:
            domain, problem = self._problem(job, world)
            bound = execution.bind_step(job.library, domain, problem, world, step,
                                        self._claw)
        except StepError as error:
            return self._replan(st, world, now, str(error), error.kind, resume="next")
        except UserInputError as error:
            return self._fail(st, now, str(error), FailureKind.CANNOT_RUN)
        st = dataclasses.replace(st, bound=bound, model=execution.predicted_model(world, bound),
                                 relooked=False)
        st = _emit(st, EventKind.STEP_STARTED, now, f"step {st.step_index + 1} of {len(st.steps)}: "
                   f"{step}", step=st.step_index, data={"step": step.to_pddl()})
        return self._send(st, bound.taught.program, bound.roles, now,
                          obstacles=_objects(world))

    def _verify(self, st: SupervisorState, now: float, world: WorldState) -> SupervisorState:
        bound = st.bound
        # The whole table, not only the step's effects: what else did the step move?
        damage = collateral.after_step(bound.before, bound.expected, world)
        told = [name for d in damage for name in (d.block, d.renamed) if name]
        wrong = execution.differences(execution.dynamic(bound.expected), world, ignore=told)
        st = dataclasses.replace(st, world=world, model=_objects(world))
        if (wrong or damage) and not st.relooked:
            return self._look_again(st, now, "; ".join([*wrong, *(d.text for d in damage)]),
                                    "verify")
        if damage:
            st = self._report_damage(st, now, damage)
        if wrong:
            st = _emit(st, EventKind.MISMATCH, now, f"step {st.step_index + 1} {bound.step}: "
                       + "; ".join(wrong), step=st.step_index, data={"differences": wrong})
            return self._replan(st, world, now, "; ".join(wrong), FailureKind.NOT_AS_EXPECTED)
        st = _emit(st, EventKind.VERIFIED, now,
                   f"step {st.step_index + 1} verified: {bound.step}", step=st.step_index)
        st = dataclasses.replace(st, step_index=st.step_index + 1, mode=Mode.NEXT,
                                 bound=None, relooked=False)
        job: ExecuteRequest = st.job
        if damage and job.goals and not execution.goals_met(job.goals, world):
            return self._replan(st, world, now, "; ".join(d.text for d in damage),
                                FailureKind.NOT_AS_EXPECTED)
        return st

    def _report_damage(self, st: SupervisorState, now: float, damage) -> SupervisorState:
        texts = tuple(d.text for d in damage)
        st = dataclasses.replace(st, collateral=(*st.collateral, *texts))
        return _emit(st, EventKind.COLLATERAL, now, f"step {st.step_index + 1}: "
                     + "; ".join(texts), step=st.step_index,
                     data={"disturbances": [d.as_dict() for d in damage]})

    def _look_again(self, st: SupervisorState, now: float, why: str, resume: str):
        """A surprise is looked at once more a moment later (a block still settling, a
        view spoilt by a shadow of doubt) before anything is replanned."""
        st = dataclasses.replace(st, mode=Mode.LOOKING, relooked=True, resume=resume,
                                 settle_until=now + RELOOK_S)
        return _emit(st, EventKind.RELOOK, now, f"looking again: {why}", step=st.step_index)

    def _replan(self, st: SupervisorState, world: WorldState, now: float, why: str,
                cause: FailureKind = FailureKind.NOT_AS_EXPECTED, resume: str | None = None):
        """Plan again from ``world`` because of ``why`` (a failure of kind ``cause`` when
        there is nothing to plan for, or no replan left)."""
        job: ExecuteRequest = st.job
        if resume is not None and not st.relooked and st.steps:
            return self._look_again(st, now, why, resume)
        if not job.goals:
            return self._fail(st, now, why, cause)
        first = not st.steps
        if not first and st.replans >= job.max_replans:
            gave_up = f"gave up after {counted(st.replans, 'replan')}"
            return self._fail(st, now, f"{why} ({gave_up})", cause)
        missing = execution.check_goals_name_seen_objects(job.goals, world)
        if missing:
            return self._fail(st, now, missing, FailureKind.NO_REPLAN)
        expected = st.bound.expected if st.bound is not None else None
        kind = FailureKind.UNSOLVABLE if first else FailureKind.NO_REPLAN
        try:
            domain, problem = self._problem(job, world)
        except UserInputError as error:  # what the camera sees is no problem to plan for
            return self._fail(st, now, str(error), kind)
        result = self._planner(domain, problem, expected)
        if not result.ok:
            return self._fail(st, now, replan_failed(result), kind)
        replans = st.replans + (0 if first else 1)
        st = dataclasses.replace(st, steps=result.steps, step_index=0, replans=replans,
                                 mode=Mode.NEXT, bound=None, relooked=False)
        kind = EventKind.PLANNED if first else EventKind.REPLANNED
        text = " ".join(execution.plan_text(result.steps)) or "nothing to do"
        return _emit(st, kind, now, f"{kind} ({why}): {text}",
                     data={"plan": execution.plan_text(result.steps), "why": why})

    def _fail(self, st: SupervisorState, now: float, reason: str,
              failure: FailureKind) -> SupervisorState:
        arm = self._job_arm(st)
        reason += _also_changed(st.collateral)
        st = dataclasses.replace(st, mode=Mode.FAILED, reason=reason, failure=failure,
                                 bound=None, parking=False)
        st = _emit(st, EventKind.FAILED, now, f"failed: {reason}", step=st.step_index,
                   data={"failure": failure, "reason": reason})
        if arm is not None and isinstance(st.job, ExecuteRequest):
            st = self._send_park(st, arm, now, mode=Mode.FAILED)
        return st

    # ---- helpers ------------------------------------------------------------------------
    def _problem(self, job: ExecuteRequest, world: WorldState):
        reach = self._reach(world.landmarks)
        return execution.planning_problem(job.library, world, job.goals, reach,
                                          claw=self._claw)

    def _job_arm(self, st: SupervisorState) -> str | None:
        if st.bound is not None:
            return st.bound.taught.arm
        if isinstance(st.job, MotionRequest):
            return st.job.program.arm
        if isinstance(st.job, ParkRequest):
            return st.job.arm
        return None

    def _send(self, st, program: Program, binding, now, mode: Mode = Mode.MOVING,
              obstacles=()):
        command = KeyframeCommand(program=program, binding=dict(binding),
                                  sequence=st.command_count + 1, obstacles=tuple(obstacles))
        return _commanded(st, self.arms.index(program.arm), command, now, mode)

    def _send_park(self, st, arm: str, now, mode: Mode = Mode.MOVING):
        command = JointMoveCommand(q=self._park[arm], arm=arm, sequence=st.command_count + 1)
        return _commanded(st, self.arms.index(arm), command, now, mode)


class _Look:
    """The supervisor's eyes during one update: the camera is rendered at most once."""

    def __init__(self, system: TaskSupervisor, context):
        self._system, self._context, self._world = system, context, None

    def world(self) -> WorldState:
        if self._world is None:
            self._world = self._system._world.Eval(self._context)
        return self._world

    def status(self, arm: str) -> ArmStatus:
        return self._system._status[arm].Eval(self._context)


def _commanded(st: SupervisorState, index: int, command, now: float, mode: Mode):
    commands = list(st.commands)
    commands[index] = command
    return dataclasses.replace(st, commands=tuple(commands), command_count=command.sequence,
                               mode=mode, settle_until=now)


def _also_changed(changed: Sequence[str]) -> str:
    """"done" never hides collateral damage: the final message says what else changed."""
    return "; but also: " + "; ".join(changed) if changed else ""


def _objects(world: WorldState) -> tuple[Landmark, ...]:
    return tuple(lm for lm in world.landmarks if lm.type != "position")


def _seen_text(world: WorldState) -> str:
    objects = _objects(world)
    if not objects:
        return "the camera sees no blocks on the table"
    return "the camera sees " + ", ".join(f"{lm.name} ({lm.type})" for lm in objects)


def _emit(st: SupervisorState, kind: EventKind, now: float, text: str, *, step=None,
          data=None):
    log.info("%.2f %s: %s", now, kind, text)
    event = Event(kind, now, text, step, data or {})
    events = (*st.events, event)[-MAX_EVENTS:]
    return dataclasses.replace(st, events=events, event_count=st.event_count + 1)
