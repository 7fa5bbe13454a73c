"""Action models and planning: infer, edit, write PDDL, solve with Fast Downward, review.

Pure Python (no Drake). The main entry points::

    infer_action(name, before, after, object_types)      -> Action
    edits.generalise_parameter / add_precondition / ...  -> Domain (or EditRejected)
    write_domain / write_problem / read_domain / read_problem
    problem_from_world(world_state, goals, domain=...)   -> Problem
    solve(domain, problem, fast=False, timeout_s=60)     -> Solved | Unsolvable | TimedOut
                                                            | InvalidInput | PlannerError
    validate_plan(domain, problem, plan)                 -> PlanCheck
    explain(domain, problem, plan=, history=, expected=) -> tuple[Hint, ...]  (the one
        explanation: camera differences, excuses with their edits, what a plan breaks)
    find_excuses(domain, problem, history=)              -> list[Excuse]
    review(domain, problem)                              -> tuple[Hint, ...]  (symptoms)
    review_plan(domain, problem, plan)                   -> tuple[Hint, ...]
    with_reach(domain, arms, anchored) / without_reach(domain) / reach_facts(reach)
"""

from __future__ import annotations

import importlib

# Names exported here, by module: imported on first use so that building the CLI parser
# (which imports iropro_drake.planning.cli) stays cheap.
_EXPORTS = {
    "edits": ("EditRejected", "parse_literal"),
    "inference": ("infer_action",),
    "model": (
        "Action",
        "ConditionalEffect",
        "Domain",
        "Literal",
        "ModelError",
        "PredicateSignature",
        "Problem",
        "TypedName",
        "TypeHierarchy",
        "atom",
        "display_type",
        "lit",
    ),
    "pddl_io": (
        "parse_domain",
        "parse_plan",
        "parse_problem",
        "read_domain",
        "read_plan",
        "read_problem",
        "write_domain",
        "write_plan",
        "write_problem",
    ),
    "planner": (
        "InvalidInput",
        "PlannerError",
        "PlanOutcome",
        "Solved",
        "TimedOut",
        "Unsolvable",
        "solve",
    ),
    "plans": ("PlanCheck", "PlanStep", "validate_plan"),
    "problems": ("load_partial_domain", "problem_from_world"),
    "hints": ("Hint", "explain", "review"),
    "excuses": ("Excuse", "find_excuses"),
    "plan_review": ("review_plan",),
    "reach": ("reach_predicates", "reach_facts", "with_reach", "without_reach"),
}
_MODULE_OF = {name: module for module, names in _EXPORTS.items() for name in names}
__all__ = sorted(_MODULE_OF)


def __getattr__(name: str):
    if name in _MODULE_OF:
        module = importlib.import_module(f"{__name__}.{_MODULE_OF[name]}")
        return getattr(module, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
