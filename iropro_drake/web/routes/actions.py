"""Taught actions: list, edit (conditions, types, names; undo/redo), copy, delete, the
keyframe steps, "Try it"; and the demonstration that teaches a new one. Every edit is an
``ActionLibrary`` edit of the domain's library; the edited action is saved as a new
version."""

from __future__ import annotations

from fastapi import APIRouter, Response, status

from iropro_drake.errors import UserInputError
from iropro_drake.planning.model import display_type
from iropro_drake.teaching.library import ActionLibrary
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


def _require_free_name(library: ActionLibrary, name: str) -> None:
    if any(a.name == name for a in library.actions):
        raise Conflict(f"name: there is already an action called {name!r}")


def _detail(store, action_id: int) -> dict:
    row = store.action(action_id)
    library, _ = views.library_of(store, row.domain_id)
    return views.action_out(library.domain(), row, detail=True, store=store)


@router.get("/domains/{domain_id}/actions", response_model=list[ActionOut])
def list_actions(domain_id: Id, store: StoreDep):
    library, rows = views.library_of(store, domain_id)
    domain = library.domain()
    return [views.action_out(domain, r) for r in rows]


@router.get("/actions/{action_id}", response_model=ActionDetail)
def get_action(action_id: Id, store: StoreDep):
    return _detail(store, action_id)


@router.post("/actions/{action_id}/edits", response_model=ActionDetail)
def edit_action(action_id: Id, body: EditIn, store: StoreDep):
    row = store.action(action_id)
    library, _ = views.library_of(store, row.domain_id)
    if body.op == "rename" and body.name and body.name != row.name:
        _require_free_name(library, body.name)
    edited, name, note = _edited(library, row.name, body)
    store.edit_action(action_id, edited.action(name), note, based_on=row.version)
    return _detail(store, action_id)


def _edited(library: ActionLibrary, name: str, body: EditIn) -> tuple[ActionLibrary, str, str]:
    """The library after the edit ``body`` of action ``name``, the action's name after
    it, and a note saying what changed (for the history)."""
    if body.op in ("set_type", "rename", "rename_parameter"):
        return _renamed_or_retyped(library, name, body)
    literal = _required(body.literal, "literal: write the condition, e.g. (clear ?to)")
    effect = literal if body.positive else f"(not {literal})"
    match body.op:
        case "add_precondition":
            return library.add_precondition(name, literal), name, f"added condition {literal}"
        case "remove_precondition":
            return library.remove_precondition(name, literal), name, f"removed condition {literal}"
        case "negate_precondition":
            return library.negate_precondition(name, literal), name, f"negated {literal}"
        case "add_effect":
            edited = library.add_effect(name, literal, body.positive)
            return edited, name, f"added effect {effect}"
        case "remove_effect":
            edited = library.remove_effect(name, literal, body.positive)
            return edited, name, f"removed effect {effect}"
    raise UserInputError(f"op: unknown edit {body.op!r}")


def _renamed_or_retyped(library: ActionLibrary, name: str, body: EditIn):
    if body.op == "set_type":
        parameter = _required(body.parameter, "parameter: choose a parameter and its new type")
        new_type = _required(body.type, "type: choose the parameter's new type")
        edited = library.set_parameter_type(name, parameter, new_type)
        return edited, name, f"{parameter} is now {display_type(new_type)}"
    new_name = _required(body.name, "name: give the new name")
    if body.op == "rename_parameter":
        parameter = _required(body.parameter, "parameter: choose the parameter to rename")
        edited = library.rename_parameter(name, parameter, new_name)
        return edited, name, f"{parameter} is now called {new_name}"
    return library.rename_action(name, new_name), new_name, f"renamed to {new_name}"


def _required(value: str | None, message: str) -> str:
    if not value:
        raise UserInputError(message)
    return value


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
    library, _ = views.library_of(store, row.domain_id)
    _require_free_name(library, body.name)
    copied = library.copy_action(row.name, body.name).action(body.name)
    new = store.add_action(row.domain_id, copied, "copied")
    return _detail(store, new.id)


@router.delete("/actions/{action_id}", status_code=status.HTTP_204_NO_CONTENT)
def delete_action(action_id: Id, store: StoreDep):
    store.delete_action(action_id)
    return Response(status_code=status.HTTP_204_NO_CONTENT)


@router.post("/actions/{action_id}/program", response_model=ActionDetail)
def edit_program(action_id: Id, body: ProgramEditIn, store: StoreDep):
    row = store.action(action_id)
    library, _ = views.library_of(store, row.domain_id)
    edited = library.edit_program(row.name, body.op, body.index, to=body.to, anchor=body.anchor)
    what = {"delete": "deleted", "move": "moved", "reanchor": "re-anchored"}[body.op]
    store.edit_action(
        action_id, edited.action(row.name), f"{what} step {body.index + 1}", based_on=row.version
    )
    return _detail(store, action_id)


@router.post("/actions/{action_id}/try")
async def try_action(action_id: Id, body: TryIn, store: StoreDep, sim: SimDep) -> dict:
    """Replay the action on the table as it is now (its taught landmarks by default)."""
    row = store.action(action_id)
    row.action.taught_program()  # an imported action has no motion to try
    library, rows = views.library_of(store, row.domain_id)
    outcome = await sim.replay(library, row.name, body.binding or None)
    store.log("try action", f"{row.name}: {'ok' if outcome.get('ok') else outcome}", row.domain_id)
    if outcome.get("reason"):  # its steps and facts in the user's words, as a plan's
        words = views.StepWords(library.domain(), views.arms_of(rows))
        outcome = {**outcome, "reason": words.text(outcome["reason"])}
    return outcome


# ---------------------------------------------------------------------- demonstration


@router.post("/demo/start", response_model=DemoStartOut, tags=["demonstration"])
async def start_demo(body: DemoStartIn, sim: SimDep, store: StoreDep):
    """Perceive the table (the world before) and start recording with ``arm``."""
    world = await sim.start_demo(body.arm, "action")
    store.log("start demonstration", f"{body.arm} arm")
    return {**views.world_out(docs.world_json(world)), "relaxed": sim.snapshot().demo.relaxed}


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
    """Grip or release; ``missed`` says in words why a grasp holds nothing (else null)."""
    missed = await sim.gripper(body.action)
    store.log("gripper", f"{body.action}: {missed}" if missed else body.action)
    return {"action": body.action, "missed": missed}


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
    library, _ = views.library_of(store, body.domain_id)
    _require_free_name(library, body.name)
    taught = await sim.finish_demo(body.name)
    store.log("finish demonstration", body.name, body.domain_id)
    library.with_action(taught)  # the domain's rules check the new action
    row = store.add_action(body.domain_id, taught)
    return _detail(store, row.id)
