"""Taught actions: list, edit (conditions, types, name; undo/redo), copy, delete, the
keyframe steps, "Try it"; and the demonstration that teaches a new one."""

from __future__ import annotations

from fastapi import APIRouter, Response, status

from iropro_drake.errors import UserInputError
from iropro_drake.web import actions as docs
from iropro_drake.web import views
from iropro_drake.web.deps import SimDep, StoreDep
from iropro_drake.web.schemas import (
    ERRORS,
    ActionDetail,
    ActionOut,
    CopyIn,
    DemoStartIn,
    DemoStartOut,
    EditIn,
    FinishIn,
    GripperIn,
    Id,
    JogIn,
    MoveAboveIn,
    PoseOut,
    ProgramEditIn,
    RelaxIn,
    SavedPoseOut,
    TryIn,
)
from iropro_drake.web.store import Conflict

router = APIRouter(prefix="/api", tags=["actions"], responses=ERRORS)


def _require_free_name(domain, name: str) -> None:
    if any(a.name == name for a in domain.actions):
        raise Conflict(f"name: there is already an action called {name!r}")


def _detail(store, action_id: int) -> dict:
    row = store.action(action_id)
    domain, _ = views.domain_of(store, row.domain_id)
    return views.action_out(domain, row, detail=True, store=store)


@router.get("/domains/{domain_id}/actions", response_model=list[ActionOut])
def list_actions(domain_id: Id, store: StoreDep):
    domain, rows = views.domain_of(store, domain_id)
    return [views.action_out(domain, r) for r in rows]


@router.get("/actions/{action_id}", response_model=ActionDetail)
def get_action(action_id: Id, store: StoreDep):
    return _detail(store, action_id)


@router.post("/actions/{action_id}/edits", response_model=ActionDetail)
def edit_action(action_id: Id, body: EditIn, store: StoreDep):
    row = store.action(action_id)
    domain, _ = views.domain_of(store, row.domain_id)
    fields = body.model_dump(exclude={"op"})
    if body.op in ("add_precondition", "remove_precondition", "negate_precondition") or (
        body.op in ("add_effect", "remove_effect")
    ):
        if not body.literal:
            raise UserInputError("literal: write the condition, e.g. (clear ?to)")
    if body.op == "set_type" and not (body.parameter and body.type):
        raise UserInputError("parameter: choose a parameter and its new type")
    if body.op == "rename" and not body.name:
        raise UserInputError("name: give the new name")
    if body.op == "rename" and body.name != row.name:
        _require_free_name(domain, body.name)
    new, note = docs.apply_edit(domain, row.data, body.op, **fields)
    store.edit_action(action_id, new, note, name=new["name"], based_on=row.version)
    return _detail(store, action_id)


@router.post("/actions/{action_id}/undo", response_model=ActionDetail)
def undo(action_id: Id, store: StoreDep):
    store.move_version(action_id, -1)
    return _detail(store, action_id)


@router.post("/actions/{action_id}/redo", response_model=ActionDetail)
def redo(action_id: Id, store: StoreDep):
    store.move_version(action_id, +1)
    return _detail(store, action_id)


@router.post(
    "/actions/{action_id}/copy", response_model=ActionDetail, status_code=status.HTTP_201_CREATED
)
def copy_action(action_id: Id, body: CopyIn, store: StoreDep):
    row = store.action(action_id)
    domain, _ = views.domain_of(store, row.domain_id)
    from iropro_drake.planning import edits

    _require_free_name(domain, body.name)
    copied = edits.copy_action(domain, row.name, body.name).action(body.name)
    new = store.add_action(row.domain_id, body.name, docs.with_action(row.data, copied), "copied")
    return _detail(store, new.id)


@router.delete("/actions/{action_id}", status_code=status.HTTP_204_NO_CONTENT)
def delete_action(action_id: Id, store: StoreDep):
    store.delete_action(action_id)
    return Response(status_code=status.HTTP_204_NO_CONTENT)


@router.post("/actions/{action_id}/program", response_model=ActionDetail)
def edit_program(action_id: Id, body: ProgramEditIn, store: StoreDep):
    row = store.action(action_id)
    new = docs.edit_program(row.data, body.op, body.index, body.to, body.anchor)
    what = {"delete": "deleted", "move": "moved", "reanchor": "re-anchored"}[body.op]
    store.edit_action(action_id, new, f"{what} step {body.index + 1}", based_on=row.version)
    return _detail(store, action_id)


@router.post("/actions/{action_id}/try")
async def try_action(action_id: Id, body: TryIn, store: StoreDep, sim: SimDep) -> dict:
    """Replay the action on the table as it is now (its taught landmarks by default)."""
    row = store.action(action_id)
    if not row.data.get("program"):
        raise UserInputError("program: this action has no taught motion to try")
    base = store.domain(row.domain_id)["base_pddl"]
    library = sim.library(base, [r.data for r in store.actions(row.domain_id)])
    outcome = await sim.replay(library, row.data, body.binding or sim.taught_binding(row.data))
    store.log("try action", f"{row.name}: {'ok' if outcome.get('ok') else outcome}", row.domain_id)
    return outcome


# ---------------------------------------------------------------------- demonstration


@router.post("/demo/start", response_model=DemoStartOut, tags=["demonstration"])
async def start_demo(body: DemoStartIn, sim: SimDep, store: StoreDep):
    """Perceive the table (the world before) and start recording with ``arm``."""
    world = await sim.start_demo(body.arm, "action")
    store.log("start demonstration", f"{body.arm} arm")
    return {**views.world_out(docs.world_json(world)), "relaxed": sim.state["demo"]["relaxed"]}


@router.post("/demo/relax", tags=["demonstration"])
async def relax(body: RelaxIn, sim: SimDep, store: StoreDep) -> dict:
    await sim.set_relaxed(body.relaxed)
    store.log("relax arm" if body.relaxed else "hold arm")
    return {"relaxed": body.relaxed}


@router.post("/demo/jog", response_model=PoseOut, tags=["demonstration"])
async def jog(body: JogIn, sim: SimDep, store: StoreDep):
    pose = await sim.jog(body.axis, body.step)
    store.log("jog", f"{body.axis} {body.step:+g}")
    return pose


@router.post("/demo/move_above", response_model=PoseOut, tags=["demonstration"])
async def move_above(body: MoveAboveIn, sim: SimDep, store: StoreDep):
    """Point the tool down, ``height`` m above a landmark's top (then jog to the grasp)."""
    pose = await sim.move_above(body.landmark, body.height)
    store.log("move above", f"{body.landmark} +{body.height:g} m")
    return pose


@router.post("/demo/save_pose", response_model=SavedPoseOut, tags=["demonstration"])
async def save_pose(sim: SimDep, store: StoreDep):
    saved = await sim.save_pose()
    store.log("save pose", f"relative to {saved['anchor']}")
    return saved


@router.get("/demo/steps", tags=["demonstration"])
async def demo_steps(sim: SimDep) -> list[dict]:
    """The steps shown so far: poses (with the landmark each is relative to) and grips."""
    return await sim.demo_steps()


@router.post("/demo/steps", tags=["demonstration"])
async def edit_demo_steps(body: ProgramEditIn, sim: SimDep, store: StoreDep) -> list[dict]:
    """Delete, reorder or re-anchor a step before finishing the demonstration."""
    steps = await sim.edit_demo_step(body.op, body.index, body.to, body.anchor)
    store.log("edit demonstration", f"{body.op} step {body.index + 1}")
    return steps


@router.post("/demo/gripper", tags=["demonstration"])
async def gripper(body: GripperIn, sim: SimDep, store: StoreDep) -> dict:
    await sim.gripper(body.action)
    store.log("gripper", body.action)
    return {"action": body.action}


@router.post("/demo/cancel", tags=["demonstration"])
async def cancel(sim: SimDep, store: StoreDep) -> dict:
    await sim.cancel_demo()
    store.log("cancel demonstration")
    return {"cancelled": True}


@router.post(
    "/demo/finish",
    response_model=ActionDetail,
    status_code=status.HTTP_201_CREATED,
    tags=["demonstration"],
)
async def finish(body: FinishIn, sim: SimDep, store: StoreDep):
    """End the demonstration: the action is inferred from the world before and after,
    checked against the domain's rules and saved."""
    domain, _ = views.domain_of(store, body.domain_id)
    _require_free_name(domain, body.name)
    taught = await sim.finish_demo(body.name)
    store.log("finish demonstration", body.name, body.domain_id)
    docs.check_new_action(domain, taught)
    row = store.add_action(body.domain_id, body.name, taught)
    return _detail(store, row.id)
