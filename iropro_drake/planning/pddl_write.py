"""Write PDDL deterministically: everything sorted (types, predicates, actions, literals,
objects), so the same model always gives the same text. An action's keyframe program id
travels in a ``; program:`` comment line just before the action. ``:conditional-effects``
is required only when some action has them.
"""

from __future__ import annotations

from collections import defaultdict

from iropro_drake.planning.model import (
    PDDL_ROOT_TYPE,
    Action,
    Domain,
    Problem,
    TypedName,
    atom_key,
)
from iropro_drake.planning.plans import PlanStep

BASE_REQUIREMENTS = (":strips", ":typing", ":negative-preconditions")
CONDITIONAL_REQUIREMENT = ":conditional-effects"
PROGRAM_COMMENT = "; program:"


def _typed_list(items: tuple[TypedName, ...] | list[TypedName], keep_order: bool = False) -> str:
    """``?a ?b - t1 ?c - t2``: consecutive names of one type share its tag; untyped
    (all ``object``) lists carry no tags."""
    if not keep_order:
        items = sorted(items, key=lambda i: (i.type, i.name))
    if all(item.type == PDDL_ROOT_TYPE for item in items):
        return " ".join(item.name for item in items)
    groups: list[tuple[str, list[str]]] = []
    for item in items:
        if groups and groups[-1][0] == item.type:
            groups[-1][1].append(item.name)
        else:
            groups.append((item.type, [item.name]))
    return " ".join(f"{' '.join(names)} - {type_}" for type_, names in groups)


def _conjunction(literals: list[str]) -> str:
    if len(literals) == 1:
        return literals[0]
    return "(and " + " ".join(literals) + ")"


def _action_text(action: Action) -> str:
    lines = []
    if action.program_id is not None:
        lines.append(f"  {PROGRAM_COMMENT} {action.program_id}")
    lines.append(f"  (:action {action.name}")
    lines.append(f"    :parameters ({_typed_list(action.parameters, keep_order=True)})")
    if action.preconditions:
        pre = _conjunction([lit.to_pddl() for lit in action.preconditions])
        lines.append(f"    :precondition {pre}")
    effects = [a.to_pddl() for a in action.add_effects]
    effects += [f"(not {a.to_pddl()})" for a in action.del_effects]
    effects += [c.to_pddl() for c in action.conditional_effects]
    lines.append(f"    :effect {_conjunction(effects) if effects else '(and)'})")
    return "\n".join(lines)


def write_domain(domain: Domain) -> str:
    children: dict[str, list[str]] = defaultdict(list)
    for child, parent in domain.types.parents:
        children[parent].append(child)
    requirements = list(BASE_REQUIREMENTS)
    if any(a.conditional_effects for a in domain.actions):
        requirements.append(CONDITIONAL_REQUIREMENT)
    parts = [f"(define (domain {domain.name})", f"  (:requirements {' '.join(requirements)})"]
    if children:
        order = sorted(children, key=lambda t: (len(domain.types.ancestors(t)), t))
        type_lines = [f"    {' '.join(sorted(children[parent]))} - {parent}" for parent in order]
        parts.append("  (:types\n" + "\n".join(type_lines) + ")")
    if domain.constants:
        parts.append(f"  (:constants {_typed_list(domain.constants)})")
    predicates = []
    for p in domain.predicates:
        params = _typed_list(p.params, keep_order=True)
        predicates.append(f"    ({p.name}{' ' + params if params else ''})")
    parts.append("  (:predicates\n" + "\n".join(predicates) + ")")
    parts.extend(_action_text(a) for a in domain.actions)
    return "\n".join(parts) + ")\n"


def write_problem(problem: Problem) -> str:
    parts = [f"(define (problem {problem.name})", f"  (:domain {problem.domain_name})"]
    if problem.objects:
        parts.append(f"  (:objects {_typed_list(problem.objects)})")
    init = "\n".join(f"    {a.to_pddl()}" for a in sorted(problem.init, key=atom_key))
    parts.append("  (:init" + ("\n" + init if init else "") + ")")
    goals = [g.to_pddl() for g in problem.goals]
    parts.append(f"  (:goal {_conjunction(goals) if goals else '(and)'})")
    return "\n".join(parts) + ")\n"


def write_plan(plan: tuple[PlanStep, ...] | list[PlanStep]) -> str:
    return "".join(step.to_pddl() + "\n" for step in plan)
