"""Which arm reaches which landmark with its tool pointing down, by inverse kinematics.

Worked out for every landmark at problem time, at its perceived pose: the suction cup on
a block's top (or just above a position), the claw's finger tips around a block's upper
part (or just above a position) with the fingers across the block's narrow side. The
answers become the planning problem's ``(reaches_left ?e)`` / ``(reaches_right ?e)``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from iropro_drake.station.kinematics import ArmKinematics, tool_down_pose
from iropro_drake.teaching.program import GRIPPER_OF_ARM
from iropro_drake.world import Landmark, Pose

POSITION_TYPE = "position"
ABOVE_POSITION_M = 0.03  # tool tip above a marked position (where a block is let go)
CLAW_BELOW_TOP_M = 0.02  # claw tips below a block's top at the grasp
# The suction cup is round: any heading will do. The claw closes along its y axis:
# across the block's narrow x side, either way round.
YAW_OFFSETS = {"suction": (0.0, np.pi / 2, np.pi, -np.pi / 2), "claw": (0.0, np.pi)}
POSITION_YAWS = (0.0, np.pi / 2, np.pi, -np.pi / 2)


def reach_target(landmark: Landmark, gripper: str) -> tuple[tuple[float, float, float], float]:
    """Tool-tip point and heading (yaw of the tool's y axis) to test for a landmark."""
    x, y, z = landmark.pose.xyz
    if landmark.type == POSITION_TYPE:
        return (x, y, z + ABOVE_POSITION_M), 0.0
    top = z + landmark.dims[2] / 2.0
    tip_z = top if gripper == "suction" else top - CLAW_BELOW_TOP_M
    return (x, y, tip_z), landmark.pose.yaw()


def reaches(kinematics: ArmKinematics, landmark: Landmark, seed: np.ndarray) -> bool:
    gripper = GRIPPER_OF_ARM[kinematics.arm]
    point, yaw = reach_target(landmark, gripper)
    yaws = POSITION_YAWS if landmark.type == POSITION_TYPE else YAW_OFFSETS[gripper]
    for offset in yaws:
        if kinematics.solve(tool_down_pose(point, yaw + offset), seed).ok:
            return True
    return False


def reach_of(
    kinematics: Mapping[str, ArmKinematics],
    seeds: Mapping[str, np.ndarray],
    landmarks: Sequence[Landmark],
) -> dict[str, list[str]]:
    """For each arm, the names of the landmarks it reaches (sorted)."""
    return {
        arm: sorted(lm.name for lm in landmarks if reaches(kin, lm, seeds[arm]))
        for arm, kin in kinematics.items()
    }


def unreachable_reason(arm: str, landmark: str, reach: Mapping[str, Sequence[str]]) -> str:
    others = [a for a, names in reach.items() if a != arm and landmark in names]
    also = f"; the {others[0]} arm does" if others else "; no arm does"
    return (f"the {arm} arm ({GRIPPER_OF_ARM[arm]}) cannot reach {landmark} with its "
            f"gripper pointing down{also}")


def tool_pose_text(pose: Pose) -> str:
    return "(" + ", ".join(f"{v:.3f}" for v in pose.xyz) + ")"
