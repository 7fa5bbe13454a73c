"""The workcell's one diagram: station -> perception -> supervisor -> trajectory sources.

``make_workcell_diagram`` builds it as a list of steps (as Drake's hardware_sim does).
Exported input: ``request`` (the supervisor's). Everything else is connected inside.
"""

from __future__ import annotations

from collections.abc import Mapping

from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Demultiplexer

from iropro_drake.camera.scene import perception_for
from iropro_drake.perception.sensor import KinectModel
from iropro_drake.perception.sensor_system import DepthSensorNoise
from iropro_drake.perception.system import PerceptionSystem
from iropro_drake.station.kinematics import ArmKinematics
from iropro_drake.station.station import make_station
from iropro_drake.teaching.source import KeyframeTrajectorySource
from iropro_drake.workcell.supervisor import TaskSupervisor

GRIPPER_PORT = {"claw": "claw.command", "suction": "suction.command"}
HOLDING_PORT = {"claw": "claw.holding", "suction": "suction.holding"}
SENSOR_NOISE = "depth_sensor_noise"


def make_workcell_diagram(*, scenario, stocked, supervisor: TaskSupervisor,
                          kinematics: Mapping[str, ArmKinematics], meshcat=None,
                          sensor: KinectModel | None = None):
    """The diagram for ``stocked`` (the scenario with the whole block inventory), the
    perception set up for ``scenario``'s camera and positions, and ``supervisor``;
    with a ``sensor`` model, the perception sees the camera's depth through it."""
    builder = DiagramBuilder()
    station = builder.AddNamedSystem("station", make_station(
        scenario=stocked, meshcat=meshcat, mouse_dragging=meshcat is not None))
    builder.AddNamedSystem("supervisor", supervisor)
    _add_perception(builder, station, scenario, supervisor, sensor)
    for arm in supervisor.arms:
        _add_trajectory_source(builder, station, supervisor, arm, kinematics[arm])
    builder.ExportInput(supervisor.GetInputPort("request"), "request")
    diagram = builder.Build()
    diagram.set_name("workcell")
    return diagram


def _add_perception(builder, station, scenario, supervisor, sensor) -> None:
    seen = perception_for(scenario)
    perception = builder.AddNamedSystem("perception", PerceptionSystem(seen))
    depth = station.GetOutputPort("camera.depth_image")
    if sensor is not None:
        K = seen.intrinsics
        noise = builder.AddNamedSystem(SENSOR_NOISE, DepthSensorNoise(sensor, K.width, K.height))
        builder.Connect(depth, noise.GetInputPort("depth_image"))
        depth = noise.GetOutputPort("depth_image")
    builder.Connect(depth, perception.GetInputPort("depth_image"))
    builder.Connect(station.GetOutputPort("camera.X_WC"), perception.GetInputPort("X_WC"))
    builder.Connect(perception.GetOutputPort("world_state"),
                    supervisor.GetInputPort("world_state"))
    # What the supervisor believes names the blocks the camera sees again.
    builder.Connect(supervisor.GetOutputPort("mental_model"),
                    perception.GetInputPort("previous"))


def _add_trajectory_source(builder, station, supervisor, arm: str, kinematics) -> None:
    gripper = kinematics.gripper
    source = builder.AddNamedSystem(
        f"{arm}_keyframes", KeyframeTrajectorySource(kinematics, gripper=gripper))
    joints = len(kinematics.q_indices)
    split = builder.AddNamedSystem(f"{arm}_desired_split", Demultiplexer([joints, joints]))
    builder.Connect(station.GetOutputPort(f"{arm}_arm.state_measured"),
                    source.GetInputPort("arm.state_measured"))
    builder.Connect(supervisor.GetOutputPort(f"{arm}.mode"), source.GetInputPort("arm.mode"))
    builder.Connect(supervisor.GetOutputPort(f"{arm}.mode"),
                    station.GetInputPort(f"{arm}_arm.mode"))
    builder.Connect(supervisor.GetOutputPort(f"{arm}.command"), source.GetInputPort("command"))
    builder.Connect(source.GetOutputPort("status"), supervisor.GetInputPort(f"{arm}.status"))
    builder.Connect(source.GetOutputPort("arm.desired_state"), split.get_input_port())
    builder.Connect(split.get_output_port(0), station.GetInputPort(f"{arm}_arm.position"))
    builder.Connect(source.GetOutputPort("gripper.command"),
                    station.GetInputPort(GRIPPER_PORT[gripper]))
    builder.Connect(station.GetOutputPort(HOLDING_PORT[gripper]),
                    source.GetInputPort("gripper.holding"))
    builder.Connect(station.GetOutputPort(f"{gripper}.lifted_mass"),
                    source.GetInputPort("gripper.lifted_mass"))
