"""A goal shown, not typed: the ``on`` relations of an arrangement the user set up.

Plain Python on perceived worlds (no Drake). The user arranges the table as it should
end; the camera perceives it; the proposed goal rows are the ``on`` relations of that
arrangement that changed from the start (or all of them, when the user asks), in plain
words. An arrangement that changed nothing, a block the camera cannot read (partly out
of view), or a block that is not the start's are refused in words.
"""

from __future__ import annotations

from dataclasses import dataclass

from iropro_drake.errors import UserInputError
from iropro_drake.planning.model import Literal, atom_key
from iropro_drake.planning.words import say, say_object
from iropro_drake.vocabulary import POSITION_TYPE
from iropro_drake.world import WorldState


@dataclass(frozen=True)
class ShownGoal:
    """The proposed goal rows and, of those, the ones that changed from the start."""

    goals: tuple[Literal, ...]
    changed: tuple[Literal, ...]

    def texts(self) -> tuple[str, ...]:
        return tuple(g.to_pddl() for g in self.goals)

    def words(self) -> tuple[str, ...]:
        return tuple(say(g) for g in self.goals)


def _blocks(world: WorldState) -> dict[str, object]:
    return {lm.name: lm for lm in world.landmarks if lm.type != POSITION_TYPE}


def _names(names) -> str:
    return ", ".join(say_object(n) for n in sorted(names))


def check_readable(start: WorldState, shown: WorldState) -> None:
    """UserInputError in words when the shown arrangement cannot be read as a goal."""
    before, after = _blocks(start), _blocks(shown)
    unreadable = [lm.name for lm in shown.landmarks if lm.partly_out_of_view]
    if unreadable:
        raise UserInputError(
            f"goal: {_names(_as_started(unreadable, before, after))} is partly out of the "
            "camera's view, so Baxter cannot read where it stands: put it where the camera "
            "sees all of it")
    missing, new = set(before) - set(after), set(after) - set(before)
    if missing and sorted(before[m].type for m in missing) == sorted(
            after[n].type for n in new):
        raise UserInputError(
            f"goal: the camera cannot tell that {_names(new)} is {_names(missing)} moved "
            "(it went too far at once): set the blocks down nearer, one at a time")
    if missing:
        raise UserInputError(f"goal: the camera does not see {_names(missing)} in the shown "
                             "arrangement: every block must stay on the table")
    if new:
        raise UserInputError(f"goal: {_names(new)} was not on the table at the start: show a "
                             "goal with the blocks that are there")


def _as_started(unreadable: list[str], before: dict, after: dict) -> list[str]:
    """The start's names of blocks the camera cannot read: a block cut by the edge of the
    view has lost its type (perception calls it OBJ1), so it is the start's block that
    went missing when as many are missing as are unknown."""
    strangers = [n for n in unreadable if n not in before]
    missing = sorted(set(before) - set(after))
    known = [n for n in unreadable if n in before]
    return known + (missing if len(missing) == len(strangers) else strangers)


def propose_goals(start: WorldState, shown: WorldState, *,
                  all_on: bool = False) -> ShownGoal:
    """The ``on`` relations of ``shown`` that changed from ``start`` (all of them with
    ``all_on``); UserInputError in words when no block changed or it cannot be read."""
    check_readable(start, shown)
    on_now = sorted((a for a in shown.atom_set() if a.predicate == "on"), key=atom_key)
    before = start.atom_set()
    changed = tuple(Literal(a) for a in on_now if a not in before)
    if not changed:
        raise UserInputError("goal: no block is anywhere other than at the start: put the "
                             "blocks where they should end, then use it as the goal")
    goals = tuple(Literal(a) for a in on_now) if all_on else changed
    return ShownGoal(goals, changed)
