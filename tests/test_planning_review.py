"""Review hints: each on a problem built to trigger it, none on a solvable problem."""

from __future__ import annotations

import pytest
from planning_domains import scene_problem, stages, tasks

from iropro_drake.planning import edits
from iropro_drake.planning.hints import Hint, explain, review, say
from iropro_drake.planning.model import lit


@pytest.fixture(scope="module")
def domains():
    return stages()


def codes(hints: tuple[Hint, ...]) -> list[str]:
    return [h.code for h in hints]


def test_no_hint_on_solvable_problems():
    for task in tasks():
        assert review(task.domain, task.problem) == (), task.title


def test_goal_no_action_can_make_true_names_the_parameter_to_change(domains):
    problem = scene_problem(
        "p", {"posa": ("base1",), "posc": ("cube1",)}, (lit("on", "base1", "posb"),)
    )
    hints = review(domains["move_cube"], problem)
    hint = hints[0]
    assert hint.code == "no-achiever"
    assert hint.message == (
        "No action can make 'BASE1 is on position B' true: move only takes objects of type "
        "CUBE as its first parameter (?obj), and BASE1 is BASE. Change its first parameter "
        "to OBJECT."
    )
    assert (hint.action, hint.object, hint.type) == ("move", "base1", "cube")


def test_goal_no_action_adds_at_all(domains):
    problem = scene_problem("p", {"posa": ("base1",)}, (lit("thin", "base1"),))
    hint = review(domains["house"], problem)[0]
    assert hint.code == "no-achiever" and hint.predicate == "thin"
    assert "no action adds 'thin' facts" in hint.message


def test_contradictory_goals(domains):
    problem = scene_problem(
        "p",
        {"posa": ("base1",), "posb": ("cube1",)},
        (lit("on", "cube1", "posc"), lit("clear", "posc")),
    )
    hints = review(domains["house"], problem)
    assert "contradictory-goals" in codes(hints)
    message = next(h for h in hints if h.code == "contradictory-goals").message
    assert "position C would be clear while CUBE1 is on it" in message
    both = scene_problem(
        "p",
        {"posa": ("base1",), "posb": ("cube1",)},
        (lit("on", "cube1", "posc"), lit("on", "base1", "posc")),
    )
    assert (
        "BASE1 and CUBE1 would both be on position C" in review(domains["house"], both)[0].message
    )


def test_goal_with_an_object_not_in_the_problem(domains):
    problem = scene_problem("p", {"posa": ("cube1",)}, (lit("on", "cube7", "posb"),))
    hint = review(domains["house"], problem)[0]
    assert (hint.code, hint.object) == ("unknown-object", "cube7")
    assert "CUBE7, which is not in the scene" in hint.message


def test_action_whose_parameter_types_match_no_object(domains):
    problem = scene_problem(
        "p", {"posa": ("base1",), "posb": ("base2",)}, (lit("on", "base1", "posc"),)
    )
    hints = review(domains["move_cube"], problem)
    hint = next(h for h in hints if h.code == "no-matching-object")
    assert (hint.action, hint.type) == ("move", "cube")
    assert "the scene has no CUBE" in hint.message


def test_action_never_applicable_names_the_precondition(domains):
    problem = scene_problem(
        "p", {"posa": ("base1",), "posb": ("base2",)}, (lit("on", "base1", "posc"),)
    )
    hints = review(domains["claw"], problem)
    never = next(h for h in hints if h.code == "never-applicable")
    assert never.action == "claw_move" and never.predicate == "thin"
    assert "'the claw can grip ?obj' is never true" in never.message


def test_goal_no_action_can_reach_names_the_parameter_to_widen(domains):
    task4 = tasks()[3]
    (hint,) = review(domains["move_obj"], task4.problem)
    assert hint.code == "no-achiever" and (hint.action, hint.type) == ("move", "position")
    assert hint.message.endswith("Change its third parameter to ELEMENT.")


def test_goal_unreachable_when_deletes_are_ignored_names_the_missing_fact(domains):
    domain = edits.add_precondition(domains["stackable"], "move", "(flat ?to)")  # move alone
    problem = scene_problem(
        "p", {"posa": ("cube1",), "posb": ("base1",)}, (lit("on", "cube1", "base1"),)
    )
    problem = problem.__class__(
        problem.name,
        problem.domain_name,
        problem.objects,
        problem.init - {lit("flat", "base1").atom},
        problem.goals,
    )
    hints = review(domain, problem)
    hint = next(h for h in hints if h.code == "unreachable-goal")
    assert hint.fact == "(flat base1)"
    assert "needs 'BASE1 has a flat top to put things on', which never becomes true" in hint.message


def test_goal_already_true(domains):
    problem = scene_problem(
        "p",
        {"posa": ("cube1",), "posb": ("base1",)},
        (lit("on", "cube1", "posa"), lit("on", "base1", "posc")),
    )
    hints = review(domains["house"], problem)
    assert codes(hints) == ["goal-already-true"]
    assert hints[0].message.startswith("'CUBE1 is on position A' is already true")


def test_explain_falls_back_to_the_planner():
    """Without the suction's move the claw may not take the flat CUBE: a negative
    precondition, which review's relaxed reachability ignores and the planner does not."""
    task8 = tasks()[7]
    claw_only = edits.remove_action(task8.domain, "move")
    assert review(claw_only, task8.problem) == ()
    hints = explain(claw_only, task8.problem, timeout_s=20)
    assert codes(hints) == ["no-plan"]
    hints = explain(task8.domain, task8.problem, timeout_s=20)
    assert codes(hints) == ["plan-found"] and "(move cube1 posa base1)" in hints[0].message
    assert hints[0].message.startswith("A plan of 2 steps exists: ")


def test_a_count_is_written_as_a_person_writes_it():
    from iropro_drake.planning.words import counted

    assert [counted(n, "step") for n in (0, 1, 2)] == ["0 steps", "1 step", "2 steps"]


def test_plain_words():
    assert say(lit("on", "cube1", "posa")) == "CUBE1 is on position A"
    assert say(lit("clear", "base1", positive=False)) == "something is on BASE1"
    assert say(lit("smaller", "d1", "d2")) == "smaller(D1, D2)"


def test_goal_with_an_unknown_predicate(domains):
    problem = scene_problem("p", {"posa": ("cube1",)}, (lit("ontop", "cube1", "posb"),))
    hint = review(domains["house"], problem)[0]
    assert (hint.code, hint.predicate) == ("unknown-predicate", "ontop")
    assert "which the domain does not define" in hint.message


def test_goal_with_the_wrong_number_of_objects(domains):
    problem = scene_problem("p", {"posa": ("cube1",)}, (lit("on", "cube1"),))
    hints = review(domains["house"], problem)
    assert codes(hints) == ["wrong-arity"]
    assert "gives 'on' 1 object(s); it takes 2" in hints[0].message
