"""The station with a keyframe trajectory source on each arm, and ground-truth landmarks.

``ReplayRig`` is what runs taught programs: both arms in HOLD, each driven by its own
``KeyframeTrajectorySource`` whose gripper output drives that arm's gripper.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Demultiplexer

from iropro_drake.station.blocks import OBJECT_DIMS
from iropro_drake.station.kinematics import (
    arm_kinematics_for,
    kinematics_plant,
    to_rigid_transform,
)
from iropro_drake.station.scenario import Scenario, position_landmarks
from iropro_drake.station.station import fix_default_inputs, make_station
from iropro_drake.teaching.program import ARMS, GRIPPER_OF_ARM, Program
from iropro_drake.teaching.source import KeyframeCommand, KeyframeTrajectorySource
from iropro_drake.world import Landmark, Pose

GRIPPER_PORT = {"claw": "claw.command", "suction": "suction.command"}


def object_landmarks(plant, plant_context, scenario: Scenario) -> list[Landmark]:
    """Each scene object where it is now (cheat: the plant's ground truth)."""
    landmarks = []
    for obj in scenario.objects:
        body = plant.GetBodyByName(obj.type, plant.GetModelInstanceByName(obj.name))
        X_WO = plant.EvalBodyPoseInWorld(plant_context, body).GetAsMatrix4()
        landmarks.append(Landmark(name=obj.name, type=obj.type, pose=Pose.from_matrix(X_WO),
                                  dims=OBJECT_DIMS[obj.type]))
    return landmarks


def position_landmark(scenario: Scenario, name: str) -> Landmark:
    """``name`` is a scene position (``B``) or a landmark name (``posb``)."""
    wanted = "pos" + name.lower().removeprefix("pos")
    for landmark in position_landmarks(scenario):
        if landmark.name == wanted:
            return landmark
    raise KeyError(name)


class CameraLandmarks:
    """Landmarks from perception on one head-camera frame of a station (renders once)."""

    def __init__(self, scenario: Scenario):
        from iropro_drake.perception.scene import perception_for

        self._perception = perception_for(scenario)

    def __call__(self, station, station_context) -> list[Landmark]:
        depth = station.GetOutputPort("camera.depth_image").Eval(station_context)
        X_WC = station.GetOutputPort("camera.X_WC").Eval(station_context).GetAsMatrix4()
        objects = self._perception.landmarks(np.array(depth.data).squeeze(), X_WC)
        return [*self._perception.positions, *objects]


@dataclass(frozen=True)
class RunResult:
    status: str
    sim_seconds: float
    wall_seconds: float

    @property
    def done(self) -> bool:
        return self.status == "done"


class ReplayRig:
    """Station + one keyframe source per arm in a simulator.

    Diagram ports: inputs ``<arm>.command`` (abstract KeyframeCommand); outputs
    ``<arm>.status`` and the station's outputs under their own names.
    """

    def __init__(self, scenario: Scenario, *, meshcat=None):
        self.scenario = scenario
        builder = DiagramBuilder()
        station = builder.AddNamedSystem(
            "station", make_station(scenario=scenario, meshcat=meshcat, mouse_dragging=False)
        )
        self.sources: dict[str, KeyframeTrajectorySource] = {}
        plant = kinematics_plant(scenario.directives)  # one robot plant for both arms
        for arm in ARMS:
            gripper = GRIPPER_OF_ARM[arm]
            kinematics = arm_kinematics_for(scenario, arm, plant)
            source = builder.AddNamedSystem(
                f"{arm}_keyframes", KeyframeTrajectorySource(kinematics, gripper=gripper)
            )
            split = builder.AddNamedSystem(f"{arm}_desired_split", Demultiplexer([7, 7]))
            builder.Connect(station.GetOutputPort(f"{arm}_arm.state_measured"),
                            source.GetInputPort("arm.state_measured"))
            builder.Connect(source.GetOutputPort("arm.desired_state"), split.get_input_port())
            builder.Connect(split.get_output_port(0), station.GetInputPort(f"{arm}_arm.position"))
            builder.Connect(source.GetOutputPort("gripper.command"),
                            station.GetInputPort(GRIPPER_PORT[gripper]))
            builder.ExportInput(source.GetInputPort("command"), f"{arm}.command")
            builder.ExportOutput(source.GetOutputPort("status"), f"{arm}.status")
            self.sources[arm] = source
        for index in range(station.num_output_ports()):
            port = station.get_output_port(index)
            builder.ExportOutput(port, port.get_name())
        self.diagram = builder.Build()
        self.station = station
        self.plant = station.GetSubsystemByName("plant")
        self.simulator = Simulator(self.diagram)
        self._camera = None
        self.reset()

    # ---- state -------------------------------------------------------------------------
    def reset(self, object_poses: Mapping[str, Pose] | None = None) -> None:
        """Back to the scene's initial state (time 0), objects optionally moved."""
        context = self.diagram.CreateDefaultContext()
        station_context = self.station.GetMyContextFromRoot(context)
        fix_default_inputs(self.station, station_context, self.scenario)
        plant_context = self.plant.GetMyMutableContextFromRoot(context)
        for name, pose in (object_poses or {}).items():
            obj = next(o for o in self.scenario.objects if o.name == name)
            body = self.plant.GetBodyByName(obj.type, self.plant.GetModelInstanceByName(name))
            self.plant.SetFreeBodyPose(plant_context, body, to_rigid_transform(pose))
        self.simulator.reset_context(context)
        self.simulator.Initialize()

    @property
    def context(self):
        return self.simulator.get_context()

    def plant_context(self):
        return self.plant.GetMyContextFromRoot(self.context)

    def landmarks(self) -> list[Landmark]:
        """Ground truth through the perception interface: positions, then objects."""
        return position_landmarks(self.scenario) + object_landmarks(
            self.plant, self.plant_context(), self.scenario
        )

    def camera_landmarks(self) -> list[Landmark]:
        """What perception sees in one head-camera frame now."""
        if self._camera is None:
            self._camera = CameraLandmarks(self.scenario)
        return self._camera(self.station, self.station.GetMyContextFromRoot(self.context))

    def arm_positions(self, arm: str) -> np.ndarray:
        return self.diagram.GetOutputPort(f"{arm}_arm.state_measured").Eval(self.context)[:7]

    def status(self, arm: str) -> str:
        return self.diagram.GetOutputPort(f"{arm}.status").Eval(self.context)

    # ---- running -----------------------------------------------------------------------
    def run(
        self,
        program: Program,
        binding: Mapping[str, Landmark],
        *,
        timeout: float = 40.0,
        settle: float = 0.3,
        sequence: int = 0,
    ) -> RunResult:
        """Runs ``program`` until done or failed (then ``settle`` s more) or ``timeout``."""
        arm = program.arm
        command = KeyframeCommand(program=program, binding=dict(binding), sequence=sequence)
        self.diagram.GetInputPort(f"{arm}.command").FixValue(
            self.context, AbstractValue.Make(command)
        )
        started_wall, started_sim = time.perf_counter(), self.context.get_time()
        source = self.sources[arm]
        self.simulator.AdvanceTo(started_sim + 0.011)  # the source plans at its next update
        status = self.status(arm)
        plan = source.last_plan
        if plan is not None and plan.ok:
            self.simulator.AdvanceTo(min(plan.trajectory.end_time, started_sim + timeout))
            status = self.status(arm)
        if not status.startswith("failed"):
            self.simulator.AdvanceTo(self.context.get_time() + settle)
            status = self.status(arm)
        return RunResult(status, self.context.get_time() - started_sim,
                         time.perf_counter() - started_wall)
