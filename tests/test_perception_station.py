"""Perception on the station's rendered head camera: task scenes, stacks, edge cases.

Ground truth is computed from each scene's own object poses with the same predicate
code; every frame is rendered once per module.
"""

import json

import numpy as np
import pytest
from pydrake.math import RigidTransform
from pydrake.systems.sensors import ImageDepth32F

from iropro_drake.cli import main
from iropro_drake.perception.pipeline import add_depth_noise
from iropro_drake.perception.scene import (
    perception_for,
    render_frame,
    scene_truth,
    with_objects,
)
from iropro_drake.perception.system import PerceptionSystem
from iropro_drake.station.kinematics import arm_kinematics_for, to_pose, tool_down_rotation
from iropro_drake.station.scenario import (
    load_scenario,
    position_xy,
    scene_files,
    table_top_z,
)
from iropro_drake.world import Atom

SCENES = scene_files()
TASKS = [p for p in SCENES if p.stem.startswith("task")]
A, B, C, M = (0.656, -0.33), (0.76, -0.01), (0.656, 0.25), (0.656, -0.02)


def on(a, b):
    return Atom(predicate="on", args=(a, b))


def objects_of(state):
    return [lm for lm in state.landmarks if lm.type != "position"]


@pytest.fixture(scope="module")
def base_scenario():
    return load_scenario(TASKS[0])


@pytest.fixture(scope="module")
def task_frames():
    frames = {}
    for path in SCENES:
        scenario = load_scenario(path)
        frames[path.stem] = (scenario, render_frame(scenario))
    return frames


def test_there_are_eight_task_scenes():
    assert [p.stem for p in TASKS] == [f"task{k}" for k in range(1, 9)]


@pytest.mark.parametrize("noise", [False, True], ids=["clean", "noisy"])
def test_every_scene_matches_ground_truth(task_frames, noise):
    rng = np.random.default_rng(11)
    for stem, (scenario, frame) in task_frames.items():
        perception = perception_for(scenario)
        truth = scene_truth(scenario)
        depth = add_depth_noise(frame.depth, rng) if noise else frame.depth
        seen = perception.perceive(depth, frame.X_WC, previous=truth)
        assert sorted(lm.type for lm in objects_of(seen)) == sorted(lm.type for lm in truth), stem
        assert seen.atom_set() == perception.state(truth).atom_set(), stem
        for lm in objects_of(seen):
            true = next(t for t in truth if t.name == lm.name)
            assert np.allclose(lm.pose.xyz, true.pose.xyz, atol=0.006), stem
            assert np.allclose(lm.dims, true.dims, atol=0.007), stem


def test_names_without_history_follow_the_reading_order(task_frames):
    scenario, frame = task_frames["task5"]
    seen = perception_for(scenario).perceive(frame.depth, frame.X_WC)
    names = {lm.name: lm.pose.xyz[1] for lm in objects_of(seen)}
    assert sorted(names) == ["base1", "cube1", "cube2", "roof1", "roof2"]
    assert names["cube1"] > names["cube2"]  # cube1 is the one further left (+y)
    assert on("roof1", "posb") in seen.atom_set()  # B is left of M
    assert on("roof2", "base1") in seen.atom_set()


STACKS = [
    ("base1", "base", (*C, 0.0), 0.0),
    ("cube1", "cube", (*C, 0.04), 0.0),         # cube on base
    ("cube2", "cube", (*A, 0.0), 0.1),
    ("roof1", "roof", (*A, 0.05), 0.1),         # roof on cube
    ("base2", "base", (*B, 0.0), 0.0),
    ("cube3", "cube", (B[0], B[1] + 0.004, 0.04), 0.05),
    ("roof2", "roof", (B[0], B[1] + 0.004, 0.09), 0.05),  # three-high house
]


@pytest.fixture(scope="module")
def stacked(base_scenario):
    scenario = with_objects(base_scenario, STACKS)
    return scenario, render_frame(scenario)


@pytest.mark.parametrize("noise", [False, True], ids=["clean", "noisy"])
def test_stacks_give_the_on_chain(stacked, noise):
    scenario, frame = stacked
    perception = perception_for(scenario)
    truth = scene_truth(scenario)
    depth = add_depth_noise(frame.depth, np.random.default_rng(5)) if noise else frame.depth
    seen = perception.perceive(depth, frame.X_WC, previous=truth)
    names = {lm.name: lm.type for lm in objects_of(seen)}
    assert names == {lm.name: lm.type for lm in truth}
    ons = {a for a in seen.atoms if a.predicate == "on"}
    true_ons = {a for a in perception.state(truth).atoms if a.predicate == "on"}
    kinds = {lm.name: lm.type for lm in truth}
    assert sorted((kinds[a], kinds.get(b, "position")) for a, b in (x.args for x in true_ons)) == [
        ("base", "position"), ("base", "position"), ("cube", "base"), ("cube", "base"),
        ("cube", "position"), ("roof", "cube"), ("roof", "cube"),
    ]
    assert ons == true_ons
    assert seen.atom_set() == perception.state(truth).atom_set()


ROOF_ALONG_YAWS = [0.0, 0.15, np.pi]


@pytest.fixture(scope="module")
def roofs_along_bases(base_scenario):
    """Per yaw: a ROOF along a BASE (the same yaw) on M and on C; at yaw 0 the roof's
    walls are flush with the base's sides and its ridge runs along the height grid."""
    frames = {}
    for yaw in ROOF_ALONG_YAWS:
        scenario = with_objects(base_scenario, [
            ("base1", "base", (*M, 0.0), yaw), ("roof1", "roof", (*M, 0.04), yaw),
            ("base2", "base", (*C, 0.0), yaw), ("roof2", "roof", (*C, 0.04), yaw),
        ])
        frames[yaw] = (scenario, render_frame(scenario))
    return frames


@pytest.mark.parametrize("noise", [False, True], ids=["clean", "noisy"])
@pytest.mark.parametrize("yaw", ROOF_ALONG_YAWS)
def test_a_roof_along_a_base_is_a_roof_on_it(roofs_along_bases, yaw, noise):
    scenario, frame = roofs_along_bases[yaw]
    perception = perception_for(scenario)
    truth = scene_truth(scenario)
    depth = add_depth_noise(frame.depth, np.random.default_rng(9)) if noise else frame.depth
    seen = perception.perceive(depth, frame.X_WC, previous=truth)
    assert sorted(lm.type for lm in objects_of(seen)) == ["base", "base", "roof", "roof"]
    assert seen.atom_set() == perception.state(truth).atom_set()
    roofs_on = {a.args for a in seen.atoms if a.predicate == "on" and a.args[0].startswith("roof")}
    assert len(roofs_on) == 2 and all(b.startswith("base") for _, b in roofs_on)
    for lm in objects_of(seen):
        true = next(t for t in truth if t.name == lm.name)
        assert np.allclose(lm.pose.xyz, true.pose.xyz, atol=0.006)
        assert np.allclose(lm.dims, true.dims, atol=0.007)


# Stacks from the perception bench (type, xy, bottom, yaw) whose base points its long
# axis towards the camera: its far end is hidden behind the cube on it.
BASES_UNDER_CUBES = [
    [("base", (0.6609, -0.0307), 0.0, 1.9791), ("cube", (0.6587, -0.0316), 0.04, 1.8816)],
    [("base", (0.6288, 0.0693), 0.0, 1.0605), ("cube", (0.6282, 0.0664), 0.04, 1.0623)],
    [("base", (0.5896, 0.0994), 0.0, 1.299), ("cube", (0.588, 0.0997), 0.04, 1.1596)],
    [("base", (0.6532, -0.0292), 0.0, 1.9036), ("cube", (0.6547, -0.0276), 0.04, 1.8679)],
    [("base", (0.6674, -0.0206), 0.0, 2.5757), ("cube", (0.6689, -0.0226), 0.04, 2.5048),
     ("roof", (0.6669, -0.0227), 0.09, 2.4427)],
]


@pytest.fixture(scope="module")
def bases_under_cubes(base_scenario):
    frames = []
    for blocks in BASES_UNDER_CUBES:
        scenario = with_objects(base_scenario, [
            (f"{kind}1", kind, (*xy, bottom), yaw) for kind, xy, bottom, yaw in blocks
        ])
        frames.append((scenario, render_frame(scenario)))
    return frames


@pytest.mark.parametrize("noise", [False, True], ids=["clean", "noisy"])
@pytest.mark.parametrize("stack", range(len(BASES_UNDER_CUBES)))
def test_a_base_under_a_cube_pointing_at_the_camera_keeps_its_size(
    bases_under_cubes, stack, noise
):
    """The hidden far end is completed by mirroring; neither the foot of the cube's
    sides, seen level with the base's top, nor a piece of the base cut off beside the
    cube may widen it."""
    scenario, frame = bases_under_cubes[stack]
    perception = perception_for(scenario)
    truth = scene_truth(scenario)
    depth = add_depth_noise(frame.depth, np.random.default_rng(13)) if noise else frame.depth
    seen = perception.perceive(depth, frame.X_WC, previous=truth)
    assert sorted(lm.type for lm in objects_of(seen)) == sorted(lm.type for lm in truth)
    (base,) = [lm for lm in objects_of(seen) if lm.type == "base"]
    assert base.dims == pytest.approx((0.04, 0.11, 0.04), abs=0.007)
    assert seen.atom_set() == perception.state(truth).atom_set()


@pytest.fixture(scope="module")
def off_and_yawed(base_scenario):
    scenario = with_objects(base_scenario, [
        ("cube1", "cube", (C[0], C[1] - 0.08, 0.0), 0.0),  # 0.08 m from C, far from M
        ("base1", "base", (*A, 0.0), 0.6),                 # a yawed BASE on A
    ])
    return scenario, render_frame(scenario)


def test_an_object_off_every_position_is_on_none(off_and_yawed):
    scenario, frame = off_and_yawed
    seen = perception_for(scenario).perceive(frame.depth, frame.X_WC)
    cube = next(lm for lm in objects_of(seen) if lm.type == "cube")
    assert np.hypot(*np.subtract(cube.pose.xyz[:2], position_xy(scenario, "C"))) > 0.075
    assert not [a for a in seen.atoms if a.predicate == "on" and a.args[0] == cube.name]
    assert Atom(predicate="clear", args=("posc",)) in seen.atom_set()


def test_a_yawed_base_keeps_its_dims_and_type(off_and_yawed):
    scenario, frame = off_and_yawed
    seen = perception_for(scenario).perceive(frame.depth, frame.X_WC)
    (base,) = [lm for lm in objects_of(seen) if lm.type == "base"]
    assert base.dims == pytest.approx((0.04, 0.11, 0.04), abs=0.004)
    # x is the short side: the base's own x axis, yawed 0.6 rad (mod pi).
    yaw_error = np.mod(base.pose.yaw() - 0.6 + np.pi / 2, np.pi) - np.pi / 2
    assert yaw_error == pytest.approx(0, abs=0.03)
    assert on(base.name, "posa") in seen.atom_set()


def test_empty_table_has_no_objects_and_clear_positions(base_scenario):
    scenario = with_objects(base_scenario, [])
    frame = render_frame(scenario)
    seen = perception_for(scenario).perceive(frame.depth, frame.X_WC)
    assert objects_of(seen) == []
    assert {a.args[0] for a in seen.atoms if a.predicate == "clear"} == {
        "posa", "posb", "posc", "posm"
    }
    assert not [a for a in seen.atoms if a.predicate == "on"]


def test_the_arm_over_the_table_is_no_phantom_object(base_scenario):
    scenario = with_objects(base_scenario, [
        ("cube1", "cube", (*M, 0.0), 0.0), ("roof1", "roof", (*C, 0.0), 0.3),
    ])
    table_z = table_top_z(scenario)
    # claw 6 cm above the cube on M; suction cup 4 cm above the table beside A
    tool_at = {"left": [*M, table_z + 0.11], "right": [A[0], A[1] + 0.08, table_z + 0.04]}
    arms = {
        side: arm_kinematics_for(scenario, side).solve(
            to_pose(RigidTransform(tool_down_rotation(0.0), p_WG)),
            scenario.initial_arm_positions[side],
        ).q
        for side, p_WG in tool_at.items()
    }
    assert all(q is not None for q in arms.values())
    frame = render_frame(scenario, arm_positions=arms)
    seen = perception_for(scenario).perceive(frame.depth, frame.X_WC)
    assert sorted(lm.type for lm in objects_of(seen)) == ["cube", "roof"]
    truth = scene_truth(scenario)
    for lm in objects_of(seen):
        assert min(np.hypot(*np.subtract(lm.pose.xyz[:2], t.pose.xyz[:2])) for t in truth) < 0.01


def test_leaf_system_alone(task_frames):
    scenario, frame = task_frames["task8"]
    system = PerceptionSystem(perception_for(scenario))
    context = system.CreateDefaultContext()
    image = ImageDepth32F(frame.depth.shape[1], frame.depth.shape[0])
    image.mutable_data[:] = frame.depth[..., None]
    system.GetInputPort("depth_image").FixValue(context, image)
    system.GetInputPort("X_WC").FixValue(context, RigidTransform(frame.X_WC))
    landmarks = system.GetOutputPort("landmarks").Eval(context)
    truth = scene_truth(scenario)
    assert sorted((lm.name, lm.type) for lm in landmarks) == sorted(
        (lm.name, lm.type) for lm in truth
    )
    assert system.num_continuous_states() == 0 and system.num_abstract_states() == 0


def test_cli_perceive_json(capsys):
    assert main(["perceive", str(TASKS[1]), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert "(on cube1 posc)" in out["atoms"] and "(on base1 posb)" in out["atoms"]
    assert {lm["name"] for lm in out["landmarks"]} >= {"posa", "cube1", "base1"}


def test_cli_bad_scene_is_one_line_exit_2(capsys, tmp_path):
    assert main(["perceive", str(tmp_path / "missing.yaml")]) == 2
    err = capsys.readouterr().err.strip()
    assert "missing.yaml" in err and "\n" not in err
