"""What each gripper can hold, from its geometry and the block models (no Drake).

A claw (two fingers; the default geometry ``CLAW`` closes its pads from 0.0766 m to
0.035 m apart; each robot's scenario gives its own, ``robots.RobotNames.claw``) holds a
block whose narrow side fits between the open pads with room to get around it and stops
them before they meet. The suction cup seals only on a flat top (``blocks.TopFace``; a
ridge has none) and pulls with at most ``SUCTION_MAX_FORCE``: it holds a block with a
flat top it can lift. These are system knowledge, like reach: the planner gets them as
facts, the user does not edit them.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

from iropro_drake.knowledge.blocks import BlockModel, block_model

# Default claw geometry (the first robot's claw): opening between the pads = CLOSED + q_l + q_r.
CLAW_CLOSED_OPENING = 0.035
CLAW_FINGER_TRAVEL = 0.0208
CLAW_FULL_OPENING = CLAW_CLOSED_OPENING + 2 * CLAW_FINGER_TRAVEL  # 0.0766
CLAW_HELD_GAP = 0.002  # pads stopped this far short of the command and of closed: a hold
CLAW_CLEARANCE = 0.003  # each side of a block between the open pads, to get around it
SUCTION_MAX_FORCE = 12.0  # N, pulling the sealed surface into the cup
GRAVITY = 9.81



@dataclass(frozen=True)
class ClawGeometry:
    """A claw's pads: ``closed_opening`` apart when shut on nothing, each finger moving
    0..``finger_travel`` (m), so the opening is closed + q_1 + q_2."""

    closed_opening: float = CLAW_CLOSED_OPENING
    finger_travel: float = CLAW_FINGER_TRAVEL

    @property
    def full_opening(self) -> float:
        return self.closed_opening + 2 * self.finger_travel


CLAW = ClawGeometry()

GRIPPERS = ("claw", "suction")
GRIPPER_WORDS = {"claw": "the claw", "suction": "the suction cup"}


def why_not_held(gripper: str, model: BlockModel, claw: ClawGeometry = CLAW) -> str | None:
    """Why ``gripper`` cannot hold a block of ``model`` ("its top has a ridge"), or None
    when it can; a claw of the ``claw`` geometry (the robot's)."""
    if gripper == "claw":
        width = min(model.dims[:2])
        widest = claw.full_opening - 2 * CLAW_CLEARANCE
        if width > widest:
            return (f"it is {width * 100:.1f} cm across; the claw opens round "
                    f"{widest * 100:.1f} cm at most")
        if width <= claw.closed_opening + CLAW_HELD_GAP:
            return f"it is {width * 100:.1f} cm across; the claw's pads close past it"
        return None
    if gripper == "suction":
        if model.top is None:
            return "its top has a ridge, no flat face for the cup to seal on"
        if model.mass * GRAVITY > SUCTION_MAX_FORCE:
            most = SUCTION_MAX_FORCE / GRAVITY
            return f"it weighs {model.mass:.2f} kg; the cup lifts {most:.1f} kg at most"
        return None
    raise ValueError(f"unknown gripper {gripper!r} (grippers: {', '.join(GRIPPERS)})")


def holdable(grippers: Iterable[str], objects: Mapping[str, str],
             claw: ClawGeometry = CLAW) -> dict[str, list[str]]:
    """For each gripper, the objects (name -> type) it can hold, sorted (a claw of the
    ``claw`` geometry). A type with no block model (a block seen only in part) is not
    refused: nothing is known against it."""
    held = {}
    for gripper in grippers:
        held[gripper] = sorted(name for name, kind in objects.items()
                               if _why_not(gripper, kind, claw) is None)
    return held


def refusals(gripper: str, objects: Mapping[str, str],
             claw: ClawGeometry = CLAW) -> dict[str, str]:
    """The objects ``gripper`` cannot hold, with why (for hints)."""
    found = {}
    for name, kind in sorted(objects.items()):
        why = _why_not(gripper, kind, claw)
        if why is not None:
            found[name] = why
    return found


def block_reason(gripper: str, kind: str, claw: ClawGeometry = CLAW) -> str | None:
    """Why ``gripper`` cannot hold a block of type ``kind``; None if it can (or the type
    has no model)."""
    return _why_not(gripper, kind, claw)


def _why_not(gripper: str, kind: str, claw: ClawGeometry) -> str | None:
    try:
        model = block_model(kind)
    except KeyError:
        return None
    return why_not_held(gripper, model, claw)


def holders(kind: str, grippers: Sequence[str] = GRIPPERS,
            claw: ClawGeometry = CLAW) -> list[str]:
    """The grippers that can hold a block of type ``kind``."""
    return [g for g in grippers if _why_not(g, kind, claw) is None]
