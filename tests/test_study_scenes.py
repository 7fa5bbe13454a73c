"""The study's symbolic tasks and the station's scenes are one list: each task's initial
state is what perception reports for ``diagrams/task<N>.yaml``, and every plan keeps each
arm within its reach."""

from __future__ import annotations

import numpy as np
import pytest

from iropro_drake.paths import DIAGRAMS_DIR
from iropro_drake.perception.knowledge import load_types
from iropro_drake.perception.scene import perception_for, scene_truth
from iropro_drake.planning import edits
from iropro_drake.planning.model import lit
from iropro_drake.planning.planner import Solved, solve
from iropro_drake.planning.plans import PlanStep, validate_plan
from iropro_drake.planning.problems import problem_from_world
from iropro_drake.planning.study import ACTION_ARMS, study_domains, study_tasks, unreachable_steps
from iropro_drake.station.scenario import load_scenario, object_poses

TASKS = study_tasks()


def _scenario(task):
    return load_scenario(DIAGRAMS_DIR / f"task{task.number}.yaml")


@pytest.fixture(scope="module")
def scenarios():
    return {task.number: _scenario(task) for task in TASKS}


def test_the_study_has_eight_tasks_with_scenes():
    assert [t.number for t in TASKS] == list(range(1, 9))
    assert all((DIAGRAMS_DIR / f"task{t.number}.yaml").is_file() for t in TASKS)


@pytest.mark.parametrize("task", TASKS, ids=lambda t: f"task{t.number}")
def test_study_problem_is_the_perceived_ground_truth_of_its_scene(scenarios, task):
    scenario = scenarios[task.number]
    perception = perception_for(scenario)
    truth = perception.state(scene_truth(scenario))
    perceived = problem_from_world(truth, task.problem.goals, domain=task.domain)
    assert perceived.object_types == task.problem.object_types
    assert perceived.init == task.problem.init


@pytest.mark.parametrize("task", TASKS, ids=lambda t: f"task{t.number}")
def test_scene_file_names_its_blocks_as_perception_does(scenarios, task):
    scenario = scenarios[task.number]
    truth = scene_truth(scenario)
    for placed in object_poses(scenario):
        (named,) = [lm for lm in truth if np.allclose(lm.pose.xyz, placed.X_WO[:3, 3], atol=1e-9)]
        assert (named.name, named.type) == (placed.name, placed.type)


@pytest.mark.parametrize("task", TASKS, ids=lambda t: f"task{t.number}")
def test_expected_and_planned_steps_stay_within_each_arms_reach(scenarios, task):
    reach = scenarios[task.number].reach
    assert {ACTION_ARMS[step.action] for step in task.plan} <= set(reach)
    assert unreachable_steps(task.domain, task.problem, task.plan, reach) == []
    outcome = solve(task.domain, task.problem)
    assert isinstance(outcome, Solved)
    assert unreachable_steps(task.domain, task.problem, outcome.plan, reach) == []


def test_task8_without_its_edit_can_send_the_claw_to_a(scenarios):
    """Task 7's domain lets the claw take the CUBE from A, which the claw arm does not
    reach; task 8's edit (claw_move only for what is not flat) leaves that to the suction."""
    task = TASKS[7]
    reach = scenarios[8].reach
    assert "A" not in reach["left"] and "A" in reach["right"]
    by_claw = (PlanStep("claw_move", ("cube1", "posa", "base1")), task.plan[1])
    before_edit = study_domains()[6]
    assert validate_plan(before_edit, task.problem, by_claw).valid
    assert unreachable_steps(before_edit, task.problem, by_claw, reach) == [
        "step 1 (claw_move cube1 posa base1): the left arm does not reach posa"
    ]
    assert not validate_plan(task.domain, task.problem, by_claw).valid


def test_perceived_hanoi_scene_is_solved_by_the_study_domain_in_seven_moves():
    """The Hanoi scene, as perception reports it, is a problem of the study's final domain
    once perception's disc types are declared; the BASE on A keeps it three-peg Hanoi."""
    scenario = load_scenario(DIAGRAMS_DIR / "hanoi.yaml")
    perception = perception_for(scenario)
    truth = perception.state(scene_truth(scenario))
    domain = edits.add_types(study_domains()[-1], load_types().hierarchy)
    goals = (
        lit("on", "large_disc1", "posb"),
        lit("on", "medium_disc1", "large_disc1"),
        lit("on", "small_disc1", "medium_disc1"),
    )
    problem = problem_from_world(truth, goals, domain=domain, name="hanoi")
    outcome = solve(domain, problem)
    assert isinstance(outcome, Solved) and outcome.length == 7
    assert {step.action for step in outcome.plan} == {"move"}  # discs are flat: suction
    assert validate_plan(domain, problem, outcome.plan).valid
    assert unreachable_steps(domain, problem, outcome.plan, scenario.reach) == []


def test_a_perceived_type_cannot_change_a_declared_types_parent():
    with pytest.raises(edits.EditRejected, match="already a kind of"):
        edits.add_types(study_domains()[-1], {"cube": "position"})
