"""Why a plan is physically wrong, in plain words, even when every step's preconditions
hold in the taught model (e.g. a move taught without "nothing is on the target")."""

from __future__ import annotations

from iropro_drake.planning.model import Action, Domain, Literal, ModelError, Problem
from iropro_drake.planning.plans import PlanStep, apply, bind, ground, unmet
from iropro_drake.planning.words import Hint, say, say_object
from iropro_drake.world import Atom


def _on_pairs(atoms) -> list[tuple[str, str]]:
    return [tuple(a.args) for a in atoms if a.predicate == "on" and len(a.args) == 2]


def _support_parameter(action: Action, block: str, support: str, binding) -> str | None:
    """The parameter of ``action`` that stands for ``support`` in its (on ?x ?y) effect."""
    for effect in action.add_effects:
        if effect.predicate == "on" and ground(effect, binding).args == (block, support):
            return effect.args[1]
    return None


def _covered_support(
    index: int, step: PlanStep, action: Action, binding, state: frozenset[Atom]
) -> Hint | None:
    """A hint if the step puts a block on a support something else is already on."""
    after = apply(action, binding, state)
    new = [
        (block, support)
        for block, support in _on_pairs(after)
        if Atom(predicate="on", args=(block, support)) not in state
    ]
    for block, support in new:
        others = sorted(t for t, b in _on_pairs(after) if b == support and t != block)
        if not others:
            continue
        parameter = _support_parameter(action, block, support, binding)
        fix = (
            f" Add the precondition (clear {parameter}) to {action.name}."
            if parameter and parameter.startswith("?")
            else ""
        )
        return Hint(
            "support-not-clear",
            f"The plan is wrong at step {index} {step}: it puts {say_object(block)} on "
            f"{say_object(support)}, but {say_object(others[0])} is already on "
            f"{say_object(support)}, and two things cannot be on one support. The action "
            f"{action.name} does not check that its target is free.{fix}",
            action=action.name,
            object=block,
            predicate="on",
            fact=f"(on {block} {support})",
            step=index,
        )
    return None


def review_plan(domain: Domain, problem: Problem, plan) -> tuple[Hint, ...]:
    """Replay ``plan`` (PlanSteps) and say what is wrong with it; empty when it is right.

    The first problem ends the review: a step that does not fit the domain or whose
    precondition fails, a step that puts a block where something already is, or goals
    not reached at the end."""
    state = frozenset(problem.init)
    for index, step in enumerate(plan, start=1):
        try:
            action, binding = bind(domain, problem, step)
        except ModelError as error:
            return (Hint("bad-step", f"Step {index} {error}.", action=step.action, step=index),)
        missing = unmet(action.preconditions, state, binding)
        if missing:
            failed = Literal(ground(missing[0].atom, binding), missing[0].positive)
            return (
                Hint(
                    "precondition-fails",
                    f"The plan is wrong at step {index} {step}: {action.name} needs "
                    f"'{say(failed)}', which does not hold then.",
                    action=action.name,
                    predicate=failed.atom.predicate,
                    fact=str(failed),
                    step=index,
                ),
            )
        covered = _covered_support(index, step, action, binding, state)
        if covered:
            return (covered,)
        state = apply(action, binding, state)
    left = unmet(problem.goals, state)
    if left:
        return (
            Hint(
                "goals-not-reached",
                f"After the plan's {len(plan)} step(s), '{say(left[0])}' is still not true.",
                predicate=left[0].atom.predicate,
                fact=str(left[0]),
            ),
        )
    return ()
