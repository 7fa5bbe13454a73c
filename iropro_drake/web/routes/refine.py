"""Show an action again: another demonstration refines it (``teaching.refine``), and
each demonstration's motion can be chosen. The refinement is one new version of the
action (undo steps back over it); its changes and questions come back in plain words."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Path
from pydantic import BaseModel

from iropro_drake.planning.words import say_object
from iropro_drake.teaching.demonstration import Demonstration
from iropro_drake.teaching.refine import Question, move_roles
from iropro_drake.teaching.taught import TaughtAction
from iropro_drake.web import views
from iropro_drake.web.deps import SimDep, StoreDep
from iropro_drake.web.schemas import ERRORS, ActionDetail, Id

router = APIRouter(prefix="/api", tags=["actions"], responses=ERRORS)
NOTE_CHARS = 200


class QuestionOut(BaseModel):
    text: str
    edit: dict  # the body of POST /api/actions/{id}/edits that answers yes


class RefinementOut(BaseModel):
    action: ActionDetail
    changes: list[str]
    questions: list[QuestionOut]


class DemonstrationOut(BaseModel):
    index: int
    text: str  # "BASE1 from position C onto position B"
    chosen: bool
    has_motion: bool


def _detail(store, action_id: int) -> dict:
    row = store.action(action_id)
    library, _ = views.library_of(store, row.domain_id)
    return views.action_out(library.domain(), row, detail=True, store=store)


def question_out(question: Question) -> dict:
    """The question and the edit request that answers yes."""
    match question.edit, question.args:
        case "set_parameter_type", (parameter, type_name):
            edit = {"op": "set_type", "parameter": parameter, "type": type_name}
        case "remove_effect", (literal, positive):
            edit = {"op": "remove_effect", "literal": literal, "positive": positive}
        case _:
            edit = {"op": question.edit, "literal": question.args[0]}
    return {"text": question.text, "edit": edit}


@router.post("/actions/{action_id}/refine", response_model=RefinementOut)
async def refine(action_id: Id, store: StoreDep, sim: SimDep):
    """Finish the running demonstration as another showing of this action: it is
    matched by role and merged (one new version), or refused in words (nothing merged)."""
    row = store.action(action_id)
    library, _ = views.library_of(store, row.domain_id)
    refined, refinement = await sim.finish_refinement(library, row.name)
    note = ("shown again: " + "; ".join(refinement.changes))[:NOTE_CHARS]
    store.edit_action(action_id, refined.action(row.name), note, based_on=row.version)
    store.log("show again", f"{row.name}: {'; '.join(refinement.changes)}", row.domain_id)
    return {"action": _detail(store, action_id), "changes": list(refinement.changes),
            "questions": [question_out(q) for q in refinement.questions]}


def demonstration_text(taught: TaughtAction, shown: Demonstration) -> str:
    """"BASE1 from position C onto position B": a showing, in words."""
    model = taught.model.action(taught.name)
    roles = move_roles(frozenset(model.add_effects), frozenset(model.del_effects))
    objects = {r: say_object(shown.binding[p]) for r, p in roles.items() if p in shown.binding}
    if set(objects) != {"obj", "from", "to"}:
        return ", ".join(f"{p[1:]} = {say_object(o)}" for p, o in sorted(shown.binding.items()))
    return f"{objects['obj']} from {objects['from']} onto {objects['to']}"


@router.get("/actions/{action_id}/demonstrations", response_model=list[DemonstrationOut])
def demonstrations(action_id: Id, store: StoreDep):
    """The showings the action was taught and refined from; ``chosen`` is the motion it
    replays."""
    taught = store.action(action_id).action
    return [{"index": i, "text": demonstration_text(taught, d), "chosen": i == taught.chosen,
             "has_motion": d.program is not None}
            for i, d in enumerate(taught.demonstrations)]


@router.post("/actions/{action_id}/demonstrations/{index}/choose", response_model=ActionDetail)
def choose(action_id: Id, index: Annotated[int, Path(ge=0, le=15)], store: StoreDep):
    """Replay the motion of demonstration ``index`` (0 = the first shown): a new version."""
    row = store.action(action_id)
    library, _ = views.library_of(store, row.domain_id)
    chosen = library.choose_demonstration(row.name, index).action(row.name)
    store.edit_action(action_id, chosen, f"moves as in demonstration {index + 1}",
                      based_on=row.version)
    return _detail(store, action_id)
