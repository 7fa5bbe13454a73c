"""Keyframe programs without simulation: model, relative-frame rule, re-anchoring, timing."""

import numpy as np
import pytest
from pydantic import ValidationError

from iropro_drake.teaching.anchoring import (
    anchor_pose_for,
    keyframe_target,
    nearest_landmark,
    taught_binding,
)
from iropro_drake.teaching.program import TORSO, GripperStep, KeyframeStep, Program
from iropro_drake.teaching.trajectory import (
    JointPath,
    Limits,
    Trajectory,
    quintic,
    segment_duration,
)
from iropro_drake.world import Landmark, Pose

TABLE_Z = 0.78
SEED = (0.1, -0.5, 0.0, 1.2, 0.0, 0.8, 0.0)


def position(name, x, y):
    return Landmark(name=name, type="position", pose=Pose(xyz=(x, y, TABLE_Z)),
                    dims=(0.05, 0.05, 0.001))


def block(name, kind, x, y, yaw=0.0, dims=(0.04, 0.11, 0.04)):
    return Landmark(name=name, type=kind,
                    pose=Pose.from_xyz_rpy((x, y, TABLE_Z + dims[2] / 2), (0, 0, yaw)),
                    dims=dims)


LANDMARKS = [position("posa", 0.656, -0.33), position("posb", 0.76, -0.01),
             block("base1", "base", 0.656, -0.33, yaw=0.3)]


def pose_close(a: Pose, b: Pose, tol=1e-9):
    return np.allclose(a.matrix(), b.matrix(), atol=tol)


def test_nearest_landmark_within_radius_else_none():
    above_block = (0.656, -0.33, TABLE_Z + 0.10)
    assert nearest_landmark(above_block, LANDMARKS).name == "base1"  # box centre nearer
    assert nearest_landmark((0.76, -0.01, TABLE_Z + 0.39), LANDMARKS).name == "posb"
    assert nearest_landmark((0.76, -0.01, TABLE_Z + 0.41), LANDMARKS) is None
    assert nearest_landmark((0.3, 0.6, 1.2), LANDMARKS) is None


def taught_program() -> Program:
    program = Program(name="move", arm="right")
    for landmark, height in ((LANDMARKS[2], 0.1), (LANDMARKS[2], 0.02), (LANDMARKS[1], 0.1)):
        program, role = program.with_landmark_role(landmark)
        X_WG = Pose.from_xyz_rpy(np.add(landmark.pose.xyz, (0.0, 0.0, height)), (np.pi, 0, 0))
        program = program.appended(KeyframeStep(
            anchor=role, pose=landmark.pose.inverse() @ X_WG, seed=SEED))
        if height == 0.02:
            program = program.appended(GripperStep(action="on"))
    return program


def test_roles_json_round_trip_and_validation():
    program = taught_program()
    assert [r.name for r in program.roles] == ["obj1", "pos1"]
    assert program.role("obj1").taught_on == "base1"
    again = Program.from_json(program.to_json())
    assert again == program
    assert isinstance(again.steps[2], GripperStep)
    with pytest.raises(ValidationError):  # a claw action on the suction arm
        program.appended(GripperStep(action="close"))
    with pytest.raises(ValidationError):
        Program.model_validate_json(program.to_json().replace('"obj1"', '"nosuch"', 1))


def test_reanchoring_keeps_world_pose():
    program = taught_program()
    before = program.taught_world_pose(0)
    to_position = program.reanchored(0, "pos1")
    to_torso = program.reanchored(0, TORSO)
    new_landmark = program.reanchored(0, LANDMARKS[0])
    for edited in (to_position, to_torso, new_landmark):
        assert pose_close(edited.taught_world_pose(0), before)
    assert to_torso.steps[0].anchor == TORSO
    assert new_landmark.steps[0].anchor == "pos2"
    assert new_landmark.role("pos2").taught_on == "posa"
    assert not pose_close(to_position.steps[0].pose, program.steps[0].pose, tol=1e-3)


def test_edit_delete_reorder_rename():
    program = taught_program()
    shifted = Pose(xyz=(0.0, 0.0, 0.2))
    assert program.with_keyframe_pose(1, shifted).steps[1].pose == shifted
    deleted = program.deleted(2)
    assert len(deleted.steps) == 3 and all(isinstance(s, KeyframeStep) for s in deleted.steps)
    moved = program.moved(2, 0)
    assert isinstance(moved.steps[0], GripperStep) and moved.steps[1] == program.steps[0]
    renamed = program.renamed_role("obj1", "block")
    assert renamed.steps[0].anchor == "block" and renamed.role("block").taught_on == "base1"
    with pytest.raises(ValueError):
        program.with_keyframe_pose(2, shifted)  # a gripper step
    assert program.keyframe_number(3) == 3


def test_replay_follows_rebound_landmarks_and_stacks_on_blocks():
    program = taught_program()
    binding = taught_binding(program)
    for i in program.keyframe_indices():
        assert pose_close(keyframe_target(program, i, binding), program.taught_world_pose(i))
    moved_block = block("base2", "base", 0.656, 0.25, yaw=-0.4)
    rebound = {**binding, "obj1": moved_block}
    grasp = keyframe_target(program, 1, rebound)
    expected = moved_block.pose @ program.steps[1].pose
    assert pose_close(grasp, expected)
    # The place keyframe (relative to a position) on a CUBE: raised by the cube's height.
    cube = block("cube1", "cube", 0.76, -0.01, dims=(0.066, 0.066, 0.05))
    stacked = keyframe_target(program, 3, {**binding, "pos1": cube})
    flat = keyframe_target(program, 3, binding)
    assert np.allclose(np.subtract(stacked.xyz, flat.xyz), (0, 0, 0.05), atol=1e-9)
    assert anchor_pose_for("base", cube) == cube.pose


def test_quintic_segment_within_limits():
    limits = Limits(velocity=np.array([1.5] * 4 + [4.0] * 3), acceleration=np.full(7, 3.0))
    q0, q1 = np.zeros(7), np.array([1.0, -0.5, 0.2, 0.8, 2.0, 0.0, -1.0])
    curve = np.array([q0 + (q1 - q0) * s + 0.1 * np.sin(np.pi * s) for s in np.linspace(0, 1, 9)])
    for path in (JointPath(np.vstack([q0, q1])), JointPath(curve)):
        trajectory = Trajectory(0.0, q0, 0.0)
        trajectory.append_path(path, segment_duration(path, limits), 0)
        times = np.linspace(0, trajectory.end_time, 801)
        q = np.array([trajectory.state(t)[0] for t in times])
        v = np.array([trajectory.state(t)[1] for t in times])
        assert np.all(np.abs(v) <= limits.max_velocity() + 1e-6)
        a = np.diff(v, axis=0) / np.diff(times)[:, None]
        assert np.all(np.abs(a) <= limits.acceleration * 1.02)
        assert np.allclose(q[0], q0) and np.allclose(q[-1], q1)
        assert np.max(np.abs(v)) > 0.5 * limits.max_velocity()[0]  # not needlessly slow
    assert quintic(0.5)[0] == pytest.approx(0.5)


def test_a_grasp_low_on_a_block_is_relative_to_the_block_not_the_position_under_it():
    # The claw's tips 1 cm above the table around a ROOF on C: nearer C's centre than the
    # roof's, but the gripper is around the roof (the user saw "relative to position C").
    roof = Landmark(name="roof1", type="roof", pose=Pose(xyz=(0.656, 0.25, TABLE_Z + 0.025)),
                    dims=(0.04, 0.067, 0.05))
    posc = Landmark(name="posc", type="position", pose=Pose(xyz=(0.656, 0.25, TABLE_Z)),
                    dims=(0.05, 0.05, 0.001))
    assert nearest_landmark((0.656, 0.25, TABLE_Z + 0.01), [posc, roof]).name == "roof1"
    assert nearest_landmark((0.656, 0.25, TABLE_Z + 0.06), [posc, roof]).name == "roof1"
    assert nearest_landmark((0.656, 0.33, TABLE_Z + 0.01), [posc, roof]).name == "posc"


@pytest.mark.parametrize("robot", ["baxter", "panda"])
def test_keyframes_relative_to_the_robot_are_in_its_base_frame_from_its_scenario(robot):
    """A keyframe far from every landmark is relative to the robot: to its scenario's base
    frame (Baxter's torso 0.93 m up; the Panda's base on its stand, (0.31, 0, 0.78)), kept
    in the program; it replays at the taught world pose. A program saved before the base
    was kept reads with the first robot's base."""
    from iropro_drake.paths import DIAGRAMS_DIR
    from iropro_drake.robots import robot as robot_names
    from iropro_drake.station.scenario import load_scenario, robot_base_pose
    from iropro_drake.teaching.demo import DemoRecorder
    from iropro_drake.world import WorldState

    scenario = load_scenario(DIAGRAMS_DIR / "task1.yaml", robot)
    base = Pose.from_matrix(robot_base_pose(scenario))
    expected = {"baxter": (0.0, 0.0, 0.93), "panda": (0.31, 0.0, 0.78)}[robot]
    np.testing.assert_allclose(base.xyz, expected, atol=1e-9)
    arm = robot_names(robot).arm_names[0]
    demo = DemoRecorder(arm=arm, name="far", before=WorldState(), robot_base=base)
    X_WG = Pose.from_xyz_rpy((0.4, -0.45, 1.0), (np.pi, 0.0, 0.3))
    saved = demo.add_keyframe(X_WG, np.zeros(7))
    program = Program.from_json(demo.program.to_json())
    step = program.steps[saved.index]
    assert saved.anchor == step.anchor == TORSO
    np.testing.assert_allclose(step.pose.xyz, np.subtract(X_WG.xyz, expected), atol=1e-9)
    np.testing.assert_allclose(keyframe_target(program, saved.index, {}).matrix(),
                               X_WG.matrix(), atol=1e-9)
    before = program.model_dump(exclude={"robot_base"})
    np.testing.assert_allclose(Program.model_validate(before).robot_base.xyz, (0, 0, 0.93))
