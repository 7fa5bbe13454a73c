"""The keyframe trajectory source alone: fixed inputs, no plant simulation."""

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.systems.analysis import Simulator

from iropro_drake.paths import DIAGRAMS_DIR
from iropro_drake.station.drivers import ArmMode
from iropro_drake.station.kinematics import arm_kinematics_for
from iropro_drake.station.scenario import load_scenario
from iropro_drake.teaching.program import TORSO, GripperStep, KeyframeStep, Program
from iropro_drake.teaching.replay import STRAIGHT_TOLERANCE_M
from iropro_drake.teaching.source import (
    ArmFailure,
    ArmState,
    ArmStatus,
    HaltCommand,
    JointMoveCommand,
    KeyframeCommand,
    KeyframeTrajectorySource,
)
from iropro_drake.world import BASE_HEIGHT_M, Landmark, Pose

DOWN = (np.pi, 0.0, 0.0)


@pytest.fixture(scope="module")
def scenario():
    return load_scenario(DIAGRAMS_DIR / "task8.yaml")


@pytest.fixture(scope="module")
def kinematics(scenario):
    return arm_kinematics_for(scenario, "left")


def torso_keyframe(xyz_base, seed):
    return KeyframeStep(anchor=TORSO, pose=Pose.from_xyz_rpy(xyz_base, DOWN), seed=seed)


def make_source(kinematics, command, q0):
    source = KeyframeTrajectorySource(kinematics, gripper="claw")
    context = source.CreateDefaultContext()
    source.GetInputPort("arm.state_measured").FixValue(context, np.concatenate([q0, np.zeros(7)]))
    source.GetInputPort("command").FixValue(context, AbstractValue.Make(command))
    return source, context


def test_desired_starts_at_measured_and_ends_at_last_keyframe_ik(scenario, kinematics):
    q0 = np.array(scenario.initial_arm_positions["left"])
    seed = (-0.2, -0.4, -0.9, 1.6, 1.1, 0.9, 0.8)
    program = Program(arm="left", steps=(
        torso_keyframe((0.66, 0.25, -0.05), seed),
        GripperStep(action="close"),
        torso_keyframe((0.66, 0.25, 0.0), seed),
        torso_keyframe((0.70, 0.0, -0.05), seed),
    ))
    source, context = make_source(kinematics, KeyframeCommand(program=program), q0)
    desired = source.GetOutputPort("arm.desired_state")
    assert np.allclose(desired.Eval(context), np.concatenate([q0, np.zeros(7)]))

    simulator = Simulator(source, context)
    simulator.Initialize()
    assert np.allclose(desired.Eval(context), np.concatenate([q0, np.zeros(7)]))
    assert source.GetOutputPort("status").Eval(context) == ArmStatus(ArmState.RUNNING, 1, 4)
    plan = source.last_plan
    assert plan.ok and plan.trajectory.end_time > 1.0
    simulator.AdvanceTo(plan.trajectory.end_time + 0.05)
    assert source.GetOutputPort("status").Eval(context) == ArmStatus(ArmState.DONE)
    last = program.steps[-1]
    target = Pose(xyz=(0, 0, BASE_HEIGHT_M)) @ last.pose
    assert np.allclose(desired.Eval(context)[7:], 0.0)
    assert source.GetOutputPort("gripper.command").Eval(context)[0] == pytest.approx(0.0)
    # The tool gets there, by forward kinematics (pointing down as taught).
    X_end = kinematics.fk(desired.Eval(context)[:7])
    assert np.linalg.norm(np.subtract(X_end.xyz, target.xyz)) < 5e-4
    assert X_end.rotation()[:, 2] @ np.array([0, 0, -1.0]) > np.cos(0.01)

    # Within 0.9 x Baxter's velocity limits and the acceleration limit (5 rad/s^2).
    times = np.arange(0.0, plan.trajectory.end_time, 0.002)
    velocities = np.array([plan.trajectory.state(t)[1] for t in times])
    assert np.all(np.abs(velocities) <= 0.9 * kinematics.velocity_limit + 1e-9)
    accelerations = np.diff(velocities, axis=0) / 0.002
    assert np.max(np.abs(accelerations)) <= 5.0 * 1.02

    # The first retreat after the gripper step (keyframe 2) is a straight line up.
    retreat = next(s for s in plan.trajectory.segments if s.step_index == 2)
    times = np.linspace(retreat.start_time, retreat.end_time, 25)
    tips = np.array([kinematics.fk(plan.trajectory.state(t)[0]).xyz for t in times])
    assert np.allclose(tips[:, :2], tips[0, :2], atol=STRAIGHT_TOLERANCE_M)
    assert np.all(np.diff(tips[:, 2]) > -1e-4) and tips[-1, 2] - tips[0, 2] > 0.045


def test_unreachable_keyframe_fails_before_motion(scenario, kinematics):
    q0 = np.array(scenario.initial_arm_positions["left"])
    far = Landmark(name="posfar", type="position", pose=Pose(xyz=(1.6, 0.2, 0.78)),
                   dims=(0.05, 0.05, 0.001))
    program, role = Program(arm="left").with_landmark_role(
        far.model_copy(update={"name": "posb", "pose": Pose(xyz=(0.76, -0.01, 0.78))}))
    program = program.appended(torso_keyframe((0.66, 0.25, 0.0), tuple(q0)))
    program = program.appended(KeyframeStep(
        anchor=role, pose=Pose.from_xyz_rpy((0, 0, 0.05), DOWN), seed=tuple(q0)))
    command = KeyframeCommand(program=program, binding={role: far})
    source, context = make_source(kinematics, command, q0)
    simulator = Simulator(source, context)
    simulator.AdvanceTo(0.5)
    status = source.GetOutputPort("status").Eval(context)
    assert status.state is ArmState.FAILED
    assert status.failure == "keyframe 2 relative to posfar: no IK solution within joint limits"
    assert np.allclose(source.GetOutputPort("arm.desired_state").Eval(context)[:7], q0)


def test_ik_keeps_the_tool_above_the_table(kinematics):
    seed = np.array((-0.2, -0.4, -0.9, 1.6, 1.1, 0.9, 0.8))
    table = kinematics.table_top_z
    above = kinematics.solve(Pose.from_xyz_rpy((0.66, 0.1, table + 0.01), DOWN), seed)
    below = kinematics.solve(Pose.from_xyz_rpy((0.66, 0.1, table - 0.01), DOWN), seed)
    assert above.ok and kinematics.within_limits(above.q)
    assert not below.ok


def test_unbound_role_fails_with_its_name(scenario, kinematics):
    q0 = np.array(scenario.initial_arm_positions["left"])
    posb = Landmark(name="posb", type="position", pose=Pose(xyz=(0.76, -0.01, 0.78)),
                    dims=(0.05, 0.05, 0.001))
    program, role = Program(arm="left").with_landmark_role(posb)
    program = program.appended(KeyframeStep(
        anchor=role, pose=Pose.from_xyz_rpy((0, 0, 0.05), DOWN), seed=tuple(q0)))
    source, context = make_source(kinematics, KeyframeCommand(program=program), q0)
    Simulator(source, context).AdvanceTo(0.02)
    status = source.GetOutputPort("status").Eval(context)
    assert status == ArmStatus(ArmState.FAILED, failure="no landmark bound to role(s) pos1",
                               failure_kind=ArmFailure.NO_MOTION)


def test_relaxed_arm_is_followed_and_held_where_it_was_left(scenario, kinematics):
    """Dragged by hand (RELAXED) the source follows the measured joints; back in HOLD it
    holds there, not where it was before the drag (no jump)."""
    q0 = np.array(scenario.initial_arm_positions["left"])
    source, context = make_source(kinematics, object(), q0)
    mode = source.GetInputPort("arm.mode")
    measured = source.GetInputPort("arm.state_measured")
    desired = source.GetOutputPort("arm.desired_state")
    simulator = Simulator(source, context)
    mode.FixValue(context, [float(ArmMode.RELAXED)])
    dragged = q0 + np.array([0.3, -0.2, 0.1, 0.2, 0.0, -0.1, 0.4])
    measured.FixValue(context, np.concatenate([dragged, np.zeros(7)]))
    simulator.AdvanceTo(0.2)
    assert np.allclose(desired.Eval(context)[:7], dragged)
    mode.FixValue(context, [float(ArmMode.HOLD)])
    assert np.allclose(desired.Eval(context)[:7], dragged)  # at the switch itself
    simulator.AdvanceTo(0.4)
    assert np.allclose(desired.Eval(context)[:7], dragged)
    measured.FixValue(context, np.concatenate([q0, np.zeros(7)]))  # pushed back: holds
    simulator.AdvanceTo(0.6)
    assert np.allclose(desired.Eval(context)[:7], dragged)


def test_halt_stops_a_running_trajectory_where_it_is(scenario, kinematics):
    q0 = np.array(scenario.initial_arm_positions["left"])
    seed = (-0.2, -0.4, -0.9, 1.6, 1.1, 0.9, 0.8)
    program = Program(arm="left", steps=(torso_keyframe((0.70, 0.0, -0.05), seed),))
    source, context = make_source(kinematics, KeyframeCommand(program=program), q0)
    simulator = Simulator(source, context)
    simulator.AdvanceTo(0.5)
    desired = source.GetOutputPort("arm.desired_state")
    moving = desired.Eval(context)[:7].copy()
    assert np.max(np.abs(moving - q0)) > 0.01
    source.GetInputPort("command").FixValue(context, AbstractValue.Make(HaltCommand(1)))
    simulator.AdvanceTo(0.52)
    halted = desired.Eval(context)[:7].copy()
    simulator.AdvanceTo(1.5)
    assert np.allclose(desired.Eval(context)[:7], halted)
    assert np.allclose(desired.Eval(context)[7:], 0.0)
    assert np.max(np.abs(halted - moving)) < 0.05
    assert source.GetOutputPort("status").Eval(context) == ArmStatus(ArmState.HALTED)


def test_joint_move_goes_to_the_configuration_itself(scenario, kinematics):
    """A joint move ends at its joint positions (not at some IK solution of the same tool
    pose) and refuses positions outside the arm's limits."""
    q0 = np.array(scenario.initial_arm_positions["left"])
    goal = tuple(scenario.clear_view_arm_positions["left"])
    source, context = make_source(kinematics, JointMoveCommand(q=goal, arm="left"), q0)
    simulator = Simulator(source, context)
    simulator.AdvanceTo(0.05)
    assert source.GetOutputPort("status").Eval(context) == ArmStatus(ArmState.RUNNING, 1, 1)
    simulator.AdvanceTo(source.last_plan.trajectory.end_time + 0.05)
    assert source.GetOutputPort("status").Eval(context) == ArmStatus(ArmState.DONE)
    assert np.allclose(source.GetOutputPort("arm.desired_state").Eval(context),
                       np.concatenate([goal, np.zeros(7)]))
    outside = (9.0,) * 7
    source.GetInputPort("command").FixValue(
        context, AbstractValue.Make(JointMoveCommand(q=outside, arm="left", sequence=1)))
    simulator.AdvanceTo(simulator.get_context().get_time() + 0.05)
    assert "not 7 values within the left arm's limits" in source.GetOutputPort(
        "status").Eval(context).failure
    assert np.allclose(source.GetOutputPort("arm.desired_state").Eval(context)[:7], goal)
