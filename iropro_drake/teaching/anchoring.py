"""Which frame a keyframe is stored in, and where that frame is when the program runs.

Teaching: a keyframe is relative to the landmark whose box centre is nearest to the end
effector, if within ``ANCHOR_RADIUS_M``; else relative to the torso.

Replay: each role is bound to a current landmark. A role taught on a position but bound
to a block (stacking) is anchored on that block's top: a position's frame lies on the
table surface, so the block's footprint frame raised by its perceived height.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from iropro_drake.teaching.program import TORSO, KeyframeStep, Program
from iropro_drake.vocabulary import GRIPPING_VERBS, POSITION_TYPE
from iropro_drake.world import Landmark, Pose

ANCHOR_RADIUS_M = 0.4


def nearest_landmark(
    p_WG: Sequence[float], landmarks: Sequence[Landmark], radius: float = ANCHOR_RADIUS_M
) -> Landmark | None:
    """The block the gripper is around or on (``p_WG`` over its footprint, between its
    bottom and just above its top; the topmost), else the landmark whose box centre is
    nearest to ``p_WG`` if within ``radius``: a grasp low on a block standing on a
    position is relative to the block, not the position."""
    around = [lm for lm in landmarks if lm.type != POSITION_TYPE and _gripping(p_WG, lm)]
    if around:
        return max(around, key=lambda lm: lm.pose.xyz[2])
    best, best_distance = None, radius
    for landmark in landmarks:
        distance = float(np.linalg.norm(np.subtract(landmark.pose.xyz, p_WG)))
        if distance <= best_distance:
            best, best_distance = landmark, distance
    return best


GRIP_ABOVE_TOP_M = 0.02  # a tool tip this far over a block's top is still on it
GRIP_SIDE_M = 0.01  # beyond the block's footprint, in xy


def _gripping(p_WG: Sequence[float], block: Landmark) -> bool:
    offset = block.pose.rotation().T @ np.subtract(p_WG, block.pose.xyz)
    half = np.asarray(block.dims) / 2.0
    within = np.all(np.abs(offset[:2]) <= half[:2] + GRIP_SIDE_M)
    return bool(within and -half[2] <= offset[2] <= half[2] + GRIP_ABOVE_TOP_M)


def anchor_pose_for(role_type: str, landmark: Landmark) -> Pose:
    """X_WA of the anchor frame for a role of ``role_type`` bound to ``landmark``."""
    if role_type == POSITION_TYPE and landmark.type != POSITION_TYPE:
        x, y, _ = landmark.pose.xyz
        return Pose(xyz=(x, y, landmark.top_z))
    return landmark.pose


def missing_roles(program: Program, binding: Mapping[str, Landmark]) -> list[str]:
    used = {s.anchor for s in program.steps if isinstance(s, KeyframeStep)} - {TORSO}
    return sorted(used - set(binding))


def held_roles(program: Program) -> dict[int, str | None]:
    """For each step, the object role in the gripper then (gripped at the keyframe before
    a close/on step, let go at an open/off step), or None."""
    held, last_anchor, found = None, None, {}
    for index, step in enumerate(program.steps):
        if isinstance(step, KeyframeStep):
            last_anchor = step.anchor
        elif step.action in GRIPPING_VERBS:
            on_object = last_anchor not in (None, TORSO)
            held = last_anchor if on_object and not program.role(last_anchor).is_position else None
        else:
            held = None
        found[index] = held
    return found


def _height_change(program: Program, role_name: str, binding: Mapping[str, Landmark]) -> float:
    role = program.role(role_name)
    return binding[role_name].dims[2] - role.taught_dims[2]


def keyframe_target(program: Program, step_index: int, binding: Mapping[str, Landmark]) -> Pose:
    """X_WG for a keyframe on replay: X_W(current anchor) · X_(anchor, gripper).

    The suction cup works on tops: a keyframe relative to a block keeps its height above
    the block's top (not its centre) when the block bound now is taller or shorter than
    the one taught on, and while a block is held, keyframes elsewhere move up or down by
    the held block's change of height (so it is let go just as high above its support).
    The claw grips from the bottom up and needs neither.
    """
    step = program.steps[step_index]
    if not isinstance(step, KeyframeStep):
        raise ValueError(f"step {step_index} is not a keyframe")
    if step.anchor == TORSO:
        return program.robot_base @ step.pose
    role = program.role(step.anchor)
    X_WA = anchor_pose_for(role.type, binding[step.anchor])
    if program.gripper == "suction":
        held = held_roles(program).get(step_index)
        if not role.is_position:
            X_WA = X_WA @ _raised(_height_change(program, step.anchor, binding) / 2.0)
        elif held is not None and held in binding:
            X_WA = _raised(_height_change(program, held, binding)) @ X_WA
    return X_WA @ step.pose


def _raised(dz: float) -> Pose:
    return Pose(xyz=(0.0, 0.0, float(dz)))


def anchor_label(program: Program, step_index: int, binding: Mapping[str, Landmark]) -> str:
    """How a keyframe's anchor is named to a user: the bound landmark, else the torso."""
    anchor = program.steps[step_index].anchor
    if anchor == TORSO:
        return TORSO
    landmark = binding.get(anchor)
    return landmark.name if landmark is not None else anchor


def taught_binding(program: Program) -> dict[str, Landmark]:
    """Each role bound to the landmark it was taught on (replay on the demo's scene)."""
    return {role.name: role.taught_landmark() for role in program.roles}
