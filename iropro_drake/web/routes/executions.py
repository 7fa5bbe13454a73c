"""Executing a plan on the robot (live steps by SSE), stopping it, and its record."""

from __future__ import annotations

from fastapi import APIRouter, status

from iropro_drake.errors import UserInputError
from iropro_drake.planning.plans import PlanStep
from iropro_drake.web import views
from iropro_drake.web.deps import SimDep, StoreDep
from iropro_drake.web.schemas import ERRORS, ExecutionOut, Id

router = APIRouter(prefix="/api", tags=["executions"], responses=ERRORS)

FINAL_KINDS = {"execution_done": "done", "stopped": "stopped"}


class Recorder:
    """Saves the events of the running execution (runs in the simulation thread)."""

    def __init__(self, store):
        self.store = store
        self.execution_id: int | None = None

    def __call__(self, event: dict) -> None:
        eid = self.execution_id
        if eid is None or event["kind"] in ("progress", "world", "demo"):
            return
        self.store.add_event(eid, event)
        if event["kind"] in FINAL_KINDS:
            ok = event["data"].get("ok", False)
            state = "stopped" if event["kind"] == "stopped" else ("done" if ok else "failed")
            self.store.finish_execution(eid, state, event["text"])
            self.execution_id = None


@router.post(
    "/plans/{plan_id}/execute", response_model=ExecutionOut, status_code=status.HTTP_202_ACCEPTED
)
async def execute(plan_id: Id, store: StoreDep, sim: SimDep):
    """Start executing a plan; progress arrives as events (GET /api/events)."""
    plan = store.plan(plan_id)
    if not plan["ok"] or not plan["steps"]:
        raise UserInputError("plan_id: this plan has no steps to execute")
    problem = store.problem(plan["problem_id"])
    library, rows = views.library_of(store, problem["domain_id"])
    used = {PlanStep.parse(s).action for s in plan["steps"]}
    missing = sorted(used - {r.name for r in rows})
    if missing:
        raise UserInputError(f"plan_id: the plan uses actions no longer taught: {missing}")
    unexecutable = [r.name for r in rows if not r.action.executable]
    if used & set(unexecutable):
        raise UserInputError(
            f"plan_id: {', '.join(sorted(used & set(unexecutable)))} has no taught motion"
        )
    recorder: Recorder = sim.recorder
    if recorder.execution_id is not None or await sim.busy():
        raise UserInputError("plan_id: the robot is already executing a plan; stop it first")
    record = store.start_execution(plan_id)
    recorder.execution_id = record["id"]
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
