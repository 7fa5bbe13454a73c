"""A problem's goal shown, not typed: the user sets the blocks as they should end (by
hand: a block put on a position or another block), presses "Use this as the goal", and
the proposed goal rows (the ``on`` relations that changed, or all) replace the problem's
goals, editable as typed ones; then the table goes back to the start."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter
from pydantic import BaseModel, Field

from iropro_drake.web import actions as docs
from iropro_drake.web import views
from iropro_drake.web.deps import SimDep, StoreDep
from iropro_drake.web.schemas import ERRORS, Id, Strict, WorldOut

router = APIRouter(prefix="/api", tags=["problems"], responses=ERRORS)
LandmarkName = Annotated[str, Field(min_length=1, max_length=64, pattern=r"^[a-z][a-z0-9_]*$")]


class PutOnIn(Strict):
    block: LandmarkName
    on: LandmarkName


class UseGoalIn(Strict):
    all_on: bool = False  # every on relation shown, not only those that changed


class ShownGoalOut(BaseModel):
    goals: list[dict]  # {pddl, text}
    changed: list[str]
    world: WorldOut  # the table back at the start


async def _table(problem_id: int, store, sim, op: str, what: str, **args) -> dict:
    """Run ``op`` of the goal showing; the table as the camera sees it then."""
    store.problem(problem_id)
    world = await sim.show_goal(op, **args)
    store.log("show the goal", what)
    return views.world_out(docs.world_json(world))


@router.post("/problems/{problem_id}/show_goal/start", response_model=WorldOut)
async def start(problem_id: Id, store: StoreDep, sim: SimDep):
    """Remember the table as it is (the start); then set the blocks as they should end."""
    return await _table(problem_id, store, sim, "start", "started")


@router.post("/problems/{problem_id}/show_goal/put", response_model=WorldOut)
async def put(problem_id: Id, body: PutOnIn, store: StoreDep, sim: SimDep):
    """Set a block down on a position or another block, by hand (not by the robot)."""
    return await _table(problem_id, store, sim, "put_on", f"{body.block} on {body.on} by hand",
                        block=body.block, support=body.on)


@router.post("/problems/{problem_id}/show_goal/use", response_model=ShownGoalOut)
async def use(problem_id: Id, body: UseGoalIn, store: StoreDep, sim: SimDep):
    """Perceive the arrangement, make its on relations the goal rows, put the table back."""
    row = store.problem(problem_id)
    shown = await sim.show_goal("use", all_on=body.all_on)
    domain, _ = views.domain_of(store, row["domain_id"])
    world = await sim.perceive()
    docs.check_goals(domain, world, list(shown.texts()))
    store.update_problem(problem_id, goals=list(shown.texts()), what="goal shown")
    store.log("use as the goal", "; ".join(shown.words()), row["domain_id"])
    return {"goals": [{"pddl": g.to_pddl(), "text": docs.sentence(g)} for g in shown.goals],
            "changed": [g.to_pddl() for g in shown.changed],
            "world": views.world_out(docs.world_json(world))}


@router.post("/problems/{problem_id}/show_goal/cancel", response_model=WorldOut)
async def cancel(problem_id: Id, store: StoreDep, sim: SimDep):
    """Every block back where it stood at the start."""
    return await _table(problem_id, store, sim, "cancel", "cancelled")
