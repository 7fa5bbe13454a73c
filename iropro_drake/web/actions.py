"""The GUI's side of taught actions and problems (planning core only): the library of a
stored domain, conditions in plain words, the type choices, and problems from stored rows.

A stored action is a ``teaching.TaughtAction`` (its JSON is what the store keeps); every
edit goes through ``teaching.ActionLibrary``. ``library_of`` builds the library of a
domain from its base (types and predicates, as PDDL) and its actions; ``sentence`` says a
condition in words ("CUBE (obj) is on POSITION (from)").
"""

from __future__ import annotations

import json
import re
from collections.abc import Iterable
from typing import Any

from iropro_drake.errors import UserInputError
from iropro_drake.planning import edits
from iropro_drake.planning.model import (
    PDDL_ROOT_TYPE,
    Domain,
    Literal,
    ModelError,
    Problem,
    display_type,
    is_variable,
)
from iropro_drake.planning.pddl_io import parse_domain, write_domain
from iropro_drake.planning.problems import load_partial_domain, problem_from_world
from iropro_drake.planning.words import say, say_object
from iropro_drake.teaching.library import ActionLibrary
from iropro_drake.teaching.taught import TaughtAction
from iropro_drake.world import WorldState

# ----------------------------------------------------------------------- the library


def base_pddl() -> str:
    """The partial iRoPro domain (types + predicates perception reports)."""
    return write_domain(load_partial_domain())


def library_of(base_text: str, actions: Iterable[TaughtAction]) -> ActionLibrary:
    """The library of a stored domain: its actions over its base."""
    return ActionLibrary.over(parse_domain(base_text, source="domain base"), actions)


# ----------------------------------------------------------------------- plain words


def term_words(term: str, types: dict[str, str]) -> str:
    if is_variable(term):
        return f"{display_type(types.get(term, PDDL_ROOT_TYPE))} ({term[1:]})"
    return say_object(term)


# A parameter as ``planning.words.say`` writes it (unchanged, e.g. ``?obj``).
_VARIABLE = re.compile(r"\?[^\s(),]+")


def sentence(literal: Literal, types: dict[str, str] | None = None) -> str:
    """A condition in plain words: "CUBE (obj) is on POSITION (from)" (the planner's
    ``say``, each parameter named by its type)."""
    types = types or {}
    return _VARIABLE.sub(lambda m: term_words(m.group(), types), say(literal))


def conditions(taught: TaughtAction) -> dict[str, list[dict[str, Any]]]:
    """The model as rows: each with its PDDL, whether it is negated and its sentence."""
    action = taught.action()
    types = action.parameter_types()

    def row(literal: Literal) -> dict[str, Any]:
        return {
            "pddl": literal.to_pddl(),
            "positive": literal.positive,
            "text": sentence(literal, types),
        }

    def no_longer(a) -> dict[str, Any]:
        return {**row(Literal(a, False)), "text": "no longer: " + sentence(Literal(a), types)}

    return {
        "preconditions": [row(p) for p in action.preconditions],
        "add_effects": [row(Literal(a)) for a in action.add_effects],
        "del_effects": [no_longer(a) for a in action.del_effects],
    }


def type_choices(domain: Domain) -> list[dict[str, str]]:
    """Declared types (not PDDL's root), each with its parent, in hierarchy order."""
    table = dict(domain.types.parents)
    order = sorted(table, key=lambda t: (len(domain.types.ancestors(t)), t))
    return [{"name": t, "label": display_type(t), "parent": display_type(table[t])} for t in order]


# ----------------------------------------------------------------------- problems


def world_json(world: WorldState) -> dict[str, Any]:
    return json.loads(world.model_dump_json())


def world_of(data: dict[str, Any]) -> WorldState:
    return WorldState.model_validate(data)


def problem_of(domain: Domain, row: dict[str, Any]) -> Problem:
    goals = tuple(parse_goal(g) for g in row["goals"])
    return problem_from_world(world_of(row["world"]), goals, domain=domain, name=row["name"])


def parse_goal(text: str) -> Literal:
    try:
        return edits.parse_literal(text)
    except edits.EditRejected as error:
        raise UserInputError(f"goals: {error}") from None


def check_goals(domain: Domain, world: WorldState, goals: list[str]) -> list[Literal]:
    """Goals that name known predicates and objects with fitting types, or UserInputError."""
    literals = [parse_goal(g) for g in goals]
    terms = {**domain.constant_types, **{lm.name: lm.type for lm in world.landmarks}}
    for literal in literals:
        try:
            domain.check_atom(literal.atom, terms, "goal")
        except ModelError as error:
            raise UserInputError(f"goals: {error}") from None
    return literals


def check_atoms(domain: Domain, world: WorldState) -> None:
    terms = {**domain.constant_types, **{lm.name: lm.type for lm in world.landmarks}}
    for a in world.atoms:
        try:
            domain.check_atom(a, terms, "initial state")
        except ModelError as error:
            raise UserInputError(f"atoms: {error}") from None
