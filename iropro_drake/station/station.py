"""The station: the scenario's robot at the table as one Drake diagram (``make_station``).

The robot (its arms, grippers and camera) is the scenario's ``robot`` section
(``diagrams/<robot>/robot.yaml``); nothing here names one. Exported ports (names are the
contract; look them up by name), ``<arm>`` for each arm's name:

Inputs
  ``<arm>_arm.position`` (n)  joint targets (the arm's ``joints``) used in HOLD.
  ``<arm>_arm.mode`` (1)  ``float(ArmMode.HOLD)`` (0) or ``float(ArmMode.RELAXED)`` (1);
      RELAXED = gravity compensation + damping only.
  ``claw.command`` (1)  (a robot with a claw) desired opening between the pads (m, in the
      claw's range); the fingers squeeze with at most their effort limit, so command 0.0
      to grasp firmly. Coupled fingers (q_1 = q_2) centre an object between them.
  ``suction.command`` (1)  (a robot with a cup) > 0.5 = vacuum on.
  ``applied_spatial_force`` (abstract list of ExternallyAppliedSpatialForce)  the plant's
      input, for tests that push the arm; only when no Meshcat mouse spring uses it.
  Every input must be connected or fixed: ``fix_default_inputs`` fixes the ones left
  unconnected to the scenario's initial pose, HOLD, the initial claw opening, vacuum off.

Outputs
  ``<arm>_arm.state_measured`` (2n)  q then v.
  ``claw.state_measured`` (2)  [opening m, opening rate m/s].
  ``claw.holding`` (1)  1.0 while the pads are stopped on something (not closed on air).
  ``suction.holding`` (1)  1.0 while the cup is sealed on an object.
  ``claw.lifted_mass``, ``suction.lifted_mass`` (1)  kg hanging from the gripper (what
    touches nothing else: ``station.load``).
  ``camera.rgb_image`` (ImageRgba8U), ``camera.depth_image`` (ImageDepth32F, metres),
  ``camera.label_image`` (cheat: ImageLabel16I, labels = plant body index),
  ``camera.X_WC`` (abstract RigidTransform of the camera frame).
  ``body_poses`` (cheat: list of RigidTransform X_WB indexed by BodyIndex).
  ``plant.state`` (full plant state, for tests).

Frames: each gripper's ``tool_frame`` (z out of the tool). Models: the scenario's, and one
instance per scene object named as the object (its body is named after its type).
The camera renders only when one of its image ports is evaluated.
"""

from __future__ import annotations

import copy

import numpy as np
from pydrake.geometry import Box
from pydrake.lcm import DrakeLcm
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import ModelDirectives, Parser, ProcessModelDirectives
from pydrake.multibody.plant import AddMultibodyPlant
from pydrake.multibody.tree import PdControllerGains
from pydrake.systems.controllers import InverseDynamics
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import MatrixGain
from pydrake.systems.sensors import ApplyCameraConfig
from pydrake.visualization import ApplyVisualizationConfig

from iropro_drake.errors import UserInputError
from iropro_drake.knowledge.blocks import BLOCKS_DIR, block_model
from iropro_drake.knowledge.grippers import ClawGeometry
from iropro_drake.paths import PACKAGE_XML
from iropro_drake.station.drivers import (
    ArmDriver,
    ArmMode,
    ClawDriver,
    SuctionDriver,
    SuctionTarget,
    arm_velocity_selector,
    claw_finger_targets,
)
from iropro_drake.station.load import CarriedMass
from iropro_drake.station.scenario import (
    POSITION_MARKER_THICKNESS,
    Scenario,
    table_top_z,
)

# Ctrl-drag in Meshcat: MeshcatMouseSpring pulls the grabbed body with m*(k*d - sqrt(k)*v),
# mass-normalized (1/s^2). Drake's default k = 100 moved a relaxed arm 13 % of a 10 cm drag
# of the hand in 0.5 s (the arm's joint damping resists); at 1000, with the relaxed arm's
# damping lowered (drivers.RELAXED_VELOCITY_KEPT), the hand follows 96 %, the claw 86 %,
# the forearm 77-88 %. Higher (4000) made a dragged block fly apart (NaN) in 1.58, whose
# spring has no cap on the displacement.
MOUSE_STIFFNESS = 1000.0

# Keeps the null LCM objects alive as long as the process (the systems borrow them).
_NULL_LCM = []


def null_lcm() -> DrakeLcm:
    """A DrakeLcm that sends nothing anywhere (``memq://null``)."""
    if not _NULL_LCM:
        _NULL_LCM.append(DrakeLcm("memq://null"))
    return _NULL_LCM[0]


def make_station(*, scenario: Scenario, meshcat=None, mouse_dragging: bool = True):
    """Builds the station diagram for ``scenario`` (see the module docstring for ports).

    With ``meshcat``, adds Meshcat visualization and, if ``mouse_dragging``, the mouse
    spring (ctrl-drag a body), which then owns the plant's applied-spatial-force input.
    """
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(scenario.plant_config, builder)
    parser = Parser(plant)
    parser.package_map().AddPackageXml(str(PACKAGE_XML))
    try:
        ProcessModelDirectives(ModelDirectives(directives=scenario.directives), plant, parser)
    except Exception as error:
        raise UserInputError(f"directives: {' '.join(str(error).split())[:300]}") from error
    _add_objects(plant, parser, scenario)
    _add_position_markers(plant, scenario)
    _set_gains_and_defaults(plant, scenario)
    plant.Finalize()

    ApplyCameraConfig(config=scenario.camera, builder=builder, lcm=null_lcm())
    sensor = builder.GetSubsystemByName(f"rgbd_sensor_{scenario.camera.name}")
    builder.ExportOutput(sensor.color_image_output_port(), "camera.rgb_image")
    builder.ExportOutput(sensor.depth_image_32F_output_port(), "camera.depth_image")
    builder.ExportOutput(sensor.label_image_output_port(), "camera.label_image")
    builder.ExportOutput(sensor.body_pose_in_world_output_port(), "camera.X_WC")

    _add_arm_drivers(builder, plant, scenario)
    for gripper in scenario.robot.grippers:
        if gripper.name == "claw":
            _add_claw_driver(builder, plant, gripper)
        else:
            _add_suction_driver(builder, plant, scenario, gripper)
    _add_load_sensors(builder, plant, scenario)

    builder.ExportOutput(plant.get_body_poses_output_port(), "body_poses")
    builder.ExportOutput(plant.get_state_output_port(), "plant.state")

    spring = False
    if meshcat is not None:
        config = copy.copy(scenario.visualization)
        config.mouse_interaction_stiffness = MOUSE_STIFFNESS if mouse_dragging else None
        ApplyVisualizationConfig(config, builder, lcm=null_lcm(), meshcat=meshcat)
        spring = mouse_dragging
    if not spring:
        builder.ExportInput(plant.get_applied_spatial_force_input_port(), "applied_spatial_force")
    diagram = builder.Build()
    diagram.set_name("station")
    return diagram


def _add_objects(plant, parser, scenario: Scenario) -> None:
    for obj in scenario.objects:
        model_file = BLOCKS_DIR / f"{obj.type}.sdf"
        (instance,) = parser.AddModels(str(model_file))
        plant.RenameModelInstance(instance, obj.name)
        body = plant.GetBodyByName(obj.type, instance)
        plant.SetDefaultFloatingBaseBodyPose(body, obj.X_WO.GetDeterministicValue())


def _add_position_markers(plant, scenario: Scenario) -> None:
    """Thin coloured squares (visual only) on the table top for the positions."""
    z = table_top_z(scenario) + POSITION_MARKER_THICKNESS / 2
    for pos in scenario.positions:
        plant.RegisterVisualGeometry(
            plant.world_body(),
            RigidTransform([pos.xy[0], pos.xy[1], z]),
            Box(pos.size, pos.size, POSITION_MARKER_THICKNESS),
            f"position_{pos.name}",
            np.asarray(pos.rgba, dtype=float),
        )


def claw_geometry(gripper) -> ClawGeometry:
    """A claw ``Gripper``'s pads as knowledge sees them."""
    return ClawGeometry(gripper.closed_opening, gripper.finger_travel)


def _set_gains_and_defaults(plant, scenario: Scenario) -> None:
    for arm in scenario.robot.arms:
        instance = plant.GetModelInstanceByName(arm.model)
        q0 = scenario.initial_arm_positions.get(arm.name, [0.0] * len(arm.joints))
        for name, kp, kd, q in zip(arm.joints, arm.kp, arm.kd, q0, strict=True):
            plant.GetJointByName(name, instance).set_default_angle(q)
            actuator = plant.GetJointActuatorByName(f"{name}_motor", instance)
            actuator.set_controller_gains(PdControllerGains(p=kp, d=kd))
    for gripper in scenario.robot.grippers:
        if gripper.name == "claw":
            _set_finger_gains(plant, scenario, gripper)


def _set_finger_gains(plant, scenario: Scenario, gripper) -> None:
    instance = plant.GetModelInstanceByName(gripper.model)
    q_finger = claw_finger_targets(scenario.initial_claw_opening, claw_geometry(gripper))[0]
    fingers = [plant.GetJointByName(name, instance) for name in gripper.finger_joints]
    for joint in fingers:
        joint.set_default_translation(q_finger)
        actuator = plant.GetJointActuatorByName(joint.name(), instance)
        actuator.set_controller_gains(PdControllerGains(p=gripper.finger_kp, d=gripper.finger_kd))
    if gripper.coupled:  # one motor moving both fingers (mirrored): q_1 = q_2
        plant.AddCouplerConstraint(joint0=fingers[0], joint1=fingers[1], gear_ratio=1.0)


def _add_arm_drivers(builder, plant, scenario: Scenario) -> None:
    gravity = builder.AddNamedSystem(
        "gravity_compensation",
        InverseDynamics(plant, InverseDynamics.InverseDynamicsMode.kGravityCompensation),
    )
    builder.Connect(plant.get_state_output_port(), gravity.get_input_port_estimated_state())
    for arm in scenario.robot.arms:
        instance = plant.GetModelInstanceByName(arm.model)
        feedforward = builder.AddNamedSystem(
            f"{arm.name}_arm_gravity_feedforward",
            MatrixGain(arm_velocity_selector(plant, instance, arm.joints)),
        )
        builder.Connect(gravity.get_output_port_generalized_force(), feedforward.get_input_port())
        builder.Connect(feedforward.get_output_port(), plant.get_actuation_input_port(instance))
        driver = builder.AddNamedSystem(f"{arm.name}_arm_driver", ArmDriver(len(arm.joints)))
        builder.Connect(
            plant.get_state_output_port(instance), driver.GetInputPort("state_measured")
        )
        builder.Connect(
            driver.GetOutputPort("desired_state"), plant.get_desired_state_input_port(instance)
        )
        builder.ExportInput(driver.GetInputPort("position"), f"{arm.name}_arm.position")
        builder.ExportInput(driver.GetInputPort("mode"), f"{arm.name}_arm.mode")
        builder.ExportOutput(plant.get_state_output_port(instance),
                             f"{arm.name}_arm.state_measured")


def _add_claw_driver(builder, plant, gripper) -> None:
    claw = plant.GetModelInstanceByName(gripper.model)
    driver = builder.AddNamedSystem("claw_driver", ClawDriver(claw_geometry(gripper)))
    builder.Connect(plant.get_state_output_port(claw), driver.GetInputPort("finger_state"))
    builder.Connect(driver.GetOutputPort("desired_state"), plant.get_desired_state_input_port(claw))
    builder.ExportInput(driver.GetInputPort("command"), "claw.command")
    builder.ExportOutput(driver.GetOutputPort("state_measured"), "claw.state_measured")
    builder.ExportOutput(driver.GetOutputPort("holding"), "claw.holding")


def _add_suction_driver(builder, plant, scenario: Scenario, gripper) -> None:
    """The cup may seal on every object whose collision shape has a flat top."""
    targets = [
        SuctionTarget(
            body_index=int(
                plant.GetBodyByName(obj.type, plant.GetModelInstanceByName(obj.name)).index()
            ),
            top=block_model(obj.type).top,
        )
        for obj in scenario.objects
        if block_model(obj.type).top is not None
    ]
    cup = plant.GetFrameByName(gripper.tool_frame)
    driver = builder.AddNamedSystem("suction_driver", SuctionDriver(plant, cup, targets))
    builder.Connect(plant.get_state_output_port(), driver.GetInputPort("plant_state"))
    builder.Connect(
        driver.GetOutputPort("generalized_force"), plant.get_applied_generalized_force_input_port()
    )
    builder.ExportInput(driver.GetInputPort("command"), "suction.command")
    builder.ExportOutput(driver.GetOutputPort("holding"), "suction.holding")


def _add_load_sensors(builder, plant, scenario: Scenario) -> None:
    """``<gripper>.lifted_mass``: the mass hanging from each gripper (contact results)."""
    blocks = [plant.GetBodyByName(obj.type, plant.GetModelInstanceByName(obj.name))
              for obj in scenario.objects]
    for gripper in scenario.robot.grippers:
        sensor = builder.AddNamedSystem(f"{gripper.name}_load", CarriedMass(
            plant, plant.GetModelInstanceByName(gripper.model), blocks))
        builder.Connect(plant.get_contact_results_output_port(),
                        sensor.GetInputPort("contact_results"))
        builder.ExportOutput(sensor.GetOutputPort("mass"), f"{gripper.name}.lifted_mass")


def fix_default_inputs(station, context, scenario: Scenario) -> None:
    """Fixes every exported input that is not connected to its resting default."""
    resting = {"claw": [scenario.initial_claw_opening], "suction": [0.0]}
    defaults = {f"{g.name}.command": resting[g.name] for g in scenario.robot.grippers}
    for arm in scenario.robot.arms:
        q0 = scenario.initial_arm_positions.get(arm.name, [0.0] * len(arm.joints))
        defaults[f"{arm.name}_arm.position"] = q0
        defaults[f"{arm.name}_arm.mode"] = [float(ArmMode.HOLD)]
    for name, value in defaults.items():
        port = station.GetInputPort(name)
        if not port.HasValue(context):
            port.FixValue(context, np.asarray(value, dtype=float))
    if station.HasInputPort("applied_spatial_force"):
        port = station.GetInputPort("applied_spatial_force")
        if not port.HasValue(context):
            port.FixValue(context, [])
