"""Which arm reaches which landmark, as PDDL facts the system adds to taught actions.

``(reaches_left ?e)`` / ``(reaches_right ?e)`` are worked out by the robot (inverse
kinematics, per landmark) when a problem is made; the user never edits them. A taught
action needs its arm to reach every landmark its keyframes are anchored on, and a block
it moves takes the reach of what it is put on::

    (:action claw_move :parameters (?obj - obj ?from - element ?to - element)
      :precondition (and ... (reaches_left ?from) (reaches_left ?to))
      :effect (and ... (on ?obj ?to)
                   (when (reaches_left ?to) (reaches_left ?obj))
                   (when (not (reaches_left ?to)) (not (reaches_left ?obj))) ...))

``with_reach`` adds all of it, ``without_reach`` strips it again (what the user sees).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Mapping

from iropro_drake.planning.model import Action, ConditionalEffect, Domain, Literal, atom
from iropro_drake.planning.system_facts import declared, predicate_for, unary_facts
from iropro_drake.vocabulary import ELEMENT_TYPE
from iropro_drake.world import Atom

REACH_PREDICATES = {"left": "reaches_left", "right": "reaches_right"}
ARM_OF_PREDICATE = {predicate: arm for arm, predicate in REACH_PREDICATES.items()}


def is_reach(predicate: str) -> bool:
    return predicate in ARM_OF_PREDICATE


def reach_facts(reach: Mapping[str, Iterable[str]]) -> frozenset[Atom]:
    """``{"left": ["posb", "posc"], ...}`` -> {(reaches_left posb), (reaches_left posc), ...}."""
    return unary_facts(REACH_PREDICATES, reach, "arm")


def _predicate(arm: str) -> str:
    return predicate_for(REACH_PREDICATES, arm, "arm")


def _declared(domain: Domain) -> Domain:
    """The domain with both reach predicates declared (over ELEMENT where it exists)."""
    return declared(domain, REACH_PREDICATES.values(), "?e", (ELEMENT_TYPE,))


def _reach_effects(action: Action) -> set[ConditionalEffect]:
    """For each add effect (on ?x ?y) and each arm: ?x takes ?y's reach."""
    effects = set()
    for added in action.add_effects:
        if added.predicate != "on" or len(added.args) != 2:
            continue
        top, below = added.args
        for predicate in REACH_PREDICATES.values():
            for positive in (True, False):
                effects.add(
                    ConditionalEffect(
                        Literal(atom(predicate, below), positive),
                        Literal(atom(predicate, top), positive),
                    )
                )
    return effects


def with_reach(
    domain: Domain,
    arms: Mapping[str, str],
    anchored: Mapping[str, Iterable[str]],
) -> Domain:
    """Add reach to the actions named in ``arms`` (action -> arm): preconditions
    ``(reaches_<arm> ?p)`` for each parameter in ``anchored[action]`` (names with or
    without ``?``) and the conditional effects that pass reach on to a moved block.
    Applying it twice gives the same domain. ModelError for an unknown action, arm or
    parameter."""
    domain = _declared(domain)
    for name, arm in sorted(arms.items()):
        action = domain.action(name)
        predicate = _predicate(arm)
        needed = set()
        for parameter in anchored.get(name, ()):
            variable = action.parameter(parameter).name
            needed.add(Literal(atom(predicate, variable)))
        new = dataclasses.replace(
            action,
            preconditions=(*action.preconditions, *needed),
            conditional_effects=(*action.conditional_effects, *_reach_effects(action)),
        )
        domain.check_action(new)
        domain = domain.replace_action(name, new)
    return domain


def _mentions_reach(literal: Literal) -> bool:
    return is_reach(literal.atom.predicate)


def without_reach(domain: Domain) -> Domain:
    """The domain with every reach precondition and effect removed (the predicates stay
    declared: the partial domain declares them)."""
    actions = []
    for action in domain.actions:
        actions.append(
            dataclasses.replace(
                action,
                preconditions=tuple(p for p in action.preconditions if not _mentions_reach(p)),
                add_effects=tuple(a for a in action.add_effects if not is_reach(a.predicate)),
                del_effects=tuple(a for a in action.del_effects if not is_reach(a.predicate)),
                conditional_effects=tuple(
                    c
                    for c in action.conditional_effects
                    if not (_mentions_reach(c.condition) or _mentions_reach(c.effect))
                ),
            )
        )
    return dataclasses.replace(domain, actions=tuple(actions))
