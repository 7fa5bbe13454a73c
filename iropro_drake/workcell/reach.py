"""Which arm reaches which landmark with its tool pointing down, by inverse kinematics.

Worked out for every landmark at problem time, at its perceived pose: the suction cup on
a block's top (or just above a position), the claw's finger tips around a block's upper
part (or just above a position) with the fingers across the block's narrow side. The
answers become the planning problem's ``(reaches_<arm> ?e)`` facts.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from iropro_drake.station.kinematics import ArmKinematics, tool_down_pose, wrist_turned
from iropro_drake.teaching.replay import TOOL_TURNS
from iropro_drake.vocabulary import POSITION_TYPE
from iropro_drake.world import Landmark

ABOVE_POSITION_M = 0.03  # tool tip above a marked position (where a block is let go)
CLAW_BELOW_TOP_M = 0.02  # claw tips below a block's top at the grasp
# ... but no lower than this above its bottom: a 2 cm disc on the table is gripped above
# the table (IK keeps the tip 3 mm over it), as a replay anchored on it does
CLAW_ABOVE_BOTTOM_M = 0.006
# Over a block: the turns of the tool that grip the same as the taught one (replay's);
# over a position any heading will do (quarter turns tried).
POSITION_YAWS = TOOL_TURNS["suction"]


def reach_target(landmark: Landmark, gripper: str) -> tuple[tuple[float, float, float], float]:
    """Tool-tip point and heading (yaw of the tool's y axis) to test for a landmark."""
    x, y, z = landmark.pose.xyz
    if landmark.type == POSITION_TYPE:
        return (x, y, z + ABOVE_POSITION_M), 0.0
    top = landmark.top_z
    bottom = top - landmark.dims[2]
    tip_z = top if gripper == "suction" else max(top - CLAW_BELOW_TOP_M,
                                                 bottom + CLAW_ABOVE_BOTTOM_M)
    return (x, y, tip_z), landmark.pose.yaw()


def reaches(kinematics: ArmKinematics, landmark: Landmark, seed: np.ndarray) -> bool:
    gripper = kinematics.gripper
    point, yaw = reach_target(landmark, gripper)
    yaws = POSITION_YAWS if landmark.type == POSITION_TYPE else TOOL_TURNS[gripper]
    for offset in yaws:
        pose = tool_down_pose(point, yaw + offset)
        turned = wrist_turned(seed, yaw + offset, kinematics.wrist_joint)
        if any(kinematics.solve(pose, s).ok for s in (seed, turned)):
            return True
    return False


class ReachCache:
    """``reaches`` remembered per landmark type and pose (5 mm, 0.05 rad): a plan's
    steps ask again and again about landmarks that have not moved."""

    def __init__(self, kinematics: Mapping[str, ArmKinematics], seeds: Mapping[str, np.ndarray]):
        self._kinematics, self._seeds = dict(kinematics), dict(seeds)
        self._known: dict[tuple, bool] = {}

    def __call__(self, landmarks: Sequence[Landmark]) -> dict[str, list[str]]:
        result = {arm: [] for arm in self._kinematics}
        for landmark in landmarks:
            for arm, kinematics in self._kinematics.items():
                key = (arm, landmark.type, *np.round(np.array(landmark.pose.xyz) / 0.005),
                       round(landmark.pose.yaw() / 0.05), round(landmark.dims[2] / 0.005))
                if key not in self._known:
                    self._known[key] = reaches(kinematics, landmark, self._seeds[arm])
                if self._known[key]:
                    result[arm].append(landmark.name)
        return {arm: sorted(names) for arm, names in result.items()}
