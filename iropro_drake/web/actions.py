"""Taught actions as the GUI stores them, and their symbolic side (planning core only).

An action document (a plain JSON dict) holds the PDDL model and what executes it::

    {"format": "iropro-taught-action/1", "name": "move", "arm": "right",
     "model": {"parameters": [{"name": "?obj", "type": "cube"}, ...],
               "preconditions": ["(clear ?to)", "(on ?obj ?from)"],
               "add_effects": [...], "del_effects": [...]},
     "program": {...keyframe program JSON...} | null, "roles": {"?obj": "obj1", ...}}

(the JSON of ``workcell.TaughtAction``; ``program`` is null for an action imported from
a plain PDDL file, which can be planned with but not executed).

``domain_of`` builds the planning Domain of a set of documents over a base (types and
predicates); ``apply_edit`` runs one of the edit rules of ``planning.edits`` and returns
the new document or raises ``EditRejected`` with the rule's plain message; ``sentence``
says a condition in words ("CUBE (obj) is on POSITION (from)").
"""

from __future__ import annotations

import dataclasses
import json
import re
from typing import Any

from iropro_drake.errors import UserInputError
from iropro_drake.planning import edits
from iropro_drake.planning.model import (
    PDDL_ROOT_TYPE,
    Action,
    Domain,
    Literal,
    ModelError,
    Problem,
    TypedName,
    display_type,
    is_variable,
)
from iropro_drake.planning.pddl_io import parse_domain, write_domain
from iropro_drake.planning.problems import load_partial_domain, problem_from_world
from iropro_drake.planning.words import say, say_object
from iropro_drake.world import WorldState

# ----------------------------------------------------------------------- documents


def base_pddl() -> str:
    """The partial iRoPro domain (types + predicates perception reports)."""
    return write_domain(load_partial_domain())


def base_domain(text: str) -> Domain:
    return parse_domain(text, source="domain base")


def action_of(doc: dict[str, Any]) -> Action:
    """The planning Action of a document (its program id is its name)."""
    try:
        model = doc["model"]
        return Action(
            name=doc["name"],
            parameters=tuple(TypedName(p["name"], p["type"]) for p in model["parameters"]),
            preconditions=tuple(edits.parse_literal(t) for t in model["preconditions"]),
            add_effects=tuple(edits.parse_literal(t).atom for t in model["add_effects"]),
            del_effects=tuple(edits.parse_literal(t).atom for t in model["del_effects"]),
            program_id=doc["name"],
        )
    except ModelError as error:
        raise UserInputError(f"action {doc.get('name')!r}: {error}") from None
    except (KeyError, TypeError) as error:
        raise UserInputError(f"action document: missing or bad field {error}") from None


def document_of(action: Action, *, arm: str, program=None, roles=None) -> dict[str, Any]:
    return {
        "format": "iropro-taught-action/1",
        "name": action.name,
        "arm": arm,
        "model": {
            "parameters": [{"name": p.name, "type": p.type} for p in action.parameters],
            "preconditions": [lit.to_pddl() for lit in action.preconditions],
            "add_effects": [a.to_pddl() for a in action.add_effects],
            "del_effects": [a.to_pddl() for a in action.del_effects],
        },
        "program": program,
        "roles": dict(roles or {}),
    }


def with_action(doc: dict[str, Any], action: Action) -> dict[str, Any]:
    return document_of(action, arm=doc["arm"], program=doc.get("program"), roles=doc.get("roles"))


def domain_of(base_text: str, docs: list[dict[str, Any]]) -> Domain:
    base = base_domain(base_text)
    try:
        return dataclasses.replace(base, actions=tuple(action_of(d) for d in docs))
    except ModelError as error:
        raise UserInputError(f"domain: {error}") from None


def signature(doc: dict[str, Any]) -> str:
    """``move(CUBE, POSITION, POSITION)``."""
    types = ", ".join(display_type(p["type"]) for p in doc["model"]["parameters"])
    return f"{doc['name']}({types})"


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


def conditions(doc: dict[str, Any]) -> dict[str, list[dict[str, Any]]]:
    """The model as rows: each with its PDDL, whether it is negated and its sentence."""
    action = action_of(doc)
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


# ----------------------------------------------------------------------- edits

EDIT_OPS = (
    "add_precondition",
    "remove_precondition",
    "negate_precondition",
    "add_effect",
    "remove_effect",
    "set_type",
    "rename",
)


def apply_edit(domain: Domain, doc: dict[str, Any], op: str, **fields) -> tuple[dict, str]:
    """The document after one edit and a note saying what changed (for the history)."""
    name = doc["name"]
    literal = fields.get("literal") or ""
    positive = fields.get("positive", True)
    match op:
        case "add_precondition":
            new = edits.add_precondition(domain, name, literal)
            note = f"added condition {literal}"
        case "remove_precondition":
            new = edits.remove_precondition(domain, name, literal)
            note = f"removed condition {literal}"
        case "negate_precondition":
            old = edits.parse_literal(literal)
            flipped = Literal(old.atom, not old.positive)
            new = edits.remove_precondition(domain, name, old)
            new = edits.add_precondition(new, name, flipped)
            note = f"negated {literal}"
        case "add_effect":
            new = edits.add_effect(domain, name, literal, positive)
            note = f"added effect {literal if positive else f'(not {literal})'}"
        case "remove_effect":
            new = edits.remove_effect(domain, name, literal, positive)
            note = f"removed effect {literal if positive else f'(not {literal})'}"
        case "set_type":
            new = set_parameter_type(domain, name, fields.get("parameter") or "", fields["type"])
            note = f"{fields.get('parameter')} is now {display_type(fields['type'])}"
        case "rename":
            new = edits.rename_action(domain, name, fields.get("name") or "")
            note = f"renamed to {fields.get('name')}"
        case _:
            raise UserInputError(f"op: unknown edit {op!r} (one of {', '.join(EDIT_OPS)})")
    changed = new.action(fields["name"].strip().lower()) if op == "rename" else new.action(name)
    return with_action(doc, changed), note


def set_parameter_type(domain: Domain, action_name: str, parameter: str, new_type: str) -> Domain:
    """Any declared type for a parameter, checked by the edit rules (widening uses
    ``generalise_parameter``; narrowing back is allowed when the conditions still fit)."""
    action = domain.action(action_name)
    try:
        param = action.parameter(parameter.lower())
    except ModelError as error:
        raise edits.EditRejected(error.code, f"parameter: {error}") from None
    type_name = "obj" if new_type.lower() == "object" else new_type.lower()
    if type_name not in domain.types or type_name == PDDL_ROOT_TYPE:
        known = ", ".join(t["label"] for t in type_choices(domain))
        raise edits.EditRejected(
            "unknown-type", f"type: unknown type {new_type.upper()} (known: {known})"
        )
    if domain.types.is_subtype(param.type, type_name) and type_name != param.type:
        return edits.generalise_parameter(domain, action_name, param.name, type_name)
    params = tuple(
        dataclasses.replace(p, type=type_name) if p.name == param.name else p
        for p in action.parameters
    )
    new = dataclasses.replace(action, parameters=params)
    edits.check_action(domain, new)
    return domain.replace_action(action.name, new)


def check_new_action(domain: Domain, doc: dict[str, Any]) -> Domain:
    """The domain with a new action, or EditRejected saying why it cannot be added."""
    return edits.add_action(domain, action_of(doc))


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


# ----------------------------------------------------------------------- programs


def edit_program(doc: dict[str, Any], op: str, index: int, to: int | None, anchor: str | None):
    """The document with one keyframe-program step deleted, moved or re-anchored."""
    program = doc.get("program")
    if not program:
        raise UserInputError("program: this action has no taught motion (it was imported)")
    from iropro_drake.teaching.program import Program, edited

    real = edited(Program.model_validate(program), op, index, to, anchor)
    return {**doc, "program": json.loads(real.model_dump_json())}
