"""Explanations that name the real cause: the cases of ``explain_cases.yaml``.

Each case is a problem without a plan (or with a plan the user calls wrong) and the words
its explanation must contain; the top suggestion, applied as a GUI would apply it (its
``edits`` payloads), must make the problem solvable, or the planner's plan right.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import planning_domains
import pytest
import yaml

from iropro_drake.cli import main
from iropro_drake.planning import edits, study
from iropro_drake.planning.excuses import find_excuses, meant_distance, open_goals
from iropro_drake.planning.hints import explain, review
from iropro_drake.planning.model import Literal
from iropro_drake.planning.plan_review import review_plan
from iropro_drake.planning.planner import Solved, solve
from iropro_drake.planning.plans import PlanStep, validate_plan

CASES = yaml.safe_load(Path(__file__).with_name("explain_cases.yaml").read_text())


def _narrow(domain, action_name, parameter, new_type):
    """Set a parameter's type by hand (the GUI allows narrowing; edits only widen)."""
    action = domain.action(action_name)
    params = tuple(
        dataclasses.replace(p, type=new_type) if p.name == parameter else p
        for p in action.parameters
    )
    return domain.replace_action(action_name, dataclasses.replace(action, parameters=params))


def _edited(domain, steps):
    for operation, *args in steps or ():
        if operation == "narrow":
            domain = _narrow(domain, *args)
        elif operation == "add_types":
            domain = edits.add_types(domain, study.hanoi_types())
        else:
            domain = getattr(edits, operation)(domain, *args)
    return domain


def build(case):
    """(domain, problem, plan, history, expected) of a case."""
    source, key = case["domain"].split(":")
    goals = tuple(edits.parse_literal(g) for g in case["goals"])
    stacks = {p: tuple(column) for p, column in case["stacks"].items()}
    if source == "study":
        user = _edited(study.study_tasks()[int(key) - 1].domain, case.get("edits"))
        domain = study.study_planning_domain(user)
        problem = study.scene_problem("case", stacks, goals)
    else:
        domain = _edited(planning_domains.stages()[key], case.get("edits"))
        problem = planning_domains.scene_problem("case", stacks, goals)
    unreached = {(predicate, name) for predicate, names in case.get("unreached", {}).items()
                 for name in names}
    if unreached:
        problem = dataclasses.replace(problem, init=frozenset(
            a for a in problem.init if (a.predicate, *a.args) not in unreached))
    plan = None
    if "plan" in case:
        plan = tuple(PlanStep.parse(s) for s in case["plan"])
    history = tuple(study.Edit(op, tuple(args)) for op, *args in case.get("history", ()))
    expected = None
    if "expected" in case:
        expected = study.scene({p: tuple(c) for p, c in case["expected"].items()})
    return domain, problem, plan, history, expected


def apply_payloads(domain, problem, payloads):
    """What the GUI's apply buttons do with a suggestion's edits."""
    for edit in payloads:
        match edit["op"]:
            case "set_type":
                domain = edits.generalise_parameter(
                    domain, edit["action"], edit["parameter"], edit["type"]
                )
            case "add_precondition":
                domain = edits.add_precondition(domain, edit["action"], edit["literal"])
            case "add_effect":
                domain = edits.add_effect(
                    domain, edit["action"], edit["literal"], edit.get("positive", True)
                )
            case "add_fact":
                facts = {edits.parse_literal(f).atom for f in edit["facts"]}
                problem = dataclasses.replace(problem, init=problem.init | facts)
            case "remove_goal":
                goal = edits.parse_literal(edit["goal"])
                problem = dataclasses.replace(
                    problem, goals=tuple(g for g in problem.goals if g != goal)
                )
            case other:
                raise AssertionError(f"unknown edit {other}")
    return domain, problem


def test_there_are_enough_cases():
    assert len(CASES) >= 20
    assert sum("plan" in c for c in CASES) >= 4


@pytest.mark.parametrize("case", CASES, ids=[c["name"] for c in CASES])
def test_the_words_name_the_cause_and_the_top_suggestion_fixes_it(case):
    domain, problem, plan, history, expected = build(case)
    hints = explain(domain, problem, plan=plan, history=history, expected=expected, timeout_s=30)
    assert hints, case["name"]
    if "camera" in case:  # what the camera sees comes before any planning hint
        assert hints[0].code == "camera-differs"
        for words in case["camera"]:
            assert words in hints[0].message
        hints = hints[1:]
    top = hints[0]
    for words in case["cause"]:
        assert words.lower() in top.message.lower(), (words, top.message)
    for hint in hints:
        for words in case.get("never", ()):
            assert words.lower() not in hint.message.lower(), (words, hint.message)
    _check_history_kept(hints, history)
    if "group" not in case:
        return
    assert top.group == case["group"], top
    if "edited" in case:
        changed = sorted([e["action"], e["parameter"]] for e in top.edits if "parameter" in e)
        assert changed == sorted(case["edited"])
    fixed_domain, fixed_problem = apply_payloads(domain, problem, top.edits)
    outcome = solve(fixed_domain, fixed_problem, timeout_s=20)
    assert isinstance(outcome, Solved), outcome
    if plan is not None:  # the plan the planner finds now breaks nothing
        assert validate_plan(fixed_domain, fixed_problem, outcome.plan).valid
        assert review_plan(fixed_domain, fixed_problem, outcome.plan) == ()


def _check_history_kept(hints, history):
    """No suggestion changes a parameter type the user set by hand."""
    narrowed = {(e.args[0], e.args[1]) for e in history if e.operation == "set_type"}
    for hint in hints:
        for edit in hint.edits:
            if edit["op"] == "set_type":
                assert (edit["action"], edit["parameter"]) not in narrowed, hint


def test_a_goal_that_already_holds_is_never_the_reason():
    case = CASES[0]  # the house on A: two of its three goals already hold
    domain, problem, *_ = build(case)
    assert len(open_goals(problem)) == 1
    for hint in explain(domain, problem, timeout_s=30):
        assert hint.code != "goal-already-true"
        assert "(on cube1 base1)" not in (hint.fact or "")


def test_without_the_history_the_narrowed_parameter_would_be_offered():
    """The history is what keeps the user's fix: without it, widening the suction's
    ?obj back is one of the excuses."""
    case = next(c for c in CASES if c["name"].startswith("the user narrowed"))
    domain, problem, _, history, _ = build(case)
    touched = {
        (c.action, c.parameter)
        for excuse in find_excuses(domain, problem, timeout_s=20, limit=5)
        for c in excuse.changes
    }
    assert ("move", "?obj") in touched
    kept = {
        (c.action, c.parameter)
        for excuse in find_excuses(domain, problem, history=history, timeout_s=20, limit=5)
        for c in excuse.changes
    }
    assert ("move", "?obj") not in kept


def test_excuses_are_ranked_by_the_action_meant_for_the_object():
    """For the roof on the cube, the claw (taught on the ROOF, and it can hold one) is the
    action meant; the suction, whose ?to is as narrow, is not: its cup cannot hold a roof,
    so it is neither ranked as meant nor offered."""
    user = _narrow(study.study_tasks()[5].domain, "move", "?to", "position")
    domain = study.study_planning_domain(user)
    task7 = study.study_tasks()[6].problem
    assert meant_distance(domain, task7, "claw_move") == 0
    assert meant_distance(domain, task7, "move") is None
    excuses = find_excuses(domain, task7, timeout_s=20, limit=5)
    assert [e.action for e in excuses] == ["claw_move"]


def test_of_two_equal_edits_the_nearest_taught_type_comes_first():
    """A cube on a base: the claw (narrowed to CUBE) and the suction (OBJECT) each need
    ?to widened; both grippers hold a cube, the claw's taught type is the nearer."""
    user = _narrow(study.study_tasks()[5].domain, "move", "?to", "position")
    user = _narrow(user, "claw_move", "?obj", "cube")
    domain = study.study_planning_domain(user)
    goal = edits.parse_literal("(on cube1 base1)")
    problem = study.scene_problem("c", {"posc": ("cube1",), "posm": ("base1",)}, (goal,))
    excuses = find_excuses(domain, problem, timeout_s=20, limit=5)
    assert [(e.action, e.cost) for e in excuses][:2] == [("claw_move", 1), ("move", 1)]


def test_a_hold_fact_is_never_the_symptom_named_when_another_gripper_can():
    """Without excuses (the review alone), task 7 after task 6 names the claw's ?to, not
    'the suction cup can hold ROOF1' (system knowledge, nothing the user can add)."""
    case = next(c for c in CASES if c["name"].startswith("task 7 after task 6"))
    domain, problem, *_ = build(case)
    hints = review(domain, problem)
    assert hints[0].code == "no-achiever" and hints[0].action == "claw_move"
    assert "third parameter (?to)" in hints[0].message
    assert not any("can hold" in h.message for h in hints)
    assert not any(e.changes[0].label.endswith("_can_hold") for e in find_excuses(domain, problem))


def _files(tmp_path, case) -> tuple[list[str], tuple]:
    from iropro_drake.planning.pddl_io import write_domain, write_plan, write_problem

    domain, problem, plan, history, _ = build(case)
    (tmp_path / "d.pddl").write_text(write_domain(domain))
    (tmp_path / "p.pddl").write_text(write_problem(problem))
    args = [str(tmp_path / "d.pddl"), str(tmp_path / "p.pddl")]
    if plan:
        (tmp_path / "plan.txt").write_text(write_plan(plan))
        args += ["--plan", str(tmp_path / "plan.txt")]
    if history:
        (tmp_path / "history.json").write_text(
            json.dumps([[e.operation, *e.args] for e in history])
        )
        args += ["--history", str(tmp_path / "history.json")]
    return args, (domain, problem, plan, history)


@pytest.mark.parametrize("name", ["the user narrowed", "wrong plan - a BASE moved"])
def test_iropro_explain_prints_the_same_explanation(tmp_path, capsys, name):
    """The CLI and the GUI's review give the explanation of one function."""
    case = next(c for c in CASES if c["name"].startswith(name))
    args, (domain, problem, plan, history) = _files(tmp_path, case)
    assert main(["explain", *args, "--json"]) == 0
    printed = json.loads(capsys.readouterr().out)
    hints = explain(domain, problem, plan=plan, history=history, timeout_s=30)
    assert [h["message"] for h in printed] == [h.message for h in hints]
    assert printed[0]["edits"] == [dict(e) for e in hints[0].edits]


def test_a_bad_history_file_exits_2_with_one_line(tmp_path, capsys):
    args, _ = _files(tmp_path, CASES[0])
    (tmp_path / "h.json").write_text('{"set_type": 1}')
    assert main(["explain", *args, "--history", str(tmp_path / "h.json")]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert "h.json: write a list of edits" in line


def test_a_negative_goal_is_not_an_open_goal_when_it_holds():
    domain, problem, *_ = build(CASES[0])
    holds = Literal(edits.parse_literal("(on roof1 posb)").atom, False)
    only = dataclasses.replace(problem, goals=(holds,))
    assert open_goals(only) == [] and find_excuses(domain, only) == []
