"""Teach by showing more, physically in one workcell (the session's shared one).

Study task 4's second path: instead of editing types, the user shows ``move`` once more
(a cube onto a base); the plan for task 4 is then found and executed, its goal seen.
Study task 8's goal shown, not typed: the house set on the table by hand (from a scene
file, as ``iropro solve --goal-scene`` does), perceived, its changed ``on`` relations
proposed, the table put back; then planned, executed, and the goal seen."""

from __future__ import annotations

import pytest
from workcell_scenes import teach_move

from iropro_drake.cli import main
from iropro_drake.errors import UserInputError
from iropro_drake.planning.study import study_tasks
from iropro_drake.teaching.library import ActionLibrary
from iropro_drake.workcell.cli import _shown_goal
from iropro_drake.workcell.execution import goals_met, parse_goals
from iropro_drake.workcell.scripted import demonstrate_pick_and_place, show_again
from iropro_drake.workcell.study_session import solve_task
from iropro_drake.world import Pose


@pytest.fixture(scope="module")
def taught_move(workcell):
    """Task 1's demonstration (suction: base1 from C onto B), shown in the workcell."""
    task1 = study_tasks()[0]
    workcell.reset(task1.scene)
    teach = task1.teach
    return demonstrate_pick_and_place(workcell, teach.arm, teach.block, teach.target)


def test_task_4_by_showing_move_once_more(workcell, taught_move):
    task4 = study_tasks()[3]
    library = ActionLibrary().with_action(taught_move)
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


def study_library(workcell, taught_move) -> ActionLibrary:
    """The study's actions after task 8's edits (task 6's claw_move shown here)."""
    library = ActionLibrary()
    for task in study_tasks():
        if task.teach is not None and task.teach.action == "move":
            library = library.with_action(taught_move)
        elif task.teach is not None:
            workcell.reset(task.scene)
            demo = task.teach
            library = library.with_action(demonstrate_pick_and_place(
                workcell, demo.arm, demo.block, demo.target, name=demo.action))
        for edit in task.edits:
            library = edit.apply(library)
    return library


def test_task_8_goal_shown_not_typed(workcell, taught_move):
    library = study_library(workcell, taught_move)
    task8 = study_tasks()[7]
    start = workcell.reset(task8.scene)
    goals = _shown_goal(workcell, "house-goal", all_on=False, quiet=True)
    assert goals == ("(on cube1 base1)", "(on roof1 cube1)") == task8.goal_texts
    back = workcell.perceive()  # the table went back to the start
    assert on_relations(back) == on_relations(start)

    result = workcell.plan(library, goals, world=back)
    assert result.ok, result.reason
    assert tuple(s.to_pddl() for s in result.steps) == tuple(
        s.to_pddl() for s in task8.plan)
    outcome = workcell.execute(library, result.steps, goals)
    assert outcome.ok, outcome.reason
    assert goals_met(parse_goals(goals), workcell.perceive())


def on_relations(world) -> set[str]:
    return {a.to_pddl() for a in world.atoms if a.predicate == "on"}


def test_blocks_set_by_hand_on_the_map_are_the_goal(workcell):
    """The GUI's way: each block put on a landmark by hand (no robot, no library)."""
    start = workcell.reset("task8")
    workcell.start_showing_goal()
    with pytest.raises(UserInputError, match="no block is anywhere other than at the start"):
        workcell.use_as_goal()
    workcell.put_on("cube1", "base1")
    seen = workcell.put_on("roof1", "cube1")
    assert {"(on cube1 base1)", "(on roof1 cube1)"} <= on_relations(seen)
    shown = workcell.use_as_goal(all_on=True)
    assert shown.texts() == ("(on base1 posb)", "(on cube1 base1)", "(on roof1 cube1)")
    assert on_relations(workcell.perceive()) == on_relations(start)
    with pytest.raises(UserInputError, match="press Show the goal first"):
        workcell.put_on("cube1", "base1")
    # A block set down at the table's edge, partly out of the camera's view: refused.
    workcell.start_showing_goal()
    workcell.place("cube1", Pose(xyz=(0.656, 0.55, 0.806)))
    with pytest.raises(UserInputError, match="partly out of the camera's view"):
        workcell.use_as_goal()
    assert on_relations(workcell.cancel_showing_goal()) == on_relations(start)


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


@pytest.mark.parametrize("argv, words", [
    (["--goal-scene", "nosuchscene"], "no such scene file"),
    (["--goal", "(on cube1 base1)", "--all-on"], "--all-on: only with --goal-scene"),
])
def test_solve_goal_scene_bad_input_is_one_line_and_exit_2(capsys, tmp_path, argv, words):
    actions = tmp_path / "actions.json"
    actions.write_text(ActionLibrary(actions=(teach_move(),)).to_json())
    code = main(["solve", "task8", "--actions", str(actions), *argv])
    err = capsys.readouterr().err
    assert code == 2, err
    assert words in err and len(err.strip().splitlines()) == 1
