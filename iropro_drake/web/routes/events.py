"""Live events by Server-Sent Events, and a snapshot for a page that (re)connects."""

from __future__ import annotations

import asyncio
import json
from collections.abc import AsyncIterable

from fastapi import APIRouter, Request
from fastapi.sse import EventSourceResponse, ServerSentEvent

from iropro_drake.web import views
from iropro_drake.web.deps import SimDep
from iropro_drake.web.schemas import ERRORS

router = APIRouter(prefix="/api", tags=["events"], responses=ERRORS)
KEEPALIVE_S = 5.0


def words_of(request: Request) -> views.StepWords:
    """The words of the plan executing (or executed) last."""
    return request.app.state.step_words


@router.get("/snapshot")
def snapshot(sim: SimDep, request: Request) -> dict:
    """The simulation's state now: time, the long command running, the last perceived
    world, the demonstration, the execution (steps and their status)."""
    return views.snapshot_out(sim.snapshot().as_dict(), words_of(request))


@router.get("/events", response_class=EventSourceResponse)
async def events(request: Request, sim: SimDep) -> AsyncIterable[ServerSentEvent]:
    queue = sim.subscribe()
    try:
        words = words_of(request)
        hello = {"kind": "hello", "snapshot": views.snapshot_out(sim.snapshot().as_dict(), words)}
        yield ServerSentEvent(raw_data=json.dumps(hello))
        while not await request.is_disconnected():
            try:
                event = await asyncio.wait_for(queue.get(), KEEPALIVE_S)
            except TimeoutError:
                yield ServerSentEvent(comment="keep-alive")
                continue
            said = views.event_out(event, words_of(request))
            yield ServerSentEvent(raw_data=json.dumps(said), id=str(event["id"]))
    finally:
        sim.unsubscribe(queue)
