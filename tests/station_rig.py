"""A minimal way for physics tests to drive the station: a plain Simulator, the station's
input ports fixed by the test, joint targets from ``ArmKinematics.solve``.

Not the product's way to move an arm (that is the workcell's trajectory source); only
enough to put a tool somewhere and watch what the physics does.
"""

from __future__ import annotations

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.systems.analysis import Simulator

from iropro_drake.station.kinematics import arm_kinematics_for, to_pose, tool_down_rotation
from iropro_drake.station.scenario import load_scenario, scene_files
from iropro_drake.station.station import fix_default_inputs, make_station

TICK = 0.02  # s between joint-target updates during a move


def scene(stem: str):
    return load_scenario(next(p for p in scene_files() if p.stem == stem))


class Rig:
    """The station simulated from its scenario's initial state."""

    def __init__(self, scenario, station=None):
        self.scenario = scenario
        self.station = station if station is not None else make_station(scenario=scenario)
        self.plant = self.station.GetSubsystemByName("plant")
        self.simulator = Simulator(self.station)
        self.context = self.simulator.get_mutable_context()
        self.plant_context = self.plant.GetMyMutableContextFromRoot(self.context)
        fix_default_inputs(self.station, self.context, scenario)
        self._kinematics = {}

    @property
    def time(self) -> float:
        return self.context.get_time()

    def fix(self, port: str, value) -> None:
        self.station.GetInputPort(port).FixValue(self.context, np.asarray(value, dtype=float))

    def output(self, port: str) -> np.ndarray:
        return np.array(self.station.GetOutputPort(port).Eval(self.context), dtype=float)

    def output_image(self, port: str) -> np.ndarray:
        """A camera image port's pixels (height x width x channels)."""
        return self.station.GetOutputPort(port).Eval(self.context).data

    def wait(self, duration: float, watch=None) -> None:
        end = self.time + duration
        while self.time < end - 1e-9:
            self.simulator.AdvanceTo(min(end, self.time + TICK))
            if watch is not None:
                watch()

    def kinematics(self, side: str):
        if side not in self._kinematics:
            self._kinematics[side] = arm_kinematics_for(self.scenario, side)
        return self._kinematics[side]

    def ik(self, side: str, p_WG, yaw: float = 0.0, rotation=None) -> np.ndarray:
        """Joints putting the tool at ``p_WG`` pointing down (or with ``rotation``)."""
        R = rotation if rotation is not None else tool_down_rotation(yaw)
        seed = self.station.GetInputPort(f"{side}_arm.position").Eval(self.context)
        solution = self.kinematics(side).solve(to_pose(RigidTransform(R, p_WG)), seed)
        assert solution.ok, f"no IK for the {side} tool at {np.round(p_WG, 3)}"
        return solution.q

    def move(self, side: str, p_WG, duration: float, yaw: float = 0.0, watch=None) -> None:
        """The tool to ``p_WG`` pointing down with heading ``yaw``."""
        self.move_joints(side, self.ik(side, p_WG, yaw), duration, watch)

    def move_joints(self, side: str, q_end, duration: float, watch=None) -> None:
        """The arm's HOLD target eased from where it is to ``q_end`` (smoothstep)."""
        port = self.station.GetInputPort(f"{side}_arm.position")
        q_start, q_end = np.array(port.Eval(self.context)), np.asarray(q_end, dtype=float)
        steps = max(1, int(round(duration / TICK)))
        start = self.time
        for k in range(1, steps + 1):
            s = k / steps
            self.fix(f"{side}_arm.position", q_start + (q_end - q_start) * (3 * s**2 - 2 * s**3))
            self.simulator.AdvanceTo(start + k * duration / steps)
            if watch is not None:
                watch()

    def arm_q(self, side: str) -> np.ndarray:
        return self.output(f"{side}_arm.state_measured")[:7]

    def body(self, name: str):
        obj = next(o for o in self.scenario.objects if o.name == name)
        return self.plant.GetBodyByName(obj.type, self.plant.GetModelInstanceByName(name))

    def object_pose(self, name: str) -> np.ndarray:
        return self.plant.EvalBodyPoseInWorld(self.plant_context, self.body(name)).GetAsMatrix4()

    def tool_pose(self, side: str) -> np.ndarray:
        frame = self.plant.GetFrameByName(f"{side}_gripper")
        return frame.CalcPoseInWorld(self.plant_context).GetAsMatrix4()

    def mouse_drag(self, body_name: str, d, seconds: float, stiffness: float, dt=0.002):
        """Ctrl-drag ``body_name`` towards a cursor held ``d`` (m) from where it was for
        ``seconds``, with MeshcatMouseSpring's law (m*(k*d - sqrt(k)*v) on the body's
        origin); returns (start, end) of the body's origin."""
        body = self.plant.GetBodyByName(body_name)
        mass, port = body.default_mass(), self.station.GetInputPort("applied_spatial_force")
        start = self.plant.EvalBodyPoseInWorld(self.plant_context, body).translation().copy()
        target, end = start + np.asarray(d, dtype=float), self.time + seconds
        while self.time < end - 1e-9:
            p = self.plant.EvalBodyPoseInWorld(self.plant_context, body).translation()
            v = self.plant.EvalBodySpatialVelocityInWorld(self.plant_context, body)
            pull = ExternallyAppliedSpatialForce()
            pull.body_index = body.index()
            pull.F_Bq_W = SpatialForce(
                np.zeros(3),
                mass * (stiffness * (target - p) - np.sqrt(stiffness) * v.translational()),
            )
            port.FixValue(self.context, [pull])
            self.simulator.AdvanceTo(self.time + dt)
        port.FixValue(self.context, [])
        return start, self.plant.EvalBodyPoseInWorld(self.plant_context, body).translation().copy()
