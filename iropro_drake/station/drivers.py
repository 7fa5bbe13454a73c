"""Drivers between the station's commands and the plant: arms, claw, suction.

Pure logic lives in plain functions (tested alone); the LeafSystems only move numbers
between ports. Joint PD itself runs inside the MultibodyPlant (``PdControllerGains`` on the
actuators, implicit in SAP, clamped to the effort limits); the drivers supply its desired
state and a gravity-compensating feed-forward.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

import numpy as np
from pydrake.multibody.tree import BodyIndex, JacobianWrtVariable
from pydrake.systems.framework import BasicVector, LeafSystem

from iropro_drake.knowledge.blocks import TopFace
from iropro_drake.knowledge.grippers import (  # the claw's geometry and the cup's pull: one source
    CLAW,
    CLAW_HELD_GAP,
    SUCTION_MAX_FORCE,
    ClawGeometry,
)

# Suction: the cup seals on a block's flat top (``blocks.TopFace``, read from the block's
# collision shape; a ridge has none) if its face is within this band of it (m) when
# switched on; the seal breaks when the gap grows past SUCTION_BREAK_GAP.
SUCTION_SEAL_BAND = (-0.008, 0.004)
SUCTION_BREAK_GAP = 0.008
SUCTION_MAX_TILT = np.radians(25)  # largest angle between the cup's axis and the top's normal
SUCTION_UPDATE_PERIOD = 0.01


class ArmMode(IntEnum):
    """``<arm>.mode`` input (a 1-vector holding the enum's value, e.g. ``[float(HOLD)]``)."""

    HOLD = 0
    RELAXED = 1


# A relaxed arm's PD damps only (1 - this) of its motion: the full ARM_KD (sized to hold
# poses without ringing) made a ctrl-dragged arm lag the mouse; with 40 % of it the arm
# still stops within a few millimetres of where it is let go.
RELAXED_VELOCITY_KEPT = 0.6


def arm_is_relaxed(mode: float) -> bool:
    """True for an ``<arm>.mode`` value meaning RELAXED (the PD target then follows the
    measured q and most of the measured v, so the PD only damps, lightly: the arm floats
    in gravity compensation and stays where it is left); False for HOLD (the PD tracks the
    position command)."""
    return round(float(mode)) == ArmMode.RELAXED


def claw_finger_targets(opening: float, claw: ClawGeometry = CLAW) -> np.ndarray:
    """Finger joint targets (q_l, q_r) for a commanded opening between the pads (m)."""
    q = np.clip((float(opening) - claw.closed_opening) / 2, 0.0, claw.finger_travel)
    return np.array([q, q])


def claw_holds(command: float, opening: float, claw: ClawGeometry = CLAW) -> bool:
    """The claw holds something: its pads stopped short of the commanded opening and are
    apart by more than when closed on nothing."""
    stopped_at = max(float(command), claw.closed_opening) + CLAW_HELD_GAP
    return float(opening) > stopped_at


def claw_opening(finger_state, claw: ClawGeometry = CLAW) -> tuple[float, float]:
    """(opening m, opening rate m/s) from the fingers' state [q_l, q_r, v_l, v_r]."""
    x = np.asarray(finger_state, dtype=float)
    return claw.closed_opening + x[0] + x[1], x[2] + x[3]


@dataclass(frozen=True)
class SuctionTarget:
    """A body the cup may seal on: its index and its flat top (``blocks.TopFace``)."""

    body_index: int
    top: TopFace


def suction_seal_point(X_WO: np.ndarray, top: TopFace, p_WT, z_WT) -> np.ndarray | None:
    """Where on an object's flat top (a +z face in the object frame) the cup would seal,
    or None.

    ``p_WT`` is the centre of the cup's face and ``z_WT`` the cup's axis (out of the cup).
    Seals only if the face's centre is over the top's outline, within SUCTION_SEAL_BAND of
    its plane, and the cup points into the top (within SUCTION_MAX_TILT of its normal).
    """
    R, p = X_WO[:3, :3], X_WO[:3, 3]
    p_OT = R.T @ (np.asarray(p_WT) - p)
    gap = p_OT[2] - top.height
    if not top.contains(p_OT[0], p_OT[1]):
        return None
    if not SUCTION_SEAL_BAND[0] <= gap <= SUCTION_SEAL_BAND[1]:
        return None
    if float(-np.asarray(z_WT) @ R[:, 2]) < np.cos(SUCTION_MAX_TILT):
        return None
    return np.array([p_OT[0], p_OT[1], top.height])


def suction_force(gap: float) -> float:
    """Vacuum pull (N) on a sealed surface whose distance to the cup's face is ``gap``."""
    if gap >= SUCTION_BREAK_GAP:
        return 0.0
    return SUCTION_MAX_FORCE * min(1.0, 1.0 - gap / SUCTION_BREAK_GAP)


def arm_velocity_selector(plant, arm_instance, joints) -> np.ndarray:
    """Matrix (n x nv) picking an arm's n ``joints``' entries, in actuator order, out of a
    plant-wide generalized-force vector (gravity compensation for the arm's actuators)."""
    selector = np.zeros((len(joints), plant.num_velocities()))
    for row, name in enumerate(joints):
        actuator = plant.GetJointActuatorByName(f"{name}_motor", arm_instance)
        if actuator.input_start() - _first_input(plant, arm_instance) != row:
            raise ValueError(f"actuator {actuator.name()} is not number {row} of its arm")
        selector[row, actuator.joint().velocity_start()] = 1.0
    return selector


def _first_input(plant, instance) -> int:
    return min(
        plant.get_joint_actuator(i).input_start() for i in plant.GetJointActuatorIndices(instance)
    )


class ArmDriver(LeafSystem):
    """One arm's mode: the PD target the plant tracks (hold) or floats at (relaxed).

    Gravity compensation is a separate C++ InverseDynamics system in the station.

    Input ports:
      position (n): joint targets used in HOLD (n = ``joints``, 7 by default).
      mode (1): ``ArmMode`` value.
      state_measured (2n): the arm's [q; v].
    Output ports:
      desired_state (2n): to the plant's desired-state input of this arm.
    """

    def __init__(self, joints: int = 7):
        super().__init__()
        self._n = int(joints)
        self._position = self.DeclareVectorInputPort("position", self._n)
        self._mode = self.DeclareVectorInputPort("mode", 1)
        self._state = self.DeclareVectorInputPort("state_measured", 2 * self._n)
        self.DeclareVectorOutputPort("desired_state", 2 * self._n, self._calc_desired_state)

    def _calc_desired_state(self, context, output: BasicVector):
        # Per plant step: only the input that is needed is evaluated.
        target, n = output.get_mutable_value(), self._n
        if arm_is_relaxed(self._mode.Eval(context)[0]):
            state = self._state.Eval(context)
            target[:n] = state[:n]
            target[n:] = RELAXED_VELOCITY_KEPT * state[n:]
        else:
            target[:n] = self._position.Eval(context)
            target[n:] = 0.0


class ClawDriver(LeafSystem):
    """A claw: position command for both fingers; force limited by the actuators' effort.
    Both targets are the same (the station may also couple the fingers, q_l = q_r).

    Input ports:
      command (1): desired opening between the finger pads (m) in the claw's range.
      finger_state (4): the claw instance's state [q_l, q_r, v_l, v_r].
    Output ports:
      desired_state (4): to the plant's desired-state input of the claw.
      state_measured (2): [opening m, opening rate m/s].
      holding (1): 1.0 while the pads are stopped on something (``claw_holds``).
    """

    def __init__(self, claw: ClawGeometry = CLAW):
        super().__init__()
        self._claw = claw
        self._command = self.DeclareVectorInputPort("command", 1)
        self._finger_state = self.DeclareVectorInputPort("finger_state", 4)
        self.DeclareVectorOutputPort("desired_state", 4, self._calc_desired_state)
        self.DeclareVectorOutputPort("state_measured", 2, self._calc_state_measured)
        self.DeclareVectorOutputPort("holding", 1, self._calc_holding)

    def _calc_desired_state(self, context, output: BasicVector):
        q = claw_finger_targets(self._command.Eval(context)[0], self._claw)
        output.SetFromVector(np.concatenate([q, np.zeros(2)]))

    def _calc_state_measured(self, context, output: BasicVector):
        output.SetFromVector(claw_opening(self._finger_state.Eval(context), self._claw))

    def _calc_holding(self, context, output: BasicVector):
        opening, _ = claw_opening(self._finger_state.Eval(context), self._claw)
        output.SetAtIndex(0, float(claw_holds(self._command.Eval(context)[0], opening,
                                              self._claw)))


class SuctionDriver(LeafSystem):
    """The vacuum cup: seals on a flat top it touches when switched on; never snaps.

    Every SUCTION_UPDATE_PERIOD s: on a rising command it looks for a target whose top the
    cup's face touches (``suction_seal_point``) and seals on it; it unseals when the
    command drops or the gap exceeds SUCTION_BREAK_GAP. While sealed, a pull of at most
    SUCTION_MAX_FORCE draws the sealed point into the cup, and the opposite force acts on
    the cup: contact and friction do the rest.

    Input ports:
      command (1): > 0.5 means vacuum on.
      plant_state (plant nq+nv): the plant's full state.
    Output ports:
      generalized_force (plant nv): to the plant's applied-generalized-force input.
      holding (1): 1.0 while sealed on something.
    Discrete state: [target number or -1, previous command, sealed point in the target's
    frame (3)].
    """

    def __init__(self, plant, cup_frame, targets: list[SuctionTarget]):
        super().__init__()
        self._plant = plant
        self._cup = cup_frame
        self._targets = list(targets)
        self._bodies = [plant.get_body(BodyIndex(t.body_index)) for t in self._targets]
        self._scratch = plant.CreateDefaultContext()
        self._command = self.DeclareVectorInputPort("command", 1)
        self._plant_state = self.DeclareVectorInputPort("plant_state", plant.num_multibody_states())
        self._state = self.DeclareDiscreteState(np.array([-1.0, 0.0, 0.0, 0.0, 0.0]))
        self.DeclarePeriodicDiscreteUpdateEvent(SUCTION_UPDATE_PERIOD, 0.0, self._update)
        self.DeclareVectorOutputPort("generalized_force", plant.num_velocities(), self._calc_force)
        self.DeclareVectorOutputPort("holding", 1, self._calc_holding)

    def _kinematics(self, context):
        self._plant.SetPositionsAndVelocities(self._scratch, self._plant_state.Eval(context))
        X_WT = self._cup.CalcPoseInWorld(self._scratch)
        return X_WT.translation(), X_WT.rotation().col(2)

    def _body_pose(self, i: int) -> np.ndarray:
        return self._plant.EvalBodyPoseInWorld(self._scratch, self._bodies[i]).GetAsMatrix4()

    def _update(self, context, discrete_state):
        held, previous, *_ = context.get_discrete_state(self._state).value()
        command = self._command.Eval(context)[0]
        new = context.get_discrete_state(self._state).value().copy()
        new[1] = command
        if command <= 0.5:
            new[0] = -1
        elif held < 0 and previous <= 0.5:
            p_WT, z_WT = self._kinematics(context)
            for i, target in enumerate(self._targets):
                point = suction_seal_point(self._body_pose(i), target.top, p_WT, z_WT)
                if point is not None:
                    new[0], new[2:] = i, point
                    break
        elif held >= 0 and self._gap(context, int(held), new[2:]) >= SUCTION_BREAK_GAP:
            new[0] = -1
        discrete_state.get_mutable_vector(self._state).SetFromVector(new)

    def _gap(self, context, held: int, p_OS) -> float:
        p_WT, z_WT = self._kinematics(context)
        X_WO = self._body_pose(held)
        p_WS = X_WO[:3, :3] @ p_OS + X_WO[:3, 3]
        return float(np.linalg.norm(p_WS - p_WT))

    def _calc_force(self, context, output: BasicVector):
        state = context.get_discrete_state(self._state).value()
        if state[0] < 0:  # per plant step: keep the common case cheap
            output.SetZero()
            return
        held, p_OS = int(state[0]), state[2:]
        p_WT, z_WT = self._kinematics(context)
        X_WO = self._body_pose(held)
        p_WS = X_WO[:3, :3] @ p_OS + X_WO[:3, 3]
        f_W = -z_WT * suction_force(float(np.linalg.norm(p_WS - p_WT)))
        output.SetFromVector(self._jacobian_transpose(held, p_OS, f_W, p_WS))

    def _jacobian_transpose(self, held: int, p_OS, f_W, p_WS) -> np.ndarray:
        plant, world = self._plant, self._plant.world_frame()
        J_object = plant.CalcJacobianTranslationalVelocity(
            self._scratch,
            JacobianWrtVariable.kV,
            self._bodies[held].body_frame(),
            p_OS.reshape(3, 1),
            world,
            world,
        )
        p_CS = self._cup.CalcPoseInWorld(self._scratch).inverse().multiply(p_WS)
        J_cup = plant.CalcJacobianTranslationalVelocity(
            self._scratch, JacobianWrtVariable.kV, self._cup, p_CS.reshape(3, 1), world, world
        )
        return J_object.T @ f_W - J_cup.T @ f_W

    def _calc_holding(self, context, output: BasicVector):
        held = context.get_discrete_state(self._state).value()[0]
        output.SetFromVector([1.0 if held >= 0 else 0.0])
