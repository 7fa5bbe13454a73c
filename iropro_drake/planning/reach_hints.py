"""The out-of-reach hint: a goal no arm can reach, with the arm and landmark named."""

from __future__ import annotations

from iropro_drake.planning.model import Action, Domain, Problem, atom, is_variable
from iropro_drake.planning.plans import ground
from iropro_drake.planning.reach import arm_of, is_reach
from iropro_drake.planning.relaxed import Grounding, relaxed_reachable, unify
from iropro_drake.planning.words import Hint, say, say_object
from iropro_drake.world import Atom

# How the workcell checks reach (IK with the tool pointing down, as actions are taught).
REACH_POSE_WORDS = "with its gripper pointing down"


def _all_reach(domain: Domain, grounding: Grounding) -> frozenset[Atom]:
    """Every reach fact the problem's objects could have: each arm reaching everything."""
    facts = set()
    for predicate, signature in domain.predicate_table.items():
        if is_reach(predicate):
            param = signature.params[0]
            facts.update(atom(predicate, o) for o in grounding.candidates(param))
    return frozenset(facts)


def _blocked_by_reach(action: Action, binding: dict[str, str], reached) -> list[Atom] | None:
    """The reach facts missing for one ground action whose other (positive)
    preconditions are all reachable; None if something else is missing too."""
    missing = []
    for literal in action.preconditions:
        if not literal.positive:
            continue
        fact = ground(literal.atom, binding)
        if fact in reached:
            continue
        if not is_reach(fact.predicate):
            return None
        missing.append(fact)
    return missing


def _ground_blocks(action, grounding, reached, fixed: dict[str, str]):
    for binding in grounding.bindings(action):
        if any(binding[t] != o for t, o in fixed.items()):
            continue
        missing = _blocked_by_reach(action, binding, reached)
        if missing:
            return missing
    return None


def _blocked_steps(domain: Domain, grounding: Grounding, reached, goal: Atom):
    """(action, missing reach facts) for the actions that could make ``goal`` true if only
    their arm reached further; failing those, any action held back only by reach."""
    found = []
    for action in domain.actions:
        for effect in action.add_effects:
            if effect.predicate != goal.predicate or unify(effect, goal, action, grounding):
                continue
            fixed = {t: o for t, o in zip(effect.args, goal.args, strict=True) if is_variable(t)}
            missing = _ground_blocks(action, grounding, reached, fixed)
            if missing:
                found.append((action, missing))
                break
    if found:
        return found
    for action in domain.actions:
        missing = _ground_blocks(action, grounding, reached, {})
        if missing:
            return [(action, missing)]
    return []


def _other_arms(landmark: str, arm: str, reached) -> list[str]:
    return sorted(
        arm_of(fact.predicate)
        for fact in reached
        if is_reach(fact.predicate) and arm_of(fact.predicate) != arm
        and fact.args == (landmark,)
    )


def _hint(goal, action: Action, missing: list[Atom], reached) -> Hint:
    arm = arm_of(missing[0].predicate)
    landmarks = sorted({fact.args[0] for fact in missing})
    named = " or ".join(say_object(name) for name in landmarks)
    others = _other_arms(landmarks[0], arm, reached)
    if others:
        who = f"only the {' and the '.join(others)} arm reaches it"
        advice = "Teach the move with the other arm, or choose another place."
    else:
        who = "no arm reaches it"
        advice = "Choose a goal the arms can reach, or move the block by hand."
    message = (
        f"'{say(goal)}' cannot be reached: the {arm} arm ({action.name}) "
        f"cannot reach {named} {REACH_POSE_WORDS}; {who}. {advice}"
    )
    return Hint(
        "out-of-reach",
        message,
        action=action.name,
        predicate=missing[0].predicate,
        object=landmarks[0],
        fact=str(goal),
    )


def out_of_reach(
    domain: Domain, problem: Problem, grounding: Grounding, reached: frozenset[Atom]
) -> list[Hint]:
    """Hints for goals that are not reachable now but would be if every arm reached every
    landmark; ``reached`` is the relaxed reachable set of the problem as it is."""
    goals = [g for g in problem.goals if g.positive and g.atom not in reached]
    everywhere = _all_reach(domain, grounding)
    if not goals or everywhere <= reached:
        return []
    with_all = relaxed_reachable(grounding, reached | everywhere, domain.actions)
    hints = []
    for goal in goals:
        if goal.atom not in with_all:
            continue
        for action, missing in _blocked_steps(domain, grounding, reached, goal.atom):
            hints.append(_hint(goal, action, missing, reached))
    return hints
