"""What the workcell's calls return (plain data, no Drake)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

from iropro_drake.errors import UserInputError
from iropro_drake.planning.plans import PlanStep
from iropro_drake.workcell.execution import Event
from iropro_drake.world import WorldState

REACH_EXIT_CODE = 7


class ReachError(UserInputError):
    """A pose or landmark the arm cannot reach (exit code 7)."""

    exit_code = REACH_EXIT_CODE


@dataclass(frozen=True)
class Outcome:
    """How a replay or an execution ended: ``ok`` only when the camera saw it done."""

    ok: bool
    status: str  # done failed stopped
    reason: str | None
    events: tuple[Event, ...] = ()
    sim_seconds: float = 0.0
    wall_seconds: float = 0.0
    replans: int = 0
    steps: tuple[str, ...] = ()


@dataclass(frozen=True)
class PlanResult:
    ok: bool
    steps: tuple[PlanStep, ...] = ()
    seconds: float = 0.0
    reason: str | None = None
    hints: tuple = ()  # planning.words.Hint (str() is the message)
    domain_pddl: str = ""
    problem_pddl: str = ""
    world: WorldState | None = None
    reach: Mapping[str, Sequence[str]] = field(default_factory=dict)
