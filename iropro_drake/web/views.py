"""What the API returns: stored rows turned into plain-words responses."""

from __future__ import annotations

import dataclasses
import re
import xml.etree.ElementTree as ET
from functools import cache
from typing import Any

from iropro_drake.paths import MODELS_DIR
from iropro_drake.planning.edits import parse_literal
from iropro_drake.planning.hints import say_object
from iropro_drake.planning.model import PDDL_ROOT_TYPE, Domain, Literal, display_type
from iropro_drake.planning.plans import PlanStep
from iropro_drake.planning.reach import is_reach
from iropro_drake.positions import position_names
from iropro_drake.robots import gripper_of_arm
from iropro_drake.teaching.library import ActionLibrary
from iropro_drake.teaching.program import TORSO, GripperStep, KeyframeStep
from iropro_drake.teaching.taught import TaughtAction
from iropro_drake.web import actions as docs
from iropro_drake.web.store import ActionRow, Store
from iropro_drake.world import WorldState

BLOCKS_DIR = MODELS_DIR / "blocks"
TORSO_WORDS = "the robot"  # a keyframe relative to the robot itself (its base frame)

POSITION_COLOUR = "#9e9e9e"  # a marked position: a dashed grey square on the map
OTHER_COLOUR = "#757575"


def _hex(rgba: str) -> str:
    r, g, b = (round(float(v) * 255) for v in rgba.split()[:3])
    return f"#{r:02x}{g:02x}{b:02x}"


@cache
def type_colours() -> dict[str, str]:
    """Each block type's colour as its model file draws it in the 3D view (the visual's
    diffuse colour in ``models/blocks/<type>.sdf``): the map, its legend and the boxes
    drawn over perceived landmarks in Meshcat all use these, so the two views agree."""
    colours = {"position": POSITION_COLOUR}
    for path in sorted(BLOCKS_DIR.glob("*.sdf")):
        diffuse = ET.parse(path).getroot().findtext("model/link/visual/material/diffuse")
        if diffuse:
            colours[path.stem] = _hex(diffuse)
    return colours


TYPE_COLOURS = type_colours()  # {type: "#rrggbb"}: the one palette (map, legend, 3D boxes)


def colour_of(type_name: str) -> str:
    return type_colours().get(type_name, OTHER_COLOUR)


# Words of the machinery a user should not meet, and what they mean to the user.
_JARGON = (
    (re.compile(r"\bkeyframe (\d+)"), r"pose \1"),
    (re.compile(r"\brelative to torso\b"), f"relative to {TORSO_WORDS}"),
    (re.compile(r"\bno IK solution within joint limits\b"), "the arm cannot get there"),
    (re.compile(r"\bno IK solution\b"), "the arm cannot get there"),
    (re.compile(r"\(\?([a-z][\w-]*)\)"), r"(\1)"),  # a parameter as the editor names it
)


@cache
def _landmark_name() -> re.Pattern:
    types = "|".join(sorted((t for t in type_colours() if t != "position"), key=len, reverse=True))
    names = "|".join(sorted(position_names(), key=len, reverse=True))
    return re.compile(rf"(?<![\w?-])(?:(?:{types})\d+|{names})(?![\w-])")


def plain(text: str) -> str:
    """A sentence for the page: landmark ids as the page names them ("posa" -> "position
    A", "roof2" -> "ROOF2") and the machinery's words in the user's."""
    if not text:
        return text
    out = _landmark_name().sub(lambda m: say_object(m.group()), text)
    for pattern, words in _JARGON:
        out = pattern.sub(words, out)
    return out


# "(move a b c) (move d e f)": ground, names in lower case; not a condition with parameters
# ("(clear ?to)", shown as written beside its words), a parameter ("(?obj)"), a plural
# ("step(s)") nor words in brackets ("(2 changes, all at once)", "(a BASE)")
_PDDL = r"\([a-z][\w-]*(?:\s+[a-z][\w-]*)*\)"
_STEP_RUN = re.compile(rf"(?<!\w){_PDDL}(?:\s+{_PDDL})*")


@dataclasses.dataclass(frozen=True)
class StepWords:
    """Plan steps in the user's words ("move BASE1 from position B onto position M, with
    the suction gripper") for the domain and arms of one plan; without a domain (no plan
    known) a step is said as plain words of its parts."""

    domain: Domain | None = None
    arms: dict[str, str] = dataclasses.field(default_factory=dict)  # {action: arm}

    def step(self, pddl: str) -> str:
        if self.domain is not None:
            said = step_sentence(self.domain, pddl, self.arms)
            if said != pddl:
                return said
        try:
            literal = parse_literal(pddl)
        except ValueError:
            return plain(pddl)
        if literal.atom.predicate in _PREDICATES_SAID or is_reach(literal.atom.predicate):
            return docs.sentence(literal)
        args = ", ".join(say_object(a) for a in literal.atom.args)
        return f"{literal.atom.predicate.replace('_', ' ')} {args}".strip()

    def text(self, text: str) -> str:
        """``text`` in plain words, each step or fact in it ("(move base1 posb posm)")
        said as a sentence; a run of steps joined by "then"."""
        if not text:
            return text

        def said(run: re.Match) -> str:
            steps = re.findall(r"\([^()]+\)", run.group())
            if not all(self._names_pddl(s) for s in steps):
                return run.group()  # words in brackets ("(one change)"), not PDDL
            return "; then ".join(self.step(s) for s in steps)

        return plain(_STEP_RUN.sub(said, text))

    def _names_pddl(self, group: str) -> bool:
        """Does "(head ...)" start with an action or predicate (any, without a domain)?"""
        head = group[1:].split(maxsplit=1)[0].rstrip(")")
        if self.domain is None or head in _PREDICATES_SAID or is_reach(head):
            return True
        return head in {a.name for a in self.domain.actions} | set(self.domain.predicate_table)


_PREDICATES_SAID = frozenset({"on", "clear", "stackable", "flat", "thin", "claw_can_hold",
                              "suction_can_hold"})


def replanned_text(event: dict[str, Any], words: StepWords) -> str:
    """ "Planned again (BASE1 is on position M, but it should be on B): move ..." from
    the event's why and plan, else its text."""
    data = event.get("data") or {}
    if "why" not in data:
        return words.text(event.get("text") or "")
    steps = [words.step(s) for s in data.get("steps") or data.get("plan") or []]
    what = "; then ".join(steps) if steps else "nothing is left to do"
    return f"Planned again ({words.text(data['why'])}): {what}"


def event_out(event: dict[str, Any], words: StepWords | None = None) -> dict[str, Any]:
    """An event as the page shows it: its text in plain words, the steps it carries
    (a replan's) said too (``step_texts``)."""
    words = words or StepWords()
    out = {**event, "text": words.text(event.get("text") or "")}
    data = event.get("data") or {}
    if data.get("steps"):
        out["data"] = {**data, "step_texts": [words.step(s) for s in data["steps"]]}
    if event.get("kind") == "replanned":
        out["text"] = replanned_text(event, words)
    if event.get("execution"):
        out["execution"] = execution_out(event["execution"], words)
    return out


def execution_out(execution: dict[str, Any], words: StepWords) -> dict[str, Any]:
    return {**execution, "text": words.text(execution.get("text") or ""),
            "step_texts": [words.step(s) for s in execution.get("steps") or []]}


def snapshot_out(snapshot: dict[str, Any], words: StepWords | None = None) -> dict[str, Any]:
    """The simulation's state for the page: the world labelled and coloured like every
    other world the API returns, the execution's and the busy command's text in plain
    words."""
    words = words or StepWords()
    out = dict(snapshot)
    if out.get("world"):
        out["world"] = world_out(out["world"])
    if out.get("execution"):
        out["execution"] = execution_out(out["execution"], words)
    if out.get("busy"):
        out["busy"] = {**out["busy"], "what": words.text(out["busy"]["what"])}
    return out


def library_of(store: Store, domain_id: int) -> tuple[ActionLibrary, list[ActionRow]]:
    """The domain's library (what every edit goes through) and its stored rows."""
    row = store.domain(domain_id)
    rows = store.actions(domain_id)
    return docs.library_of(row["base_pddl"], [r.action for r in rows]), rows


def arms_of(rows: list[ActionRow]) -> dict[str, str]:
    """{action: the arm it was taught with}."""
    return {r.name: r.action.arm for r in rows}


def domain_of(store: Store, domain_id: int) -> tuple[Domain, list[ActionRow]]:
    """The domain's planning Domain (its library's) and its stored rows."""
    library, rows = library_of(store, domain_id)
    return library.domain(), rows


def action_out(domain: Domain, row: ActionRow, detail: bool = False, store=None) -> dict:
    taught = row.action
    choices = [t for t in dict(domain.types.parents) if t != PDDL_ROOT_TYPE]
    parameters = [
        {"name": p.name, "type": p.type, "label": display_type(p.type), "choices": choices}
        for p in taught.model.parameters
    ]
    program = taught.program
    taught_on = {r.name: r.taught_on for r in program.roles} if program else {}
    anchors = [{"value": role, "label": anchor_words(name)} for role, name in taught_on.items()]
    anchors.append({"value": TORSO, "label": TORSO_WORDS})
    out = {
        "id": row.id,
        "domain_id": row.domain_id,
        "name": row.name,
        "arm": taught.arm,
        "gripper": gripper_of_arm()[taught.arm],
        "signature": taught.signature(),
        "version": row.version,
        "versions": row.versions,
        "parameters": parameters,
        "conditions": docs.conditions(taught),
        "steps": [step_out(s, taught_on) for s in program.steps] if program else [],
        "anchors": anchors,
        "executable": taught.executable,
    }
    if detail:
        out["types"] = docs.type_choices(domain)
        out["history"] = store.history(row.id) if store else []
        out["document"] = taught.document()
    return out


def step_out(step: KeyframeStep | GripperStep, taught_on: dict[str, str]) -> dict[str, Any]:
    if isinstance(step, GripperStep):
        return {"kind": "gripper", "text": f"gripper {step.action}", "anchor": None}
    name = taught_on.get(step.anchor, step.anchor)
    label = TORSO_WORDS if step.anchor == TORSO else anchor_words(name)
    return {"kind": "keyframe", "text": f"move relative to {label}", "anchor": step.anchor}


def anchor_words(name: str) -> str:
    """A landmark a pose was taught on, as the page says it: "position C", "CUBE1"."""
    return say_object(name)


def landmark_label(name: str, type_name: str) -> str:
    """A landmark as every panel names it, no ids: "position A", "BASE1" (the map's
    label; its type is the colour in the legend)."""
    return say_object(name)


def world_out(world_data: dict[str, Any]) -> dict:
    world = WorldState.model_validate(world_data)
    return {
        "landmarks": [
            {
                "name": lm.name,
                "type": lm.type,
                "label": landmark_label(lm.name, lm.type),
                "xyz": lm.pose.xyz,
                "dims": lm.dims,
                "colour": colour_of(lm.type),
            }
            for lm in world.landmarks
        ],
        "atoms": [atom_row(Literal(a)) for a in world.atoms],
    }


def atom_row(literal: Literal) -> dict:
    return {"pddl": literal.to_pddl(), "text": docs.sentence(literal)}


def step_sentence(domain: Domain, step: str, arms: dict[str, str]) -> str:
    """ "move CUBE1 from position C onto position B, with the suction gripper"."""
    try:
        parsed = PlanStep.parse(step)
        action = domain.action(parsed.action)
    except ValueError:  # ModelError: not a step, or no such action
        return step
    name, args = parsed.action, parsed.args
    binding = {p.name: a for p, a in zip(action.parameters, args, strict=False)}

    thing = say_object  # as the map and every fact name it: "BASE1", "position M"
    verb = name.replace("_", " ")
    gripper = ""
    if "?obj" in binding and "?from" in binding and "?to" in binding:
        text = (
            f"{verb} {thing(binding['?obj'])} from {thing(binding['?from'])} "
            f"onto {thing(binding['?to'])}"
        )
    else:
        text = f"{verb} " + ", ".join(thing(a) for a in args)
    if arms.get(name) in gripper_of_arm():
        gripper = f", with the {gripper_of_arm()[arms[name]]} gripper"
    return text + gripper


def plan_out(domain: Domain, plan: dict, arms: dict[str, str]) -> dict:
    steps = [{"pddl": s, "text": step_sentence(domain, s, arms)} for s in plan["steps"]]
    return {
        "id": plan["id"],
        "problem_id": plan["problem_id"],
        "ok": plan["ok"],
        "steps": steps,
        "seconds": plan["seconds"],
        "reason": plan["reason"],
        "hints": plan["hints"],
    }


def hint_link(hint: dict, action_ids: dict[str, int]) -> dict:
    hint = dict(hint)
    action = hint.get("action")
    if action and action in action_ids:
        anchor = ""
        if hint.get("fact") or hint.get("predicate"):
            anchor = "#conditions"
        elif hint.get("type"):
            anchor = "#parameters"
        hint["link"] = f"/actions/{action_ids[action]}{anchor}"
    else:
        hint["link"] = None
    return hint


def hints_of(hints) -> list[dict]:
    return [dataclasses.asdict(h) if dataclasses.is_dataclass(h) else dict(h) for h in hints]


def problem_out(store: Store, domain: Domain, row: dict, arms: dict[str, str]) -> dict:
    world = row["world"]
    types = {lm["name"]: lm["type"] for lm in world.get("landmarks", [])}
    goals = [atom_row(parse_literal(g)) for g in row["goals"]]
    plan = store.latest_plan(row["id"])
    if plan is not None and plan["created_at"] < row["updated_at"]:
        plan = None  # planned for an initial state or goals since changed: not this problem's
    return {
        "id": row["id"],
        "domain_id": row["domain_id"],
        "name": row["name"],
        "world": world_out(world),
        "goals": goals,
        "objects": sorted(types),
        "plan": plan_out(domain, plan, arms) if plan else None,
    }


def domain_sentences(taught: TaughtAction) -> list[str]:
    rows = docs.conditions(taught)
    types = taught.action().parameter_types()
    pre = [r["text"] for r in rows["preconditions"]]
    adds = [r["text"] for r in rows["add_effects"]]
    dels = [
        docs.sentence(Literal(parse_literal(r["pddl"]).atom), types) for r in rows["del_effects"]
    ]
    out = []
    if pre:
        out.append("It can be done when " + "; ".join(pre) + ".")
    else:
        out.append("It can be done at any time.")
    if adds:
        out.append("Afterwards " + "; ".join(adds) + ".")
    if dels:
        out.append("These stop being true: " + "; ".join(dels) + ".")
    return out


def vocabulary(domain: Domain) -> dict:
    return {
        "predicates": [
            {"name": p.name, "arity": p.arity, "types": [t.type for t in p.params]}
            for p in domain.predicates
        ],
        "types": docs.type_choices(domain),
    }
