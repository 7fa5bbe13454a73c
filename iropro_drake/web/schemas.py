"""Request and response models of the web API (explicit limits on every field)."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field

from iropro_drake.robots import ARMS, robot
from iropro_drake.teaching.demo import MAX_JOG_STEP_M
from iropro_drake.vocabulary import GripperVerb
from iropro_drake.web.store.schema import TITLE_PATTERN
from iropro_drake.world import Landmark, Name

Title = Annotated[str, Field(min_length=1, max_length=80, pattern=TITLE_PATTERN)]
PddlText = Annotated[str, Field(min_length=1, max_length=200)]
FileText = Annotated[str, Field(max_length=2_000_000)]
Id = Annotated[int, Field(ge=1, le=2**53)]


class Strict(BaseModel):
    """A request body: no unknown fields, no coercion (``false`` is not the index 0)."""

    model_config = ConfigDict(extra="forbid", strict=True)


class DomainIn(Strict):
    title: Title


class DomainOut(BaseModel):
    id: int
    title: str
    action_count: int = 0
    created_at: str
    updated_at: str


class Files(Strict):
    files: dict[Annotated[str, Field(max_length=200)], FileText] = Field(
        default_factory=dict, max_length=500
    )
    zip_base64: Annotated[str, Field(max_length=4_000_000)] | None = None
    title: Title | None = None


class BundleAction(BaseModel):
    """An action in an exported ``actions.json``: what executes it (its model is read
    from ``domain.pddl``); other fields of the stored document are ignored."""

    name: Name
    # an older export without arms: the default robot's last arm (the study's first action's)
    arm: Literal[*ARMS] = robot().arm_names[-1]
    program: dict[str, Any] | None = None
    roles: dict[Annotated[str, Field(max_length=65)], Annotated[str, Field(max_length=64)]] = Field(
        default_factory=dict, max_length=32
    )
    # each showing of the action (checked by the taught action's own model on import)
    demonstrations: list[dict[str, Any]] = Field(default_factory=list, max_length=16)
    chosen: int = Field(0, ge=0)


class BundleProblem(BaseModel):
    name: Name
    landmarks: list[Landmark] = Field(default_factory=list, max_length=500)


class BundleDocument(BaseModel):
    """``actions.json`` of an exported domain (the same field models as the API's)."""

    format: Annotated[str, Field(max_length=64)] | None = None
    title: Title | None = None
    base: FileText | None = None
    actions: list[BundleAction] = Field(default_factory=list, max_length=500)
    problems: list[BundleProblem] = Field(default_factory=list, max_length=500)


class Condition(BaseModel):
    pddl: str
    positive: bool
    text: str


class Conditions(BaseModel):
    preconditions: list[Condition]
    add_effects: list[Condition]
    del_effects: list[Condition]


class TypeChoice(BaseModel):
    name: str
    label: str
    parent: str


class PredicateOut(BaseModel):
    name: str
    arity: int
    types: list[str]


class Vocabulary(BaseModel):
    predicates: list[PredicateOut]
    types: list[TypeChoice]


class ParameterOut(BaseModel):
    name: str
    type: str
    label: str
    choices: list[str]


class ActionOut(BaseModel):
    id: int
    domain_id: int
    name: str
    arm: str
    gripper: str
    signature: str
    version: int
    versions: int
    parameters: list[ParameterOut]
    conditions: Conditions
    steps: list[dict[str, Any]]
    anchors: list[dict[str, str]]
    executable: bool


class ActionDetail(ActionOut):
    types: list[TypeChoice]
    history: list[dict[str, Any]]
    document: dict[str, Any]


# The GUI's edits of an action, each an ActionLibrary edit (routes.actions maps them).
EDIT_OPS = (
    "add_precondition",
    "remove_precondition",
    "negate_precondition",
    "add_effect",
    "remove_effect",
    "set_type",
    "rename",
    "rename_parameter",
)


class EditIn(Strict):
    op: Literal[*EDIT_OPS]
    literal: PddlText | None = None
    positive: bool = True
    parameter: Annotated[str, Field(min_length=2, max_length=65)] | None = None
    type: Annotated[str, Field(min_length=1, max_length=64)] | None = None
    name: Name | None = None  # the new name (of the action, or of ``parameter``)


class CopyIn(Strict):
    name: Name


class ProgramEditIn(Strict):
    op: Literal["delete", "move", "reanchor"]
    index: Annotated[int, Field(ge=0, le=200)]
    to: Annotated[int, Field(ge=0, le=200)] | None = None
    anchor: Annotated[str, Field(min_length=1, max_length=64)] | None = None


class TryIn(Strict):
    binding: dict[Annotated[str, Field(max_length=65)], Annotated[str, Field(max_length=64)]] = (
        Field(default_factory=dict, max_length=16)
    )


class DemoStartIn(Strict):
    arm: Literal[*ARMS]


class RelaxIn(Strict):
    relaxed: bool


class JogIn(Strict):
    axis: Literal["x", "y", "z", "yaw"]
    step: Annotated[float, Field(ge=-MAX_JOG_STEP_M, le=MAX_JOG_STEP_M)]


class MoveAboveIn(Strict):
    landmark: Name
    height: Annotated[float, Field(ge=0.0, le=0.4)] = 0.10


class GripperIn(Strict):
    action: GripperVerb


class FinishIn(Strict):
    domain_id: Id
    name: Name


Vec3 = Annotated[list[float], Field(min_length=3, max_length=3)]
Quat = Annotated[list[float], Field(min_length=4, max_length=4)]


class PoseOut(BaseModel):
    xyz: Vec3
    quat_wxyz: Quat
    relaxed: bool = False


class SavedPoseOut(BaseModel):
    index: int
    anchor: str


class LandmarkOut(BaseModel):
    name: str
    type: str
    label: str
    xyz: Vec3
    dims: Vec3
    colour: str


class AtomRow(BaseModel):
    pddl: str
    text: str


class WorldOut(BaseModel):
    landmarks: list[LandmarkOut]
    atoms: list[AtomRow]


class DemoStartOut(WorldOut):
    relaxed: bool


class SceneIn(Strict):
    scene: Annotated[str, Field(min_length=1, max_length=64, pattern=r"^[A-Za-z0-9_\-]+$")]


class ProblemIn(Strict):
    name: Name
    goals: list[PddlText] = Field(default_factory=list, max_length=32)


class ProblemPatch(Strict):
    atoms: list[PddlText] | None = Field(None, max_length=500)
    goals: list[PddlText] | None = Field(None, max_length=32)


class PlanStepOut(BaseModel):
    pddl: str
    text: str


class HintOut(BaseModel):
    code: str
    message: str
    action: str | None = None
    predicate: str | None = None
    object: str | None = None
    type: str | None = None
    fact: str | None = None
    step: int | None = None
    link: str | None = None
    edits: list[dict[str, Any]] = []  # what each apply button sends (planning.excuses)
    group: str | None = None  # what the user can do: edit-action, move-blocks, change-goal


class PlanOut(BaseModel):
    id: int
    problem_id: int
    ok: bool
    steps: list[PlanStepOut]
    seconds: float
    reason: str
    hints: list[HintOut]


class ProblemOut(BaseModel):
    id: int
    domain_id: int
    name: str
    world: WorldOut
    goals: list[AtomRow]
    objects: list[str]
    plan: PlanOut | None = None


class ExecutionOut(BaseModel):
    id: int
    plan_id: int
    status: str
    result: str
    started_at: str
    finished_at: str | None
    events: list[dict[str, Any]]


class ReviewAction(BaseModel):
    id: int
    name: str
    signature: str
    text: list[str]


class ReviewOut(BaseModel):
    domain_id: int
    problem_id: int | None
    actions: list[ReviewAction]
    hints: list[HintOut]


class ErrorOut(BaseModel):
    """Every 4xx: what is wrong, in words, and the field at fault when there is one."""

    detail: str
    field: str | None = None
    hints: list[dict[str, Any]] | None = None
    problem: dict[str, Any] | None = None


ERRORS: dict[int | str, dict[str, Any]] = {
    code: {"model": ErrorOut, "description": text}
    for code, text in (
        (400, "a body that is not JSON, or a Host that is not this server's name"),
        (403, "a request from another site's page"),
        (404, "no such domain, action, problem, plan or execution"),
        (409, "the name is taken, or nothing to undo/redo"),
        (413, "a request body larger than 8 MB"),
        (422, "bad input: the message names the field"),
    )
}
