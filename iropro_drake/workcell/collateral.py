"""Collateral damage: what a step moved that it should not have touched (no Drake).

After each step the whole table is compared with the table before it, not only the
step's effects: a block the step does not move (by its effects) that left its support,
moved more than ``MOVED_M`` on it, or is no longer seen, is a ``Disturbance`` told in
plain words — "while moving CUBE2, ROOF2 was knocked off BASE1; it now lies between M
and B". A block carried along on one the step moves is not collateral.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from enum import StrEnum

from iropro_drake.planning.words import say_object
from iropro_drake.vocabulary import POSITION_TYPE
from iropro_drake.world import Atom, Landmark, WorldState

MOVED_M = 0.015  # farther than this on the same support is a push, not perception noise
NEXT_TO_M = 0.15  # a block on the table this near a marked position is "next to" it


class Change(StrEnum):
    KNOCKED_OFF = "knocked_off"  # it left what it stood on
    PUSHED = "pushed"  # same support, moved more than MOVED_M
    GONE = "gone"  # the camera no longer sees it


@dataclass(frozen=True)
class Disturbance:
    """One block the step should not have touched that changed; ``text`` says it all."""

    block: str
    change: Change
    was_on: str | None
    now_on: str | None
    shift_m: float
    text: str
    renamed: str | None = None  # the name the camera gives it now, if another

    def as_dict(self) -> dict:
        return {"block": self.block, "change": str(self.change), "was_on": self.was_on,
                "now_on": self.now_on, "shift_m": round(self.shift_m, 3), "text": self.text,
                "renamed": self.renamed}


def supports(atoms: Iterable[Atom]) -> dict[str, str]:
    return {a.args[0]: a.args[1] for a in atoms if a.predicate == "on" and len(a.args) == 2}


def moved_by(before: Iterable[Atom], expected: Iterable[Atom]) -> frozenset[str]:
    """The blocks a step moves by its effects: those whose support it changes."""
    was, will = supports(before), supports(expected)
    return frozenset(b for b in set(was) | set(will) if was.get(b) != will.get(b))


def disturbances(before: WorldState, after: WorldState, moved: Iterable[str], *,
                 moving: str = "", tolerance: float = MOVED_M) -> tuple[Disturbance, ...]:
    """Blocks other than ``moved`` (and what they carry) that changed between the two
    perceptions, by block name; ``moving`` names the step in the sentences."""
    was_on, now_on = supports(before.atoms), supports(after.atoms)
    spared = _carried(set(moved), was_on, now_on)
    old = {lm.name: lm for lm in _blocks(before)}
    new = {lm.name: lm for lm in _blocks(after)}
    renamed = _renamed(old, new, spared)
    positions = [lm for lm in after.landmarks if lm.type == POSITION_TYPE]
    found = []
    for name in sorted(set(old) - spared):
        seen_as = renamed.get(name, name)
        now = new.get(seen_as)
        support = now_on.get(seen_as) if now is not None else None
        shift = _distance(old[name], now) if now is not None else math.inf
        if now is not None and support == was_on.get(name) and shift <= tolerance:
            continue
        change = (Change.GONE if now is None else
                  Change.KNOCKED_OFF if support != was_on.get(name) else Change.PUSHED)
        text = _sentence(name, change, was_on.get(name), support, shift, now, positions)
        if seen_as != name:
            text += f" (the camera now calls it {say_object(seen_as)})"
        if moving:
            text = f"while {moving}, {text}"
        found.append(Disturbance(name, change, was_on.get(name), support,
                                 shift, text, seen_as if seen_as != name else None))
    return tuple(found)


def _blocks(world: WorldState) -> list[Landmark]:
    return [lm for lm in world.landmarks if lm.type != POSITION_TYPE]


def _carried(moved: set[str], was_on: Mapping[str, str], now_on: Mapping[str, str]) -> set[str]:
    """``moved`` and every block standing (before and after) on one of them, up the stack."""
    spared = set(moved)
    grew = True
    while grew:
        grew = False
        for block, support in was_on.items():
            if block not in spared and support in spared and now_on.get(block) == support:
                spared.add(block)
                grew = True
    return spared


def _renamed(old: Mapping[str, Landmark], new: Mapping[str, Landmark],
             spared: set[str]) -> dict[str, str]:
    """A block no longer seen under its name, paired with the nearest block seen under a
    name the table did not have before (a toppled block can look like another type)."""
    lost = sorted(n for n in old if n not in new and n not in spared)
    fresh = {n for n in new if n not in old}
    pairs = {}
    for name in lost:
        if not fresh:
            break
        nearest = min(sorted(fresh), key=lambda n: _distance(old[name], new[n]))
        pairs[name] = nearest
        fresh.discard(nearest)
    return pairs


def _distance(a: Landmark, b: Landmark) -> float:
    return math.dist(a.pose.xyz, b.pose.xyz)


def _sentence(name: str, change: Change, was: str | None, now: str | None, shift: float,
              landmark: Landmark | None, positions: list[Landmark]) -> str:
    block = say_object(name)
    if change is Change.GONE:
        off = f"knocked off {say_object(was)}" if was else "moved"
        return f"{block} was {off} and the camera no longer sees it (it may be off the table)"
    where = _where(now, landmark, positions)
    if change is Change.PUSHED:
        return f"{block} was pushed {shift * 100:.0f} cm; it now lies {where}"
    off = f"knocked off {say_object(was)}" if was else "moved"
    return f"{block} was {off}; it now lies {where}"


def _where(support: str | None, landmark: Landmark, positions: list[Landmark]) -> str:
    """Where a block lies, in words: on what holds it, else by the marked positions."""
    if support is not None:
        return f"on {say_object(support)}"
    xy = landmark.pose.xyz[:2]
    ranked = sorted(positions, key=lambda p: math.dist(xy, p.pose.xyz[:2]))
    if not ranked:
        return "on the table"
    first = ranked[0]
    if len(ranked) > 1 and _between(xy, first.pose.xyz[:2], ranked[1].pose.xyz[:2]):
        return f"between {_letter(first.name)} and {_letter(ranked[1].name)}"
    distance = math.dist(xy, first.pose.xyz[:2])
    if distance <= NEXT_TO_M:
        return f"on the table next to {say_object(first.name)}"
    return f"on the table {distance * 100:.0f} cm from {say_object(first.name)}"


def _between(xy, a, b) -> bool:
    """xy lies over the middle of the segment a-b, near it (a third of its length)."""
    ab = (b[0] - a[0], b[1] - a[1])
    length2 = ab[0] ** 2 + ab[1] ** 2
    if length2 < 1e-9:
        return False
    t = ((xy[0] - a[0]) * ab[0] + (xy[1] - a[1]) * ab[1]) / length2
    off = abs((xy[0] - a[0]) * ab[1] - (xy[1] - a[1]) * ab[0]) / math.sqrt(length2)
    return 0.2 <= t <= 0.8 and off <= math.sqrt(length2) / 3.0


def _letter(position: str) -> str:
    """``posm`` -> "M" (the marked position's scene name); other landmarks as said."""
    said = say_object(position)
    return said.removeprefix("position ")


def after_step(before: WorldState, expected: Iterable[Atom],
               after: WorldState) -> tuple[Disturbance, ...]:
    """What a step that should leave ``expected`` changed besides: the blocks it moves
    are those whose support ``expected`` changes from ``before``."""
    moved = moved_by(before.atoms, expected)
    blocks = sorted(b for b in moved if b in {lm.name for lm in _blocks(before)})
    moving = "moving " + " and ".join(say_object(b) for b in blocks) if blocks else ""
    return disturbances(before, after, moved, moving=moving)
