"""Plan, and say why there is no plan: the one place the workcell calls the planner and
the planning review (both workcells' ``plan`` and the supervisor's replanning)."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence

from iropro_drake.knowledge.grippers import CLAW, ClawGeometry
from iropro_drake.planning.hints import EXPLAIN_TIMEOUT_S, explain
from iropro_drake.planning.model import Domain, Problem
from iropro_drake.planning.pddl_io import write_domain, write_problem
from iropro_drake.planning.planner import (
    InvalidInput,
    PlannerError,
    PlanOutcome,
    Solved,
    TimedOut,
    Unsolvable,
    solve,
)
from iropro_drake.teaching.library import ActionLibrary
from iropro_drake.workcell import execution
from iropro_drake.workcell.results import PlanResult
from iropro_drake.world import WorldState

PLANNER_TIMEOUT_S = 60.0
NO_PLAN = "no plan reaches the goal from what the camera sees"


def plan_and_explain(domain: Domain, problem: Problem, expected: frozenset | None = None, *,
                     timeout_s: float = PLANNER_TIMEOUT_S) -> PlanResult:
    """The plan, or ``planning.hints.explain``'s hints (most useful first; the camera's
    differences from ``expected``, the state a plan expected, first of all) and the first
    one's words as the reason."""
    outcome = solve(domain, problem, timeout_s=timeout_s)
    if isinstance(outcome, Solved):
        return PlanResult(True, tuple(outcome.plan), outcome.seconds)
    hints = explain(domain, problem, expected=expected, timeout_s=EXPLAIN_TIMEOUT_S)
    said = _planner_said(outcome)
    reason = hints[0].message if hints else NO_PLAN + (f" ({said})" if said else "")
    seconds = outcome.seconds if isinstance(outcome, Unsolvable | TimedOut) else 0.0
    return PlanResult(False, (), seconds, reason, hints)


def replan_failed(result: PlanResult) -> str:
    """Why replanning during an execution found no plan: the first two hints' words."""
    words = " ".join(h.message for h in result.hints[:2]) or result.reason
    return f"{NO_PLAN}: {words or 'the planner found none'}"


def _planner_said(outcome: PlanOutcome) -> str:
    if isinstance(outcome, Unsolvable):
        return outcome.reason
    if isinstance(outcome, TimedOut):
        return f"no plan within {outcome.limit_s:g} s"
    if isinstance(outcome, InvalidInput | PlannerError):
        return outcome.message
    return ""


def plan_from_world(library: ActionLibrary, world: WorldState, goals: Sequence[str],
                    reach: Mapping[str, Sequence[str]],
                    claw: ClawGeometry = CLAW) -> PlanResult:
    """Plan from ``world`` (with the arms' ``reach`` and the robot's ``claw``) to ``goals``,
    with the PDDL written."""
    parsed = execution.parse_goals(goals)
    domain, problem = execution.planning_problem(library, world, parsed, reach, claw=claw)
    texts = {"domain_pddl": write_domain(domain), "problem_pddl": write_problem(problem),
             "world": world, "reach": reach}
    missing = execution.check_goals_name_seen_objects(parsed, world)
    if missing:
        return PlanResult(False, reason=missing, **texts)
    return dataclasses.replace(plan_and_explain(domain, problem), **texts)
