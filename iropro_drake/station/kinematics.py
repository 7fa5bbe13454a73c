"""Kinematics of one arm of the scenario's robot on a MultibodyPlant: FK, IK, lines.

Works on any plant holding the arm's ``joints`` and its gripper's ``tool_frame`` (the
station's plant does, and so does ``kinematics_plant``, the robot and table alone).
Every robot's tool frame follows one convention: z out of the tool, a claw closing
along y. The other joints stay at the values of this object's own context (see
``set_other_positions``). Used by keyframe teaching, the workcell and the physics tests.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.multibody.parsing import ModelDirectives, Parser, ProcessModelDirectives
from pydrake.multibody.plant import MultibodyPlant
from pydrake.solvers import Solve
from scipy.spatial.transform import Rotation, Slerp

from iropro_drake.paths import PACKAGE_XML
from iropro_drake.station.scenario import table_top_z
from iropro_drake.world import Pose

POSITION_TOLERANCE_M = 0.0002
ORIENTATION_TOLERANCE_RAD = 0.002
TIP_CLEARANCE_M = 0.003  # tool tip above the table surface
HAND_CLEARANCE_M = 0.06  # wrist/hand origin above the table surface


def kinematics_plant(directives) -> MultibodyPlant:
    """A continuous plant of the scene's fixed parts (robot, table) for kinematics only."""
    plant = MultibodyPlant(time_step=0.0)
    parser = Parser(plant)
    parser.package_map().AddPackageXml(str(PACKAGE_XML))
    ProcessModelDirectives(ModelDirectives(directives=list(directives)), plant, parser)
    plant.Finalize()
    return plant


def tool_down_rotation(yaw: float) -> RotationMatrix:
    """R_WG for a tool pointing straight down (z_G = -z_W) whose y axis has heading
    ``yaw`` (the claw closes along its y axis)."""
    y = np.array([np.cos(yaw), np.sin(yaw), 0.0])
    z = np.array([0.0, 0.0, -1.0])
    return RotationMatrix(np.column_stack([np.cross(y, z), y, z]))


def tool_down_pose(xyz, yaw: float) -> Pose:
    """X_WG with the tool pointing straight down at ``xyz``, its y axis heading ``yaw``:
    the one "tool down" convention of teaching, reach and execution."""
    X = np.eye(4)
    X[:3, :3] = tool_down_rotation(yaw).matrix()
    X[:3, 3] = xyz
    return Pose.from_matrix(X)


def wrist_turned(q_arm: np.ndarray, angle: float, wrist_joint: int = 6) -> np.ndarray:
    """An IK seed for the tool turned ``angle`` about its axis: mostly the turn of the
    joint along the tool's axis (the arm's ``wrist_joint``), so that joint turned as much."""
    q = np.asarray(q_arm, dtype=float).copy()
    q[wrist_joint] += angle
    return q


def to_pose(X: RigidTransform) -> Pose:
    return Pose.from_matrix(X.GetAsMatrix4())


@dataclass(frozen=True)
class IkSolution:
    q: np.ndarray | None
    seconds: float

    @property
    def ok(self) -> bool:
        return self.q is not None


class ArmKinematics:
    """FK / IK for one arm (a scenario ``Arm``, its gripper's ``tool_frame``) keeping the
    tool above ``table_top_z``."""

    def __init__(self, plant: MultibodyPlant, arm, *, tool_frame: str, table_top_z: float,
                 collisions=None):
        self.plant = plant
        self.collisions = collisions  # a RobotCollisions of the same scene, or None
        self.arm = arm.name
        self.gripper = arm.gripper
        self.wrist_joint = arm.wrist_joint
        self.table_top_z = float(table_top_z)
        joints = [plant.GetJointByName(n) for n in arm.joints]
        self.q_indices = np.array([j.position_start() for j in joints])
        self._other_indices = np.setdiff1d(np.arange(plant.num_positions()), self.q_indices)
        self.v_indices = np.array([j.velocity_start() for j in joints])
        self.lower = np.array([j.position_lower_limits()[0] for j in joints])
        self.upper = np.array([j.position_upper_limits()[0] for j in joints])
        self.velocity_limit = np.array([j.velocity_upper_limits()[0] for j in joints])
        self.frame_G = plant.GetFrameByName(tool_frame)
        self.frame_hand = plant.GetFrameByName(arm.hand_frame)
        self._context = plant.CreateDefaultContext()
        self._q_full = plant.GetPositions(self._context).copy()
        self.working_seeds: tuple[np.ndarray, ...] = ()  # the scenario's, for every keyframe

    # ---- configuration -------------------------------------------------------------
    def set_other_positions(self, q_full: np.ndarray) -> None:
        """The plant positions of everything but this arm (e.g. the other arm's pose)."""
        self._q_full = np.asarray(q_full, dtype=float).copy()
        self.plant.SetPositions(self._context, self._q_full)

    def full(self, q_arm: np.ndarray) -> np.ndarray:
        """The whole plant's positions with this arm at ``q_arm``."""
        q = self._q_full.copy()
        q[self.q_indices] = q_arm
        return q

    def within_limits(self, q_arm: np.ndarray, slack: float = 1e-6) -> bool:
        return bool(np.all(q_arm >= self.lower - slack) and np.all(q_arm <= self.upper + slack))

    # ---- forward kinematics ----------------------------------------------------------
    def fk(self, q_arm: np.ndarray) -> Pose:
        self.plant.SetPositions(self._context, self.full(q_arm))
        return to_pose(self.frame_G.CalcPoseInWorld(self._context))

    # ---- inverse kinematics ----------------------------------------------------------
    def solve(self, X_WG: Pose, seed: np.ndarray, *, stay_near: np.ndarray | None = None):
        """IK for the tool pose ``X_WG`` within joint limits, the hand above the table.

        Seeded with ``seed``; a small cost keeps the answer near ``stay_near`` (default:
        the seed) so successive keyframes do not flip the elbow.
        """
        started = time.perf_counter()
        world = self.plant.world_frame()
        ik = InverseKinematics(self.plant, with_joint_limits=True)
        q = ik.q()
        prog = ik.get_mutable_prog()
        p = np.asarray(X_WG.xyz)
        ik.AddPositionConstraint(
            self.frame_G, np.zeros(3), world,
            p - POSITION_TOLERANCE_M, p + POSITION_TOLERANCE_M,
        )
        ik.AddOrientationConstraint(
            world, RotationMatrix(X_WG.rotation()), self.frame_G, RotationMatrix(),
            ORIENTATION_TOLERANCE_RAD,
        )
        for frame, clearance in ((self.frame_G, TIP_CLEARANCE_M),
                                 (self.frame_hand, HAND_CLEARANCE_M)):
            ik.AddPositionConstraint(
                frame, np.zeros(3), world,
                np.array([-np.inf, -np.inf, self.table_top_z + clearance]),
                np.full(3, np.inf),
            )
        others = self._other_indices
        if len(others):
            prog.AddBoundingBoxConstraint(self._q_full[others], self._q_full[others], q[others])
        seed = np.clip(np.asarray(seed, dtype=float), self.lower, self.upper)
        near = seed if stay_near is None else np.asarray(stay_near, dtype=float)
        prog.AddQuadraticErrorCost(0.01 * np.eye(len(self.q_indices)), near, q[self.q_indices])
        prog.SetInitialGuess(q, self.full(seed))
        result = Solve(prog)
        seconds = time.perf_counter() - started
        if not result.is_success():
            return IkSolution(None, seconds)
        return IkSolution(result.GetSolution(q)[self.q_indices], seconds)

    def cartesian_line(
        self, q_start: np.ndarray, X_WG_end: Pose, *, step_m: float = 0.01
    ) -> np.ndarray | None:
        """Joint waypoints moving the tool on a straight line (slerped orientation) from
        its pose at ``q_start`` to ``X_WG_end``; None if a point on the way has no IK."""
        X_start = self.fk(q_start)
        p0, p1 = np.asarray(X_start.xyz), np.asarray(X_WG_end.xyz)
        angle = _rotation_angle(X_start.rotation().T @ X_WG_end.rotation())
        count = int(np.ceil(max(np.linalg.norm(p1 - p0) / step_m, angle / 0.05))) + 1
        waypoints = [np.asarray(q_start, dtype=float)]
        for fraction in np.linspace(0.0, 1.0, max(count, 2))[1:]:
            X = Pose.from_matrix(_interpolate(X_start.matrix(), X_WG_end.matrix(), fraction))
            solution = self.solve(X, waypoints[-1])
            if not solution.ok:
                return None
            waypoints.append(solution.q)
        return np.array(waypoints)


def _rotation_angle(R: np.ndarray) -> float:
    return float(np.arccos(np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)))


def _interpolate(X0: np.ndarray, X1: np.ndarray, fraction: float) -> np.ndarray:
    rotations = Rotation.from_matrix(np.stack([X0[:3, :3], X1[:3, :3]]))
    X = np.eye(4)
    X[:3, :3] = Slerp([0.0, 1.0], rotations)(fraction).as_matrix()
    X[:3, 3] = (1 - fraction) * X0[:3, 3] + fraction * X1[:3, 3]
    return X


def arm_kinematics_for(scenario, arm: str, plant: MultibodyPlant | None = None,
                       collisions=None):
    """ArmKinematics for a station ``Scenario`` (its own plant unless one is given);
    ``collisions``: a RobotCollisions of the scene that plans check their paths with."""
    robot = scenario.robot
    spec = robot.arm(arm)
    plant = plant or kinematics_plant(scenario.directives)
    kinematics = ArmKinematics(plant, spec, tool_frame=robot.gripper(spec.gripper).tool_frame,
                               table_top_z=table_top_z(scenario), collisions=collisions)
    working = scenario.working_arm_positions.get(arm)
    kinematics.working_seeds = () if working is None else (np.asarray(working, dtype=float),)
    others = [a for a in robot.arms if a.name != arm]
    if others:  # the other arms stand at their initial poses
        q_full = plant.GetPositions(plant.CreateDefaultContext())
        for other in others:
            q_other = scenario.initial_arm_positions.get(other.name)
            if q_other is not None:
                indices = [plant.GetJointByName(n).position_start() for n in other.joints]
                q_full[indices] = q_other
        kinematics.set_other_positions(q_full)
    return kinematics
