"""Faults during execution, each physical, on task 8 (build a house) with the actions the
study session taught: a block nudged between steps, the block to stack on moved while
the arm carries a cube to it, a block taken away, a landmark out of the arm's reach."""

from __future__ import annotations

import numpy as np
import pytest

from iropro_drake.paths import DIAGRAMS_DIR
from iropro_drake.planning.study import study_tasks
from iropro_drake.workcell.execution import replay_step
from iropro_drake.world import Pose

HOUSE = study_tasks()[7]
GOALS = HOUSE.goal_texts
M = (0.656, -0.02)


@pytest.fixture()
def house(workcell, study):
    """Task 8's scene set up, its plan made; (workcell, library, plan)."""
    _, library, _, _ = study
    workcell.reset(HOUSE.scene)
    result = workcell.plan(library, GOALS)
    assert result.ok and result.steps == HOUSE.plan
    return workcell, library, result.steps


def moved(pose: Pose, dx=0.0, dy=0.0, x=None, y=None) -> Pose:
    px, py, pz = pose.xyz
    return Pose(xyz=(x if x is not None else px + dx, y if y is not None else py + dy, pz),
                quat_wxyz=pose.quat_wxyz)


def on_event(workcell, kind, step, action):
    """Run ``action()`` once, when the event ``kind`` of ``step`` (0-based) comes."""
    done = []

    def callback(event):
        if not done and event.kind == kind and event.step == step:
            done.append(event)
            action()

    workcell.subscribe(callback)
    return done


def test_a_block_nudged_3cm_between_steps_is_picked_where_it_now_is(house):
    workcell, library, plan = house
    roof = workcell.true_pose("roof1")
    fired = on_event(workcell, "verified", 0,
                     lambda: workcell.place("roof1", moved(roof, dx=-0.02, dy=0.022)))
    outcome = workcell.execute(library, plan, GOALS)
    assert fired and outcome.ok, outcome.reason
    assert outcome.replans == 0
    cube, roof_after = workcell.true_pose("cube1"), workcell.true_pose("roof1")
    assert np.linalg.norm(np.subtract(roof_after.xyz[:2], cube.xyz[:2])) < 0.015
    assert roof_after.xyz[2] > cube.xyz[2] + 0.04


def test_target_moved_while_carrying_is_noticed_and_replanned(house):
    workcell, library, plan = house
    base = workcell.true_pose("base1")
    started = on_event(workcell, "step_started", 0, lambda: None)
    workcell.start_execution(library, plan, GOALS)
    while not started:
        workcell.advance(0.1)
    lifted_at = workcell.time + 4.2  # the cube is up in the air, on its way to base1
    while workcell.time < lifted_at:
        workcell.advance(0.1)
    assert workcell.true_pose("cube1").xyz[2] > 0.85  # carried
    workcell.place("base1", moved(base, x=M[0], y=M[1]))
    state = workcell.run_until_idle()
    kinds = [e.kind for e in state.events]
    assert "mismatch" in kinds and "replanned" in kinds
    mismatch = next(e for e in state.events if e.kind == "mismatch")
    assert "cube1 is on posb, but it should be on base1" in mismatch.text
    assert state.mode == "done", state.reason
    cube, base_now = workcell.true_pose("cube1"), workcell.true_pose("base1")
    assert np.linalg.norm(np.subtract(base_now.xyz[:2], M)) < 0.02
    assert np.linalg.norm(np.subtract(cube.xyz[:2], base_now.xyz[:2])) < 0.015


def test_a_block_taken_away_fails_naming_the_goal(house):
    workcell, library, plan = house
    on_event(workcell, "verified", 0, lambda: workcell.remove("roof1"))
    outcome = workcell.execute(library, plan, GOALS)
    assert outcome.status == "failed" and not outcome.ok
    assert "(on roof1 cube1)" in outcome.reason and "roof1 is not on the table" in outcome.reason


def test_a_goal_out_of_reach_gets_no_plan_and_the_hint_names_the_arm(workcell, study, tmp_path):
    _, library, _, _ = study
    scene = tmp_path / "roof_on_a.yaml"
    scene.write_text('description: "a ROOF on A, where the claw cannot reach"\nobjects:\n'
                     "- {name: roof1, type: roof, X_WO: {translation: [0.656, -0.33, 0.805]}}\n")
    world = workcell.reset(scene)
    assert [lm.name for lm in world.landmarks if lm.type == "roof"] == ["roof1"]
    result = workcell.plan(library, ["(on roof1 posm)"])
    assert not result.ok
    reason = result.reason.lower()
    assert "only claw_move (the left arm) can lift roof1" in reason
    assert "the left arm cannot reach position a" in reason
    assert "posa" not in result.reach["left"] and "posa" in result.reach["right"]
    # Forcing the claw there anyway fails before anything moves, saying why.
    q_before = workcell.joint_positions("left")
    step = replay_step(library.action("claw_move"), {"to": "posm"}, world)
    outcome = workcell.execute(library, [step], [], max_replans=0)
    assert outcome.status == "failed"
    assert "the left arm cannot reach roof1" in outcome.reason
    assert np.max(np.abs(workcell.joint_positions("left") - q_before)) < 0.01


def test_a_block_nudged_against_another_is_still_seen_apart(workcell, study, tmp_path):
    """Task 8 with a second ROOF 9 cm from the first: after the first step the ROOF on C
    is pushed 2 cm, to 2.5 mm from the other. Perception still sees two ROOFs (not one
    OBJECT), so the ROOF is found where it now is and the house is built."""
    _, library, _, _ = study
    scene = tmp_path / "house_and_a_roof.yaml"
    scene.write_text((DIAGRAMS_DIR / f"{HOUSE.scene}.yaml").read_text()
                     + "- {name: roof2, type: roof, X_WO: {translation: [0.656, 0.16, 0.805]}}\n")
    world = workcell.reset(scene)
    assert sorted(lm.name for lm in world.landmarks if lm.type == "roof") == ["roof1", "roof2"]
    result = workcell.plan(library, GOALS)
    assert result.ok and result.steps == HOUSE.plan
    roof = workcell.true_pose("roof1")
    fired = on_event(workcell, "verified", 0,
                     lambda: workcell.place("roof1", moved(roof, dy=-0.0205)))
    outcome = workcell.execute(library, result.steps, GOALS)
    assert fired and outcome.ok, outcome.reason
    cube, roof_after = workcell.true_pose("cube1"), workcell.true_pose("roof1")
    assert np.linalg.norm(np.subtract(roof_after.xyz[:2], cube.xyz[:2])) < 0.015
    assert roof_after.xyz[2] > cube.xyz[2] + 0.04
    other = workcell.true_pose("roof2").xyz
    assert np.linalg.norm(np.subtract(other[:2], (0.656, 0.16))) < 0.01  # left alone


def test_a_block_nudged_as_the_claw_comes_down_is_missed_then_picked_where_it_now_is(house):
    """The roof is pushed 5 cm aside after the camera saw it and the arm set off for it:
    the claw closes on nothing, says so, lets go, backs out; the camera looks again and
    the step is planned again from where the roof is now (before, the execution failed
    here, and the eval counted it "out of reach")."""
    workcell, library, plan = house
    started = on_event(workcell, "step_started", 1, lambda: None)
    workcell.start_execution(library, plan, GOALS)
    while not started:
        workcell.advance(0.1)
    workcell.advance(0.5)  # on its way to the roof, far above it
    roof = workcell.true_pose("roof1")
    workcell.place("roof1", moved(roof, dy=-0.05))
    state = workcell.run_until_idle()
    kinds = [e.kind for e in state.events]
    missed = [e.text for e in state.events if e.kind == "grasp_missed"]
    assert missed and "the claw closed on nothing" in missed[0], kinds
    assert "replanned" in kinds and state.mode == "done", state.reason
    cube, roof_after = workcell.true_pose("cube1"), workcell.true_pose("roof1")
    assert np.linalg.norm(np.subtract(roof_after.xyz[:2], cube.xyz[:2])) < 0.015
    assert roof_after.xyz[2] > cube.xyz[2] + 0.04
