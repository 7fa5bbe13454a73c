"""Exported files read back: the model from ``domain.pddl``; arms, keyframe programs and
landmark poses from ``actions.json`` (a plain PDDL domain imports too); problems from
``problems/*.pddl``. Checked fully before the store writes anything."""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass
from typing import Any

from iropro_drake.errors import UserInputError
from iropro_drake.planning.model import Action, Problem
from iropro_drake.planning.pddl_io import parse_domain, parse_problem, write_domain
from iropro_drake.teaching.taught import FORMAT, ActionModel, TaughtAction
from iropro_drake.vocabulary import ARMS
from iropro_drake.web.actions import library_of, world_json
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
    extra: dict[str, Any] = {}
    if "actions.json" in files:
        try:
            extra = json.loads(files["actions.json"])
        except json.JSONDecodeError as error:
            raise UserInputError(
                f"actions.json: not JSON ({error.msg}, line {error.lineno})"
            ) from None
        if not isinstance(extra, dict):
            raise UserInputError("actions.json: expected an object")
    base = extra.get("base") or write_domain(dataclasses.replace(domain, actions=()))
    taught = {d.get("name"): d for d in extra.get("actions", []) if isinstance(d, dict)}
    docs = [_taught(action, taught.get(action.name, {})) for action in domain.actions]
    rebuilt = library_of(base, docs).domain()
    if write_domain(rebuilt) != write_domain(domain):
        raise UserInputError("actions.json: its base does not match domain.pddl's types")
    poses = {p.get("name"): p.get("landmarks", []) for p in extra.get("problems", [])}
    problems = []
    for path, text in sorted(files.items()):
        if not (path.startswith("problems/") and path.endswith(".pddl")):
            continue
        problem = parse_problem(text, source=path, domain=domain)
        problems.append(
            {
                "name": problem.name,
                "world": world_json(_world(problem, poses.get(problem.name, []))),
                "goals": [g.to_pddl() for g in problem.goals],
            }
        )
    title = str(extra.get("title") or domain.name)
    return Bundle(title, base, docs, problems)


def _taught(action: Action, saved: dict[str, Any]) -> TaughtAction:
    """The taught action of ``action`` (its model is domain.pddl's) with the arm, program
    and roles actions.json saved for it (none for a plain PDDL action)."""
    program = saved.get("program")
    document = {
        "format": FORMAT,
        "name": action.name,
        "arm": saved.get("arm") if saved.get("arm") in ARMS else "right",
        "model": ActionModel.of(action).model_dump(mode="json"),
        "program": program,
        "roles": (saved.get("roles") or {}) if program else {},
    }
    try:
        return TaughtAction.from_document(document)
    except UserInputError as error:
        raise UserInputError(f"actions.json: {error}") from None


def _world(problem: Problem, landmarks: list[dict]) -> WorldState:
    objects = {o.name: o for o in problem.objects}
    marks = [
        Landmark.model_validate(lm) for lm in landmarks if lm.get("name") in objects
    ]  # in the order they were perceived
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
