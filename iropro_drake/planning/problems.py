"""Problems from perception, and the partial iRoPro domain the taught actions extend."""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable
from functools import cache

from iropro_drake.errors import UserInputError
from iropro_drake.paths import PLANNERS_DIR
from iropro_drake.planning.model import Domain, Literal, ModelError, Problem, TypedName
from iropro_drake.planning.pddl_io import read_domain
from iropro_drake.world import WorldState

PARTIAL_DOMAIN_FILE = PLANNERS_DIR / "iropro-domain.pddl"


@cache
def load_partial_domain() -> Domain:
    """Types and the predicates clear, on, stackable, flat, thin; no actions yet."""
    return read_domain(PARTIAL_DOMAIN_FILE)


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
            objects=tuple(TypedName(lm.name.lower(), lm.type.lower()) for lm in world.landmarks),
            init=world.atom_set(),
        )
        perceived.check_against(domain)
    except ModelError as error:
        raise UserInputError(f"perceived state: {error}") from None
    return dataclasses.replace(perceived, goals=tuple(goals))
