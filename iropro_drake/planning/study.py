"""The iRoPro user study's eight tasks in symbolic form, one canonical list.

Each task is the domain as it stands after that task's teaching or edits, a problem whose
initial state is exactly what perception reports for the scene ``diagrams/task<N>.yaml``
(same object names: perception names blocks ``<type><k>`` in reading order, left to right
as the robot sees the table, i.e. C, B, M, A), and the expected optimal plan. Domains are
built the way a user builds them: actions are inferred from a demonstration (before/after
states) and then edited, so these tasks test inference and edits as much as planning.
``docs/study-tasks.md`` has the table.

1 move a CUBE (teach suction ``move``)   5 don't stack on a ROOF (+ stackable)
2 move a BASE (?obj to OBJECT)           6 move a ROOF (+ flat; teach ``claw_move``)
3 swap two BASEs (M free, clear ?to)     7 stack a ROOF on a CUBE (claw to ELEMENT)
4 stack a CUBE on a BASE (to ELEMENT)    8 build a house (claw only if not flat)

Arm reach stays out of PDDL: the claw arm does not reach A, so the claw tasks keep their
roofs off A, and in task 8 the claw is kept for what the suction cannot hold.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from functools import cache

from iropro_drake.perception.knowledge import load_types
from iropro_drake.planning import edits
from iropro_drake.planning.inference import infer_action
from iropro_drake.planning.model import Domain, Literal, Problem, TypedName, atom, lit
from iropro_drake.planning.plans import PlanStep, apply, bind
from iropro_drake.planning.problems import POSITION_NAMES, load_partial_domain
from iropro_drake.world import Atom

# The arm whose taught keyframe program executes each study action.
ACTION_ARMS = {"move": "right", "claw_move": "left"}


def object_type(name: str) -> str:
    if name.startswith("pos"):
        return "position"
    return name.rstrip("0123456789")


def scene(stacks: dict[str, tuple[str, ...]], positions=POSITION_NAMES) -> frozenset[Atom]:
    """Dynamic atoms (on, clear) of stacks listed bottom to top on each position."""
    atoms = set()
    for position in positions:
        column = (position, *stacks.get(position, ()))
        atoms |= {atom("on", top, below) for below, top in zip(column, column[1:], strict=False)}
        atoms.add(atom("clear", column[-1]))
    return frozenset(atoms)


def static_facts(objects: list[str], positions=POSITION_NAMES) -> frozenset[Atom]:
    """flat, thin and stackable facts, from the same type rules perception uses."""
    knowledge = load_types()
    elements = [*positions, *objects]
    facts = {
        atom("stackable", x, y)
        for x in objects
        for y in elements
        if y != x and knowledge.can_stack(object_type(x), object_type(y))
    }
    facts |= {atom("flat", e) for e in elements if knowledge.is_flat(object_type(e))}
    facts |= {atom("thin", x) for x in objects if knowledge.is_thin(object_type(x))}
    return frozenset(facts)


def scene_problem(
    name: str,
    stacks: dict[str, tuple[str, ...]],
    goals: tuple[Literal, ...],
    positions=POSITION_NAMES,
) -> Problem:
    blocks = sorted({b for column in stacks.values() for b in column})
    objects = [TypedName(p, "position") for p in positions]
    objects += [TypedName(b, object_type(b)) for b in blocks]
    init = scene(stacks, positions) | static_facts(blocks, positions)
    return Problem(name, "iropro", tuple(objects), init, goals)


def demonstrate(name: str, before: dict[str, tuple[str, ...]], after: dict[str, tuple[str, ...]]):
    """The action inferred from a demonstration between two scenes."""
    blocks = {b for column in (*before.values(), *after.values()) for b in column}
    types = {n: object_type(n) for n in (*POSITION_NAMES, *blocks)}
    statics = static_facts(sorted(blocks))
    return infer_action(
        name, scene(before) | statics, scene(after) | statics, types, program_id=name
    )


@dataclass(frozen=True)
class StudyTask:
    number: int
    title: str
    domain: Domain
    problem: Problem
    plan: tuple[PlanStep, ...]


def _steps(*texts: str) -> tuple[PlanStep, ...]:
    return tuple(PlanStep(t.split()[0], tuple(t.split()[1:])) for t in texts)


def _generalise(domain: Domain, action: str, parameters: Iterable[str], new_type: str) -> Domain:
    for parameter in parameters:
        domain = edits.generalise_parameter(domain, action, parameter, new_type)
    return domain


@cache
def study_domains() -> tuple[Domain, ...]:
    """The domain after each task's teaching or edits, tasks 1 to 8."""
    # 1: the suction arm is shown moving cube1 from C to B.
    move = demonstrate("move", {"posc": ("cube1",)}, {"posb": ("cube1",)})
    d1 = edits.add_action(load_partial_domain(), move)
    # 2: a BASE is an OBJECT too.
    d2 = edits.generalise_parameter(d1, "move", "?obj", "OBJECT")
    # 3: nothing new: (clear ?to) came with the demonstration, M is free.
    d3 = d2
    # 4: the hint says ?to must be ELEMENT to reach a BASE; blocks now come from and go
    # onto blocks, so only a block with nothing on it may be picked up.
    d4 = _generalise(d3, "move", ("?from", "?to"), "ELEMENT")
    d4 = edits.add_precondition(d4, "move", lit("clear", "?obj"))
    # 5: never onto a ROOF.
    d5 = edits.add_precondition(d4, "move", lit("stackable", "?obj", "?to"))
    # 6: the suction cannot seal on a ridged roof; the claw arm is shown moving roof1 C->M.
    d6 = edits.add_precondition(d5, "move", lit("flat", "?obj"))
    claw_move = demonstrate("claw_move", {"posc": ("roof1",)}, {"posm": ("roof1",)})
    d6 = edits.add_action(d6, claw_move)
    d6 = edits.generalise_parameter(d6, "claw_move", "?obj", "OBJECT")
    d6 = edits.add_precondition(d6, "claw_move", lit("thin", "?obj"))
    # 7: the claw stacks too, with move's rules.
    d7 = _generalise(d6, "claw_move", ("?from", "?to"), "ELEMENT")
    d7 = edits.add_precondition(d7, "claw_move", lit("clear", "?obj"))
    d7 = edits.add_precondition(d7, "claw_move", lit("stackable", "?obj", "?to"))
    # 8: the claw arm does not reach A; keep it for what the suction cannot hold.
    d8 = edits.add_precondition(d7, "claw_move", lit("flat", "?obj", positive=False))
    return (d1, d2, d3, d4, d5, d6, d7, d8)


@cache
def study_tasks() -> tuple[StudyTask, ...]:
    d = study_domains()
    on = lambda x, y: lit("on", x, y)  # noqa: E731
    problems = (
        (
            "move a CUBE",
            scene_problem("task1", {"posc": ("cube1",)}, (on("cube1", "posb"),)),
            _steps("move cube1 posc posb"),
        ),
        (
            "move a BASE",
            scene_problem(
                "task2", {"posb": ("base1",), "posc": ("cube1",)}, (on("base1", "posm"),)
            ),
            _steps("move base1 posb posm"),
        ),
        (
            "swap two BASEs",
            scene_problem(
                "task3",
                {"posa": ("base2",), "posb": ("base1",), "posc": ("roof1",)},
                (on("base1", "posa"), on("base2", "posb")),
            ),
            _steps("move base1 posb posm", "move base2 posa posb", "move base1 posm posa"),
        ),
        (
            "stack a CUBE on a BASE",
            scene_problem(
                "task4", {"posc": ("cube1",), "posm": ("base1",)}, (on("cube1", "base1"),)
            ),
            _steps("move cube1 posc base1"),
        ),
        (
            "don't stack on a ROOF",
            scene_problem(
                "task5",
                {
                    "posa": ("cube2",),
                    "posb": ("roof1",),
                    "posc": ("cube1",),
                    "posm": ("base1", "roof2"),
                },
                (lit("clear", "posa"),),
            ),
            _steps("move cube2 posa cube1"),
        ),
        (
            "move a ROOF with the claw",
            scene_problem(
                "task6", {"posb": ("base1",), "posc": ("roof1",)}, (on("roof1", "posm"),)
            ),
            _steps("claw_move roof1 posc posm"),
        ),
        (
            "stack a ROOF on a CUBE",
            scene_problem(
                "task7", {"posc": ("roof1",), "posm": ("cube1",)}, (on("roof1", "cube1"),)
            ),
            _steps("claw_move roof1 posc cube1"),
        ),
        (
            "build a house",
            scene_problem(
                "task8",
                {"posa": ("cube1",), "posb": ("base1",), "posc": ("roof1",)},
                (on("cube1", "base1"), on("roof1", "cube1")),
            ),
            _steps("move cube1 posa base1", "claw_move roof1 posc cube1"),
        ),
    )
    return tuple(
        StudyTask(number, title, domain, problem, plan)
        for number, (domain, (title, problem, plan)) in enumerate(
            zip(d, problems, strict=True), start=1
        )
    )


def position_under(state: frozenset[Atom], thing: str, positions=POSITION_NAMES) -> str | None:
    """The position at the bottom of the stack ``thing`` is in (None when it is on
    nothing)."""
    support = {a.args[0]: a.args[1] for a in state if a.predicate == "on" and len(a.args) == 2}
    seen = set()
    while thing not in positions:
        if thing in seen or thing not in support:
            return None
        seen.add(thing)
        thing = support[thing]
    return thing


def unreachable_steps(
    domain: Domain,
    problem: Problem,
    plan: Iterable[PlanStep],
    reach: Mapping[str, Iterable[str]],
    arms: Mapping[str, str] = ACTION_ARMS,
) -> list[str]:
    """Steps whose arm (``arms[action]``) would have to pick ?obj up or put it down over a
    position it does not reach; ``reach`` maps an arm to scene position names (A, B, ...).
    The plan must be valid (see ``validate_plan``)."""
    reached = {arm: {f"pos{p.lower()}" for p in names} for arm, names in reach.items()}
    state = frozenset(problem.init)
    found = []
    for index, step in enumerate(plan, start=1):
        action, binding = bind(domain, problem, step)
        after = apply(action, binding, state)
        arm = arms[action.name]
        for where in (
            position_under(state, binding["?obj"]),
            position_under(after, binding["?obj"]),
        ):
            if where not in reached[arm]:
                found.append(f"step {index} {step}: the {arm} arm does not reach {where}")
        state = after
    return found
