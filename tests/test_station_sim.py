"""The station simulates: scenes settle, arms hold and relax, the camera sees true depth."""

import numpy as np
import pytest
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from station_rig import Rig

from iropro_drake.station.drivers import ArmMode
from iropro_drake.station.kinematics import to_pose, tool_down_rotation
from iropro_drake.station.scenario import (
    camera_intrinsics,
    camera_pose,
    load_scenario,
    object_poses,
    position_xy,
    scene_files,
    table_top_z,
)
from iropro_drake.station.station import MOUSE_STIFFNESS, make_station


@pytest.mark.parametrize("path", scene_files(), ids=lambda p: p.stem)
def test_every_scene_simulates_half_a_second_and_settles(path):
    scenario = load_scenario(path)
    rig = Rig(scenario)
    rig.wait(0.5)
    assert rig.time == pytest.approx(0.5)
    for obj in object_poses(scenario):
        moved = np.linalg.norm(rig.object_pose(obj.name)[:3, 3] - obj.X_WO[:3, 3])
        assert moved < 0.002, obj.name


@pytest.fixture(scope="module")
def task8():
    return load_scenario(next(p for p in scene_files() if p.stem == "task8"))


def test_both_arms_hold_working_poses_for_five_seconds(task8):
    """Each arm reaches out over the table (IK) and holds there under gravity."""
    rig = Rig(task8)
    top = table_top_z(task8)
    reach_out = {"left": [0.6, 0.15, top + 0.2], "right": [0.6, -0.2, top + 0.25]}
    targets = {}
    for side, p_WG in reach_out.items():
        targets[side] = rig.kinematics(side).solve(
            to_pose(RigidTransform(tool_down_rotation(0.0), p_WG)),
            task8.initial_arm_positions[side],
        ).q
        rig.move_joints(side, targets[side], 1.0)
    rig.wait(0.5)
    worst = dict.fromkeys(targets, 0.0)

    def watch():
        for side, q in targets.items():
            worst[side] = max(worst[side], float(np.max(np.abs(rig.arm_q(side) - q))))

    rig.wait(5.0, watch=watch)
    assert max(worst.values()) < 0.01, worst


# A 0.03 rad step on s0 and e0 (the pair whose inertias couple; ~4 cm at the tool).
HOLD_STEP = np.array([0.03, 0.0, 0.03, 0.0, 0.0, 0.0, 0.0])
STILL_SPEED = 0.002  # m/s at the tool
STILL_AFTER = 0.8  # s after the step (the old 25/10 Nms/rad gains rang for > 1.5 s)


@pytest.fixture(scope="module")
def hold_step(task8):
    """Both arms held, then their HOLD targets stepped by HOLD_STEP; samples every 10 ms
    for 1.5 s: time, tool speed and position, joint positions, largest |actuation|."""
    rig = Rig(task8)
    rig.wait(0.2)
    plant, plant_context = rig.plant, rig.plant_context
    sides = ("left", "right")
    start = {side: rig.tool_pose(side)[:3, 3].copy() for side in sides}
    target = {}
    for side in sides:
        target[side] = np.array(task8.initial_arm_positions[side]) + HOLD_STEP
        rig.fix(f"{side}_arm.position", target[side])
    t0 = rig.time
    samples = {side: [] for side in sides}
    while rig.time < t0 + 1.5 - 1e-9:
        rig.simulator.AdvanceTo(rig.time + 0.01)
        for side in sides:
            tool = plant.GetFrameByName(f"{side}_gripper")
            instance = plant.GetModelInstanceByName(f"{side}_arm")
            u = plant.get_net_actuation_output_port(instance).Eval(plant_context)
            samples[side].append(
                (
                    rig.time - t0,
                    np.linalg.norm(tool.CalcSpatialVelocityInWorld(plant_context).translational()),
                    rig.tool_pose(side)[:3, 3].copy(),
                    rig.arm_q(side).copy(),
                    np.abs(u),
                )
            )
    return plant, start, target, samples


@pytest.mark.parametrize("side", ["left", "right"])
def test_held_arm_settles_after_a_small_step_without_ringing(hold_step, side):
    plant, start, target, samples = hold_step
    t, speed, p, q, u = (np.array(column) for column in zip(*samples[side], strict=True))
    final = p[-1]
    assert np.linalg.norm(final - start[side]) > 0.03  # the step moved the tool
    assert speed.max() > 0.1
    assert np.all(speed[t >= STILL_AFTER] < STILL_SPEED), speed[t >= STILL_AFTER].max()
    # No overshoot: the tool never passes its final position along the step (old: 18 mm),
    # and s0 / e0 never pass their targets (old: 13 mrad).
    direction = (final - start[side]) / np.linalg.norm(final - start[side])
    assert np.max((p - final) @ direction) < 0.0015
    assert np.max(q[:, [0, 2]] - target[side][[0, 2]]) < 0.002
    np.testing.assert_allclose(q[-1], target[side], atol=1e-3)
    # The PD stays inside the effort limits (unsaturated, so its damping acts).
    instance = plant.GetModelInstanceByName(f"{side}_arm")
    limits = [
        plant.get_joint_actuator(i).effort_limit() for i in plant.GetJointActuatorIndices(instance)
    ]
    assert np.all(u.max(axis=0) < np.array(limits)), u.max(axis=0)


def test_relaxed_arm_moves_under_a_push_and_stays_where_left(task8):
    rig = Rig(task8)
    rig.fix("left_arm.mode", [float(ArmMode.RELAXED)])
    rig.wait(0.3)
    q_before = rig.arm_q("left").copy()
    wrist = rig.plant.GetBodyByName("left_wrist")
    push = ExternallyAppliedSpatialForce()
    push.body_index = wrist.index()
    push.F_Bq_W = SpatialForce(tau=[0, 0, 0], f=[0, 0, 25.0])
    port = rig.station.GetInputPort("applied_spatial_force")
    port.FixValue(rig.context, [push])
    rig.wait(0.6)
    port.FixValue(rig.context, [])
    rig.wait(0.7)
    q_left = rig.arm_q("left").copy()
    assert np.max(np.abs(q_left - q_before)) > 0.1  # the push moved it
    rig.wait(3.0)
    assert np.max(np.abs(rig.arm_q("left") - q_left)) < 0.02


def test_a_ctrl_drag_moves_the_relaxed_arm_as_far_as_the_mouse(task8):
    """Issue 18: Meshcat's mouse spring at the station's stiffness takes the relaxed
    arm's hand 9 of 10 cm in half a second (Drake's default, with the relaxed arm's full
    damping, moved it 13 %); let go, it stays."""
    rig = Rig(task8)
    rig.fix("right_arm.mode", [float(ArmMode.RELAXED)])
    rig.wait(0.2)
    start, end = rig.mouse_drag("right_hand", [0.0, 0.1, 0.0], 0.5, MOUSE_STIFFNESS)
    assert (end - start)[1] > 0.09 and np.linalg.norm(end - start - [0, 0.1, 0]) < 0.015
    q_let_go = rig.arm_q("right").copy()
    rig.wait(0.5)
    assert np.max(np.abs(rig.arm_q("right") - q_let_go)) < 0.01


def _depth_along_pixel_ray(X_WC, K, u, v, plane_z):
    ray_C = np.array([(u - K.cx) / K.fx, (v - K.cy) / K.fy, 1.0])
    ray_W = X_WC[:3, :3] @ ray_C
    return (plane_z - X_WC[2, 3]) / ray_W[2]  # camera-z depth, since ray_C[2] == 1


def _pixel_of(X_WC, K, p_W):
    p_C = np.linalg.inv(X_WC) @ np.append(p_W, 1.0)
    return (int(round(K.fx * p_C[0] / p_C[2] + K.cx)), int(round(K.fy * p_C[1] / p_C[2] + K.cy)))


def test_camera_depth_matches_table_and_block_top(task8):
    rig = Rig(task8)
    depth = rig.output_image("camera.depth_image")[:, :, 0]
    X_WC = camera_pose(task8)
    np.testing.assert_allclose(
        rig.station.GetOutputPort("camera.X_WC").Eval(rig.context).GetAsMatrix4(),
        X_WC,
        atol=1e-9,
    )
    K = camera_intrinsics(task8)
    top = table_top_z(task8)
    free = np.array([*(position_xy(task8, "M") + [0.0, 0.12]), top])
    cube = next(o for o in object_poses(task8) if o.type == "cube")
    cube_top = cube.X_WO[:3, 3] + [0, 0, cube.dims[2] / 2]
    for point in (free, cube_top):
        u, v = _pixel_of(X_WC, K, point)
        assert 0 <= u < K.width and 0 <= v < K.height
        expected = _depth_along_pixel_ray(X_WC, K, u, v, point[2])
        assert abs(depth[v, u] - expected) < 0.01, (point, depth[v, u], expected)
    rgb = rig.output_image("camera.rgb_image")
    label = rig.output_image("camera.label_image")
    u, v = _pixel_of(X_WC, K, cube_top)
    cube_body = rig.body(cube.name)
    assert label[v, u, 0] == int(cube_body.index())
    assert rgb.shape == (480, 640, 4)


def test_meshcat_station_on_localhost_has_the_mouse_spring(task8):
    from pydrake.geometry import Meshcat, MeshcatParams

    meshcat = Meshcat(MeshcatParams(host="localhost"))
    station = make_station(scenario=task8, meshcat=meshcat)
    names = {system.get_name() for system in station.GetSystems()}
    assert "meshcat_mouse_spring" in names
    # the page's 3D view gets the illustration only, at 32 Hz (a slow page keeps up)
    assert {n for n in names if n.startswith("meshcat_visualizer")} == {
        "meshcat_visualizer(illustration)"
    }
    assert task8.visualization.publish_period == pytest.approx(1 / 32)
    assert not station.HasInputPort("applied_spatial_force")  # the spring drives it
    assert meshcat.web_url().startswith("http://localhost:")
    headless = make_station(scenario=task8)
    assert headless.HasInputPort("applied_spatial_force")
    assert not any(s.get_name().startswith("meshcat") for s in headless.GetSystems())


def test_camera_sees_the_roof_ridge(task8):
    """Depth over the ROOF follows its two slopes: a ridged, not a flat, top."""
    rig = Rig(task8)
    depth = rig.output_image("camera.depth_image")[:, :, 0]
    X_WC, K = camera_pose(task8), camera_intrinsics(task8)
    roof = next(o for o in object_poses(task8) if o.type == "roof")
    X_OW = np.linalg.inv(roof.X_WO)
    heights = []
    for x in (-0.012, -0.006, 0.0, 0.006, 0.012):
        u, v = _pixel_of(X_WC, K, (roof.X_WO @ [x, 0.0, 0.02, 1.0])[:3])
        ray = np.array([(u - K.cx) / K.fx, (v - K.cy) / K.fy, 1.0]) * depth[v, u]
        p_O = (X_OW @ X_WC @ np.append(ray, 1.0))[:3]
        slope_z = 0.025 - 0.02 * abs(p_O[0]) / 0.02  # ridge at +0.025, eaves at +0.005
        assert abs(p_O[2] - slope_z) < 0.004, (x, p_O)
        heights.append(p_O[2])
    assert heights[2] - min(heights[0], heights[-1]) > 0.008
