"""Where a held block is let go: on its target's centre, from how it is held (no Drake).

A place keyframe, relative to the target, repeats the demonstration's tool pose there; the
block then lands wherever the demonstration's grip and release put it, a few mm off the
target's centre, plus how differently it is held now. Instead, while a block is held, the
keyframes on the place's target are shifted (in xy, together, so the last approach stays
straight) so that the block as gripped now — its perceived pose in the tool frame at the
grasp keyframe, as the gripper will hold it — lands on the centre of the target (a
position's, or the top of the block it is stacked on). A shift larger than
``PLACE_CENTRING_MAX_M`` is what the user meant (a place beside the centre): kept as taught.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from iropro_drake.teaching.anchoring import anchor_pose_for, held_roles, keyframe_target
from iropro_drake.teaching.program import TORSO, KeyframeStep, Program
from iropro_drake.world import Landmark, Pose

PLACE_CENTRING_MAX_M = 0.02  # farther off than this, the block was set there on purpose
CLAW_CLOSING_AXIS = 1  # the claw's pads close along the tool frame's y axis


def as_held(gripper: str, X_GO: Pose) -> Pose:
    """The block's pose in the tool frame once gripped, from the one before the grip:
    closing pads meet it from both sides and push its centre between them (the claw's
    two fingers each push until both touch); the cup holds it where it sealed."""
    if gripper != "claw":
        return X_GO
    xyz = list(X_GO.xyz)
    xyz[CLAW_CLOSING_AXIS] = 0.0
    return Pose(xyz=tuple(xyz), quat_wxyz=X_GO.quat_wxyz)


def centring_shift(X_WG_place: Pose, X_GO: Pose, X_WT: Pose,
                   most: float = PLACE_CENTRING_MAX_M) -> np.ndarray:
    """The world translation (xy; z 0) that puts a block held at ``X_GO`` by a tool at
    ``X_WG_place`` on the centre of the target frame ``X_WT``; zero beyond ``most``."""
    landed = np.asarray((X_WG_place @ X_GO).xyz)
    shift = np.zeros(3)
    shift[:2] = np.asarray(X_WT.xyz[:2]) - landed[:2]
    return shift if float(np.linalg.norm(shift)) <= most else np.zeros(3)


def placed_targets(program: Program, binding: Mapping[str, Landmark]) -> dict[int, Pose]:
    """X_WG of every keyframe on replay (``keyframe_target``), the keyframes on each place's
    target shifted so that the block held there lands centred (``centring_shift``)."""
    targets = {i: keyframe_target(program, i, binding) for i in program.keyframe_indices()}
    for role, grasp, place, held_steps in _holds(program):
        anchor = program.steps[place].anchor
        if role not in binding or anchor in (TORSO, role) or anchor not in binding:
            continue
        X_GO = as_held(program.gripper, targets[grasp].inverse() @ binding[role].pose)
        X_WT = anchor_pose_for(program.role(anchor).type, binding[anchor])
        shift = centring_shift(targets[place], X_GO, X_WT)
        for index in held_steps:
            step = program.steps[index]
            if isinstance(step, KeyframeStep) and step.anchor == anchor:
                targets[index] = Pose(xyz=tuple(np.add(targets[index].xyz, shift)),
                                      quat_wxyz=targets[index].quat_wxyz)
    return targets


def _holds(program: Program) -> list[tuple[str, int, int, list[int]]]:
    """Each time a block is held: (its role, the grasp keyframe before the grip, the place
    keyframe before the release, the steps it is held through); a hold with no keyframe
    before its grip, none before its release, or no release is left out."""
    held = held_roles(program)
    keyframes = program.keyframe_indices()
    holds, index = [], 0
    while index < len(program.steps):
        role = held.get(index)
        if role is None:
            index += 1
            continue
        steps = []
        while index < len(program.steps) and held.get(index) == role:
            steps.append(index)
            index += 1
        grasp = max((k for k in keyframes if k < steps[0]), default=None)
        place = max((k for k in steps if k in keyframes), default=None)
        released = index < len(program.steps)  # a block still held at the end is not placed
        if grasp is not None and place is not None and released:
            holds.append((role, grasp, place, steps))
    return holds
