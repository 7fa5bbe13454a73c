"""Transfers between keyframes keep clear of the boxes the camera sees."""

from __future__ import annotations

import numpy as np
import pytest
from workcell_scenes import TABLE_Z, base_on

from iropro_drake.paths import DIAGRAMS_DIR
from iropro_drake.station.collision import RobotCollisions
from iropro_drake.station.kinematics import arm_kinematics_for, tool_down_pose
from iropro_drake.station.scenario import load_scenario
from iropro_drake.teaching.program import TORSO, GripperStep, KeyframeStep, Program, Role
from iropro_drake.teaching.replay import PLACE_HOVER_M, SETTLE_OVER_PLACE_S, plan_replay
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


SEED = (0.2, -0.5, 0.9, 1.6, -1.1, 0.9, -0.8)
X_TORSO_W = Pose(xyz=(0.0, 0.0, -BASE_HEIGHT_M))  # world poses as torso keyframes


def torso_key(x, y, z):
    return KeyframeStep(anchor=TORSO, pose=X_TORSO_W @ tool_down_pose((x, y, z), 0.0),
                        seed=SEED)


@pytest.fixture(scope="module")
def scenario():
    return load_scenario(DIAGRAMS_DIR / "task2.yaml")


@pytest.fixture(scope="module")
def collisions(scenario):
    return RobotCollisions(scenario.directives)


@pytest.fixture(scope="module")
def kinematics(scenario, collisions):
    return arm_kinematics_for(scenario, "right", collisions=collisions)


def every_configuration_free(kinematics, plan) -> bool:
    trajectory = plan.trajectory
    return kinematics.collisions.first_collision(
        kinematics.full(trajectory.state(t)[0])
        for t in np.linspace(trajectory.start_time, trajectory.end_time, 300)) is None


def test_a_replayed_low_transfer_goes_over_the_block_on_its_way(kinematics):
    key, seed = torso_key, SEED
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
    assert every_configuration_free(kinematics, around)  # by Drake's check, boxes and all


def test_a_pick_and_a_place_saved_alone_go_over_the_block_between(kinematics):
    """A novice's demonstration: the grasp pose, suction on, the place pose, suction off
    (the lift and the way over were jogged, not saved). The move into the place is a
    transfer (up, over BASE1, down), not one straight line at table height through it."""
    low = TABLE_Z + 0.045  # lower than BASE1's top
    program = Program(arm="right", steps=(
        torso_key(0.656, 0.10, low), GripperStep(action="on"),
        torso_key(0.656, -0.15, low), GripperStep(action="off")))
    q0 = kinematics.solve(tool_down_pose((0.656, 0.10, low + 0.1), 0.0), np.array(SEED)).q
    plan = plan_replay(program, {}, q0, kinematics, obstacles=[BASE_M])
    assert plan.ok, plan.reason
    trajectory = plan.trajectory
    over = [kinematics.fk(trajectory.state(t)[0]).xyz for t in
            np.linspace(trajectory.start_time, trajectory.end_time, 200)]
    assert min(p[2] for p in over if abs(p[1] + 0.02) < 0.04) > TABLE_Z + 0.04
    assert every_configuration_free(kinematics, plan)


def test_an_approach_line_through_a_block_beside_is_reported_before_the_arm_moves(
        kinematics):
    """The slanted last approach (straight, into a grasp) passes through a tall box that
    neither keyframe touches: Drake's check of the line names it."""
    tall = Landmark(name="base2", type="base", pose=Pose(xyz=(0.6, -0.1, TABLE_Z + 0.08)),
                    dims=(0.05, 0.05, 0.16))
    program = Program(arm="right", steps=(
        torso_key(0.6, -0.2, TABLE_Z + 0.25), torso_key(0.6, 0.0, TABLE_Z + 0.03),
        GripperStep(action="on")))
    q0 = kinematics.solve(tool_down_pose((0.6, -0.2, TABLE_Z + 0.3), 0.0), np.array(SEED)).q
    clear = plan_replay(program, {}, q0, kinematics)
    blocked = plan_replay(program, {}, q0, kinematics, obstacles=[tall])
    assert clear.ok, clear.reason
    assert not blocked.ok
    assert "keyframe 2" in blocked.reason and "would hit BASE2" in blocked.reason, \
        blocked.reason


def test_a_keyframe_where_one_arm_would_hit_the_other_is_reported(kinematics, scenario):
    """The left arm rests over the middle of the table; a right-arm keyframe just above
    its hand has no solution that does not hit it (self-collision, in words)."""
    left = arm_kinematics_for(scenario, "left")
    q_left = left.solve(tool_down_pose((0.7, 0.0, TABLE_Z + 0.08), 0.0),
                        np.array(scenario.initial_arm_positions["left"])).q
    kinematics.set_other_positions(left.full(q_left))
    try:
        program = Program(arm="right", steps=(torso_key(0.7, 0.0, TABLE_Z + 0.15),))
        plan = plan_replay(program, {}, np.array(scenario.initial_arm_positions["right"]),
                           kinematics)
    finally:
        kinematics.set_other_positions(arm_kinematics_for(scenario, "right").full(
            np.array(scenario.initial_arm_positions["right"])))
    assert not plan.ok
    assert "the robot would hit itself" in plan.reason, plan.reason


def test_a_claw_pick_low_around_a_block_and_its_lift_are_free(scenario, collisions):
    """The claw's fingers reach 1.2 cm above the table around CUBE1 and lift it: the
    held block rides where it was gripped (not below the table), so nothing collides."""
    left = arm_kinematics_for(scenario, "left", collisions=collisions)
    seed = (-0.2, -0.4, -0.9, 1.6, 1.1, 0.9, 0.8)
    role = Role(name="obj", type="cube", taught_on="cube1", taught_pose=CUBE.pose,
                taught_dims=CUBE.dims)

    def on_cube(dz):  # the finger tips dz above the cube's bottom
        return KeyframeStep(anchor="obj", pose=tool_down_pose((0.0, 0.0, dz - 0.025), 0.0),
                            seed=seed)

    program = Program(arm="left", roles=(role,), steps=(
        on_cube(0.15), on_cube(0.012), GripperStep(action="close"), on_cube(0.15),
        torso_key(0.656, 0.0, TABLE_Z + 0.15)))
    q0 = left.solve(tool_down_pose((0.656, 0.25, TABLE_Z + 0.25), 0.0), np.array(seed)).q
    plan = plan_replay(program, {"obj": CUBE}, q0, left, obstacles=[CUBE])
    assert plan.ok, plan.reason
    assert every_configuration_free(left, plan)


def test_a_held_block_is_set_down_slowly_after_the_arm_settled_over_its_place(
        scenario, collisions):
    """Into the place (a release follows), the arm stops PLACE_HOVER_M over it for
    SETTLE_OVER_PLACE_S, then lowers the block: it trails its path after a quick descent,
    and a block that touches down early is dragged (it stays where it touched). The
    grasp's approach has no such stop."""
    left = arm_kinematics_for(scenario, "left", collisions=collisions)
    seed = (-0.2, -0.4, -0.9, 1.6, 1.1, 0.9, 0.8)
    role = Role(name="obj", type="cube", taught_on="cube1", taught_pose=CUBE.pose,
                taught_dims=CUBE.dims)

    def on_cube(dz):
        return KeyframeStep(anchor="obj", pose=tool_down_pose((0.0, 0.0, dz - 0.025), 0.0),
                            seed=seed)

    place_z = TABLE_Z + 0.016 + 0.003
    program = Program(arm="left", roles=(role,), steps=(
        on_cube(0.10), on_cube(0.016), GripperStep(action="close"), on_cube(0.10),
        torso_key(0.656, 0.0, place_z + 0.08), torso_key(0.656, 0.0, place_z),
        GripperStep(action="open"), torso_key(0.656, 0.0, place_z + 0.08)))
    q0 = left.solve(tool_down_pose((0.656, 0.25, TABLE_Z + 0.2), 0.0), np.array(seed)).q
    plan = plan_replay(program, {"obj": CUBE}, q0, left)
    assert plan.ok, plan.reason
    trajectory = plan.trajectory
    times = np.arange(trajectory.start_time, trajectory.end_time, 0.005)
    still_z = [left.fk(trajectory.state(t)[0]).xyz[2] for t in times
               if np.allclose(trajectory.state(t)[1], 0.0, atol=1e-9)]
    over_place = sum(abs(z - (place_z + PLACE_HOVER_M)) < 1e-3 for z in still_z) * 0.005
    assert over_place >= SETTLE_OVER_PLACE_S - 0.01
    grasp_z = TABLE_Z + 0.016
    assert not any(abs(z - (grasp_z + PLACE_HOVER_M)) < 1e-3 for z in still_z)
    assert left.fk(plan.keyframe_q[5]).xyz[2] == pytest.approx(place_z, abs=1e-3)
