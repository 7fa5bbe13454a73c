"""Drive the station by script: joint moves, claw, suction, waits (tests, bench, demos).

``StationRunner`` owns a station, its Simulator and context; each command fixes the
station's input ports and advances simulated time, interpolating joint targets smoothly
every ``TICK`` seconds.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from pydrake.math import RigidTransform
from pydrake.systems.analysis import Simulator

from iropro_drake.station.drivers import CLAW_FULL_OPENING, ArmMode
from iropro_drake.station.kinematics import (
    ArmKinematics,
    arm_kinematics_for,
    kinematics_plant,
    to_pose,
    tool_down_rotation,
)
from iropro_drake.station.station import fix_default_inputs, make_station

TICK = 0.02


class StationRunner:
    """A station being simulated under scripted commands."""

    def __init__(self, scenario, *, station=None):
        self.scenario = scenario
        self.station = station if station is not None else make_station(scenario=scenario)
        self.plant = self.station.GetSubsystemByName("plant")
        self.simulator = Simulator(self.station)
        self.context = self.simulator.get_mutable_context()
        fix_default_inputs(self.station, self.context, scenario)
        self.simulator.Initialize()
        self._kinematics: dict[str, ArmKinematics] = {}
        self.on_tick: Callable[[StationRunner], None] | None = None

    @property
    def time(self) -> float:
        return self.context.get_time()

    def kinematics(self, side: str) -> ArmKinematics:
        """FK / IK for one arm on a robot-only plant (both arms share it; built on first use)."""
        if side not in self._kinematics:
            shared = next(iter(self._kinematics.values()), None)
            plant = shared.plant if shared else kinematics_plant(self.scenario.directives)
            self._kinematics[side] = arm_kinematics_for(self.scenario, side, plant)
        return self._kinematics[side]

    def _fix(self, port: str, value) -> None:
        self.station.GetInputPort(port).FixValue(self.context, np.asarray(value, dtype=float))

    def command(self, port: str) -> np.ndarray:
        return np.array(self.station.GetInputPort(port).Eval(self.context), dtype=float)

    def arm_q(self, side: str) -> np.ndarray:
        return self.station.GetOutputPort(f"{side}_arm.state_measured").Eval(self.context)[:7]

    def wait(self, duration: float) -> None:
        end = self.time + duration
        while self.time < end - 1e-9:
            self.simulator.AdvanceTo(min(end, self.time + TICK))
            if self.on_tick is not None:
                self.on_tick(self)

    def move(self, side: str, q_target, duration: float) -> None:
        """Moves the arm's HOLD target from its current value to q_target (smoothstep)."""
        port = f"{side}_arm.position"
        q_start, q_target = self.command(port), np.asarray(q_target, dtype=float)
        start, steps = self.time, max(1, int(round(duration / TICK)))
        for k in range(1, steps + 1):
            s = k / steps
            self._fix(port, q_start + (q_target - q_start) * (3 * s**2 - 2 * s**3))
            self.simulator.AdvanceTo(start + k * duration / steps)
            if self.on_tick is not None:
                self.on_tick(self)

    def move_tool(self, side: str, p_WG, yaw: float, duration: float) -> np.ndarray:
        """IK for the tool pointing down at p_WG with heading yaw, then ``move``."""
        seed = self.command(f"{side}_arm.position")
        X_WG = to_pose(RigidTransform(tool_down_rotation(yaw), p_WG))
        solution = self.kinematics(side).solve(X_WG, seed)
        if not solution.ok:
            raise RuntimeError(f"IK failed for {side} tool at {np.round(p_WG, 3)}")
        self.move(side, solution.q, duration)
        return solution.q

    def set_mode(self, side: str, mode: ArmMode) -> None:
        if mode == ArmMode.HOLD:
            self._fix(f"{side}_arm.position", self.arm_q(side))
        self._fix(f"{side}_arm.mode", [float(mode)])

    def set_claw(self, opening: float) -> None:
        self._fix("claw.command", [opening])

    def set_suction(self, on: bool) -> None:
        self._fix("suction.command", [1.0 if on else 0.0])

    def holding(self) -> bool:
        return bool(self.station.GetOutputPort("suction.holding").Eval(self.context)[0] > 0.5)

    def object_pose(self, name: str) -> np.ndarray:
        """X_WO (4x4) of a scene object now."""
        obj = next(o for o in self.scenario.objects if o.name == name)
        body = self.plant.GetBodyByName(obj.type, self.plant.GetModelInstanceByName(name))
        plant_context = self.plant.GetMyContextFromRoot(self.context)
        return self.plant.EvalBodyPoseInWorld(plant_context, body).GetAsMatrix4()

    def tool_pose(self, side: str) -> np.ndarray:
        frame = self.plant.GetFrameByName(f"{side}_gripper")
        plant_context = self.plant.GetMyContextFromRoot(self.context)
        return frame.CalcPoseInWorld(plant_context).GetAsMatrix4()


@dataclass
class PickPlaceRecord:
    """What happened to the object during one scripted pick-and-place."""

    start: np.ndarray  # X_WO before
    moved_before_grasp: float = 0.0  # largest displacement (m) before the grasp command
    lift: float = 0.0  # highest rise (m) above its start while carried
    final: np.ndarray | None = None  # X_WO after the tool has left


CLAW_GRASP_TIP_HEIGHT = 0.012  # finger tips above the object's bottom when grasping
CLAW_OPEN, CLAW_SQUEEZE = CLAW_FULL_OPENING, 0.0
APPROACH_HEIGHT = 0.12
LIFT = 0.10


def _heading(X_WO: np.ndarray) -> float:
    return float(np.arctan2(X_WO[1, 0], X_WO[0, 0]))


def pick_and_place(
    runner: StationRunner,
    side: str,
    name: str,
    target_xy,
    *,
    target_surface_z: float | None = None,
    speed: float = 1.0,
) -> PickPlaceRecord:
    """Picks object ``name`` with the claw (side "left") or suction (side "right"), lifts
    it LIFT m, and sets it down at ``target_xy`` on a surface at ``target_surface_z``
    (default: the table). Straight-down tool; joint targets from IK."""
    from iropro_drake.station.blocks import OBJECT_DIMS
    from iropro_drake.station.scenario import table_top_z

    if target_surface_z is None:
        target_surface_z = table_top_z(runner.scenario)
    obj_type = next(o.type for o in runner.scenario.objects if o.name == name)
    height = OBJECT_DIMS[obj_type][2]
    X0 = runner.object_pose(name)
    record = PickPlaceRecord(start=X0)
    bottom = X0[2, 3] - height / 2
    p_src, yaw = X0[:3, 3], _heading(X0)
    target = np.asarray(target_xy, dtype=float)
    if side == "left":
        grasp_offset = CLAW_GRASP_TIP_HEIGHT
        runner.set_claw(CLAW_OPEN)
    else:
        grasp_offset = height - 0.002  # cup face pressed 2 mm onto the top

    def watch_before(r):
        moved = np.linalg.norm(r.object_pose(name)[:3, 3] - X0[:3, 3])
        record.moved_before_grasp = max(record.moved_before_grasp, float(moved))

    def watch_lift(r):
        record.lift = max(record.lift, float(r.object_pose(name)[2, 3] - X0[2, 3]))

    def at(xy, z):
        return [xy[0], xy[1], z]

    t = 1.0 / speed
    runner.on_tick = watch_before
    runner.move_tool(side, at(p_src, bottom + height + APPROACH_HEIGHT), yaw, 1.2 * t)
    runner.move_tool(side, at(p_src, bottom + grasp_offset), yaw, 0.8 * t)
    runner.wait(0.2)
    runner.on_tick = watch_lift
    _grip(runner, side, hold=True)
    runner.wait(0.4)
    runner.move_tool(side, at(p_src, bottom + grasp_offset + LIFT), yaw, 0.8 * t)
    runner.move_tool(side, at(target, bottom + grasp_offset + LIFT), yaw, 1.0 * t)
    runner.on_tick = None
    runner.move_tool(side, at(target, target_surface_z + grasp_offset + 0.003), yaw, 0.8 * t)
    _grip(runner, side, hold=False)
    runner.wait(0.3)
    runner.move_tool(side, at(target, target_surface_z + height + APPROACH_HEIGHT), yaw, 0.6 * t)
    runner.wait(0.2)
    record.final = runner.object_pose(name)
    return record


def _grip(runner: StationRunner, side: str, *, hold: bool) -> None:
    """Close (hold) or open the claw on the left arm, vacuum on or off on the right."""
    if side == "left":
        runner.set_claw(CLAW_SQUEEZE if hold else CLAW_OPEN)
    else:
        runner.set_suction(hold)
