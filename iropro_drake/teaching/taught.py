"""A taught action: the inferred action model and its keyframe program, one object.

Plain pydantic and the symbolic core (no Drake). A ``TaughtAction`` is what a
demonstration produces: the action model (parameters, preconditions, effects), the
keyframe program, the arm, and which program role each parameter was taught on. Its JSON
is what every file and the GUI's store hold (``from_document`` reads a stored one).
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from iropro_drake.errors import UserInputError, invalid
from iropro_drake.planning import edits
from iropro_drake.planning.model import Action, ModelError, TypedName, display_type
from iropro_drake.robots import ARMS
from iropro_drake.teaching.demonstration import Demonstration
from iropro_drake.teaching.program import TORSO, KeyframeStep, Program
from iropro_drake.vocabulary import NAME_MAX_LENGTH, VARIABLE_PATTERN
from iropro_drake.world import Name

MAX_CONDITIONS = 64


class Parameter(BaseModel):
    model_config = ConfigDict(frozen=True)

    name: Annotated[str, Field(pattern=VARIABLE_PATTERN, max_length=NAME_MAX_LENGTH + 1)]
    type: Name


class ActionModel(BaseModel):
    """An action model as JSON: literals written in PDDL, e.g. ``(not (clear ?to))``."""

    model_config = ConfigDict(frozen=True)

    parameters: tuple[Parameter, ...] = Field((), max_length=16)
    preconditions: tuple[str, ...] = Field((), max_length=MAX_CONDITIONS)
    add_effects: tuple[str, ...] = Field((), max_length=MAX_CONDITIONS)
    del_effects: tuple[str, ...] = Field((), max_length=MAX_CONDITIONS)

    @classmethod
    def of(cls, action: Action) -> ActionModel:
        return cls(
            parameters=tuple(Parameter(name=p.name, type=p.type) for p in action.parameters),
            preconditions=tuple(lit.to_pddl() for lit in action.preconditions),
            add_effects=tuple(a.to_pddl() for a in action.add_effects),
            del_effects=tuple(a.to_pddl() for a in action.del_effects),
        )

    def action(self, name: str) -> Action:
        try:
            return Action(
                name=name,
                parameters=tuple(TypedName(p.name, p.type) for p in self.parameters),
                preconditions=tuple(edits.parse_literal(t) for t in self.preconditions),
                add_effects=tuple(edits.parse_literal(t).atom for t in self.add_effects),
                del_effects=tuple(edits.parse_literal(t).atom for t in self.del_effects),
                program_id=name,
            )
        except ModelError as error:
            raise UserInputError(f"action {name}: {error}") from None


FORMAT = "iropro-taught-action/1"


class TaughtAction(BaseModel):
    """One taught action: model, keyframe program, arm, and parameter -> program role.

    ``program`` is None for an action imported from a plain PDDL file: it can be planned
    with, not executed. A program is named after its action. ``demonstrations`` are the
    showings it was taught and refined from (``teaching.refine``); ``program`` and
    ``roles`` are those of the ``chosen`` one (the first by default)."""

    model_config = ConfigDict(frozen=True)

    format: Literal["iropro-taught-action/1"] = FORMAT
    name: Name
    arm: Literal[*ARMS]
    model: ActionModel
    program: Program | None
    roles: dict[str, str] = Field(default_factory=dict, max_length=16)
    demonstrations: tuple[Demonstration, ...] = Field((), max_length=16)
    chosen: int = Field(0, ge=0)

    @model_validator(mode="after")
    def _consistent(self) -> TaughtAction:
        if self.demonstrations and self.chosen >= len(self.demonstrations):
            raise ValueError(f"chosen: there are {len(self.demonstrations)} demonstrations")
        if any(d.arm != self.arm for d in self.demonstrations):
            raise ValueError(f"demonstrations: each must be with the {self.arm} arm")
        if self.program is None:
            if self.roles:
                raise ValueError("roles: an action without a keyframe program has no roles")
            return self
        if self.program.name != self.name:
            raise ValueError(f"program: named {self.program.name!r}, not after its action")
        parameters = {p.name for p in self.model.parameters}
        role_names = {r.name for r in self.program.roles}
        for parameter, role in self.roles.items():
            if parameter not in parameters:
                raise ValueError(f"roles: {parameter} is not a parameter of {self.name}")
            if role not in role_names:
                raise ValueError(f"roles: {role} is not a role of the keyframe program")
        if self.program.arm != self.arm:
            raise ValueError(f"program is for the {self.program.arm} arm, not {self.arm}")
        unbound = sorted(self.anchor_roles() - set(self.roles.values()))
        if unbound:
            raise ValueError(f"keyframes relative to {', '.join(unbound)}: no parameter for it")
        return self

    # ---- reading ------------------------------------------------------------------------
    def action(self) -> Action:
        return self.model.action(self.name)

    @property
    def executable(self) -> bool:
        return self.program is not None

    def taught_program(self) -> Program:
        """The keyframe program, or UserInputError for an action imported without one."""
        if self.program is None:
            raise UserInputError(
                f"program: {self.name} has no taught motion (it was imported from PDDL)"
            )
        return self.program

    def anchor_roles(self) -> set[str]:
        """Program roles some keyframe is relative to (the arm must reach them)."""
        steps = self.program.steps if self.program else ()
        return {s.anchor for s in steps if isinstance(s, KeyframeStep)} - {TORSO}

    def taught_binding(self) -> dict[str, str]:
        """Parameter -> the landmark it was taught on (what "Try it" uses by default)."""
        program = self.taught_program()
        return {p: program.role(role).taught_on for p, role in self.roles.items()}

    def anchored_parameters(self) -> tuple[str, ...]:
        """Parameters whose landmark some keyframe is relative to, sorted."""
        anchors = self.anchor_roles()
        return tuple(sorted(p for p, role in self.roles.items() if role in anchors))

    def signature(self) -> str:
        """``move(CUBE, POSITION, POSITION)``, as the action list shows it."""
        types = ", ".join(display_type(p.type) for p in self.model.parameters)
        return f"{self.name}({types})"

    # ---- changing -----------------------------------------------------------------------
    def renamed(self, name: str) -> TaughtAction:
        """The same action under another name (its program too); the name is checked."""
        program = self.program.model_copy(update={"name": name}) if self.program else None
        return _validated({**self.model_dump(), "name": name, "program": program}, name)

    def with_program(self, program: Program) -> TaughtAction:
        """The action with an edited keyframe program (checked against its roles); the
        chosen demonstration keeps the edited program too."""
        return _validated({**self.model_dump(), "program": program,
                           "demonstrations": self._chosen_updated(program=program)}, self.name)

    def with_chosen(self, index: int) -> TaughtAction:
        """The action replaying demonstration ``index``'s keyframe program (0 = first)."""
        if not 0 <= index < len(self.demonstrations):
            raise UserInputError(f"demonstration: {index + 1} is not one of the "
                                 f"{len(self.demonstrations)} shown for {self.name}")
        shown = self.demonstrations[index]
        if shown.program is None:
            raise UserInputError(f"demonstration: {index + 1} has no keyframe program")
        program = shown.program.model_copy(update={"name": self.name})
        return _validated({**self.model_dump(), "program": program, "roles": shown.roles,
                           "chosen": index}, self.name)

    def _chosen_updated(self, **update) -> tuple[Demonstration, ...]:
        return tuple(d.model_copy(update=update) if i == self.chosen else d
                     for i, d in enumerate(self.demonstrations))

    # ---- JSON ---------------------------------------------------------------------------
    def to_json(self) -> str:
        return self.model_dump_json(indent=2)

    def document(self) -> dict[str, Any]:
        """The JSON object a store keeps."""
        return self.model_dump(mode="json")

    @classmethod
    def from_json(cls, text: str) -> TaughtAction:
        return cls.model_validate_json(text)

    @classmethod
    def from_document(cls, data: Any) -> TaughtAction:
        """A stored document, or UserInputError saying it cannot be read. The older
        shapes the GUI saved are read too: a program not named after its action (every
        GUI program was "action") is renamed, and an action without a program (a PDDL
        import) loses the roles it could not use."""
        name = data.get("name") if isinstance(data, dict) else None
        if not isinstance(data, dict) or data.get("format") != FORMAT:
            found = data.get("format") if isinstance(data, dict) else type(data).__name__
            raise UserInputError(
                f"action {name!r}: a stored document of format {found!r}, not {FORMAT}; "
                "export it with the version that saved it, or teach it again"
            )
        program = data.get("program")
        if isinstance(program, dict) and program.get("name") != name:
            data = {**data, "program": {**program, "name": name}}
        if program is None and data.get("roles"):
            data = {**data, "roles": {}}
        return _validated(data, name)


def _validated(data: dict[str, Any], name: Any) -> TaughtAction:
    try:
        return TaughtAction.model_validate(data)
    except ValidationError as error:
        raise invalid(error, f"action {name!r}", "action") from None


