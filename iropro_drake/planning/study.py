"""The iRoPro user study's eight tasks in symbolic form.

Each task is the domain as it stands after that task's teaching or edit, a problem,
and the expected optimal plan. Domains are built the way a user builds them: actions are
inferred from a demonstration (before/after states) and then edited, so these tasks test
inference and edits as much as planning. The scene has positions A, B, C, M.

1 move a CUBE (teach ``move``)            5 stack, never on a ROOF (generalise, stackable)
2 move a BASE (generalise ?obj to OBJECT)  6 unstack (teach ``unstack``; add clear ?obj)
3 swap two BASEs (needs M and clear ?to)    7 stack to stack (move's ?from ?to to ELEMENT)
4 stack a CUBE on a BASE (teach ``stack``)  8 build a house (move alone: drop stack, unstack)
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

from iropro_drake.perception.knowledge import load_types
from iropro_drake.planning import edits
from iropro_drake.planning.inference import infer_action
from iropro_drake.planning.model import Domain, Literal, Problem, TypedName, atom, lit
from iropro_drake.planning.plans import PlanStep
from iropro_drake.planning.problems import POSITION_NAMES, load_partial_domain
from iropro_drake.world import Atom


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


@cache
def study_domains() -> tuple[Domain, ...]:
    """The domain after each task's teaching or edit, tasks 1 to 8."""
    move = demonstrate("move", {"posa": ("cube1",)}, {"posb": ("cube1",)})
    d1 = edits.add_action(load_partial_domain(), move)
    d2 = edits.generalise_parameter(d1, "move", "?obj", "OBJECT")
    d3 = d2
    stack = demonstrate(
        "stack", {"posa": ("cube1",), "posb": ("base1",)}, {"posb": ("base1", "cube1")}
    )
    d4 = edits.add_action(d3, stack)
    d5 = edits.generalise_parameter(d4, "stack", "?to", "OBJECT")
    d5 = edits.add_precondition(d5, "stack", lit("stackable", "?obj", "?to"))
    unstack = demonstrate(
        "unstack", {"posa": ("base1", "cube1")}, {"posa": ("base1",), "posb": ("cube1",)}
    )
    d6 = edits.add_action(d5, unstack)
    for name in ("move", "stack", "unstack"):
        d6 = edits.add_precondition(d6, name, lit("clear", "?obj"))
    d7 = edits.generalise_parameter(d6, "move", "?from", "ELEMENT")
    d7 = edits.generalise_parameter(d7, "move", "?to", "ELEMENT")
    d7 = edits.add_precondition(d7, "move", lit("stackable", "?obj", "?to"))
    d8 = edits.remove_action(edits.remove_action(d7, "stack"), "unstack")
    return (d1, d2, d3, d4, d5, d6, d7, d8)


@cache
def study_tasks() -> tuple[StudyTask, ...]:
    d = study_domains()
    on = lambda x, y: lit("on", x, y)  # noqa: E731
    problems = (
        (
            "move a cube",
            scene_problem("task1", {"posa": ("cube1",)}, (on("cube1", "posc"),)),
            _steps("move cube1 posa posc"),
        ),
        (
            "move a base",
            scene_problem(
                "task2", {"posa": ("base1",), "posc": ("cube1",)}, (on("base1", "posb"),)
            ),
            _steps("move base1 posa posb"),
        ),
        (
            "swap two bases",
            scene_problem(
                "task3",
                {"posa": ("base1",), "posb": ("base2",), "posc": ("roof1",)},
                (on("base1", "posb"), on("base2", "posa")),
            ),
            _steps("move base1 posa posm", "move base2 posb posa", "move base1 posm posb"),
        ),
        (
            "stack a cube on a base",
            scene_problem(
                "task4", {"posa": ("base1",), "posc": ("cube1",)}, (on("cube1", "base1"),)
            ),
            _steps("stack cube1 posc base1"),
        ),
        (
            "clear A, never stacking on a roof",
            scene_problem(
                "task5",
                {
                    "posa": ("cube1",),
                    "posb": ("roof1",),
                    "posc": ("cube2",),
                    "posm": ("base1", "roof2"),
                },
                (lit("clear", "posa"),),
            ),
            _steps("stack cube1 posa cube2"),
        ),
        (
            "move a base that carries a cube",
            scene_problem(
                "task6",
                {"posa": ("base1", "cube1"), "posc": ("roof1",), "posm": ("cube2",)},
                (on("base1", "posb"),),
            ),
            _steps("unstack cube1 base1 posb", "stack cube1 posb cube2", "move base1 posa posb"),
        ),
        (
            "move a cube from one stack to another",
            scene_problem(
                "task7",
                {
                    "posa": ("base1", "cube1"),
                    "posb": ("base2",),
                    "posc": ("roof1",),
                    "posm": ("cube2",),
                },
                (on("cube1", "base2"),),
            ),
            _steps("move cube1 base1 base2"),
        ),
        (
            "build a house",
            scene_problem(
                "task8",
                {"posa": ("base1",), "posb": ("cube1", "roof2"), "posm": ("roof1",)},
                (on("cube1", "base1"), on("roof1", "cube1")),
            ),
            _steps("move roof2 cube1 posc", "move cube1 posb base1", "move roof1 posm cube1"),
        ),
    )
    return tuple(
        StudyTask(number, title, domain, problem, plan)
        for number, (domain, (title, problem, plan)) in enumerate(
            zip(d, problems, strict=False), start=1
        )
    )
