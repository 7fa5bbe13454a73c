"""A taught keyframe program: ordered keyframe and gripper steps, landmarks named by role.

Plain pydantic (no Drake). A keyframe stores the end-effector pose X_AG relative to its
anchor A: a landmark role of the program, or the torso: the robot's base frame, whose
pose the program keeps (``robot_base``, from the robot's scenario when taught;
``X_W_TORSO``, the first robot's base, for programs saved before it was kept).
Roles are the objects and positions the program was taught on (``obj1``, ``pos1``, ...); the
action model binds them to planning parameters and the executor to current landmarks.

Programs are immutable; the editing methods return a new program.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from iropro_drake.errors import UserInputError
from iropro_drake.robots import ARMS, gripper_of_arm
from iropro_drake.vocabulary import GRIP_AND_RELEASE, POSITION_TYPE, GripperVerb
from iropro_drake.world import BASE_HEIGHT_M, Landmark, Name, Pose, Vec3

TORSO = "torso"

X_W_TORSO = Pose(xyz=(0.0, 0.0, BASE_HEIGHT_M))  # the first robot's base frame


class Role(BaseModel):
    """A landmark the program was taught on, with what it looked like then."""

    model_config = ConfigDict(frozen=True)

    name: Name
    type: Name
    taught_on: Name
    taught_pose: Pose
    taught_dims: Vec3

    @property
    def is_position(self) -> bool:
        return self.type == POSITION_TYPE

    def taught_landmark(self) -> Landmark:
        return Landmark(
            name=self.taught_on, type=self.type, pose=self.taught_pose, dims=self.taught_dims
        )


class KeyframeStep(BaseModel):
    """Move the end effector to ``pose`` (X_AG) in the frame of ``anchor``.

    ``seed`` holds the arm's seven joint angles when the keyframe was saved (IK seed).
    """

    model_config = ConfigDict(frozen=True)

    kind: Literal["keyframe"] = "keyframe"
    anchor: Name
    pose: Pose
    seed: tuple[float, float, float, float, float, float, float]


class GripperStep(BaseModel):
    model_config = ConfigDict(frozen=True)

    kind: Literal["gripper"] = "gripper"
    action: GripperVerb


Step = Annotated[KeyframeStep | GripperStep, Field(discriminator="kind")]


class Program(BaseModel):
    """A keyframe program for one arm (its gripper: ``robots.gripper_of_arm``); keyframes
    relative to the torso are in the frame ``robot_base`` (X_WB of the robot's base)."""

    model_config = ConfigDict(frozen=True)

    name: Name = "action"
    arm: Literal[*ARMS]
    roles: tuple[Role, ...] = ()
    steps: tuple[Step, ...] = ()
    robot_base: Pose = X_W_TORSO

    @model_validator(mode="after")
    def _consistent(self) -> Program:
        names = [r.name for r in self.roles]
        if len(set(names)) != len(names) or TORSO in names:
            raise ValueError(f"role names must be unique and not {TORSO!r}: {names}")
        allowed = GRIP_AND_RELEASE[self.gripper]
        for number, step in enumerate(self.steps, start=1):
            if isinstance(step, KeyframeStep) and step.anchor not in (TORSO, *names):
                raise ValueError(f"step {number}: anchor {step.anchor!r} is not a role")
            if isinstance(step, GripperStep) and step.action not in allowed:
                raise ValueError(
                    f"step {number}: {step.action!r} is not a {self.gripper} action {allowed}"
                )
        return self

    # ---- reading -------------------------------------------------------------------
    @property
    def gripper(self) -> str:
        return gripper_of_arm()[self.arm]

    def role(self, name: str) -> Role:
        for role in self.roles:
            if role.name == name:
                return role
        raise KeyError(name)

    def keyframe_indices(self) -> list[int]:
        return [i for i, s in enumerate(self.steps) if isinstance(s, KeyframeStep)]

    def keyframe_number(self, step_index: int) -> int:
        """1-based number of a keyframe among the program's keyframes (used in messages)."""
        return self.keyframe_indices().index(step_index) + 1

    def anchor_taught_pose(self, anchor: str) -> Pose:
        return self.robot_base if anchor == TORSO else self.role(anchor).taught_pose

    def taught_world_pose(self, step_index: int) -> Pose:
        """X_WG of a keyframe as it was during the demonstration."""
        step = self._keyframe(step_index)
        return self.anchor_taught_pose(step.anchor) @ step.pose

    def role_for_landmark(self, landmark: Landmark) -> Role | None:
        for role in self.roles:
            if role.taught_on == landmark.name:
                return role
        return None

    # ---- editing (each returns a new program) -----------------------------------------
    def with_landmark_role(self, landmark: Landmark) -> tuple[Program, str]:
        """The program with a role for ``landmark`` (added if new) and that role's name."""
        existing = self.role_for_landmark(landmark)
        if existing is not None:
            return self, existing.name
        prefix = "pos" if landmark.type == POSITION_TYPE else "obj"
        count = sum(1 for r in self.roles if r.name.startswith(prefix)) + 1
        name = f"{prefix}{count}"
        while name in {r.name for r in self.roles}:
            count += 1
            name = f"{prefix}{count}"
        role = Role(
            name=name,
            type=landmark.type,
            taught_on=landmark.name,
            taught_pose=landmark.pose,
            taught_dims=landmark.dims,
        )
        return self.model_copy(update={"roles": (*self.roles, role)}), name

    def appended(self, step: KeyframeStep | GripperStep) -> Program:
        return self._with_steps((*self.steps, step))

    def deleted(self, step_index: int) -> Program:
        self._check_index(step_index)
        steps = self.steps[:step_index] + self.steps[step_index + 1 :]
        return self._with_steps(steps)

    def moved(self, step_index: int, new_index: int) -> Program:
        """Reorder: take the step at ``step_index`` and insert it at ``new_index``."""
        self._check_index(step_index)
        self._check_index(new_index)
        steps = list(self.steps)
        steps.insert(new_index, steps.pop(step_index))
        return self._with_steps(tuple(steps))

    def with_keyframe_pose(self, step_index: int, pose: Pose) -> Program:
        """Numeric edit: replace a keyframe's pose in its anchor's frame."""
        step = self._keyframe(step_index)
        return self._replace(step_index, step.model_copy(update={"pose": pose}))

    def reanchored(self, step_index: int, anchor: str | Landmark) -> Program:
        """Express a keyframe relative to another anchor keeping its taught world pose.

        ``anchor`` is a role name, ``"torso"``, or a landmark (a role is added for it).
        """
        X_WG = self.taught_world_pose(step_index)
        program = self
        if isinstance(anchor, Landmark):
            program, anchor = self.with_landmark_role(anchor)
        elif anchor != TORSO:
            program.role(anchor)  # KeyError for an unknown role
        X_AG = program.anchor_taught_pose(anchor).inverse() @ X_WG
        step = program._keyframe(step_index)
        moved = step.model_copy(update={"anchor": anchor, "pose": X_AG})
        return program._replace(step_index, moved)

    def edited(self, op: str, index: int, *, to: int | None = None,
               anchor: str | Landmark | None = None) -> Program:
        """One step deleted, moved to ``to``, or re-anchored on ``anchor`` (a role,
        "torso" or a landmark), as the user asks for it: UserInputError naming the field
        (``index``, ``to``, ``anchor``, ``op``) when the request does not fit the program."""
        count = len(self.steps)
        if not 0 <= index < count:
            raise UserInputError(f"index: there is no step {index + 1} (the program has {count})")
        if op == "delete":
            return self.deleted(index)
        if op == "move":
            if to is None or not 0 <= to < count:
                raise UserInputError(f"to: choose a place from 1 to {count}")
            return self.moved(index, to)
        if op != "reanchor":
            raise UserInputError(f"op: {op!r} is not one of delete, move, reanchor")
        if not isinstance(self.steps[index], KeyframeStep):
            raise UserInputError(f"index: step {index + 1} is a gripper step, not a pose")
        if not anchor:
            raise UserInputError("anchor: choose the landmark the pose is relative to")
        try:
            return self.reanchored(index, anchor)
        except KeyError:
            known = ", ".join((*(r.name for r in self.roles), TORSO))
            raise UserInputError(f"anchor: {anchor!r} is not one of {known}") from None

    def renamed_role(self, old: str, new: str) -> Program:
        role = self.role(old).model_copy(update={"name": new})
        roles = tuple(role if r.name == old else r for r in self.roles)
        steps = tuple(
            s.model_copy(update={"anchor": new})
            if isinstance(s, KeyframeStep) and s.anchor == old
            else s
            for s in self.steps
        )
        return Program(name=self.name, arm=self.arm, roles=roles, steps=steps,
                       robot_base=self.robot_base)

    # ---- JSON ---------------------------------------------------------------------------
    def to_json(self) -> str:
        return self.model_dump_json(indent=2)

    @classmethod
    def from_json(cls, text: str) -> Program:
        return cls.model_validate_json(text)

    # ---- helpers ------------------------------------------------------------------------
    def _check_index(self, step_index: int) -> None:
        if not 0 <= step_index < len(self.steps):
            raise IndexError(f"step {step_index} out of range (program has {len(self.steps)})")

    def _keyframe(self, step_index: int) -> KeyframeStep:
        self._check_index(step_index)
        step = self.steps[step_index]
        if not isinstance(step, KeyframeStep):
            raise ValueError(f"step {step_index} is a gripper step, not a keyframe")
        return step

    def _replace(self, step_index: int, step: KeyframeStep | GripperStep) -> Program:
        steps = list(self.steps)
        steps[step_index] = step
        return self._with_steps(tuple(steps))

    def _with_steps(self, steps: tuple) -> Program:
        return Program(name=self.name, arm=self.arm, roles=self.roles, steps=steps,
                       robot_base=self.robot_base)

