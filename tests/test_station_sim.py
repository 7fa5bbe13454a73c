"""The station simulates: scenes settle, arms hold and relax, the camera sees true depth."""

import numpy as np
import pytest
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce

from iropro_drake.station.drivers import ArmMode
from iropro_drake.station.ik import tool_down_rotation
from iropro_drake.station.scenario import (
    camera_intrinsics,
    camera_pose,
    load_scenario,
    object_poses,
    position_xy,
    scene_files,
    table_top_z,
)
from iropro_drake.station.scripted import StationRunner
from iropro_drake.station.station import make_station


@pytest.mark.parametrize("path", scene_files(), ids=lambda p: p.stem)
def test_every_scene_simulates_half_a_second_and_settles(path):
    scenario = load_scenario(path)
    runner = StationRunner(scenario)
    runner.wait(0.5)
    assert runner.time == pytest.approx(0.5)
    for obj in object_poses(scenario):
        moved = np.linalg.norm(runner.object_pose(obj.name)[:3, 3] - obj.X_WO[:3, 3])
        assert moved < 0.002, obj.name


@pytest.fixture(scope="module")
def task8():
    return load_scenario(next(p for p in scene_files() if p.stem == "task8"))


def test_both_arms_hold_working_poses_for_five_seconds(task8):
    """Each arm reaches out over the table (IK) and holds there under gravity."""
    runner = StationRunner(task8)
    top = table_top_z(task8)
    reach_out = {"left": [0.6, 0.15, top + 0.2], "right": [0.6, -0.2, top + 0.25]}
    targets = {}
    for side, p_WG in reach_out.items():
        targets[side] = runner.ik.solve(
            side, RigidTransform(tool_down_rotation(0.0), p_WG), task8.initial_arm_positions[side]
        )
        runner.move(side, targets[side], 1.0)
    runner.wait(0.5)
    worst = dict.fromkeys(targets, 0.0)

    def watch(r):
        for side, q in targets.items():
            worst[side] = max(worst[side], float(np.max(np.abs(r.arm_q(side) - q))))

    runner.on_tick = watch
    runner.wait(5.0)
    assert max(worst.values()) < 0.01, worst


def test_relaxed_arm_moves_under_a_push_and_stays_where_left(task8):
    runner = StationRunner(task8)
    runner.set_mode("left", ArmMode.RELAXED)
    runner.wait(0.3)
    q_before = runner.arm_q("left").copy()
    wrist = runner.plant.GetBodyByName("left_wrist")
    push = ExternallyAppliedSpatialForce()
    push.body_index = wrist.index()
    push.F_Bq_W = SpatialForce(tau=[0, 0, 0], f=[0, 0, 25.0])
    port = runner.station.GetInputPort("applied_spatial_force")
    port.FixValue(runner.context, [push])
    runner.wait(0.6)
    port.FixValue(runner.context, [])
    runner.wait(0.7)
    q_left = runner.arm_q("left").copy()
    assert np.max(np.abs(q_left - q_before)) > 0.1  # the push moved it
    runner.wait(3.0)
    assert np.max(np.abs(runner.arm_q("left") - q_left)) < 0.02


def _depth_along_pixel_ray(X_WC, K, u, v, plane_z):
    ray_C = np.array([(u - K.cx) / K.fx, (v - K.cy) / K.fy, 1.0])
    ray_W = X_WC[:3, :3] @ ray_C
    return (plane_z - X_WC[2, 3]) / ray_W[2]  # camera-z depth, since ray_C[2] == 1


def _pixel_of(X_WC, K, p_W):
    p_C = np.linalg.inv(X_WC) @ np.append(p_W, 1.0)
    return (int(round(K.fx * p_C[0] / p_C[2] + K.cx)), int(round(K.fy * p_C[1] / p_C[2] + K.cy)))


def test_camera_depth_matches_table_and_block_top(task8):
    runner = StationRunner(task8)
    depth = runner.station.GetOutputPort("camera.depth_image").Eval(runner.context).data[:, :, 0]
    X_WC = camera_pose(task8)
    np.testing.assert_allclose(
        runner.station.GetOutputPort("camera.X_WC").Eval(runner.context).GetAsMatrix4(),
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
    rgb = runner.station.GetOutputPort("camera.rgb_image").Eval(runner.context).data
    label = runner.station.GetOutputPort("camera.label_image").Eval(runner.context).data
    u, v = _pixel_of(X_WC, K, cube_top)
    cube_body = runner.plant.GetBodyByName("cube", runner.plant.GetModelInstanceByName(cube.name))
    assert label[v, u, 0] == int(cube_body.index())
    assert rgb.shape == (480, 640, 4)


def test_meshcat_station_on_localhost_has_the_mouse_spring(task8):
    from pydrake.geometry import Meshcat, MeshcatParams

    meshcat = Meshcat(MeshcatParams(host="localhost"))
    station = make_station(scenario=task8, meshcat=meshcat)
    names = {system.get_name() for system in station.GetSystems()}
    assert "meshcat_mouse_spring" in names
    assert not station.HasInputPort("applied_spatial_force")  # the spring drives it
    assert meshcat.web_url().startswith("http://localhost:")
    headless = make_station(scenario=task8)
    assert headless.HasInputPort("applied_spatial_force")
    assert not any(s.get_name().startswith("meshcat") for s in headless.GetSystems())


def test_camera_sees_the_roof_ridge(task8):
    """Depth over the ROOF follows its two slopes: a ridged, not a flat, top."""
    runner = StationRunner(task8)
    depth = runner.station.GetOutputPort("camera.depth_image").Eval(runner.context).data[:, :, 0]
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
