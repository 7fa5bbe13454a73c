"""A library of taught actions: the user's domain, and the one place it is edited.

Plain pydantic and the symbolic core (no Drake). An ``ActionLibrary`` is a domain of
taught actions over the partial iRoPro domain (plus the types the user added). Every
edit the GUI, the CLI or the study offers is a method here; it returns a new library or
raises ``EditRejected`` (a UserInputError) with the rule's plain message. Model edits are
``planning.edits``'s, so editing a model keeps its motion, and copying an action copies
both levels.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterable
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from iropro_drake.errors import UserInputError, invalid
from iropro_drake.planning import edits
from iropro_drake.planning.hold import HOLD_PREDICATES
from iropro_drake.planning.model import Domain, ModelError, TypedName
from iropro_drake.planning.problems import load_partial_domain
from iropro_drake.teaching.refine import Question, Refinement, refine
from iropro_drake.teaching.taught import ActionModel, Parameter, TaughtAction
from iropro_drake.world import Name

ProgramEdit = Literal["delete", "move", "reanchor"]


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

    @classmethod
    def over(cls, base: Domain, actions: Iterable[TaughtAction]) -> ActionLibrary:
        """The library of ``actions`` over a base domain (types and predicates, e.g. a
        stored or imported one); UserInputError when the base is not the partial iRoPro
        domain with added types (the robot perceives no other predicates)."""
        partial = load_partial_domain()
        # A base saved before the hold facts existed lacks their declarations only.
        lacking = {p.name for p in set(partial.predicates) - set(base.predicates)}
        other = set(base.predicates) - set(partial.predicates)
        if other or not lacking <= set(HOLD_PREDICATES.values()) or base.constants:
            theirs = sorted({p.name for p in other} - {p.name for p in partial.predicates})
            raise UserInputError(
                f"domain {base.name}: its predicates are not the ones the robot perceives"
                + (f" ({', '.join(theirs)} is not one of them)" if theirs else "")
                + (" and it declares constants" if base.constants else "")
            )
        known = dict(partial.types.parents)
        extra = {c: p for c, p in base.types.parents if known.get(c) != p}
        try:
            return cls(name=base.name, extra_types=extra, actions=tuple(actions))
        except ValidationError as error:
            raise invalid(error, f"domain {base.name}", "library") from None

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

    def negate_precondition(self, action: str, literal: str):
        return self._edited(edits.negate_precondition, action, literal)

    def set_parameter_type(self, action: str, parameter: str, new_type: str):
        return self._edited(edits.set_parameter_type, action, parameter, new_type)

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
        copied = self.action(name.lower()).renamed(new_name.strip().lower())
        library = self.model_copy(update={"actions": (*self.actions, copied)})
        return library._synced(domain)

    def rename_action(self, name: str, new_name: str) -> ActionLibrary:
        """The action and its program under a new name."""
        edits.rename_action(self.domain(), name, new_name)
        new_name = new_name.strip().lower()
        actions = tuple(
            a.renamed(new_name) if a.name == name.lower() else a for a in self.actions
        )
        return ActionLibrary(name=self.name, extra_types=self.extra_types, actions=actions)

    def rename_parameter(self, action: str, old: str, new: str) -> ActionLibrary:
        """Rename a parameter everywhere in the model; it keeps its program role."""
        taught = self.action(action.lower())
        old_var, new_var = _variable(old), _variable(new)
        model = taught.model
        if old_var not in {p.name for p in model.parameters}:
            raise edits.EditRejected(
                "unknown-variable", f"parameter: action {taught.name} has no {old_var[1:]}"
            )
        if new_var in {p.name for p in model.parameters}:
            raise edits.EditRejected(
                "duplicate-parameter", f"name: action {taught.name} already has {new_var[1:]}"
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
        shown = tuple(d.with_parameter_renamed(old_var, new_var) for d in taught.demonstrations)
        return self.replaced(taught.model_copy(
            update={"model": renamed, "roles": roles, "demonstrations": shown}))

    def refined(self, action: str, shown: TaughtAction) -> tuple[ActionLibrary, Refinement]:
        """``action`` refined by another demonstration (``teaching.refine``): the new
        library (one new version) and what changed; DemonstrationMismatch (a
        UserInputError) when it is another kind of move, and nothing is merged."""
        taught = self.action(action.lower())
        refinement = refine(taught, shown, self.domain().types)
        return self.replaced(refinement.taught), refinement

    def answered(self, action: str, question: Question) -> ActionLibrary:
        """Yes to a refinement's question: its edit made."""
        edit = QUESTION_EDITS.get(question.edit)
        if edit is None:
            raise UserInputError(f"question: {question.edit!r} is not an edit it can make")
        return edit(self, action, *question.args)

    def choose_demonstration(self, action: str, index: int) -> ActionLibrary:
        """Replay demonstration ``index``'s keyframe program (0 = the first shown)."""
        return self.replaced(self.action(action.lower()).with_chosen(index))

    def edit_program(self, action: str, op: ProgramEdit, index: int, *,
                     to: int | None = None, anchor: str | None = None) -> ActionLibrary:
        """One keyframe-program step deleted, moved to ``to`` or re-anchored on ``anchor``
        (a role of the program or "torso"); the program must still fit the roles."""
        taught = self.action(action.lower())
        program = taught.taught_program().edited(op, index, to=to, anchor=anchor)
        return self.replaced(taught.with_program(program))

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


QUESTION_EDITS = {"set_parameter_type": ActionLibrary.set_parameter_type,
                  "remove_precondition": ActionLibrary.remove_precondition,
                  "remove_effect": ActionLibrary.remove_effect}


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
