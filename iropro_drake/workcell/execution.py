"""What the supervisor decides, as plain functions of the symbolic core (no Drake).

From a perceived world and a library of taught actions: the planning problem (with the
reach facts the robot worked out), the binding of a plan step's parameters to landmarks
and keyframe roles, the state a step should leave, the mental model after it, and what
differs between what was expected and what the camera shows, in plain words.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from iropro_drake.errors import UserInputError
from iropro_drake.knowledge.grippers import (
    CLAW,
    GRIPPER_WORDS,
    ClawGeometry,
    block_reason,
    holdable,
)
from iropro_drake.planning import edits
from iropro_drake.planning.hold import (
    GRIPPER_OF_PREDICATE,
    HOLD_PREDICATES,
    hold_facts,
    is_hold,
    with_hold,
)
from iropro_drake.planning.model import Domain, Literal, ModelError, Problem
from iropro_drake.planning.plans import PlanStep, apply, bind, ground, unmet
from iropro_drake.planning.problems import problem_from_world
from iropro_drake.planning.reach import arm_of, is_reach, reach_facts, with_reach
from iropro_drake.teaching.library import ActionLibrary
from iropro_drake.teaching.taught import TaughtAction
from iropro_drake.vocabulary import POSITION_TYPE
from iropro_drake.workcell.states import EventKind, FailureKind
from iropro_drake.world import Atom, Landmark, Pose, WorldState

DYNAMIC_PREDICATES = ("on", "clear")


class StepError(UserInputError):
    """A plan step that cannot be carried out as it stands (the message says why;
    ``kind``: out of the arm's reach, or its conditions do not hold)."""

    def __init__(self, message: str, kind: FailureKind = FailureKind.CANNOT_RUN):
        super().__init__(message)
        self.kind = kind


@dataclass(frozen=True)
class Event:
    """What the robot did or found, for the GUI and the command line: ``kind`` (an
    ``EventKind``; a string naming one is taken), ``text`` in plain words, ``step`` the
    plan step (from 0) it is about."""

    kind: EventKind
    time: float
    text: str
    step: int | None = None
    data: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self):
        object.__setattr__(self, "kind", EventKind(self.kind))

    def as_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "time": round(self.time, 3), "text": self.text,
                "step": self.step, "data": dict(self.data)}


def parse_goals(goals: Iterable[str | Literal]) -> tuple[Literal, ...]:
    parsed = tuple(edits.parse_literal(g) if isinstance(g, str) else g for g in goals)
    if not parsed:
        raise UserInputError("goal: give at least one goal, e.g. (on cube1 base1)")
    return parsed


def parse_step(text: str) -> PlanStep:
    """``PlanStep.parse`` for a step the user gave: its error is a UserInputError."""
    try:
        return PlanStep.parse(text)
    except ModelError as error:
        raise UserInputError(f"plan step: {error}") from None


def planning_domain(library: ActionLibrary) -> Domain:
    """The user's domain with what the system adds to each taught action: reach, and what
    its arm's gripper can hold."""
    reaching = with_reach(library.domain(), library.arms(), library.anchored())
    return with_hold(reaching, library.arms())


def what_grippers_hold(world: WorldState, claw: ClawGeometry = CLAW) -> frozenset[Atom]:
    """Hold facts for the blocks seen, from the grippers' geometry (the robot's ``claw``)
    and the block models."""
    objects = {lm.name: lm.type for lm in world.landmarks if lm.type != POSITION_TYPE}
    return hold_facts(holdable(HOLD_PREDICATES, objects, claw))


def planning_problem(
    library: ActionLibrary,
    world: WorldState,
    goals: Sequence[Literal],
    reach: Mapping[str, Iterable[str]],
    *,
    name: str = "perceived",
    claw: ClawGeometry = CLAW,
) -> tuple[Domain, Problem]:
    """Domain and problem for planning from what the robot (its ``claw``) sees now."""
    domain = planning_domain(library)
    problem = problem_from_world(world, goals, domain=domain, name=name)
    init = problem.init | reach_facts(reach) | what_grippers_hold(world, claw)
    return domain, dataclasses.replace(problem, init=frozenset(init))


def check_goals_name_seen_objects(goals: Sequence[Literal], world: WorldState) -> str | None:
    """A plain reason when a goal names something the camera does not see, else None."""
    seen = {lm.name for lm in world.landmarks}
    for goal in goals:
        missing = [a for a in goal.atom.args if a not in seen]
        if missing:
            return (f"goal {goal}: {', '.join(missing)} is not on the table "
                    f"(the camera sees {', '.join(sorted(seen))})")
    return None


@dataclass(frozen=True)
class BoundStep:
    """A plan step ready to run: the taught action, its binding to current landmarks by
    program role, the parameter binding, the state it should leave, and the table as
    seen before it (the whole of it is compared after the step)."""

    step: PlanStep
    taught: TaughtAction
    roles: Mapping[str, Landmark]
    parameters: Mapping[str, str]
    expected: frozenset[Atom]
    before: WorldState = WorldState()


def bind_step(
    library: ActionLibrary, domain: Domain, problem: Problem, world: WorldState, step: PlanStep,
    claw: ClawGeometry = CLAW,
) -> BoundStep:
    """Bind ``step`` on the perceived ``world``; StepError if it cannot run now (why a
    block cannot be held: from the robot's ``claw``)."""
    try:
        action, binding = bind(domain, problem, step)
    except ModelError as error:
        raise StepError(str(error)) from None
    missing = unmet(action.preconditions, problem.init, binding)
    out_of_reach = [m for m in missing if is_reach(m.atom.predicate)]
    if out_of_reach:
        arm = arm_of(out_of_reach[0].atom.predicate)
        where = ", ".join(ground(m.atom, binding).args[0] for m in out_of_reach)
        raise StepError(f"{step}: the {arm} arm cannot reach {where} with its gripper "
                        "pointing down", FailureKind.UNREACHABLE)
    cannot = [m for m in missing if is_hold(m.atom.predicate)]
    if cannot:
        gripper = GRIPPER_OF_PREDICATE[cannot[0].atom.predicate]
        block = ground(cannot[0].atom, binding).args[0]
        kinds = {lm.name: lm.type for lm in world.landmarks}
        why = block_reason(gripper, kinds.get(block, ""), claw) or "it does not fit"
        raise StepError(f"{step}: {GRIPPER_WORDS[gripper]} cannot hold "
                        f"{block.upper()}: {why}", FailureKind.CANNOT_RUN)
    if missing:
        said = " and ".join(str(Literal(ground(m.atom, binding), m.positive)) for m in missing)
        raise StepError(f"{step}: it can only start when {said}, and that does not hold now")
    taught = library.action(step.action)
    if not taught.executable:
        raise StepError(f"{step}: {taught.name} has no taught motion (it was imported from PDDL)")
    landmarks = {lm.name: lm for lm in world.landmarks}
    roles = {}
    for parameter, role in taught.roles.items():
        roles[role] = landmarks[binding[parameter]]
    return BoundStep(step, taught, roles, binding, apply(action, binding, problem.init), world)


def dynamic(atoms: Iterable[Atom]) -> frozenset[Atom]:
    return frozenset(a for a in atoms if a.predicate in DYNAMIC_PREDICATES)


def supports(atoms: Iterable[Atom]) -> dict[str, str]:
    return {a.args[0]: a.args[1] for a in atoms if a.predicate == "on" and len(a.args) == 2}


def differences(expected: Iterable[Atom], world: WorldState,
                ignore: Iterable[str] = ()) -> list[str]:
    """What the camera shows that the plan did not expect, one plain sentence each
    (none about the blocks in ``ignore``: told otherwise, as collateral damage)."""
    expected_on = supports(expected)
    seen_on = supports(world.atoms)
    seen = {lm.name for lm in world.landmarks}
    found = []
    for block in sorted((set(expected_on) | set(seen_on)) - set(ignore)):
        want, have = expected_on.get(block), seen_on.get(block)
        if want == have:
            continue
        if block not in seen:
            found.append(f"{block} is not seen on the table (it should be on {want})")
        elif want is None:
            found.append(f"{block} is on {have}, which the plan did not expect")
        elif have is None:
            found.append(f"{block} is on nothing the camera can tell, but it should be on {want}")
        else:
            found.append(f"{block} is on {have}, but it should be on {want}")
    return found


def goals_met(goals: Sequence[Literal], world: WorldState) -> bool:
    return not unmet(goals, world.atom_set())


def predicted_model(world: WorldState, bound: BoundStep) -> tuple[Landmark, ...]:
    """The mental model after a step (the paper's rule): the moved block stands on the
    landmark it was put on, at the height of that landmark's top."""
    moved = supports(dynamic(bound.expected) - world.atom_set())
    if not moved:
        return tuple(lm for lm in world.landmarks if lm.type != POSITION_TYPE)
    by_name = {lm.name: lm for lm in world.landmarks}
    objects = []
    for landmark in world.landmarks:
        if landmark.type == POSITION_TYPE:
            continue
        target = by_name.get(moved.get(landmark.name, ""))
        if target is not None:
            x, y, _ = target.pose.xyz
            z = target.top_z + landmark.dims[2] / 2.0
            pose = Pose(xyz=(x, y, z), quat_wxyz=landmark.pose.quat_wxyz)
            landmark = landmark.model_copy(update={"pose": pose})
        objects.append(landmark)
    return tuple(objects)


def plan_text(steps: Sequence[PlanStep]) -> list[str]:
    return [s.to_pddl() for s in steps]


def replay_step(action: TaughtAction, binding: Mapping[str, str] | None,
                world: WorldState) -> PlanStep:
    """The plan step that runs ``action`` with each parameter bound to a landmark."""
    taught_on = action.taught_binding()
    names = {lm.name for lm in world.landmarks}
    chosen = dict(taught_on)
    for parameter, landmark in (binding or {}).items():
        variable = parameter if parameter.startswith("?") else "?" + parameter
        if variable not in {p.name for p in action.model.parameters}:
            known = ", ".join(p.name[1:] for p in action.model.parameters)
            raise UserInputError(f"bind: {action.name} has no parameter {parameter!r} "
                                 f"(parameters: {known})")
        chosen[variable] = landmark
    args = []
    for parameter in action.model.parameters:
        landmark = chosen.get(parameter.name)
        if landmark is None or landmark not in names:
            raise UserInputError(
                f"bind: {parameter.name[1:]} = {landmark!r}: the camera sees no such landmark "
                f"(it sees {', '.join(sorted(names))})")
        args.append(landmark)
    return PlanStep(action.name, tuple(args))
