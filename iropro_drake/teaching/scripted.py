"""Scripted demonstrations (what a user would show by hand), for tests, benches and demos.

``teach_pick_and_place`` moves one block from where it lies to a position with the given
arm: above it, down to the grasp, grip, lift, over the goal, down, release, up; saving a
keyframe at each stop. ``scene_with`` makes a scene holding chosen blocks.
"""

from __future__ import annotations

import numpy as np

from iropro_drake.perception.scene import with_objects
from iropro_drake.station.scenario import Scenario
from iropro_drake.teaching.demo import Demonstration
from iropro_drake.teaching.program import GRIPPER_OF_ARM, Program
from iropro_drake.world import Landmark, Pose

HOVER_M = 0.10  # pre-grasp / lift / pre-place height of the tool above its stop
SUCTION_PRESS_M = 0.002  # the cup's face this far into the block's top at the grasp
CLAW_TIP_ABOVE_BOTTOM_M = 0.016  # finger tips above the block bottom at the grasp; keeps
# the tips nearer to the block centre than to the position under it (anchor rule)
PLACE_GAP_M = 0.003  # the block's bottom above the surface when it is let go


def scene_with(scenario: Scenario, blocks: list[tuple[str, str, float, float, float]]):
    """``scenario`` holding only ``blocks``: (name, type, x, y, yaw), resting on the table."""
    return with_objects(scenario, [(n, kind, (x, y, 0.0), yaw) for n, kind, x, y, yaw in blocks])


def tool_down(xyz, yaw: float) -> Pose:
    """X_WG with the tool's z axis pointing straight down and heading ``yaw``."""
    return Pose.from_xyz_rpy(xyz, (np.pi, 0.0, yaw))


def grasp_height(gripper: str, dims) -> float:
    """Tool tip above the block's bottom at the grasp."""
    if gripper == "suction":
        return dims[2] - SUCTION_PRESS_M
    return CLAW_TIP_ABOVE_BOTTOM_M


def grasp_yaw(gripper: str, block_yaw: float) -> float:
    """The claw closes across the block's narrow x side; the cup's heading is free."""
    return block_yaw + np.pi / 2 if gripper == "claw" else block_yaw


def teach_pick_and_place(
    demo: Demonstration, arm: str, block: str, goal: Landmark, name: str = "move"
) -> Program:
    gripper = GRIPPER_OF_ARM[arm]
    on, off = ("close", "open") if gripper == "claw" else ("on", "off")
    demo.start_demo(arm, name=name)
    if gripper == "claw":
        demo.gripper("open")
    lm = next(lm for lm in demo.landmarks if lm.name == block)
    x, y, z_centre = lm.pose.xyz
    bottom = z_centre - lm.dims[2] / 2
    yaw = grasp_yaw(gripper, lm.pose.yaw())
    grasp_z = bottom + grasp_height(gripper, lm.dims)
    gx, gy, table = goal.pose.xyz
    place_z = table + PLACE_GAP_M + grasp_height(gripper, lm.dims)
    place_yaw = grasp_yaw(gripper, 0.0)
    for xyz, yaw_k, then in (
        ((x, y, grasp_z + HOVER_M), yaw, None),
        ((x, y, grasp_z), yaw, on),
        ((x, y, grasp_z + HOVER_M), yaw, None),
        ((gx, gy, place_z + HOVER_M), place_yaw, None),
        ((gx, gy, place_z), place_yaw, off),
        ((gx, gy, place_z + HOVER_M), place_yaw, None),
    ):
        demo.move_to(tool_down(xyz, yaw_k))
        demo.save_pose()
        if then is not None:
            demo.gripper(then)
    return demo.stop_demo()
