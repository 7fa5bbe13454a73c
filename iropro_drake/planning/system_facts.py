"""Facts the system adds to the user's planning files (reach, what a gripper holds):
one-argument predicates keyed by arm or gripper, declared when missing."""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Mapping, Sequence

from iropro_drake.planning.model import (
    PDDL_ROOT_TYPE,
    Domain,
    ModelError,
    PredicateSignature,
    TypedName,
    atom,
)
from iropro_drake.world import Atom


def predicate_for(predicates: Mapping[str, str], key: str, what: str) -> str:
    """``predicates[key]``; ModelError naming ``what`` (arm, gripper) and the known keys."""
    try:
        return predicates[key]
    except KeyError:
        known = ", ".join(predicates)
        raise ModelError(f"unknown-{what}", f"unknown {what} {key!r} ({what}s: {known})") from None


def unary_facts(predicates: Mapping[str, str], members: Mapping[str, Iterable[str]],
                what: str) -> frozenset[Atom]:
    """``{key: [name, ...]}`` -> {(predicates[key] name), ...} (names lower-cased)."""
    facts = set()
    for key, names in members.items():
        predicate = predicate_for(predicates, key, what)
        facts.update(atom(predicate, name.lower()) for name in names)
    return frozenset(facts)


def declared(domain: Domain, predicates: Iterable[str], variable: str,
             types: Sequence[str]) -> Domain:
    """The domain with each of ``predicates`` declared over the first of ``types`` it has
    (else PDDL's root type)."""
    missing = [p for p in predicates if p not in domain.predicate_table]
    if not missing:
        return domain
    type_name = next((t for t in types if t in domain.types), PDDL_ROOT_TYPE)
    added = tuple(PredicateSignature(p, (TypedName(variable, type_name),)) for p in missing)
    return dataclasses.replace(domain, predicates=(*domain.predicates, *added))
