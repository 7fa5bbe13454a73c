"""The cannot-hold hint: a goal only another gripper could bring about, with why."""

from __future__ import annotations

from iropro_drake.knowledge.grippers import GRIPPER_WORDS, block_reason
from iropro_drake.planning.hold import GRIPPER_OF_PREDICATE, HOLD_PREDICATES, is_hold
from iropro_drake.planning.model import Domain, Literal, Problem, atom
from iropro_drake.planning.relaxed import Grounding, relaxed_reachable
from iropro_drake.planning.words import Hint, say, say_object


def cannot_hold(domain: Domain, problem: Problem, grounding: Grounding,
                reached: frozenset) -> list[Hint]:
    """For each goal not reachable now: if the block it moves is one the taught actions'
    grippers cannot hold (none is taught with one that can), and would be reachable if
    they could, say so and who can."""
    hints = []
    for goal in problem.goals:
        if not goal.positive or goal.atom in reached or goal.atom.predicate != "on":
            continue
        block = goal.atom.args[0]
        missing = [atom(p, block) for p in HOLD_PREDICATES.values()
                   if atom(p, block) not in problem.init]
        refused = {GRIPPER_OF_PREDICATE[f.predicate] for f in missing}
        if not missing or _grippers_used(domain) - refused:
            continue  # an action whose gripper can hold it exists: the cause is elsewhere
        if goal.atom not in relaxed_reachable(grounding, reached | set(missing), domain.actions):
            continue
        hints.append(_hint(goal, block, missing, problem, domain))
    return hints


def _hint(goal: Literal, block: str, missing, problem: Problem, domain: Domain) -> Hint:
    refused = [GRIPPER_OF_PREDICATE[f.predicate] for f in missing]
    used = _grippers_used(domain)
    gripper = next((g for g in refused if g in used), refused[0])
    kind = problem.object_types.get(block, "")
    why = block_reason(gripper, kind) or "it does not fit it"
    others = [GRIPPER_WORDS[g].removeprefix("the ") for g in HOLD_PREDICATES
              if g not in refused]
    who = f"only the {' and the '.join(others)} can" if others else "no gripper can"
    message = (f"'{say(goal)}' cannot be reached: {GRIPPER_WORDS[gripper]} cannot hold "
               f"{say_object(block)}: {why}; {who}.")
    return Hint("cannot-hold", message, predicate=HOLD_PREDICATES[gripper], object=block,
                fact=str(goal))


def _grippers_used(domain: Domain) -> set[str]:
    return {GRIPPER_OF_PREDICATE[p.atom.predicate] for a in domain.actions
            for p in a.preconditions if is_hold(p.atom.predicate)}
