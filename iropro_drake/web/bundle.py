"""Exported files read back: the model from ``domain.pddl``; arms, keyframe programs and
landmark poses from ``actions.json`` (a plain PDDL domain imports too); problems from
``problems/*.pddl``. Checked fully before the store writes anything."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from pydantic import ValidationError

from iropro_drake.errors import UserInputError
from iropro_drake.planning.model import Action, Problem
from iropro_drake.planning.pddl_io import parse_domain, parse_problem, write_domain
from iropro_drake.teaching.taught import FORMAT, ActionModel, TaughtAction
from iropro_drake.web.actions import library_of, world_json
from iropro_drake.web.schemas import BundleAction, BundleDocument
from iropro_drake.web.store.schema import Conflict, check_name
from iropro_drake.world import Atom, Landmark, Pose, WorldState


@dataclass(frozen=True)
class Bundle:
    title: str
    base: str
    actions: list[TaughtAction]
    problems: list[dict[str, Any]]


def parse_bundle(files: dict[str, str]) -> Bundle:
    """Read exported files: the model comes from ``domain.pddl``; arms, programs and
    landmark poses from ``actions.json`` (optional: a plain PDDL domain imports too)."""
    if "domain.pddl" not in files:
        raise UserInputError("files: domain.pddl is missing")
    domain = parse_domain(files["domain.pddl"], source="domain.pddl")
    extra = _document(files.get("actions.json"))
    base = extra.base or write_domain(dataclasses.replace(domain, actions=()))
    taught = {a.name: a for a in extra.actions}
    docs = []
    for action in domain.actions:
        check_name(action.name, "domain.pddl: action name")
        docs.append(_taught(action, taught.get(action.name) or BundleAction(name=action.name)))
    rebuilt = library_of(base, docs).domain()
    if _vocabulary(rebuilt) != _vocabulary(domain):
        raise UserInputError("actions.json: its base does not match domain.pddl's types")
    poses = {p.name: p.landmarks for p in extra.problems}
    problems: dict[str, dict[str, Any]] = {}
    for path, text in sorted(files.items()):
        if not (path.startswith("problems/") and path.endswith(".pddl")):
            continue
        problem = parse_problem(text, source=path, domain=domain)
        check_name(problem.name, f"{path}: problem name")
        if problem.name in problems:
            raise Conflict(f"{path}: there is already a problem called {problem.name!r}")
        problems[problem.name] = {
            "name": problem.name,
            "world": world_json(_world(problem, poses.get(problem.name, []))),
            "goals": [g.to_pddl() for g in problem.goals],
        }
    title = extra.title or domain.name
    return Bundle(title, base, docs, list(problems.values()))


def _document(text: str | None) -> BundleDocument:
    """``actions.json`` read with the API's own models (each mistake names its field)."""
    if text is None:
        return BundleDocument()
    try:
        return BundleDocument.model_validate_json(text)
    except ValidationError as error:
        first = error.errors()[0]
        where = ".".join(str(p) for p in first["loc"]) or "document"
        raise UserInputError(f"actions.json: {where}: {first['msg']}") from None


def _taught(action: Action, saved: BundleAction) -> TaughtAction:
    """The taught action of ``action`` (its model is domain.pddl's) with the arm, program,
    roles and demonstrations actions.json saved for it (none for a plain PDDL action)."""
    document = {
        "format": FORMAT,
        "name": action.name,
        "arm": saved.arm,
        "model": ActionModel.of(action).model_dump(mode="json"),
        "program": saved.program,
        "roles": saved.roles if saved.program else {},
        "demonstrations": saved.demonstrations,
        "chosen": saved.chosen,
    }
    try:
        return TaughtAction.from_document(document)
    except UserInputError as error:
        raise UserInputError(f"actions.json: {error}") from None


def _vocabulary(domain) -> str:
    """The types, constants and predicates (what a base holds), as PDDL."""
    return write_domain(dataclasses.replace(domain, actions=()))


def _world(problem: Problem, landmarks: list[Landmark]) -> WorldState:
    objects = {o.name: o for o in problem.objects}
    marks = [lm for lm in landmarks if lm.name in objects]  # in the order they were perceived
    named = {lm.name for lm in marks}
    marks += [
        Landmark(name=o.name, type=o.type, pose=Pose(), dims=(0, 0, 0))
        for o in problem.objects
        if o.name not in named
    ]
    atoms = sorted(problem.init, key=lambda a: (a.predicate, a.args))
    return WorldState(
        landmarks=tuple(marks), atoms=tuple(Atom(predicate=a.predicate, args=a.args) for a in atoms)
    )
