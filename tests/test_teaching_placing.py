"""A held block is set on its target's centre, whatever offsets the demonstration had (no
Drake)."""

from __future__ import annotations

import numpy as np
import pytest
from workcell_scenes import TABLE_Z, down, position

from iropro_drake.teaching.anchoring import keyframe_target, taught_binding
from iropro_drake.teaching.placing import (
    PLACE_CENTRING_MAX_M,
    as_held,
    centring_shift,
    placed_targets,
)
from iropro_drake.teaching.program import GripperStep, KeyframeStep, Program, Role
from iropro_drake.world import Landmark, Pose

SEED = (0.0,) * 7
CUBE_H = 0.05
C, M = position("posc"), position("posm")
CUBE = Landmark(name="cube1", type="cube", pose=Pose(xyz=(*C.pose.xyz[:2], TABLE_Z + CUBE_H / 2)),
                dims=(0.066, 0.066, CUBE_H))


def role(name: str, landmark: Landmark) -> Role:
    return Role(name=name, type=landmark.type, taught_on=landmark.name,
                taught_pose=landmark.pose, taught_dims=landmark.dims)


def key(anchor: Landmark, role_name: str, X_WG: Pose) -> KeyframeStep:
    return KeyframeStep(anchor=role_name, pose=anchor.pose.inverse() @ X_WG, seed=SEED)


def pick_and_place(arm: str, grip_offset=(0.0, 0.0), place_offset=(0.0, 0.0)) -> Program:
    """CUBE from C to M: gripped ``grip_offset`` (world xy) off its centre, the tool set
    down ``place_offset`` off M's centre (the demonstration's own offsets)."""
    (cx, cy, _), (mx, my, _) = CUBE.pose.xyz, M.pose.xyz
    gx, gy = cx + grip_offset[0], cy + grip_offset[1]
    px, py = mx + place_offset[0], my + place_offset[1]
    close, release = ("close", "open") if arm == "left" else ("on", "off")
    grip_z = TABLE_Z + 0.03
    steps = (
        key(CUBE, "obj1", down(gx, gy, grip_z + 0.08)),
        key(CUBE, "obj1", down(gx, gy, grip_z)),
        GripperStep(action=close),
        key(CUBE, "obj1", down(gx, gy, grip_z + 0.08)),
        key(M, "pos1", down(px, py, grip_z + 0.08)),  # over the target
        key(M, "pos1", down(px, py, grip_z + 0.002)),  # the place
        GripperStep(action=release),
        key(M, "pos1", down(px, py, grip_z + 0.08)),  # the retreat: nothing held
    )
    return Program(name="move", arm=arm, roles=(role("obj1", CUBE), role("pos1", M)),
                   steps=steps)


def landed(targets, program, binding, index=5) -> np.ndarray:
    """Where the block lands (xy) when let go at keyframe ``index``, held as gripped."""
    X_GO = as_held(program.gripper, keyframe_target(program, 1, binding).inverse()
                   @ binding["obj1"].pose)
    return np.asarray((targets[index] @ X_GO).xyz[:2])


def test_the_claw_centres_a_block_between_its_pads_and_the_cup_holds_it_where_it_sealed():
    X_GO = Pose(xyz=(0.004, -0.003, -0.02))
    assert as_held("claw", X_GO).xyz == pytest.approx((0.004, 0.0, -0.02))
    assert as_held("suction", X_GO) == X_GO


def test_the_shift_puts_the_held_block_on_the_target_centre_unless_it_was_set_aside():
    X_GO = Pose(xyz=(0.0, 0.0, -0.02))
    shift = centring_shift(down(0.656, -0.017, 0.83), X_GO, M.pose)
    assert shift == pytest.approx((0.0, -0.003, 0.0))
    aside = down(0.656, -0.02 + 1.5 * PLACE_CENTRING_MAX_M, 0.83)
    assert centring_shift(aside, X_GO, M.pose) == pytest.approx((0.0, 0.0, 0.0))


@pytest.mark.parametrize("arm", ["left", "right"])
def test_a_place_taught_off_centre_sets_the_block_on_the_centre(arm):
    program = pick_and_place(arm, grip_offset=(0.001, -0.001), place_offset=(0.004, -0.003))
    binding = taught_binding(program)
    as_taught = {i: keyframe_target(program, i, binding) for i in program.keyframe_indices()}
    assert np.linalg.norm(landed(as_taught, program, binding) - M.pose.xyz[:2]) > 0.002
    targets = placed_targets(program, binding)
    assert landed(targets, program, binding) == pytest.approx(M.pose.xyz[:2], abs=1e-9)
    shift = np.subtract(targets[5].xyz, as_taught[5].xyz)
    assert shift[2] == 0.0
    assert np.subtract(targets[4].xyz, as_taught[4].xyz) == pytest.approx(shift)  # straight down
    for index in (0, 1, 3, 7):  # around the block, the lift, the retreat: as taught
        assert targets[index] == as_taught[index]


def test_a_block_gripped_elsewhere_now_lands_on_the_new_target_centre():
    """Bound to a cube off its position and to another position, the cup's place follows
    how the block sits under it now."""
    program = pick_and_place("right", place_offset=(0.003, 0.0))
    seen = CUBE.model_copy(update={"pose": Pose.from_xyz_rpy(
        (C.pose.xyz[0] + 0.02, C.pose.xyz[1] - 0.01, CUBE.pose.xyz[2]), (0, 0, 0.7))})
    B = position("posb")
    binding = {"obj1": seen, "pos1": B}
    targets = placed_targets(program, binding)
    assert landed(targets, program, binding) == pytest.approx(B.pose.xyz[:2], abs=1e-9)


def test_a_block_set_down_beside_the_centre_on_purpose_stays_beside_it():
    program = pick_and_place("left", place_offset=(0.0, 0.03))
    binding = taught_binding(program)
    targets = placed_targets(program, binding)
    assert targets[5] == keyframe_target(program, 5, binding)


def test_a_block_never_let_go_is_not_placed():
    program = pick_and_place("left", place_offset=(0.003, 0.0))
    kept = program.model_copy(update={"steps": program.steps[:6]})
    binding = taught_binding(kept)
    assert placed_targets(kept, binding)[5] == keyframe_target(kept, 5, binding)
