"""What each gripper can hold, as PDDL facts the system adds to taught actions.

``(claw_can_hold ?o)`` / ``(suction_can_hold ?o)`` come from the gripper's geometry and
the block models (``iropro_drake.knowledge.grippers``), like reach from IK: added to the problem
for each object, never edited by the user. A taught action needs its arm's gripper to
hold every block it moves (the first argument of each ``on`` it adds)::

    (:action move :parameters (?obj - obj ?from - element ?to - element)
      :precondition (and ... (suction_can_hold ?obj)) ...)

``with_hold`` adds them, ``without_hold`` strips them again (what the user sees).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Mapping

from iropro_drake.planning.model import Action, Domain, Literal, atom, is_variable
from iropro_drake.planning.system_facts import declared, predicate_for, unary_facts
from iropro_drake.robots import gripper_of_arm
from iropro_drake.vocabulary import ELEMENT_TYPE, OBJECT_TYPE
from iropro_drake.world import Atom

HOLD_PREDICATES = {"claw": "claw_can_hold", "suction": "suction_can_hold"}
GRIPPER_OF_PREDICATE = {predicate: g for g, predicate in HOLD_PREDICATES.items()}


def is_hold(predicate: str) -> bool:
    return predicate in GRIPPER_OF_PREDICATE


def hold_facts(holdable: Mapping[str, Iterable[str]]) -> frozenset[Atom]:
    """``{"claw": ["roof1"], ...}`` -> {(claw_can_hold roof1), ...}."""
    return unary_facts(HOLD_PREDICATES, holdable, "gripper")


def _declared(domain: Domain) -> Domain:
    return declared(domain, HOLD_PREDICATES.values(), "?o", (OBJECT_TYPE, ELEMENT_TYPE))


def moved_parameters(action: Action) -> list[str]:
    """The parameters an action puts somewhere (the first argument of each ``on`` added)."""
    moved = {a.args[0] for a in action.add_effects
             if a.predicate == "on" and len(a.args) == 2 and is_variable(a.args[0])}
    return sorted(moved)


def with_hold(domain: Domain, arms: Mapping[str, str]) -> Domain:
    """Add ``(<gripper>_can_hold ?x)`` to the actions named in ``arms`` (action -> arm)
    for each block they move. Applying it twice gives the same domain."""
    domain = _declared(domain)
    for name, arm in sorted(arms.items()):
        action = domain.action(name)
        predicate = predicate_for(HOLD_PREDICATES, gripper_of_arm().get(arm, arm), "gripper")
        needed = [Literal(atom(predicate, v)) for v in moved_parameters(action)]
        new_pre = tuple(dict.fromkeys((*action.preconditions, *needed)))
        new = dataclasses.replace(action, preconditions=new_pre)
        domain.check_action(new)
        domain = domain.replace_action(name, new)
    return domain


def without_hold(domain: Domain) -> Domain:
    """The domain with every hold precondition removed (the predicates stay declared)."""
    actions = tuple(
        dataclasses.replace(action, preconditions=tuple(
            p for p in action.preconditions if not is_hold(p.atom.predicate)))
        for action in domain.actions)
    return dataclasses.replace(domain, actions=actions)
