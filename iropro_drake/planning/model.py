"""The symbolic model: types, predicates, literals, actions, domains and problems.

Every object is a frozen dataclass checked when it is made, so a Domain or a Problem
that exists is consistent (known predicates with the right arity, bound variables,
argument types that fit). Ground and lifted atoms are both ``iropro_drake.world.Atom``;
an argument starting with ``?`` is a variable.

Type names are PDDL names, shared with perception through ``iropro_drake.vocabulary``.
The generic object type is ``obj`` (``OBJECT_TYPE``); PDDL's ``object`` is the built-in
root (``PDDL_ROOT_TYPE``, above perception's root ``element``) and is never redeclared;
users see ``obj`` as "OBJECT".
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from functools import cached_property

from iropro_drake.vocabulary import OBJECT_TYPE, is_name
from iropro_drake.world import Atom

PDDL_ROOT_TYPE = "object"  # PDDL's built-in root type, never declared
DISPLAY_NAMES = {OBJECT_TYPE: "OBJECT", PDDL_ROOT_TYPE: "ANYTHING"}


class ModelError(ValueError):
    """A model that would be inconsistent; ``code`` names the rule broken. ``atom`` or
    ``subject`` (a name), when set, is what is at fault: the reader finds its line."""

    def __init__(
        self, code: str, message: str, atom: Atom | None = None, subject: str | None = None
    ):
        super().__init__(message)
        self.code = code
        self.atom = atom
        self.subject = subject


def check_name(name: str, what: str) -> str:
    if not is_name(name):
        raise ModelError(
            "bad-name",
            f"{what} name {name!r} must start with a letter and use only "
            "lowercase letters, digits, '-' and '_'",
        )
    return name


def is_variable(term: str) -> bool:
    return term.startswith("?")


def display_type(type_name: str) -> str:
    """How a type is shown to users: ``obj`` -> OBJECT, ``cube`` -> CUBE."""
    return DISPLAY_NAMES.get(type_name, type_name.upper())


@dataclass(frozen=True)
class TypeHierarchy:
    """``parents`` maps each declared type to its parent (``object`` is the implicit root)."""

    parents: tuple[tuple[str, str], ...] = ()

    def __post_init__(self):
        object.__setattr__(self, "parents", tuple(sorted(self.parents)))
        table = dict(self.parents)
        if len(table) != len(self.parents):
            raise ModelError("duplicate-type", "a type is declared twice")
        for child, parent in self.parents:
            check_name(child, "type")
            if child == PDDL_ROOT_TYPE:
                raise ModelError(
                    "reserved-type", "'object' is PDDL's built-in root type; name it 'obj'"
                )
            if parent != PDDL_ROOT_TYPE and parent not in table:
                raise ModelError("unknown-type", f"type {child!r} has unknown parent {parent!r}")
        for child, _ in self.parents:
            seen = {child}
            node = table[child]
            while node != PDDL_ROOT_TYPE:
                if node in seen:
                    raise ModelError("type-cycle", f"type {child!r} is its own ancestor")
                seen.add(node)
                node = table[node]

    @classmethod
    def of(cls, parents: dict[str, str]) -> TypeHierarchy:
        return cls(tuple(parents.items()))

    @cached_property
    def _table(self) -> dict[str, str]:
        return dict(self.parents)

    def names(self) -> tuple[str, ...]:
        """Every type, the root ``object`` first (for a GUI's type chooser)."""
        return (PDDL_ROOT_TYPE, *self._table)

    def __contains__(self, type_name: str) -> bool:
        return type_name == PDDL_ROOT_TYPE or type_name in self._table

    def ancestors(self, type_name: str) -> tuple[str, ...]:
        """``type_name`` and its ancestors up to ``object``, nearest first."""
        chain = [type_name]
        while chain[-1] != PDDL_ROOT_TYPE:
            chain.append(self._table[chain[-1]])
        return tuple(chain)

    def is_subtype(self, sub: str, sup: str) -> bool:
        return sup in self.ancestors(sub)

    def require(self, type_name: str) -> str:
        if type_name not in self:
            known = ", ".join(display_type(t) for t in self._table)
            raise ModelError(
                "unknown-type",
                f"unknown type {display_type(type_name)} (known: {known})",
                subject=type_name,
            )
        return type_name


@dataclass(frozen=True)
class TypedName:
    """A parameter (``?obj``), an object or a constant, with its type."""

    name: str
    type: str = PDDL_ROOT_TYPE

    def __post_init__(self):
        check_name(self.name.removeprefix("?"), "parameter" if is_variable(self.name) else "object")
        check_name(self.type, "type")


@dataclass(frozen=True)
class PredicateSignature:
    name: str
    params: tuple[TypedName, ...] = ()

    def __post_init__(self):
        check_name(self.name, "predicate")
        object.__setattr__(self, "params", tuple(self.params))

    @property
    def arity(self) -> int:
        return len(self.params)


@dataclass(frozen=True)
class Literal:
    """An atom or its negation."""

    atom: Atom
    positive: bool = True

    def to_pddl(self) -> str:
        return self.atom.to_pddl() if self.positive else f"(not {self.atom.to_pddl()})"

    def __str__(self) -> str:
        return self.to_pddl()


def atom(predicate: str, *args: str) -> Atom:
    return Atom(predicate=predicate, args=tuple(args))


def lit(predicate: str, *args: str, positive: bool = True) -> Literal:
    return Literal(atom(predicate, *args), positive)


def atom_key(a: Atom) -> tuple:
    return (a.predicate, a.args)


def literal_key(literal: Literal) -> tuple:
    return (not literal.positive, atom_key(literal.atom))


@dataclass(frozen=True)
class ConditionalEffect:
    """``(when CONDITION EFFECT)``: ``effect`` (an add, or a delete when negative) happens
    only in states where ``condition`` holds before the action."""

    condition: Literal
    effect: Literal

    def to_pddl(self) -> str:
        return f"(when {self.condition.to_pddl()} {self.effect.to_pddl()})"

    def __str__(self) -> str:
        return self.to_pddl()


def conditional_key(effect: ConditionalEffect) -> tuple:
    return (literal_key(effect.condition), literal_key(effect.effect))


@dataclass(frozen=True)
class Action:
    """A PDDL action; ``program_id`` names the keyframe program that executes it."""

    name: str
    parameters: tuple[TypedName, ...] = ()
    preconditions: tuple[Literal, ...] = ()
    add_effects: tuple[Atom, ...] = ()
    del_effects: tuple[Atom, ...] = ()
    program_id: str | None = None
    conditional_effects: tuple[ConditionalEffect, ...] = ()

    def __post_init__(self):
        check_name(self.name, "action")
        object.__setattr__(
            self,
            "conditional_effects",
            tuple(sorted(set(self.conditional_effects), key=conditional_key)),
        )
        object.__setattr__(self, "parameters", tuple(self.parameters))
        object.__setattr__(
            self, "preconditions", tuple(sorted(set(self.preconditions), key=literal_key))
        )
        for name in ("add_effects", "del_effects"):
            object.__setattr__(self, name, tuple(sorted(set(getattr(self, name)), key=atom_key)))
        if self.program_id is not None and not re.fullmatch(r"\S+", self.program_id):
            raise ModelError("bad-program-id", "a program id is one word without spaces")
        names = [p.name for p in self.parameters]
        for p in self.parameters:
            if not is_variable(p.name):
                raise ModelError("bad-parameter", f"parameter {p.name!r} must start with '?'")
        if len(set(names)) != len(names):
            raise ModelError("duplicate-parameter", f"action {self.name} repeats a parameter")

    def parameter(self, name: str) -> TypedName:
        name = name if is_variable(name) else "?" + name
        for p in self.parameters:
            if p.name == name:
                return p
        raise ModelError(
            "unknown-variable", f"action {self.name} has no parameter {name.removeprefix('?')}"
        )

    def parameter_types(self) -> dict[str, str]:
        return {p.name: p.type for p in self.parameters}

    def literals(self) -> tuple[tuple[str, Literal], ...]:
        """Every literal with where it sits: precondition, add effect, delete effect."""
        return (
            *(("precondition", pre) for pre in self.preconditions),
            *(("add effect", Literal(a)) for a in self.add_effects),
            *(("delete effect", Literal(a, False)) for a in self.del_effects),
            *(("effect condition", c.condition) for c in self.conditional_effects),
            *(("conditional effect", c.effect) for c in self.conditional_effects),
        )


@dataclass(frozen=True)
class Domain:
    name: str
    types: TypeHierarchy = field(default_factory=TypeHierarchy)
    predicates: tuple[PredicateSignature, ...] = ()
    actions: tuple[Action, ...] = ()
    constants: tuple[TypedName, ...] = ()

    def __post_init__(self):
        check_name(self.name, "domain")
        for name in ("predicates", "actions", "constants"):
            items = sorted(getattr(self, name), key=lambda item: item.name)
            object.__setattr__(self, name, tuple(items))
        _require_unique([p.name for p in self.predicates], "predicate")
        _require_unique([a.name for a in self.actions], "action")
        _require_unique([c.name for c in self.constants], "constant")
        for p in self.predicates:
            for param in p.params:
                self.types.require(param.type)
        for c in self.constants:
            self.types.require(c.type)
        for a in self.actions:
            self.check_action(a)

    @cached_property
    def predicate_table(self) -> dict[str, PredicateSignature]:
        return {p.name: p for p in self.predicates}

    @cached_property
    def constant_types(self) -> dict[str, str]:
        return {c.name: c.type for c in self.constants}

    def action(self, name: str) -> Action:
        for a in self.actions:
            if a.name == name:
                return a
        raise ModelError("unknown-action", f"there is no action called {name!r}")

    def predicate(self, name: str) -> PredicateSignature:
        try:
            return self.predicate_table[name]
        except KeyError:
            known = ", ".join(sorted(self.predicate_table)) or "none"
            raise ModelError(
                "unknown-predicate", f"unknown predicate {name!r} (known: {known})"
            ) from None

    def check_atom(self, a: Atom, term_types: dict[str, str], where: str) -> None:
        """Arity, known predicate, known terms and fitting types of one atom."""
        try:
            signature = self.predicate(a.predicate)
        except ModelError as error:
            raise ModelError(error.code, f"{where}: {error}", a) from None
        if len(a.args) != signature.arity:
            raise ModelError(
                "wrong-arity",
                f"{where}: {a.predicate} takes {signature.arity} argument(s), "
                f"{a.to_pddl()} has {len(a.args)}",
                a,
            )
        for position, (term, param) in enumerate(zip(a.args, signature.params, strict=True)):
            if term not in term_types:
                kind = "variable" if is_variable(term) else "object"
                raise ModelError(
                    "unknown-variable" if is_variable(term) else "unknown-object",
                    f"{where}: unknown {kind} {term} in {a.to_pddl()}",
                    a,
                )
            if not self.types.is_subtype(term_types[term], param.type):
                raise ModelError(
                    "type-mismatch",
                    f"{where}: argument {position + 1} of {a.predicate} must be "
                    f"{display_type(param.type)}, but {term} is "
                    f"{display_type(term_types[term])} in {a.to_pddl()}",
                    a,
                )

    def check_action(self, a: Action) -> None:
        for p in a.parameters:
            self.types.require(p.type)
        term_types = {**self.constant_types, **a.parameter_types()}
        for where, literal in a.literals():
            self.check_atom(literal.atom, term_types, f"action {a.name}, {where}")

    def replace_action(self, old_name: str, new: Action | None) -> Domain:
        """The domain with action ``old_name`` replaced by ``new`` (or removed if None)."""
        self.action(old_name)
        actions = [a for a in self.actions if a.name != old_name]
        if new is not None:
            actions.append(new)
        return Domain(self.name, self.types, self.predicates, tuple(actions), self.constants)

    def with_action(self, new: Action) -> Domain:
        return Domain(self.name, self.types, self.predicates, (*self.actions, new), self.constants)


@dataclass(frozen=True)
class Problem:
    name: str
    domain_name: str
    objects: tuple[TypedName, ...] = ()
    init: frozenset[Atom] = frozenset()
    goals: tuple[Literal, ...] = ()

    def __post_init__(self):
        check_name(self.name, "problem")
        check_name(self.domain_name, "domain")
        object.__setattr__(self, "objects", tuple(sorted(self.objects, key=lambda o: o.name)))
        object.__setattr__(self, "init", frozenset(self.init))
        object.__setattr__(self, "goals", tuple(sorted(set(self.goals), key=literal_key)))
        _require_unique([o.name for o in self.objects], "object")

    @cached_property
    def object_types(self) -> dict[str, str]:
        return {o.name: o.type for o in self.objects}

    def check_against(self, domain: Domain) -> None:
        """Raise ModelError if this problem does not fit ``domain``."""
        if self.domain_name != domain.name:
            raise ModelError(
                "wrong-domain",
                f"problem {self.name} is for domain {self.domain_name}, not {domain.name}",
                subject=":domain",
            )
        for o in self.objects:
            domain.types.require(o.type)
        terms = {**domain.constant_types, **self.object_types}
        for a in sorted(self.init, key=atom_key):
            domain.check_atom(a, terms, "initial state")
        for g in self.goals:
            domain.check_atom(g.atom, terms, "goal")


def _require_unique(names: list[str], what: str) -> None:
    seen: set[str] = set()
    for n in names:
        if n in seen:
            raise ModelError(f"duplicate-{what}", f"{what} {n!r} is defined twice", subject=n)
        seen.add(n)
