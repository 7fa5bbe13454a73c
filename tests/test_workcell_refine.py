"""Teach by showing more, physically in one workcell (the session's shared one), through
the CLI as a user runs it.

Study task 4's second path: instead of editing types, the user shows ``move`` once more
(a cube onto a base: ``iropro teach task4 --refine move.json``); the plan for task 4 is
then found and executed, its goal seen. Study task 8's goal shown, not typed
(``iropro solve task8 --goal-scene house-goal``): the house set on the table by hand from
a scene file, perceived, its changed ``on`` relations proposed, the table put back; then
planned, executed, and the goal seen. The commands' workcell is the session's shared one
(``cli_workcell``), set to the command's scene, as a new one would be. A goal shown by
dragging a block in the 3D view: Meshcat's drag messages through the mouse spring (a
workcell of its own, with a Meshcat).
"""

from __future__ import annotations

import struct

import numpy as np
import pytest
from workcell_scenes import teach_move

from iropro_drake.cli import main
from iropro_drake.errors import UserInputError
from iropro_drake.planning.study import study_tasks
from iropro_drake.teaching.library import ActionLibrary
from iropro_drake.teaching.taught import TaughtAction
from iropro_drake.workcell.execution import goals_met, parse_goals
from iropro_drake.workcell.scripted import demonstrate_pick_and_place
from iropro_drake.workcell.study_session import solve_task


@pytest.fixture
def cli_workcell(workcell, monkeypatch):
    """The CLI's ``Workcell(scene, max_replans=..., robot=...)`` is the session's shared
    workcell (the default robot's), reset to that scene (building a diagram per command
    would cost the suite)."""
    kept = workcell.max_replans

    def shared(scene, *, max_replans: int = 3, robot: str | None = None):
        assert robot in (None, workcell.robot), robot
        workcell.reset(scene)
        workcell.max_replans = max_replans
        return workcell

    monkeypatch.setattr("iropro_drake.workcell.workcell.Workcell", shared)
    yield workcell
    workcell.max_replans = kept


@pytest.fixture(scope="module")
def taught_move(workcell):
    """Task 1's demonstration (suction: base1 from C onto B), shown in the workcell."""
    task1 = study_tasks()[0]
    workcell.reset(task1.scene)
    teach = task1.teach
    return demonstrate_pick_and_place(workcell, teach.arm, teach.block, teach.target)


def test_task_4_by_showing_move_once_more(cli_workcell, taught_move, tmp_path, capsys):
    task4 = study_tasks()[3]
    assert taught_move.signature() == "move(BASE, POSITION, POSITION)"
    shown, refined = tmp_path / "move.json", tmp_path / "move2.json"
    shown.write_text(taught_move.to_json())
    # (a showing with the other gripper is refused in words: below, and tests/test_web_refine.py)
    code = main(["teach", task4.scene, "--refine", str(shown), "--block", "cube1",
                 "--goal", "base1", "--out", str(refined)])
    out, err = capsys.readouterr()
    assert code == 0, err
    lines = out.strip().splitlines()
    assert any(line.startswith("?to may now be a BASE as well as a POSITION") and
               "you put CUBE1 on BASE1" in line for line in lines), out
    assert lines[-1] == (f"refined move(OBJECT, POSITION, ELEMENT) from 2 demonstrations; "
                         f"wrote {refined}")
    move = TaughtAction.from_json(refined.read_text())
    assert set(move.model.preconditions) == {"(on ?obj ?from)", "(clear ?to)"}
    assert len(move.demonstrations) == 2 and move.chosen == 0

    library = ActionLibrary().with_action(move)
    expected = [tuple(s.to_pddl() for s in plan) for plan in task4.plans]
    ok, plan, is_expected, reason, _ = solve_task(
        cli_workcell, library, task4.scene, task4.goal_texts, expected, {})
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


def test_task_8_goal_shown_not_typed(cli_workcell, taught_move, tmp_path, capsys):
    actions = tmp_path / "actions.json"
    actions.write_text(study_library(cli_workcell, taught_move).to_json())
    task8 = study_tasks()[7]
    code = main(["solve", task8.scene, "--actions", str(actions), "--goal-scene", "house-goal"])
    out, err = capsys.readouterr()
    assert code == 0, err
    lines = out.strip().splitlines()
    assert lines[0] == "goal shown: CUBE1 is on BASE1; ROOF1 is on CUBE1", out
    # Planned from the start put back (cube1 from A): the plan the typed goal gives.
    steps = [line for line in lines if " step 1 of 2: " in line or " step 2 of 2: " in line]
    assert [line.split(": ", 1)[1] for line in steps] == [
        s.to_pddl() for s in task8.plan], out
    assert "done: the goal is seen to hold" in lines[-1], out
    assert goals_met(parse_goals(task8.goal_texts), cli_workcell.perceive())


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
    # (a block set partly out of the camera's view: refused, the table back; below)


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


EDGE_GOAL = """description: "task 8's cube set down at the table's edge, partly out of view"
objects:
- {name: cube1, type: cube, X_WO: {translation: [0.656, 0.55, 0.806]}}
"""


@pytest.mark.parametrize("goal_scene, words", [
    ("task8", "goal: no block is anywhere other than at the start"),
    ("{edge}", "goal: CUBE1 is partly out of the camera's view"),
])
def test_a_shown_goal_perception_refuses_is_one_line_and_exit_2(
        cli_workcell, capsys, tmp_path, goal_scene, words):
    """Perceived on the table (the shared workcell), refused before any planning; the
    table goes back to the start."""
    edge = tmp_path / "edge.yaml"
    edge.write_text(EDGE_GOAL)
    actions = tmp_path / "actions.json"
    actions.write_text(ActionLibrary(actions=(teach_move(),)).to_json())
    code = main(["solve", "task8", "--actions", str(actions),
                 "--goal-scene", goal_scene.replace("{edge}", str(edge))])
    out, err = capsys.readouterr()
    assert code == 2, err
    assert words in err and len(err.strip().splitlines()) == 1, err
    assert out == ""
    back = cli_workcell.perceive()  # (the CLI's workcell is the shared one)
    assert on_relations(back) == on_relations(cli_workcell.reset("task8"))


def msgpack(value) -> bytes:
    """The few msgpack forms meshcat.html sends (map, short str, array, float64)."""
    if isinstance(value, dict):
        return bytes([0x80 | len(value)]) + b"".join(msgpack(k) + msgpack(v)
                                                      for k, v in value.items())
    if isinstance(value, str):
        raw = value.encode()
        return (bytes([0xA0 | len(raw)]) if len(raw) < 32 else bytes([0xD9, len(raw)])) + raw
    if isinstance(value, list | tuple):
        return bytes([0x90 | len(value)]) + b"".join(msgpack(v) for v in value)
    return b"\xcb" + struct.pack(">d", float(value))


def test_a_block_dragged_in_the_3d_view_is_the_goal():
    """The 3D view's way: Meshcat's ctrl-drag messages (as meshcat.html streams them each
    frame: the grabbed point, the cursor's target) reach the diagram's mouse spring,
    which pulls the block through the physics; let go, it rests where the user put it,
    and that is the goal. (A real mouse drag on Meshcat's canvas from Playwright was not
    attempted: the 3D view renders in software GL, about a core, and the drag would need
    a block's pixel found on it; meshcat.html's part, picking the point, is not tested.)"""
    from pydrake.geometry import Meshcat, MeshcatParams

    from iropro_drake.station.station import MOUSE_STIFFNESS
    from iropro_drake.workcell.workcell import Workcell

    meshcat = Meshcat(MeshcatParams(host="localhost"))
    workcell = Workcell("task8", meshcat=meshcat)
    workcell.simulator.set_target_realtime_rate(0.0)  # (the GUI's pace is real time)
    start = workcell.start_showing_goal()
    # Meshcat names the block's body by its model instance (its slot in the stock).
    grabbed = f"/drake/illustration/{workcell._stock.slot_of('cube1')}/cube"
    sag = 9.81 / MOUSE_STIFFNESS  # the spring is mass-scaled (1/s²): the block hangs
    x, y, table = start.landmark("posm").pose.xyz

    def drag(target, seconds: float) -> None:
        end = workcell.time + seconds
        while workcell.time < end:
            meshcat._InjectWebsocketMessage(msgpack({
                "type": "mouse_drag", "name": grabbed,
                "drag_anchor": list(workcell.true_pose("cube1").xyz),
                "drag_target": [*target[:2], target[2] + sag]}))
            workcell.advance(0.02)

    drag((x, y, table + 0.07), 0.6)  # from A, up and over to M
    drag((x, y, table + 0.025), 0.5)  # down, just above the table
    meshcat._InjectWebsocketMessage(msgpack({"type": "mouse_drag", "name": "",
                                             "drag_anchor": [], "drag_target": []}))
    workcell.advance(0.3)  # let go: it drops and rests
    dropped = workcell.true_pose("cube1").xyz
    assert np.hypot(dropped[0] - x, dropped[1] - y) < 0.03, dropped
    assert workcell.use_as_goal().texts() == ("(on cube1 posm)",)
    assert on_relations(workcell.perceive()) == on_relations(start)  # the table is back
