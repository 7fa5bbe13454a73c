"""A second (third, ...) demonstration refines a taught action, the way safe action-model
learning does it (Stern & Juba 2017, "SAM").

Plain Python (no Drake). The new showing is first taught on its own (``taught_action``),
then matched to the action by role: the block moved, where it came from, where it went
(read from the ``on`` effects of both models, so a renamed parameter still matches).
Then, over all demonstrations:

- a precondition stays only if it held in every demonstration's before-state (lifted
  through the matching): SAM keeps every condition no showing contradicts, so a
  refinement never lets the planner use the action where a demonstration did not show
  it working without that condition;
- the effects must agree; when they do not, ``DemonstrationMismatch`` says in words which
  one differs and nothing is merged;
- each parameter's type becomes the least common supertype of what it was shown on
  (a cube put on a base and a base put on a position: ``?to`` becomes ELEMENT).

What the user edited by hand (the model's difference from what the demonstrations alone
give) is kept; where the new showing contradicts a hand edit, the edit stays and a
``Question`` proposes the library edit that would follow the demonstration instead.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from itertools import permutations

from iropro_drake.errors import UserInputError
from iropro_drake.planning import edits
from iropro_drake.planning.model import Literal, TypeHierarchy, display_type, is_variable
from iropro_drake.planning.words import say, say_object
from iropro_drake.robots import gripper_of_arm
from iropro_drake.teaching.demonstration import Demonstration
from iropro_drake.teaching.taught import ActionModel, Parameter, TaughtAction
from iropro_drake.world import Atom

GRIPPER_WORDS = {"claw": "the claw", "suction": "the suction cup"}
MOVE_ROLES = ("obj", "from", "to")


class DemonstrationMismatch(UserInputError):
    """The new showing is not the same kind of move: not merged (the message says why)."""


@dataclass(frozen=True)
class Question:
    """A hand edit the new showing contradicts: ``text`` asks, and the library edit
    ``edit(action, *args)`` is what answering yes does."""

    text: str
    edit: str  # "set_parameter_type" | "remove_precondition" | "remove_effect"
    args: tuple[str | bool, ...]


@dataclass(frozen=True)
class Refinement:
    """The refined action (one new version), what changed in plain words, and the
    questions about hand edits the showing contradicts."""

    taught: TaughtAction
    changes: tuple[str, ...]
    questions: tuple[Question, ...]


@dataclass(frozen=True)
class _Model:
    """An action model as sets: parameter -> type, preconditions, add and delete effects
    (literals / atoms over the parameters)."""

    types: dict[str, str]
    pre: frozenset[Literal]
    add: frozenset[Atom]
    dele: frozenset[Atom]

    @classmethod
    def of(cls, model: ActionModel) -> _Model:
        return cls(
            {p.name: p.type for p in model.parameters},
            frozenset(edits.parse_literal(t) for t in model.preconditions),
            frozenset(edits.parse_literal(t).atom for t in model.add_effects),
            frozenset(edits.parse_literal(t).atom for t in model.del_effects),
        )


# ---- the model the demonstrations alone give --------------------------------------------
def least_common_supertype(hierarchy: TypeHierarchy, a: str, b: str) -> str:
    """The nearest type both ``a`` and ``b`` are kinds of (CUBE, BASE -> OBJECT)."""
    above_b = set(hierarchy.ancestors(b))
    return next(t for t in hierarchy.ancestors(a) if t in above_b)


def learned_model(taught: TaughtAction, hierarchy: TypeHierarchy) -> _Model:
    """What the demonstrations alone give (the first one's effects; the preconditions
    that held in every before-state; the least common supertypes). An action kept without
    its demonstrations (older files) counts its model as learned."""
    shown = taught.demonstrations
    if not shown:
        return _Model.of(taught.model)
    first = shown[0]
    before, after = first.before_atoms(), first.after_atoms()
    lift = _lifter(first)
    types = {}
    for parameter in first.binding:
        type_name = first.type_of(parameter)
        for other in shown[1:]:
            type_name = least_common_supertype(hierarchy, type_name, other.type_of(parameter))
        types[parameter] = type_name
    pre = frozenset(Literal(lift(a)) for a in before - after)
    pre = frozenset(p for p in pre if all(_holds(p, d) for d in shown))
    return _Model(types, pre, frozenset(lift(a) for a in after - before),
                  frozenset(lift(a) for a in before - after))


def _lifter(shown: Demonstration):
    variable = {obj: parameter for parameter, obj in shown.binding.items()}
    return lambda a: Atom(predicate=a.predicate, args=tuple(variable[x] for x in a.args))


def _ground(a: Atom, binding: Mapping[str, str]) -> Atom:
    return Atom(predicate=a.predicate,
                args=tuple(binding.get(x, x) if is_variable(x) else x for x in a.args))


def _holds(literal: Literal, shown: Demonstration) -> bool:
    """Whether ``literal`` held in ``shown``'s before-state, lifted through its binding
    (a literal over a parameter it does not bind cannot be checked: it holds)."""
    if any(is_variable(x) and x not in shown.binding for x in literal.atom.args):
        return True
    return (_ground(literal.atom, shown.binding) in shown.before_atoms()) == literal.positive


# ---- matching by role ---------------------------------------------------------------------
def move_roles(add: frozenset[Atom], dele: frozenset[Atom]) -> dict[str, str]:
    """obj/from/to -> parameter, from the ``on`` effects: the parameter that ends on one
    and stops being on another (empty when the effects show no such move)."""
    new = {a.args[0]: a.args[1] for a in add if a.predicate == "on" and len(a.args) == 2}
    old = {a.args[0]: a.args[1] for a in dele if a.predicate == "on" and len(a.args) == 2}
    moved = sorted(set(new) & set(old))
    if len(moved) != 1:
        return {}
    return {"obj": moved[0], "from": old[moved[0]], "to": new[moved[0]]}


def _matchings(learned: _Model, shown: _Model):
    """Candidate maps shown parameter -> action parameter: the move's roles fixed, the
    other parameters in every order."""
    ours, theirs = move_roles(learned.add, learned.dele), move_roles(shown.add, shown.dele)
    fixed = {theirs[r]: ours[r] for r in MOVE_ROLES if r in ours and r in theirs}
    rest_ours = sorted(set(learned.types) - set(fixed.values()))
    rest_theirs = sorted(set(shown.types) - set(fixed))
    if len(rest_ours) != len(rest_theirs) or len(rest_ours) > 6:
        yield fixed | dict(zip(rest_theirs, rest_ours, strict=False))
        return
    for order in permutations(rest_ours):
        yield fixed | dict(zip(rest_theirs, order, strict=True))


def _renamed(atoms: frozenset[Atom], names: Mapping[str, str]) -> frozenset[Atom]:
    return frozenset(_ground(a, names) for a in atoms)


def match(learned: _Model, shown: _Model, objects: Mapping[str, str]) -> dict[str, str]:
    """Shown parameter -> action parameter making the effects equal, or
    DemonstrationMismatch saying which effect differs (``objects``: shown parameter ->
    the object it was shown on, for the words)."""
    if len(learned.types) == len(shown.types):
        for names in _matchings(learned, shown):
            if (_renamed(shown.add, names), _renamed(shown.dele, names)) == (
                    learned.add, learned.dele):
                return names
    raise DemonstrationMismatch("this demonstration is not the same kind of move, so it "
                                "was not merged: " + _effects_differ(learned, shown, objects))


def _effects_differ(learned: _Model, shown: _Model, objects: Mapping[str, str]) -> str:
    """In words, on the objects of the new showing."""
    moved = sorted({objects[a.args[0]] for a in shown.add if a.predicate == "on"})
    if len(moved) != 1:
        named = " and ".join(say_object(m) for m in moved) or "no block"
        return f"{named} moved; this action moves one block"
    names = next(_matchings(learned, shown))
    back = {**objects, **{ours: objects[theirs] for theirs, ours in names.items()
                          if theirs in objects}}
    add, dele = _renamed(shown.add, names), _renamed(shown.dele, names)

    def said(a: Atom) -> str:
        return f'"{say(_ground(a, back))}"'

    lines = [f"this time {said(a)} did not come about" for a in
             sorted(learned.add - add, key=str)]
    lines += [f"this time {said(a)} came about too" for a in sorted(add - learned.add, key=str)]
    lines += [f"this time {said(a)} still held afterwards" for a in
              sorted(learned.dele - dele, key=str)]
    lines += [f"this time {said(a)} stopped holding too" for a in
              sorted(dele - learned.dele, key=str)]
    return "; ".join(lines[:3]) or "it changed a different number of things"


# ---- refining -----------------------------------------------------------------------------
def check_same_arm(taught: TaughtAction, arm: str, moved: str | None = None) -> None:
    """Words for a showing with the other gripper: "you moved ROOF1 with the claw; this
    action uses the suction cup"."""
    if arm == taught.arm:
        return
    what = f"you moved {say_object(moved)}" if moved else "you showed it"
    raise DemonstrationMismatch(
        f"{what} with {GRIPPER_WORDS[gripper_of_arm()[arm]]}; {taught.name} uses "
        f"{GRIPPER_WORDS[gripper_of_arm()[taught.arm]]}: show it again with that arm, or "
        "teach a new action")


def _shown_objects(shown: TaughtAction) -> dict[str, str]:
    """obj/from/to -> object name in a showing taught on its own."""
    model = _Model.of(shown.model)
    binding = shown.demonstrations[0].binding if shown.demonstrations else {}
    return {r: binding[p] for r, p in move_roles(model.add, model.dele).items()
            if p in binding}


def refine(taught: TaughtAction, shown: TaughtAction, hierarchy: TypeHierarchy) -> Refinement:
    """``taught`` refined by ``shown`` (a showing taught on its own by ``taught_action``):
    see the module docstring. DemonstrationMismatch when it is another kind of move."""
    check_same_arm(taught, shown.arm, _shown_objects(shown).get("obj"))
    if not shown.demonstrations:
        raise UserInputError("demonstration: the new showing kept no record of what it saw")
    learned = learned_model(taught, hierarchy)
    new_shown = shown.demonstrations[0]
    names = match(learned, _Model.of(shown.model), new_shown.binding)
    demo = new_shown.model_copy(update={
        "binding": {names[p]: o for p, o in new_shown.binding.items()},
        "roles": {names[p]: r for p, r in shown.roles.items()},
        "program": (new_shown.program.model_copy(update={"name": taught.name})
                    if new_shown.program else None)})
    refined = taught.model_copy(update={"demonstrations": (*taught.demonstrations, demo)})
    relearned = learned_model(refined, hierarchy)
    current = _Model.of(taught.model)
    story = _story(demo, move_roles(learned.add, learned.dele))
    types, type_lines, type_questions = _refined_types(
        current, learned, relearned, demo, hierarchy, story)
    pre, pre_lines, pre_questions = _refined_preconditions(current, learned, demo, story)
    effect_questions = _contradicted_effects(current, learned, demo)
    model = ActionModel(
        parameters=tuple(Parameter(name=p.name, type=types[p.name])
                         for p in taught.model.parameters),
        preconditions=tuple(t for t in taught.model.preconditions
                            if edits.parse_literal(t) in pre),
        add_effects=taught.model.add_effects, del_effects=taught.model.del_effects)
    changes = (*type_lines, *pre_lines) or (
        f"nothing changed: this demonstration agrees with {taught.name} ({story})",)
    checked = TaughtAction.model_validate({**refined.model_dump(), "model": model})
    return Refinement(checked, changes, (*type_questions, *pre_questions, *effect_questions))


def _story(demo: Demonstration, roles: Mapping[str, str]) -> str:
    """"you put CUBE1 on BASE1" (from position C): what the showing did, in words."""
    objects = {r: say_object(demo.binding[p]) for r, p in roles.items() if p in demo.binding}
    if set(objects) != set(MOVE_ROLES):
        return "as you showed it"
    return f"you put {objects['obj']} on {objects['to']}, from {objects['from']}"


def _refined_types(current: _Model, learned: _Model, relearned: _Model,
                   demo: Demonstration, hierarchy: TypeHierarchy, story: str):
    types, lines, questions = {}, [], []
    for parameter, type_name in current.types.items():
        types[parameter] = type_name
        if parameter not in demo.binding:
            continue
        seen = demo.type_of(parameter)
        if type_name == learned.types.get(parameter):
            wider = relearned.types[parameter]
            if wider != type_name:
                types[parameter] = wider
                lines.append(f"{parameter} may now be {_a(seen)} as well as {_a(type_name)} "
                             f"(it is {display_type(wider)} now) — {story}")
        elif not hierarchy.is_subtype(seen, type_name):
            wider = least_common_supertype(hierarchy, type_name, seen)
            questions.append(Question(
                f"you made {parameter} {display_type(type_name)} by hand, but this time it "
                f"was {say_object(demo.binding[parameter])}, {_a(seen)} ({story}): make "
                f"{parameter} {display_type(wider)}?",
                "set_parameter_type", (parameter, wider)))
    return types, lines, questions


def _refined_preconditions(current: _Model, learned: _Model, demo: Demonstration,
                           story: str):
    kept, lines, questions = set(), [], []
    for literal in sorted(current.pre, key=str):
        if _holds(literal, demo):
            kept.add(literal)
        elif literal in learned.pre:
            lines.append(f"no longer needed: {say(literal)} — it did not hold when {story}")
        else:
            kept.add(literal)
            questions.append(Question(
                f"you added \"{say(literal)}\" by hand, but it did not hold when {story}, "
                "and the move worked: remove it?", "remove_precondition",
                (literal.to_pddl(),)))
    return kept, lines, questions


def _contradicted_effects(current: _Model, learned: _Model, demo: Demonstration):
    """Effects added by hand that this showing did not bring about."""
    after, questions = demo.after_atoms(), []
    for positive, hand in ((True, current.add - learned.add), (False, current.dele - learned.dele)):
        for a in sorted(hand, key=str):
            ground = _ground(a, demo.binding)
            if any(is_variable(x) for x in ground.args) or (ground in after) == positive:
                continue
            effect = Literal(a, positive)
            questions.append(Question(
                f"you added the effect \"{say(effect)}\" by hand, but this time it did not "
                "happen: remove it?", "remove_effect", (a.to_pddl(), positive)))
    return questions


def _a(type_name: str) -> str:
    """"a BASE", "an ELEMENT"."""
    shown = display_type(type_name)
    return ("an " if shown[0] in "AEIOU" else "a ") + shown
