"""A grasp on nothing, in the simulated workcell: the user is told at once, and the
demonstration's step is marked (the seed system said "Gripper close: done")."""

from __future__ import annotations

from iropro_drake.station.kinematics import tool_down_pose
from iropro_drake.workcell.scripted import CLAW_TIP_ABOVE_BOTTOM_M


def test_a_claw_closed_above_the_roof_is_reported_and_its_step_marked(workcell):
    events = []
    workcell.reset("task6")
    before = workcell.start_demo("left", "grab")
    roof = before.landmark("roof1")
    x, y, z = roof.pose.xyz
    bottom = z - roof.dims[2] / 2
    workcell.gripper("open")
    # Two centimetres above the roof's top: the fingers close on air.
    workcell.move_to(tool_down_pose((x, y, bottom + roof.dims[2] + 0.02), roof.pose.yaw()))
    workcell.save_pose()
    workcell.subscribe(events.append)
    try:
        said = workcell.gripper("close")
    finally:
        workcell.unsubscribe(events.append)
    assert said == "the claw closed on nothing: ROOF1 is 2 cm below the fingers"
    assert [e.text for e in events if e.kind == "grasp_missed"] == [said]
    assert workcell.demo.marks == {len(workcell.demo.program.steps) - 1: said}
    # Down to the grasp height, the same close holds the roof: no mark.
    workcell.gripper("open")
    workcell.move_to(tool_down_pose((x, y, bottom + CLAW_TIP_ABOVE_BOTTOM_M), roof.pose.yaw()))
    assert workcell.gripper("close") is None
    workcell.cancel_demo()


def test_a_lift_that_carries_nothing_marks_the_pose_in_the_demonstration(workcell):
    """The claw closes on ROOF1 and holds it; the roof is then taken out of the claw (as
    if it slipped out) and the pose saved after the lift is marked at once: nothing hangs
    from the claw (the station's lifted mass, from the contacts)."""
    events = []
    workcell.reset("task6")
    before = workcell.start_demo("left", "grab")
    try:
        roof = before.landmark("roof1")
        x, y, z = roof.pose.xyz
        grasp_z = z - roof.dims[2] / 2 + CLAW_TIP_ABOVE_BOTTOM_M
        workcell.gripper("open")
        workcell.move_to(tool_down_pose((x, y, grasp_z), roof.pose.yaw()))
        workcell.save_pose()
        assert workcell.gripper("close") is None  # the pads stopped on the roof: it holds
        workcell.remove("roof1")
        workcell.move_to(tool_down_pose((x, y, grasp_z + 0.05), roof.pose.yaw()))
        workcell.subscribe(events.append)
        try:
            lift = workcell.save_pose()
        finally:
            workcell.unsubscribe(events.append)
        said = "the claw lifted nothing: ROOF1 did not come up with it"
        assert workcell.demo.marks == {lift.index: said}
        assert [e.text for e in events if e.kind == "grasp_missed"] == [said]
        assert workcell.demo.steps()[lift.index].mark == said
    finally:
        workcell.cancel_demo()
