"""Why is there no plan, or the wrong plan? Specific hints in plain words.

``review(domain, problem)`` returns structured hints: a code, the message a
non-programmer reads, and the action / predicate / object / type / fact at fault so a GUI
can highlight them. The checks, in order: goals naming objects or predicates that do not
exist, goals that contradict each other, goals already true, goals no action can make
true (with the parameter type that blocks it), actions whose parameter types match no
object, actions that can never be applied (with the precondition that never holds),
goals out of the arms' reach (naming arm and landmark), and goals unreachable even when
delete effects are ignored (with the first missing fact). ``plan_review.review_plan``
says why a given plan is physically wrong.
"""

from __future__ import annotations

import dataclasses
import time

from iropro_drake.planning.edits import state_problems
from iropro_drake.planning.hold_hints import cannot_hold
from iropro_drake.planning.model import (
    PDDL_ROOT_TYPE,
    Action,
    Domain,
    Literal,
    Problem,
    display_type,
    is_variable,
)
from iropro_drake.planning.plans import ground
from iropro_drake.planning.reach import is_reach
from iropro_drake.planning.reach_hints import out_of_reach
from iropro_drake.planning.relaxed import (
    MAX_GROUND_ACTIONS,
    Grounding,
    relaxed_reachable,
    unify,
)
from iropro_drake.planning.words import Hint, ordinal, say, say_object
from iropro_drake.world import Atom

__all__ = ["Hint", "explain", "review", "say", "say_object"]


# --------------------------------------------------------------------------- checks


def _bad_goals(domain: Domain, grounding: Grounding, goals) -> list[tuple[Literal, Hint]]:
    """Goals with an unknown predicate, the wrong number of arguments or unknown objects."""
    bad = []
    for goal in goals:
        a = goal.atom
        signature = domain.predicate_table.get(a.predicate)
        if signature is None:
            known = ", ".join(sorted(domain.predicate_table))
            message = (
                f"The goal {goal} uses '{a.predicate}', which the domain does not define "
                f"(it knows: {known})."
            )
            bad.append(
                (goal, Hint("unknown-predicate", message, predicate=a.predicate, fact=str(goal)))
            )
        elif len(a.args) != signature.arity:
            message = (
                f"The goal {goal} gives '{a.predicate}' {len(a.args)} object(s); it takes "
                f"{signature.arity}."
            )
            bad.append((goal, Hint("wrong-arity", message, predicate=a.predicate, fact=str(goal))))
        else:
            for obj in a.args:
                if obj not in grounding.types:
                    message = (
                        f"The goal '{say(goal)}' mentions {say_object(obj)}, which is not in "
                        "the scene. Check its name, or add it to the scene."
                    )
                    bad.append(
                        (
                            goal,
                            Hint(
                                "unknown-object",
                                message,
                                object=obj,
                                predicate=a.predicate,
                                fact=str(goal),
                            ),
                        )
                    )
    return bad


def _contradictions(problem: Problem) -> list[Hint]:
    hints = []
    positive = {g.atom for g in problem.goals if g.positive}
    for g in problem.goals:
        if not g.positive and g.atom in positive:
            hints.append(
                Hint(
                    "contradictory-goals",
                    f"The goals ask for both '{say(g.atom)}' and '{say(g)}'; remove one of them.",
                    predicate=g.atom.predicate,
                    fact=str(g.atom),
                )
            )
    for _, message in state_problems(positive, "in the goal", say_object):
        hints.append(
            Hint(
                "contradictory-goals",
                f"{message[0].upper()}{message[1:]}; these goals cannot all be true at once.",
                predicate="on",
            )
        )
    for top, below in (a.args for a in positive if a.predicate == "on" and len(a.args) == 2):
        if top == below:
            hints.append(
                Hint(
                    "contradictory-goals",
                    f"The goal asks for {say_object(top)} to be on itself.",
                    object=top,
                    predicate="on",
                )
            )
    return hints


def _already_true(problem: Problem) -> list[Hint]:
    return [
        Hint(
            "goal-already-true",
            f"'{say(g)}' is already true in the scene, so this goal needs no action.",
            predicate=g.atom.predicate,
            fact=str(g),
        )
        for g in problem.goals
        if (g.atom in problem.init) == g.positive
    ]


def _common_type(domain: Domain, a: str, b: str) -> str:
    for t in domain.types.ancestors(a):
        if domain.types.is_subtype(b, t):
            return t
    return PDDL_ROOT_TYPE


def _no_achiever(domain: Domain, problem: Problem, grounding: Grounding) -> list[Hint]:
    hints = []
    for goal in problem.goals:
        if (goal.atom in problem.init) == goal.positive:
            continue
        blocked = []
        achievable = False
        for action in domain.actions:
            effects = [
                *(action.add_effects if goal.positive else action.del_effects),
                *(
                    c.effect.atom
                    for c in action.conditional_effects
                    if c.effect.positive == goal.positive
                ),
            ]
            for effect in effects:
                if effect.predicate != goal.atom.predicate:
                    continue
                failure = unify(effect, goal.atom, action, grounding)
                if failure is None:
                    achievable = True
                    break
                if failure[0] >= 0:
                    blocked.append((action, failure))
            if achievable:
                break
        if achievable:
            continue
        hints.append(_no_achiever_hint(domain, goal, blocked, grounding))
    return hints


def _no_achiever_hint(domain: Domain, goal: Literal, blocked, grounding: Grounding) -> Hint:
    head = f"No action can make '{say(goal)}' true"
    if not blocked:
        kind = "adds" if goal.positive else "removes"
        return Hint(
            "no-achiever",
            f"{head}: no action {kind} '{goal.atom.predicate}' facts. Teach an action that does.",
            predicate=goal.atom.predicate,
            fact=str(goal),
        )
    action, (index, obj) = blocked[0]
    param = action.parameters[index]
    obj_type = grounding.types[obj]
    wider = _common_type(domain, param.type, obj_type)
    return Hint(
        "no-achiever",
        f"{head}: {action.name} only takes objects of type {display_type(param.type)} as its "
        f"{ordinal(index)} parameter ({param.name}), and {say_object(obj)} is "
        f"{display_type(obj_type)}. Change its {ordinal(index)} parameter to "
        f"{display_type(wider)}.",
        action=action.name,
        predicate=goal.atom.predicate,
        object=obj,
        type=param.type,
        fact=str(goal),
    )


def _unusable_actions(domain: Domain, grounding: Grounding) -> list[Hint]:
    hints = []
    for action in domain.actions:
        for index, param in enumerate(action.parameters):
            if not grounding.candidates(param):
                hints.append(
                    Hint(
                        "no-matching-object",
                        f"{action.name} can never be used here: its {ordinal(index)} parameter "
                        f"({param.name}) must be {display_type(param.type)}, and the scene has "
                        f"no {display_type(param.type)}.",
                        action=action.name,
                        type=param.type,
                    )
                )
                break
    return hints


def _never_applicable(domain: Domain, grounding: Grounding, reached) -> list[Hint]:
    hints = []
    for action in domain.actions:
        if grounding.count(action) == 0:
            continue
        positive = [lit for lit in action.preconditions if lit.positive]
        applicable = any(
            all(ground(lit.atom, b) in reached for lit in positive)
            for b in grounding.bindings(action)
        )
        if applicable:
            continue
        never = [
            lit
            for lit in positive
            if not any(ground(lit.atom, b) in reached for b in grounding.bindings(action))
        ]
        if any(is_reach(lit.atom.predicate) for lit in never):
            continue  # no arm reach: the out-of-reach hint says it in the user's words
        if never:
            hints.append(
                Hint(
                    "never-applicable",
                    f"{action.name} can never be applied: its precondition '{say(never[0])}' "
                    "is never true for any objects in the scene. Remove or change it.",
                    action=action.name,
                    predicate=never[0].atom.predicate,
                    fact=str(never[0]),
                )
            )
        else:
            hints.append(
                Hint(
                    "never-applicable",
                    f"{action.name} can never be applied: its preconditions never hold at the "
                    "same time in this scene.",
                    action=action.name,
                )
            )
    return hints


def _missing_fact(domain, grounding, reached, goal: Atom) -> tuple[Action, Literal] | None:
    """For an unreachable goal: an achiever and its first precondition never reached."""
    for action in domain.actions:
        for effect in action.add_effects:
            if effect.predicate != goal.predicate or unify(effect, goal, action, grounding):
                continue
            fixed = {t: o for t, o in zip(effect.args, goal.args, strict=True) if is_variable(t)}
            for lit in action.preconditions:
                if lit.positive and all(t in fixed or not is_variable(t) for t in lit.atom.args):
                    fact = ground(lit.atom, fixed)
                    if fact not in reached:
                        return action, Literal(fact)
            for lit in action.preconditions:
                if lit.positive and not any(
                    ground(lit.atom, {**b, **fixed}) in reached for b in grounding.bindings(action)
                ):
                    return action, lit
    return None


def _relaxed_unreachable(domain, problem, grounding, reached, already: set[str]) -> list[Hint]:
    hints = []
    for goal in problem.goals:
        if not goal.positive or goal.atom in reached or str(goal) in already:
            continue
        found = _missing_fact(domain, grounding, reached, goal.atom)
        if found:
            action, missing = found
            detail = (
                f" {action.name} could make it true, but needs '{say(missing)}', "
                "which never becomes true."
            )
        else:
            detail = ""
        hints.append(
            Hint(
                "unreachable-goal",
                f"'{say(goal)}' can never be reached, even ignoring what actions undo.{detail}",
                action=found[0].name if found else None,
                predicate=goal.atom.predicate,
                fact=str(found[1]) if found else str(goal),
            )
        )
    return hints


def review(domain: Domain, problem: Problem) -> tuple[Hint, ...]:
    """All hints for a problem, most basic first; empty when nothing looks wrong."""
    grounding = Grounding(domain, problem)
    bad = _bad_goals(domain, grounding, problem.goals)
    hints = [hint for _, hint in bad]
    # The other checks look only at goals that make sense.
    unusable = {goal for goal, _ in bad}
    problem = dataclasses.replace(
        problem, goals=tuple(g for g in problem.goals if g not in unusable)
    )
    hints += _contradictions(problem)
    hints += _already_true(problem)
    achiever_hints = _no_achiever(domain, problem, grounding)
    hints += achiever_hints
    hints += _unusable_actions(domain, grounding)
    if grounding.total() <= MAX_GROUND_ACTIONS:
        reached = relaxed_reachable(grounding, problem.init, domain.actions)
        reach_hints = out_of_reach(domain, problem, grounding, reached)
        reach_hints += cannot_hold(domain, problem, grounding, reached)
        hints += reach_hints
        hints += _never_applicable(domain, grounding, reached)
        explained = {h.fact for h in (*achiever_hints, *reach_hints)}
        hints += _relaxed_unreachable(domain, problem, grounding, reached, explained)
    return tuple(hints)


NON_BLOCKING = {"goal-already-true", "no-matching-object"}
MIN_PLANNER_S = 0.05  # below this a planner run cannot even start


def _timeout_hint(timeout_s: float) -> Hint:
    return Hint(
        "timeout",
        f"The planner found no plan within {timeout_s:g} s. "
        "Allow it more time, or try with fewer objects.",
    )


def explain(
    domain: Domain,
    problem: Problem,
    *,
    timeout_s: float = 30.0,
    shown_timeout_s: float | None = None,
) -> tuple[Hint, ...]:
    """``review``'s hints; when none of them blocks planning, also the planner's verdict.

    ``timeout_s`` bounds the whole call: the planner gets what the review left of it.
    ``shown_timeout_s`` is the bound the time-out hint names (default ``timeout_s``)."""
    from iropro_drake.planning.planner import Solved, TimedOut, Unsolvable, solve

    started = time.monotonic()
    shown = timeout_s if shown_timeout_s is None else shown_timeout_s
    hints = review(domain, problem)
    if any(h.code not in NON_BLOCKING for h in hints):
        return hints
    left = timeout_s - (time.monotonic() - started)
    if left < MIN_PLANNER_S:
        return (*hints, _timeout_hint(shown))
    outcome = solve(domain, problem, timeout_s=left)
    if isinstance(outcome, Solved):
        steps = ", ".join(step.to_pddl() for step in outcome.plan[:5])
        more = " ..." if outcome.length > 5 else ""
        final = Hint(
            "plan-found",
            f"A plan of {outcome.length} step(s) exists: {steps}{more}. "
            "If it is the wrong plan, add the precondition it ignores.",
        )
    elif isinstance(outcome, Unsolvable):
        final = Hint(
            "no-plan",
            "Each goal can be reached on its own, but no sequence of actions reaches them "
            "all: the actions get in each other's way (for example, there is no free place "
            "to put a block down). Make an action more general (a parameter to ELEMENT), "
            "or free a position.",
        )
    elif isinstance(outcome, TimedOut):
        final = _timeout_hint(shown)
    else:
        final = Hint("planner-error", f"The planner could not run: {outcome.message}")
    return (*hints, final)
