"""The one execution-state tracker alone (plain events in, an immutable state out): steps
counted from 1, a mismatch then a replan (statuses start again, one replan counted), the
end with its failure kind; events before any execution or after its end change nothing."""

from __future__ import annotations

import dataclasses

import pytest

from iropro_drake.workcell.execution import Event
from iropro_drake.workcell.progress import EventHub, outcome_of, track
from iropro_drake.workcell.states import EventKind, FailureKind, OutcomeStatus, StepStatus


def event(kind, index=None, **data) -> Event:
    return Event(kind, 1.0, f"{kind} happened", index, data)


def test_an_execution_is_tracked_step_by_step_and_through_a_replan():
    state = None
    for e in (event("perceived"), event("started", steps=["(move a b c)"]),
              event("step_started", 0, step="(move a b c)"), event("step_done", 0),
              event("mismatch", 0), event("replanned", plan=["(move a d c)"]),
              event("step_started", 0, step="(move a d c)"), event("verified", 0),
              event("done")):
        state = track(state, e)
    assert state.steps == ("(move a d c)",) and state.replans == 1
    assert state.status == ((1, StepStatus.VERIFIED),)
    assert not state.running and state.ok and state.outcome is OutcomeStatus.DONE
    assert state.as_dict() == {"steps": ["(move a d c)"], "current": 1,
                               "status": {"1": "verified"}, "running": False, "ok": True,
                               "text": "done happened", "replans": 1, "failure": None}
    with pytest.raises(dataclasses.FrozenInstanceError):
        state.running = True
    assert track(state, event("failed", 0)) is state  # after the end: nothing changes
    outcome = outcome_of(state, now=3.0)
    assert outcome.ok and outcome.steps == ("(move a b c)", "(move a d c)")
    assert outcome.sim_seconds == pytest.approx(2.0) and len(outcome.events) == 9 - 1


def test_a_failure_carries_its_kind_and_the_failed_step():
    hub = EventHub()
    heard = []
    hub.subscribe(heard.append)
    hub.emit(EventKind.FAILED, 0.5, "failed: too early")  # no execution yet: not tracked
    assert hub.execution is None and len(heard) == 1
    hub.emit(EventKind.STARTED, 1.0, "executing 2 step(s)", data={"steps": ["(a)", "(b)"]})
    hub.emit(EventKind.STEP_STARTED, 1.1, "step 2 of 2", 1, {"step": "(b)"})
    hub.emit(EventKind.FAILED, 2.0, "failed: out of reach", 1,
             {"failure": FailureKind.UNREACHABLE, "reason": "out of reach"})
    state = hub.execution
    assert state.status == ((2, StepStatus.FAILED),) and state.current == 2
    assert state.failure is FailureKind.UNREACHABLE and state.reason == "out of reach"
    outcome = outcome_of(state, now=2.0)
    assert outcome.status is OutcomeStatus.FAILED and outcome.failure is FailureKind.UNREACHABLE
    assert [e.kind for e in heard][-1] is EventKind.FAILED


def test_an_event_kind_is_one_of_the_enum():
    assert Event("verified", 0.0, "ok").kind is EventKind.VERIFIED
    with pytest.raises(ValueError):
        Event("verifed", 0.0, "typo")
