"""Edits a user makes to a taught action, each checked before it is accepted.

Every edit returns a new Domain or raises ``EditRejected`` (a ``UserInputError``) whose
``code`` names the rule and whose message says, in plain words, what is wrong. Besides
structure (arity, known predicates and variables, fitting types) the seed system's
sanity rules apply to the blocks-world predicates ``on`` and ``clear``: a position is
never on something, nothing is on itself, no literal twice, one thing per support, one
support per thing, and nothing is clear while something is on it.
"""

from __future__ import annotations

import dataclasses
import re
from collections import defaultdict

from iropro_drake.errors import UserInputError
from iropro_drake.planning.model import (
    PDDL_ROOT_TYPE,
    Action,
    Domain,
    Literal,
    ModelError,
    TypeHierarchy,
    atom,
    check_name,
    display_type,
)
from iropro_drake.planning.reach import is_reach
from iropro_drake.vocabulary import OBJECT_TYPE, POSITION_TYPE
from iropro_drake.world import Atom


class EditRejected(UserInputError):
    """An edit that would make the action wrong; ``code`` names the rule."""

    def __init__(self, code: str, message: str):
        super().__init__(message)
        self.code = code


def parse_literal(text: str) -> Literal:
    """``(on ?obj ?to)`` or ``(not (clear ?to))`` -> Literal."""
    stripped = text.strip().lower()
    negative = re.fullmatch(r"\(\s*not\s+(\(.*\))\s*\)", stripped)
    body = negative.group(1) if negative else stripped
    match = re.fullmatch(r"\(\s*([^\s()]+)((?:\s+[^\s()]+)*)\s*\)", body)
    if not match:
        raise EditRejected("bad-literal", f"cannot read {text!r}: write it like (on ?obj ?to)")
    return Literal(atom(match.group(1), *match.group(2).split()), negative is None)


def _as_literal(value: Literal | str) -> Literal:
    return _not_reach(parse_literal(value) if isinstance(value, str) else value)


def _as_atom(value: Atom | str) -> Atom:
    if isinstance(value, Atom):
        return _not_reach(Literal(value)).atom
    literal = _not_reach(parse_literal(value))
    if not literal.positive:
        raise EditRejected("bad-literal", f"write the effect without 'not': {value!r}")
    return literal.atom


def _not_reach(literal: Literal) -> Literal:
    """Reach facts belong to the system: a user edit may neither add nor remove them."""
    if is_reach(literal.atom.predicate):
        raise EditRejected(
            "system-fact", "reach is worked out by the robot for each landmark; it cannot be edited"
        )
    return literal


def _term(term: str) -> str:
    return term if term.startswith("?") else term.upper()


def _on_pairs(atoms) -> list[tuple[str, str]]:
    return [tuple(a.args) for a in atoms if a.predicate == "on" and len(a.args) == 2]


def state_problems(atoms: set[Atom], when: str, show=_term) -> list[tuple[str, str]]:
    """Sanity of a set of atoms that hold together (before or after an action, or a goal);
    ``show`` turns a term into the words used for it."""
    found = []
    supports: dict[str, set[str]] = defaultdict(set)
    carried: dict[str, set[str]] = defaultdict(set)
    for top, below in _on_pairs(atoms):
        supports[below].add(top)
        carried[top].add(below)
    for below, tops in sorted(supports.items()):
        if len(tops) > 1:
            names = " and ".join(show(t) for t in sorted(tops))
            found.append(("two-on-one", f"{when}, {names} would both be on {show(below)}"))
    for top, belows in sorted(carried.items()):
        if len(belows) > 1:
            names = " and ".join(show(b) for b in sorted(belows))
            found.append(("one-on-two", f"{when}, {show(top)} would be on both {names}"))
    for a in sorted(atoms, key=lambda a: a.args):
        if a.predicate == "clear" and len(a.args) == 1 and supports.get(a.args[0]):
            top = sorted(supports[a.args[0]])[0]
            found.append(
                (
                    "clear-but-covered",
                    f"{when}, {show(a.args[0])} would be clear while {show(top)} is on it",
                )
            )
    return found


def sanity_problems(domain: Domain, action: Action) -> list[tuple[str, str]]:
    """The seed system's rules, as (code, message) pairs; empty when the action is sane."""
    found = []
    types = action.parameter_types() | dict(domain.constant_types)

    def is_position(term):
        return (
            POSITION_TYPE in domain.types
            and term in types
            and domain.types.is_subtype(types[term], POSITION_TYPE)
        )

    for where, literal in action.literals():
        if literal.atom.predicate != "on" or len(literal.atom.args) != 2:
            continue
        top, below = literal.atom.args
        if is_position(top):
            found.append(
                (
                    "position-on-something",
                    f"{where} {literal}: {_term(top)} is a position, and a position "
                    "cannot be on anything",
                )
            )
        if top == below:
            found.append(("on-itself", f"{where} {literal}: nothing can be on itself"))
    positive = {lit.atom for lit in action.preconditions if lit.positive}
    negative = {lit.atom for lit in action.preconditions if not lit.positive}
    for a in sorted(positive & negative, key=lambda a: (a.predicate, a.args)):
        found.append(("contradiction", f"the preconditions ask for both {a} and (not {a})"))
    both = set(action.add_effects) & set(action.del_effects)
    for a in sorted(both, key=lambda a: (a.predicate, a.args)):
        found.append(("contradiction", f"the effects both add and delete {a}"))
    found += state_problems(positive, "before the action")
    after = (positive - set(action.del_effects)) | set(action.add_effects)
    found += state_problems(after, "after the action")
    return found


def check_action(domain: Domain, action: Action) -> Action:
    """Raise EditRejected unless ``action`` fits ``domain`` and passes the sanity rules."""
    try:
        domain.check_action(action)
    except ModelError as error:
        raise EditRejected(error.code, str(error)) from None
    problems = sanity_problems(domain, action)
    if problems:
        code, message = problems[0]
        raise EditRejected(code, f"action {action.name}: {message}")
    return action


def _action(domain: Domain, name: str) -> Action:
    try:
        return domain.action(name.lower())
    except ModelError as error:
        raise EditRejected(error.code, str(error)) from None


def _replace(domain: Domain, old: Action, new: Action) -> Domain:
    check_action(domain, new)
    return domain.replace_action(old.name, new)


def add_action(domain: Domain, action: Action) -> Domain:
    if any(a.name == action.name for a in domain.actions):
        raise EditRejected("duplicate-action", f"there is already an action called {action.name}")
    return domain.with_action(check_action(domain, action))


def remove_action(domain: Domain, name: str) -> Domain:
    return domain.replace_action(_action(domain, name).name, None)


def generalise_parameter(domain: Domain, action_name: str, parameter: str, new_type: str) -> Domain:
    """Widen a parameter's type to one of its ancestors (BASE -> OBJECT -> ELEMENT)."""
    action = _action(domain, action_name)
    try:
        param = action.parameter(parameter.lower())
        new_type = domain.types.require(_type_name(new_type))
        if new_type == PDDL_ROOT_TYPE:
            raise ModelError("not-more-general", "choose a declared type, not PDDL's root")
    except ModelError as error:
        raise EditRejected(error.code, str(error)) from None
    if new_type == param.type or not domain.types.is_subtype(param.type, new_type):
        parents = [display_type(t) for t in domain.types.ancestors(param.type)[1:-1]]
        raise EditRejected(
            "not-more-general",
            f"{display_type(new_type)} is not more general than {display_type(param.type)}; "
            f"choose one of: {', '.join(parents)}",
        )
    params = tuple(
        dataclasses.replace(p, type=new_type) if p.name == param.name else p
        for p in action.parameters
    )
    return _replace(domain, action, dataclasses.replace(action, parameters=params))


def add_types(domain: Domain, parents: dict[str, str]) -> Domain:
    """Declare the types of ``parents`` (child -> parent) the domain lacks, e.g. the types
    perception knows (``types.yaml``); a type already declared must keep its parent."""
    table = dict(domain.types.parents)
    for child, parent in parents.items():
        child, parent = _type_name(child), _type_name(parent)
        if child in table and table[child] != parent:
            raise EditRejected(
                "type-clash",
                f"{display_type(child)} is already a kind of {display_type(table[child])}, "
                f"not {display_type(parent)}",
            )
        table[child] = parent
    try:
        types = TypeHierarchy.of(table)
    except ModelError as error:
        raise EditRejected(error.code, str(error)) from None
    return dataclasses.replace(domain, types=types)


def _type_name(shown: str) -> str:
    """Accept the name users see (OBJECT) or the PDDL name (obj)."""
    lowered = shown.lower()
    return OBJECT_TYPE if lowered == "object" else lowered


def add_precondition(domain: Domain, action_name: str, literal: Literal | str) -> Domain:
    action = _action(domain, action_name)
    literal = _as_literal(literal)
    if literal in action.preconditions:
        raise EditRejected("duplicate", f"{literal} is already a precondition of {action.name}")
    new = dataclasses.replace(action, preconditions=(*action.preconditions, literal))
    return _replace(domain, action, new)


def remove_precondition(domain: Domain, action_name: str, literal: Literal | str) -> Domain:
    action = _action(domain, action_name)
    literal = _as_literal(literal)
    if literal not in action.preconditions:
        raise EditRejected("not-found", f"{literal} is not a precondition of {action.name}")
    kept = tuple(p for p in action.preconditions if p != literal)
    return _replace(domain, action, dataclasses.replace(action, preconditions=kept))


def negate_precondition(domain: Domain, action_name: str, literal: Literal | str) -> Domain:
    """Turn a precondition into its opposite: ``(clear ?to)`` <-> ``(not (clear ?to))``."""
    old = _as_literal(literal)
    flipped = Literal(old.atom, not old.positive)
    return add_precondition(remove_precondition(domain, action_name, old), action_name, flipped)


def set_parameter_type(domain: Domain, action_name: str, parameter: str, new_type: str) -> Domain:
    """Any declared type for a parameter: widening is ``generalise_parameter``; another
    type (e.g. narrowing back) is allowed when the conditions still fit it."""
    action = _action(domain, action_name)
    try:
        param = action.parameter(parameter.lower())
    except ModelError as error:
        raise EditRejected(error.code, f"parameter: {error}") from None
    type_name = _type_name(new_type)
    if type_name not in domain.types or type_name == PDDL_ROOT_TYPE:
        known = ", ".join(display_type(t) for t in sorted(dict(domain.types.parents)))
        raise EditRejected(
            "unknown-type", f"type: unknown type {new_type.upper()} (known: {known})"
        )
    if domain.types.is_subtype(param.type, type_name) and type_name != param.type:
        return generalise_parameter(domain, action_name, param.name, type_name)
    params = tuple(
        dataclasses.replace(p, type=type_name) if p.name == param.name else p
        for p in action.parameters
    )
    return _replace(domain, action, dataclasses.replace(action, parameters=params))


def _effect_list(domain: Domain, action_name: str, effect: Atom | str, positive: bool):
    """The action, the effect as an Atom, and the name and value of the list it belongs in."""
    action = _action(domain, action_name)
    field = "add_effects" if positive else "del_effects"
    return action, _as_atom(effect), field, getattr(action, field)


def add_effect(
    domain: Domain, action_name: str, effect: Atom | str, positive: bool = True
) -> Domain:
    action, effect, field, current = _effect_list(domain, action_name, effect, positive)
    if effect in current:
        kind = "an effect" if positive else "a negative effect"
        raise EditRejected("duplicate", f"{effect} is already {kind} of {action.name}")
    new = dataclasses.replace(action, **{field: (*current, effect)})
    return _replace(domain, action, new)


def remove_effect(
    domain: Domain, action_name: str, effect: Atom | str, positive: bool = True
) -> Domain:
    action, effect, field, current = _effect_list(domain, action_name, effect, positive)
    if effect not in current:
        raise EditRejected("not-found", f"{effect} is not an effect of {action.name}")
    new = dataclasses.replace(action, **{field: tuple(e for e in current if e != effect)})
    return _replace(domain, action, new)


def _new_name(domain: Domain, name: str) -> str:
    name = name.strip().lower()
    try:
        check_name(name, "action")
    except ModelError as error:
        raise EditRejected(error.code, str(error)) from None
    if any(a.name == name for a in domain.actions):
        raise EditRejected("duplicate-action", f"there is already an action called {name}")
    return name


def copy_action(domain: Domain, action_name: str, new_name: str) -> Domain:
    """Add a copy of an action under a new name (same keyframe program)."""
    action = _action(domain, action_name)
    return domain.with_action(dataclasses.replace(action, name=_new_name(domain, new_name)))


def rename_action(domain: Domain, action_name: str, new_name: str) -> Domain:
    action = _action(domain, action_name)
    renamed = dataclasses.replace(action, name=_new_name(domain, new_name))
    return domain.replace_action(action.name, renamed)


def attach_program(domain: Domain, action_name: str, program_id: str | None) -> Domain:
    """Record which keyframe program executes an action."""
    action = _action(domain, action_name)
    return domain.replace_action(action.name, dataclasses.replace(action, program_id=program_id))
