"""Taught actions: the inferred action model and its keyframe program, one object.

Plain pydantic and the symbolic core (no Drake). A ``TaughtAction`` is what a
demonstration produces: the action model (parameters, preconditions, effects), the
keyframe program, the arm, and which program role each parameter was taught on. An
``ActionLibrary`` is a domain of taught actions; its edits are ``planning.edits``'s, so
editing a model keeps its motion, and copying an action copies both levels.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from iropro_drake.errors import UserInputError
from iropro_drake.planning import edits
from iropro_drake.planning.model import Action, Domain, ModelError, TypedName, display_type
from iropro_drake.planning.problems import load_partial_domain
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


class TaughtAction(BaseModel):
    """One taught action: model, keyframe program, arm, and parameter -> program role."""

    model_config = ConfigDict(frozen=True)

    format: Literal["iropro-taught-action/1"] = "iropro-taught-action/1"
    name: Name
    arm: Literal["left", "right"]
    model: ActionModel
    program: Program
    roles: dict[str, str] = Field(default_factory=dict, max_length=16)

    @model_validator(mode="after")
    def _consistent(self) -> TaughtAction:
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

    def anchor_roles(self) -> set[str]:
        """Program roles some keyframe is relative to (the arm must reach them)."""
        return {
            s.anchor for s in self.program.steps if isinstance(s, KeyframeStep)
        } - {TORSO}

    def anchored_parameters(self) -> tuple[str, ...]:
        """Parameters whose landmark some keyframe is relative to, sorted."""
        anchors = self.anchor_roles()
        return tuple(sorted(p for p, role in self.roles.items() if role in anchors))

    def signature(self) -> str:
        """``move(CUBE, POSITION, POSITION)``, as the action list shows it."""
        types = ", ".join(display_type(p.type) for p in self.model.parameters)
        return f"{self.name}({types})"

    # ---- JSON ---------------------------------------------------------------------------
    def to_json(self) -> str:
        return self.model_dump_json(indent=2)

    @classmethod
    def from_json(cls, text: str) -> TaughtAction:
        return cls.model_validate_json(text)


class ActionLibrary(BaseModel):
    """A domain of taught actions. Every edit returns a new library or raises
    ``EditRejected`` (a UserInputError) with the edit rule's plain message."""

    model_config = ConfigDict(frozen=True)

    format: Literal["iropro-actions/1"] = "iropro-actions/1"
    name: Name = "iropro"
    extra_types: dict[str, str] = Field(default_factory=dict, max_length=64)
    actions: tuple[TaughtAction, ...] = Field((), max_length=64)

    @model_validator(mode="after")
    def _valid_domain(self) -> ActionLibrary:
        names = [a.name for a in self.actions]
        if len(set(names)) != len(names):
            raise ValueError(f"actions: a name is used twice: {sorted(names)}")
        self.domain()  # every model must fit the domain's types and predicates
        return self

    # ---- reading ------------------------------------------------------------------------
    def domain(self) -> Domain:
        """The user's domain (what is edited and exported; reach is added at plan time)."""
        base = load_partial_domain()
        if self.extra_types:
            base = edits.add_types(base, self.extra_types)
        base = dataclasses.replace(base, name=self.name)
        try:
            return Domain(
                base.name, base.types, base.predicates,
                tuple(a.action() for a in self.actions), base.constants,
            )
        except ModelError as error:
            raise UserInputError(f"domain {self.name}: {error}") from None

    def action(self, name: str) -> TaughtAction:
        for taught in self.actions:
            if taught.name == name:
                return taught
        known = ", ".join(a.name for a in self.actions) or "none yet"
        raise UserInputError(f"action: there is no action called {name!r} (known: {known})")

    def arms(self) -> dict[str, str]:
        return {a.name: a.arm for a in self.actions}

    def anchored(self) -> dict[str, tuple[str, ...]]:
        return {a.name: a.anchored_parameters() for a in self.actions}

    # ---- edits --------------------------------------------------------------------------
    def with_action(self, taught: TaughtAction) -> ActionLibrary:
        """Add a newly taught action (its name must be new)."""
        edits.add_action(self.domain(), taught.action())
        return self.model_copy(update={"actions": (*self.actions, taught)})

    def replaced(self, taught: TaughtAction) -> ActionLibrary:
        """The library with the action of the same name replaced (e.g. a new program)."""
        self.action(taught.name)
        actions = tuple(taught if a.name == taught.name else a for a in self.actions)
        return ActionLibrary(name=self.name, extra_types=self.extra_types, actions=actions)

    def generalise_parameter(self, action: str, parameter: str, new_type: str):
        return self._edited(edits.generalise_parameter, action, parameter, new_type)

    def add_precondition(self, action: str, literal: str):
        return self._edited(edits.add_precondition, action, literal)

    def remove_precondition(self, action: str, literal: str):
        return self._edited(edits.remove_precondition, action, literal)

    def add_effect(self, action: str, effect: str, positive: bool = True):
        return self._edited(edits.add_effect, action, effect, positive)

    def remove_effect(self, action: str, effect: str, positive: bool = True):
        return self._edited(edits.remove_effect, action, effect, positive)

    def add_types(self, parents: dict[str, str]) -> ActionLibrary:
        edits.add_types(self.domain(), parents)  # rejects clashes
        merged = {**self.extra_types, **{k.lower(): v.lower() for k, v in parents.items()}}
        return self.model_copy(update={"extra_types": merged})

    def remove_action(self, name: str) -> ActionLibrary:
        edits.remove_action(self.domain(), name)
        return self.model_copy(update={"actions": tuple(a for a in self.actions
                                                        if a.name != name.lower())})

    def copy_action(self, name: str, new_name: str) -> ActionLibrary:
        """A copy of both levels: the model and the keyframe program."""
        domain = edits.copy_action(self.domain(), name, new_name)
        source = self.action(name.lower())
        copied = source.model_copy(update={
            "name": new_name.strip().lower(),
            "program": source.program.model_copy(update={"name": new_name.strip().lower()}),
        })
        library = self.model_copy(update={"actions": (*self.actions, copied)})
        return library._synced(domain)

    def rename_action(self, name: str, new_name: str) -> ActionLibrary:
        edits.rename_action(self.domain(), name, new_name)
        new_name = new_name.strip().lower()
        actions = tuple(
            a.model_copy(update={"name": new_name}) if a.name == name.lower() else a
            for a in self.actions
        )
        return ActionLibrary(name=self.name, extra_types=self.extra_types, actions=actions)

    def rename_parameter(self, action: str, old: str, new: str) -> ActionLibrary:
        """Rename a parameter everywhere in the model; it keeps its program role."""
        taught = self.action(action.lower())
        old_var, new_var = _variable(old), _variable(new)
        model = taught.model
        if old_var not in {p.name for p in model.parameters}:
            raise edits.EditRejected(
                "unknown-variable", f"action {taught.name} has no parameter {old_var[1:]}"
            )
        if new_var in {p.name for p in model.parameters}:
            raise edits.EditRejected(
                "duplicate-parameter", f"action {taught.name} already has {new_var[1:]}"
            )
        renamed = ActionModel(
            parameters=tuple(
                Parameter(name=new_var if p.name == old_var else p.name, type=p.type)
                for p in model.parameters
            ),
            preconditions=tuple(_rename_term(t, old_var, new_var) for t in model.preconditions),
            add_effects=tuple(_rename_term(t, old_var, new_var) for t in model.add_effects),
            del_effects=tuple(_rename_term(t, old_var, new_var) for t in model.del_effects),
        )
        roles = {new_var if p == old_var else p: r for p, r in taught.roles.items()}
        return self.replaced(taught.model_copy(update={"model": renamed, "roles": roles}))

    # ---- JSON ---------------------------------------------------------------------------
    def to_json(self) -> str:
        return self.model_dump_json(indent=2)

    @classmethod
    def from_json(cls, text: str) -> ActionLibrary:
        return cls.model_validate_json(text)

    # ---- helpers ------------------------------------------------------------------------
    def _edited(self, edit: Callable[..., Domain], action: str, *args) -> ActionLibrary:
        return self._synced(edit(self.domain(), action, *args))

    def _synced(self, domain: Domain) -> ActionLibrary:
        """Each taught action's model taken from ``domain`` (programs and roles kept)."""
        by_name = {a.name: a for a in domain.actions}
        actions = tuple(
            t.model_copy(update={"model": ActionModel.of(by_name[t.name])})
            for t in self.actions
            if t.name in by_name
        )
        return ActionLibrary(name=self.name, extra_types=self.extra_types, actions=actions)


def _variable(name: str) -> str:
    name = name.strip().lower()
    variable = name if name.startswith("?") else "?" + name
    try:
        TypedName(variable)
    except ModelError as error:
        raise edits.EditRejected(error.code, str(error)) from None
    return variable


def _rename_term(literal: str, old: str, new: str) -> str:
    parsed = edits.parse_literal(literal)
    args = tuple(new if a == old else a for a in parsed.atom.args)
    renamed = dataclasses.replace(parsed, atom=parsed.atom.model_copy(update={"args": args}))
    return renamed.to_pddl()
