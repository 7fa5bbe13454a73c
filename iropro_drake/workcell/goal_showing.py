"""Showing a goal by hand: the table set as it should end, then put back as it was.

Plain Python (no Drake), shared by the workcell and its symbolic double. A
``GoalShowing`` remembers the start (what the camera saw, and where each block stood);
``on_top`` is where a person would set a block down on a position or another block
(centred, resting on its top); ``proposal`` reads the shown arrangement as goal rows
(``planning.shown_goal``); ``start_poses`` are what puts the table back.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

from iropro_drake.errors import UserInputError
from iropro_drake.planning.shown_goal import ShownGoal, propose_goals
from iropro_drake.vocabulary import POSITION_TYPE
from iropro_drake.world import Landmark, Pose, WorldState

SET_DOWN_GAP_M = 0.002  # a block is let go this far above the surface it is put on


@dataclass(frozen=True)
class GoalShowing:
    start: WorldState
    start_poses: Mapping[str, Pose] = field(default_factory=dict)  # block -> X_WO

    def on_top(self, world: WorldState, block: str, support: str) -> Pose:
        """X_WO for ``block`` set down by hand on ``support`` (names the camera sees)."""
        moved, under = _landmark(world, block), _landmark(world, support)
        if block == support:
            raise UserInputError(f"on: {block} cannot be put on itself")
        if under.type == POSITION_TYPE:
            top, yaw = under.pose.xyz[2], moved.pose.yaw()
        else:
            top, yaw = under.pose.xyz[2] + under.dims[2] / 2.0, under.pose.yaw()
        x, y, _ = under.pose.xyz
        z = top + moved.dims[2] / 2.0 + SET_DOWN_GAP_M
        return Pose.from_xyz_rpy((x, y, z), (0.0, 0.0, yaw))

    def proposal(self, shown: WorldState, *, all_on: bool = False) -> ShownGoal:
        return propose_goals(self.start, shown, all_on=all_on)


def _landmark(world: WorldState, name: str) -> Landmark:
    for landmark in world.landmarks:
        if landmark.name == name:
            return landmark
    seen = ", ".join(lm.name for lm in world.landmarks)
    raise UserInputError(f"block: the camera sees no {name!r} (it sees {seen})")


def showing(current: GoalShowing | None) -> GoalShowing:
    """The goal being shown, or UserInputError saying to start showing one."""
    if current is None:
        raise UserInputError("goal: not showing a goal: press Show the goal first")
    return current
