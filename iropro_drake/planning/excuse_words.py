"""Excuses in plain words, grouped by what the user can do, as hints a GUI can apply."""

from __future__ import annotations

import dataclasses

from iropro_drake.planning.excuses import (
    ChangeKind,
    Excuse,
    UserCan,
    holds_against,
    stack_on,
)
from iropro_drake.planning.model import Domain, Problem, display_type, is_variable
from iropro_drake.planning.plans import PlanStep
from iropro_drake.planning.reach import arm_of
from iropro_drake.planning.reach_hints import REACH_POSE_WORDS
from iropro_drake.planning.words import Hint, ordinal, say, say_object
from iropro_drake.vocabulary import POSITION_TYPE
from iropro_drake.world import Atom


def listed(names, word: str = "and") -> str:
    names = list(names)
    if len(names) <= 1:
        return "".join(names)
    return f"{', '.join(names[:-1])} {word} {names[-1]}"


def _positions(names) -> str:
    """posb posc posm -> "position B, C or M"."""
    letters = [say_object(n).removeprefix("position ") for n in names]
    return f"position {listed(letters, 'or')}" if letters else "no position"


def plan_words(plan: tuple[PlanStep, ...], most: int = 5) -> str:
    steps = ", ".join(s.to_pddl() for s in plan[:most])
    return steps + (" ..." if len(plan) > most else "")


def _step_binding(domain: Domain, step: PlanStep) -> dict[str, str]:
    action = domain.action(step.action)
    return {p.name: a for p, a in zip(action.parameters, step.args, strict=True)}


def _taking(domain: Domain, problem: Problem, plan, change) -> str | None:
    """The object the changed parameter takes in the plan that its old type refused."""
    types = problem.object_types
    for step in plan:
        if step.action != change.action:
            continue
        obj = _step_binding(domain, step).get(change.parameter)
        if obj and not domain.types.is_subtype(types.get(obj, "object"), change.old_type):
            return obj
    return None


def _type_words(domain: Domain, problem: Problem, excuse: Excuse) -> str:
    parts = []
    for change in excuse.changes:
        action = domain.action(change.action)
        index = [p.name for p in action.parameters].index(change.parameter)
        part = (
            f"its {ordinal(index)} parameter ({change.parameter}) from "
            f"{display_type(change.old_type)} to {display_type(change.type)}"
        )
        obj = _taking(domain, problem, excuse.plan, change)
        if obj:
            kind = display_type(problem.object_types[obj])
            part += f", so that it can take {say_object(obj)} (a {kind})"
        parts.append(part)
    count = "one change" if len(parts) == 1 else f"{len(parts)} changes, all at once"
    return (
        f"Change {excuse.action} ({count}): {listed(parts)}. "
        f"Then the plan is: {plan_words(excuse.plan)}."
    )


def who_can_lift(domain: Domain, problem: Problem, obj: str) -> list[str]:
    """Actions that put something somewhere and whose type and one-argument conditions
    (what their gripper holds, the shape they expect) let them take ``obj``."""
    types = problem.object_types
    found = []
    for action in domain.actions:
        for effect in action.add_effects:
            if effect.predicate != "on" or not is_variable(effect.args[0]):
                continue
            param = action.parameter(effect.args[0])
            fits = obj in types and domain.types.is_subtype(types[obj], param.type)
            if fits and not holds_against(domain, action, param.name, obj, problem.init):
                found.append(action.name)
                break
    return found


def _first_use(domain: Domain, plan, facts: set[Atom]):
    """The first step whose preconditions use one of ``facts``, and that step's object."""
    for step in plan:
        binding = _step_binding(domain, step)
        action = domain.action(step.action)
        for lit in action.preconditions:
            ground = Atom(
                predicate=lit.atom.predicate,
                args=tuple(binding.get(t, t) for t in lit.atom.args),
            )
            if lit.positive and ground in facts:
                return step, step.args[0] if step.args else None
    return None, None


def _reach_words(domain: Domain, problem: Problem, excuse: Excuse) -> str:
    sentences = []
    for change in excuse.changes:
        if change.kind is not ChangeKind.ADD_FACTS:
            continue  # a type change the same excuse needs: said after the moves
        predicate = change.label
        arm = arm_of(predicate)
        position = change.facts[0].args[0]
        reached = sorted(
            a.args[0]
            for a in problem.init
            if a.predicate == predicate and problem.object_types.get(a.args[0]) == POSITION_TYPE
        )
        step, obj = _first_use(domain, excuse.plan, set(change.facts))
        who = ""
        if step is not None and obj is not None:
            lifters = who_can_lift(domain, problem, obj)
            if lifters == [step.action]:
                who = f"only {step.action} (the {arm} arm) can lift {say_object(obj)}, and "
            else:
                who = f"{step.action} (the {arm} arm) must lift {say_object(obj)}, and "
        stack = stack_on(problem.init, position)
        if stack:
            blocks = listed(say_object(b) for b in reversed(stack))
            advice = (
                f"move {blocks} (the stack on {say_object(position)}) where the {arm} arm "
                f"reaches ({_positions(reached)})"
            )
        else:
            advice = f"choose a place the {arm} arm reaches ({_positions(reached)})"
        sentences.append(
            f"{who}the {arm} arm cannot reach {say_object(position)} {REACH_POSE_WORDS}: {advice}"
        )
    text = "; ".join(sentences)
    text = text[0].upper() + text[1:] + "."
    types = tuple(c for c in excuse.changes if c.kind is ChangeKind.SET_TYPE)
    if types:
        also = _type_words(domain, problem, dataclasses.replace(excuse, changes=types))
        text += f" Also, {also[0].lower()}{also[1:]}"
    return text


def _stack_rule_words(problem: Problem, fact: Atom) -> str:
    top, below = fact.args
    types = problem.object_types
    allowed = sorted(
        a.args[1] for a in problem.init if a.predicate == "stackable" and a.args[0] == top
    )
    where = listed((say_object(o) for o in allowed), "or") or "nothing in the scene"
    return (
        f"a {display_type(types.get(top, 'object'))} may not stand on a "
        f"{display_type(types.get(below, 'object'))}: by the stacking rules "
        f"{say_object(top)} cannot be stacked on {say_object(below)} (it may go on {where})"
    )


def _goal_words(domain: Domain, problem: Problem, excuse: Excuse) -> str:
    sentences, dropped = [], []
    for change in excuse.changes:
        if change.kind is ChangeKind.DROP_GOAL:
            dropped.append(f"'{say(change.goal)}'")
        elif change.kind is ChangeKind.ADD_FACTS and change.label == "stackable":
            sentences.append(_stack_rule_words(problem, change.facts[0]))
        elif change.kind is ChangeKind.ADD_FACTS:
            sentences.append(
                f"'{say(change.facts[0])}' does not hold, and the robot or the rules decide it"
            )
        elif change.kind is ChangeKind.SET_TYPE:
            sentences.append(
                f"{change.action}'s {change.parameter} would also have to be "
                f"{display_type(change.type)}"
            )
    if dropped:
        steps = plan_words(excuse.plan) or "nothing"
        sentences.append(f"without the goal {listed(dropped)} a plan exists ({steps})")
        advice = "Give that goal up, or ask for something else."
    else:
        advice = "Choose another goal."
    text = "; ".join(sentences)
    return f"{text[0].upper()}{text[1:]}. {advice}"


def say_excuse(domain: Domain, problem: Problem, excuse: Excuse) -> str:
    if excuse.user_can is UserCan.EDIT_ACTION:
        return _type_words(domain, problem, excuse)
    if excuse.user_can is UserCan.MOVE_BLOCKS:
        return _reach_words(domain, problem, excuse)
    return _goal_words(domain, problem, excuse)


def excuse_hint(domain: Domain, problem: Problem, excuse: Excuse) -> Hint:
    first = excuse.changes[0]
    fact = first.facts[0] if first.facts else (first.goal.atom if first.goal else None)
    return Hint(
        "excuse",
        say_excuse(domain, problem, excuse),
        action=excuse.action,
        predicate=fact.predicate if fact else None,
        object=fact.args[0] if fact and fact.args else None,
        type=first.type,
        fact=str(fact) if fact else None,
        edits=tuple(c.payload() for c in excuse.changes),
        group=excuse.user_can.value,
    )
