"""One demonstration, kept with the action it taught or refined: what the camera saw.

Plain pydantic (no Drake). A ``Demonstration`` records, for one showing, which object
each parameter was shown on, their perceived types, the ground atoms over those objects
before and after (the only atoms an action model can mention), the arm, and the keyframe
program recorded then with its parameter -> role map. A second showing is matched
against these (``teaching.refine``); any showing's program can be chosen to replay.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

from iropro_drake.planning import edits
from iropro_drake.planning.model import atom_key
from iropro_drake.robots import ARMS
from iropro_drake.teaching.program import Program
from iropro_drake.world import Atom

MAX_ATOMS = 256


class Demonstration(BaseModel):
    """What one showing of an action saw (see the module docstring)."""

    model_config = ConfigDict(frozen=True)

    arm: Literal[*ARMS]
    binding: dict[str, str] = Field(max_length=16)  # parameter -> object shown on
    types: dict[str, str] = Field(max_length=16)  # object -> perceived type
    before: tuple[str, ...] = Field((), max_length=MAX_ATOMS)  # ground atoms, PDDL
    after: tuple[str, ...] = Field((), max_length=MAX_ATOMS)
    program: Program | None = None
    roles: dict[str, str] = Field(default_factory=dict, max_length=16)

    @classmethod
    def seen(cls, *, arm: str, binding: Mapping[str, str], types: Mapping[str, str],
             before: Iterable[Atom], after: Iterable[Atom], program: Program | None = None,
             roles: Mapping[str, str] | None = None) -> Demonstration:
        """A demonstration keeping only the atoms over the objects it binds."""
        objects = set(binding.values())

        def over_objects(atoms: Iterable[Atom]) -> tuple[str, ...]:
            kept = sorted((a for a in atoms if set(a.args) <= objects), key=atom_key)
            return tuple(a.to_pddl() for a in kept)

        return cls(arm=arm, binding=dict(binding),
                   types={o: t for o, t in types.items() if o in objects},
                   before=over_objects(before), after=over_objects(after),
                   program=program, roles=dict(roles or {}))

    def before_atoms(self) -> frozenset[Atom]:
        return frozenset(edits.parse_literal(t).atom for t in self.before)

    def after_atoms(self) -> frozenset[Atom]:
        return frozenset(edits.parse_literal(t).atom for t in self.after)

    def type_of(self, parameter: str) -> str:
        return self.types[self.binding[parameter]]

    def with_parameter_renamed(self, old: str, new: str) -> Demonstration:
        def rename(table: dict[str, str]) -> dict[str, str]:
            return {new if p == old else p: v for p, v in table.items()}

        return self.model_copy(update={"binding": rename(self.binding),
                                       "roles": rename(self.roles)})
