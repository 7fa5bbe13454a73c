"""Grasp checks: the claw's gap and the words a user reads when a grasp holds nothing."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.systems.analysis import Simulator
from workcell_scenes import TABLE_Z

from iropro_drake.knowledge.grippers import CLAW_CLOSED_OPENING, CLAW_FULL_OPENING
from iropro_drake.paths import DIAGRAMS_DIR
from iropro_drake.station.drivers import claw_holds
from iropro_drake.station.kinematics import arm_kinematics_for
from iropro_drake.station.load import carried
from iropro_drake.station.scenario import load_scenario
from iropro_drake.teaching.grasp import missed_text
from iropro_drake.teaching.program import TORSO, GripperStep, KeyframeStep, Program, Role
from iropro_drake.teaching.replay import GRIPPER_DWELL_S, INITIAL_GRIPPER
from iropro_drake.teaching.source import (
    ArmFailure,
    ArmState,
    KeyframeCommand,
    KeyframeTrajectorySource,
)
from iropro_drake.world import Landmark, Pose

ROOF = Landmark(name="roof1", type="roof", pose=Pose(xyz=(0.656, 0.25, TABLE_Z + 0.02)),
                dims=(0.04, 0.11, 0.04))
TOP = TABLE_Z + 0.04


def test_the_claw_holds_only_when_its_pads_stop_on_something():
    assert claw_holds(0.0, 0.040)  # closed on a 4 cm block
    assert not claw_holds(0.0, CLAW_CLOSED_OPENING)  # closed on nothing
    assert not claw_holds(CLAW_FULL_OPENING, CLAW_FULL_OPENING)  # open


def test_a_claw_above_the_block_says_how_far_below_the_fingers_it_is():
    assert (missed_text("claw", (0.656, 0.25, TOP + 0.02), [ROOF])
            == "the claw closed on nothing: ROOF1 is 2 cm below the fingers")


def test_a_grasp_beside_the_block_says_where_it_is():
    assert (missed_text("claw", (0.656, 0.22, TOP - 0.02), [ROOF])
            == "the claw closed on nothing: ROOF1 is 3 cm to the left of the fingers")
    assert (missed_text("suction", (0.656, 0.25, TOP), [ROOF], flat=frozenset({"cube"}))
            == "the suction cup sealed on nothing: ROOF1 has no flat top for it to seal on")
    assert missed_text("claw", (0.3, 0.0, 1.0), [ROOF]).endswith("no block is within 15 cm of it")


def _claw_source(program: Program, *, holding: float, binding=None,
                 lifted_kg: float | None = None):
    """The left claw's trajectory source running ``program`` from the arm's start on the
    task-8 table, the pads' holding signal (and the station's lifted mass) fixed."""
    scenario = load_scenario(DIAGRAMS_DIR / "task8.yaml")
    kinematics = arm_kinematics_for(scenario, "left")
    q0 = np.array(scenario.initial_arm_positions["left"])
    source = KeyframeTrajectorySource(kinematics, gripper="claw")
    context = source.CreateDefaultContext()
    source.GetInputPort("arm.state_measured").FixValue(context, np.concatenate([q0, np.zeros(7)]))
    source.GetInputPort("command").FixValue(context, AbstractValue.Make(
        KeyframeCommand(program=program, binding=binding or {})))
    source.GetInputPort("gripper.holding").FixValue(context, [holding])
    if lifted_kg is not None:
        source.GetInputPort("gripper.lifted_mass").FixValue(context, [lifted_kg])
    return source, context


def test_the_source_stops_a_program_whose_grasp_holds_nothing_lets_go_and_backs_out():
    """The fingers closed where the block no longer is: the claw opens and the arm goes
    back the way it came in (not on to the next keyframe, not sideways through what stands
    around), and only then says it failed, and why."""
    seed = (-0.2, -0.4, -0.9, 1.6, 1.1, 0.9, 0.8)
    down = (np.pi, 0.0, 0.0)
    program = Program(arm="left", steps=(
        KeyframeStep(anchor=TORSO, pose=Pose.from_xyz_rpy((0.66, 0.25, -0.05), down), seed=seed),
        GripperStep(action="close"),
        KeyframeStep(anchor=TORSO, pose=Pose.from_xyz_rpy((0.66, 0.25, 0.0), down), seed=seed),
    ))
    source, context = _claw_source(program, holding=0.0, binding={"r": ROOF})
    simulator = Simulator(source, context)
    simulator.Initialize()
    plan = source.last_plan
    grasp_end = next(s.end_time for s in plan.trajectory.segments if s.gripper is not None)
    way_in = next(s for s in plan.trajectory.segments if s.path is not None)
    simulator.AdvanceTo(grasp_end + 0.02)
    assert source.GetOutputPort("status").Eval(context).state is ArmState.RUNNING
    assert source.GetOutputPort("gripper.command").Eval(context)[0] == INITIAL_GRIPPER["claw"]
    simulator.AdvanceTo(grasp_end + 0.02 + GRIPPER_DWELL_S["claw"] + way_in.duration)
    status = source.GetOutputPort("status").Eval(context)
    assert str(status).startswith("failed: the claw closed on nothing: ROOF1 is ")
    assert status.failure_kind is ArmFailure.GRASP_MISSED
    held = source.GetOutputPort("arm.desired_state").Eval(context).copy()
    assert np.allclose(held[:7], way_in.path.start, atol=1e-6) and np.allclose(held[7:], 0)
    simulator.AdvanceTo(plan.trajectory.end_time + 2.0)
    assert np.allclose(source.GetOutputPort("arm.desired_state").Eval(context), held)


def test_the_lifted_mass_counts_what_touches_only_the_gripper_and_what_it_carries():
    finger, other_finger, table, cube, base, roof = 1, 2, 3, 10, 11, 12
    free = {cube: 0.13, base: 0.2, roof: 0.1}
    gripper = {finger, other_finger}
    assert carried([(finger, cube), (other_finger, cube)], gripper, free) == 0.13
    assert carried([(finger, cube), (cube, table)], gripper, free) == 0.0  # still resting
    assert carried([(finger, base), (base, cube)], gripper, free) == pytest.approx(0.33)
    assert carried([(base, cube), (cube, table)], gripper, free) == 0.0
    assert carried([(finger, base), (base, roof), (roof, table)], gripper, free) == 0.0


def _claw_source_after_a_grasp(lifted_kg: float):
    """A claw program gripping ROOF1 (its pads say it holds) then lifting it, the station's
    lifted mass fixed at ``lifted_kg``: the source's status and gripper command at the end."""
    seed = (-0.2, -0.4, -0.9, 1.6, 1.1, 0.9, 0.8)
    grasp = Pose.from_xyz_rpy((0.0, 0.0, 0.01), (np.pi, 0.0, 0.0))  # relative to the roof
    role = Role(name="r", type="roof", taught_on="roof1", taught_pose=ROOF.pose,
                taught_dims=ROOF.dims)
    program = Program(arm="left", roles=(role,), steps=(
        KeyframeStep(anchor="r", pose=grasp, seed=seed), GripperStep(action="close"),
        KeyframeStep(anchor="r", pose=Pose(xyz=(0.0, 0.0, 0.06)) @ grasp, seed=seed)))
    source, context = _claw_source(program, holding=1.0, binding={"r": ROOF},
                                   lifted_kg=lifted_kg)
    simulator = Simulator(source, context)
    simulator.Initialize()
    assert source.last_plan.ok, source.last_plan.reason
    simulator.AdvanceTo(source.last_plan.trajectory.end_time + GRIPPER_DWELL_S["claw"] + 0.05)
    return (source.GetOutputPort("status").Eval(context),
            source.GetOutputPort("gripper.command").Eval(context)[0])


def test_a_grasp_whose_lift_carries_nothing_stops_there_in_words():
    status, gripper = _claw_source_after_a_grasp(0.0)
    assert str(status) == "failed: the claw lifted nothing: ROOF1 did not come up with it"
    assert status.failure_kind is ArmFailure.GRASP_MISSED
    assert gripper == INITIAL_GRIPPER["claw"]  # it holds nothing: let go
    status, gripper = _claw_source_after_a_grasp(0.1)
    assert str(status) == "done" and status.failure_kind is None


def test_a_grasp_that_holds_goes_on():
    program = Program(arm="left", steps=(GripperStep(action="close"),))
    source, context = _claw_source(program, holding=1.0)
    simulator = Simulator(source, context)
    simulator.Initialize()
    simulator.AdvanceTo(source.last_plan.trajectory.end_time + 0.05)
    assert str(source.GetOutputPort("status").Eval(context)) == "done"
