"""Plans and their symbolic replay: apply each step, report the first thing that fails."""

from __future__ import annotations

from dataclasses import dataclass

from iropro_drake.planning.model import Action, Domain, Literal, ModelError, Problem, display_type
from iropro_drake.world import Atom


@dataclass(frozen=True)
class PlanStep:
    """One ground action, e.g. ``(move base1 posa posb)``."""

    action: str
    args: tuple[str, ...] = ()

    @classmethod
    def parse(cls, text: str) -> PlanStep:
        """A step as a plan writes it, ``(move cube1 posc posb)``: any letter case (PDDL's
        is none), the parentheses may be left out; ModelError "bad-step" if it is none."""
        inner = text.strip()
        if inner.startswith("(") and inner.endswith(")"):
            inner = inner[1:-1]
        words = inner.lower().split()
        if not words or "(" in inner or ")" in inner:
            raise ModelError(
                "bad-step", f"cannot read {text!r}: write a step like (move cube1 posc posb)"
            )
        return cls(words[0], tuple(words[1:]))

    def to_pddl(self) -> str:
        return "(" + " ".join((self.action, *self.args)) + ")"

    def __str__(self) -> str:
        return self.to_pddl()


@dataclass(frozen=True)
class PlanCheck:
    """The result of replaying a plan: ``valid``, or where and why it fails.

    ``step`` is the 1-based index of the failing step (None when all steps apply but goals
    are missing); ``failed`` is the precondition that does not hold there, or the goals
    not reached at the end; ``message`` says it in words.
    """

    valid: bool
    message: str
    step: int | None = None
    failed: tuple[Literal, ...] = ()
    final_state: frozenset[Atom] = frozenset()


def ground(a: Atom, binding: dict[str, str]) -> Atom:
    return Atom(predicate=a.predicate, args=tuple(binding.get(t, t) for t in a.args))


def bind(domain: Domain, problem: Problem, step: PlanStep) -> tuple[Action, dict[str, str]]:
    """The action a step names and its variable binding; ModelError if it does not fit."""
    action = domain.action(step.action)
    if len(step.args) != len(action.parameters):
        raise ModelError(
            "wrong-arity",
            f"{step}: {action.name} takes {len(action.parameters)} argument(s), "
            f"got {len(step.args)}",
        )
    types = {**domain.constant_types, **problem.object_types}
    for arg, param in zip(step.args, action.parameters, strict=True):
        if arg not in types:
            raise ModelError("unknown-object", f"{step}: there is no object {arg}")
        if not domain.types.is_subtype(types[arg], param.type):
            raise ModelError(
                "type-mismatch",
                f"{step}: {param.name.removeprefix('?')} must be {display_type(param.type)}, "
                f"but {arg} is {display_type(types[arg])}",
            )
    return action, {p.name: arg for p, arg in zip(action.parameters, step.args, strict=True)}


def unmet(literals, state: frozenset[Atom], binding: dict[str, str] | None = None) -> list:
    binding = binding or {}
    return [lit for lit in literals if (ground(lit.atom, binding) in state) != lit.positive]


def apply(action: Action, binding: dict[str, str], state: frozenset[Atom]) -> frozenset[Atom]:
    """The state after one step; conditions of conditional effects are read in ``state``
    (before the step) and, as in PDDL, adds win over deletes."""
    deleted = {ground(a, binding) for a in action.del_effects}
    added = {ground(a, binding) for a in action.add_effects}
    for conditional in action.conditional_effects:
        if not unmet((conditional.condition,), state, binding):
            effect = ground(conditional.effect.atom, binding)
            (added if conditional.effect.positive else deleted).add(effect)
    return frozenset((state - deleted) | added)


def validate_plan(domain: Domain, problem: Problem, plan) -> PlanCheck:
    """Replay ``plan`` (PlanSteps) from the initial state; the first failure wins."""
    state = frozenset(problem.init)
    for index, step in enumerate(plan, start=1):
        try:
            action, binding = bind(domain, problem, step)
        except ModelError as error:
            return PlanCheck(False, f"step {index} {error}", index, (), state)
        missing = unmet(action.preconditions, state, binding)
        if missing:
            first = Literal(ground(missing[0].atom, binding), missing[0].positive)
            return PlanCheck(
                False,
                f"step {index} {step}: precondition {first} does not hold",
                index,
                (first,),
                state,
            )
        state = apply(action, binding, state)
    missing_goals = tuple(unmet(problem.goals, state))
    if missing_goals:
        listed = " ".join(str(g) for g in missing_goals)
        return PlanCheck(False, f"goals not reached: {listed}", None, missing_goals, state)
    return PlanCheck(True, f"valid plan of {len(plan)} step(s)", None, (), state)
