"""A blocks world taught step by step, for the planning tests.

The domains are built as a user builds them (an action inferred from a demonstration,
then edited), on the station's four positions, with facts from perception's type rules.
They are the planning tests' own fixtures: the study's storyline (``planning/study.py``)
may change without changing what these tests check.

Stages (``stages()``), each the one before plus:
  move_cube     suction ``move`` inferred from cube1 C -> B (?obj CUBE, ?from ?to POSITION)
  move_obj      ?obj generalised to OBJECT
  move_element  ?from ?to generalised to ELEMENT, (clear ?obj) added
  stackable     (stackable ?obj ?to) added
  claw          (flat ?obj) on move; ``claw_move`` inferred from roof1 C -> M, ?obj OBJECT,
                (thin ?obj)
  claw_element  claw_move's ?from ?to to ELEMENT, (clear ?obj), (stackable ?obj ?to)
  house         claw_move only for what is not flat
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from pathlib import Path

from iropro_drake.knowledge.rules import static_atoms
from iropro_drake.planning import edits
from iropro_drake.planning.inference import infer_action
from iropro_drake.planning.model import Action, Domain, Literal, Problem, TypedName, atom, lit
from iropro_drake.planning.pddl_io import write_domain, write_problem
from iropro_drake.planning.plans import PlanStep
from iropro_drake.planning.problems import load_partial_domain
from iropro_drake.positions import position_names
from iropro_drake.vocabulary import POSITION_TYPE
from iropro_drake.world import Atom

POSITIONS = position_names()  # posa posb posc posm, from the scene file
Stacks = dict[str, tuple[str, ...]]


def object_type(name: str) -> str:
    return POSITION_TYPE if name in POSITIONS else name.rstrip("0123456789")


def scene(stacks: Stacks) -> frozenset[Atom]:
    """on and clear of stacks listed bottom to top on each position."""
    atoms = set()
    for position in POSITIONS:
        column = (position, *stacks.get(position, ()))
        atoms |= {atom("on", top, below) for below, top in zip(column, column[1:], strict=False)}
        atoms.add(atom("clear", column[-1]))
    return frozenset(atoms)


def static_facts(blocks: list[str]) -> frozenset[Atom]:
    """flat, thin and stackable, by perception's type rules."""
    return static_atoms({e: object_type(e) for e in (*POSITIONS, *blocks)})


def scene_problem(name: str, stacks: Stacks, goals: tuple[Literal, ...]) -> Problem:
    blocks = sorted({b for column in stacks.values() for b in column})
    objects = [TypedName(p, POSITION_TYPE) for p in POSITIONS]
    objects += [TypedName(b, object_type(b)) for b in blocks]
    init = scene(stacks) | static_facts(blocks)
    return Problem(name, "iropro", tuple(objects), init, goals)


def demonstrate(name: str, before: Stacks, after: Stacks) -> Action:
    blocks = {b for column in (*before.values(), *after.values()) for b in column}
    types = {n: object_type(n) for n in (*POSITIONS, *blocks)}
    statics = static_facts(sorted(blocks))
    return infer_action(
        name, scene(before) | statics, scene(after) | statics, types, program_id=name
    )


def steps(*texts: str) -> tuple[PlanStep, ...]:
    return tuple(PlanStep.parse(t) for t in texts)


def _generalise(domain: Domain, action: str, parameters, new_type: str) -> Domain:
    for parameter in parameters:
        domain = edits.generalise_parameter(domain, action, parameter, new_type)
    return domain


@cache
def stages() -> dict[str, Domain]:
    move = demonstrate("move", {"posc": ("cube1",)}, {"posb": ("cube1",)})
    d = {"move_cube": edits.add_action(load_partial_domain(), move)}
    d["move_obj"] = edits.generalise_parameter(d["move_cube"], "move", "?obj", "OBJECT")
    element = _generalise(d["move_obj"], "move", ("?from", "?to"), "ELEMENT")
    d["move_element"] = edits.add_precondition(element, "move", lit("clear", "?obj"))
    d["stackable"] = edits.add_precondition(
        d["move_element"], "move", lit("stackable", "?obj", "?to")
    )
    claw = edits.add_precondition(d["stackable"], "move", lit("flat", "?obj"))
    claw = edits.add_action(
        claw, demonstrate("claw_move", {"posc": ("roof1",)}, {"posm": ("roof1",)})
    )
    claw = edits.generalise_parameter(claw, "claw_move", "?obj", "OBJECT")
    d["claw"] = edits.add_precondition(claw, "claw_move", lit("thin", "?obj"))
    claw = _generalise(d["claw"], "claw_move", ("?from", "?to"), "ELEMENT")
    claw = edits.add_precondition(claw, "claw_move", lit("clear", "?obj"))
    d["claw_element"] = edits.add_precondition(claw, "claw_move", lit("stackable", "?obj", "?to"))
    d["house"] = edits.add_precondition(
        d["claw_element"], "claw_move", lit("flat", "?obj", positive=False)
    )
    return d


@dataclass(frozen=True)
class Task:
    name: str
    domain: Domain
    problem: Problem
    plan: tuple[PlanStep, ...]  # an optimal plan


@cache
def tasks() -> tuple[Task, ...]:
    """Eight problems, each solved by one stage and not (see the tests) by the one before."""
    d = stages()

    def on(x, y):
        return lit("on", x, y)

    return (
        Task(
            "move a CUBE",
            d["move_cube"],
            scene_problem("task1", {"posc": ("cube1",)}, (on("cube1", "posb"),)),
            steps("move cube1 posc posb"),
        ),
        Task(
            "move a BASE",
            d["move_obj"],
            scene_problem(
                "task2", {"posb": ("base1",), "posc": ("cube1",)}, (on("base1", "posm"),)
            ),
            steps("move base1 posb posm"),
        ),
        Task(
            "swap two BASEs",
            d["move_obj"],
            scene_problem(
                "task3",
                {"posa": ("base2",), "posb": ("base1",), "posc": ("roof1",)},
                (on("base1", "posa"), on("base2", "posb")),
            ),
            steps("move base1 posb posm", "move base2 posa posb", "move base1 posm posa"),
        ),
        Task(
            "stack a CUBE on a BASE",
            d["move_element"],
            scene_problem(
                "task4", {"posc": ("cube1",), "posm": ("base1",)}, (on("cube1", "base1"),)
            ),
            steps("move cube1 posc base1"),
        ),
        Task(
            "don't stack on a ROOF",
            d["stackable"],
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
            steps("move cube2 posa cube1"),
        ),
        Task(
            "move a ROOF with the claw",
            d["claw"],
            scene_problem(
                "task6", {"posb": ("base1",), "posc": ("roof1",)}, (on("roof1", "posm"),)
            ),
            steps("claw_move roof1 posc posm"),
        ),
        Task(
            "stack a ROOF on a CUBE",
            d["claw_element"],
            scene_problem(
                "task7", {"posc": ("roof1",), "posm": ("cube1",)}, (on("roof1", "cube1"),)
            ),
            steps("claw_move roof1 posc cube1"),
        ),
        Task(
            "build a house",
            d["house"],
            scene_problem(
                "task8",
                {"posa": ("cube1",), "posb": ("base1",), "posc": ("roof1",)},
                (on("cube1", "base1"), on("roof1", "cube1")),
            ),
            steps("move cube1 posa base1", "claw_move roof1 posc cube1"),
        ),
    )


def write_files(folder: Path, task: Task, plan: bool = False) -> list[str]:
    """The task's domain and problem (and plan) as files in ``folder``; their paths."""
    folder.mkdir(parents=True, exist_ok=True)
    paths = [folder / "domain.pddl", folder / "problem.pddl"]
    paths[0].write_text(write_domain(task.domain))
    paths[1].write_text(write_problem(task.problem))
    if plan:
        paths.append(folder / "plan.txt")
        paths[2].write_text("".join(s.to_pddl() + "\n" for s in task.plan))
    return [str(p) for p in paths]
