"""Collision checks of planned arm motions with Drake's ``SceneGraphCollisionChecker``.

The checker's model is the scene's fixed parts (the robot and the table, from the
scenario's directives) with the collision geometry of their models; the robot is every
model instance but the table's. What the camera sees now is added as boxes on the world
body (each grown by a margin) and a held block as a box on the tool's body, in named
groups that are replaced for each plan. A configuration collides when any robot body
touches another one it is not filtered against (self-collision: one arm against the
other, the hand against its own forearm) or the table or a seen box.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from functools import cached_property
from itertools import combinations

import numpy as np
from pydrake.common import Parallelism
from pydrake.geometry import Box
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import ModelDirectives, ProcessModelDirectives
from pydrake.multibody.tree import ModelInstanceIndex, RevoluteJoint
from pydrake.planning import RobotCollisionType, RobotDiagramBuilder, SceneGraphCollisionChecker

from iropro_drake.paths import PACKAGE_XML
from iropro_drake.station.scenario import TABLE_TOP_FRAME
from iropro_drake.world import Landmark

HELD_GROUP = "held"  # the block in the gripper
EDGE_STEP_RAD = 0.05  # joint-space step between checked configurations on an edge
HELD_SLACK_M = 0.003  # a held block's box is this much smaller on each side


class RobotCollisions:
    """Collision checks for the scene's robot (all its arms) against itself, the table
    and the boxes the camera sees. Positions are the whole plant's (``kinematics_plant``
    of the same directives orders them the same way). The checker is built at its
    first use (about a second): a workcell that never plans a motion does not pay."""

    def __init__(self, directives):
        self._directives = list(directives)
        self._seen: dict[str, tuple[Landmark, float]] = {}  # group -> box, margin
        self._held: tuple = ()

    @cached_property
    def plant(self):
        return self.checker.plant()

    @cached_property
    def checker(self) -> SceneGraphCollisionChecker:
        builder = RobotDiagramBuilder(time_step=0.0)
        builder.parser().package_map().AddPackageXml(str(PACKAGE_XML))
        ProcessModelDirectives(ModelDirectives(directives=self._directives), builder.plant(),
                               builder.parser())
        plant = builder.plant()
        plant.Finalize()
        fixed = plant.GetModelInstanceByName(TABLE_TOP_FRAME.split("::")[0])
        robot = [ModelInstanceIndex(i) for i in range(2, plant.num_model_instances())
                 if ModelInstanceIndex(i) != fixed]  # 0 is the world, 1 Drake's default
        checker = SceneGraphCollisionChecker(
            model=builder.Build(), robot_model_instances=robot,
            edge_step_size=EDGE_STEP_RAD, env_collision_padding=0.0,
            self_collision_padding=0.0, implicit_context_parallelism=Parallelism(1))
        _filter_within_grippers(checker, robot)
        return checker

    # ---- what is around -----------------------------------------------------------
    def see(self, boxes: Sequence[Landmark], margin: float) -> None:
        """The perceived boxes, each grown by ``margin`` on every side, replace the last.
        Each box is a group of its own: only the boxes that changed are removed or added
        (adding a shape rebuilds geometry in every context, ~5 ms)."""
        wanted = {_group(box, margin): box for box in boxes}
        for group in [g for g in self._seen if g not in wanted]:
            self.checker.RemoveAllAddedCollisionShapes(group)
            del self._seen[group]
        for group, box in wanted.items():
            if group not in self._seen:
                self._add(group, box, margin)

    def _add(self, group: str, box: Landmark, margin: float) -> None:
        size = np.asarray(box.dims, dtype=float) + 2.0 * margin
        self.checker.AddCollisionShapeToBody(
            group, self.plant.world_body(), Box(*size), RigidTransform(box.pose.matrix()))
        self._seen[group] = (box, margin)

    def hold(self, tool_frame_name: str, block: Landmark | None, X_GO=None) -> None:
        """A block in the gripper at ``X_GO`` (a ``Pose``: the block in the tool's frame,
        as gripped; default: its top at the tool tip), shrunk by HELD_SLACK_M so that it
        may touch what it is set on; or none."""
        key = (tool_frame_name, None if block is None else (block.dims, X_GO))
        if key == self._held:
            return
        self.checker.RemoveAllAddedCollisionShapes(HELD_GROUP)
        self._held = key
        if block is None:
            return
        frame = self.plant.GetFrameByName(tool_frame_name)
        body = frame.body()
        # The block rides on the tool's body, between its fingers: the gripper's own
        # parts are not in its way (they grip it).
        for other in self.plant.GetBodyIndices(body.model_instance()):
            if other != body.index():
                self.checker.SetCollisionFilteredBetween(body.index(), other, True)
        size = np.asarray(block.dims, dtype=float) - 2.0 * HELD_SLACK_M
        X_GO = (RigidTransform([0.0, 0.0, block.dims[2] / 2.0]) if X_GO is None  # z_G down
                else RigidTransform(X_GO.matrix()))
        self.checker.AddCollisionShapeToBody(
            HELD_GROUP, body, Box(*size), frame.GetFixedPoseInBodyFrame() @ X_GO)

    # ---- checks -------------------------------------------------------------------
    def first_collision(self, configs: Iterable[np.ndarray]) -> str | None:
        """What the first colliding configuration (whole-plant positions) touches, in
        words, or None when all are free."""
        for q in configs:
            if not self.checker.CheckConfigCollisionFree(q):
                return self._what_touches(q)
        return None

    def _what_touches(self, q: np.ndarray) -> str:
        clearance = self.checker.CalcRobotClearance(q, 0.0)
        for robot, other, kind, distance in zip(
                clearance.robot_indices(), clearance.other_indices(),
                clearance.collision_types(), clearance.distances(), strict=True):
            if distance > 0.0:
                continue
            part = self._said(robot)
            if kind == RobotCollisionType.kSelfCollision:
                return f"the robot would hit itself: its {part} against its {self._said(other)}"
            if other == self.plant.world_body().index():
                return f"the robot's {part} would hit {self._seen_box(q)}"
            return f"the robot's {part} would hit the {self._said(other)}"
        return "the arm would hit something"

    def _said(self, body_index) -> str:
        """A body's name as words: ``left_lower_forearm`` -> "left lower forearm"."""
        return self.plant.get_body(body_index).name().replace("_", " ")

    def _seen_box(self, q: np.ndarray) -> str:
        """Which seen box a colliding configuration touches (the others taken away one
        at a time; only after a collision, so the cost does not matter)."""
        for group, (box, margin) in list(self._seen.items()):
            self.checker.RemoveAllAddedCollisionShapes(group)
            free = self.checker.CheckConfigCollisionFree(q)
            self._add(group, box, margin)
            if free:
                return box.name.upper()
        return "a block the camera sees"



def _group(box: Landmark, margin: float) -> str:
    """The checker's group name of one seen box: what it is, where, how big, its margin."""
    return f"seen {box.name} {box.pose.xyz} {box.pose.quat_wxyz} {box.dims} {margin!r}"


def _filter_within_grippers(checker: SceneGraphCollisionChecker, robot) -> None:
    """A gripper's own parts never count as hitting each other (a two-finger hand's fingers
    touch when closed). A gripper is a robot model instance that turns no joint: its
    fingers slide (prismatic) or it has none; an arm's links still check each other."""
    plant = checker.plant()
    for instance in robot:
        joints = [plant.get_joint(j) for j in plant.GetJointIndices(instance)]
        if any(isinstance(j, RevoluteJoint) for j in joints):
            continue
        for a, b in combinations(plant.GetBodyIndices(instance), 2):
            checker.SetCollisionFilteredBetween(a, b, True)
