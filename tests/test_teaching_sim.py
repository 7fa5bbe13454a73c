"""Teaching and replay on the simulated station: scripted demos, jog, drag, failures.

Each move is taught once (module scope) and replayed twice on one rig: on the taught scene
and with the block elsewhere and another goal.
"""

import numpy as np
import pytest

from iropro_drake.paths import DIAGRAMS_DIR
from iropro_drake.station.blocks import OBJECT_DIMS
from iropro_drake.station.scenario import load_scenario, table_top_z
from iropro_drake.teaching.anchoring import bind_by_name, taught_binding
from iropro_drake.teaching.demo import Demonstration
from iropro_drake.teaching.rig import ReplayRig, position_landmark
from iropro_drake.teaching.scripted import scene_with, teach_pick_and_place, tool_down
from iropro_drake.world import Landmark, Pose

# (arm, block type, taught from, taught to, replayed from, replayed to); the claw's left
# arm does not reach A pointing down.
CASES = {
    "suction-base": ("right", "base", "A", "B", "C", "M"),
    "claw-roof": ("left", "roof", "C", "M", "B", "C"),
    "claw-cube": ("left", "cube", "M", "B", "C", "M"),
}


@pytest.fixture(scope="module")
def station_defaults():
    return load_scenario(DIAGRAMS_DIR / "task8.yaml")


def xy_of(scenario, name):
    return position_landmark(scenario, name).pose.xyz[:2]


class Taught:
    """One taught move and a rig on its scene (replays reset the rig)."""

    def __init__(self, defaults, case):
        arm, kind, start, goal, _, _ = case
        self.scene = scene_with(defaults, [("b1", kind, *xy_of(defaults, start), 0.0)])
        demo = Demonstration(self.scene)
        self.program = teach_pick_and_place(demo, arm, "b1", position_landmark(self.scene, goal))
        self.rig = ReplayRig(self.scene)


@pytest.fixture(scope="module")
def taught(station_defaults):
    cache = {}

    def get(name):
        if name not in cache:
            cache[name] = Taught(station_defaults, CASES[name])
        return cache[name]

    return get


def angle_to_upright_yaw(pose: Pose, yaw: float) -> float:
    """Rotation angle from ``pose`` to upright at ``yaw`` (either way round: boxes are
    symmetric under a half turn about z)."""
    angles = []
    for target_yaw in (yaw, yaw + np.pi):
        R = Pose.from_xyz_rpy((0, 0, 0), (0, 0, target_yaw)).rotation().T @ pose.rotation()
        angles.append(np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1)))
    return float(np.degrees(min(angles)))


def assert_on_position(rig, scene, kind, goal):
    block = next(lm for lm in rig.landmarks() if lm.name == "b1")
    expected = (*xy_of(scene, goal), table_top_z(scene) + OBJECT_DIMS[kind][2] / 2)
    error = np.linalg.norm(np.subtract(block.pose.xyz, expected))
    assert error < 0.015, f"{kind} ends {error * 100:.1f} cm from {goal}: {block.pose.xyz}"
    assert angle_to_upright_yaw(block.pose, 0.0) < 10.0


@pytest.mark.parametrize("name", list(CASES))
def test_taught_move_replays_on_taught_scene(taught, name):
    case = taught(name)
    arm, kind, start, goal, _, _ = CASES[name]
    roles = [(r.type, r.taught_on) for r in case.program.roles]
    assert roles == [(kind, "b1"), ("position", f"pos{goal.lower()}"),
                     ("position", f"pos{start.lower()}")]
    case.rig.reset()
    result = case.rig.run(case.program, taught_binding(case.program))
    assert result.done, result.status
    assert_on_position(case.rig, case.scene, kind, goal)


@pytest.mark.parametrize("name", list(CASES))
def test_taught_move_replays_on_other_block_pose_and_goal(taught, name):
    arm, kind, start, goal, start2, goal2 = CASES[name]
    case = taught(name)
    x, y = xy_of(case.scene, start2)
    z = table_top_z(case.scene) + OBJECT_DIMS[kind][2] / 2
    case.rig.reset({"b1": Pose.from_xyz_rpy((x, y, z), (0, 0, 0.0))})
    binding = bind_by_name(case.program, case.rig.landmarks(),
                           {f"pos{goal.lower()}": f"pos{goal2.lower()}",
                            f"pos{start.lower()}": f"pos{start2.lower()}"})
    assert binding["pos2"].name == f"pos{start2.lower()}"
    result = case.rig.run(case.program, binding)
    assert result.done, result.status
    assert_on_position(case.rig, case.scene, kind, goal2)


def test_unreachable_keyframe_fails_and_nothing_moves(taught):
    case = taught("suction-base")
    case.rig.reset()
    far = Landmark(name="posfar", type="position", pose=Pose(xyz=(1.5, -0.2, 0.78)),
                   dims=(0.05, 0.05, 0.001))
    binding = {**taught_binding(case.program), "pos1": far}
    q_before = case.rig.arm_positions("right")
    result = case.rig.run(case.program, binding, settle=1.0)
    assert result.status == (
        "failed: keyframe 4 relative to posfar: no IK solution within joint limits"
    )
    assert np.max(np.abs(case.rig.arm_positions("right") - q_before)) < 0.01


@pytest.fixture(scope="module")
def empty_demo(station_defaults):
    return Demonstration(scene_with(station_defaults, []))


def test_jog_steps_move_by_the_commanded_amount(empty_demo):
    demo = empty_demo
    demo.start_demo("left")
    demo.move_to(tool_down((0.66, 0.1, 0.95), np.pi / 2))
    steps = [("x", 0.01), ("x", 0.01), ("y", -0.02), ("z", 0.015), ("z", -0.01),
             ("x", -0.01), ("y", 0.01), ("yaw", 0.1), ("pitch", 0.08), ("yaw", -0.05)]
    for axis, step in steps:
        before = demo.gripper_pose()
        demo.jog(axis, step)
        after = demo.gripper_pose()
        moved = np.subtract(after.xyz, before.xyz)
        expected = np.zeros(3)
        if axis in "xyz":
            expected["xyz".index(axis)] = step
        assert np.linalg.norm(moved - expected) < 0.002, (axis, step, moved)
        R = after.rotation() @ before.rotation().T
        turned = np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1))
        assert turned == pytest.approx(abs(step) if axis in ("yaw", "pitch") else 0.0, abs=0.01)
    program = demo.stop_demo()
    assert program.steps == ()


def test_drag_moves_relaxed_hand_and_save_pose_records_it(empty_demo):
    demo = empty_demo
    demo.start_demo("left")
    demo.move_to(tool_down((0.66, 0.1, 0.95), np.pi / 2))
    demo.relax()
    start = demo.gripper_pose()
    demo.push((0.0, 0.0, 15.0), seconds=0.4, settle=0.5)
    left_at = demo.gripper_pose()
    assert np.linalg.norm(np.subtract(left_at.xyz, start.xyz)) > 0.03
    demo.advance(1.0)  # relaxed: it stays where it was left
    assert np.linalg.norm(np.subtract(demo.gripper_pose().xyz, left_at.xyz)) < 0.005
    index = demo.save_pose()
    program = demo.stop_demo()
    saved = program.taught_world_pose(index)
    assert np.linalg.norm(np.subtract(saved.xyz, demo.gripper_pose("left").xyz)) < 0.002
    assert program.steps[index].anchor in {r.name for r in program.roles} | {"torso"}


def test_teach_and_replay_on_perceived_landmarks_and_stack(station_defaults):
    """Landmarks from perception's head-camera frame instead of the ground truth; the
    taught move replayed onto another block stacks on it."""
    d = station_defaults
    scene = scene_with(d, [("cube1", "cube", *xy_of(d, "A"), 0.0),
                           ("base1", "base", *xy_of(d, "B"), 0.0),
                           ("roof1", "roof", *xy_of(d, "C"), 0.0)])
    demo = Demonstration(scene, perceive="camera")
    program = teach_pick_and_place(demo, "left", "roof1", position_landmark(scene, "M"))
    assert program.role("obj1").taught_on == "roof1"
    rig = ReplayRig(scene)
    binding = bind_by_name(program, rig.camera_landmarks())
    assert set(binding) == {r.name for r in program.roles}
    result = rig.run(program, binding)
    assert result.done, result.status
    roof = next(lm for lm in rig.landmarks() if lm.name == "roof1")
    expected = (*xy_of(scene, "M"), table_top_z(scene) + OBJECT_DIMS["roof"][2] / 2)
    assert np.linalg.norm(np.subtract(roof.pose.xyz, expected)) < 0.015

    # Stacking: the goal taught as a position, bound to a perceived block, is raised by it.
    rig.reset()
    seen = rig.camera_landmarks()
    base = next(lm for lm in seen if lm.type == "base")
    result = rig.run(program, bind_by_name(program, seen, {"posm": base.name}))
    assert result.done, result.status
    roof = next(lm for lm in rig.landmarks() if lm.name == "roof1")
    on_base = (*xy_of(scene, "B"), table_top_z(scene) + OBJECT_DIMS["base"][2]
               + OBJECT_DIMS["roof"][2] / 2)
    assert np.linalg.norm(np.subtract(roof.pose.xyz, on_base)) < 0.015
    assert angle_to_upright_yaw(roof.pose, 0.0) < 10.0
