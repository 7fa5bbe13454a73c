"""The user study on a second robot, a Franka Panda, from its scenario files alone.

One arm with one parallel gripper (the Franka hand, a claw): task 1 teaches ``move`` by
demonstration with it; tasks 4 and 5 widen it, and that one action moves the roofs of
tasks 6 to 8 too (no second demonstration, no edit in task 7). Every task and the Tower
of Hanoi (three discs) are executed physically and their goals seen by the camera.
"""

from __future__ import annotations

from iropro_drake.planning.study import HANOI_MOVES, study_tasks
from iropro_drake.workcell.study_session import TASK_IDS


def test_the_panda_does_every_task_and_hanoi_with_the_expected_plan(panda_study):
    results, _ = panda_study
    assert [r.task for r in results] == list(TASK_IDS)
    assert {r.task: r.reason for r in results if not r.ok} == {}
    expected = {str(t.number): {tuple(s.to_pddl() for s in p) for p in t.plans}
                for t in study_tasks("panda")}
    for result in results[:-1]:
        assert result.plan in expected[result.task], (result.task, result.plan)
    assert len(results[-1].plan) == HANOI_MOVES
    assert all(step.startswith("(move ") for r in results for step in r.plan)


def test_one_action_taught_once_with_the_one_arm_holds_every_block(panda_study):
    _, library = panda_study
    (move,) = library.actions
    assert (move.name, move.arm, move.program.gripper) == ("move", "main", "claw")
    assert len(move.demonstrations) == 1  # task 1's; task 6 teaches nothing here
    taught_on = {p: move.program.role(r).taught_on for p, r in move.roles.items()}
    assert taught_on == {"?obj": "base1", "?from": "posc", "?to": "posb"}
    assert {(p.name, p.type) for p in move.model.parameters} == {
        ("?obj", "obj"), ("?from", "element"), ("?to", "element")}
