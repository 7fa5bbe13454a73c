"""Read and write PDDL: a reader built on the ``pddl`` parser and (from ``pddl_write``)
the deterministic writer, with ``read_domain(write_domain(d)) == d``. An action's
keyframe program id is read from the ``; program:`` comment line just before it.

The reader accepts STRIPS with typing, negative preconditions, constants, 0-ary
predicates and single-literal conditional effects (``(when LIT EFFECT)``), in any letter
case (PDDL is case-insensitive), including files we did not write such as IPC
benchmarks. Every error names the file and line:
``domain.pddl:12: unknown predicate 'ontop' (known: clear, on)``.
"""

from __future__ import annotations

import functools
import re
from pathlib import Path

from iropro_drake.errors import UserInputError
from iropro_drake.planning.model import (
    PDDL_ROOT_TYPE,
    Action,
    ConditionalEffect,
    Domain,
    Literal,
    ModelError,
    PredicateSignature,
    Problem,
    TypedName,
    TypeHierarchy,
    atom,
)
from iropro_drake.planning.pddl_write import (
    PROGRAM_COMMENT,
    write_domain,
    write_plan,
    write_problem,
)
from iropro_drake.planning.plans import PlanStep
from iropro_drake.world import Atom

__all__ = [
    "parse_domain",
    "parse_plan",
    "parse_problem",
    "read_domain",
    "read_plan",
    "read_problem",
    "write_domain",
    "write_plan",
    "write_problem",
]

SUPPORTED_REQUIREMENTS = {"strips", "typing", "negative-preconditions", "conditional-effects"}


# ----------------------------------------------------------------------------- reader


@functools.cache
def _domain_parser():
    from pddl.parser.domain import DomainParser

    return DomainParser()


@functools.cache
def _problem_parser():
    from pddl.parser.problem import ProblemParser

    return ProblemParser()


def _error(source: str, line: int, message: str) -> UserInputError:
    return UserInputError(f"{source}:{line}: {message}")


def _line_at(text: str, index: int) -> int:
    return text.count("\n", 0, max(index, 0)) + 1


def _find_line(text: str, patterns: list[str], start: int = 0, end: int | None = None) -> int:
    """Line of the first pattern found in text[start:end] (tried in order), else start's."""
    region = text[start:end]
    for pattern in patterns:
        match = re.search(pattern, region, re.IGNORECASE)
        if match:
            return _line_at(text, start + match.start())
    return _line_at(text, start)


def _atom_pattern(a: Atom) -> str:
    return r"\(\s*" + r"\s+".join(re.escape(t) + r"(?![\w\-])" for t in (a.predicate, *a.args))


def _parse_fresh_after_error(parser, text: str):
    try:
        return parser(text)
    except Exception:
        # The pddl transformers keep state after a failed parse: start afresh next time.
        _domain_parser.cache_clear()
        _problem_parser.cache_clear()
        raise


def _lowered(text: str) -> str:
    """PDDL is case-insensitive (keywords, names, requirements): read it in lower case.
    Comments keep their case; lengths and lines do not change, so positions still fit."""
    return "\n".join(
        code.lower() + sep + comment
        for code, sep, comment in (line.partition(";") for line in text.split("\n"))
    )


def _parse(text: str, source: str, parser) -> object:
    from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput

    text = _lowered(text)

    end_of_file = _error(
        source, _line_at(text, len(text.rstrip())), "unexpected end of file (a ')' is missing)"
    )
    try:
        return _parse_fresh_after_error(parser, text)
    except UnexpectedEOF:
        raise end_of_file from None
    except UnexpectedCharacters as error:
        word = (
            re.match(r"[^\s()]*", text[error.pos_in_stream :]).group(0) or text[error.pos_in_stream]
        )
        raise _error(source, error.line, f"syntax error: unexpected {word!r}") from None
    except UnexpectedInput as error:
        token = getattr(error, "token", None)
        if token is not None and token.type == "$END":
            raise end_of_file from None
        word = str(token) if token is not None else "input"
        raise _error(source, error.line, f"syntax error: unexpected {word!r}") from None
    except Exception as error:  # the pddl transformer raises plain errors without a line
        message = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
        quoted = re.search(r"'([^'\s]+)'", message)
        if "requirement" in message.lower():
            line = _find_line(text, [r"\(:requirements"])
        else:
            line = _find_line(text, [_word_pattern(quoted.group(1))] if quoted else [])
        raise _error(source, line, message) from None


def _name(value) -> str:
    return str(value).lower()


def _type_of(type_tags, source: str, text: str, what: str) -> str:
    tags = sorted(_name(t) for t in type_tags)
    if not tags:
        return PDDL_ROOT_TYPE
    if len(tags) > 1:
        raise _error(
            source,
            _find_line(text, [r"\(\s*either"]),
            f"{what} has type (either {' '.join(tags)}); 'either' types are not supported",
        )
    return tags[0]


def _check_requirements(requirements, text: str, source: str) -> None:
    for r in requirements:
        value = str(r).removeprefix(":")
        if value not in SUPPORTED_REQUIREMENTS:
            raise _error(
                source,
                _find_line(text, [re.escape(":" + value)]),
                f"requirement :{value} is not supported (only :strips, :typing, "
                ":negative-preconditions, :conditional-effects)",
            )


def _literals(formula, source: str, text: str, start: int, where: str) -> list[Literal]:
    """Flatten a conjunction of (possibly negated) atoms; reject anything richer."""
    from pddl.logic.base import And, Not
    from pddl.logic.predicates import Predicate

    if formula is None:
        return []
    if isinstance(formula, And):
        return [lit for op in formula.operands for lit in _literals(op, source, text, start, where)]
    if isinstance(formula, Not) and isinstance(formula.argument, Predicate):
        return [Literal(_atom(formula.argument), False)]
    if isinstance(formula, Predicate):
        return [Literal(_atom(formula))]
    keyword = type(formula).__name__.lower()
    raise _error(
        source,
        _find_line(text, [r"\(\s*(or|imply|exists|forall|when|=)\b"], start),
        f"{where} uses {keyword}; only conjunctions of literals are supported",
    )


def _effects(formula, source: str, text: str, start: int, where: str):
    """An effect: its plain literals and its ``(when LITERAL EFFECTS)`` parts."""
    from pddl.logic.base import And
    from pddl.logic.effects import When

    parts = formula.operands if isinstance(formula, And) else ([] if formula is None else [formula])
    plain: list[Literal] = []
    conditional: list[ConditionalEffect] = []
    for part in parts:
        if not isinstance(part, When):
            plain += _literals(part, source, text, start, where)
            continue
        condition = _literals(part.condition, source, text, start, where + " condition")
        if len(condition) != 1:
            raise _error(
                source,
                _find_line(text, [r"\(\s*when\b"], start),
                f"{where}: a (when ...) condition must be one literal",
            )
        for effect in _literals(part.effect, source, text, start, where):
            conditional.append(ConditionalEffect(condition[0], effect))
    return plain, conditional


def _atom(predicate) -> Atom:
    args = []
    for term in predicate.terms:
        text = _name(term.name)
        args.append("?" + text if type(term).__name__ == "Variable" else text)
    return atom(_name(predicate.name), *args)


def _action_spans(text: str) -> dict[str, int]:
    return {
        m.group(1).lower(): m.start()
        for m in re.finditer(r"\(\s*:action\s+([^\s()]+)", text, re.IGNORECASE)
    }


def _program_ids(text: str) -> dict[str, str]:
    pattern = re.escape(PROGRAM_COMMENT) + r"\s*(\S+)\s*\n\s*\(\s*:action\s+([^\s()]+)"
    return {m.group(2).lower(): m.group(1) for m in re.finditer(pattern, text, re.IGNORECASE)}


def parse_domain(text: str, source: str = "<domain>") -> Domain:
    parsed = _parse(text, source, _domain_parser())
    _check_requirements(parsed.requirements, text, source)
    parents = {
        _name(k): _name(v) if v is not None else PDDL_ROOT_TYPE for k, v in parsed.types.items()
    }
    for parent in set(parents.values()) - set(parents) - {PDDL_ROOT_TYPE}:
        parents[parent] = PDDL_ROOT_TYPE  # a type named only as a parent is declared implicitly
    try:
        types = TypeHierarchy.of(parents)
    except ModelError as error:
        raise _error(source, _find_line(text, [r"\(:types"]), str(error)) from None
    predicates = []
    for p in sorted(parsed.predicates, key=lambda p: _name(p.name)):
        params = tuple(
            TypedName(
                "?" + _name(t.name), _type_of(t.type_tags, source, text, f"predicate {p.name}")
            )
            for t in p.terms
        )
        predicates.append(PredicateSignature(_name(p.name), params))
    constants = tuple(
        TypedName(_name(c.name), _type_of(c.type_tags, source, text, f"constant {c.name}"))
        for c in parsed.constants
    )
    try:
        domain = Domain(_name(parsed.name), types, tuple(predicates), (), constants)
    except ModelError as error:
        raise _error(
            source, _find_line(text, [r"\(:predicates", r"\(:types"]), str(error)
        ) from None
    starts = _action_spans(text)
    programs = _program_ids(text)
    for parsed_action in sorted(parsed.actions, key=lambda a: _name(a.name)):
        name = _name(parsed_action.name)
        start = starts.get(name, 0)
        where = f"action {name}"
        params = tuple(
            TypedName("?" + _name(v.name), _type_of(v.type_tags, source, text, where))
            for v in parsed_action.parameters
        )
        pre = _literals(parsed_action.precondition, source, text, start, where + " precondition")
        effects, conditional = _effects(
            parsed_action.effect, source, text, start, where + " effect"
        )
        try:
            action = Action(
                name,
                params,
                tuple(pre),
                tuple(e.atom for e in effects if e.positive),
                tuple(e.atom for e in effects if not e.positive),
                programs.get(name),
                tuple(conditional),
            )
            domain = domain.with_action(action)
        except ModelError as error:
            raise _error(source, _locate(text, error, start), str(error)) from None
    return domain


def _locate(text: str, error: ModelError, start: int) -> int:
    """Line of the atom an error is about, searched from ``start`` on."""
    if error.atom is not None:
        return _find_line(text, [_atom_pattern(error.atom)], start)
    if error.subject is not None:
        return _find_line(text, [_word_pattern(error.subject)], start)
    return _line_at(text, start)


def _word_pattern(word: str) -> str:
    return r"(?<![\w\-?])" + re.escape(word) + r"(?![\w\-])"


def parse_problem(text: str, source: str = "<problem>", domain: Domain | None = None) -> Problem:
    """Parse a problem; with ``domain``, also check it against the domain."""
    parsed = _parse(text, source, _problem_parser())
    objects = tuple(
        TypedName(_name(o.name), _type_of(o.type_tags, source, text, f"object {o.name}"))
        for o in parsed.objects
    )
    init = []
    for fact in parsed.init:
        literals = _literals(fact, source, text, 0, "the initial state")
        if not literals[0].positive:
            raise _error(
                source,
                _find_line(text, [r"\(:init"]),
                "the initial state lists a negated fact; list only true facts",
            )
        init.append(literals[0].atom)
    goal_start = text.lower().find("(:goal")
    goals = _literals(parsed.goal, source, text, max(goal_start, 0), "the goal")
    try:
        problem = Problem(
            _name(parsed.name), _name(parsed.domain_name), objects, frozenset(init), tuple(goals)
        )
        if domain is not None:
            problem.check_against(domain)
    except ModelError as error:
        start = goal_start if str(error).startswith("goal") and goal_start >= 0 else 0
        raise _error(source, _locate(text, error, start), str(error)) from None
    return problem


def parse_plan(text: str, source: str = "<plan>") -> tuple[PlanStep, ...]:
    """A plan, one ``(action arg ...)`` a line; ``;`` starts a comment."""
    steps = []
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.split(";", 1)[0].strip()
        if not line:
            continue
        try:
            if not line.startswith("("):
                raise ModelError("bad-step", "no parenthesis")
            steps.append(PlanStep.parse(line))
        except ModelError:
            raise _error(source, number, f"expected '(action arg ...)', got {line!r}") from None
    return tuple(steps)


def _read(path: str | Path) -> tuple[str, str]:
    path = Path(path)
    try:
        return path.read_text(), str(path)
    except OSError as error:
        raise UserInputError(f"{path}: cannot read ({error.strerror})") from None


def read_domain(path: str | Path) -> Domain:
    return parse_domain(*_read(path))


def read_problem(path: str | Path, domain: Domain | None = None) -> Problem:
    text, source = _read(path)
    return parse_problem(text, source, domain)


def read_plan(path: str | Path) -> tuple[PlanStep, ...]:
    return parse_plan(*_read(path))
