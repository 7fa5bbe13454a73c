"""Why a plan is physically wrong, in plain words, even when every step's preconditions
hold in the taught model (e.g. a move taught without "nothing is on the target"): for
each step, what its effects do that no demonstration did (put a block on a support that
is not clear, on something the stacking rules forbid, move a block with something on
it), with the condition that would forbid it as an edit a GUI can apply."""

from __future__ import annotations

from dataclasses import dataclass

from iropro_drake.planning.model import Action, Domain, Literal, ModelError, Problem, atom, lit
from iropro_drake.planning.plans import PlanStep, apply, bind, ground, unmet
from iropro_drake.planning.words import Hint, counted, say, say_object
from iropro_drake.world import Atom


def _on_pairs(atoms) -> list[tuple[str, str]]:
    return [tuple(a.args) for a in atoms if a.predicate == "on" and len(a.args) == 2]


@dataclass(frozen=True)
class Breach:
    """What one step does that no demonstration did, and the condition that forbids it:
    ``condition`` over the action's parameters, e.g. (clear ?to)."""

    code: str
    words: str
    block: str
    condition: Literal | None


def _parameter_of(action: Action, binding, obj: str, position: int) -> str | None:
    """The parameter that stands for ``obj`` as argument ``position`` of an (on ..) add or
    delete effect."""
    for effect in (*action.add_effects, *action.del_effects):
        if effect.predicate == "on" and ground(effect, binding).args[position] == obj:
            term = effect.args[position]
            return term if term.startswith("?") else None
    return None


def _breaches(action: Action, binding, state: frozenset[Atom], stack_rules: bool):
    """The three things a pick-and-place step must not do (no demonstration did them):
    put a block on a support that is not clear, put it where the stacking rules forbid,
    move a block that has something on it."""
    after = apply(action, binding, state)
    added = [p for p in _on_pairs(after) if Atom(predicate="on", args=p) not in state]
    removed = [p for p in _on_pairs(state) if Atom(predicate="on", args=p) not in after]
    for block, support in added:
        others = sorted(t for t, b in _on_pairs(state) if b == support and t != block)
        to = _parameter_of(action, binding, support, 1)
        obj = _parameter_of(action, binding, block, 0)
        if others:
            yield Breach(
                "support-not-clear",
                f"puts {say_object(block)} on {say_object(support)} while "
                f"{say_object(others[0])} is still there (two things cannot be on one support)",
                block,
                lit("clear", to) if to else None,
            )
        if stack_rules and atom("stackable", block, support) not in state:
            yield Breach(
                "not-stackable",
                f"puts {say_object(block)} on {say_object(support)}, which the stacking rules "
                f"forbid ({_rule_words(state, support)})",
                block,
                lit("stackable", obj, to) if obj and to else None,
            )
    for block, _support in removed:
        covering = sorted(t for t, b in _on_pairs(state) if b == block)
        obj = _parameter_of(action, binding, block, 0)
        if covering:
            yield Breach(
                "moves-covered-block",
                f"moves {say_object(block)} while {say_object(covering[0])} is on it",
                block,
                lit("clear", obj) if obj else None,
            )


def _rule_words(state: frozenset[Atom], support: str) -> str:
    if not any(a.predicate == "stackable" and a.args[1] == support for a in state):
        return f"nothing may stand on {say_object(support)}"
    return f"not everything may stand on {say_object(support)}"


def _removed_by_user(history) -> set[tuple[str, Literal]]:
    """Preconditions the user took out: never suggested back."""
    from iropro_drake.planning.edits import parse_literal

    removed = set()
    for edit in history:
        if edit.operation == "remove_precondition" and len(edit.args) >= 2:
            literal = edit.args[1]
            literal = parse_literal(literal) if isinstance(literal, str) else literal
            removed.add((edit.args[0].lower(), literal))
    return removed


def fix_edits(action: Action, condition: Literal) -> tuple[dict, ...]:
    """The edits that add ``condition`` to ``action`` and keep it sane: a target that
    must be clear also stops being clear once something is put on it."""
    found = []
    target = condition.atom.args[0] if condition.atom.predicate == "clear" else None
    covers = any(e.predicate == "on" and e.args[1] == target for e in action.add_effects)
    if target and covers and condition.atom not in action.del_effects:
        found.append(
            {
                "op": "add_effect",
                "action": action.name,
                "literal": condition.to_pddl(),
                "positive": False,
            }
        )
    found.append({"op": "add_precondition", "action": action.name, "literal": condition.to_pddl()})
    return tuple(found)


def _breach_hint(index: int, step: PlanStep, action: Action, breach: Breach, allowed) -> Hint:
    condition = breach.condition
    fix, edits = "", ()
    if condition is not None and condition not in action.preconditions:
        if (action.name, condition) in allowed:
            fix = f" (You took '{say(condition)}' out of {action.name}; it is not suggested again.)"
        else:
            fix = (
                f" To forbid it, add the condition '{say(condition)}' {condition} to {action.name}."
            )
            edits = fix_edits(action, condition)
    return Hint(
        breach.code,
        f"The plan is wrong at step {index} {step}: it {breach.words}, which no "
        f"demonstration did.{fix}",
        action=action.name,
        object=breach.block,
        predicate=condition.atom.predicate if condition else "on",
        fact=str(condition) if condition else None,
        step=index,
        edits=edits,
        group="edit-action" if edits else None,
    )


def _all_at_once(hints: list[Hint]) -> list[Hint]:
    """When one action needs several conditions, one more hint, first, with all of them."""
    by_action: dict[str, list[dict]] = {}
    for hint in hints:
        for edit in hint.edits:
            if edit not in by_action.setdefault(hint.action, []):
                by_action[hint.action].append(edit)
    combined = [
        Hint(
            "add-conditions",
            f"Add to {action}, all at once: "
            + ", ".join(e["literal"] for e in found if e["op"] == "add_precondition")
            + ". Then no step does what the plan above does wrong.",
            action=action,
            edits=tuple(found),
            group="edit-action",
        )
        for action, found in sorted(by_action.items())
        if sum(e["op"] == "add_precondition" for e in found) > 1
    ]
    return combined + hints


def review_plan(domain: Domain, problem: Problem, plan, *, history=()) -> tuple[Hint, ...]:
    """Replay ``plan`` (PlanSteps) and say what is wrong with it; empty when it is right.

    A step that does not fit the domain or whose precondition fails ends the review.
    Otherwise every step is checked for what it breaks (see ``_breaches``), each with the
    condition that would forbid it (never one ``history`` shows the user removed), and
    at the end for goals not reached."""
    state = frozenset(problem.init)
    stack_rules = "stackable" in domain.predicate_table and any(
        a.predicate == "stackable" for a in state
    )
    removed = _removed_by_user(history)
    found: list[Hint] = []
    for index, step in enumerate(plan, start=1):
        try:
            action, binding = bind(domain, problem, step)
        except ModelError as error:
            return (Hint("bad-step", f"Step {index} {error}.", action=step.action, step=index),)
        missing = unmet(action.preconditions, state, binding)
        if missing:
            failed = Literal(ground(missing[0].atom, binding), missing[0].positive)
            return (
                *found,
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
        for breach in _breaches(action, binding, state, stack_rules):
            found.append(_breach_hint(index, step, action, breach, removed))
        state = apply(action, binding, state)
    left = unmet(problem.goals, state)
    if left:
        found.append(
            Hint(
                "goals-not-reached",
                f"After the plan's {counted(len(plan), 'step')}, '{say(left[0])}' is still "
                "not true.",
                predicate=left[0].atom.predicate,
                fact=str(left[0]),
            )
        )
    return tuple(_all_at_once(found))
