"""What the workcell's calls return (plain data, no Drake)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

from iropro_drake.errors import UserInputError
from iropro_drake.planning.plans import PlanStep
from iropro_drake.planning.words import Hint
from iropro_drake.workcell.execution import Event
from iropro_drake.workcell.states import EXIT_CODES, FailureKind, OutcomeStatus
from iropro_drake.world import WorldState


class ReachError(UserInputError):
    """A pose or landmark the arm cannot reach (exit code: ``FailureKind.UNREACHABLE``'s)."""

    exit_code = EXIT_CODES[FailureKind.UNREACHABLE]


@dataclass(frozen=True)
class Outcome:
    """How a replay or an execution ended: ``ok`` only when the camera saw it done;
    ``failure`` says why not (None when done)."""

    ok: bool
    status: OutcomeStatus
    reason: str | None
    failure: FailureKind | None = None
    events: tuple[Event, ...] = ()
    sim_seconds: float = 0.0
    wall_seconds: float = 0.0
    replans: int = 0
    steps: tuple[str, ...] = ()


@dataclass(frozen=True)
class PlanResult:
    """A plan from what the camera sees, or why there is none (``reason``, ``hints``;
    ``failure`` is then ``FailureKind.UNSOLVABLE``)."""

    ok: bool
    steps: tuple[PlanStep, ...] = ()
    seconds: float = 0.0
    reason: str | None = None
    hints: tuple[Hint, ...] = ()  # most useful first
    domain_pddl: str = ""
    problem_pddl: str = ""
    world: WorldState | None = None
    reach: Mapping[str, Sequence[str]] = field(default_factory=dict)

    @property
    def failure(self) -> FailureKind | None:
        return None if self.ok else FailureKind.UNSOLVABLE
