"""Where the execution stands, folded from the workcell's events (plain data, no Drake).

The one tracker of an execution's state: each workcell sends its events through an
``EventHub``, which keeps ``ExecutionState`` up to date (``track``) before its
subscribers hear of them; the web server shows that state as it is, and the
``Outcome`` of an execution is made from it.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from iropro_drake.workcell.execution import Event
from iropro_drake.workcell.results import Outcome
from iropro_drake.workcell.states import EventKind, FailureKind, OutcomeStatus, StepStatus

STEP_EVENTS = {
    EventKind.STEP_STARTED: StepStatus.RUNNING,
    EventKind.STEP_DONE: StepStatus.DONE,
    EventKind.VERIFIED: StepStatus.VERIFIED,
    EventKind.MISMATCH: StepStatus.NOT_AS_EXPECTED,
    EventKind.GRASP_MISSED: StepStatus.NOT_AS_EXPECTED,
}


@dataclass(frozen=True)
class ExecutionState:
    """An execution (or replay) from its ``started`` event on: the plan's steps (PDDL),
    the one running (from 1), each step's status, and how it ended."""

    steps: tuple[str, ...] = ()
    current: int = 1
    status: tuple[tuple[int, StepStatus], ...] = ()  # (step from 1, status), in order
    running: bool = True
    ok: bool | None = None
    text: str = ""
    replans: int = 0
    outcome: OutcomeStatus | None = None
    failure: FailureKind | None = None
    reason: str | None = None
    events: tuple[Event, ...] = ()
    started_at: float = 0.0
    started_wall: float = 0.0

    def with_status(self, step: int, status: StepStatus) -> ExecutionState:
        kept = tuple((n, s) for n, s in self.status if n != step)
        return dataclasses.replace(self, status=(*kept, (step, status)))

    def as_dict(self) -> dict[str, Any]:
        """What the page shows (JSON): steps, current, status {"n": status}, running,
        ok, text, replans, failure."""
        return {"steps": list(self.steps), "current": self.current,
                "status": {str(n): str(s) for n, s in self.status}, "running": self.running,
                "ok": self.ok, "text": self.text, "replans": self.replans,
                "failure": None if self.failure is None else str(self.failure)}


def track(state: ExecutionState | None, event: Event) -> ExecutionState | None:
    """The execution state after ``event`` (None before the first execution)."""
    kind = event.kind
    if kind is EventKind.STARTED:
        return ExecutionState(steps=tuple(event.data.get("steps", ())), text=event.text,
                              events=(event,), started_at=event.time,
                              started_wall=time.perf_counter())
    if state is None or not state.running:
        return state
    state = dataclasses.replace(state, events=(*state.events, event))
    if kind in STEP_EVENTS and event.step is not None:
        state = state.with_status(event.step + 1, STEP_EVENTS[kind])
        if kind is EventKind.STEP_STARTED:
            state = dataclasses.replace(state, current=event.step + 1, text=event.text)
    elif kind in (EventKind.PLANNED, EventKind.REPLANNED):
        state = dataclasses.replace(state, steps=tuple(event.data.get("plan", ())), status=(),
                                    current=1, text=event.text,
                                    replans=state.replans + (kind is EventKind.REPLANNED))
    elif kind is EventKind.FAILED:
        if event.step is not None and event.step < len(state.steps):
            state = state.with_status(event.step + 1, StepStatus.FAILED)
        failure = event.data.get("failure", FailureKind.NOT_AS_EXPECTED)
        state = _ended(state, event, OutcomeStatus.FAILED, FailureKind(failure),
                       event.data.get("reason", event.text))
    elif kind is EventKind.DONE:
        state = _ended(state, event, OutcomeStatus.DONE, None, None)
    elif kind is EventKind.STOPPED:
        state = _ended(state, event, OutcomeStatus.STOPPED, FailureKind.STOPPED, event.text)
    return state


def _ended(state: ExecutionState, event: Event, outcome: OutcomeStatus,
           failure: FailureKind | None, reason: str | None) -> ExecutionState:
    return dataclasses.replace(state, running=False, ok=outcome is OutcomeStatus.DONE,
                               text=event.text, outcome=outcome, failure=failure,
                               reason=reason)


def outcome_of(state: ExecutionState, now: float) -> Outcome:
    """The ``Outcome`` of an execution that has ended."""
    steps = tuple(e.data.get("step", "") for e in state.events
                  if e.kind is EventKind.STEP_STARTED)
    collateral = tuple(d["text"] for e in state.events if e.kind is EventKind.COLLATERAL
                       for d in e.data.get("disturbances", ()))
    return Outcome(bool(state.ok), state.outcome or OutcomeStatus.FAILED, state.reason,
                   state.failure, state.events, now - state.started_at,
                   time.perf_counter() - state.started_wall, state.replans, steps, collateral)


Subscriber = Callable[[Event], None]


class EventHub:
    """A workcell's events: tracked (``execution``), then handed to each subscriber."""

    def __init__(self):
        self._subscribers: list[Subscriber] = []
        self.execution: ExecutionState | None = None

    def subscribe(self, callback: Subscriber) -> None:
        self._subscribers.append(callback)

    def unsubscribe(self, callback: Subscriber) -> None:
        self._subscribers.remove(callback)

    def publish(self, event: Event) -> None:
        self.execution = track(self.execution, event)
        for callback in list(self._subscribers):
            callback(event)

    def emit(self, kind: EventKind, now: float, text: str, step: int | None = None,
             data: Mapping[str, Any] | None = None) -> Event:
        event = Event(kind, now, text, step, dict(data or {}))
        self.publish(event)
        return event


class Tracked:
    """A workcell's events, execution state and outcome, through its ``_hub`` (an
    ``EventHub``): what both workcells share of ``WorkcellAPI``."""

    _hub: EventHub
    time: float

    def subscribe(self, callback: Subscriber) -> None:
        self._hub.subscribe(callback)

    def unsubscribe(self, callback: Subscriber) -> None:
        self._hub.unsubscribe(callback)

    @property
    def execution(self) -> ExecutionState | None:
        """Where the latest execution (or replay) stands, from its events."""
        return self._hub.execution

    def outcome(self) -> Outcome | None:
        """How the latest execution (or replay) ended; None while it runs, or before any."""
        ex = self.execution
        return None if ex is None or ex.running else outcome_of(ex, self.time)
