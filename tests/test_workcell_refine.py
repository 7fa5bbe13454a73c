"""Study task 4's second path, physically in one workcell: instead of editing types, the
user shows ``move`` once more (a cube onto a base); the plan for task 4 is then found and
executed, and its goal seen."""

from __future__ import annotations

import pytest
from workcell_scenes import teach_move

from iropro_drake.cli import main
from iropro_drake.planning.study import study_tasks
from iropro_drake.teaching.library import ActionLibrary
from iropro_drake.workcell.scripted import demonstrate_pick_and_place, show_again
from iropro_drake.workcell.study_session import solve_task


def test_task_4_by_showing_move_once_more(workcell):
    task1, task4 = study_tasks()[0], study_tasks()[3]
    workcell.reset(task1.scene)
    teach = task1.teach
    library = ActionLibrary().with_action(
        demonstrate_pick_and_place(workcell, teach.arm, teach.block, teach.target))
    assert library.action("move").signature() == "move(BASE, POSITION, POSITION)"

    # (a showing with the other gripper is refused in words: tests/test_web_refine.py)
    workcell.reset(task4.scene)
    library, refinement = show_again(workcell, library, "move", "cube1", "base1")
    move = library.action("move")
    assert move.signature() == "move(OBJECT, POSITION, ELEMENT)"
    assert set(move.model.preconditions) == {"(on ?obj ?from)", "(clear ?to)"}
    assert any(line.startswith("?to may now be a BASE") for line in refinement.changes)
    assert len(move.demonstrations) == 2 and move.chosen == 0

    expected = [tuple(s.to_pddl() for s in plan) for plan in task4.plans]
    ok, plan, is_expected, reason, _ = solve_task(
        workcell, library, task4.scene, task4.goal_texts, expected, {})
    assert ok, reason
    assert is_expected and plan == ("(move cube1 posc base1)",)


@pytest.mark.parametrize("argv, words", [
    (["--refine", "/nonexistent.json"], "no such taught action file"),
    (["--refine", "{action}", "--arm", "left"],
     "you moved CUBE1 with the claw; move uses the suction cup"),
    ([], "--arm: say which arm"),
])
def test_teach_refine_bad_input_is_one_line_and_exit_2(capsys, tmp_path, argv, words):
    action = tmp_path / "move.json"
    action.write_text(teach_move().to_json())
    argv = [a.replace("{action}", str(action)) for a in argv]
    code = main(["teach", "task4", "--block", "cube1", "--goal", "base1",
                 "--out", str(tmp_path / "out.json"), *argv])
    err = capsys.readouterr().err
    assert code == 2, err
    assert words in err and len(err.strip().splitlines()) == 1
