"""A scripted user: demonstrations shown through the workcell's demo API, as a person
would show them by hand (for the study session, tests, benchmarks and ``iropro teach``).

``demonstrate_pick_and_place`` moves one block from where the camera sees it to a
landmark: above it, down to the grasp, grip, lift, over the target, down, release, up,
saving a keyframe at each stop. Nothing about the action model is written by hand: the
workcell infers it from what the camera sees before and after.
"""

from __future__ import annotations

from iropro_drake.errors import UserInputError
from iropro_drake.robots import gripper_of_arm
from iropro_drake.station.kinematics import tool_down_pose
from iropro_drake.teaching.library import ActionLibrary
from iropro_drake.teaching.refine import Refinement
from iropro_drake.teaching.taught import TaughtAction
from iropro_drake.vocabulary import GRIP_AND_RELEASE
from iropro_drake.world import Landmark, Pose

HOVER_M = 0.10  # pre-grasp / lift / pre-place height of the tool above its stop
SUCTION_PRESS_M = 0.002  # the cup's face this far into the block's top at the grasp
CLAW_TIP_ABOVE_BOTTOM_M = 0.016  # finger tips above the block's bottom at the grasp; keeps
# the tips nearer to the block's centre than to the position under it (anchor rule)
PLACE_GAP_M = 0.003  # the block's bottom above the surface when it is let go


def grasp_height(gripper: str, height: float) -> float:
    """Tool tip above the block's bottom at the grasp."""
    return height - SUCTION_PRESS_M if gripper == "suction" else CLAW_TIP_ABOVE_BOTTOM_M


def pose_above(landmark: Landmark, height: float) -> Pose:
    """The tool pointing down, ``height`` m above the surface of ``landmark``, heading as
    it does (the GUI's "move the gripper above")."""
    x, y, _ = landmark.pose.xyz
    return tool_down_pose((x, y, landmark.top_z + height), landmark.pose.yaw())


def demonstrate_pick_and_place(workcell, arm: str, block: str, target: str,
                               name: str = "move") -> TaughtAction:
    """Show the robot ``block`` moved onto ``target`` (landmark names) with ``arm``."""
    _pick_and_place(workcell, arm, block, target, name)
    return workcell.finish_demo()


def show_again(workcell, library: ActionLibrary, action: str, block: str, target: str,
               arm: str | None = None) -> tuple[ActionLibrary, Refinement]:
    """Show ``action`` of ``library`` once more, ``block`` onto ``target`` (with the
    action's arm unless ``arm`` says otherwise): the refined library and what changed."""
    _pick_and_place(workcell, arm or library.action(action).arm, block, target, action)
    return workcell.finish_refinement(library, action)


def _pick_and_place(workcell, arm: str, block: str, target: str, name: str) -> None:
    """The motions of a pick-and-place shown through the demo API (not finished)."""
    gripper = gripper_of_arm()[arm]
    grip, release = GRIP_AND_RELEASE[gripper]
    before = workcell.start_demo(arm, name)
    seen = {lm.name: lm for lm in before.landmarks}
    for wanted in (block, target):
        if wanted not in seen:
            workcell.cancel_demo()
            raise UserInputError(f"demo: the camera sees no {wanted!r} "
                                 f"(it sees {', '.join(sorted(seen))})")
    item, goal = seen[block], seen[target]
    if gripper == "claw":
        workcell.gripper("open")
    x, y, z = item.pose.xyz
    height = item.dims[2]
    grasp_z = z - height / 2 + grasp_height(gripper, height)
    # The claw closes along its y axis: across the block's narrow x side.
    yaw = item.pose.yaw()
    gx, gy, _ = goal.pose.xyz
    place_z = goal.top_z + PLACE_GAP_M + grasp_height(gripper, height)
    place_yaw = goal.pose.yaw() if goal.type != "position" else yaw
    for xyz, heading, then in (
        ((x, y, grasp_z + HOVER_M), yaw, None),
        ((x, y, grasp_z), yaw, grip),
        ((x, y, grasp_z + HOVER_M), yaw, None),
        ((gx, gy, place_z + HOVER_M), place_yaw, None),
        ((gx, gy, place_z), place_yaw, release),
        ((gx, gy, place_z + HOVER_M), place_yaw, None),
    ):
        workcell.move_to(tool_down_pose(xyz, heading))
        workcell.save_pose()
        if then is not None:
            workcell.gripper(then)
