"""Why is there no plan, or the wrong plan? Specific hints in plain words.

``review(domain, problem)`` returns structured hints: a code, the message a
non-programmer reads, and the action / predicate / object / type / fact at fault so a GUI
can highlight them. The checks, in order: goals naming objects or predicates that do not
exist, goals that contradict each other, goals already true, goals no action can make
true (with the parameter type that blocks it), actions whose parameter types match no
object, actions that can never be applied (with the precondition that never holds),
goals out of the arms' reach (naming arm and landmark), and goals unreachable even when
delete effects are ignored (with the first missing fact): symptoms. ``explain`` is what
users read: it puts excuses (``excuses``: the smallest changes that make a plan exist)
before symptoms, and says what a plan breaks (``plan_review``).
"""

from __future__ import annotations

import dataclasses
import time

from iropro_drake.planning.edits import state_problems
from iropro_drake.planning.excuse_words import excuse_hint
from iropro_drake.planning.excuses import (
    find_excuses,
    forbidden_goals,
    gripper_refuses,
    relaxed_solvable,
)
from iropro_drake.planning.hold import is_hold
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
from iropro_drake.planning.plan_review import review_plan
from iropro_drake.planning.plans import ground
from iropro_drake.planning.reach import is_reach
from iropro_drake.planning.reach_hints import out_of_reach
from iropro_drake.planning.relaxed import (
    MAX_GROUND_ACTIONS,
    Grounding,
    relaxed_reachable,
    unify,
)
from iropro_drake.planning.words import Hint, counted, ordinal, say, say_differences, say_object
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
        achievable = refused = False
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
                if (
                    failure is None
                    and goal.positive
                    and gripper_refuses(action, effect, goal.atom, problem.init)
                ):
                    refused = True
                elif failure is None:
                    achievable = True
                    break
                elif failure[0] >= 0:
                    blocked.append((action, failure))
            if achievable:
                break
        if achievable or (refused and not blocked):
            continue  # a gripper that cannot hold it: the cannot-hold hint says so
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
        if any(is_reach(lit.atom.predicate) or is_hold(lit.atom.predicate) for lit in never):
            continue  # no reach or grip: the out-of-reach / cannot-hold hints say it
        if never:
            hints.append(
                Hint(
                    "never-applicable",
                    f"{action.name} can never be applied: its precondition '{say(never[0])}' "
                    "is never true for any objects in the scene.",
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
            if gripper_refuses(action, effect, goal, reached):
                continue  # not an achiever: its gripper cannot hold the block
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


INPUT_PROBLEMS = {"unknown-predicate", "wrong-arity", "unknown-object", "contradictory-goals"}
NOT_A_REASON = {"goal-already-true"}  # a goal that holds never explains a missing plan
MIN_PLANNER_S = 0.05  # below this a planner run cannot even start
# What the GUI and the workcell give an explanation: excuses take a few planner calls
# (bench/explain.py measures them).
EXPLAIN_TIMEOUT_S = 10.0


def _timeout_hint(timeout_s: float) -> Hint:
    return Hint(
        "timeout",
        f"The planner found no plan within {timeout_s:g} s. "
        "Allow it more time, or try with fewer objects.",
    )


def _surprise(problem: Problem, expected) -> list[Hint]:
    """What the camera sees (the problem's initial state) that was not expected."""
    if expected is None:
        return []
    found = say_differences(expected, problem.init)
    if not found:
        return []
    return [
        Hint(
            "camera-differs",
            "The camera sees something other than what was expected: " + "; ".join(found) + ".",
            predicate="on",
        )
    ]


def _plan_hints(domain, problem, plan, history) -> tuple[Hint, ...]:
    broken = review_plan(domain, problem, plan, history=history)
    if broken:
        return broken
    steps = ", ".join(step.to_pddl() for step in plan[:5]) + (" ..." if len(plan) > 5 else "")
    found = f"A plan of {counted(len(plan), 'step')} exists: {steps or 'nothing to do'}."
    return (Hint("plan-found", found),)


def _no_plan_hints(domain, problem, hints, history, left: float) -> tuple[Hint, ...]:
    """Goals the stacking rules forbid, said as the rule; else excuses when there are
    some; else the review's symptoms and the planner's verdict."""
    excuses = forbidden_goals(problem) or find_excuses(
        domain, problem, history=history, timeout_s=max(left, MIN_PLANNER_S))
    if excuses:
        return tuple(excuse_hint(domain, problem, e) for e in excuses)
    if hints:
        return tuple(hints)
    return (
        Hint(
            "no-plan",
            "Each goal can be reached on its own, but no sequence of actions reaches them "
            "all: the actions get in each other's way (for example, there is no free place "
            "to put a block down). Make an action more general (a parameter to ELEMENT), "
            "or free a position.",
        ),
    )


def explain(
    domain: Domain,
    problem: Problem,
    *,
    plan=None,
    history=(),
    expected=None,
    timeout_s: float = 30.0,
    shown_timeout_s: float | None = None,
) -> tuple[Hint, ...]:
    """The one explanation the CLI (``iropro explain``), the GUI's review and the
    workcell give, most useful first:

    1. ``expected`` (the state a plan expected; the problem's initial state is what the
       camera sees): what differs, in words, before anything else;
    2. goals that make no sense (unknown objects, contradictions): those alone;
    3. a ``plan`` (given, or found by the planner): what it breaks, step by step
       (``plan_review``), or that it exists;
    4. no plan: the cheapest excuses (``excuses``), each with its edits, grouped by what
       the user can do; failing those, the review's findings. Goals that already hold are
       never given as a reason.

    ``history``: the edits the user made (``excuses.EditLike``); none is undone.
    ``timeout_s`` bounds the whole call; ``shown_timeout_s`` is the bound a time-out hint
    names (default ``timeout_s``)."""
    from iropro_drake.planning.planner import Solved, TimedOut, Unsolvable, solve

    started = time.monotonic()
    shown = timeout_s if shown_timeout_s is None else shown_timeout_s
    history = tuple(history)
    first = _surprise(problem, expected)
    hints = [h for h in review(domain, problem) if h.code not in NOT_A_REASON]
    bad_input = [h for h in hints if h.code in INPUT_PROBLEMS]
    if bad_input:
        return (*first, *bad_input)
    if plan is not None:
        return (*first, *_plan_hints(domain, problem, tuple(plan), history))
    left = timeout_s - (time.monotonic() - started)
    if left < MIN_PLANNER_S:
        return (*first, _timeout_hint(shown))
    if relaxed_solvable(domain, problem):
        outcome = solve(domain, problem, timeout_s=left)
    else:  # not even reachable when deletes are ignored: no need to ask the planner
        outcome = Unsolvable("no relaxed plan", True, 0.0)
    left = timeout_s - (time.monotonic() - started)
    if isinstance(outcome, Solved):
        return (*first, *_plan_hints(domain, problem, outcome.plan, history))
    if isinstance(outcome, Unsolvable):
        return (*first, *_no_plan_hints(domain, problem, hints, history, left))
    if isinstance(outcome, TimedOut):
        return (*first, _timeout_hint(shown))
    return (*first, Hint("planner-error", f"The planner could not run: {outcome.message}"))
