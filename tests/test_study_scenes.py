"""The study's symbolic tasks and the station's scenes are one list: each task's initial
state (written by hand as stacks) is what perception reports for its scene's ground truth,
each task's edit is needed, and the planner, with the reach the system adds, finds one of
the task's right plans."""

from __future__ import annotations

import numpy as np
import pytest

from iropro_drake.camera.scene import perception_for, scene_truth
from iropro_drake.paths import DIAGRAMS_DIR
from iropro_drake.planning import edits
from iropro_drake.planning.hold import is_hold
from iropro_drake.planning.planner import Solved, Unsolvable, solve
from iropro_drake.planning.plans import PlanStep, validate_plan
from iropro_drake.planning.problems import problem_from_world
from iropro_drake.planning.reach import reach_facts
from iropro_drake.planning.study import (
    HANOI_MOVES,
    STUDY_REACH,
    hanoi_problem,
    hanoi_types,
    study_planning_domain,
    study_tasks,
)
from iropro_drake.station.scenario import load_scenario, object_poses

TASKS = study_tasks()


@pytest.fixture(scope="module")
def scenarios():
    return {t.number: load_scenario(DIAGRAMS_DIR / f"{t.scene}.yaml") for t in TASKS}


def test_the_study_has_the_papers_eight_tasks_in_order():
    assert [t.title for t in TASKS] == [
        "move a BASE", "move a BASE to any position", "swap two BASEs",
        "stack a CUBE on a BASE", "do not stack a CUBE on a ROOF",
        "move a ROOF with the claw", "stack a ROOF on a CUBE", "build a house",
    ]
    assert [t.number for t in TASKS if t.teach] == [1, 6]
    assert [(t.teach.arm, t.teach.action) for t in TASKS if t.teach] == [
        ("right", "move"), ("left", "claw_move")]


@pytest.mark.parametrize("task", TASKS, ids=lambda t: f"task{t.number}")
def test_study_problem_is_the_perceived_ground_truth_of_its_scene(scenarios, task):
    scenario = scenarios[task.number]
    truth = perception_for(scenario).state(scene_truth(scenario))
    perceived = problem_from_world(truth, task.goals, domain=task.domain)
    assert perceived.object_types == task.problem.object_types
    # The system's own facts (reach, what each gripper holds) are added by the workcell.
    statics = {a for a in task.problem.init
               if not (a.predicate.startswith("reaches_") or is_hold(a.predicate))}
    assert perceived.init == statics


@pytest.mark.parametrize("task", TASKS, ids=lambda t: f"task{t.number}")
def test_scene_file_names_its_blocks_as_perception_does(scenarios, task):
    scenario = scenarios[task.number]
    truth = scene_truth(scenario)
    for placed in object_poses(scenario):
        (named,) = [lm for lm in truth if np.allclose(lm.pose.xyz, placed.X_WO[:3, 3], atol=1e-9)]
        assert (named.name, named.type) == (placed.name, placed.type)


@pytest.mark.parametrize("task", TASKS, ids=lambda t: f"task{t.number}")
def test_planner_finds_one_of_the_right_plans(task):
    outcome = solve(task.planning_domain(), task.problem)
    assert isinstance(outcome, Solved)
    assert outcome.plan in task.plans
    for plan in task.plans:
        assert validate_plan(task.planning_domain(), task.problem, plan).valid


# A plan each edit rules out (valid before the edit, wrong after), or None when the task
# has no plan at all before its edit.
WRONG_BEFORE_EDIT = {
    4: None,
    5: (PlanStep("move", ("cube2", "posa", "roof1")),),  # a cube on a roof
    6: (PlanStep("move", ("roof1", "posc", "posm")),),  # the cup on a ridged roof
    7: None,
}


@pytest.mark.parametrize("task", [t for t in TASKS if t.edits], ids=lambda t: f"task{t.number}")
def test_each_tasks_edit_is_needed(task):
    before = TASKS[task.number - 2].domain
    if task.teach is not None:
        before = edits.add_action(before, task.domain.action(task.teach.action))
    before, after = study_planning_domain(before), task.planning_domain()
    wrong = WRONG_BEFORE_EDIT[task.number]
    if wrong is None:
        assert isinstance(solve(before, task.problem), Unsolvable)
    else:
        assert validate_plan(before, task.problem, wrong).valid
        assert not validate_plan(after, task.problem, wrong).valid


def test_task3_without_clear_target_swaps_through_each_other():
    """The inferred move carries (clear ?to) from the demonstration (the paper's task-3
    fix); without it the planner puts base1 on A while base2 is still there."""
    task = TASKS[2]
    without = edits.remove_precondition(task.domain, "move", "(clear ?to)")
    outcome = solve(study_planning_domain(without), task.problem)
    assert isinstance(outcome, Solved) and len(outcome.plan) == 2
    assert outcome.plan not in task.plans


def test_house_never_sends_the_claw_to_a():
    """With claw_move widened to any OBJECT, reach alone keeps the claw away from A."""
    task = TASKS[7]
    widened = edits.generalise_parameter(task.domain, "claw_move", "?obj", "OBJECT")
    by_claw = (PlanStep("claw_move", ("cube1", "posa", "base1")), task.plan[1])
    domain = study_planning_domain(widened)
    assert not validate_plan(domain, task.problem, by_claw).valid
    outcome = solve(domain, task.problem)
    assert isinstance(outcome, Solved) and outcome.plan[0].action == "move"


def test_house_is_unsolvable_when_no_arm_reaches_a():
    task = TASKS[7]
    no_a = {arm: [p for p in names if p != "posa"] for arm, names in STUDY_REACH.items()}
    init = {a for a in task.problem.init if not a.predicate.startswith("reaches_")}
    init |= reach_facts({arm: [*names, "base1", "roof1"] for arm, names in no_a.items()})
    problem = task.problem.__class__(task.problem.name, task.problem.domain_name,
                                     task.problem.objects, frozenset(init), task.problem.goals)
    assert isinstance(solve(task.planning_domain(), problem), Unsolvable)


def test_hanoi_three_discs_is_seven_suction_moves():
    domain = study_planning_domain(edits.add_types(TASKS[-1].domain, hanoi_types()))
    outcome = solve(domain, hanoi_problem())
    assert isinstance(outcome, Solved) and len(outcome.plan) == HANOI_MOVES
    assert {step.action for step in outcome.plan} == {"move"}
