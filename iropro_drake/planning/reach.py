"""Which arm reaches which landmark, as PDDL facts the system adds to taught actions.

``(reaches_<arm> ?e)`` (one predicate per arm of the robot) are
worked out by the robot (inverse
kinematics, per landmark) when a problem is made; the user never edits them. A taught
action needs its arm to reach every landmark its keyframes are anchored on, and a block
it moves takes the reach of what it is put on::

    (:action claw_move :parameters (?obj - obj ?from - element ?to - element)
      :precondition (and ... (reaches_a ?from) (reaches_a ?to))
      :effect (and ... (on ?obj ?to)
                   (when (reaches_a ?to) (reaches_a ?obj))
                   (when (not (reaches_a ?to)) (not (reaches_a ?obj))) ...))

``with_reach`` adds all of it, ``without_reach`` strips it again (what the user sees).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Mapping

from iropro_drake.planning.model import Action, ConditionalEffect, Domain, Literal, atom
from iropro_drake.planning.system_facts import declared, predicate_for, unary_facts
from iropro_drake.robots import gripper_of_arm, robot
from iropro_drake.vocabulary import ELEMENT_TYPE
from iropro_drake.world import Atom

REACH_PREFIX = "reaches_"


def reach_predicates(arms: Iterable[str] | None = None) -> dict[str, str]:
    """arm -> its reach predicate, for ``arms`` (default: every robot's arms)."""
    arms = gripper_of_arm() if arms is None else arms
    return {arm: REACH_PREFIX + arm for arm in arms}


def default_reach_predicates() -> dict[str, str]:
    """The default robot's reach predicates (the ones the partial domain declares)."""
    return reach_predicates(robot().arm_names)


def arm_of(predicate: str) -> str:
    """The arm a reach predicate is about (``reaches_a`` -> ``a``)."""
    return predicate.removeprefix(REACH_PREFIX)


def is_reach(predicate: str) -> bool:
    return predicate.startswith(REACH_PREFIX) and arm_of(predicate) in gripper_of_arm()


def reach_facts(reach: Mapping[str, Iterable[str]]) -> frozenset[Atom]:
    """``{"a": ["posb", "posc"], ...}`` -> {(reaches_a posb), (reaches_a posc), ...}."""
    return unary_facts(reach_predicates(), reach, "arm")


def _predicate(arm: str) -> str:
    return predicate_for(reach_predicates(), arm, "arm")


def _declared(domain: Domain, arms: Iterable[str]) -> Domain:
    """The domain with the arms' reach predicates declared (over ELEMENT where it
    exists)."""
    return declared(domain, reach_predicates(arms).values(), "?e", (ELEMENT_TYPE,))


def _declared_reach(domain: Domain) -> list[str]:
    return sorted(p for p in domain.predicate_table if is_reach(p))


def _reach_effects(action: Action, predicates: Iterable[str]) -> set[ConditionalEffect]:
    """For each add effect (on ?x ?y) and each arm's reach predicate: ?x takes ?y's."""
    effects = set()
    for added in action.add_effects:
        if added.predicate != "on" or len(added.args) != 2:
            continue
        top, below = added.args
        for predicate in predicates:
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
    domain = _declared(domain, arms.values())
    declared_reach = _declared_reach(domain)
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
            conditional_effects=(*action.conditional_effects,
                                 *_reach_effects(action, declared_reach)),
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
