"""Driver logic and LeafSystems alone (CreateDefaultContext -> FixValue -> Eval)."""

import numpy as np
import pytest
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant

from iropro_drake.knowledge.blocks import block_model
from iropro_drake.paths import MODELS_DIR
from iropro_drake.station import drivers as d
from iropro_drake.station.scenario import load_scenario, scene_files


def test_arm_mode_values():
    assert not d.arm_is_relaxed(float(d.ArmMode.HOLD))
    assert d.arm_is_relaxed(float(d.ArmMode.RELAXED))
    assert d.arm_is_relaxed(0.9) and not d.arm_is_relaxed(0.2)


def test_claw_targets_and_opening_invert_each_other_within_travel():
    for opening in (0.035, 0.05, 0.066, 0.0766):
        q = d.claw_finger_targets(opening)
        assert d.claw_opening([*q, 0, 0])[0] == pytest.approx(opening)
    np.testing.assert_array_equal(d.claw_finger_targets(0.0), [0, 0])
    np.testing.assert_array_equal(d.claw_finger_targets(1.0), [0.0208, 0.0208])


def test_claw_driver_alone():
    driver = d.ClawDriver()
    context = driver.CreateDefaultContext()
    driver.GetInputPort("command").FixValue(context, [0.055])
    driver.GetInputPort("finger_state").FixValue(context, [0.01, 0.005, 0.1, 0.0])
    np.testing.assert_allclose(
        driver.GetOutputPort("desired_state").Eval(context), [0.01, 0.01, 0, 0]
    )
    np.testing.assert_allclose(driver.GetOutputPort("state_measured").Eval(context), [0.05, 0.1])


CUBE = block_model("cube")
HALF_CUBE = tuple(v / 2 for v in CUBE.dims)
DOWN = np.array([0.0, 0.0, -1.0])
LOW, HIGH = d.SUCTION_SEAL_BAND
EDGE = 0.0005  # m: "just inside" / "just outside" a band edge or the top's outline


def _tilted(degrees: float) -> np.ndarray:
    """The cup's axis tilted from straight down by ``degrees`` about x."""
    return RotationMatrix.MakeXRotation(np.radians(degrees)).matrix() @ DOWN


LIMIT_DEG = np.degrees(d.SUCTION_MAX_TILT)


@pytest.mark.parametrize(
    ("tip", "axis", "seals"),
    [
        ((0.01, -0.02, 0.025), DOWN, True),  # touching the top
        ((0.0, 0.0, 0.022), DOWN, True),  # pressed 3 mm into it
        ((0.0, 0.0, 0.055), DOWN, False),  # 3 cm above
        ((0.04, 0.0, 0.025), DOWN, False),  # beside the top
        ((0.0, 0.0, 0.025), _tilted(45), False),  # tilted 45 degrees
        ((0.0, 0.0, -0.025), -DOWN, False),  # under the bottom, pointing up
        # The edges: the seal band, the tilt limit, the top's outline.
        ((0.0, 0.0, 0.025 + HIGH - EDGE), DOWN, True),
        ((0.0, 0.0, 0.025 + HIGH + EDGE), DOWN, False),
        ((0.0, 0.0, 0.025 + LOW + EDGE), DOWN, True),
        ((0.0, 0.0, 0.025 + LOW - EDGE), DOWN, False),
        ((0.0, 0.0, 0.025), _tilted(LIMIT_DEG - 1), True),
        ((0.0, 0.0, 0.025), _tilted(LIMIT_DEG + 1), False),
        ((0.033 - EDGE, 0.033 - EDGE, 0.025), DOWN, True),
        ((0.033 + EDGE, 0.0, 0.025), DOWN, False),
    ],
)
def test_suction_seals_only_on_a_touched_top(tip, axis, seals):
    X_WO = RigidTransform(RotationMatrix.MakeZRotation(0.4), [0.5, 0.1, 0.8]).GetAsMatrix4()
    p_WT = X_WO[:3, :3] @ tip + X_WO[:3, 3]
    point = d.suction_seal_point(X_WO, CUBE.top, p_WT, X_WO[:3, :3] @ axis)
    assert (point is not None) == seals
    if seals:
        np.testing.assert_allclose(point, [tip[0], tip[1], HALF_CUBE[2]])


@pytest.fixture(scope="module")
def cup_and_cube():
    """A free suction cup and a free cube, no gravity needed: kinematics only."""
    plant = MultibodyPlant(0.0)
    parser = Parser(plant)
    parser.AddModels(str(MODELS_DIR / "baxter" / "suction.sdf"))
    parser.AddModels(str(MODELS_DIR / "blocks" / "cube.sdf"))
    plant.Finalize()
    cup, cube = plant.GetBodyByName("right_suction_cup"), plant.GetBodyByName("cube")
    target = d.SuctionTarget(body_index=int(cube.index()), top=CUBE.top)
    driver = d.SuctionDriver(plant, plant.GetFrameByName("right_gripper"), [target])
    return plant, cup, cube, driver


def _state(plant, cup, cube, cup_height):
    context = plant.CreateDefaultContext()
    plant.SetFreeBodyPose(context, cube, RigidTransform([0.6, 0.0, 0.8]))
    face_z = 0.8 + HALF_CUBE[2] + cup_height
    X_WCup = RigidTransform(RotationMatrix.MakeXRotation(np.pi), [0.6, 0.0, face_z + 0.08])
    plant.SetFreeBodyPose(context, cup, X_WCup)
    return plant.GetPositionsAndVelocities(context)


@pytest.mark.parametrize(("cup_height", "holds"), [(0.001, True), (0.03, False)])
def test_suction_driver_alone(cup_and_cube, cup_height, holds):
    plant, cup, cube, driver = cup_and_cube
    context = driver.CreateDefaultContext()
    driver.GetInputPort("plant_state").FixValue(context, _state(plant, cup, cube, cup_height))
    driver.GetInputPort("command").FixValue(context, [1.0])
    context.SetDiscreteState(driver.EvalUniquePeriodicDiscreteUpdate(context).value())
    assert driver.GetOutputPort("holding").Eval(context)[0] == (1.0 if holds else 0.0)
    tau = driver.GetOutputPort("generalized_force").Eval(context)
    cube_v = plant.GetVelocitiesFromArray(plant.GetModelInstanceByName("cube"), tau)
    cup_v = plant.GetVelocitiesFromArray(plant.GetModelInstanceByName("suction"), tau)
    if holds:
        assert cube_v[5] > 0  # the cube pulled up (how hard: test_station_suction)
        assert cup_v[5] == pytest.approx(-cube_v[5])  # and the cup down as hard
    else:
        assert not np.any(tau)
    driver.GetInputPort("command").FixValue(context, [0.0])
    context.SetDiscreteState(driver.EvalUniquePeriodicDiscreteUpdate(context).value())
    assert driver.GetOutputPort("holding").Eval(context)[0] == 0.0


def test_arm_driver_alone_picks_the_target_by_mode():
    driver = d.ArmDriver()
    context = driver.CreateDefaultContext()
    measured = np.linspace(-1, 1, 14)
    driver.GetInputPort("state_measured").FixValue(context, measured)
    driver.GetInputPort("position").FixValue(context, np.full(7, 0.3))
    relaxed_v = d.RELAXED_VELOCITY_KEPT * measured[7:]  # the PD damps the rest (a drag)
    for mode, q, v in (
        (d.ArmMode.HOLD, np.full(7, 0.3), np.zeros(7)),
        (d.ArmMode.RELAXED, measured[:7], relaxed_v),
    ):
        driver.GetInputPort("mode").FixValue(context, [float(mode)])
        np.testing.assert_allclose(driver.GetOutputPort("desired_state").Eval(context), [*q, *v])


def test_gravity_feedforward_holds_the_arm_still():
    """The arm's share of -tau_g, fed to its actuators, leaves its joints unaccelerated."""
    from iropro_drake.station.kinematics import kinematics_plant

    scenario = load_scenario(scene_files()[0])
    plant = kinematics_plant(scenario.directives)
    context = plant.CreateDefaultContext()
    for side in ("left", "right"):
        plant.SetPositions(
            context,
            plant.GetModelInstanceByName(f"{side}_arm"),
            np.array(scenario.initial_arm_positions[side]),
        )
    tau_g = plant.CalcGravityGeneralizedForces(context)
    for instance_name in ("left_arm", "right_arm", "claw"):
        instance = plant.GetModelInstanceByName(instance_name)
        if instance_name == "claw":
            u = np.zeros(plant.num_actuated_dofs(instance))
        else:
            joints = scenario.robot.arm(instance_name.removesuffix("_arm")).joints
            u = -d.arm_velocity_selector(plant, instance, joints) @ tau_g
            assert abs(u[1]) > 1.0  # the shoulder carries the arm
        plant.get_actuation_input_port(instance).FixValue(context, u)
    vdot = plant.EvalTimeDerivatives(context).get_generalized_velocity().CopyToVector()
    for side in ("left", "right"):
        instance = plant.GetModelInstanceByName(f"{side}_arm")
        np.testing.assert_allclose(plant.GetVelocitiesFromArray(instance, vdot), 0, atol=1e-3)
