"""Excuses: the smallest changes that would make a plan exist.

After Göbelbecker, Keller, Eyerich, Brenner & Nebel, "Coming up with good excuses: what
to do when no plan can be found" (ICAPS 2010). When there is no plan, the search looks
for the cheapest set of changes after which the real planner finds one:

- change a parameter's type to a more general one (one step up the type hierarchy costs
  ``TYPE_STEP_COST``); every change one action needs comes as one excuse;
- add a static fact the system or the rules withhold: an arm's reach of a position
  (with the blocks stacked on it), a stacking rule's pair (any predicate no action
  changes, except the shape facts perception measures and what a gripper can hold:
  nothing makes a cup hold a ridge, so an action whose gripper cannot hold a block is
  no way to move it, nor the action meant for it);
- drop a goal.

Preconditions are never removed: they held in every demonstration or the user added
them as a fix. A parameter the user narrowed (``history``) is never widened back.

How: the delete relaxation (``relaxed``) prunes — a change set under which the goals are
not even relaxed-reachable cannot help — and minimises each candidate set greedily; the
planner then confirms the few sets left (each call is a fraction of a second here), and
minimises again with itself as the judge when the relaxation was too optimistic.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from enum import StrEnum
from typing import Protocol

from iropro_drake.planning import edits
from iropro_drake.planning.hold import is_hold
from iropro_drake.planning.model import Domain, Literal, Problem, display_type
from iropro_drake.planning.plans import PlanStep
from iropro_drake.planning.reach import is_reach
from iropro_drake.planning.relaxed import Grounding, fact, ground_rules, reaches_all
from iropro_drake.vocabulary import POSITION_TYPE
from iropro_drake.world import Atom

TYPE_STEP_COST = 1
REACH_COST = 2  # the user moves blocks by hand to where the arm reaches
STATIC_COST = 3  # a rule forbids it: the user can only ask for something else
GOAL_COST = 5  # the user gives up a goal
# What perception measures of a block's shape: never a reason to offer ("ROOF1 would
# have to be flat" is a symptom, not a change anyone can make).
SHAPE_PREDICATES = frozenset({"flat", "thin"})
MAX_FACT_CANDIDATES = 400  # beyond this a kind of fact is not searched


class ChangeKind(StrEnum):
    SET_TYPE = "set_type"
    ADD_FACTS = "add_facts"
    DROP_GOAL = "drop_goal"


class UserCan(StrEnum):
    """What the user can do about an excuse: the groups the explanation is in."""

    EDIT_ACTION = "edit-action"
    MOVE_BLOCKS = "move-blocks"
    CHANGE_GOAL = "change-goal"


class EditLike(Protocol):
    """One entry of an action's history (``study.Edit`` has this shape): ``args[0]`` is
    the action; ``set_type`` args are (action, parameter, new type[, old type])."""

    operation: str
    args: tuple


@dataclass(frozen=True)
class UserEdit:
    """An ``EditLike`` read from a file (``iropro explain --history``)."""

    operation: str
    args: tuple = ()


@dataclass(frozen=True)
class Change:
    """One change to the model. ``facts`` of ADD_FACTS are added together (a position's
    reach comes with the reach of the blocks on it); ``label`` names their kind."""

    kind: ChangeKind
    cost: int
    action: str | None = None
    parameter: str | None = None
    type: str | None = None
    old_type: str | None = None
    facts: tuple[Atom, ...] = ()
    goal: Literal | None = None
    label: str = ""

    def apply(self, domain: Domain, problem: Problem) -> tuple[Domain, Problem]:
        """EditRejected when a type change breaks the edit rules."""
        if self.kind is ChangeKind.SET_TYPE:
            domain = edits.generalise_parameter(domain, self.action, self.parameter, self.type)
        elif self.kind is ChangeKind.ADD_FACTS:
            problem = dataclasses.replace(problem, init=problem.init | set(self.facts))
        else:
            problem = dataclasses.replace(
                problem, goals=tuple(g for g in problem.goals if g != self.goal)
            )
        return domain, problem

    def payload(self) -> dict:
        """What a GUI's apply button sends (``op`` as the action edit API names it)."""
        if self.kind is ChangeKind.SET_TYPE:
            return {
                "op": "set_type",
                "action": self.action,
                "parameter": self.parameter,
                "type": display_type(self.type),
            }
        if self.kind is ChangeKind.DROP_GOAL:
            return {"op": "remove_goal", "goal": self.goal.to_pddl()}
        return {
            "op": "add_fact",
            "facts": [f.to_pddl() for f in self.facts],
            "system": True,  # worked out by the robot or the rules: shown, not applied
        }


def apply_all(changes: Iterable[Change], domain: Domain, problem: Problem):
    for change in changes:
        domain, problem = change.apply(domain, problem)
    return domain, problem


# ------------------------------------------------------------------ candidate changes

Options = list  # [None, Change, Change, ...]: no change, then dearer alternatives


def open_goals(problem: Problem) -> list[Literal]:
    """Goals not already true: the only ones an excuse may be about."""
    return [g for g in problem.goals if (g.atom in problem.init) != g.positive]


def forbidden_goals(problem: Problem) -> list[Excuse]:
    """Goals that put a block on one the stacking rules forbid it on (the problem knows
    the rules for that block, and not this pair): no change to an action makes them
    reachable, so each is said as the rule, before any excuse that edits an action."""
    allowed: dict[str, set[str]] = {}
    for a in problem.init:
        if a.predicate == "stackable" and len(a.args) == 2:
            allowed.setdefault(a.args[0], set()).add(a.args[1])
    return [
        Excuse((Change(ChangeKind.ADD_FACTS, STATIC_COST, label="stackable",
                       facts=(Atom(predicate="stackable", args=g.atom.args),)),), ())
        for g in open_goals(problem)
        if g.positive and g.atom.predicate == "on" and len(g.atom.args) == 2
        and g.atom.args[0] in allowed and g.atom.args[1] not in allowed[g.atom.args[0]]
    ]


def narrowed_by_user(history: Iterable[EditLike]) -> set[tuple[str, str]]:
    """(action, parameter) pairs whose type the user set by hand and not widened: a
    fix that widening would undo. ``generalise_parameter`` only widens."""
    fixed = set()
    for edit in history:
        if edit.operation != "set_type" or len(edit.args) < 3:
            continue
        action, parameter = edit.args[0].lower(), "?" + edit.args[1].lower().lstrip("?")
        fixed.add((action, parameter))
    return fixed


def allowed_wider(domain: Domain, action: str, param) -> list[str]:
    """The declared types more general than ``param``'s that the edit rules accept for it
    (a ``(claw_can_hold ?obj)`` the system added keeps ?obj an OBJECT: offering ELEMENT
    would be refused, and would spoil every change set it is tried in)."""
    wider = []
    for new in domain.types.ancestors(param.type)[1:-1]:  # not itself, not PDDL's root
        try:
            edits.generalise_parameter(domain, action, param.name, new)
        except edits.EditRejected:
            continue
        wider.append(new)
    return wider


def type_options(domain: Domain, protected: set[tuple[str, str]]) -> dict[str, list[Options]]:
    """Per action, per parameter: no change, then each more general type it may take."""
    found = {}
    for action in domain.actions:
        items = []
        for param in action.parameters:
            if (action.name, param.name) in protected:
                continue
            wider = allowed_wider(domain, action.name, param)
            if wider:
                items.append(
                    [None]
                    + [
                        Change(
                            ChangeKind.SET_TYPE,
                            TYPE_STEP_COST * (step + 1),
                            action.name,
                            param.name,
                            new,
                            param.type,
                        )
                        for step, new in enumerate(wider)
                    ]
                )
        if items:
            found[action.name] = items
    return found


def static_predicates(domain: Domain) -> set[str]:
    """Predicates no action adds or deletes, that some precondition asks for."""
    changed = {a.predicate for action in domain.actions for a in action.add_effects}
    changed |= {a.predicate for action in domain.actions for a in action.del_effects}
    changed |= {
        c.effect.atom.predicate for action in domain.actions for c in action.conditional_effects
    }
    asked = {
        lit.atom.predicate
        for action in domain.actions
        for lit in action.preconditions
        if lit.positive
    }
    return asked - changed - SHAPE_PREDICATES


def _ground_atoms(domain: Domain, grounding: Grounding, predicate: str) -> list[Atom]:
    signature = domain.predicate(predicate)
    pools = [grounding.candidates(p) for p in signature.params]
    atoms = [[]]
    for pool in pools:
        atoms = [[*prefix, o] for prefix in atoms for o in pool]
        if len(atoms) > MAX_FACT_CANDIDATES:
            return []
    return [Atom(predicate=predicate, args=tuple(a)) for a in atoms if len(set(a)) == len(a)]


def stack_on(init: frozenset[Atom], position: str) -> list[str]:
    """The blocks standing on ``position``, bottom first."""
    above = {a.args[1]: a.args[0] for a in init if a.predicate == "on" and len(a.args) == 2}
    column: list[str] = []
    node = position
    while node in above and above[node] not in column and above[node] != position:
        node = above[node]
        column.append(node)
    return column


def reach_changes(domain: Domain, problem: Problem, grounding: Grounding) -> dict[str, list]:
    """Per reach predicate asked for: for each position the arm does not reach, the reach
    of that position and of the blocks stacked on it."""
    asked = {
        lit.atom.predicate
        for action in domain.actions
        for lit in action.preconditions
        if lit.positive and is_reach(lit.atom.predicate)
    }
    found = {}
    for predicate in sorted(asked):
        changes = []
        for position in sorted(grounding.known):
            if grounding.types[position] != POSITION_TYPE:
                continue
            if Atom(predicate=predicate, args=(position,)) in problem.init:
                continue
            names = (position, *stack_on(problem.init, position))
            facts = tuple(Atom(predicate=predicate, args=(n,)) for n in names)
            changes.append(Change(ChangeKind.ADD_FACTS, REACH_COST, facts=facts, label=predicate))
        if changes:
            found[predicate] = changes
    return found


def fact_changes(domain: Domain, problem: Problem, grounding: Grounding) -> dict[str, list]:
    """Per kind of static fact (reach of each arm, stackable, what a gripper holds ...),
    every fact of that kind the problem lacks, one change each."""
    found = reach_changes(domain, problem, grounding)
    for predicate in sorted(static_predicates(domain)):
        if is_reach(predicate) or is_hold(predicate):  # nothing makes a cup hold a ridge
            continue
        missing = [a for a in _ground_atoms(domain, grounding, predicate) if a not in problem.init]
        if missing:
            found[predicate] = [
                Change(ChangeKind.ADD_FACTS, STATIC_COST, facts=(a,), label=predicate)
                for a in missing
            ]
    return found


def goal_changes(problem: Problem) -> list[Change]:
    """Dropping a goal is an excuse only while another open goal is left (giving up the
    only one is no advice)."""
    goals = open_goals(problem)
    if len(goals) < 2:
        return []
    return [Change(ChangeKind.DROP_GOAL, GOAL_COST, goal=g) for g in goals]


# ------------------------------------------------------------------------- judges

Judge = Callable[[Sequence[Change]], bool]  # True: the changes may be enough


def relaxed_solvable(domain: Domain, problem: Problem) -> bool:
    """Every positive goal reachable when what actions undo is ignored (necessary for a
    plan to exist, not sufficient)."""
    return RelaxedJudge(domain, problem)([])


class RelaxedJudge:
    """Judges change sets by the delete relaxation; grounds the actions once for each
    combination of type changes (facts and goals change no grounding)."""

    def __init__(self, domain: Domain, problem: Problem):
        self.domain, self.problem = domain, problem
        self.init = {fact(a) for a in problem.init}
        self.rules: dict[tuple, list | None] = {}

    def _rules(self, type_changes: list[Change]):
        key = tuple(sorted(map(repr, type_changes)))
        if key not in self.rules:
            try:
                domain, _ = apply_all(type_changes, self.domain, self.problem)
            except edits.EditRejected:
                self.rules[key] = None
            else:
                self.rules[key] = ground_rules(Grounding(domain, self.problem), domain.actions)
        return self.rules[key]

    def __call__(self, changes: Sequence[Change]) -> bool:
        rules = self._rules([c for c in changes if c.kind is ChangeKind.SET_TYPE])
        if rules is None:
            return False
        init = self.init | {fact(f) for c in changes for f in c.facts}
        dropped = {c.goal for c in changes if c.kind is ChangeKind.DROP_GOAL}
        goals = [fact(g.atom) for g in self.problem.goals if g.positive and g not in dropped]
        return reaches_all(rules, init, goals)


def minimal(items: list[Options], judge: Judge, deadline: float) -> list[Change] | None:
    """Greedy: start from the dearest option of every item; if that is no good, None.
    Then, item by item, take the cheapest option that still is good (None: no change)."""
    chosen = [options[-1] for options in items]
    if not judge([c for c in chosen if c is not None]):
        return None
    for index, options in enumerate(items):
        for option in options[:-1]:
            if time.monotonic() > deadline:
                break
            trial = [*chosen[:index], option, *chosen[index + 1 :]]
            if judge([c for c in trial if c is not None]):
                chosen[index] = option
                break
    return [c for c in chosen if c is not None]


def cost(changes: Iterable[Change]) -> int:
    return sum(c.cost for c in changes)


@dataclass(frozen=True)
class Candidate:
    """A set of changes the relaxation says may be enough, and where it came from (the
    items it was minimised over, to minimise again with the planner)."""

    changes: tuple[Change, ...]
    items: tuple[tuple, ...]


def candidate_pools(
    domain: Domain, problem: Problem, history: Iterable[EditLike]
) -> list[list[Options]]:
    """The pools searched, each minimised on its own: every action's type changes, every
    kind of fact, the goals; last all of the first two together (for excuses that need
    both an action edit and a fact)."""
    grounding = Grounding(domain, problem)
    per_action = list(type_options(domain, narrowed_by_user(history)).values())
    per_fact = [
        [[None, c] for c in changes]
        for changes in fact_changes(domain, problem, grounding).values()
    ]
    pools = [*per_action, *per_fact]
    everything = [item for pool in pools for item in pool]
    everything.sort(key=lambda options: -options[-1].cost)  # dear ones dropped first
    goals = [[None, c] for c in goal_changes(problem)]
    return [*pools, goals, everything] if len(pools) > 1 else [*pools, goals]


def relaxed_candidates(
    domain: Domain, problem: Problem, history: Iterable[EditLike], deadline: float
) -> list[Candidate]:
    judge = RelaxedJudge(domain, problem)
    found: dict[tuple, Candidate] = {}
    pools = candidate_pools(domain, problem, history)
    for index, pool in enumerate(pools):
        if not pool or time.monotonic() > deadline:
            continue
        if index == len(pools) - 1 and len(pools) > 2 and _single_pool_found(found):
            continue  # the combined pool only when no pool alone helps
        changes = minimal(pool, judge, deadline)
        if changes:
            key = tuple(sorted(map(repr, changes)))
            found.setdefault(key, Candidate(tuple(changes), tuple(map(tuple, pool))))
    return sorted(found.values(), key=lambda c: cost(c.changes))


def _single_pool_found(found: dict) -> bool:
    return any(all(ch.kind is not ChangeKind.DROP_GOAL for ch in c.changes) for c in found.values())


# ------------------------------------------------------------ confirmed by the planner


@dataclass(frozen=True)
class Excuse:
    """Changes after which the planner finds ``plan``. ``meant``: how far the action
    they edit is from being meant for the goal's object (0: taught on its type and its
    gripper holds it); None when no action is edited."""

    changes: tuple[Change, ...]
    plan: tuple[PlanStep, ...]
    meant: int | None = None

    @property
    def cost(self) -> int:
        return cost(self.changes)

    @property
    def action(self) -> str | None:
        return next((c.action for c in self.changes if c.action), None)

    @property
    def user_can(self) -> UserCan:
        kinds = {c.kind for c in self.changes}
        labels = {c.label for c in self.changes if c.kind is ChangeKind.ADD_FACTS}
        if ChangeKind.DROP_GOAL in kinds or any(not is_reach(label) for label in labels):
            return UserCan.CHANGE_GOAL
        if labels:
            return UserCan.MOVE_BLOCKS
        return UserCan.EDIT_ACTION

    def apply(self, domain: Domain, problem: Problem) -> tuple[Domain, Problem]:
        return apply_all(self.changes, domain, problem)


def type_distance(domain: Domain, param_type: str, obj_type: str) -> int:
    """Steps from the object's type up to the nearest type shared with the parameter's,
    plus the steps from the parameter's type up to it."""
    mine = domain.types.ancestors(param_type)
    for steps, t in enumerate(domain.types.ancestors(obj_type)):
        if t in mine:
            return steps + mine.index(t)
    return len(mine)


def holds_against(domain: Domain, action, variable: str, obj: str, init) -> int:
    """How many of the action's one-argument static conditions on ``variable`` (the shape
    it expects) ``obj`` fails."""
    changed = {a.predicate for act in domain.actions for a in (*act.add_effects, *act.del_effects)}
    failed = 0
    for lit in action.preconditions:
        a = lit.atom
        if a.args == (variable,) and a.predicate not in changed and not is_reach(a.predicate):
            failed += (Atom(predicate=a.predicate, args=(obj,)) in init) != lit.positive
    return failed


def gripper_refuses(action, effect: Atom, goal: Atom, facts) -> bool:
    """The action's gripper cannot hold the block ``goal`` puts somewhere (through
    ``effect``): a hold fact the system withholds (not in ``facts``), so the action is not
    one that can bring the goal about, nor the one meant for that block."""
    bound = dict(zip(effect.args, goal.args, strict=True))
    return any(
        lit.positive
        and is_hold(lit.atom.predicate)
        and lit.atom.args[0] in bound
        and Atom(predicate=lit.atom.predicate, args=(bound[lit.atom.args[0]],)) not in facts
        for lit in action.preconditions
    )


def meant_distance(domain: Domain, problem: Problem, action_name: str) -> int | None:
    """How far ``action_name`` is from the action meant to move the goals' objects: its
    taught type's distance from the object's type, plus the conditions on what it holds
    that the object fails. None if it cannot produce any open goal's predicate for an
    object its gripper can hold."""
    action = domain.action(action_name)
    types = {**domain.constant_types, **problem.object_types}
    best = None
    for goal in open_goals(problem):
        if not goal.positive or not goal.atom.args or goal.atom.args[0] not in types:
            continue
        obj = goal.atom.args[0]
        for effect in action.add_effects:
            if effect.predicate != goal.atom.predicate or not effect.args[0].startswith("?"):
                continue
            if len(effect.args) != len(goal.atom.args) or gripper_refuses(
                action, effect, goal.atom, problem.init
            ):
                continue  # its gripper cannot hold the block: not the action meant for it
            param = action.parameter(effect.args[0])
            distance = type_distance(domain, param.type, types[obj])
            distance += holds_against(domain, action, param.name, obj, problem.init)
            best = distance if best is None else min(best, distance)
    return best


class _Planner:
    """The real planner as a judge, remembering the plan of each change set it judged."""

    def __init__(self, domain: Domain, problem: Problem, deadline: float, solve):
        self.domain, self.problem, self.deadline, self.solve = domain, problem, deadline, solve
        self.plans: dict[tuple, tuple[PlanStep, ...] | None] = {}

    def plan(self, changes: Sequence[Change]) -> tuple[PlanStep, ...] | None:
        key = tuple(sorted(map(repr, changes)))
        if key not in self.plans:
            self.plans[key] = self._solve(changes)
        return self.plans[key]

    def _solve(self, changes):
        from iropro_drake.planning.planner import Solved

        left = self.deadline - time.monotonic()
        if left < MIN_PLANNER_S:
            return None
        try:
            domain, problem = apply_all(changes, self.domain, self.problem)
        except edits.EditRejected:
            return None
        outcome = self.solve(domain, problem, timeout_s=min(left, PLANNER_CALL_S))
        return outcome.plan if isinstance(outcome, Solved) else None

    def judge(self, changes: Sequence[Change]) -> bool:
        return self.plan(changes) is not None


MIN_PLANNER_S = 0.1
PLANNER_CALL_S = 10.0  # one call, at most (the deadline bounds them all)


def rank_key(excuse: Excuse, best_meant: int | None):
    """The action meant for the object first, then the least change."""
    meant_first = excuse.meant is not None and excuse.meant == best_meant
    return (not meant_first, excuse.cost, excuse.meant if excuse.meant is not None else 99)


def ranked(excuses: Iterable[Excuse]) -> list[Excuse]:
    excuses = list(excuses)
    meant = [e.meant for e in excuses if e.meant is not None]
    best = min(meant) if meant else None
    return sorted(excuses, key=lambda e: (rank_key(e, best), repr(e.changes)))


def find_excuses(
    domain: Domain,
    problem: Problem,
    *,
    history: Iterable[EditLike] = (),
    timeout_s: float = 5.0,
    limit: int = 3,
    solve=None,
) -> list[Excuse]:
    """Up to ``limit`` excuses, best first (see the module docstring); [] when every goal
    already holds or none is found in ``timeout_s``. ``solve`` defaults to the planner."""
    if solve is None:
        from iropro_drake.planning.planner import solve
    if not open_goals(problem):
        return []
    deadline = time.monotonic() + timeout_s
    history = tuple(history)
    candidates = relaxed_candidates(domain, problem, history, deadline)
    planner = _Planner(domain, problem, deadline, solve)
    by_excuse = {_excuse(domain, problem, c.changes, ()): c for c in candidates}
    confirmed: dict[tuple, Excuse] = {}
    for proto in ranked(by_excuse):
        if len(confirmed) >= limit or time.monotonic() > deadline:
            break
        changes = list(proto.changes)
        if planner.plan(changes) is None:
            # The relaxation was too optimistic: minimise again, the planner judging.
            items = [list(i) for i in by_excuse[proto].items]
            changes = minimal(items, planner.judge, deadline)
        if changes:
            excuse = _excuse(domain, problem, tuple(changes), planner.plan(changes))
            confirmed.setdefault(tuple(sorted(map(repr, changes))), excuse)
    return ranked(confirmed.values())[:limit]


def _excuse(domain, problem, changes: tuple[Change, ...], plan) -> Excuse:
    action = next((c.action for c in changes if c.action), None)
    meant = meant_distance(domain, problem, action) if action else None
    return Excuse(changes, tuple(plan or ()), meant)
