"""Infer an action model from one demonstration (the world before O1 and after O2).

preconditions = O1 - O2, add effects = O2 - O1, delete effects = O1 - O2 (the seed
system computed the negations and dropped them). The objects these atoms mention become
parameters typed by their perceived type. Names read like the usual move: the thing that
changes support is ``?obj``, its old support ``?from``, its new one ``?to``; any other
object is named after its type (``?cube``, ``?position2``).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

from iropro_drake.errors import UserInputError
from iropro_drake.planning.model import Action, Literal, TypedName, atom_key
from iropro_drake.world import Atom, WorldState

State = WorldState | Iterable[Atom]


def _atoms(state: State) -> frozenset[Atom]:
    return state.atom_set() if isinstance(state, WorldState) else frozenset(state)


def _types_from(states: tuple[State, ...]) -> dict[str, str]:
    types: dict[str, str] = {}
    for state in states:
        if isinstance(state, WorldState):
            types.update({lm.name: lm.type for lm in state.landmarks})
    return types


def _role_names(removed: list[Atom], added: list[Atom]) -> dict[str, str]:
    """?obj/?from/?to for a thing whose ``on`` support changes."""
    old = {a.args[0]: a.args[1] for a in removed if a.predicate == "on" and len(a.args) == 2}
    new = {a.args[0]: a.args[1] for a in added if a.predicate == "on" and len(a.args) == 2}
    moved = sorted(set(old) & set(new))
    if len(moved) != 1:
        return {}
    thing = moved[0]
    return {thing: "obj", old[thing]: "from", new[thing]: "to"}


def infer_action(
    name: str,
    before: State,
    after: State,
    object_types: Mapping[str, str] | None = None,
    *,
    program_id: str | None = None,
) -> Action:
    """The action a demonstration shows; ``object_types`` maps object names to types.

    ``before``/``after`` are sets of ground Atoms or WorldStates (whose landmark types
    are used when ``object_types`` does not name an object). Raises UserInputError when
    nothing changed or an object's type is unknown.
    """
    return infer_demonstration(name, before, after, object_types, program_id=program_id)[0]


def infer_demonstration(
    name: str,
    before: State,
    after: State,
    object_types: Mapping[str, str] | None = None,
    *,
    program_id: str | None = None,
) -> tuple[Action, dict[str, str]]:
    """``infer_action`` and the object each parameter was lifted from (``?obj`` ->
    ``cube1``): what links a parameter to the keyframe role taught on that object."""
    o1, o2 = _atoms(before), _atoms(after)
    types = _types_from((before, after)) | dict(object_types or {})
    removed = sorted(o1 - o2, key=atom_key)
    added = sorted(o2 - o1, key=atom_key)
    if not removed and not added:
        raise UserInputError("the demonstration changed nothing: the world looks the same")
    names = _role_names(removed, added)
    objects: list[str] = []
    for a in (*removed, *added):
        objects += [arg for arg in a.args if arg not in objects]
    missing = [o for o in objects if o not in types]
    if missing:
        raise UserInputError(f"unknown type for {', '.join(missing)}: perception did not type it")
    order = {"obj": 0, "from": 1, "to": 2}
    first_seen = {o: i for i, o in enumerate(objects)}
    objects.sort(key=lambda o: (order.get(names.get(o, ""), 3), first_seen[o]))
    variables: dict[str, str] = {}
    used: set[str] = set()
    for obj in objects:
        base = names.get(obj) or types[obj]
        candidate, count = base, 1
        while candidate in used:
            count += 1
            candidate = f"{base}{count}"
        used.add(candidate)
        variables[obj] = "?" + candidate

    def lift(a: Atom) -> Atom:
        return Atom(predicate=a.predicate, args=tuple(variables[arg] for arg in a.args))

    action = Action(
        name=name.strip().lower(),
        parameters=tuple(TypedName(variables[o], types[o]) for o in objects),
        preconditions=tuple(Literal(lift(a)) for a in removed),
        add_effects=tuple(lift(a) for a in added),
        del_effects=tuple(lift(a) for a in removed),
        program_id=program_id,
    )
    return action, {variable: obj for obj, variable in variables.items()}
