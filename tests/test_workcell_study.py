"""The user study end to end, physically, as one user's session in one workcell.

Tasks 1 and 6 are taught by demonstration through the demo API (perceived before and
after by the head camera: no model is written by hand), the other tasks edit through the
action library; every task perceives its scene, plans, executes with verification and
sees its goal hold. The Tower of Hanoi with three discs follows (7 moves, each checked).
"""

from __future__ import annotations

import numpy as np
import pytest

from iropro_drake.planning.study import HANOI_MOVES, study_tasks
from iropro_drake.workcell.study_session import TASK_IDS

TITLES = {str(t.number): t.title for t in study_tasks()}


def test_every_task_and_hanoi_reach_their_goal_with_the_expected_plan(study):
    results, *_ = study
    assert [r.task for r in results] == list(TASK_IDS)
    failed = {r.task: r.reason for r in results if not r.ok}
    assert failed == {}
    for result in results:
        assert result.expected_plan, (result.task, result.plan)


def test_every_step_succeeded_first_time(study):
    results, *_ = study
    assert all(r.replans == 0 for r in results)
    assert [r.steps_first_time for r in results] == [len(r.plan) for r in results]
    assert len(results[-1].plan) == HANOI_MOVES


def test_the_demonstrations_were_inferred_from_the_camera(study):
    _, library, events, _ = study
    move, claw_move = library.action("move"), library.action("claw_move")
    assert (move.arm, claw_move.arm) == ("right", "left")
    # Task 1 taught move on a BASE from C to B; later tasks widened it.
    assert {(p.name, p.type) for p in move.model.parameters} == {
        ("?obj", "obj"), ("?from", "element"), ("?to", "element")}
    # No "(flat ?obj)" from task 6: what the cup can hold is the system's (suction_can_hold).
    assert {"(on ?obj ?from)", "(clear ?to)", "(clear ?obj)", "(stackable ?obj ?to)"
            } == set(move.model.preconditions)
    taught_on = {p: move.program.role(r).taught_on for p, r in move.roles.items()}
    assert taught_on == {"?obj": "base1", "?from": "posc", "?to": "posb"}
    claw_on = {p: claw_move.program.role(r).taught_on for p, r in claw_move.roles.items()}
    assert claw_on == {"?obj": "roof1", "?from": "posc", "?to": "posm"}
    assert claw_move.model.parameters[0].type == "roof"
    saved = [e for e in events if e.kind == "pose_saved"]
    assert len(saved) == 12  # six keyframes per demonstration


def test_hanoi_ends_with_the_discs_stacked_on_b(study):
    """Checked against the plant's ground truth, not the camera."""
    results, _, _, final = study
    assert results[-1].task == "hanoi" and results[-1].ok
    b = np.array([0.76, -0.01])
    heights = []
    for disc in ("large_disc1", "medium_disc1", "small_disc1"):
        pose = final[disc]
        assert np.linalg.norm(np.subtract(pose.xyz[:2], b)) < 0.015, disc
        heights.append(pose.xyz[2])
    assert heights == sorted(heights)
    assert heights[0] == pytest.approx(0.78 + 0.01, abs=0.004)
