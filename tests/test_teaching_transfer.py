"""Transfers between keyframes keep clear of the boxes the camera sees."""

from __future__ import annotations

import numpy as np
import pytest
from workcell_scenes import TABLE_Z, base_on

from iropro_drake.paths import DIAGRAMS_DIR
from iropro_drake.station.kinematics import arm_kinematics_for, tool_down_pose
from iropro_drake.station.scenario import load_scenario
from iropro_drake.teaching.program import TORSO, GripperStep, KeyframeStep, Program
from iropro_drake.teaching.replay import plan_replay
from iropro_drake.teaching.transfer import (
    OBSTACLE_MARGIN_M,
    TRANSFER_CLEARANCE_M,
    Sweep,
    first_hit,
    safe_height,
)
from iropro_drake.world import BASE_HEIGHT_M, Landmark, Pose

BASE_M = base_on("base1", "posm")  # 4 cm tall at (0.656, -0.02)
CUBE = Landmark(name="cube1", type="cube", pose=Pose(xyz=(0.656, 0.25, TABLE_Z + 0.025)),
                dims=(0.066, 0.066, 0.05))


def test_a_column_low_over_a_box_hits_it_and_one_high_enough_does_not():
    held = Sweep.holding(CUBE)
    assert held.held_below == pytest.approx(0.05)
    low = (0.656, -0.02, TABLE_Z + 0.04 + 0.05)  # the held cube's bottom at the box's top
    assert first_hit([low], [BASE_M], held) == BASE_M
    assert first_hit([low], [BASE_M], Sweep()) is None  # the bare tool is above it
    aside = (0.656, -0.02 + 0.2, TABLE_Z + 0.05)
    assert first_hit([aside], [BASE_M], held) is None


def test_the_safe_height_clears_the_tallest_box_on_the_way_only():
    held = Sweep.holding(CUBE)
    start, end = (0.656, 0.25, TABLE_Z + 0.07), (0.656, -0.33, TABLE_Z + 0.07)
    z = safe_height(start, end, [BASE_M], held)
    assert z == pytest.approx(TABLE_Z + 0.04 + OBSTACLE_MARGIN_M + TRANSFER_CLEARANCE_M + 0.05)
    far = base_on("base2", "posb").model_copy(
        update={"pose": Pose(xyz=(0.95, 0.0, TABLE_Z + 0.02))})
    assert safe_height(start, end, [far], held) == pytest.approx(TABLE_Z + 0.07)


@pytest.fixture(scope="module")
def kinematics():
    return arm_kinematics_for(load_scenario(DIAGRAMS_DIR / "task2.yaml"), "right")


def test_a_replayed_low_transfer_goes_over_the_block_on_its_way(kinematics):
    seed = (0.2, -0.5, 0.9, 1.6, -1.1, 0.9, -0.8)
    torso = Pose(xyz=(0.0, 0.0, -BASE_HEIGHT_M))  # X_TORSO_W: world poses as torso keyframes

    def key(x, y, z):
        return KeyframeStep(anchor=TORSO, pose=torso @ tool_down_pose((x, y, z), 0.0), seed=seed)

    low = TABLE_Z + 0.045  # the cup 4.5 cm above the table: lower than BASE1's top
    program = Program(arm="right", steps=(
        key(0.656, 0.10, low), GripperStep(action="on"), key(0.656, 0.10, low + 0.005),
        key(0.656, -0.14, low), key(0.656, -0.15, low), GripperStep(action="off"),
        key(0.656, -0.15, low + 0.01)))  # the transfer: into the fourth step (free)
    q0 = kinematics.solve(tool_down_pose((0.656, 0.10, low + 0.1), 0.0), np.array(seed)).q
    plain = plan_replay(program, {}, q0, kinematics)
    around = plan_replay(program, {}, q0, kinematics, obstacles=[BASE_M])
    assert plain.ok and around.ok, (plain.reason, around.reason)

    def highest_over_m(plan):
        trajectory = plan.trajectory
        zs = [kinematics.fk(trajectory.state(t)[0]).xyz for t in
              np.linspace(trajectory.start_time, trajectory.end_time, 200)]
        return max((p[2] for p in zs if abs(p[1] + 0.02) < 0.04), default=None)

    assert highest_over_m(plain) < TABLE_Z + 0.04 + OBSTACLE_MARGIN_M  # grazing the base
    assert highest_over_m(around) > TABLE_Z + 0.04 + OBSTACLE_MARGIN_M
    for index in program.keyframe_indices():  # the keyframes stay where they were taught
        assert np.allclose(kinematics.fk(plain.keyframe_q[index]).xyz,
                           kinematics.fk(around.keyframe_q[index]).xyz, atol=1e-3)
