"""A demonstration being recorded: keyframes and gripper steps, then the taught action.

Plain Python (no Drake): the workcell feeds it measured tool poses and the perceived
world before (O1) and after (O2). A keyframe is relative to the landmark nearest the
tool within 0.4 m (seen in O1), else to the robot (torso). ``taught_action`` is the glue
from a demonstration to a ``TaughtAction``: it infers the action model with
``planning.inference`` (pre = O1 - O2, add = O2 - O1, del = O1 - O2) and links each
parameter to the program role taught on the same landmark.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from iropro_drake.errors import UserInputError
from iropro_drake.planning.inference import infer_demonstration
from iropro_drake.robots import gripper_of_arm
from iropro_drake.teaching.anchoring import (
    held_roles,
    keyframe_target,
    nearest_landmark,
    taught_binding,
)
from iropro_drake.teaching.demonstration import Demonstration
from iropro_drake.teaching.grasp import GRASP_ACTIONS, LIFT_MIN_M
from iropro_drake.teaching.program import TORSO, X_W_TORSO, GripperStep, KeyframeStep, Program
from iropro_drake.teaching.taught import ActionModel, TaughtAction
from iropro_drake.teaching.transfer import Sweep, first_hit
from iropro_drake.vocabulary import GRIP_AND_RELEASE, NAME_MAX_LENGTH, POSITION_TYPE
from iropro_drake.world import Landmark, Pose, WorldState

START_POSITION_RADIUS_M = 0.03  # a block this close to a position's centre stands on it


@dataclass(frozen=True)
class SavedPose:
    index: int  # step index in the program
    anchor: str  # landmark name, or "torso"


@dataclass(frozen=True)
class DemoStep:
    """A step of the demonstration as the user sees it: a pose (relative to the landmark
    ``anchor`` names) or a gripper ``action``."""

    kind: str  # "keyframe" or "gripper"
    anchor: str | None = None
    action: str | None = None
    mark: str | None = None  # what went wrong there (a grasp on nothing, a pose in a block)

    def as_dict(self) -> dict[str, Any]:
        marked = {"mark": self.mark} if self.mark else {}
        if self.kind == "gripper":
            return {"kind": self.kind, "action": self.action, **marked}
        return {"kind": self.kind, "anchor": self.anchor, **marked}


@dataclass
class DemoRecorder:
    arm: str
    name: str
    before: WorldState
    robot_base: Pose = X_W_TORSO  # X_WB of the robot's base (its scenario's): the torso
    program: Program = field(init=False)
    marks: dict[int, str] = field(default_factory=dict)  # step index -> what went wrong

    def __post_init__(self):
        self.program = Program(name=_action_name(self.name), arm=self.arm,
                               robot_base=self.robot_base)

    @property
    def landmarks(self) -> list[Landmark]:
        return list(self.before.landmarks)

    def add_keyframe(self, X_WG: Pose, q: np.ndarray, anchor: str | None = None) -> SavedPose:
        """A keyframe at ``X_WG``; ``anchor`` (a landmark name or "torso") overrides the
        nearest-landmark rule."""
        landmark = self._anchor_landmark(X_WG, anchor)
        program = self.program
        if landmark is None:
            role, X_WA = TORSO, self.program.robot_base
        else:
            program, role = program.with_landmark_role(landmark)
            X_WA = landmark.pose
        step = KeyframeStep(anchor=role, pose=X_WA.inverse() @ X_WG, seed=tuple(q.tolist()))
        self.program = program.appended(step)
        return SavedPose(len(self.program.steps) - 1, landmark.name if landmark else TORSO)

    def collision(self, index: int, X_WG: Pose) -> str | None:
        """What keyframe ``index`` at ``X_WG`` puts the tool (and the block it holds) into,
        in words, or None: a block seen at the start other than the one the pose is
        relative to, what that stands on, and the blocks held so far."""
        step = self.program.steps[index]
        held = held_roles(self.program).get(index)
        load = self.program.role(held).taught_landmark() if held else None
        sweep = Sweep.holding(load)
        if load is not None:  # the load reaches as far below the tool as it was gripped
            sweep = Sweep(self._grip_depth(held, index, load), sweep.radius)
        spared = set(self._held_so_far(index))
        anchor = None if step.anchor == TORSO else self.program.role(step.anchor).taught_landmark()
        if anchor is not None and _meant_for(anchor, X_WG, sweep):
            spared |= _stack_under(anchor.name, self.before)
        boxes = [lm for lm in self.landmarks
                 if lm.type != POSITION_TYPE and lm.name not in spared]
        hit = first_hit([X_WG.xyz], boxes, sweep)
        if hit is None:
            return None
        what = "the gripper and the block it holds" if load else "the gripper"
        return (f"pose {self.program.keyframe_number(index)} puts {what} into "
                f"{hit.name.upper()}: the arm would push it there; move clear of it and save "
                "the pose again (or delete this one)")

    def _grip_depth(self, role: str, index: int, load: Landmark) -> float:
        """How far below the tool the held block reaches: from the keyframe it was
        gripped at (the last one before the grip)."""
        roles = held_roles(self.program)
        gripped = min(i for i, r in roles.items() if r == role and i <= index)
        before = [i for i in self.program.keyframe_indices() if i < gripped]
        if not before:
            return float(load.dims[2])
        step = self.program.steps[before[-1]]
        X_WA = self.program.anchor_taught_pose(step.anchor)
        bottom = load.pose.xyz[2] - load.dims[2] / 2.0
        return max(0.0, (X_WA @ step.pose).xyz[2] - bottom)

    def _held_so_far(self, index: int) -> list[str]:
        roles = {r for i, r in held_roles(self.program).items() if r and i <= index}
        return [self.program.role(r).taught_on for r in roles]

    def reanchor(self, index: int, anchor: str) -> SavedPose:
        """Express keyframe ``index`` relative to another landmark (or "torso")."""
        landmark = None if anchor == TORSO else self._landmark(anchor)
        self.program = self.program.reanchored(index, landmark or TORSO)
        return SavedPose(index, anchor)

    def add_gripper(self, action: str) -> int:
        """A gripper step; UserInputError (naming ``action``) for a verb this arm's
        gripper does not do; returns the step's index."""
        gripper = gripper_of_arm()[self.arm]
        allowed = GRIP_AND_RELEASE[gripper]
        if action not in allowed:
            raise UserInputError(f"action: the {gripper} does {' or '.join(allowed)}, "
                                 f"not {action!r}")
        self.program = self.program.appended(GripperStep(action=action))
        return len(self.program.steps) - 1

    def lifted_block(self, index: int) -> tuple[bool, str | None]:
        """Is keyframe ``index`` the lift after a grasp that held (then something should
        hang from the gripper), and the name of the block gripped (None: on the torso)?"""
        before = index - 1
        step = self.program.steps[before] if before >= 0 else None
        if not isinstance(step, GripperStep) or step.action not in GRASP_ACTIONS \
                or before in self.marks or before < 1 \
                or not isinstance(self.program.steps[before - 1], KeyframeStep):
            return False, None
        binding = taught_binding(self.program)
        rise = (keyframe_target(self.program, index, binding).xyz[2]
                - keyframe_target(self.program, before - 1, binding).xyz[2])
        if rise < LIFT_MIN_M:  # not lifted (yet): nothing need hang from it
            return False, None
        held = held_roles(self.program).get(index)
        return True, self.program.role(held).taught_landmark().name if held else None

    def mark(self, index: int, text: str) -> None:
        """Step ``index`` went wrong as ``text`` says (a grasp on nothing): shown with it."""
        self.marks[index] = text

    def steps(self) -> tuple[DemoStep, ...]:
        """The steps so far, each pose named by the landmark it is relative to."""
        out = []
        for index, step in enumerate(self.program.steps):
            mark = self.marks.get(index)
            if isinstance(step, GripperStep):
                out.append(DemoStep("gripper", action=step.action, mark=mark))
            else:
                anchor = TORSO if step.anchor == TORSO else self.program.role(step.anchor).taught_on
                out.append(DemoStep("keyframe", anchor=anchor, mark=mark))
        return tuple(out)

    def edit(self, op: str, index: int, to: int | None, anchor: str | None) -> tuple[DemoStep, ...]:
        """Delete, move or re-anchor (on a landmark seen at the start, or "torso") a step."""
        landmark = None if anchor in (None, "", TORSO) else self._landmark(anchor)
        self.set_program(self.program.edited(op, index, to=to, anchor=landmark or anchor))
        return self.steps()

    def set_program(self, program: Program) -> None:
        """Reordered or pruned steps (the GUI's step list)."""
        if program.arm != self.arm:
            raise UserInputError(f"program: recorded with the {self.arm} arm")
        old = self.program.steps
        self.program = program
        # A mark stays with its step while that step stays where it was.
        self.marks = {i: t for i, t in self.marks.items()
                      if i < len(program.steps) and program.steps[i] == old[i]}

    def finish(self, after: WorldState) -> TaughtAction:
        """The taught action; a grasp that held nothing is left out (replayed, it would
        close on nothing again and stop the action there)."""
        if not self.program.keyframe_indices():
            raise UserInputError("demo: save at least one pose before finishing")
        program = self.program
        for index in sorted(self.missed_grasps(), reverse=True):
            program = program.deleted(index)
        return taught_action(self._with_start_positions(program), self.before, after)

    def missed_grasps(self) -> list[int]:
        """The gripper steps marked as a grasp that held nothing."""
        return [i for i in self.marks if isinstance(self.program.steps[i], GripperStep)
                and self.program.steps[i].action in GRASP_ACTIONS]

    # ---- helpers ------------------------------------------------------------------------
    def _anchor_landmark(self, X_WG: Pose, anchor: str | None) -> Landmark | None:
        if anchor is None:
            return nearest_landmark(X_WG.xyz, self.landmarks)
        return None if anchor == TORSO else self._landmark(anchor)

    def _landmark(self, name: str) -> Landmark:
        for landmark in self.landmarks:
            if landmark.name == name:
                return landmark
        raise UserInputError(f"anchor: no landmark {name!r} was seen at the start of the demo")

    def _with_start_positions(self, program: Program) -> Program:
        """A role too for the position each object role stood on (the move's "from")."""
        positions = [lm for lm in self.landmarks if lm.type == POSITION_TYPE]
        for role in [r for r in program.roles if not r.is_position]:
            for position in positions:
                gap = np.subtract(position.pose.xyz[:2], role.taught_pose.xyz[:2])
                if np.linalg.norm(gap) <= START_POSITION_RADIUS_M:
                    program, _ = program.with_landmark_role(position)
        return program


PLACE_ABOVE_M = 0.02  # a held block's bottom this near over a block's top is put on it


def _meant_for(block: Landmark, X_WG: Pose, sweep: Sweep) -> bool:
    """A pose meant to touch ``block``: a grasp (empty gripper around or on it) or a
    place (the held block's bottom just over its top)."""
    if not sweep.held_below:
        return block.type != POSITION_TYPE
    foot = X_WG.xyz[2] - sweep.held_below
    top = block.pose.xyz[2] + block.dims[2] / 2.0
    return -PLACE_ABOVE_M <= foot - top <= PLACE_ABOVE_M


def _stack_under(name: str, world: WorldState) -> set[str]:
    """``name`` and everything it stands on, down to the table."""
    below = {a.args[0]: a.args[1] for a in world.atoms if a.predicate == "on" and len(a.args) == 2}
    found = {name}
    while name in below and below[name] not in found:
        name = below[name]
        found.add(name)
    return found


class Demonstrated:
    """What a workcell offers of the demonstration it records in ``_demo``: the recorder,
    its steps and their edits (both workcells share it)."""

    _demo: DemoRecorder | None

    @property
    def demo(self) -> DemoRecorder | None:
        return self._demo

    def _demo_arm(self) -> str:
        if self._demo is None:
            raise UserInputError("demo: no demonstration running: start one first")
        return self._demo.arm

    def demo_steps(self) -> tuple[DemoStep, ...]:
        self._demo_arm()
        return self._demo.steps()

    def edit_demo(self, op: str, index: int, to: int | None,
                  anchor: str | None) -> tuple[DemoStep, ...]:
        """Delete, move or re-anchor a step of the running demonstration."""
        self._demo_arm()
        return self._demo.edit(op, index, to, anchor)


def taught_action(program: Program, before: WorldState, after: WorldState) -> TaughtAction:
    """The action a demonstration shows: the model inferred from the worlds before and
    after, named after ``program``, each parameter linked to the role taught on the
    landmark it was lifted from; keyframes relative to anything else move to the torso.
    The demonstration itself is kept with it (``Demonstration``)."""
    model, lifted = infer_demonstration(program.name, before, after)
    roles = {}
    for parameter, landmark in lifted.items():
        role = next((r for r in program.roles if r.taught_on == landmark), None)
        if role is not None:
            roles[parameter] = role.name
    program = _unbound_anchors_to_torso(program, set(roles.values()))
    types = {lm.name: lm.type for lm in (*before.landmarks, *after.landmarks)}
    shown = Demonstration.seen(arm=program.arm, binding=lifted, types=types,
                               before=before.atoms, after=after.atoms, program=program,
                               roles=roles)
    return TaughtAction(name=program.name, arm=program.arm, model=ActionModel.of(model),
                        program=program, roles=roles, demonstrations=(shown,))


def _unbound_anchors_to_torso(program: Program, bound_roles: set[str]) -> Program:
    """Keyframes relative to a landmark the action model does not mention (it did not
    change) are kept where they were, relative to the robot."""
    for index in program.keyframe_indices():
        step = program.steps[index]
        if step.anchor != TORSO and step.anchor not in bound_roles:
            program = program.reanchored(index, TORSO)
    used = {s.anchor for s in program.steps if isinstance(s, KeyframeStep)}
    roles = tuple(r for r in program.roles if r.name in used or r.name in bound_roles)
    return program.model_copy(update={"roles": roles})


def _action_name(name: str) -> str:
    cleaned = "".join(c if c.isalnum() else "_" for c in name.strip().lower()).strip("_")
    if not cleaned or not cleaned[0].isalpha():
        raise UserInputError(f"name: {name!r}: an action name starts with a letter")
    return cleaned[:NAME_MAX_LENGTH]


def seen_landmark(world: WorldState, name: str) -> Landmark:
    """The landmark ``name`` of ``world``; UserInputError listing those seen."""
    try:
        return world.landmark(name)
    except KeyError:
        names = ", ".join(m.name for m in world.landmarks) or "none: detect first"
        raise UserInputError(f"landmark: no {name!r} seen (seen: {names})") from None


MAX_JOG_STEP_M, MAX_JOG_TURN_RAD = 0.3, 1.6


def jogged(X_WG: Pose, axis: str, step: float) -> Pose:
    """The tool pose moved ``step`` m along base x/y/z or turned ``step`` rad (yaw) about
    the vertical through the tool tip."""
    if axis not in ("x", "y", "z", "yaw"):
        raise UserInputError(f"jog axis: {axis!r} is not one of x, y, z, yaw")
    limit = MAX_JOG_TURN_RAD if axis == "yaw" else MAX_JOG_STEP_M
    if not np.isfinite(step) or abs(step) > limit:
        unit = "rad" if axis == "yaw" else "m"
        raise UserInputError(f"jog step: {step!r} must be a number of at most {limit} {unit}")
    X = X_WG.matrix()
    if axis == "yaw":
        c, s = np.cos(step), np.sin(step)
        X[:3, :3] = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]]) @ X[:3, :3]
    else:
        X[:3, 3] += step * np.eye(3)["xyz".index(axis)]
    return Pose.from_matrix(X)
