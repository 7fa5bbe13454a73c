"""Inverse kinematics for one arm's tool (``left_gripper`` / ``right_gripper``).

Solves on a robot-only plant built from the scenario's directives (no movable objects),
so callers get the 7 joint positions of one arm for a tool pose in the world.
"""

from __future__ import annotations

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.multibody.parsing import ModelDirectives, Parser, ProcessModelDirectives
from pydrake.multibody.plant import MultibodyPlant
from pydrake.solvers import Solve

from iropro_drake.paths import PACKAGE_XML

TOOL_FRAMES = {"left": "left_gripper", "right": "right_gripper"}


def tool_down_rotation(yaw: float) -> RotationMatrix:
    """R_WG for a tool pointing straight down (z_G = -z_W) whose y axis has heading
    ``yaw`` (the claw closes along its y axis)."""
    y = np.array([np.cos(yaw), np.sin(yaw), 0.0])
    z = np.array([0.0, 0.0, -1.0])
    return RotationMatrix(np.column_stack([np.cross(y, z), y, z]))


def kinematics_plant(directives) -> MultibodyPlant:
    """A continuous plant of the scene's fixed parts (robot, table) for kinematics only."""
    plant = MultibodyPlant(time_step=0.0)
    parser = Parser(plant)
    parser.package_map().AddPackageXml(str(PACKAGE_XML))
    ProcessModelDirectives(ModelDirectives(directives=list(directives)), plant, parser)
    plant.Finalize()
    return plant


class ArmIk:
    """IK for both arms of the scenario's robot; ``solve`` returns one arm's 7 joints."""

    def __init__(self, scenario):
        self.plant = kinematics_plant(scenario.directives)
        self._context = self.plant.CreateDefaultContext()
        self._instances = {
            side: self.plant.GetModelInstanceByName(f"{side}_arm") for side in TOOL_FRAMES
        }

    def tool_pose(self, side: str, q_arm) -> RigidTransform:
        """X_WG of the tool for the arm's joint positions (the other arm at zero)."""
        self.plant.SetPositions(self._context, self._instances[side], np.asarray(q_arm))
        return self.plant.GetFrameByName(TOOL_FRAMES[side]).CalcPoseInWorld(self._context)

    def solve(
        self,
        side: str,
        X_WG: RigidTransform,
        q_seed,
        *,
        position_tolerance: float = 0.001,
        angle_tolerance: float = 0.01,
    ) -> np.ndarray | None:
        """The arm's joints putting its tool at X_WG (or None if IK fails)."""
        plant, instance = self.plant, self._instances[side]
        ik = InverseKinematics(plant, self._context)
        frame = plant.GetFrameByName(TOOL_FRAMES[side])
        p = X_WG.translation()
        tol = np.full(3, position_tolerance)
        ik.AddPositionConstraint(frame, np.zeros(3), plant.world_frame(), p - tol, p + tol)
        ik.AddOrientationConstraint(
            plant.world_frame(), X_WG.rotation(), frame, RotationMatrix(), angle_tolerance
        )
        q_all = np.zeros(plant.num_positions())
        plant.SetPositionsInArray(instance, np.asarray(q_seed, dtype=float), q_all)
        prog = ik.prog()
        prog.AddQuadraticErrorCost(np.eye(len(q_all)), q_all, ik.q())
        result = Solve(prog, q_all)
        if not result.is_success():
            return None
        return plant.GetPositionsFromArray(instance, result.GetSolution(ik.q()))
