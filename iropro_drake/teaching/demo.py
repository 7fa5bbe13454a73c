"""The demonstration API: move the arm, save keyframes and gripper steps, get a program.

No Drake types in the signatures (the GUI calls these): poses are ``world.Pose`` (X_WG of
the end effector in the world), arms ``"left"``/``"right"``, numbers in m and rad.

The session owns a station simulation. ``start_demo`` relaxes the arm (gravity
compensated, damped: it can be dragged and stays where it is left) and perceives the
table once (landmarks frozen for the demo). ``jog`` and ``move_to`` hold the arm at the
pose reached (so it also carries a block); ``relax`` lets it be dragged again, and
``push`` (as the Meshcat mouse spring does) drags it with a force on the hand.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence

import numpy as np
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.systems.analysis import Simulator

from iropro_drake.errors import UserInputError
from iropro_drake.station.drivers import ArmMode
from iropro_drake.station.kinematics import arm_kinematics_for, kinematics_plant
from iropro_drake.station.scenario import Scenario
from iropro_drake.station.station import fix_default_inputs, make_station
from iropro_drake.teaching.anchoring import nearest_landmark
from iropro_drake.teaching.program import (
    ARMS,
    GRIPPER_OF_ARM,
    POSITION_TYPE,
    TORSO,
    X_W_TORSO,
    GripperStep,
    KeyframeStep,
    Program,
)
from iropro_drake.teaching.replay import GRIPPER_COMMANDS, GRIPPER_DWELL_S
from iropro_drake.teaching.rig import (
    GRIPPER_PORT,
    CameraLandmarks,
    object_landmarks,
    position_landmarks,
)
from iropro_drake.teaching.trajectory import JointPath, Limits, quintic, segment_duration
from iropro_drake.world import Landmark, Pose

log = logging.getLogger(__name__)

START_POSITION_RADIUS_M = 0.03  # an object this close to a position's centre stands on it
JOG_AXES = ("x", "y", "z", "yaw", "pitch")
COMMAND_PERIOD_S = 0.01  # how often a scripted move updates the arm's position command
SETTLE_CHECK_S = 0.05
SETTLE_MAX_S = 2.0
SETTLED_SPEED = 0.002  # rad/s
SETTLED_ERROR_RAD = 2e-4
# A carried or pressed block (not in the gravity feed-forward) holds the arm still a little
# off its target; still for this long counts as settled too.
SETTLED_STILL_S = 0.2


class DemoError(UserInputError):
    """A demonstration call that cannot be done now (the message says why)."""


class Demonstration:
    """A teaching session on one scene (see the module docstring)."""

    def __init__(
        self,
        scenario: Scenario,
        *,
        perceive: Callable[[], Sequence[Landmark]] | str | None = None,
        meshcat=None,
        acceleration: float = 3.0,
    ):
        self.scenario = scenario
        self.station = make_station(
            scenario=scenario, meshcat=meshcat, mouse_dragging=meshcat is not None
        )
        self.plant = self.station.GetSubsystemByName("plant")
        self.simulator = Simulator(self.station)
        self._context = self.simulator.get_mutable_context()
        fix_default_inputs(self.station, self._context, scenario)
        self.simulator.Initialize()
        if perceive == "camera":
            perceive = self.camera_landmarks
        self._perceive = perceive or self.ground_truth_landmarks
        self._perception = None
        plant = kinematics_plant(scenario.directives)  # one robot plant for both arms
        self._kinematics = {arm: arm_kinematics_for(scenario, arm, plant) for arm in ARMS}
        self._acceleration = acceleration
        self._arm: str | None = None
        self._landmarks: list[Landmark] = []
        self._program: Program | None = None

    # ---- what the session sees -----------------------------------------------------------
    def ground_truth_landmarks(self) -> list[Landmark]:
        plant_context = self.plant.GetMyContextFromRoot(self._context)
        return position_landmarks(self.scenario) + object_landmarks(
            self.plant, plant_context, self.scenario
        )

    def camera_landmarks(self) -> list[Landmark]:
        """What perception sees in one head-camera frame now: positions, then objects.
        ``Demonstration(scene, perceive="camera")`` freezes these at ``start_demo``; the
        default (``perceive=None``) is the ground truth, any other callable its result."""
        if self._perception is None:
            self._perception = CameraLandmarks(self.scenario)
        return self._perception(self.station, self._context)

    @property
    def landmarks(self) -> list[Landmark]:
        """The landmarks frozen at ``start_demo``."""
        return list(self._landmarks)

    @property
    def program(self) -> Program | None:
        """The program recorded so far (None outside a demo)."""
        return self._program

    @property
    def time(self) -> float:
        return self._context.get_time()

    def joint_positions(self, arm: str | None = None) -> list[float]:
        arm = arm or self._require_arm()
        state = self.station.GetOutputPort(f"{arm}_arm.state_measured").Eval(self._context)
        return state[:7].tolist()

    def gripper_pose(self, arm: str | None = None) -> Pose:
        """X_WG of the arm's end effector, measured."""
        arm = arm or self._require_arm()
        return self._kinematics[arm].fk(np.array(self.joint_positions(arm)))

    def body_pose(self, object_name: str) -> Pose:
        """Ground-truth X_WO of a scene object (for scripts and tests)."""
        for landmark in object_landmarks(
            self.plant, self.plant.GetMyContextFromRoot(self._context), self.scenario
        ):
            if landmark.name == object_name:
                return landmark.pose
        raise KeyError(object_name)

    # ---- the demonstration ---------------------------------------------------------------
    def start_demo(self, arm: str, name: str = "action") -> None:
        if arm not in ARMS:
            raise DemoError(f"arm: {arm!r} is not one of {ARMS}")
        if self._arm is not None:
            raise DemoError(f"a demo with the {self._arm} arm is already running")
        for side in ARMS:  # both arms hold where they are, then the demo arm relaxes
            self._command_positions(side, self.joint_positions(side))
        self._arm = arm
        self._landmarks = list(self._perceive())
        self._program = Program(name=name, arm=arm)
        self.relax()

    def relax(self) -> None:
        """The demo arm goes limp (gravity compensated, damped) so it can be dragged."""
        self._set_mode(self._require_arm(), ArmMode.RELAXED)

    def advance(self, seconds: float) -> None:
        """Let simulated time pass (the GUI's loop; dragging happens meanwhile)."""
        self.simulator.AdvanceTo(self.time + float(seconds))

    def push(self, force_W: Sequence[float], seconds: float, settle: float = 1.0) -> None:
        """Drag the relaxed hand with a force (N, world frame) at the tool tip for
        ``seconds``, then let go and wait ``settle`` s (what the mouse spring does)."""
        arm = self._require_arm()
        self.relax()
        frame = self.plant.GetFrameByName(f"{arm}_gripper")
        body = frame.body()
        applied = ExternallyAppliedSpatialForce()
        applied.body_index = body.index()
        applied.p_BoBq_B = frame.GetFixedPoseInBodyFrame().translation()
        applied.F_Bq_W = SpatialForce(np.zeros(3), np.asarray(force_W, dtype=float))
        port = self.station.GetInputPort("applied_spatial_force")
        port.FixValue(self._context, [applied])
        self.advance(seconds)
        port.FixValue(self._context, [])
        self.advance(settle)

    def move_to(self, pose: Pose) -> None:
        """Scripted move: the end effector to ``pose`` (X_WG) by IK, then held there."""
        arm = self._require_arm()
        kinematics = self._kinematics[arm]
        q_now = np.array(self.joint_positions(arm))
        solution = kinematics.solve(pose, q_now)
        if not solution.ok:
            raise DemoError(f"move_to: no IK solution for the {arm} arm at {pose.xyz}")
        self._execute_path(arm, JointPath(np.vstack([q_now, solution.q])))

    def jog(self, axis: str, step: float) -> None:
        """Cartesian jog of the end effector in the base frame: ``x``/``y``/``z`` by
        ``step`` m, or ``yaw`` (about base z) / ``pitch`` (about base y) by ``step`` rad
        about the tool tip; solved by differential IK within joint and velocity limits."""
        if axis not in JOG_AXES:
            raise DemoError(f"jog axis: {axis!r} is not one of {JOG_AXES}")
        arm = self._require_arm()
        kinematics = self._kinematics[arm]
        q_now = np.array(self.joint_positions(arm))
        target = _jogged(kinematics.fk(q_now), axis, float(step))
        waypoints = kinematics.differential_path(q_now, target)
        self._execute_path(arm, JointPath(waypoints))

    def save_pose(self) -> int:
        """Record a keyframe where the end effector is; returns its step index."""
        arm = self._require_arm()
        q = np.array(self.joint_positions(arm))
        X_WG = self._kinematics[arm].fk(q)
        landmark = nearest_landmark(X_WG.xyz, self._landmarks)
        program = self._program
        if landmark is None:
            anchor, X_WA = TORSO, X_W_TORSO
        else:
            program, anchor = program.with_landmark_role(landmark)
            X_WA = landmark.pose
        step = KeyframeStep(anchor=anchor, pose=X_WA.inverse() @ X_WG, seed=tuple(q.tolist()))
        self._program = program.appended(step)
        log.info("keyframe %d relative to %s", len(self._program.steps), anchor)
        return len(self._program.steps) - 1

    def gripper(self, action: str) -> None:
        """Claw ``open``/``close`` (or suction ``on``/``off``): do it and record it."""
        arm = self._require_arm()
        gripper = GRIPPER_OF_ARM[arm]
        step = GripperStep(action=action)  # validates the action's name
        self._program = self._program.appended(step)  # validates it fits the arm
        port = self.station.GetInputPort(GRIPPER_PORT[gripper])
        port.FixValue(self._context, [GRIPPER_COMMANDS[action]])
        self.advance(GRIPPER_DWELL_S[gripper])

    def suction(self, action: str) -> None:
        self.gripper(action)

    def stop_demo(self) -> Program:
        """End the demo: the arm holds where it is; returns the recorded program, with a
        role too for the position each object it was taught on stood on."""
        arm = self._require_arm()
        self._command_positions(arm, self.joint_positions(arm))
        self._set_mode(arm, ArmMode.HOLD)
        program = self._with_start_positions(self._program)
        self._arm, self._program = None, None
        return program

    def _with_start_positions(self, program: Program) -> Program:
        """Add a role for the position each object role stood on (the move's "from")."""
        positions = [lm for lm in self._landmarks if lm.type == POSITION_TYPE]
        for role in [r for r in program.roles if not r.is_position]:
            for position in positions:
                gap = np.subtract(position.pose.xyz[:2], role.taught_pose.xyz[:2])
                if np.linalg.norm(gap) <= START_POSITION_RADIUS_M:
                    program, _ = program.with_landmark_role(position)
        return program

    # ---- helpers -------------------------------------------------------------------------
    def _require_arm(self) -> str:
        if self._arm is None:
            raise DemoError("no demo running: call start_demo(arm) first")
        return self._arm

    def _set_mode(self, arm: str, mode: ArmMode) -> None:
        self.station.GetInputPort(f"{arm}_arm.mode").FixValue(self._context, [float(mode)])

    def _command_positions(self, arm: str, q) -> None:
        self.station.GetInputPort(f"{arm}_arm.position").FixValue(
            self._context, np.asarray(q, dtype=float)
        )

    def _execute_path(self, arm: str, path: JointPath) -> None:
        """Follow ``path`` in HOLD, timed within the limits, then settle."""
        kinematics = self._kinematics[arm]
        limits = Limits(velocity=kinematics.velocity_limit,
                        acceleration=np.full(7, self._acceleration))
        duration = segment_duration(path, limits)
        self._command_positions(arm, path.start)
        self._set_mode(arm, ArmMode.HOLD)
        start = self.time
        for t in np.arange(COMMAND_PERIOD_S, duration + 1e-9, COMMAND_PERIOD_S):
            self._command_positions(arm, path.value(quintic(t / duration)[0])[0])
            self.simulator.AdvanceTo(start + t)
        self._command_positions(arm, path.end)
        self._settle(arm)

    def _settle(self, arm: str) -> None:
        """Wait until the arm is still at its target, or still for SETTLED_STILL_S, at most
        SETTLE_MAX_S."""
        deadline = self.time + SETTLE_MAX_S
        port = self.station.GetOutputPort(f"{arm}_arm.state_measured")
        target = self.station.GetInputPort(f"{arm}_arm.position").Eval(self._context)
        still_since = None
        while self.time < deadline:
            self.advance(SETTLE_CHECK_S)
            state = port.Eval(self._context)
            if np.max(np.abs(state[7:])) >= SETTLED_SPEED:
                still_since = None
                continue
            still_since = self.time if still_since is None else still_since
            at_target = np.max(np.abs(state[:7] - target)) < SETTLED_ERROR_RAD
            if at_target or self.time - still_since >= SETTLED_STILL_S:
                return


def _jogged(X_WG: Pose, axis: str, step: float) -> Pose:
    X = X_WG.matrix()
    if axis in ("x", "y", "z"):
        X[:3, 3] += step * np.eye(3)["xyz".index(axis)]
        return Pose.from_matrix(X)
    rpy = (0.0, 0.0, step) if axis == "yaw" else (0.0, step, 0.0)
    R = Pose.from_xyz_rpy((0, 0, 0), rpy).rotation()
    X[:3, :3] = R @ X[:3, :3]
    return Pose.from_matrix(X)
