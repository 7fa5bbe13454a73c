"""Hints and the plain words they are written in: facts as sentences a user reads."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

from iropro_drake.planning.model import Literal, is_variable
from iropro_drake.planning.reach import arm_of, is_reach
from iropro_drake.positions import marked_positions
from iropro_drake.robots import arm_words
from iropro_drake.world import Atom

ORDINALS = ("first", "second", "third", "fourth", "fifth", "sixth")


@dataclass(frozen=True)
class Hint:
    """One finding: ``code`` names the rule, ``message`` is what a non-programmer reads;
    the other fields name what is at fault so a GUI can highlight it (``step`` is the
    1-based plan step, for plan reviews); ``edits`` are the changes it suggests, each
    as the payload of an apply button."""

    code: str
    message: str
    action: str | None = None
    predicate: str | None = None
    object: str | None = None
    type: str | None = None
    fact: str | None = None
    step: int | None = None
    edits: tuple[dict, ...] = ()  # what an apply button sends, one per edit
    group: str | None = None  # what the user can do (``excuses.UserCan``)

    def __str__(self) -> str:
        return self.message


def say_object(name: str) -> str:
    """``posa`` -> "position A" (a marked position, by its name in the scene file),
    ``cube1`` -> "CUBE1", ``?to`` stays ``?to``."""
    if is_variable(name):
        return name
    scene_name = _scene_names().get(name)
    return f"position {scene_name}" if scene_name else name.upper()


@cache
def _scene_names() -> dict[str, str]:
    return {p.landmark: p.name for p in marked_positions()}


def say(literal: Literal | Atom) -> str:
    """A literal as a sentence: (on cube1 base1) -> "CUBE1 is on BASE1"."""
    lit = literal if isinstance(literal, Literal) else Literal(literal)
    args = [say_object(a) for a in lit.atom.args]
    neg = "" if lit.positive else " not"
    match lit.atom.predicate, len(args):
        case "on", 2:
            return f"{args[0]} is{neg} on {args[1]}"
        case "clear", 1:
            return f"nothing is on {args[0]}" if lit.positive else f"something is on {args[0]}"
        case "stackable", 2:
            return f"{args[0]} can{'' if lit.positive else 'not'} be stacked on {args[1]}"
        case "flat", 1:  # what the fact means to the user: something can go on top
            return f"{args[0]} has {'a' if lit.positive else 'no'} flat top to put things on"
        case "thin", 1:  # thin enough for the claw's fingers
            return f"the claw can{'' if lit.positive else 'not'} grip {args[0]}"
        case ("claw_can_hold" | "suction_can_hold") as predicate, 1:
            gripper = "the claw" if predicate == "claw_can_hold" else "the suction cup"
            return f"{gripper} can{'' if lit.positive else 'not'} hold {args[0]}"
        case predicate, 1 if is_reach(predicate):
            verb = "reaches" if lit.positive else "does not reach"
            return f"{arm_words(arm_of(predicate))} {verb} {args[0]}"
    text = f"{lit.atom.predicate}({', '.join(args)})"
    return text if lit.positive else f"not {text}"


def _supports(atoms) -> dict[str, str]:
    return {a.args[0]: a.args[1] for a in atoms if a.predicate == "on" and len(a.args) == 2}


def say_differences(expected, seen) -> list[str]:
    """Where the blocks stand in ``seen`` (what the camera sees) but not in ``expected``
    (what a plan expected), one sentence each: "BASE1 is on position M, not on B"."""
    want, have = _supports(expected), _supports(seen)
    found = []
    for block in sorted(set(want) | set(have)):
        if want.get(block) == have.get(block):
            continue
        if block not in have:
            found.append(
                f"{say_object(block)} is not seen (it should be on {say_object(want[block])})"
            )
        elif block not in want:
            found.append(
                f"{say_object(block)} is on {say_object(have[block])}, which was not expected"
            )
        else:
            found.append(
                f"{say_object(block)} is on {say_object(have[block])}, but it "
                f"should be on {say_object(want[block])}"
            )
    return found


def counted(count: int, noun: str) -> str:
    """"1 step", "2 steps": a number and its noun as a person writes them."""
    return f"{count} {noun}" if count == 1 else f"{count} {noun}s"


def ordinal(index: int) -> str:
    return ORDINALS[index] if index < len(ORDINALS) else f"number {index + 1}"
