"""Compile conditional effects away, so the planner's best heuristics can be used.

Fast Downward's iPDB and LM-cut heuristics reject conditional effects. An action whose
conditional effects depend on k atoms becomes 2**k plain actions, one per truth value of
those atoms (each a precondition, read before the step, as the condition is); exactly
one variant applies wherever the original does, with the same effects. Reach gives k = 2
(``reaches_<arm> ?to`` for each of two arms): four variants per taught action.
"""

from __future__ import annotations

import dataclasses
import itertools

from iropro_drake.planning.model import Action, Domain, Literal, literal_key
from iropro_drake.planning.plans import PlanStep
from iropro_drake.world import Atom

MAX_CONDITION_ATOMS = 6  # 64 variants; beyond that the planner takes the effects as they are


def _condition_atoms(action: Action) -> list[Atom]:
    atoms = {c.condition.atom for c in action.conditional_effects}
    return sorted(atoms, key=lambda a: (a.predicate, a.args))


def compilable(domain: Domain) -> bool:
    return all(len(_condition_atoms(a)) <= MAX_CONDITION_ATOMS for a in domain.actions)


def _variants(action: Action, taken: set[str]) -> list[Action]:
    atoms = _condition_atoms(action)
    variants = []
    for index, values in enumerate(itertools.product((True, False), repeat=len(atoms))):
        assumed = [Literal(a, v) for a, v in zip(atoms, values, strict=True)]
        preconditions = set(action.preconditions) | set(assumed)
        if any(Literal(p.atom, not p.positive) in preconditions for p in preconditions):
            continue  # a variant that contradicts the action's own preconditions
        adds, deletes = set(action.add_effects), set(action.del_effects)
        for conditional in action.conditional_effects:
            if conditional.condition in assumed:
                target = adds if conditional.effect.positive else deletes
                target.add(conditional.effect.atom)
        name = f"{action.name}--{index}"
        while name in taken:
            name += "-"
        taken.add(name)
        variants.append(
            dataclasses.replace(
                action,
                name=name,
                preconditions=tuple(sorted(preconditions, key=literal_key)),
                add_effects=tuple(adds),
                del_effects=tuple(deletes - adds),  # as in PDDL, an add wins over a delete
                conditional_effects=(),
            )
        )
    return variants


def without_conditional_effects(domain: Domain) -> tuple[Domain, dict[str, str]]:
    """The equivalent domain with no conditional effects, and each new action's original
    name (actions without conditional effects keep theirs)."""
    taken = {a.name for a in domain.actions}
    actions, original = [], {}
    for action in domain.actions:
        if not action.conditional_effects:
            actions.append(action)
            continue
        for variant in _variants(action, taken):
            actions.append(variant)
            original[variant.name] = action.name
    return dataclasses.replace(domain, actions=tuple(actions)), original


def original_steps(plan: tuple[PlanStep, ...], original: dict[str, str]) -> tuple[PlanStep, ...]:
    return tuple(PlanStep(original.get(s.action, s.action), s.args) for s in plan)
