"""Did the gripper get hold of something? What the user is told when it did not (no Drake).

Closing the claw or switching the cup on is checked: the station says whether the claw's
pads stopped on something (finger gap) or the cup sealed, and after the lift that follows
whether a block's weight hangs from the gripper (lifted mass). When nothing is held, the
nearest block the camera saw, relative to the tool, says why in plain words: "the claw
closed on nothing: ROOF1 is 2 cm below the fingers".
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from iropro_drake.planning.words import say_object
from iropro_drake.vocabulary import POSITION_TYPE
from iropro_drake.world import Landmark

GRASP_ACTIONS = {"close": "claw", "on": "suction"}  # the gripper steps that must hold
NEAR_M = 0.15  # a block farther than this from the tool is not what the user aimed at
ALIGNED_M = 0.01  # closer than this (side or height) is as good as on target
CLAW_DEPTH_M = 0.01  # the finger tips should be at least this far below a block's top
LIFT_MIN_M = 0.01  # a pose after a grasp this much higher is a lift (then it is checked)
LIFTED_MIN_KG = 0.02  # less hanging from the gripper after the lift: it lifted nothing
# (the lightest block, a small disc, is several times this)


def lifted_nothing_text(gripper: str, block: str | None) -> str:
    """What the user reads when, after the lift, nothing hangs from the gripper."""
    said = "the claw lifted nothing" if gripper == "claw" else "the suction cup lifted nothing"
    if block is None:
        return f"{said}: nothing hangs from it"
    return f"{said}: {say_object(block)} did not come up with it"


def missed_text(gripper: str, tool_xyz: Sequence[float],
                landmarks: Sequence[Landmark], flat: frozenset[str] = frozenset()) -> str:
    """Why the ``gripper`` ("claw" or "suction") at ``tool_xyz`` (finger tips / cup face,
    world frame) holds nothing, from the blocks seen; ``flat``: types with a flat top."""
    said = ("the claw closed on nothing" if gripper == "claw"
            else "the suction cup sealed on nothing")
    blocks = [lm for lm in landmarks if lm.type != POSITION_TYPE]
    if not blocks:
        return f"{said}: the camera saw no block"
    nearest = min(blocks, key=lambda lm: math.dist(lm.pose.xyz[:2], tool_xyz[:2]))
    side = math.dist(nearest.pose.xyz[:2], tool_xyz[:2])
    if side > NEAR_M:
        return f"{said}: no block is within {NEAR_M * 100:.0f} cm of it"
    name = say_object(nearest.name)
    top = nearest.pose.xyz[2] + nearest.dims[2] / 2.0
    tool = "fingers" if gripper == "claw" else "cup"
    if side > ALIGNED_M:
        return f"{said}: {name} is {side * 100:.0f} cm {_direction(nearest, tool_xyz)} the {tool}"
    if gripper == "suction" and flat and nearest.type not in flat:
        return f"{said}: {name} has no flat top for it to seal on"
    above = tool_xyz[2] - top  # how far the tool is over the block's top
    reach_down = CLAW_DEPTH_M if gripper == "claw" else 0.0
    if above >= 0.005:
        return f"{said}: {name} is {above * 100:.0f} cm below the {tool}"
    if above > -reach_down:
        return f"{said}: the top of {name} is level with the {tool}"
    return f"{said}: it was at {name} but did not get hold of it"


def _direction(block: Landmark, tool_xyz: Sequence[float]) -> str:
    """Where the block is from the tool, as the robot faces the table (+x ahead, +y left)."""
    dx, dy = block.pose.xyz[0] - tool_xyz[0], block.pose.xyz[1] - tool_xyz[1]
    if abs(dx) >= abs(dy):
        return "beyond" if dx > 0 else "short of"
    return "to the left of" if dy > 0 else "to the right of"
