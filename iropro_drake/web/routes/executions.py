"""Executing a plan on the robot (live steps by SSE), stopping it, and its record."""

from __future__ import annotations

import asyncio
import logging

from fastapi import APIRouter, Request, status

from iropro_drake.errors import UserInputError
from iropro_drake.planning.plans import PlanStep
from iropro_drake.web import views
from iropro_drake.web.deps import SimDep, StoreDep
from iropro_drake.web.schemas import ERRORS, ExecutionOut, Id
from iropro_drake.web.simloop import PageEvent
from iropro_drake.web.store import Conflict
from iropro_drake.workcell.states import OutcomeStatus

router = APIRouter(prefix="/api", tags=["executions"], responses=ERRORS)
log = logging.getLogger(__name__)

FINAL_KINDS = (PageEvent.EXECUTION_DONE, PageEvent.STOPPED)
NOT_RECORDED = (PageEvent.PROGRESS, PageEvent.WORLD, PageEvent.DEMO)


class Recorder:
    """Saves the events of the running execution (runs in the simulation thread). It never
    leaves an execution "running": a final event, or an event it cannot save, ends it.
    ``starting`` lets one execute request at a time check and start (the other refused)."""

    def __init__(self, store):
        self.store = store
        self.execution_id: int | None = None
        self.starting = asyncio.Lock()

    def __call__(self, event: dict) -> None:
        eid = self.execution_id
        if eid is None or event["kind"] in NOT_RECORDED:
            return
        final = event["kind"] in FINAL_KINDS
        try:
            self.store.add_event(eid, event)
        except Exception:  # noqa: BLE001 - whatever failed, the flag must not stay set
            log.exception("could not record event %s of execution %s", event["kind"], eid)
            final = True
        if final:
            self.execution_id = None
            self._finish(eid, event)

    def abandon(self) -> None:
        """The robot is idle: an execution still recorded as running ended unseen."""
        eid, self.execution_id = self.execution_id, None
        if eid is not None:
            self._finish(eid, {"kind": "stopped", "text": "ended without a last event"})

    def _finish(self, eid: int, event: dict) -> None:
        ok = (event.get("data") or {}).get("ok", False)
        state = OutcomeStatus.DONE if ok else OutcomeStatus.FAILED
        if event["kind"] == PageEvent.STOPPED:
            state = OutcomeStatus.STOPPED
        try:
            self.store.finish_execution(eid, str(state), event.get("text", ""))
        except Exception:  # noqa: BLE001 - the record may be gone; the robot is free
            log.exception("could not finish execution %s", eid)


def _check_plan(store, plan_id: int):
    """The plan, its problem and the domain's library, if the plan can be executed."""
    plan = store.plan(plan_id)
    if not plan["ok"] or not plan["steps"]:
        raise UserInputError("plan_id: this plan has no steps to execute")
    problem = store.problem(plan["problem_id"])
    library, rows = views.library_of(store, problem["domain_id"])
    used = {PlanStep.parse(s).action for s in plan["steps"]}
    missing = sorted(used - {r.name for r in rows})
    if missing:
        raise UserInputError(f"plan_id: the plan uses actions no longer taught: {missing}")
    unexecutable = sorted(used & {r.name for r in rows if not r.action.executable})
    if unexecutable:
        raise UserInputError(f"plan_id: {', '.join(unexecutable)} has no taught motion")
    return plan, problem, library, rows


@router.post(
    "/plans/{plan_id}/execute", response_model=ExecutionOut, status_code=status.HTTP_202_ACCEPTED
)
async def execute(plan_id: Id, store: StoreDep, sim: SimDep, request: Request):
    """Start executing a plan; progress arrives as events (GET /api/events). One at a
    time: another execute while one runs is refused (409) before anything is written."""
    plan, problem, library, rows = _check_plan(store, plan_id)
    recorder: Recorder = sim.recorder
    async with recorder.starting:
        if await sim.busy():
            raise Conflict("plan_id: the robot is already executing a plan; stop it first")
        recorder.abandon()
        record = store.start_execution(plan_id)
        recorder.execution_id = record["id"]
        # the events of this execution say its steps in the words of its plan
        request.app.state.step_words = views.StepWords(library.domain(), views.arms_of(rows))
        try:
            await sim.execute(library, list(plan["steps"]), list(problem["goals"]))
        except Exception:
            recorder.execution_id = None
            store.finish_execution(record["id"], "failed", "could not start")
            raise
    return store.execution(record["id"])


@router.post("/stop")
async def stop(sim: SimDep, store: StoreDep) -> dict:
    """Stop the robot now (the current step is abandoned)."""
    await sim.stop()
    store.log("stop")
    return {"stopped": True}


@router.get("/executions/{execution_id}", response_model=ExecutionOut)
def get_execution(execution_id: Id, store: StoreDep):
    return store.execution(execution_id)
