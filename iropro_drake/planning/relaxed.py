"""Grounding a problem's actions and the delete relaxation, for the review's checks."""

from __future__ import annotations

import itertools
from collections.abc import Iterable

from iropro_drake.planning.model import Action, Domain, Problem, TypedName, is_variable
from iropro_drake.world import Atom

MAX_GROUND_ACTIONS = 50_000  # relaxed analysis is skipped beyond this


class Grounding:
    """Objects by type and the ground actions of a problem (type-correct bindings)."""

    def __init__(self, domain: Domain, problem: Problem):
        self.domain = domain
        self.types = {**domain.constant_types, **problem.object_types}
        self.known = {name for name, t in self.types.items() if t in domain.types}

    def fits(self, obj: str, type_name: str) -> bool:
        return obj in self.known and self.domain.types.is_subtype(self.types[obj], type_name)

    def candidates(self, param: TypedName) -> list[str]:
        return sorted(o for o in self.known if self.fits(o, param.type))

    def count(self, action: Action) -> int:
        total = 1
        for p in action.parameters:
            total *= len(self.candidates(p))
        return total

    def total(self) -> int:
        return sum(self.count(a) for a in self.domain.actions)

    def bindings(self, action: Action):
        names = [p.name for p in action.parameters]
        for values in itertools.product(*(self.candidates(p) for p in action.parameters)):
            yield dict(zip(names, values, strict=True))


def relaxed_rules(action: Action) -> list[tuple[list[Atom], list[Atom]]]:
    """(positive preconditions, adds) of an action under the delete relaxation: its plain
    adds, and each conditional add with a positive condition as one more precondition
    (negative conditions and preconditions count as satisfiable)."""
    positive = [lit.atom for lit in action.preconditions if lit.positive]
    rules = [(positive, list(action.add_effects))]
    for conditional in action.conditional_effects:
        if conditional.effect.positive:
            condition = [conditional.condition.atom] if conditional.condition.positive else []
            rules.append((positive + condition, [conditional.effect.atom]))
    return rules


def relaxed_reachable(
    grounding: Grounding, init: Iterable[Atom], actions: Iterable[Action]
) -> frozenset[Atom]:
    """Facts reachable when delete effects (and negative preconditions) are ignored."""
    reached = reachable_facts(ground_rules(grounding, actions), {fact(a) for a in init})
    return frozenset(Atom(predicate=f[0], args=f[1:]) for f in reached)


def unify(effect: Atom, goal: Atom, action: Action, grounding: Grounding):
    """None if the effect can produce the goal, else (parameter index, object) blocking it."""
    types = action.parameter_types()
    binding: dict[str, str] = {}
    for term, obj in zip(effect.args, goal.args, strict=True):
        if not is_variable(term):
            if term != obj:
                return (-1, obj)
            continue
        if binding.setdefault(term, obj) != obj:
            return (-1, obj)
        if not grounding.fits(obj, types[term]):
            index = [p.name for p in action.parameters].index(term)
            return (index, obj)
    return None


Fact = tuple[str, ...]  # (predicate, *args): cheaper than an Atom in the inner loops


def fact(a: Atom) -> Fact:
    return (a.predicate, *a.args)


def ground_rules(grounding: Grounding, actions: Iterable[Action]) -> list[tuple[tuple, tuple]]:
    """Every ground relaxed rule (preconditions, adds) of ``actions``, as Facts."""
    rules = []
    for action in actions:
        lifted = [
            ([fact(a) for a in pre], [fact(a) for a in add]) for pre, add in relaxed_rules(action)
        ]
        for binding in grounding.bindings(action):
            for pre, add in lifted:
                rules.append(
                    (
                        tuple((p[0], *(binding.get(t, t) for t in p[1:])) for p in pre),
                        tuple((a[0], *(binding.get(t, t) for t in a[1:])) for a in add),
                    )
                )
    return rules


def reachable_facts(rules: list[tuple[tuple, tuple]], init: Iterable[Fact]) -> set[Fact]:
    """Facts reachable under the delete relaxation: each rule counts its preconditions
    not yet reached and fires at zero (linear in the size of the rules)."""
    reached = set(init)
    waiting_on: dict[Fact, list[int]] = {}
    missing = []
    queue = []
    for index, (pre, add) in enumerate(rules):
        needed = set(pre) - reached
        missing.append(len(needed))
        for p in needed:
            waiting_on.setdefault(p, []).append(index)
        if not needed:
            queue.extend(a for a in add if a not in reached)
            reached.update(add)
    while queue:
        for index in waiting_on.pop(queue.pop(), ()):
            missing[index] -= 1
            if missing[index] == 0:
                new = [a for a in rules[index][1] if a not in reached]
                reached.update(new)
                queue.extend(new)
    return reached


def reaches_all(rules: list[tuple[tuple, tuple]], init: Iterable[Fact], goals: Iterable[Fact]):
    """Whether every goal is reachable under the delete relaxation."""
    reached = reachable_facts(rules, init)
    return all(g in reached for g in goals)
