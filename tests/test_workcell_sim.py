"""The workcell's demo API and execution control in the one simulation: jog precision,
the nearest-landmark rule, dragging a relaxed arm and holding it without a jump, stop
within 0.5 s and resume, and "done" only when the camera sees it done."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce

from iropro_drake.robots import gripper_of_arm
from iropro_drake.station.kinematics import tool_down_pose
from iropro_drake.workcell.results import ReachError
from iropro_drake.workcell.states import EventKind
from iropro_drake.workcell.supervisor import MotionRequest

C = (0.656, 0.25)


def push(workcell, arm: str, force, seconds: float) -> None:
    """What the Meshcat mouse spring does: a force on the hand, then let go."""
    frame = workcell.plant.GetFrameByName(f"{arm}_gripper")
    applied = ExternallyAppliedSpatialForce()
    applied.body_index = frame.body().index()
    applied.p_BoBq_B = frame.GetFixedPoseInBodyFrame().translation()
    applied.F_Bq_W = SpatialForce(np.zeros(3), np.asarray(force, dtype=float))
    station_context = workcell.station.GetMyMutableContextFromRoot(
        workcell.simulator.get_mutable_context())
    port = workcell.station.GetInputPort("applied_spatial_force")
    port.FixValue(station_context, [applied])
    workcell.advance(seconds)
    port.FixValue(station_context, [])


def arm_pixels(workcell, arm: str) -> int:
    """Pixels of the head camera's label image that show ``arm`` or its gripper."""
    plant = workcell.plant
    bodies = [int(b) for name in (f"{arm}_arm", gripper_of_arm()[arm])
              for b in plant.GetBodyIndices(plant.GetModelInstanceByName(name))]
    label = workcell.station.GetOutputPort("camera.label_image").Eval(
        workcell.station.GetMyContextFromRoot(workcell.context))
    return int(np.isin(label.data, bodies).sum())


def test_jogging_is_precise_and_keyframes_anchor_on_the_nearest_landmark(workcell):
    world = workcell.reset("task1")
    base = next(lm for lm in world.landmarks if lm.name == "base1")
    workcell.start_demo("right", "probe")
    try:
        top = base.pose.xyz[2] + base.dims[2] / 2
        start = workcell.move_to(tool_down_pose((*C, top + 0.06), 0.0))
        assert np.linalg.norm(np.subtract(start.xyz, (*C, top + 0.06))) < 0.003
        for _ in range(5):
            workcell.jog("z", -0.01)
        after = workcell.tool_pose()
        assert after.xyz[2] - start.xyz[2] == pytest.approx(-0.05, abs=0.002)
        assert np.linalg.norm(np.subtract(after.xyz[:2], start.xyz[:2])) < 0.002
        near_block = workcell.save_pose()
        assert near_block.anchor == "base1"  # its centre is nearer than posc's
        workcell.move_to(tool_down_pose((0.76, -0.01, 0.80), 0.0))
        assert workcell.save_pose().anchor == "posb"
        workcell.move_to(tool_down_pose((0.45, -0.6, 1.15), 0.0))
        assert workcell.save_pose().anchor == "torso"  # nothing within 0.4 m
        with pytest.raises(ReachError, match="right arm cannot reach"):
            workcell.move_to(tool_down_pose((1.6, 0.0, 0.9), 0.0))
    finally:
        workcell.cancel_demo()


def test_a_relaxed_arm_is_dragged_and_held_where_it_is_left(workcell):
    workcell.reset("task1")
    workcell.start_demo("left", "drag")
    try:
        before = workcell.tool_pose()
        push(workcell, "left", (0.0, 0.0, 25.0), 0.4)
        workcell.advance(1.0)
        dragged = workcell.tool_pose()
        assert dragged.xyz[2] - before.xyz[2] > 0.02  # it moved and stayed
        workcell.hold()
        q_held = workcell.joint_positions("left")
        workcell.advance(1.0)
        assert np.max(np.abs(workcell.joint_positions("left") - q_held)) < 0.005  # no jump
        assert np.linalg.norm(np.subtract(workcell.tool_pose().xyz, dragged.xyz)) < 0.005
    finally:
        workcell.cancel_demo()


def test_stop_halts_within_half_a_second_and_resume_replans(workcell, study):
    _, library, _, _ = study
    workcell.reset("task8")
    goals = ["(on cube1 base1)"]
    result = workcell.plan(library, goals)
    workcell.start_execution(library, result.steps, goals)

    def right_arm_state():
        return workcell.station.GetOutputPort("right_arm.state_measured").Eval(
            workcell.station.GetMyContextFromRoot(workcell.context))

    for _ in range(100):  # stop it in full swing
        workcell.advance(0.05)
        if np.max(np.abs(right_arm_state()[7:])) > 0.3:
            break
    assert np.max(np.abs(right_arm_state()[7:])) > 0.3
    workcell.stop()
    workcell.advance(0.5)
    state = right_arm_state()
    assert np.max(np.abs(state[7:])) < 0.02
    assert workcell.state.mode == "stopped"
    q_stopped = state[:7].copy()
    workcell.advance(1.0)
    assert np.max(np.abs(workcell.joint_positions("right") - q_stopped)) < 0.005
    outcome = workcell.resume(library, goals)
    assert outcome.ok, outcome.reason
    # it starts with nothing to do and plans from what the camera sees
    assert [e.kind for e in outcome.events][:2] == [EventKind.STARTED, EventKind.PLANNED]


def test_a_replay_is_done_only_when_the_camera_sees_it(workcell, study):
    _, library, _, _ = study
    workcell.reset("task7")
    done = workcell.replay(library, "move", {"obj": "cube1", "from": "posm", "to": "posb"})
    assert done.ok and done.status == "done"


def test_the_cup_is_never_sent_to_a_roof_and_the_physics_refuses_it_too(workcell, study):
    """What the suction cup can hold is system knowledge (no "(flat ?obj)" edit): the
    step is refused with why, nothing moves; sent to the arm anyway, the cup does not
    seal on the ridge and the grasp check says so."""
    _, library, _, _ = study
    world = workcell.reset("task7")
    roof = workcell.true_pose("roof1")
    chosen = {"obj": "roof1", "from": "posc", "to": "posb"}
    outcome = workcell.replay(library, "move", chosen)
    assert not outcome.ok and outcome.status == "failed"
    assert "the suction cup cannot hold ROOF1: its top has a ridge" in outcome.reason
    assert np.allclose(workcell.true_pose("roof1").xyz, roof.xyz, atol=0.005)
    move = library.action("move")
    roles = {role: world.landmark(chosen[p.lstrip("?")]) for p, role in move.roles.items()}
    with pytest.raises(ReachError, match="the suction cup sealed on nothing: ROOF1 has no "
                       "flat top"):
        workcell._run_motion(lambda seq: MotionRequest(seq, move.program, roles), "cup")
    assert np.linalg.norm(np.subtract(workcell.true_pose("roof1").xyz[:2], roof.xyz[:2])) < 0.02


def test_between_steps_each_arm_waits_where_the_camera_cannot_see_it(workcell, study):
    """After a step the arm goes to its clear-view pose (that configuration, not another
    with the same tool pose) and no pixel of it is in the camera's image; over a block
    it is in the image."""
    _, library, _, _ = study
    clear = workcell.scenario.clear_view_arm_positions
    workcell.reset("task1")
    outcome = workcell.replay(library, "move", {"obj": "base1", "from": "posc", "to": "posm"})
    assert outcome.ok, outcome.reason
    assert np.max(np.abs(workcell.joint_positions("right") - clear["right"])) < 0.01
    assert arm_pixels(workcell, "right") == 0
    workcell.reset("task6")
    workcell.start_demo("left", "look")
    workcell.move_to(tool_down_pose((*C, 0.95), 0.0))
    assert arm_pixels(workcell, "left") > 1000
    workcell.cancel_demo()
    outcome = workcell.replay(library, "claw_move", {"obj": "roof1", "from": "posc",
                                                      "to": "posm"})
    assert outcome.ok, outcome.reason
    assert np.max(np.abs(workcell.joint_positions("left") - clear["left"])) < 0.01
    assert arm_pixels(workcell, "left") == 0
