"""Problems from perception, and the partial iRoPro domain the taught actions extend."""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable
from functools import cache

from iropro_drake.errors import UserInputError
from iropro_drake.knowledge import default_types
from iropro_drake.paths import PLANNERS_DIR
from iropro_drake.planning.hold import HOLD_PREDICATES
from iropro_drake.planning.model import (
    PDDL_ROOT_TYPE,
    Domain,
    Literal,
    ModelError,
    PredicateSignature,
    Problem,
    TypedName,
    TypeHierarchy,
)
from iropro_drake.planning.pddl_write import write_domain
from iropro_drake.planning.reach import default_reach_predicates
from iropro_drake.vocabulary import ELEMENT_TYPE, OBJECT_TYPE
from iropro_drake.world import WorldState

PARTIAL_DOMAIN_FILE = PLANNERS_DIR / "iropro-domain.pddl"
# The state perception reports (``perception.predicates``; flat, thin and stackable from
# ``knowledge.static_atoms``): each predicate's parameters, every one an element.
STATE_PREDICATES = {
    "clear": ("?x",),
    "flat": ("?x",),
    "on": ("?x", "?y"),
    "stackable": ("?x", "?y"),
    "thin": ("?x",),
}
PARTIAL_DOMAIN_HEADER = """\
; The partial iRoPro domain: the types and predicates perception reports. Taught actions
; are added to it. The generic object type is written obj (PDDL's own root type is
; called object); users see it as OBJECT. reaches_<arm> (one per arm) are worked out by
; the robot (inverse kinematics) for each landmark, claw_can_hold / suction_can_hold from
; the grippers' geometry and the block models; the system adds them to taught actions.
; Generated (python -m iropro_drake.planning.benchmarks): the types from
; iropro_drake/knowledge/types.yaml, the predicates from iropro_drake/planning/problems.py.
"""


@cache
def load_partial_domain() -> Domain:
    """Types and the predicates clear, on, stackable, flat, thin, reach and hold; no actions.

    The types are the world knowledge's ``domain_types`` under ``element``, itself under
    PDDL's ``object``; ``PARTIAL_DOMAIN_FILE`` is this domain written out."""
    parents = {ELEMENT_TYPE: PDDL_ROOT_TYPE} | default_types().domain_parents()
    predicates = [
        PredicateSignature(name, tuple(TypedName(v, ELEMENT_TYPE) for v in params))
        for name, params in STATE_PREDICATES.items()
    ]
    predicates += [
        PredicateSignature(name, (TypedName("?e", ELEMENT_TYPE),))
        for name in default_reach_predicates().values()
    ]
    predicates += [
        PredicateSignature(name, (TypedName("?o", OBJECT_TYPE),))
        for name in HOLD_PREDICATES.values()
    ]
    return Domain("iropro", TypeHierarchy.of(parents), tuple(predicates))


def partial_domain_text() -> str:
    """``PARTIAL_DOMAIN_FILE``'s text: the partial domain in PDDL, with a header."""
    return PARTIAL_DOMAIN_HEADER + write_domain(load_partial_domain())


def problem_from_world(
    world: WorldState,
    goals: Iterable[Literal],
    *,
    domain: Domain | None = None,
    name: str = "perceived",
) -> Problem:
    """A problem whose objects are the landmarks (typed by ``landmark.type``) and whose
    initial state is what perception saw, checked against ``domain``. The goals are not
    checked here: ``solve`` reports bad goals and ``review`` explains them."""
    domain = domain or load_partial_domain()
    try:
        perceived = Problem(
            name=name,
            domain_name=domain.name,
            objects=tuple(TypedName(lm.name.lower(), _declared_type(domain, lm.type.lower()))
                          for lm in world.landmarks),
            init=world.atom_set(),
        )
        perceived.check_against(domain)
    except ModelError as error:
        raise UserInputError(f"perceived state: {error}") from None
    return dataclasses.replace(perceived, goals=tuple(goals))


def _declared_type(domain: Domain, type_name: str) -> str:
    """The nearest of the type and the types above it (world knowledge) that the domain
    declares: to a domain without discs a block seen as a disc is an OBJECT. A type the
    world knowledge does not know either is left to the domain check, which refuses it."""
    knowledge = default_types()
    if type_name not in knowledge.hierarchy:
        return type_name
    return next((t for t in knowledge.ancestors(type_name) if t in domain.types), type_name)
