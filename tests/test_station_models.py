"""The models equal Baxter's published table (issue 2); scenes and their read-outs."""

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JointActuatorIndex

from iropro_drake.errors import UserInputError
from iropro_drake.knowledge.blocks import block_dims
from iropro_drake.paths import MODELS_DIR
from iropro_drake.station import scenario as sc

PI = np.pi
# joint: origin xyz, origin rpy, lower, upper, velocity, effort (issue 2's table)
TABLE = {
    "s0": ((0.055695, 0, 0.011038), (0, 0, 0), -1.70168, 1.70168, 1.5, 50),
    "s1": ((0.069, 0, 0.27035), (-PI / 2, 0, 0), -2.147, 1.047, 1.5, 100),
    "e0": ((0.102, 0, 0), (PI / 2, 0, PI / 2), -3.05418, 3.05418, 1.5, 50),
    "e1": ((0.069, 0, 0.26242), (-PI / 2, -PI / 2, 0), -0.05, 2.618, 1.5, 50),
    "w0": ((0.10359, 0, 0), (PI / 2, 0, PI / 2), -3.059, 3.059, 4.0, 15),
    "w1": ((0.01, 0, 0.2707), (-PI / 2, -PI / 2, 0), -1.5708, 2.094, 4.0, 15),
    "w2": ((0.115975, 0, 0), (PI / 2, 0, PI / 2), -3.059, 3.059, 4.0, 15),
}
LINK_MASSES = {
    "upper_shoulder": 5.70044,
    "lower_shoulder": 3.22698,
    "upper_elbow": 4.31272,
    "lower_elbow": 2.07206,
    "upper_forearm": 2.24665,
    "lower_forearm": 1.60979,
    "wrist": 0.35093,
    "hand": 0.19125,
}
MOUNTS = {
    "left": ((0.024645, 0.219645, 0.118588), PI / 4),
    "right": ((0.024645, -0.219645, 0.118588), -PI / 4),
}


@pytest.fixture(scope="module")
def robot():
    """The robot-only plant of the shared station directives (continuous, for kinematics)."""
    from iropro_drake.station.kinematics import kinematics_plant

    scenario = sc.load_scenario(sc.scene_files()[0])
    return kinematics_plant(scenario.directives)


@pytest.mark.parametrize("side", ["left", "right"])
def test_arm_joints_match_the_table(robot, side):
    instance = robot.GetModelInstanceByName(f"{side}_arm")
    names = [
        robot.get_joint(i).name()
        for i in robot.GetJointIndices(instance)
        if robot.get_joint(i).num_positions() == 1
    ]
    assert names == [f"{side}_{j}" for j in TABLE]
    for j, (xyz, rpy, lower, upper, velocity, effort) in TABLE.items():
        joint = robot.GetJointByName(f"{side}_{j}", instance)
        assert joint.type_name() == "revolute"
        np.testing.assert_allclose(joint.revolute_axis(), [0, 0, 1])
        assert joint.position_lower_limits()[0] == pytest.approx(lower)
        assert joint.position_upper_limits()[0] == pytest.approx(upper)
        assert joint.velocity_upper_limits()[0] == pytest.approx(velocity)
        assert joint.default_damping() == pytest.approx(0.7)
        X_PF = joint.frame_on_parent().GetFixedPoseInBodyFrame()
        np.testing.assert_allclose(X_PF.translation(), xyz, atol=1e-9)
        expected = RollPitchYaw(rpy).ToRotationMatrix()
        assert X_PF.rotation().IsNearlyEqualTo(expected, 1e-8)
        actuator = robot.GetJointActuatorByName(f"{side}_{j}_motor", instance)
        assert actuator.joint().name() == joint.name()
        assert actuator.effort_limit() == pytest.approx(effort)


@pytest.mark.parametrize("side", ["left", "right"])
def test_link_masses_and_mounts_match_the_table(robot, side):
    instance = robot.GetModelInstanceByName(f"{side}_arm")
    for link, mass in LINK_MASSES.items():
        assert robot.GetBodyByName(f"{side}_{link}", instance).default_mass() == mass
    context = robot.CreateDefaultContext()
    X_WBase = robot.GetFrameByName("base").CalcPoseInWorld(context)
    X_WMount = robot.GetFrameByName(f"{side}_arm_mount", instance).CalcPoseInWorld(context)
    xyz, yaw = MOUNTS[side]
    X_BaseMount = X_WBase.inverse() @ X_WMount
    np.testing.assert_allclose(X_BaseMount.translation(), xyz, atol=1e-9)
    assert X_BaseMount.rotation().IsNearlyEqualTo(RollPitchYaw(0, 0, yaw).ToRotationMatrix(), 1e-8)
    np.testing.assert_allclose(X_WBase.translation(), [0, 0, 0.93])
    hand = robot.GetJointByName(f"{side}_hand", instance)
    np.testing.assert_allclose(
        hand.frame_on_parent().GetFixedPoseInBodyFrame().translation(), [0, 0, 0.11355]
    )


def test_claw_spans_roof_and_cube_widths():
    plant = MultibodyPlant(0.0)
    (claw,) = Parser(plant).AddModels(str(MODELS_DIR / "baxter" / "claw.sdf"))
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("left_gripper_base"))
    plant.Finalize()
    context = plant.CreateDefaultContext()

    def opening(q):
        plant.SetPositions(context, claw, [q, q])
        p_l = plant.GetBodyByName("left_gripper_l_finger").EvalPoseInWorld(context).translation()
        p_r = plant.GetBodyByName("left_gripper_r_finger").EvalPoseInWorld(context).translation()
        return p_l[1] - p_r[1]

    travel = plant.GetJointByName("left_gripper_l_finger_joint").position_upper_limits()[0]
    assert travel == pytest.approx(0.0208)
    assert opening(0.0) < block_dims("roof")[0] and opening(travel) > block_dims("cube")[0]
    for i in range(plant.num_actuators()):
        assert plant.get_joint_actuator(JointActuatorIndex(i)).effort_limit() == 20
    tip = plant.GetFrameByName("left_gripper").CalcPoseInWorld(context).translation()
    assert tip[2] == pytest.approx(0.146)


def test_every_scene_loads_with_its_objects_on_the_table():
    scenes = sc.scene_files()
    assert {p.stem for p in scenes} >= {f"task{i}" for i in range(1, 9)} | {"hanoi"}
    for path in scenes:
        scenario = sc.load_scenario(path)
        objects = sc.object_poses(scenario)
        assert objects, path
        top = sc.table_top_z(scenario)
        for obj in objects:
            bottom = obj.X_WO[2, 3] - obj.dims[2] / 2
            below = [
                o
                for o in objects
                if o is not obj and np.linalg.norm(o.X_WO[:2, 3] - obj.X_WO[:2, 3]) < 0.03
            ]
            supports = [top] + [o.X_WO[2, 3] + o.dims[2] / 2 for o in below]
            assert min(abs(bottom - s) for s in supports) < 1e-6, (path, obj.name)


def test_scenario_read_outs():
    scenario = sc.load_scenario(sc.scene_files()[0])
    assert sc.table_top_z(scenario) == pytest.approx(0.78)
    assert {p.name for p in scenario.positions} == {"A", "B", "C", "M"}
    np.testing.assert_allclose(sc.position_xy(scenario, "A"), [0.656, -0.33])
    k = sc.camera_intrinsics(scenario)
    assert (k.width, k.height) == (640, 480)
    assert 2 * np.degrees(np.arctan(k.width / 2 / k.fx)) == pytest.approx(57, abs=0.5)
    X_WC = RigidTransform(sc.camera_pose(scenario))
    np.testing.assert_allclose(X_WC.translation(), [0.189, 0.04, 0.93 + 0.775])
    optical_axis = X_WC.rotation().col(2)
    assert np.arcsin(-optical_axis[2]) == pytest.approx(0.876, abs=1e-3)
    assert optical_axis[0] > 0  # looks ahead at the table


def _objects(*lines: str) -> str:
    return "objects:\n" + "".join(f"- {line}\n" for line in lines)


# Two CUBEs 1 cm apart on the table: their footprints overlap at the same height.
OVERLAPPING = _objects(
    "{name: a, type: cube, X_WO: {translation: [0.656, -0.02, 0.805]}}",
    "{name: b, type: cube, X_WO: {translation: [0.666, -0.02, 0.805]}}",
)


@pytest.mark.parametrize(
    ("text", "field"),
    [
        ("objects: [\n", None),
        ("objectz: []\n", "objectz"),
        ("objects:\n- {name: a, type: pyramid}\n", "objects[0].type"),
        (
            "objects:\n- {name: a, type: cube, X_WO: {translation: [1, 2]}}\n",
            "objects[0].X_WO.translation",
        ),
        ("simulation_duration: soon\n", "simulation_duration"),
        (OVERLAPPING, "objects[1].X_WO"),
        ("objects:\n- {name: a, type: cube, X_WO: {translation: [3, 3, 0.805]}}\n",
         "objects[0].X_WO"),
        ("objects:\n- {name: a, type: cube, X_WO: {translation: [0.7, 0, 0.75]}}\n",
         "objects[0].X_WO"),
        (
            "directives:\n- add_model: {name: x, file: package://iropro_drake/models/no.sdf}\n",
            "directives[0].add_model.file",
        ),
    ],
)
def test_bad_scene_files_name_the_file_and_field(tmp_path, text, field):
    path = tmp_path / "scene.yaml"
    path.write_text(text)
    with pytest.raises(UserInputError) as error:
        sc.load_scenario(path)
    message = str(error.value)
    assert str(path) in message and "\n" not in message
    if field is not None:
        assert f": {field}:" in message


def test_missing_scene_file(tmp_path):
    with pytest.raises(UserInputError, match="no such scene file"):
        sc.load_scenario(tmp_path / "nope.yaml")


@pytest.mark.parametrize(
    "text",
    [
        _objects(  # stacked: a CUBE on a CUBE
            "{name: a, type: cube, X_WO: {translation: [0.656, -0.02, 0.805]}}",
            "{name: b, type: cube, X_WO: {translation: [0.656, -0.02, 0.855]}}",
        ),
        _objects(  # side by side, touching
            "{name: a, type: cube, X_WO: {translation: [0.656, -0.02, 0.805]}}",
            "{name: b, type: cube, X_WO: {translation: [0.722, -0.02, 0.805]}}",
        ),
        _objects(  # a BASE along y next to a CUBE: 0.02 + 0.033 = 0.053 apart in x
            "{name: a, type: cube, X_WO: {translation: [0.656, -0.02, 0.805]}}",
            "{name: b, type: base, X_WO: {translation: [0.710, -0.02, 0.80]}}",
        ),
        # a CUBE at the table's far corner, its centre just on the table
        _objects("{name: a, type: cube, X_WO: {translation: [1.04, 0.59, 0.805]}}"),
    ],
)
def test_possible_scenes_load(tmp_path, text):
    path = tmp_path / "scene.yaml"
    path.write_text(text)
    assert len(sc.load_scenario(path).objects) >= 1


def test_a_turned_block_overlaps_by_its_turned_footprint(tmp_path):
    """The BASE of the case above turned 90 degrees reaches 0.055 m in x: into the CUBE."""
    path = tmp_path / "scene.yaml"
    path.write_text(_objects(
        "{name: a, type: cube, X_WO: {translation: [0.656, -0.02, 0.805]}}",
        "{name: b, type: base, X_WO: {translation: [0.710, -0.02, 0.80],"
        " rotation: !Rpy {deg: [0, 0, 90]}}}",
    ))
    with pytest.raises(UserInputError, match=r"objects\[1\]\.X_WO: 'b' overlaps 'a'"):
        sc.load_scenario(path)


def test_table_extent_comes_from_the_table_model():
    table = sc.table_extent(sc.load_scenario(sc.scene_files()[0]))
    assert table.z == pytest.approx(sc.table_top_z(sc.load_scenario(sc.scene_files()[0])))
    assert table.x_range == pytest.approx((0.45, 1.05)) and table.y_range == pytest.approx(
        (-0.6, 0.6)
    )
    assert table.covers(1.04, 0.59) and not table.covers(1.06, 0.0) and not table.covers(3, 3)
